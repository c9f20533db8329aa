"""A model with a fallback stage (perception/classifier.py, "A fallback stage"): one file holding both stages,
perception reading both, and the knowledge base's choice between them (kb/plausibility.pl, cascade_choice/6)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from qsn3d.perception.classifier import (
    DESCRIPTOR_LENGTH,
    FALLBACK_PREFIX,
    GEOMETRY_LENGTH,
    CategoryClassifier,
    ModelFormatError,
)
from qsn3d.perception.features import FeatureSettings

ROOT = Path(__file__).resolve().parent.parent
BUNDLED = ROOT / "models" / "qsn3d-synthetic.npz"
LIVING_ROOM = ROOT / "scenes" / "living-room.pcd"


def small(**settings: object) -> CategoryClassifier:
    return CategoryClassifier(C_grid=(1.0, 10.0), gamma_grid=(1e-3, 3e-3), cv=3, **settings)  # type: ignore[arg-type]


@pytest.fixture(scope="module")
def stages() -> tuple[CategoryClassifier, CategoryClassifier, np.ndarray, np.ndarray]:
    """A first stage of two toy categories and a fallback trained on its views and those of a third, some
    without colour; and rows to ask both (coloured and colourless)."""
    rng = np.random.default_rng(0)
    first_x = np.abs(np.vstack([rng.normal(1.0, 0.2, (20, DESCRIPTOR_LENGTH)),
                                rng.normal(3.0, 0.2, (20, DESCRIPTOR_LENGTH))]))
    first_y = np.array(["stool"] * 20 + ["rubbishBin"] * 20)
    own = np.abs(rng.normal(2.0, 0.2, (15, DESCRIPTOR_LENGTH)))
    own[::3, GEOMETRY_LENGTH:] = np.nan
    first = small().fit(first_x, first_y)
    fallback = small(threshold=0.6).fit(np.vstack([own[:7], first_x, own[7:]]),
                                        np.concatenate([["sofa"] * 7, first_y, ["sofa"] * 8]))
    asked = np.abs(rng.normal(2.0, 0.8, (12, DESCRIPTOR_LENGTH)))
    colourless = asked.copy()
    colourless[:, GEOMETRY_LENGTH:] = np.nan
    return first, fallback, asked, colourless


def test_a_fallback_stage_is_saved_in_the_same_file_and_loads_as_it_was(
        tmp_path: Path, stages: tuple[CategoryClassifier, CategoryClassifier, np.ndarray, np.ndarray]) -> None:
    first, fallback, asked, colourless = stages
    path = tmp_path / "cascade.npz"
    both = CategoryClassifier.load(_saved(first, tmp_path / "first.npz")).with_fallback(fallback)
    both.save(path)
    with np.load(path, allow_pickle=False) as archive:  # no pickle, the fallback's entries prefixed
        settings = json.loads(str(archive["settings"][()]))
        inner = json.loads(str(archive[f"{FALLBACK_PREFIX}settings"][()]))
        shared, own = archive[f"{FALLBACK_PREFIX}shared"], archive[f"{FALLBACK_PREFIX}features"]
        assert f"{FALLBACK_PREFIX}colour_svc.dual_coef" in archive.files
        assert f"{FALLBACK_PREFIX}categories" in archive.files
    assert settings["format_version"] == 4 and settings["fallback"] == ["rubbishBin", "sofa", "stool"]
    assert inner["threshold"] == 0.6 and "fallback" not in inner
    # The first stage's 40 views are stored once: the fallback's 15 own rows are all it keeps of its own.
    assert len(shared) == 55 and (shared >= 0).sum() == 40 and own.shape == (15, DESCRIPTOR_LENGTH)
    assert list(shared[7:47]) == list(range(40))
    loaded = CategoryClassifier.load(path)
    assert loaded.fallback is not None and loaded.fallback.fallback is None
    assert loaded.fallback.threshold == 0.6 and list(loaded.fallback.classes_) == ["rubbishBin", "sofa", "stool"]
    np.testing.assert_array_equal(loaded.fallback.training_features_, fallback.training_features_)
    for rows in (asked, colourless):
        np.testing.assert_allclose(loaded.fallback.predict_proba(rows), fallback.predict_proba(rows), rtol=0,
                                   atol=1e-9)
        np.testing.assert_array_equal(loaded.predict_proba(rows), first.predict_proba(rows))
    assert loaded.fallback.category_info == fallback.category_info
    assert "sofa" in loaded.fallback.category_info and "sofa" not in loaded.category_info
    summary = loaded.describe()
    assert summary["fallback"]["classes"] == ["rubbishBin", "sofa", "stool"]
    assert summary["fallback"]["views"] == {"rubbishBin": 20, "sofa": 15, "stool": 20}
    assert CategoryClassifier.load(path, threshold=0.9).fallback.threshold == 0.6  # the first stage's only
    # Converted again, the file is the same.
    again = tmp_path / "again.npz"
    CategoryClassifier.convert(path, again)
    assert again.read_bytes() == path.read_bytes()


def _saved(model: CategoryClassifier, path: Path) -> Path:
    model.save(path)
    return path


def test_older_files_and_files_without_one_load_without_a_fallback_stage(
        tmp_path: Path, stages: tuple[CategoryClassifier, CategoryClassifier, np.ndarray, np.ndarray]) -> None:
    first, _, asked, _ = stages
    path = _saved(first, tmp_path / "first.npz")
    assert CategoryClassifier.load(path).fallback is None
    # The same file as format version 3 wrote it (no fallback stage, no "fallback" setting).
    with np.load(path, allow_pickle=False) as archive:
        entries = {name: archive[name] for name in archive.files}
    settings = json.loads(str(entries["settings"][()]))
    settings["format_version"] = 3
    old = tmp_path / "version3.npz"
    with open(old, "wb") as out:
        np.savez_compressed(out, **(entries | {"settings": np.asarray(json.dumps(settings))}))
    loaded = CategoryClassifier.load(old)
    assert loaded.fallback is None and loaded.notes_ == [] and loaded.describe()["fallback"] is None
    np.testing.assert_array_equal(loaded.predict_proba(asked), first.predict_proba(asked))


def test_a_fallback_stage_must_describe_clusters_alike_and_have_none_of_its_own(
        stages: tuple[CategoryClassifier, CategoryClassifier, np.ndarray, np.ndarray]) -> None:
    first, fallback, _, _ = stages
    rng = np.random.default_rng(1)
    X = np.abs(rng.normal(1.0, 0.5, (12, DESCRIPTOR_LENGTH)))
    y = ["stool", "sofa"] * 6
    other_features = small(feature_settings=FeatureSettings(normal_radius=0.06)).fit(X, y)
    other_voxel = small(voxel=0.01).fit(X, y)
    for wrong in (other_features, other_voxel):
        with pytest.raises(ValueError, match="other feature settings or voxel"):
            _copy(first).with_fallback(wrong)
    nested = _copy(fallback).with_fallback(_copy(first))
    with pytest.raises(ValueError, match="fallback stage of its own"):
        _copy(first).with_fallback(nested)
    model = _copy(first)
    with pytest.raises(ValueError, match="fallback stage of its own"):
        model.with_fallback(model)
    with pytest.raises(TypeError):
        model.with_fallback("models/qsn3d-synthetic.npz")  # type: ignore[arg-type]


def _copy(model: CategoryClassifier) -> CategoryClassifier:
    import copy

    return copy.copy(model)


def test_damaged_fallback_entries_are_refused(
        tmp_path: Path, stages: tuple[CategoryClassifier, CategoryClassifier, np.ndarray, np.ndarray]) -> None:
    first, fallback, _, _ = stages
    path = tmp_path / "cascade.npz"
    _copy(first).with_fallback(fallback).save(path)
    with np.load(path, allow_pickle=False) as archive:
        entries = {name: archive[name] for name in archive.files}

    def written(**changed: np.ndarray) -> Path:
        out = tmp_path / "damaged.npz"
        with open(out, "wb") as handle:
            np.savez_compressed(handle, **(entries | changed))
        return out

    shared = entries[f"{FALLBACK_PREFIX}shared"].copy()
    shared[shared >= 0] += 100  # rows the first stage does not have
    with pytest.raises(ModelFormatError, match="fallback stage"):
        CategoryClassifier.load(written(**{f"{FALLBACK_PREFIX}shared": shared}))
    with pytest.raises(ModelFormatError, match="fallback stage"):
        CategoryClassifier.load(written(**{f"{FALLBACK_PREFIX}features": entries[f"{FALLBACK_PREFIX}features"][1:]}))
    settings = json.loads(str(entries["settings"][()]))
    settings["format_version"] = 3
    with pytest.raises(ModelFormatError, match="version 3"):
        CategoryClassifier.load(written(settings=np.asarray(json.dumps(settings))))


def test_the_bundled_model_carries_a_fallback_stage_of_the_furniture_of_ordinary_rooms() -> None:
    from qsn3d.perception.synth import CATEGORIES, ROOM_CATEGORIES

    model = CategoryClassifier.load(BUNDLED)
    assert set(model.classes_) == set(CATEGORIES) | {"clutter"}  # the paper's seven: the first stage
    assert model.fallback is not None
    assert set(model.fallback.classes_) == set(CATEGORIES) | set(ROOM_CATEGORIES) | {"clutter"}
    assert model.fallback.settings == model.settings and model.fallback.voxel == model.voxel
    with np.load(BUNDLED, allow_pickle=False) as archive:
        shared = archive[f"{FALLBACK_PREFIX}shared"]
    assert (shared >= 0).sum() == len(model.training_labels_)  # trained --with-bundled: the first's views, once
    assert all(isinstance(model.fallback.category_info[c].get("size"), dict) for c in model.fallback.classes_
               if c != "clutter")


def test_perception_reads_both_stages_in_one_pass() -> None:
    """Each described cluster's fallback candidates are the fallback stage's probabilities of its descriptor;
    a model without a fallback stage gives none, and the paper's rule ignores them."""
    from qsn3d.perception.capture import paper_choices, perceive_capture

    model = CategoryClassifier.load(BUNDLED)
    perceived = perceive_capture(LIVING_ROOM, model)
    described = [(reading, cluster) for reading, cluster in zip(perceived.readings, perceived.clusters, strict=True)
                 if reading.candidates]
    assert len(described) >= 3
    assert model.fallback is not None
    for reading, cluster in described:
        vector = model.cluster_descriptor(cluster.points, colours=cluster.colours)
        expected = model.fallback.predict_proba(vector[None, :])[0]
        got = dict(reading.fallback_candidates)
        assert list(got) == sorted(got, key=lambda name: -got[name])
        assert set(got) == set(model.fallback.classes_)
        for name, probability in zip(model.fallback.classes_, expected, strict=True):
            assert got[str(name)] == pytest.approx(probability, abs=1e-9)
    alone = CategoryClassifier.load(BUNDLED).with_fallback(None)
    plain = perceive_capture(LIVING_ROOM, alone)
    assert all(reading.fallback_candidates == () for reading in plain.readings)
    assert [r.candidates for r in plain.readings] == [r.candidates for r in perceived.readings]
    assert paper_choices(perceived.readings, model.threshold) == paper_choices(plain.readings, model.threshold)


