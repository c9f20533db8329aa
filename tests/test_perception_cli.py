"""The perception commands: synth, features, render-views + train, bench, evaluate (tiny runs)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from qsn3d.server.cli import main

from tests.support import needs_reference

ROOT = Path(__file__).resolve().parent.parent
LAYOUT = ROOT / "scenes" / "layouts" / "living-room.layout.json"
PCL = ROOT.parent / "shared" / "reference" / "pcl"


def run(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    status = main(list(args))
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def test_all_commands_registered() -> None:
    from qsn3d.server.cli import build_parser

    commands = build_parser()._subparsers._group_actions[0].choices  # type: ignore[union-attr]
    assert {"describe", "features", "train", "render-views", "synth", "evaluate", "bench"} <= set(commands)


def test_synth_then_describe(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from qsn3d.perception.cloud_io import read_cloud

    cloud, truth = tmp_path / "scene.pcd", tmp_path / "truth.json"
    status, _, err = run(capsys, "synth", str(LAYOUT), "-o", str(cloud), "--truth", str(truth))
    assert status == 0, err
    read = read_cloud(cloud)
    assert (read.width, read.height) == (640, 480)
    assert read.colours is not None and read.colours.max() > 0  # the RGB half of the frame
    assert len(json.loads(truth.read_text())["objects"]) == 4
    status, out, _ = run(capsys, "describe", str(cloud), "--format", "json")
    assert status == 0 and json.loads(out)["objects"]


@needs_reference(PCL)
def test_features_uses_file_normals(capsys: pytest.CaptureFixture[str]) -> None:
    status, out, _ = run(capsys, "features", str(PCL / "chair-pcl-normals.pcd"), "--json")
    assert status == 0
    result = json.loads(out)
    assert len(result["vfh"]) == 308 and len(result["grsd"]) == 21
    reference = json.loads((PCL / "chair-pcl.json").read_text())
    assert result["grsd"] == pytest.approx(reference["grsd"])
    assert result["vfh"] == pytest.approx(reference["vfh"], abs=1e-3)
    status, out, _ = run(capsys, "features", str(PCL / "chair.pcd"))  # normals estimated
    assert status == 0 and len(json.loads(out)["vfh"]) == 308


def test_render_views_and_train(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    views, model = tmp_path / "views", tmp_path / "model.npz"
    from qsn3d.perception.training import render_views

    render_views(views, 3, seed=3, categories=["stool", "rubbishBin"], progress=False)
    assert len(list((views / "stool").glob("view_*.pcd"))) == 3
    status, out, err = run(capsys, "train", str(views), "-o", str(model), "--cv", "3")
    assert status == 0, err
    assert "cross-validated accuracy" in out and "confusion matrix" in out and model.exists()
    status, _, err = run(capsys, "train", str(tmp_path / "nothing"), "-o", str(model))
    assert status == 2 and "no such directory" in err
    status, _, err = run(capsys, "train", "-o", str(model))
    assert status == 2 and "needs DIR" in err


def test_train_convert_rewrites_an_old_model_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A version 2 model file (the training set, no fitted SVCs) loads with a note; --convert stores its
    SVCs, and describe answers the same with either."""
    import numpy as np

    bundled = ROOT / "models" / "qsn3d-synthetic.npz"
    old, new = tmp_path / "old.npz", tmp_path / "new.npz"
    with np.load(bundled, allow_pickle=False) as archive:
        settings = json.loads(str(archive["settings"][()]))
        settings["format_version"] = 2
        with open(old, "wb") as out:
            np.savez_compressed(out, features=archive["features"], labels=archive["labels"],
                                settings=np.asarray(json.dumps(settings)))
    status, old_out, err = run(capsys, "describe", str(LAYOUT), "--model", str(old), "--format", "json")
    assert status == 0 and "qsn3d train --convert" in err
    status, out, err = run(capsys, "train", "--convert", str(old), "-o", str(new))
    from qsn3d.perception.classifier import FORMAT_VERSION

    assert status == 0 and f"format version {FORMAT_VERSION}" in out, err  # the present one
    status, new_out, err = run(capsys, "describe", str(LAYOUT), "--model", str(new), "--format", "json")
    assert status == 0 and "convert" not in err
    assert json.loads(new_out) == json.loads(old_out)
    status, _, err = run(capsys, "train", str(tmp_path), "--convert", str(old), "-o", str(new))
    assert status == 2 and "no DIR" in err


