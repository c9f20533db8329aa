"""scripts/annotate_real.py: each fixture of tests/fixtures/real is its own source; the positions it holds are
what the script derives again from its judged boxes and range gates on the capture itself."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path
from types import ModuleType

import pytest

from tests.support import SHARED_REFERENCE, needs_reference

ROOT = Path(__file__).resolve().parent.parent
FIXTURES = ROOT / "tests" / "fixtures" / "real"


def _script() -> ModuleType:
    spec = importlib.util.spec_from_file_location("annotate_real", ROOT / "scripts" / "annotate_real.py")
    assert spec and spec.loader
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@needs_reference(SHARED_REFERENCE / "real")
@pytest.mark.parametrize("name", ["tum_officechairs_desk_depth.png", "nyu_diningroom_f5_depth.pgm"])
def test_stored_points_are_derived_from_the_judged_boxes(name: str) -> None:
    script = _script()
    stored = json.loads((FIXTURES / f"{name}.json").read_text(encoding="utf-8"))
    capture = script.Capture(name)
    for key, prefix in (("furniture", "f"), ("not_furniture", "n")):
        for i, item in enumerate(stored[key]):
            again = capture.locate(script.judged(item, name), f"{prefix}{i}")
            assert again == item


def test_judged_items_are_checked() -> None:
    script = _script()
    good = {"what": "a chair", "name": "chair", "category": "chair", "box": [0, 0, 10, 10], "range_gate": [1, 2],
            "point": [0, 0, 1], "points": 50, "id": "f0"}
    assert script.judged(good, "x") == {key: good[key] for key in ("what", "name", "category", "box", "range_gate")}
    for bad in ({**good, "category": "throne"}, {**good, "box": [0, 0, 10]}, {**good, "colour": "red"},
                {key: value for key, value in good.items() if key != "range_gate"}):
        with pytest.raises(SystemExit):
            script.judged(bad, "x")