def test_the_knowledge_base_chooses_with_both_stages_ranges() -> None:
    from qsn3d.kb import api
    from qsn3d.perception.capture import ClusterReading
    from qsn3d.server.capture import choose

    model = CategoryClassifier.load(BUNDLED)
    assert model.fallback is not None

    def reading(candidates: list[tuple[str, float]], fallback: list[tuple[str, float]], height: float,
                width: float, depth: float, top: float, length: float | None = None) -> ClusterReading:
        return ClusterReading(tuple(candidates), {"height": height, "width": width, "depth": depth, "top": top},
                              [0.0, 0.0, 2.0], [length or width, top, depth], 1000, tuple(fallback))

    sofa = [("sofa", 0.6), ("bed", 0.3), ("clutter", 0.1)]
    readings = [
        reading([("armChair", 0.8), ("clutter", 0.2)], sofa, 0.8, 1.9, 0.9, 0.85),  # too wide an armchair
        # background to the first stage, a sofa to the fallback: a category the first stage does not know
        reading([("clutter", 0.7), ("armChair", 0.3)], sofa, 0.8, 1.9, 0.9, 0.85),
        # background to the first stage, an armchair to the fallback: the first stage knows armchairs
        reading([("clutter", 0.7), ("armChair", 0.3)], [("armChair", 0.8), ("clutter", 0.2)], 0.8, 0.9, 0.8, 0.85),
        reading([("officeChair", 0.9), ("clutter", 0.1)], sofa, 0.9, 0.6, 0.5, 0.95),  # the first stage's object
        # 1.36 m long: no seat by either stage, whatever their ranges
        reading([("armChair", 0.83), ("clutter", 0.17)], [("armChair", 0.6), ("clutter", 0.4)],
                0.37, 1.2, 0.29, 0.68, 1.36),
        reading([("armChair", 0.8), ("clutter", 0.2)], [], 0.8, 1.9, 0.9, 0.85),  # no fallback candidates
    ]
    choices = choose(readings, model.threshold, model)
    assert choices == [("sofa", 0.6, "implausible size for armChair: 1.90 m wide"), ("sofa", 0.6, "clutter"),
                       (None, 0.0, "clutter"), ("officeChair", 0.9, None),
                       (None, 0.0, "implausible size for armChair: 1.36 m long (no seat is longer than 1.30 m)"),
                       (None, 0.0, "implausible size for armChair: 1.90 m wide")]
    assert api.category_size_ranges() == {c: info["size"] for c, info in model.category_info.items()}
    assert api.fallback_size_ranges() == {c: info["size"] for c, info in model.fallback.category_info.items()
                                          if "size" in info}
    alone = CategoryClassifier.load(BUNDLED).with_fallback(None)
    assert choose(readings[:1], alone.threshold, alone) == [(None, 0.0, "implausible size for armChair: 1.90 m wide")]
    assert api.fallback_size_ranges() == {}


