"""Real sensor captures (../shared/reference/real): describe finds the floor and either reports objects or
says honestly that it cannot classify them; it never crashes."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.support import needs_reference

REAL = Path(__file__).resolve().parent.parent.parent / "shared" / "reference" / "real"
CAPTURES = [
    # The camera is level, 1.33 m up, and the floor is a small, far patch: the noise-robust floor
    # search of perception/floor.py finds it.
    "pcl_office1_kinect_officechair_desk_bin.pcd",
    "doilab_rgbd_chair_table_bin_backpack_optical.pcd", "tum_officechairs_desk_depth.png",
    "tum_officechairs_desk_from_depth.pcd", "pcl_kinect_officechair_drawers_bottles_floor.pcd",
    "esanet_kinect2_sofa_coffeetable_depth.png", "esanet_kinect2_sofa_coffeetable_from_depth_APPROX.pcd",
    "nyu_diningroom_f1_depth.pgm", "nyu_diningroom_f3_depth.pgm", "nyu_diningroom_f5_depth.pgm",
    "nyu_diningroom_f1_from_depth.pcd",
    # SUN RGB-D's upright frame has z up (not the optical frame): the optical-frame floor search finds
    # nothing and the fallback over planes of any orientation finds the floor (camera ~1.2 m above it).
    "sunrgbd_000017_bedroom.ply",
]


@needs_reference(REAL)
@pytest.mark.parametrize("name", CAPTURES)
def test_describe_real_capture(name: str) -> None:
    from qsn3d.server.capture import describe

    result = describe(REAL / name, details=True)
    assert result["camera_height"] is not None and 0.3 < result["camera_height"] < 2.5  # the floor was found
    if result["objects"]:
        assert result["facts"] and all(f.endswith(".") for f in result["facts"])
    else:
        assert any("no object recognised" in note for note in result["notes"])
