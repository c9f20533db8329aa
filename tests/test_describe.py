"""``qsn3d describe``: bad input gives one error line and exit status 2; a bundled layout is described."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from qsn3d.perception.cloud_io import write_pcd
from qsn3d.server.cli import main

ROOT = Path(__file__).resolve().parent.parent
LAYOUT = ROOT / "scenes" / "layouts" / "living-room.layout.json"


def run(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    status = main(list(args))
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def pcd_header(fields: str = "x y z", points: int = 3, data: str = "ascii", width: int | None = None) -> str:
    count = len(fields.split())
    return (f"VERSION 0.7\nFIELDS {fields}\nSIZE {' '.join(['4'] * count)}\nTYPE {' '.join(['F'] * count)}\n"
            f"COUNT {' '.join(['1'] * count)}\nWIDTH {points if width is None else width}\nHEIGHT 1\n"
            f"POINTS {points}\nDATA {data}\n")


def no_floor_cloud() -> np.ndarray:
    """A ball of points: no plane at all."""
    rng = np.random.default_rng(0)
    directions = rng.normal(size=(20000, 3))
    return directions / np.linalg.norm(directions, axis=1, keepdims=True) * 0.5 + [0.0, 0.0, 2.0]


def bad_inputs(tmp_path: Path) -> dict[str, tuple[Path, str]]:
    """name -> (file, a word the error line must contain)."""
    cases: dict[str, tuple[Path, str]] = {}

    def add(name: str, content: bytes | str, expect: str) -> None:
        path = tmp_path / name
        path.write_bytes(content.encode() if isinstance(content, str) else content)
        cases[name] = (path, expect)

    add("empty.pcd", b"", "empty")
    add("zero-points.pcd", pcd_header(points=0), "no points")
    nan = np.full((640 * 480, 3), np.nan)
    write_pcd(tmp_path / "all-nan.pcd", nan, width=640, height=480)
    cases["all-nan.pcd"] = (tmp_path / "all-nan.pcd", "nan")
    write_pcd(tmp_path / "no-floor.pcd", no_floor_cloud())
    cases["no-floor.pcd"] = (tmp_path / "no-floor.pcd", "floor")
    add("text.pcd", "this is not a point cloud\n" * 10, "not a point cloud")
    add("image.pcd", bytes(range(256)) * 40, "not a point cloud")
    good = tmp_path / "good.pcd"
    write_pcd(good, np.random.default_rng(1).normal(size=(1000, 3)))
    add("truncated.pcd", good.read_bytes()[:-3000], "truncated")
    add("wrong-fields.pcd", pcd_header("a b c") + "1 2 3\n4 5 6\n7 8 9\n", "field")
    add("ragged.pcd", pcd_header() + "1 2 3\n4 5\n7 8 9\n", "field layout")
    add("huge.pcd", pcd_header(points=6_000_000, data="binary") + "\0" * 64, "limit")
    add("bad.ply", "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nend_header\n1\n2\n", "field layout")
    return cases


def test_bad_input_is_one_line_and_status_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    for name, (path, expect) in bad_inputs(tmp_path).items():
        status, out, err = run(capsys, "describe", str(path))
        assert status == 2, name
        assert out == "", name
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("qsn3d: error:"), (name, err)
        assert expect.lower() in lines[0].lower(), (name, lines[0])


def test_missing_file_and_directory(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    for target in (tmp_path / "nothing.pcd", tmp_path):
        status, _, err = run(capsys, "describe", str(target))
        assert status == 2 and len(err.strip().splitlines()) == 1


def test_bad_layout_and_bad_parameter(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    layout = tmp_path / "bad.layout.json"
    layout.write_text(json.dumps({"objects": [{"category": "hammock", "x": 0, "z": 2}]}))
    status, _, err = run(capsys, "describe", str(layout))
    assert status == 2 and "unknown category" in err
    layout.write_text("{not json")
    status, _, err = run(capsys, "describe", str(layout))
    assert status == 2 and "invalid JSON" in err
    status, _, err = run(capsys, "describe", str(LAYOUT), "--set", "nonsense=1")
    assert status == 2 and "unknown parameter" in err
    for colour in ([0, 300, 0], [1, 2], "red"):
        layout.write_text(json.dumps({"objects": [{"category": "stool", "x": 0, "z": 2, "colour": colour}]}))
        status, out, err = run(capsys, "describe", str(layout))
        assert status == 2 and "colour" in err and err.count("\n") == 1 and "Traceback" not in err, err


def test_no_traceback_in_a_real_process(tmp_path: Path) -> None:
    path = tmp_path / "truncated.pcd"
    write_pcd(path, np.zeros((500, 3)))
    path.write_bytes(path.read_bytes()[:-100])
    done = subprocess.run([sys.executable, "-m", "qsn3d.server.cli", "describe", str(path)], capture_output=True,
                          text=True, cwd=ROOT, timeout=120)
    assert done.returncode == 2
    assert "Traceback" not in done.stderr and len(done.stderr.strip().splitlines()) == 1


def test_describe_layout_json(capsys: pytest.CaptureFixture[str]) -> None:
    status, out, err = run(capsys, "describe", str(LAYOUT), "--format", "json")
    assert status == 0, err
    result = json.loads(out)
    assert set(result) == {"objects", "facts", "narratives", "rejected"}
    assert set(result["narratives"]) == {"A", "B"}
    assert isinstance(result["rejected"], list)
    assert len(result["objects"]) >= 3
    for obj in result["objects"]:
        assert set(obj) == {"id", "category", "confidence", "centre", "size", "facing"}
        assert len(obj["centre"]) == 3 and len(obj["size"]) == 3
        assert obj["facing"] is None or len(obj["facing"]) == 3
    assert all(fact.endswith(".") for fact in result["facts"])
    assert any(fact.startswith("location_wrt_observer(") for fact in result["facts"])


def test_describe_prolog_and_parameters(capsys: pytest.CaptureFixture[str]) -> None:
    status, out, _ = run(capsys, "describe", str(LAYOUT), "--format", "prolog", "--set", "distance_threshold=10")
    assert status == 0
    facts = [line for line in out.splitlines() if line.startswith("distance_wrt_observer(")]
    assert facts and all(line.endswith("foreground).") for line in facts)


def test_perceive_file_returns_a_valid_scene() -> None:
    from qsn3d.kb.scene_format import validate_scene
    from qsn3d.server.capture import perceive_file

    scene = perceive_file(LAYOUT, params={"distance_threshold": 3.0})
    assert validate_scene(scene)["params"] == {"distance_threshold": 3.0}
    assert scene["id"] == "living-room"


def test_depth_image(tmp_path: Path) -> None:
    """A depth image (16-bit PNG, millimetres) back-projected with Kinect v1 intrinsics is perceived."""
    from PIL import Image
    from qsn3d.perception import synth
    from qsn3d.server.capture import perceive_file

    layout = json.loads(LAYOUT.read_text())
    points, _ = synth.render_layout(layout, 0)
    depth = np.nan_to_num(points[:, 2] * 1000.0, nan=0.0).round().astype(np.uint16).reshape(480, 640)
    path = tmp_path / "frame_depth.png"
    Image.fromarray(depth).save(path)
    scene = perceive_file(path)
    assert len(scene["objects"]) >= 3


def test_bundled_cloud_is_described_right() -> None:
    """scenes/living-room.pcd (the layout above rendered with seed 0, 1.5 cm voxel grid): the four objects."""
    from qsn3d.server.capture import describe

    result = describe(ROOT / "scenes" / "living-room.pcd")
    categories = sorted(obj["category"] for obj in result["objects"])
    assert categories == ["armChair", "officeChair", "rubbishBin", "stool"]
    assert result["narratives"]["A"] and result["narratives"]["B"]


def test_ply_input(tmp_path: Path) -> None:
    from qsn3d.perception.cloud_io import read_cloud, write_ply
    from qsn3d.server.capture import perceive_file

    path = tmp_path / "scene.ply"
    write_ply(path, read_cloud(ROOT / "scenes" / "living-room.pcd").points)
    assert len(perceive_file(path)["objects"]) == 4


def test_captures_bring_their_colours() -> None:
    """A rendered layout, the bundled cloud and a depth image beside its colour image all come with colours;
    a depth image alone comes without."""
    from qsn3d.perception.capture import read_capture

    points, colours = read_capture(LAYOUT)
    assert colours is not None and colours.shape == points.shape and colours.dtype == np.uint8
    points, colours = read_capture(ROOT / "scenes" / "living-room.pcd")
    assert colours is not None and len(colours) == len(points) and colours.max() > 0


def test_depth_image_beside_its_colour_image(tmp_path: Path) -> None:
    from PIL import Image
    from qsn3d.perception.capture import read_capture

    depth = np.full((480, 640), 2000, dtype=np.uint16)  # Kinect v1 intrinsics by default
    Image.fromarray(depth).save(tmp_path / "room_depth.png")
    alone, no_colour = read_capture(tmp_path / "room_depth.png")
    assert no_colour is None and len(alone) == 480 * 640
    colour = np.zeros((480, 640, 3), dtype=np.uint8)
    colour[..., 0] = 200
    Image.fromarray(colour).save(tmp_path / "room_color.png")
    _, colours = read_capture(tmp_path / "room_depth.png")
    assert colours is not None and (colours == [200, 0, 0]).all()


def test_describe_says_when_a_capture_has_no_colour(tmp_path: Path) -> None:
    from qsn3d.perception.cloud_io import read_cloud
    from qsn3d.server.capture import describe

    bundled = read_cloud(ROOT / "scenes" / "living-room.pcd")
    write_pcd(tmp_path / "depth-only.pcd", bundled.points)
    plain = describe(tmp_path / "depth-only.pcd", details=True)
    coloured = describe(ROOT / "scenes" / "living-room.pcd", details=True)
    assert any("no colour" in note for note in plain["notes"])
    assert not any("no colour" in note for note in coloured["notes"])
    # Geometry alone still finds the same four pieces of furniture in this frame.
    assert sorted(o["category"] for o in plain["objects"]) == sorted(o["category"] for o in coloured["objects"])
    ignored = describe(ROOT / "scenes" / "living-room.pcd", options={"colour": False}, details=True)
    assert any("no colour" in note for note in ignored["notes"])
    assert [o["confidence"] for o in ignored["objects"]] == [o["confidence"] for o in plain["objects"]]


def _column_cloud(path: Path) -> None:
    """A level camera 1 m above a floor, and a column 2.6 m tall (0.3 x 0.3 m) standing on it 3 m ahead."""
    def grid(low: float, high: float, step: float = 0.01) -> np.ndarray:
        return np.arange(low, high, step)

    x, z = np.meshgrid(grid(-2.0, 2.0, 0.02), grid(1.0, 5.0, 0.02))
    floor = np.c_[x.ravel(), np.full(x.size, 1.0), z.ravel()]
    u, v = np.meshgrid(grid(0.35, 0.65), grid(-1.6, 1.0))
    front = np.c_[u.ravel(), v.ravel(), np.full(u.size, 2.85)]
    w, v = np.meshgrid(grid(2.85, 3.15), grid(-1.6, 1.0))
    side = np.c_[np.full(w.size, 0.35), v.ravel(), w.ravel()]
    write_pcd(path, np.vstack([floor, front, side]))


def test_what_was_set_aside_and_why(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Issue 17, part 2: a cluster that is no furniture is in "rejected", with its centre, size, points and
    the reason, in the JSON format and one line each in the text format."""
    path = tmp_path / "column.pcd"
    _column_cloud(path)
    status, out, err = run(capsys, "describe", str(path), "--format", "json")
    assert status == 0, err
    result = json.loads(out)
    assert result["objects"] == []
    (rejected,) = result["rejected"]
    assert set(rejected) == {"centre", "size", "points", "reason"}
    assert rejected["reason"] == "too tall for furniture: 2.59 m tall"
    assert abs(rejected["centre"][0] - 0.5) < 0.05 and abs(rejected["centre"][2] - 3.0) < 0.05
    assert abs(rejected["size"][1] - 2.6) < 0.05 and rejected["points"] > 1000
    status, out, err = run(capsys, "describe", str(path))
    assert status == 0, err
    lines = out.splitlines()
    start = lines.index("set aside (1, not further processed):")
    assert lines[start + 1].startswith("  centre (0.50, ") and lines[start + 1].endswith(
        "points: too tall for furniture: 2.59 m tall")
