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


def category_table() -> dict[str, dict[str, Any]]:
    """The knowledge base's category model (``kb/categories.pl``), keyed by category name.

    Each entry has ``parent`` (``str`` or ``None`` at the top of the hierarchy), ``oriented``
    (``bool``: whether objects of the category have a front), ``noun``, ``plural`` and
    ``article`` (text) and ``size_rank`` (``int``, 1 the biggest).
    """
    answer = prolog.query_once("qsn3d_categories:category_table(Rows)")
    if answer is None:  # category_table/1 is det; a failure means the knowledge base is broken
        raise RuntimeError("the knowledge base has no category table")
    return {row.pop("category"): row for row in (dict(r) for r in answer["Rows"])}
