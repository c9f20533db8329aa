"""Reasoning about scenes in Prolog: what changed, how to tidy it back, and questions in English.

The work is done by the Prolog modules ``kb/diff.pl`` (qsn3d_diff), ``kb/tidy_grammar.pl``,
``kb/history.pl`` and ``kb/questions.pl``; this module validates the input, loads those modules on
first use (whether or not :mod:`kb.prolog` lists them) and goes through :mod:`kb.prolog`.
"""

from __future__ import annotations

import functools
import math
from typing import Any

from qsn3d.kb import prolog
from qsn3d.kb.scene_format import SceneError, validate_params, validate_scene

# Options of the diff itself (kb/diff.pl), accepted in ``params`` beside the model's parameters.
DIFF_OPTIONS = {
    "move_threshold": "metres: smaller displacements without a qualitative change are not moves (0.15)",
    "replace_distance": "metres: an object of another category this close is a replacement (0.5)",
}




def _split_params(params: dict[str, Any] | None) -> tuple[dict[str, Any], dict[str, float]]:
    """The model's parameter overrides (validated) and the diff's options."""
    if params is None:
        return {}, {}
    if not isinstance(params, dict):
        raise SceneError("params must be an object of NAME: VALUE")
    model = {k: v for k, v in params.items() if k not in DIFF_OPTIONS}
    options: dict[str, float] = {}
    for name in DIFF_OPTIONS:
        if name in params:
            value = params[name]
            if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value) or value < 0:
                raise SceneError(f"parameter {name} must be a non-negative number")
            options[name] = float(value)
    return validate_params(model), options


def _query(goal: str, **inputs: Any) -> dict[str, Any]:
    try:
        answer = prolog.query_once(goal, **inputs)
    except prolog.PrologError as error:
        raise SceneError(f"invalid parameters or scene: {error}") from None
    if answer is None:
        raise SceneError("the knowledge base could not reason about this input")
    return answer


def diff(before: dict[str, Any], after: dict[str, Any], params: dict[str, Any] | None = None) -> dict[str, Any]:
    """What changed from ``before`` (the reference) to ``after``, and how to tidy it back.

    Returns ``{"changes", "plan", "steps", "verified", "unrestored", "text"}``: the changes
    (``moved/4``, ``turned/4``, ``replaced/2``, ``disappeared/1``, ``appeared/1``) and the plan's
    actions (``remove/1``, ``bring/2``, ``move/2``, ``turn/2``) as Prolog text; the steps in the
    order to carry them out, each ``{"action": "move"|"turn"|"bring"|"remove", "object",
    "category", "to": [x, y, z] | None, "facing": [fx, fy, fz] | None, "relative_to": id | None,
    "text"}`` (kb/diff.pl, tidy_steps/5); ``verified`` true when the steps applied to ``after``
    give ``before``'s facts, else ``unrestored`` lists the facts that differ; and an English
    sentence summarising the changes followed by one sentence per step.  ``params`` holds the
    model's parameter overrides and the diff options of :data:`DIFF_OPTIONS`.
    """
    checked_before = validate_scene(before)
    checked_after = validate_scene(after)
    overrides, options = _split_params(params)
    answer = _query(
        "qsn3d_diff:diff_answer(Before, After, Params, Options, Answer)",
        Before=checked_before,
        After=checked_after,
        Params=overrides,
        Options=options,
    )["Answer"]
    return {
        "changes": list(answer["changes"]),
        "plan": list(answer["plan"]),
        "steps": [_step(step) for step in answer["steps"]],
        "verified": answer["verified"] == "true",
        "unrestored": [str(fact) for fact in answer["unrestored"]],
        "text": str(answer["text"]),
    }


