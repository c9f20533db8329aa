"""`qsn3d segment CAPTURE... -o DIR`: the clusters of captures, for the user to label (issue 16, part 1)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from qsn3d.perception.cloud_io import read_cloud, write_pcd
from qsn3d.perception.floor import to_frame
from qsn3d.server.cli import main

ROOT = Path(__file__).resolve().parent.parent
LAYOUT = ROOT / "scenes" / "layouts" / "living-room.layout.json"
KEYS = {"file", "capture", "centre", "size", "points", "guess", "confidence", "seat", "back", "camera_to_floor",
        "camera_height"}


def run(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    status = main(list(args))
    captured = capsys.readouterr()
    return status, captured.out, captured.err


@pytest.fixture(scope="module")
def segmented(tmp_path_factory: pytest.TempPathFactory) -> Path:
    directory = tmp_path_factory.mktemp("teach")
    assert main(["segment", str(LAYOUT), "-o", str(directory)]) == 0
    return directory


def test_every_cluster_has_its_cloud_picture_and_entry(segmented: Path) -> None:
    entries = json.loads((segmented / "clusters.json").read_text())
    assert len(entries) >= 4  # the living room's armchair, office chair, stool and bin
    files = sorted(p.name for p in (segmented / "unlabelled").iterdir())
    assert files == sorted([f"living-room-{n}.pcd" for n in range(len(entries))]
                           + [f"living-room-{n}.png" for n in range(len(entries))])
    for number, entry in enumerate(entries):
        assert set(entry) == KEYS
        assert entry["file"] == f"unlabelled/living-room-{number}.pcd" and entry["capture"] == str(LAYOUT)
        assert entry["guess"] is not None and 0.0 <= entry["confidence"] <= 1.0
        cloud = read_cloud(segmented / entry["file"])
        assert len(cloud) == entry["points"] and cloud.colours is not None  # the layout renders colour
        # The points are in the capture's (camera) frame; the listed transform puts them in the floor frame,
        # where the cluster's box (centre, size) holds them.
        floor = to_frame(np.asarray(entry["camera_to_floor"]), cloud.points)
        low = np.asarray(entry["centre"]) - np.asarray(entry["size"]) / 2 - 0.05
        high = np.asarray(entry["centre"]) + np.asarray(entry["size"]) / 2 + 0.05
        assert ((floor[:, [0, 2]] >= low[[0, 2]]) & (floor[:, [0, 2]] <= high[[0, 2]])).all(axis=1).mean() > 0.95
        assert not np.allclose(floor, cloud.points, atol=0.05)  # the camera is pitched: frames differ
        with Image.open(segmented / entry["file"].replace(".pcd", ".png")) as picture:
            assert picture.size == (320, 240) and picture.mode == "RGB"


def test_clusters_are_those_describe_perceives(segmented: Path, capsys: pytest.CaptureFixture[str]) -> None:
    status, out, _ = run(capsys, "describe", str(LAYOUT), "--format", "json")
    assert status == 0
    described = json.loads(out)
    entries = json.loads((segmented / "clusters.json").read_text())
    centres = {tuple(entry["centre"]) for entry in entries}
    assert {tuple(obj["centre"]) for obj in described["objects"]} <= centres
    assert len(entries) == len(described["objects"]) + len(described["rejected"])


def test_segmenting_again_replaces_the_captures_clusters(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "unlabelled").mkdir()
    (tmp_path / "unlabelled" / "living-room-99.pcd").write_text("stale")
    (tmp_path / "unlabelled" / "other-0.pcd").write_text("kept")
    (tmp_path / "clusters.json").write_text(json.dumps([{"file": "unlabelled/other-0.pcd", "capture": "other"}]))
    for _ in range(2):
        status, out, err = run(capsys, "segment", str(LAYOUT), "-o", str(tmp_path))
        assert status == 0, err
    entries = json.loads((tmp_path / "clusters.json").read_text())
    assert entries[0]["file"] == "unlabelled/other-0.pcd"
    assert len(entries) == 1 + len({entry["file"] for entry in entries[1:]})  # no cluster twice
    assert not (tmp_path / "unlabelled" / "living-room-99.pcd").exists()
    assert (tmp_path / "unlabelled" / "other-0.pcd").read_text() == "kept"
    assert "qsn3d train" in out and not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


def test_bad_input_is_one_line_exit_2_and_nothing_written(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    target = tmp_path / "teach"
    status, _, err = run(capsys, "segment", str(tmp_path / "missing.pcd"), "-o", str(target))
    assert status == 2 and "no such file" in err and len(err.strip().splitlines()) == 1
    assert not target.exists()
    # One good capture and one without a floor (a small ball of points): nothing of either is written.
    ball = tmp_path / "ball.pcd"
    write_pcd(ball, np.random.default_rng(0).normal([0.0, 0.0, 2.0], 0.05, (500, 3)))
    status, _, err = run(capsys, "segment", str(LAYOUT), str(ball), "-o", str(target))
    assert status == 2 and str(ball) in err and len(err.strip().splitlines()) == 1
    assert not target.exists()
    target.mkdir()
    (target / "clusters.json").write_text("[{")
    status, _, err = run(capsys, "segment", str(LAYOUT), "-o", str(target))
    assert status == 2 and "clusters.json" in err
    assert sorted(p.name for p in target.iterdir()) == ["clusters.json"]
    with pytest.raises(SystemExit) as exit_status:  # argparse: no CAPTURE
        main(["segment", "-o", str(target)])
    assert exit_status.value.code == 2
