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