def test_a_model_taught_with_the_bundled_views_carries_the_bundled_fallback_stage(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """``qsn3d train --with-bundled`` (issue 16) keeps the bundled model's fallback stage; without the bundled
    views, a taught model has none."""
    from qsn3d.perception.training import render_views
    from qsn3d.server.cli import main

    views = tmp_path / "views"
    render_views(views, 4, seed=5, categories=["stool", "rubbishBin"], progress=False)
    (views / "stool").rename(views / "footstool")
    quick = ["--cv", "2", "--augment", "0", "--C-grid", "10", "--gamma-grid", "0.001"]
    alone, both = tmp_path / "alone.npz", tmp_path / "both.npz"
    assert main(["train", str(views), "-o", str(alone), *quick]) == 0
    assert CategoryClassifier.load(alone).fallback is None
    assert main(["train", str(views), "-o", str(both), "--with-bundled", *quick]) == 0
    out = capsys.readouterr().out
    bundled = CategoryClassifier.load(BUNDLED)
    taught = CategoryClassifier.load(both)
    assert "footstool" in taught.classes_ and taught.fallback is not None and bundled.fallback is not None
    assert list(taught.fallback.classes_) == list(bundled.fallback.classes_)
    rows = bundled.fallback.training_features_[::50]
    np.testing.assert_array_equal(taught.fallback.predict_proba(rows), bundled.fallback.predict_proba(rows))
    assert "fallback stage (the bundled model's" in out


REAL = ROOT.parent / "shared" / "reference" / "real"
ESANET = "esanet_kinect2_sofa_coffeetable_depth.png"


@pytest.mark.skipif(not (REAL / ESANET).exists(), reason="the real captures of ../shared/reference/real")
def test_a_sofa_the_first_stage_calls_background_is_described_as_a_sofa() -> None:
    # ESANet's corner sofa: the first stage (the paper's seven) calls it background; the fallback stage knows
    # sofas. Described end to end: a sofa where the annotation puts one, said to come from the fallback.
    from qsn3d.server.capture import camera_to_floor, describe

    annotation = json.loads((ROOT / "tests" / "fixtures" / "real" / f"{ESANET}.json").read_text())
    sofa = next(piece for piece in annotation["furniture"] if piece["category"] == "sofa")
    transform = camera_to_floor(REAL / ESANET)
    where = transform @ np.array([*sofa["point"], 1.0])
    described = describe(REAL / ESANET, details=True)
    sofas = [o for o in described["objects"] if o["category"] == "sofa"]
    assert len(sofas) == 1, described["objects"]
    assert np.hypot(sofas[0]["centre"][0] - where[0], sofas[0]["centre"][2] - where[2]) < 0.5
    said = f"{sofas[0]['id']}: sofa ({sofas[0]['confidence']:.2f}) by the model's fallback stage; " \
           "the first stage set it aside: clutter"
    assert said in described["notes"], described["notes"]
