"""The knowledge base's Python API: scenes in, qualitative facts out.

Everything here goes through :mod:`kb.prolog`; the scene is validated first
(:mod:`kb.scene_format`) so that Prolog only ever sees well-formed input.
"""

from __future__ import annotations

import threading
from typing import Any

from qsn3d.kb import prolog, reasoning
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


def use_category_words(categories: dict[str, dict[str, Any]] | None) -> list[str]:
    """Make the categories a model was taught known to the knowledge base (``kb/categories.pl``,
    ``taught_category/7``), replacing those made known before: ``categories`` is a model's
    ``category_info`` (``{name: {"noun", "plural", "article", "parent", "oriented", ...}}``); entries without
    a ``noun`` (a bundled category's sizes) and names the static table has are left out, which never
    change. Returns the names the knowledge base now knows as taught categories."""
    rows = []
    for name, entry in sorted((categories or {}).items()):
        noun = entry.get("noun") if isinstance(entry, dict) else None
        if not isinstance(noun, str) or not noun.split():
            continue
        plural = entry.get("plural") if isinstance(entry.get("plural"), str) and entry["plural"].split() \
            else f"{noun}s"
        article = entry.get("article") if entry.get("article") in ("a", "an") else "a"
        parent = entry.get("parent") if isinstance(entry.get("parent"), str) else "none"
        rows.append([str(name), parent, "yes" if entry.get("oriented") else "no", article,
                     noun.lower().split(), plural.lower().split()])
    prolog.query_once("qsn3d_categories:use_taught_categories(Rows)", Rows=rows)
    reasoning.forget_parses()        # a question may parse otherwise with these words
    return [str(answer["C"]) for answer in prolog.query_all("qsn3d_categories:taught_category(C)")]


# The size ranges last stated in the knowledge base (category_size_range/4 and fallback_size_range/4 facts),
# how many times ranges other than those before were stated, and the lock that keeps another thread's ranges
# from replacing them between stating them and choosing.
_size_lock = threading.Lock()
_stated_ranges: tuple[list[list[Any]], list[list[Any]]] | None = None
_statements = 0


def _state_rows(rows: tuple[list[list[Any]], list[list[Any]]]) -> None:
    """The size-range facts become ``rows`` (first stage's, fallback's) unless they are those already; under
    ``_size_lock``."""
    global _stated_ranges, _statements
    if rows != _stated_ranges:
        prolog.query_once("qsn3d_plausibility:set_size_ranges(Rows, FallbackRows)", Rows=rows[0],
                          FallbackRows=rows[1])
        _stated_ranges = rows
        _statements += 1


def state_size_ranges(category_sizes: dict[str, dict[str, Any]],
                      fallback_sizes: dict[str, dict[str, Any]] | None = None) -> int:
    """State a model's learnt ranges (as :func:`choose_categories` does before choosing) and return the number
    of that statement (:func:`size_range_statements`): they stay in force while that number is the present
    one."""
    rows = (size_range_rows(category_sizes), size_range_rows(fallback_sizes or {}))
    with _size_lock:
        _state_rows(rows)
        return _statements


def size_range_statements() -> int:
    """How many times size ranges other than those in force were stated in this process (by
    :func:`choose_categories` or :func:`state_size_ranges`): a number that changes when the ranges do."""
    with _size_lock:
        return _statements


def size_range_rows(category_sizes: dict[str, dict[str, Any]]) -> list[list[Any]]:
    """``[[category, measure, low, high], ...]`` of ``{category: {measure: [low, high]}}`` (a model's
    ``category_info[category]["size"]``), in a fixed order."""
    return [[str(category), str(measure), float(bounds[0]), float(bounds[1])]
            for category, size in sorted(category_sizes.items()) for measure, bounds in sorted(size.items())]


