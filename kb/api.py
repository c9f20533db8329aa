"""The knowledge base's Python API: scenes in, qualitative facts out.

Everything here goes through :mod:`kb.prolog`; the scene is validated first
(:mod:`kb.scene_format`) so that Prolog only ever sees well-formed input.
"""

from __future__ import annotations

from typing import Any

from qsn3d.kb import prolog
from qsn3d.kb.scene_format import SceneError, validate_params, validate_scene


def _prolog_params(params: dict[str, Any] | None) -> dict[str, Any]:
    return validate_params(params or {})


def fact_clauses(scene: dict[str, Any], params: dict[str, Any] | None = None) -> list[str]:
    """The paper's facts about ``scene`` (Table 1 and location_wrt_close_object) as Prolog text."""
    return derive(scene, params)["clauses"]


def fact_terms(scene: dict[str, Any], params: dict[str, Any] | None = None) -> list[list[Any]]:
    """The same facts as ``[predicate, arg, ...]`` lists."""
    return derive(scene, params)["terms"]


def derive(scene: dict[str, Any], params: dict[str, Any] | None = None) -> dict[str, Any]:
    """``{"clauses": [...], "terms": [...]}`` for ``scene`` under parameter overrides ``params``."""
    checked = validate_scene(scene)
    overrides = _prolog_params(params)
    try:
        answer = prolog.query_once(
            "qsn3d_model:scene_json_clauses(Scene, Params, Clauses, Terms)",
            Scene=checked,
            Params=overrides,
        )
    except prolog.PrologError as error:
        # Only parameter combinations reach here (e.g. labels and bounds that do not match).
        raise SceneError(f"invalid parameters: {error}") from None
    if answer is None:
        raise SceneError("the knowledge base could not derive facts for this scene")
    return {"clauses": list(answer["Clauses"]), "terms": [list(t) for t in answer["Terms"]]}
