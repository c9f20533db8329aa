"""What size a category can have (issue 17): ranges learnt from the training views, stated in the knowledge
base (kb/plausibility.pl), and the choice of a category, or none, for each cluster."""

from __future__ import annotations

import json
import zipfile
from pathlib import Path

import numpy as np
import pytest
from qsn3d.perception.classifier import (
    FEATURE_LENGTH,
    SIZE_MEASURES,
    CategoryClassifier,
    shape_measures,
    size_ranges,
)

ROOT = Path(__file__).resolve().parent.parent
BUNDLED = ROOT / "models" / "qsn3d-synthetic.npz"


# --- ranges learnt from the training views ----------------------------------------------------------


@pytest.fixture(scope="module")
def rendered_views() -> tuple[np.ndarray, np.ndarray]:
    """Descriptors of a few rendered single-object views of three categories (training seeds)."""
    from qsn3d.perception import synth

    model = CategoryClassifier()
    vectors, labels = [], []
    for index, category in enumerate(("stool", "rubbishBin", "officeChair")):
        for view in synth.render_training_views(category, 4, seed=700 + index):
            points = view.points @ view.camera.camera_to_floor[:3, :3].T
            vectors.append(model.cluster_descriptor(points, colours=view.colours))
            labels.append(category)
    return np.array(vectors), np.array(labels)


def _small() -> CategoryClassifier:
    return CategoryClassifier(C_grid=(10.0,), gamma_grid=(1e-3,), cv=2)


def test_a_model_trained_on_a_few_views_has_ranges_holding_its_views(
        rendered_views: tuple[np.ndarray, np.ndarray], tmp_path: Path) -> None:
    X, y = rendered_views
    model = _small().fit(X, y)
    assert sorted(model.category_info) == ["officeChair", "rubbishBin", "stool"]
    for vector, category in zip(X, y, strict=True):
        size = model.category_info[category]["size"]
        assert sorted(size) == sorted(SIZE_MEASURES)
        measured = shape_measures(vector[FEATURE_LENGTH:])
        for measure in SIZE_MEASURES:
            low, high = size[measure]
            assert 0.0 <= low < measured[measure] < high, (category, measure, measured[measure], size[measure])
    stool, chair = model.category_info["stool"]["size"], model.category_info["officeChair"]["size"]
    assert stool["height"][1] < chair["height"][1]  # an office chair is taller than a stool
    # Saved and loaded whole, keys the classifier does not know kept as they are.
    model.category_info["stool"]["noun"] = ["stool"]
    model.category_info["sofa"] = {"noun": ["sofa"], "parent": None}
    path = tmp_path / "model.npz"
    model.save(path)
    loaded = CategoryClassifier.load(path)
    assert loaded.category_info == json.loads(json.dumps(model.category_info))
    assert loaded.category_info["sofa"] == {"noun": ["sofa"], "parent": None}


def test_a_model_file_without_sizes_gets_them_from_its_descriptors_at_load(
        rendered_views: tuple[np.ndarray, np.ndarray], tmp_path: Path) -> None:
    X, y = rendered_views
    model = _small().fit(X, y)
    path, old = tmp_path / "model.npz", tmp_path / "old.npz"
    model.save(path)
    with zipfile.ZipFile(path) as source, zipfile.ZipFile(old, "w") as target:  # as written before sizes
        for item in source.infolist():
            if item.filename != "categories.npy":
                target.writestr(item, source.read(item.filename))
    with np.load(old, allow_pickle=False) as archive:
        assert "categories" not in archive.files
    loaded = CategoryClassifier.load(old)
    assert loaded.category_info == model.category_info
    assert loaded.category_info == {category: {"size": size} for category, size in size_ranges(X, y).items()}


