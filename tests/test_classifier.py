"""CategoryClassifier: grid search, confidence and rejection, and a model file that is not a pickle."""

from __future__ import annotations

import json
import zipfile
from pathlib import Path

import numpy as np
import pytest
from qsn3d.perception.classifier import (
    COLOUR_LENGTH,
    DESCRIPTOR_LENGTH,
    GEOMETRY_LENGTH,
    CategoryClassifier,
    ModelFormatError,
    colour_descriptor,
    shape_descriptor,
)

ROOT = Path(__file__).resolve().parent.parent
BUNDLED = ROOT / "models" / "qsn3d-synthetic.npz"


@pytest.fixture(scope="module")
def toy() -> tuple[np.ndarray, np.ndarray]:
    """Two well separated synthetic 'categories' of descriptors (no rendering: fast)."""
    rng = np.random.default_rng(0)
    first = np.abs(rng.normal(1.0, 0.2, size=(20, DESCRIPTOR_LENGTH)))
    second = np.abs(rng.normal(3.0, 0.2, size=(20, DESCRIPTOR_LENGTH)))
    return np.vstack([first, second]), np.array(["stool"] * 20 + ["rubbishBin"] * 20)


def small(threshold: float = 0.5) -> CategoryClassifier:
    return CategoryClassifier(C_grid=(1.0, 10.0), gamma_grid=(1e-3, 3e-3), cv=3, threshold=threshold)


def test_fit_predict_confidence(toy: tuple[np.ndarray, np.ndarray]) -> None:
    X, y = toy
    model = small().fit(X, y)
    assert model.C_ in (1.0, 10.0) and model.gamma_ in (1e-3, 3e-3)
    assert model.cv_accuracy_ == 1.0
    labels, confidences = model.predict_with_confidence(X)
    assert list(labels) == list(y)
    assert ((confidences > 0.5) & (confidences <= 1.0)).all()


def test_rejection_below_threshold(toy: tuple[np.ndarray, np.ndarray]) -> None:
    X, y = toy
    model = small(threshold=0.999).fit(X, y)
    labels, confidences = model.predict_with_confidence((X[:1] + X[-1:]) / 2)  # half-way: unsure
    assert labels[0] is None and confidences[0] < 0.999
    assert model.predict((X[:1] + X[-1:]) / 2)[0] in ("stool", "rubbishBin")


def test_save_load_roundtrip_without_pickle(tmp_path: Path, toy: tuple[np.ndarray, np.ndarray]) -> None:
    X, y = toy
    model = small(threshold=0.4).fit(X, y)
    path = tmp_path / "model.npz"
    model.save(path)
    with np.load(path, allow_pickle=False) as archive:  # no object arrays anywhere
        settings = json.loads(str(archive["settings"][()]))
        assert archive["features"].dtype == np.float32 and archive["features"].shape == X.shape
        svc_keys = {name for name in archive.files if "." in name}
    assert settings["format"] == "qsn3d-category-model" and settings["format_version"] == 4
    assert {f"{svc}.{key}" for svc in ("colour_svc", "geometry_svc") for key in ("support", "dual_coef",
            "intercept", "sigmoid_a", "sigmoid_b", "n_support", "gamma")} <= svc_keys
    assert settings["colour"] is True and settings["descriptor"]["colour"] == COLOUR_LENGTH
    assert settings["C"] == model.C_ and settings["threshold"] == 0.4
    assert "normal_radius" in settings["feature_settings"]
    loaded = CategoryClassifier.load(path)
    assert loaded.threshold == 0.4 and loaded.C_ == model.C_ and loaded.gamma_ == model.gamma_
    assert loaded.notes_ == []
    np.testing.assert_array_equal(loaded.predict_proba(X), model.predict_proba(X))  # the same arrays, bit for bit
    np.testing.assert_array_equal(loaded.predict_proba(_colourless(X)), model.predict_proba(_colourless(X)))
    assert CategoryClassifier.load(path, threshold=0.9).threshold == 0.9


def test_load_rejects_other_files(tmp_path: Path) -> None:
    text = tmp_path / "model.npz"
    text.write_text("not a model")
    with pytest.raises(ModelFormatError):
        CategoryClassifier.load(text)
    with pytest.raises(ModelFormatError):
        CategoryClassifier.load(tmp_path / "missing.npz")
    other = tmp_path / "other.npz"
    np.savez(other, features=np.zeros((2, 3)))
    with pytest.raises(ModelFormatError):
        CategoryClassifier.load(other)