def _step(step: dict[str, Any]) -> dict[str, Any]:
    """A step as JSON: vectors as lists of floats, ``None`` where a field does not apply."""
    def vector(value: Any) -> list[float] | None:
        return None if value is None else [float(v) for v in value]

    return {
        "action": str(step["action"]),
        "object": str(step["object"]),
        "category": str(step["category"]),
        "to": vector(step["to"]),
        "facing": vector(step["facing"]),
        "relative_to": None if step["relative_to"] is None else str(step["relative_to"]),
        "text": str(step["text"]),
    }


@functools.lru_cache(maxsize=1024)
def _needs_scenes(question: str) -> bool:
    """Whether the question reads as one about the stored scenes (its parse decides; remembered, since a
    service is asked the same questions again and again, until the vocabulary changes: forget_parses)."""
    return _query("qsn3d_questions:question_needs_scenes(Question, Needs)", Question=question)["Needs"] == "true"


def forget_parses() -> None:
    """The knowledge base's words changed (kb/api.py, use_category_words): a question may parse otherwise."""
    _needs_scenes.cache_clear()


class QuestionError(SceneError):
    """A question the grammar cannot read: the message says where it stopped, ``suggestions`` are
    two or three questions of the grammar closest to it."""

    def __init__(self, message: str, suggestions: list[str]) -> None:
        super().__init__(message)
        self.suggestions = suggestions


def ask(
    question: str,
    scene: dict[str, Any] | None,
    scenes: dict[str, dict[str, Any]] | None = None,
    params: dict[str, Any] | None = None,
    times: dict[str, float] | None = None,
) -> dict[str, Any]:
    """The answer to an English ``question`` about ``scene`` and the stored ``scenes``.

    ``scenes`` maps stored scene ids to scene dicts, oldest first: questions about changes
    ("what changed?", "has the table moved?", "how do I put the room back?") compare ``scene``
    (or the most recent stored one) with the stored scene before it, or the scenes they name
    ("since s1", "between scenes s1 and s2", or "since 10 o'clock", "since yesterday" by ``times``,
    the stored scenes' time stamps in seconds since the epoch).  Returns ``{"answer": str, "facts": [fact, ...]}``;
    raises :class:`QuestionError` for a question that does not parse (saying where, with
    suggestions), :class:`SceneError` for an unknown scene id or bad input.
    """
    if not isinstance(question, str) or not question.strip():
        raise SceneError("the question must be a non-empty string")
    if len(question) > 500:
        raise SceneError("the question is longer than 500 characters")
    checked = validate_scene(scene) if scene is not None else None
    stored: list[list[Any]] = []
    # Most questions are about one scene: the stored ones are checked and handed over only to
    # the questions about them (a parse of the question decides, 0.3-3.5 ms, remembered per question).
    if not _needs_scenes(question):
        scenes = {}
    for scene_id, stored_scene in (scenes or {}).items():
        if not isinstance(scene_id, str) or not scene_id:
            raise SceneError("stored scene ids must be non-empty strings")
        try:
            entry = [scene_id, validate_scene(stored_scene)]
            stamp = (times or {}).get(scene_id)
            if isinstance(stamp, int | float) and not isinstance(stamp, bool) and math.isfinite(stamp):
                entry.append(float(stamp))
            stored.append(entry)
        except SceneError as error:
            raise SceneError(f"stored scene {scene_id!r}: {error}") from None
    overrides, _ = _split_params(params)
    answer = _query(
        "qsn3d_questions:ask(Question, Scene, Scenes, Params, _Result), "
        "( _Result = answer(Answer, Facts) -> Error = '', Suggestions = [] "
        "; _Result = error(Error, Suggestions), Answer = '', Facts = [] )",
        Question=question,
        Scene=checked,
        Scenes=stored,
        Params=overrides,
    )
    if answer["Error"]:
        suggestions = [str(s) for s in answer["Suggestions"]]
        if suggestions:
            raise QuestionError(str(answer["Error"]), suggestions)
        raise SceneError(str(answer["Error"]))
    return {"answer": str(answer["Answer"]), "facts": list(answer["Facts"])}
