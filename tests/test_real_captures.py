"""Real sensor captures (../shared/reference/real): describe finds the floor and either reports objects or
says honestly that it cannot classify them; it never crashes."""

from __future__ import annotations

from pathlib import Path

import pytest

REAL = Path(__file__).resolve().parent.parent.parent / "shared" / "reference" / "real"
CAPTURES = [
    # Known failure: the camera is level, 1.33 m up, and the floor is a small, far patch; the floor
    # RANSAC of perception/floor.py finds no plane with nothing below it (reported as one error line).
    pytest.param("pcl_office1_kinect_officechair_desk_bin.pcd",
                 marks=pytest.mark.xfail(reason="floor not found (level camera, little floor)", strict=True)),
    "doilab_rgbd_chair_table_bin_backpack_optical.pcd", "tum_officechairs_desk_depth.png",
    "nyu_diningroom_f5_depth.pgm"]


@pytest.mark.skipif(not REAL.is_dir(), reason="no real captures in ../shared/reference/real")
@pytest.mark.parametrize("name", CAPTURES)
def test_describe_real_capture(name: str) -> None:
    from perception.describe import describe

    result = describe(REAL / name, details=True)
    assert result["camera_height"] is not None and 0.3 < result["camera_height"] < 2.5  # the floor was found
    if result["objects"]:
        assert result["facts"] and all(f.endswith(".") for f in result["facts"])
    else:
        assert any("no object recognised" in note for note in result["notes"])