def _checked_cluster(cluster: dict[str, Any]) -> dict[str, Any]:
    """A cluster as ``cluster_choices/4`` reads it: candidates as ``[category, probability]`` pairs, the
    fallback stage's when there are any, the size's four measures and its length when given."""
    def pairs(candidates: Any) -> list[list[Any]]:
        return [[str(category), float(probability)] for category, probability in candidates]

    size = {measure: float(cluster["size"][measure]) for measure in ("height", "width", "depth", "top")}
    if cluster["size"].get("length") is not None:
        size["length"] = float(cluster["size"]["length"])
    checked: dict[str, Any] = {"candidates": pairs(cluster["candidates"]), "size": size}
    if cluster.get("fallback_candidates"):
        checked["fallback_candidates"] = pairs(cluster["fallback_candidates"])
    return checked


def choose_categories(category_sizes: dict[str, dict[str, Any]], clusters: list[dict[str, Any]],
                      threshold: float, fallback_sizes: dict[str, dict[str, Any]] | None = None,
                      fallback_threshold: float | None = None) -> list[dict[str, Any]]:
    """What each cluster of a frame is, as ``kb/plausibility.pl`` decides (``cluster_choices/4``):
    ``{"category", "confidence"}``, ``{"category", "confidence", "stage": "fallback", "set_aside"}`` (an
    object of the fallback stage; ``set_aside``: the first stage's reason) or ``{"reason"}`` for each of
    ``clusters``, each ``{"candidates": [[category, probability], ...] (most probable first),
    "fallback_candidates"?: [...] (the fallback stage's, the same way), "size": {"height", "width", "depth",
    "top", "length"?}}`` (``length``: the reported box's longer horizontal side, for the rule of seats;
    the width without it).

    ``category_sizes`` and ``fallback_sizes`` (``{category: {measure: [low, high]}}``, the classifier's and
    its fallback stage's learnt ranges; None: no fallback stage) become the knowledge base's
    ``category_size_range/4`` and ``fallback_size_range/4`` facts first, when they are not those stated
    already; ``threshold`` and ``fallback_threshold`` are the stages' rejection thresholds (the fallback's
    ``threshold`` without it)."""
    rows = (size_range_rows(category_sizes), size_range_rows(fallback_sizes or {}))
    checked = [_checked_cluster(c) for c in clusters]
    with _size_lock:
        _state_rows(rows)
        if not checked:
            return []
        answer = prolog.query_once(
            "qsn3d_plausibility:cluster_choices(Clusters, Threshold, FallbackThreshold, Choices)",
            Clusters=checked, Threshold=float(threshold),
            FallbackThreshold=float(threshold if fallback_threshold is None else fallback_threshold))
    if answer is None:  # cluster_choices/4 is det
        raise RuntimeError("the knowledge base could not choose the clusters' categories")
    return [{str(key): value for key, value in dict(choice).items()} for choice in answer["Choices"]]


def fallback_size_ranges() -> dict[str, dict[str, list[float]]]:
    """The fallback stage's size ranges the knowledge base states now (``fallback_size_range/4``), as
    :func:`category_size_ranges`: those of the model used last ({} when it had no fallback stage)."""
    answers = prolog.query_all("qsn3d_plausibility:fallback_size_range(Category, Measure, Low, High)")
    out: dict[str, dict[str, list[float]]] = {}
    for answer in answers:
        out.setdefault(str(answer["Category"]), {})[str(answer["Measure"])] = [answer["Low"], answer["High"]]
    return out


def category_size_ranges() -> dict[str, dict[str, list[float]]]:
    """The size ranges the knowledge base states now (``category_size_range/4``), ``{category: {measure:
    [low, high]}}``: those of the model used last."""
    answers = prolog.query_all("qsn3d_plausibility:category_size_range(Category, Measure, Low, High)")
    out: dict[str, dict[str, list[float]]] = {}
    for answer in answers:
        out.setdefault(str(answer["Category"]), {})[str(answer["Measure"])] = [answer["Low"], answer["High"]]
    return out
