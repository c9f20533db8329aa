"""Narratives of scenes in the language of G(QSn3D), and parsing them back (section 5 of the paper).

Narrative A starts from the biggest object (saliency by size), narrative B from the object closest
to the observer (saliency by proximity). The grammar is a DCG in ``kb/grammar.pl``; everything here
goes through :mod:`kb.prolog`, one query per call.

- :func:`narratives` -- a scene JSON in, ``{"A": text, "B": text}`` out (facts derived by the model);
- :func:`narrate` -- the same with the starting object of each narrative;
- :func:`narrate_facts` -- from facts in the paper's format (a published fact file), where
  ``start`` names the biggest object since the facts hold no sizes;
- :func:`parse` -- a narrative in, the facts it states out.

Bad input raises :class:`NarrativeError` (a :class:`ValueError`) with one clear line.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from qsn3d.kb import prolog
from qsn3d.kb.scene_format import validate_params, validate_scene

SALIENCIES = ("both", "size", "proximity")
STYLES = ("paper", "extended")
NARRATIVE_OF_SALIENCY = {"size": "A", "proximity": "B"}

# Prolog errors that describe the input, not a fault of the knowledge base.
_INPUT_ERRORS = ("error(narrative_input(", "error(narrative_syntax(", "error(facts_syntax(")


class NarrativeError(ValueError):
    """Input the grammar cannot narrate or parse: the message says what and where."""


def _options(saliency: str, style: str, start: str | Sequence[str] | None) -> dict[str, Any]:
    if saliency not in SALIENCIES:
        raise NarrativeError(f"saliency must be one of {', '.join(SALIENCIES)}, got {saliency!r}")
    if style not in STYLES:
        raise NarrativeError(f"style must be one of {', '.join(STYLES)}, got {style!r}")
    if start is None:
        starts: list[str] = []
    elif isinstance(start, str):
        starts = [start]
    else:
        starts = [str(s) for s in start]
    wanted = 2 if saliency == "both" else 1
    if len(starts) > wanted:
        raise NarrativeError(f"{len(starts)} starting objects for {wanted} narrative(s)")
    return {"saliency": saliency, "style": style, "starts": starts}


def _query(goal: str, **inputs: Any) -> dict[str, Any]:
    try:
        answer = prolog.query_once(goal, **inputs)
    except prolog.PrologError as error:
        if str(error.term).startswith(_INPUT_ERRORS):
            raise NarrativeError(str(error)) from None
        raise
    if answer is None:
        raise NarrativeError("the grammar found no narrative for this input")
    return answer


def _ordered(result: dict[str, Any]) -> dict[str, dict[str, Any]]:
    return {name: dict(result[name]) for name in ("A", "B") if name in result}


def narrate(
    scene: dict[str, Any],
    saliency: str = "both",
    style: str = "paper",
    start: str | Sequence[str] | None = None,
    params: dict[str, Any] | None = None,
) -> dict[str, dict[str, Any]]:
    """``{"A": {"saliency", "start", "text"}, "B": {...}}`` for a scene JSON.

    ``start`` names the salient object of the first narrative asked for (a list: of each in
    turn, A then B); by default the scene's sizes and positions choose it. ``params`` override
    the knowledge base's parameters (kb/params.pl).
    """
    options = _options(saliency, style, start)
    checked = validate_scene(scene)
    overrides = validate_params(params or {})
    answer = _query(
        "qsn3d_model:scene_json_facts(Scene, Params, _Facts),"
        " qsn3d_grammar:scene_narratives(_Facts, Options, Result)",
        Scene=checked,
        Params=overrides,
        Options=options,
    )
    return _ordered(answer["Result"])


def narratives(
    scene: dict[str, Any],
    saliency: str = "both",
    style: str = "paper",
    start: str | Sequence[str] | None = None,
    params: dict[str, Any] | None = None,
) -> dict[str, str]:
    """The narratives of a scene JSON, ``{"A": text, "B": text}`` (one query for both)."""
    return {name: n["text"] for name, n in narrate(scene, saliency, style, start, params).items()}


def narrate_facts(
    facts: str,
    saliency: str = "both",
    style: str = "paper",
    start: str | Sequence[str] | None = None,
) -> dict[str, dict[str, Any]]:
    """Narratives from facts in the paper's format (Prolog text, as published).

    The published facts hold no sizes: ``start`` must name the biggest object for narrative A
    (without it, or ``object_volume/2`` facts, saliency by size raises :class:`NarrativeError`);
    narrative B's closest object is taken from the qualitative distances unless a second
    ``start`` names it.
    """
    options = _options(saliency, style, start)
    answer = _query(
        "qsn3d_facts_file:read_facts_text(Text, _Facts),"
        " qsn3d_grammar:scene_narratives(_Facts, Options, Result)",
        Text=facts,
        Options=options,
    )
    return _ordered(answer["Result"])


def parse(text: str) -> dict[str, list[Any]]:
    """The facts a narrative states: ``{"clauses": [Prolog text, ...], "terms": [[pred, arg, ...], ...]}``.

    Objects get invented ids ``object_0``, ``object_1``, ... in the order the narrative mentions
    them. Text outside the language of the grammar raises :class:`NarrativeError` saying where
    parsing stopped.
    """
    answer = _query("qsn3d_parsing:parsed_clauses(Text, Clauses, Terms)", Text=text)
    return {"clauses": list(answer["Clauses"]), "terms": [list(t) for t in answer["Terms"]]}
