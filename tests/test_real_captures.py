"""Real sensor captures (../shared/reference/real): describe finds the floor and either reports objects or
says honestly that it cannot classify them; it never crashes. No object it reports has a size furniture of its
category cannot have (issue 17: a chair or stool taller than 1.5 m or longer than 1.3 m, anything taller than
2.2 m, a thin slab), and what it sets aside is listed with the reason."""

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




def impossible_size(category: str, size: list[float], seats: set[str]) -> str | None:
    """Why an object reported with ``size`` ([width, height, depth], metres) cannot be of ``category``, or
    None: issue 17's check of impossible sizes."""
    width, height, depth = size
    if height > 2.2:
        return f"{height:.2f} m tall"
    if category in seats and height > 1.5:
        return f"a seat {height:.2f} m tall"
    if category in seats and max(width, depth) > 1.3:
        return f"a seat {max(width, depth):.2f} m long"
    if min(width, depth) < 0.05 and height > 0.5:
        return f"a slab {min(width, depth):.2f} m thin"
    return None


def _seats() -> set[str]:
    """The categories that are chairs or stools, as the knowledge base has them (the chairs by their parent)."""
    from qsn3d.kb import api

    table = api.category_table()
    return {name for name, row in table.items()
            if row["parent"] == "chair" or "chair" in name.lower() or "stool" in name.lower()}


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
    seats = _seats()
    impossible = {obj["id"]: why for obj in result["objects"]
                  if (why := impossible_size(obj["category"], obj["size"], seats))}
    assert not impossible, impossible
    for rejected in result["rejected"]:
        assert set(rejected) == {"centre", "size", "points", "reason"}
        assert len(rejected["centre"]) == 3 and len(rejected["size"]) == 3 and rejected["points"] > 0
        assert isinstance(rejected["reason"], str) and rejected["reason"]


def test_the_check_of_impossible_sizes() -> None:
    seats = {"stool", "officeChair"}
    assert impossible_size("officeChair", [0.56, 3.76, 0.11], seats) == "3.76 m tall"
    assert impossible_size("stool", [0.4, 1.63, 0.4], seats) == "a seat 1.63 m tall"
    assert impossible_size("officeChair", [0.5, 0.9, 1.65], seats) == "a seat 1.65 m long"
    assert impossible_size("rubbishBin", [0.03, 0.7, 0.25], seats) == "a slab 0.03 m thin"
    assert impossible_size("officeChair", [0.6, 1.0, 0.6], seats) is None
    assert impossible_size("sofa", [2.2, 0.9, 0.9], seats) is None


def _segmented(name: str) -> tuple[list, dict[str, list[float]], float]:
    """The segmentation's clusters of a capture (as describe makes them) and its annotated pieces' points in
    the floor frame (tests/fixtures/real)."""
    import json
    from dataclasses import replace

    import numpy as np
    from qsn3d.perception.capture import DEFAULT_OPTIONS, read_capture
    from qsn3d.perception.pipeline import SegmentSettings, segment

    points, colours = read_capture(REAL / name, dict(DEFAULT_OPTIONS))
    settings = replace(SegmentSettings(), background_facing=DEFAULT_OPTIONS["background_facing"])
    segmentation = segment(points, settings, seed=int(DEFAULT_OPTIONS["seed"]), colours=colours)
    annotation = json.loads((Path(__file__).parent / "fixtures" / "real" / f"{name}.json").read_text())
    transform = segmentation.camera_to_floor
    pieces = {piece["id"]: (transform[:3, :3] @ np.asarray(piece["point"]) + transform[:3, 3]).tolist()
              for piece in annotation["furniture"]}
    return segmentation.clusters, pieces, segmentation.camera_height


def _holding(clusters: list, point: list[float], reach: float = 0.3) -> list[int]:
    """The clusters with points within ``reach`` of ``point`` on the floor plane, most such points first."""
    import numpy as np

    counts = [int(np.count_nonzero(np.hypot(c.points[:, 0] - point[0], c.points[:, 2] - point[2]) < reach))
              for c in clusters]
    return [i for i in np.argsort(counts)[::-1] if counts[i] > 0]


@needs_reference(REAL)
def test_nyu_f5_armchair_is_a_cluster_of_its_own() -> None:
    # Issue 16's f5: the wing-back armchair, the sofa and the side table were one cluster (the armchair's arm
    # over the side table, the side table against the sofa's arm; clusters.split_weak_links cuts the armchair
    # off). The chest of drawers at the back is no longer joined to the sideboard's far end by the carpet's
    # skin (clusters.floor_debris): it is less than a metre deep.
    clusters, pieces, _ = _segmented("nyu_diningroom_f5_depth.pgm")
    armchair, sofa, chest = (_holding(clusters, pieces[key])[0] for key in ("f0", "f1", "f2"))
    assert armchair != sofa
    width, height, depth = clusters[armchair].geometry.size
    assert max(width, depth) < 1.0 and 1.0 < height < 1.4, clusters[armchair].geometry.size
    assert sorted(clusters[chest].geometry.size[::2])[1] < 1.0, clusters[chest].geometry.size


@needs_reference(REAL)
def test_tum_office_chairs_are_whole_and_apart() -> None:
    # TUM: the purple office chair's seat and its five-star base (the column hidden under the seat) are one
    # cluster after the desk they were joined to is cut away; the yellow chair is another.
    import numpy as np

    clusters, pieces, camera_height = _segmented("tum_officechairs_desk_depth.png")
    purple, yellow = (_holding(clusters, pieces[key])[0] for key in ("f0", "f1"))
    assert purple != yellow
    heights = camera_height - clusters[purple].points[:, 1]
    assert np.count_nonzero(heights < 0.15) > 300 and np.count_nonzero(heights > 0.8) > 300  # base and back