def test_the_bundled_model_knows_the_sizes_of_its_categories() -> None:
    model = CategoryClassifier.load(BUNDLED)
    furniture = sorted(str(c) for c in model.classes_ if c != "clutter")
    assert sorted(category for category, info in model.category_info.items() if "size" in info) == furniture
    size = {category: model.category_info[category]["size"] for category in furniture}
    assert size["stool"]["top"][1] < size["officeChair"]["top"][1] < 1.5
    assert size["rubbishBin"]["width"][1] < size["white-table"]["width"][1]
    assert all(low <= high for ranges in size.values() for low, high in ranges.values())


# --- the choice, in the knowledge base --------------------------------------------------------------

MEASURES = ("height", "width", "depth", "top")
LIMITS = {"top": 2.2, "width": 3.5, "low": 0.1}  # kb/params.pl: furniture_max_top, _max_width, _min_top
SEAT_LIMITS = {"top": 1.5, "length": 1.3}  # kb/params.pl: seat_max_top, seat_max_length
SEATS = {"stool", "officeChair", "armChair"}  # of the categories below (kb/categories.pl, seat_category/1)


def _fits(size: dict[str, float], ranges: dict[str, list[float]]) -> bool:
    return all(low <= size[measure] <= high for measure, (low, high) in ranges.items())


def _seat_fits(category: str, size: dict[str, float]) -> bool:
    """The rule of seats: no chair or stool taller than 1.5 m or longer than 1.3 m (its length: the width
    when the size gives none)."""
    length = max(size["width"], size.get("length", size["width"]))
    return category not in SEATS or (size["top"] <= SEAT_LIMITS["top"] and length <= SEAT_LIMITS["length"])


def _slab(size: dict[str, float]) -> bool:
    extent = max(size["height"], size["width"], size["top"])
    return (size["depth"] < 0.05 and extent > 0.5) or (size["depth"] < 0.08 and extent > 1.0)


def test_the_knowledge_base_states_the_ranges_of_the_model_used() -> None:
    from qsn3d.kb import api
    from qsn3d.server.capture import choose

    model = CategoryClassifier.load(BUNDLED)
    choose([], model.threshold, model)
    stated = api.category_size_ranges()
    assert stated == {category: info["size"] for category, info in model.category_info.items()}


def test_the_choice_weighs_sizes_and_says_why() -> None:
    from qsn3d.perception.capture import ClusterReading
    from qsn3d.server.capture import choose

    model = CategoryClassifier.load(BUNDLED)

    def reading(candidates: list[tuple[str, float]], height: float, width: float, depth: float,
                top: float) -> ClusterReading:
        return ClusterReading(tuple(candidates), {"height": height, "width": width, "depth": depth, "top": top},
                              [0.0, 0.0, 2.0], [width, top, depth], 1000)

    choices = choose([
        reading([("officeChair", 0.81), ("armChair", 0.19)], 0.93, 0.72, 0.56, 0.95),  # fits
        reading([("stool", 0.51), ("officeChair", 0.27)], 0.51, 0.57, 0.28, 0.91),  # too tall a stool
        reading([("officeChair", 0.82), ("clutter", 0.18)], 0.57, 0.56, 0.07, 4.04),  # a wall piece high up
        reading([("armChair", 0.82), ("clutter", 0.17)], 1.46, 1.69, 0.48, 1.46),  # a sideboard
        reading([("clutter", 0.97)], 1.0, 1.0, 0.5, 1.0),
        reading([("stool", 0.45), ("rubbishBin", 0.40), ("clutter", 0.15)], 0.5, 0.4, 0.3, 0.5),  # either
        reading([("armChair", 0.9)], 1.6, 0.31, 0.04, 1.63),  # a door edge
        # Below the threshold, but its top rules out the bin (over 0.55 m): a stool, with 0.75 of what is left.
        reading([("stool", 0.45), ("rubbishBin", 0.40), ("clutter", 0.15)], 0.6, 0.4, 0.3, 0.7),
    ], model.threshold, model)
    assert choices == [("officeChair", 0.81, None), ("officeChair", 0.27, None),
                       (None, 0.0, "too tall for furniture: 4.04 m tall"),
                       (None, 0.0, "implausible size for armChair: 1.46 m tall"),
                       (None, 0.0, "clutter"), (None, 0.0, "unsure"),
                       (None, 0.0, "wall piece: 0.04 m thin, 1.63 m tall or wide"),
                       ("stool", 0.45, None)]