def test_render_views_command(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    status, out, _ = run(capsys, "render-views", str(tmp_path), "--per-category", "1", "--seed", "9")
    assert status == 0 and len(list(tmp_path.glob("*/view_000.pcd"))) == 7


def test_bench_json(capsys: pytest.CaptureFixture[str]) -> None:
    status, out, _ = run(capsys, "bench", str(LAYOUT), "--repeat", "1", "--json")
    assert status == 0
    result = json.loads(out)
    assert result["repeat"] == 1 and result["points"] == 640 * 480
    assert {"read", "floor", "clusters", "classify", "facts", "narratives"} <= set(result["stages_ms"])
    assert set(result["total_ms"]) == {"min", "median", "max"}


def test_bench_frames_live_loop(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """--frames: a folder of captures (each once) or one capture repeated, the model loaded once."""
    (tmp_path / "a.layout.json").write_text(LAYOUT.read_text())
    (tmp_path / "b.layout.json").write_text(LAYOUT.read_text())
    (tmp_path / "truth.json").write_text("{}")  # not a capture: left out
    status, out, err = run(capsys, "bench", "--frames", str(tmp_path), "--json")
    assert status == 0, err
    loop = json.loads(out)
    assert loop["frames"] == 2 and loop["distinct_files"] == 2 and loop["frames_per_second"] > 0
    assert {"read", "classify", "narratives"} <= set(loop["stages_ms"]) and set(loop["frame_ms"]) == {
        "min", "median", "max"}
    status, out, _ = run(capsys, "bench", "--frames", str(LAYOUT), "--repeat", "2")
    assert status == 0 and "2 frames (1 files)" in out and "frames per second" in out
    status, _, err = run(capsys, "bench", str(LAYOUT), "--frames", str(tmp_path))
    assert status == 2 and "one of the two" in err
    status, _, err = run(capsys, "bench", "--frames", str(tmp_path / "nothing"))
    assert status == 2 and "no such directory" in err


# A held-out seed: the model, its features, the clutter class and colour were chosen on seeds 1 and 5, and
# the published figures are seeds 1, 2 and 3 (models/README.md); seed 7 was never looked at before this
# floor was set. Its first 6 scenes (23 objects, all visible, about 9 s) measured: category 100 % (23 of
# 23), facing sector 82.6 %, location 100 %, distance 95.7 %. The floors sit a little below, so that a
# change that costs two or more objects (category) or a few facts fails.
HELD_OUT_SEED = "7"
FLOORS = {"category_accuracy": 0.90, "facing_sector_accuracy": 0.70, "location_agreement": 0.90,
          "distance_agreement": 0.85}


def test_evaluate_floor_on_a_held_out_seed(capsys: pytest.CaptureFixture[str]) -> None:
    status, out, _ = run(capsys, "evaluate", "--scenes", "6", "--seed", HELD_OUT_SEED, "--json")
    assert status == 0
    result = json.loads(out)
    assert result["scenes"] == 6 and result["colour"] is True and not result["failures"]
    assert result["objects"] + result["hidden_objects"] == 23
    below = {name: round(result[name], 3) for name, floor in FLOORS.items() if result[name] < floor}
    assert not below, f"below the floor on seed {HELD_OUT_SEED}: {below} (floors {FLOORS})"
    status, out, _ = run(capsys, "evaluate", "--scenes", "1", "--seed", HELD_OUT_SEED, "--json", "--no-colour")
    assert status == 0 and json.loads(out)["colour"] is False


def test_render_scene_views(tmp_path: Path) -> None:
    from qsn3d.perception.cloud_io import read_cloud
    from qsn3d.perception.training import render_scene_views

    written = render_scene_views(tmp_path, 2, seed=4, progress=False)
    assert sum(written.values()) >= 2
    cluster = next(tmp_path.glob("*/scene_*.pcd"))
    assert len(read_cloud(cluster)) >= 100
