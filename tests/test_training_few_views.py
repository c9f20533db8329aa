"""The size ranges of a category taught from a few views of real captures (perception/training.py,
few_view_ranges; issue 16)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from qsn3d.perception.classifier import FEATURE_LENGTH, CategoryClassifier
from qsn3d.perception.training import (
    FEW_VIEW_HEIGHT_MARGIN,
    FEW_VIEW_WIDTH_MARGIN,
    FEW_VIEWS,
    few_view_ranges,
    render_views,
    train_directory,
)


def fits(size: dict[str, float], ranges: dict[str, list[float]]) -> bool:
    return all(low <= size[measure] <= high for measure, (low, high) in ranges.items())


def test_a_taller_view_and_a_view_from_the_side_fit() -> None:
    # Two views of an armchair as f1 and f3 showed it: (height, width, depth).
    shapes = np.array([[1.18, 0.57, 0.33], [1.24, 0.80, 0.72]])
    learnt = {"height": [0.52, 1.40], "width": [0.23, 0.90], "depth": [0.12, 0.80], "top": [0.52, 1.40]}
    ranges = few_view_ranges(shapes, learnt)
    tallest, widest = 1.24, 0.80
    assert ranges["height"] == ranges["top"] == [0.52, round(tallest * (1 + FEW_VIEW_HEIGHT_MARGIN) + 0.03, 3)]
    assert ranges["width"][1] == ranges["depth"][1] == round(widest * (1 + FEW_VIEW_WIDTH_MARGIN) + 0.03, 3)
    assert [ranges[m][0] for m in ("width", "depth")] == [0.23, 0.12]      # the low ends are the classifier's
    # Another view 1.3 times as tall, seen from the side (its depth the views' width and then some): it fits.
    assert fits({"height": 1.3 * tallest, "width": 0.6, "depth": 1.3 * widest, "top": 1.3 * tallest}, ranges)
    # Twice as tall or twice as wide as any view: it does not.
    assert not fits({"height": 2 * tallest, "width": 0.6, "depth": 0.3, "top": 2 * tallest}, ranges)
    assert not fits({"height": 1.0, "width": 2 * widest, "depth": 0.3, "top": 1.0}, ranges)


def test_ranges_are_never_narrowed_and_nothing_without_views() -> None:
    learnt = {"height": [0.1, 3.0], "width": [0.1, 3.0], "depth": [0.1, 3.0], "top": [0.1, 3.0]}
    assert few_view_ranges(np.array([[1.0, 0.5, 0.2]]), learnt) == learnt
    assert few_view_ranges(np.zeros((0, 3)), learnt) == learnt
    assert few_view_ranges(np.array([[np.nan, 0.5, 0.2]]), learnt) == learnt


@pytest.fixture(scope="module")
def rendered(tmp_path_factory: pytest.TempPathFactory) -> Path:
    directory = tmp_path_factory.mktemp("few") / "views"
    render_views(directory, per_category=3, categories=["stool", "officeChair"], progress=False)
    render_views(directory / "more", per_category=FEW_VIEWS, categories=["rubbishBin"], progress=False)
    (directory / "more" / "rubbishBin").rename(directory / "rubbishBin")
    (directory / "more").rmdir()
    return directory


def test_train_widens_only_the_categories_of_few_views(rendered: Path) -> None:
    model = train_directory(rendered, None, CategoryClassifier(C_grid=(10.0,), gamma_grid=(1e-3,), cv=2),
                            progress=False, augment_to=0)
    plain = CategoryClassifier(C_grid=(10.0,), gamma_grid=(1e-3,), cv=2).fit(
        model.training_features_, model.training_labels_)
    shapes = model.training_features_[:, FEATURE_LENGTH:FEATURE_LENGTH + 3]
    labels = np.asarray(model.training_labels_)
    for name in ("stool", "officeChair"):                       # 3 views each: widened
        size = model.category_info[name]["size"]
        assert size == few_view_ranges(shapes[labels == name], plain.category_info[name]["size"])
        assert size["height"][1] > plain.category_info[name]["size"]["height"][1]
    # FEW_VIEWS views: the classifier's own ranges.
    assert model.category_info["rubbishBin"]["size"] == plain.category_info["rubbishBin"]["size"]