def test_bad_training_sets() -> None:
    with pytest.raises(ValueError):
        small().fit(np.zeros((4, 10)), ["a", "a", "b", "b"])
    with pytest.raises(ValueError):
        small().fit(np.zeros((4, DESCRIPTOR_LENGTH)), ["a"] * 4)


def test_shape_descriptor_knows_up() -> None:
    """A tall thin column and a low wide slab differ in height and footprint (floor frame, y down)."""
    rng = np.random.default_rng(0)
    column = rng.uniform([-0.05, -1.0, 1.95], [0.05, 0.0, 2.05], size=(2000, 3))
    slab = rng.uniform([-0.5, -0.1, 1.5], [0.5, 0.0, 2.5], size=(2000, 3))
    tall, flat = shape_descriptor(column), shape_descriptor(slab)
    assert tall[0] == pytest.approx(1.0, abs=0.02) and flat[0] == pytest.approx(0.1, abs=0.02)
    assert flat[1] > 0.9 and tall[1] < 0.12
    assert tall[3:13].sum() == pytest.approx(1.0, abs=0.01)


def test_bundled_model_is_small_and_loads() -> None:
    # 1.4 MB for the first stage, 1.2 MB more for its fallback stage (its views not in the first's).
    assert BUNDLED.stat().st_size < 3_000_000
    assert zipfile.is_zipfile(BUNDLED)
    model = CategoryClassifier.load(BUNDLED)
    from qsn3d.perception.synth import CATEGORIES

    assert set(CATEGORIES) <= set(model.classes_) <= set(CATEGORIES) | {"clutter"}
    assert model.cv_accuracy_ > 0.8


def test_classify_a_rendered_cluster() -> None:
    from qsn3d.perception import synth

    model = CategoryClassifier.load(BUNDLED)
    (view,) = synth.render_training_views("rubbishBin", 1, seed=2**31 + 5)  # not a training seed
    points = view.points @ view.camera.camera_to_floor[:3, :3].T
    answer = model.classify_cluster(points)
    assert answer is None or answer[0] in synth.CATEGORIES


def test_clutter_class_is_rejected(toy: tuple[np.ndarray, np.ndarray]) -> None:
    X, y = toy
    labels = np.where(y == "rubbishBin", "clutter", y)
    model = small(threshold=0.0).fit(X, labels)
    predicted, _ = model.predict_with_confidence(X)
    assert all(p is None for p in predicted[20:]) and list(predicted[:20]) == ["stool"] * 20
    assert model.predict(X[20:21])[0] == "clutter"


def _colourless(X: np.ndarray) -> np.ndarray:
    out = np.array(X, dtype=float)
    out[:, GEOMETRY_LENGTH:] = np.nan
    return out


def test_colour_descriptor_tells_white_from_wood_and_is_nan_without_colour() -> None:
    rng = np.random.default_rng(1)
    white = np.clip(rng.normal(235, 6, size=(500, 3)), 0, 255).astype(np.uint8)
    wood = np.clip(rng.normal([150, 100, 55], 6, size=(500, 3)), 0, 255).astype(np.uint8)
    w, b = colour_descriptor(white), colour_descriptor(wood)
    hues, saturations, values = slice(0, 12), slice(12, 17), slice(17, 22)
    assert w[hues].sum() < 0.05 and b[hues][:2].sum() > 0.5  # wood: hue about 28 degrees, saturated
    assert w[saturations][0] == pytest.approx(1.0) and b[saturations][:2].sum() == 0.0
    assert w[values][-1] == pytest.approx(1.0) and b[values][-1] == 0.0
    assert w[saturations].sum() == pytest.approx(1.0) and b[values].sum() == pytest.approx(1.0)
    assert np.isnan(colour_descriptor(None)).all() and np.isnan(colour_descriptor(np.zeros((0, 3)))).all()


def test_colourless_rows_go_to_the_geometry_svc(toy: tuple[np.ndarray, np.ndarray]) -> None:
    """A model trained with colour answers clusters without colour from geometry alone, and a model
    trained on colourless views has no colour SVC at all."""
    X, y = toy
    coloured = small().fit(X, y)
    assert coloured.uses_colour
    assert list(coloured.predict(_colourless(X))) == list(y)
    assert list(coloured.predict(X[:, :GEOMETRY_LENGTH])) == list(y)  # geometry-only vectors too
    # Two categories that only colour tells apart: the colour SVC does, the geometry SVC cannot.
    def same_shape(seed: int) -> np.ndarray:
        views = np.abs(np.random.default_rng(seed).normal(1.0, 0.2, size=(40, DESCRIPTOR_LENGTH)))
        views[20:, GEOMETRY_LENGTH:] += 2.0
        return views

    by_colour = small().fit(same_shape(3), y)
    unseen = same_shape(4)
    assert (by_colour.predict(unseen) == y).mean() == 1.0
    assert (by_colour.predict(_colourless(unseen)) == y).mean() < 0.8
    plain = small().fit(_colourless(X), y)
    assert not plain.uses_colour and list(plain.predict(X)) == list(y)