def test_the_choice_never_names_a_category_whose_range_the_size_violates() -> None:
    from hypothesis import HealthCheck, given, settings
    from hypothesis import strategies as st
    from qsn3d.kb import api

    categories = ("stool", "rubbishBin", "officeChair", "armChair", "sofa")  # sofa: no ranges
    length = st.floats(0.0, 5.0, allow_nan=False)

    @st.composite
    def frames(draw: st.DrawFn) -> tuple[dict[str, dict[str, list[float]]], list[dict[str, object]], float]:
        ranges = {}
        for category in categories[:-1]:
            ranges[category] = {}
            for measure in MEASURES:
                low, high = sorted((draw(length), draw(length)))
                ranges[category][measure] = [low, high]
        clusters = []
        for _ in range(draw(st.integers(0, 4))):
            names = draw(st.lists(st.sampled_from((*categories, "clutter")), unique=True, max_size=6))
            weights = [draw(st.floats(0.0, 1.0)) for _ in names]
            total = sum(weights) or 1.0
            candidates = sorted(((n, w / total) for n, w in zip(names, weights, strict=True)), key=lambda c: -c[1])
            size = {measure: draw(length) for measure in MEASURES}
            if draw(st.booleans()):
                size["length"] = size["width"] + draw(st.floats(0.0, 0.3))  # the reported box, a little longer
            clusters.append({"candidates": candidates, "size": size})
        return ranges, clusters, draw(st.floats(0.0, 1.0))

    @settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
    @given(frames())
    def check(frame: tuple[dict[str, dict[str, list[float]]], list[dict[str, object]], float]) -> None:
        ranges, clusters, threshold = frame
        choices = api.choose_categories(ranges, clusters, threshold)
        assert len(choices) == len(clusters)
        for cluster, choice in zip(clusters, choices, strict=True):
            size = cluster["size"]
            assert isinstance(size, dict)
            if "category" not in choice:
                assert isinstance(choice["reason"], str) and choice["reason"]
                continue
            category = choice["category"]
            assert category != "clutter"
            assert (category, choice["confidence"]) in [tuple(c) for c in cluster["candidates"]]  # type: ignore
            # It is the most probable of the candidates the size allows (the background class allows any, a
            # category without ranges too), with at least the threshold's share of their probability.
            allowed = [(name, p) for name, p in cluster["candidates"]  # type: ignore[attr-defined]
                       if name == "clutter" or ((name not in ranges or _fits(size, ranges[name]))
                                                and _seat_fits(name, size))]
            assert allowed[0] == (category, choice["confidence"]), (allowed, choice)
            assert choice["confidence"] >= threshold * sum(p for _, p in allowed) - 1e-9
            if category in ranges:
                assert _fits(size, ranges[category]), (category, size, ranges[category])
            assert _seat_fits(category, size), (category, size)
            assert LIMITS["low"] <= size["top"] <= LIMITS["top"] and size["width"] <= LIMITS["width"]
            assert not _slab(size)

    check()


def test_evaluate_goes_through_the_same_choice_and_counts_its_reasons() -> None:
    from qsn3d.server.evaluation import evaluate, report

    result = evaluate(scenes=4, seed=2, progress=False)
    assert sum(result["rejected_reasons"].values()) == result["rejected_clusters"]
    assert set(result["rejected_reasons"]) <= {"clutter", "unsure", "implausible size", "too tall", "too low",
                                               "too wide", "wall piece"}
    assert "clusters set aside: " in report(result)
