"""Evaluation on rendered scenes with known ground truth: how well perception feeds the knowledge base.

``qsn3d evaluate``. The data's path, for each scene: :func:`perception.ground_truth.random_layout` ->
:func:`perception.synth.render_scene` (a frame and its ground-truth scene) -> perception and the knowledge
base's choice of what each cluster is (:func:`server.capture.perceive_points`: the classifier's candidates,
weighed against the categories' sizes in ``kb/plausibility.pl``, as ``describe`` and ``bench`` choose) ->
:func:`perception.ground_truth.match` (perceived objects to ground truth) -> the facts of both scenes from
the knowledge base (:func:`kb.api.derive`), compared. The clusters set aside are counted by reason.

Each scene is a random layout of 2-5 pieces of furniture (the seven categories) in a room with a back and
a left wall, seen by a Kinect v1 at a random height and pitch. No scene shares a seed or a pose with the
training views: furniture instances here are drawn with seeds >= 2**31 (training instances use seeds
below 2**31, :func:`perception.synth.render_training_views`), and the poses are continuous random values
from a generator of their own.

Perceived objects are matched to ground truth one to one (Hungarian assignment on the floor distance of
centres, at most ``match_distance`` apart).

Hidden objects. Random layouts put furniture behind furniture: in about one scene in ten an object is
almost or wholly out of sight (seed 2: 6 of 172 objects less than 25 % visible, 2 of them not at all).
As in the PASCAL VOC and KITTI benchmarks, which set such objects apart as "difficult", an object less than
``min_visible`` (25 %) visible (:func:`perception.synth.object_visibility`: the share of the rays through
it that reach it first) is *hidden*: it does not count for or against the category accuracy, and a
perceived object matched to it is not spurious. The report gives the category accuracy over every object
as well, and how many hidden objects were recognised anyway. Reported:

- category accuracy: matched with the right category, over the visible ground-truth objects (a missed
  object counts as wrong), with their confusion matrix (extra column ``missed``); and over all objects;
- facing sector: the ``is_oriented`` fact of each matched object (eight 45-degree sectors or ``none``)
  equal to that of its ground truth;
- ``location_wrt_observer`` and ``distance_wrt_observer``: each matched object's fact equal to the fact
  :func:`kb.api.derive` gives for its ground truth.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from qsn3d.kb import api
from qsn3d.perception.capture import load_model
from qsn3d.perception.classifier import CategoryClassifier, confusion_matrix, format_confusion
from qsn3d.perception.ground_truth import TRAINING_SEED_LIMIT, match, random_layout
from qsn3d.perception.progress import ProgressBar
from qsn3d.server.capture import perceive_points

__all__ = ["MIN_VISIBLE", "evaluate", "report"]


def _facts_by_object(scene: dict[str, Any]) -> dict[str, dict[str, str]]:
    """object id -> {"location": label, "distance": label, "oriented": sector or "none"} from kb.api."""
    out: dict[str, dict[str, str]] = {obj["id"]: {} for obj in scene["objects"]}
    if not scene["objects"]:
        return out
    for term in api.derive(scene)["terms"]:
        name, arguments = str(term[0]), [str(a) for a in term[1:]]
        if name == "location_wrt_observer" and arguments[0] in out:
            out[arguments[0]]["location"] = arguments[1]
        elif name == "distance_wrt_observer" and arguments[0] in out:
            out[arguments[0]]["distance"] = arguments[1]
        elif name == "is_oriented" and arguments[1] in out:
            out[arguments[1]]["oriented"] = arguments[2]
    return out


MIN_VISIBLE = 0.25  # an object less visible than this is hidden (see the module docstring)


def evaluate(scenes: int = 50, seed: int = 1, model: CategoryClassifier | str | None = None,
             match_distance: float = 0.6, progress: bool = True, min_visible: float = MIN_VISIBLE,
             colour: bool = True) -> dict[str, Any]:
    """Render ``scenes`` random scenes, perceive them, compare with ground truth (see the module docstring).
    Without ``colour`` the frames are perceived as depth only (the paper's features, no colour image)."""
    from qsn3d.perception import synth  # open3d: only when scenes are rendered

    if scenes < 1:
        raise ValueError("--scenes must be at least 1")
    classifier = load_model(model)
    rng = np.random.default_rng([seed, 0x5EED])
    classes = list(synth.CATEGORIES)
    truth_categories: list[str] = []
    seen_categories: list[str] = []
    counts = {"objects": 0, "matched": 0, "category": 0, "facing": 0, "location": 0, "distance": 0,
              "spurious": 0, "rejected": 0, "hidden": 0, "hidden_recognised": 0, "category_all": 0,
              "matched_visible": 0}
    failures: list[str] = []
    reasons: dict[str, int] = {}  # clusters set aside, by the kind of reason ("clutter", "implausible size", ...)
    bar = ProgressBar(scenes, "evaluate", enabled=progress)
    start = time.perf_counter()
    for index in range(scenes):
        layout = random_layout(rng)
        rendered = synth.render_scene(layout, int(rng.integers(TRAINING_SEED_LIMIT, 2**32)))
        points, truth = rendered.points, rendered.objects
        truth_scene = {"id": f"truth{index}", "objects": truth}
        hidden = [share < min_visible for share in synth.object_visibility(layout)]
        try:
            perceived = perceive_points(points, classifier, {"seed": index}, scene_id=f"scene{index}",
                                        colours=rendered.colours if colour else None)
        except ValueError as error:  # e.g. no floor: every object missed
            failures.append(f"scene {index}: {error}")
            perceived = None
        objects = perceived.scene["objects"] if perceived else []
        counts["rejected"] += len(perceived.rejected) if perceived else 0
        for cluster in perceived.rejected if perceived else []:
            kind = cluster["reason"].split(":")[0].split(" for ")[0]
            reasons[kind] = reasons.get(kind, 0) + 1
        pairs = match(truth, objects, match_distance)
        truth_facts = _facts_by_object(truth_scene)
        seen_facts = _facts_by_object({"id": f"scene{index}", "objects": objects})
        matched_truth = {t for t, _ in pairs}
        counts["objects"] += len(truth) - sum(hidden)
        counts["hidden"] += sum(hidden)
        counts["matched"] += len(pairs)
        counts["spurious"] += len(objects) - len(pairs)
        for t, p in pairs:
            true_object, seen_object = truth[t], objects[p]
            right = true_object["category"] == seen_object["category"]
            counts["category_all"] += right
            if hidden[t]:
                counts["hidden_recognised"] += right
            else:
                counts["matched_visible"] += 1
                truth_categories.append(true_object["category"])
                seen_categories.append(seen_object["category"])
                counts["category"] += right
            expected, got = truth_facts[true_object["id"]], seen_facts[seen_object["id"]]
            for key, fact in (("facing", "oriented"), ("location", "location"), ("distance", "distance")):
                counts[key] += expected.get(fact) == got.get(fact)
        for t, true_object in enumerate(truth):
            if t not in matched_truth and not hidden[t]:
                truth_categories.append(true_object["category"])
                seen_categories.append("missed")
        bar.step()
    matrix = confusion_matrix(truth_categories, seen_categories, classes + ["missed"])[:, :]
    total, matched = max(1, counts["objects"]), max(1, counts["matched"])
    visible_matched = max(1, counts["matched_visible"])
    return {
        "scenes": scenes, "seed": seed, "colour": colour, "objects": counts["objects"],
        "hidden_objects": counts["hidden"],
        "hidden_recognised": counts["hidden_recognised"], "min_visible": min_visible,
        "matched": counts["matched"], "spurious": counts["spurious"], "rejected_clusters": counts["rejected"],
        "rejected_reasons": dict(sorted(reasons.items())),
        "category_accuracy": counts["category"] / total,
        "category_accuracy_all": counts["category_all"] / max(1, counts["objects"] + counts["hidden"]),
        "category_accuracy_matched": counts["category"] / visible_matched,
        "facing_sector_accuracy": counts["facing"] / matched,
        "location_agreement": counts["location"] / matched,
        "distance_agreement": counts["distance"] / matched,
        "classes": classes,
        "confusion": matrix[: len(classes)].tolist(),
        "failures": failures,
        "seconds": round(time.perf_counter() - start, 1),
    }


def report(result: dict[str, Any]) -> str:
    """The evaluation as text."""
    def percent(value: float) -> str:
        return f"{100 * value:.1f} %"

    everything = result["objects"] + result["hidden_objects"]
    lines = [
        f"{result['scenes']} synthetic scenes (seed {result['seed']}, "
        f"{'depth and colour' if result.get('colour', True) else 'depth only'}), {everything} objects "
        f"({result['hidden_objects']} hidden: less than {percent(result['min_visible'])} visible), "
        f"{result['matched']} matched, {result['spurious']} spurious, {result['rejected_clusters']} clusters "
        f"rejected, {result['seconds']} s",
        "clusters set aside: " + (", ".join(f"{kind} {n}" for kind, n in result.get("rejected_reasons", {}).items())
                                  or "none"),
        f"category accuracy:            {percent(result['category_accuracy'])} of the {result['objects']} visible "
        f"objects ({percent(result['category_accuracy_matched'])} of those matched)   target >= 95 %",
        f"                              {percent(result['category_accuracy_all'])} of all {everything} objects "
        f"({result['hidden_recognised']} of the {result['hidden_objects']} hidden ones recognised)",
        f"facing sector (is_oriented):  {percent(result['facing_sector_accuracy'])} of matched   target >= 90 %",
        f"location_wrt_observer:        {percent(result['location_agreement'])} of matched   target >= 95 %",
        f"distance_wrt_observer:        {percent(result['distance_agreement'])} of matched   target >= 95 %",
        "confusion matrix of the visible objects (rows: truth, columns: perceived category; missed = no "
        "perceived object matched):",
        format_confusion(np.asarray(result["confusion"]), result["classes"], ["missed"]),
    ]
    lines += [f"failure: {failure}" for failure in result["failures"]]
    return "\n".join(lines)