def test_partly_coloured_views_train_both_svcs_and_bad_colour_is_refused(toy: tuple[np.ndarray, np.ndarray],
                                                                        ) -> None:
    X, y = toy
    mixed = X.copy()
    mixed[::2, GEOMETRY_LENGTH:] = np.nan  # half of the views without colour
    model = small().fit(mixed, y)
    assert model.uses_colour and list(model.predict(mixed)) == list(y)
    broken = X.copy()
    broken[0, GEOMETRY_LENGTH] = np.nan  # one colour column missing: neither coloured nor colourless
    with pytest.raises(ValueError, match="partly NaN"):
        small().fit(broken, y)
    only_one = _colourless(X)
    only_one[:3, GEOMETRY_LENGTH:] = X[:3, GEOMETRY_LENGTH:]  # colour for 3 stools, no rubbish bin: no colour SVC
    assert not small().fit(only_one, y).uses_colour


def test_version_1_model_files_load_without_colour(tmp_path: Path, toy: tuple[np.ndarray, np.ndarray]) -> None:
    X, y = toy
    path = tmp_path / "new.npz"
    small().fit(_colourless(X), y).save(path)
    with np.load(path, allow_pickle=False) as archive:
        settings = json.loads(str(archive["settings"][()]))
        features, labels = archive["features"][:, :GEOMETRY_LENGTH], archive["labels"]
    for key in ("geometry_C", "geometry_gamma", "colour", "colour_weight", "geometry_cv_accuracy"):
        settings.pop(key)
    settings["format_version"] = 1
    old = tmp_path / "old.npz"
    with open(old, "wb") as out:
        np.savez_compressed(out, features=features, labels=labels, settings=np.asarray(json.dumps(settings)))
    loaded = CategoryClassifier.load(old)
    assert not loaded.uses_colour and list(loaded.predict(X)) == list(y)
    settings["format_version"] = 5
    with open(old, "wb") as out:
        np.savez_compressed(out, features=features, labels=labels, settings=np.asarray(json.dumps(settings)))
    with pytest.raises(ModelFormatError, match="version 5"):
        CategoryClassifier.load(old)


def test_bundled_model_uses_colour_and_tells_the_chairs_apart() -> None:
    """The two chairs the paper names by their material: rendered views with colour (seeds evaluation
    uses, never training's) are told apart."""
    from qsn3d.perception import synth

    model = CategoryClassifier.load(BUNDLED)
    assert model.uses_colour
    right = 0
    for index, category in enumerate(["white-chair", "wooden-chair"] * 5):
        (view,) = synth.render_training_views(category, 1, seed=2**31 + 100 + index)
        points = view.points @ view.camera.camera_to_floor[:3, :3].T
        answer = model.classify_cluster(points, colours=view.colours)
        right += answer is not None and answer[0] == category
    assert right >= 9


def _version_2_copy(path: Path, old: Path) -> None:
    """``path`` (a model file) as the version 2 format wrote it: the training set and settings, no SVCs."""
    with np.load(path, allow_pickle=False) as archive:
        settings = json.loads(str(archive["settings"][()]))
        features, labels = archive["features"], archive["labels"]
    settings["format_version"] = 2
    with open(old, "wb") as out:
        np.savez_compressed(out, features=features, labels=labels, settings=np.asarray(json.dumps(settings)))


def test_version_2_files_are_refitted_with_a_note_and_convert(tmp_path: Path, toy: tuple[np.ndarray, np.ndarray],
                                                              ) -> None:
    X, y = toy
    path, old, new = tmp_path / "model.npz", tmp_path / "old.npz", tmp_path / "converted.npz"
    model = small().fit(X, y)
    model.save(path)
    _version_2_copy(path, old)
    loaded = CategoryClassifier.load(old)
    assert len(loaded.notes_) == 1 and "qsn3d train --convert" in loaded.notes_[0]
    np.testing.assert_array_equal(loaded.predict_proba(X), model.predict_proba(X))
    CategoryClassifier.convert(old, new)
    converted = CategoryClassifier.load(new)
    assert converted.notes_ == []
    for rows in (X, _colourless(X)):
        np.testing.assert_array_equal(converted.predict_proba(rows), model.predict_proba(rows))


