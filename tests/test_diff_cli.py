"""``qsn3d diff A B``: scene files or stored ids, text or JSON, and bad input (status 2, one line)."""

from __future__ import annotations

import copy
import json
import subprocess
import sys
from pathlib import Path

from qsn3d.server.store import SceneStore

ROOT = Path(__file__).resolve().parent.parent
LIVING_ROOM = json.loads((ROOT / "scenes" / "living-room.json").read_text())


def qsn3d(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "qsn3d.server.cli", *args], capture_output=True, text=True,
                          cwd=ROOT, timeout=120)


def moved_armchair() -> dict:
    moved = copy.deepcopy(LIVING_ROOM)
    moved["objects"][0]["centre"] = [1.2, 0.55, 3.2]
    return moved


def test_scene_files_as_text_and_json(tmp_path: Path) -> None:
    after = tmp_path / "after.json"
    after.write_text(json.dumps(moved_armchair()))
    text = qsn3d("diff", "scenes/living-room.json", str(after))
    assert text.returncode == 0, text.stderr
    assert text.stdout.endswith(
        "steps:\n  1. Put the armchair back to the right of the office chair, 3.2 m ahead of you, oriented to the "
        "front.\nverified: the steps applied to B give A's facts\n")
    answer = json.loads(qsn3d("diff", "scenes/living-room.json", str(after), "--format", "json").stdout)
    assert answer["verified"] is True
    assert answer["steps"] == [{"action": "move", "object": "armchair", "category": "armChair",
                                "to": [-1.1, 0.55, 3.2], "facing": [0.0, 0.0, -1.0], "relative_to": "office_chair",
                                "text": "Put the armchair back to the right of the office chair, 3.2 m ahead of "
                                        "you, oriented to the front."}]


def test_stored_ids_and_a_file_together(tmp_path: Path) -> None:
    store = SceneStore.open(tmp_path)
    store.add(LIVING_ROOM)
    store.add(moved_armchair())
    store.close()
    stored = qsn3d("diff", "s1", "s2", "--data", str(tmp_path))
    assert stored.returncode == 0, stored.stderr
    assert "1. Put the armchair back" in stored.stdout
    same = qsn3d("diff", "s1", "scenes/living-room.json", "--data", str(tmp_path))
    assert same.returncode == 0 and "steps:\n  none: the scenes agree\n" in same.stdout


def test_bad_input_is_one_line_and_status_2(tmp_path: Path) -> None:
    bad = tmp_path / "bad.json"
    bad.write_text('{"objects": [{"id": "a"}]}')
    store = SceneStore.open(tmp_path)
    store.add(LIVING_ROOM)
    store.close()
    for args, reason in [
        (("scenes/living-room.json", str(bad)), "has no 'category'"),
        (("scenes/living-room.json", "nowhere.json"), "no such file"),
        (("s1", "s9", "--data", str(tmp_path)), "no stored scene 's9'"),
        (("s1", "s2", "--data", str(tmp_path / "none")), "no scene store"),
    ]:
        result = qsn3d("diff", *args)
        assert result.returncode == 2, (args, result.stdout)
        assert len(result.stderr.strip().splitlines()) == 1 and reason in result.stderr, (args, result.stderr)