def test_damaged_svc_arrays_are_refused(tmp_path: Path, toy: tuple[np.ndarray, np.ndarray]) -> None:
    X, y = toy
    path = tmp_path / "model.npz"
    small().fit(X, y).save(path)
    with np.load(path, allow_pickle=False) as archive:
        arrays = {name: archive[name] for name in archive.files}
    for name, value in (("colour_svc.support", arrays["colour_svc.support"] + 1000),
                        ("geometry_svc.dual_coef", arrays["geometry_svc.dual_coef"][:, :2]),
                        ("colour_svc.sigmoid_a", None)):
        damaged = dict(arrays)
        if value is None:
            del damaged[name]
        else:
            damaged[name] = value
        broken = tmp_path / "broken.npz"
        with open(broken, "wb") as out:
            np.savez(out, **damaged)
        with pytest.raises(ModelFormatError, match="damaged"):
            CategoryClassifier.load(broken)


def _evaluation_descriptors(model: CategoryClassifier) -> np.ndarray:
    """The descriptors of the clusters of the first scenes ``qsn3d evaluate --seed 2`` perceives."""
    from qsn3d.perception import synth
    from qsn3d.perception.ground_truth import TRAINING_SEED_LIMIT, random_layout
    from qsn3d.perception.pipeline import segment

    rng = np.random.default_rng([2, 0x5EED])
    vectors = []
    for index in range(3):
        rendered = synth.render_scene(random_layout(rng), int(rng.integers(TRAINING_SEED_LIMIT, 2**32)))
        for cluster in segment(rendered.points, seed=index, colours=rendered.colours).clusters:
            vectors.append(model.cluster_descriptor(cluster.points, colours=cluster.colours))
    return np.stack(vectors)


def test_the_bundled_model_predicts_as_its_refitted_svcs() -> None:
    """The stored SVCs answer as scikit-learn's SVCs refitted from the file's training set and settings
    (what loading did before format version 3): the same labels, probabilities to 1e-9."""
    from qsn3d.perception.classifier import _has_colour

    model = CategoryClassifier.load(BUNDLED)
    assert model.notes_ == [] and model.uses_colour
    features, labels = model.training_features_, model.training_labels_
    coloured = _has_colour(features)
    refitted = model._pipeline(model.C_, model.gamma_, probability=True, colour=True, labels=labels[coloured])
    refitted.fit(features[coloured], labels[coloured])
    geometry = model._pipeline(model.geometry_C_, model.geometry_gamma_, probability=True, colour=False,
                               labels=labels)
    geometry.fit(features[:, :GEOMETRY_LENGTH], labels)
    clusters = _evaluation_descriptors(model)
    assert len(clusters) >= 8 and _has_colour(clusters).all()
    for stored, sklearn_pipeline, rows in ((model.svc_, refitted, clusters),
                                           (model.geometry_svc(), geometry, clusters[:, :GEOMETRY_LENGTH]),
                                           (model.svc_, refitted, features[coloured][::7])):
        expected = sklearn_pipeline.predict_proba(rows)
        answered = stored.predict_proba(rows)
        np.testing.assert_allclose(answered, expected, rtol=0, atol=1e-9)
        assert (answered.argmax(axis=1) == expected.argmax(axis=1)).all()
        assert (sklearn_pipeline.classes_ == model.classes_).all()


def test_the_geometry_svc_is_fitted_once_when_threads_ask_together(tmp_path: Path,
                                                                   toy: tuple[np.ndarray, np.ndarray],
                                                                   monkeypatch: pytest.MonkeyPatch) -> None:
    """A version 2 file has no stored SVCs: the geometry SVC is fitted when a colourless cluster first
    comes, once."""
    from concurrent.futures import ThreadPoolExecutor

    X, y = toy
    path, old = tmp_path / "model.npz", tmp_path / "old.npz"
    small().fit(X, y).save(path)
    _version_2_copy(path, old)
    model = CategoryClassifier.load(old)
    built = []
    original = model._pipeline

    def counting(*args: object, **kwargs: object) -> object:
        built.append(kwargs.get("colour"))
        return original(*args, **kwargs)

    monkeypatch.setattr(model, "_pipeline", counting)
    with ThreadPoolExecutor(4) as pool:
        answers = list(pool.map(lambda _: list(model.predict(_colourless(X))), range(8)))
    assert built == [False] and all(answer == list(y) for answer in answers)
