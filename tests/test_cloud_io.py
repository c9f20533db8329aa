"""perception.cloud_io: PCD / PLY / depth-image reading and writing, and refusal of bad input."""

from __future__ import annotations

import json
import struct
import time
from pathlib import Path

import numpy as np
import open3d as o3d
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from PIL import Image
from qsn3d.perception.cloud_io import (
    KINECT_V1,
    CameraIntrinsics,
    Cloud,
    CloudFormatError,
    lzf_decompress,
    read_cloud,
    read_depth_image,
    read_intrinsics,
    write_pcd,
    write_ply,
)

FIXTURES = Path(__file__).parent / "fixtures" / "pcl"
REAL = Path(__file__).resolve().parents[1].parent / "shared" / "reference" / "real"


def real(name: str) -> Path:
    path = REAL / name
    if not path.exists():
        pytest.skip(f"{path} is not available")
    return path


def pcd_header(fields: str, sizes: str, types: str, counts: str, width: int, height: int, points: int,
               data: str) -> bytes:
    return (f"# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS {fields}\nSIZE {sizes}\n"
            f"TYPE {types}\nCOUNT {counts}\nWIDTH {width}\nHEIGHT {height}\nVIEWPOINT 0 0 0 1 0 0 0\n"
            f"POINTS {points}\nDATA {data}\n").encode()


def lzf_literals(data: bytes) -> bytes:
    """A valid (uncompressed) LZF stream: runs of at most 32 literal bytes."""
    out = bytearray()
    for start in range(0, len(data), 32):
        chunk = data[start: start + 32]
        out.append(len(chunk) - 1)
        out += chunk
    return bytes(out)


# ---------------------------------------------------------------------------------------------------------
# Round trips


finite_coordinates = st.floats(-100, 100, allow_nan=False, width=32)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(points=arrays(np.float32, st.tuples(st.integers(1, 60), st.just(3)), elements=finite_coordinates),
       with_normals=st.booleans(), binary=st.booleans())
def test_pcd_round_trip_unorganised(tmp_path: Path, points: np.ndarray, with_normals: bool, binary: bool) -> None:
    normals = points[::-1].copy() if with_normals else None
    path = tmp_path / "cloud.pcd"
    write_pcd(path, points, normals, binary=binary)
    cloud = read_cloud(path)
    assert (cloud.width, cloud.height, cloud.is_organised) == (len(points), 1, False)
    np.testing.assert_array_equal(cloud.points, points.astype(np.float64))
    if with_normals:
        np.testing.assert_array_equal(cloud.normals, normals.astype(np.float64))
    else:
        assert cloud.normals is None


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(width=st.integers(2, 9), height=st.integers(2, 7), binary=st.booleans(), data=st.data())
def test_pcd_round_trip_organised_keeps_nan_rows(tmp_path: Path, width: int, height: int, binary: bool,
                                                 data: st.DataObject) -> None:
    count = width * height
    points = data.draw(arrays(np.float32, (count, 3), elements=finite_coordinates))
    missing = data.draw(arrays(np.bool_, count))
    points[missing] = np.nan
    path = tmp_path / "organised.pcd"
    write_pcd(path, points, width=width, height=height, binary=binary)
    cloud = read_cloud(path)
    assert (cloud.width, cloud.height, cloud.is_organised, len(cloud)) == (width, height, True, count)
    np.testing.assert_array_equal(cloud.points, points.astype(np.float64))  # NaN == NaN here


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(points=arrays(np.float32, st.tuples(st.integers(1, 40), st.just(3)), elements=finite_coordinates),
       with_normals=st.booleans(), binary=st.booleans())
def test_ply_round_trip(tmp_path: Path, points: np.ndarray, with_normals: bool, binary: bool) -> None:
    normals = -points if with_normals else None
    path = tmp_path / "cloud.ply"
    write_ply(path, points, normals, binary=binary)
    cloud = read_cloud(path)
    np.testing.assert_array_equal(cloud.points, points.astype(np.float64))
    if with_normals:
        np.testing.assert_array_equal(cloud.normals, normals.astype(np.float64))
    else:
        assert cloud.normals is None


def test_unorganised_pcd_drops_non_finite_points(tmp_path: Path) -> None:
    points = np.array([[0, 0, 1], [np.nan, np.nan, np.nan], [1, 2, 3]], dtype=np.float32)
    write_pcd(tmp_path / "c.pcd", points)
    cloud = read_cloud(tmp_path / "c.pcd")
    np.testing.assert_array_equal(cloud.points, [[0, 0, 1], [1, 2, 3]])
    assert cloud.width == 2


def test_write_pcd_checks_shapes(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="width"):
        write_pcd(tmp_path / "c.pcd", np.zeros((6, 3)), width=4, height=2)
    with pytest.raises(ValueError, match=r"\(N, 3\)"):
        write_pcd(tmp_path / "c.pcd", np.zeros((6, 2)))
    with pytest.raises(ValueError, match="normals"):
        write_pcd(tmp_path / "c.pcd", np.zeros((6, 3)), np.zeros((5, 3)))


# ---------------------------------------------------------------------------------------------------------
# Field layouts


def mixed_layout_records(count: int) -> tuple[np.ndarray, np.dtype]:
    """Records with x y z among skipped fields: padding ``_`` twice, rgb (U4), a COUNT 3 descriptor, int8."""
    dtype = np.dtype([("_a", "<f4"), ("x", "<f4"), ("rgb", "<u4"), ("y", "<f4"), ("descriptor", "<f8", (3,)),
                      ("z", "<f4"), ("label", "i1"), ("normal_x", "<f4"), ("normal_y", "<f4"),
                      ("normal_z", "<f4"), ("curvature", "<f4"), ("_b", "<f4")])
    rng = np.random.default_rng(3)
    records = np.zeros(count, dtype=dtype)
    for name in ("x", "y", "z", "normal_x", "normal_y", "normal_z", "curvature", "_a", "_b"):
        records[name] = rng.normal(size=count).astype(np.float32)
    records["rgb"] = rng.integers(0, 2**32, count, dtype=np.uint32)
    records["descriptor"] = rng.normal(size=(count, 3))
    records["label"] = rng.integers(-100, 100, count)
    return records, dtype


MIXED_FIELDS = ("_ x rgb y descriptor z label normal_x normal_y normal_z curvature _", "4 4 4 4 8 4 1 4 4 4 4 4",
                "F F U F F F I F F F F F", "1 1 1 1 3 1 1 1 1 1 1 1")


def check_mixed(cloud: Cloud, records: np.ndarray) -> None:
    np.testing.assert_array_equal(cloud.points, np.column_stack([records["x"], records["y"], records["z"]]))
    np.testing.assert_array_equal(
        cloud.normals, np.column_stack([records["normal_x"], records["normal_y"], records["normal_z"]]))
    np.testing.assert_array_equal(cloud.curvature, records["curvature"])


def test_binary_pcd_skips_extra_fields(tmp_path: Path) -> None:
    records, _ = mixed_layout_records(50)
    path = tmp_path / "mixed.pcd"
    path.write_bytes(pcd_header(*MIXED_FIELDS, 50, 1, 50, "binary") + records.tobytes())
    check_mixed(read_cloud(path), records)


def test_compressed_pcd_skips_extra_fields(tmp_path: Path) -> None:
    records, dtype = mixed_layout_records(40)
    # binary_compressed stores the fields one after the other (structure of arrays).
    columns = b"".join(np.ascontiguousarray(records[name]).tobytes() for name in dtype.names)
    body = lzf_literals(columns)
    path = tmp_path / "mixed.pcd"
    path.write_bytes(pcd_header(*MIXED_FIELDS, 40, 1, 40, "binary_compressed")
                     + struct.pack("<II", len(body), len(columns)) + body)
    check_mixed(read_cloud(path), records)


def test_ascii_pcd_skips_extra_fields(tmp_path: Path) -> None:
    records, dtype = mixed_layout_records(30)
    rows = []
    for record in records:
        values = []
        for name in dtype.names:
            values += [repr(float(v)) for v in np.atleast_1d(record[name])]
        rows.append(" ".join(values))
    path = tmp_path / "mixed.pcd"
    path.write_bytes(pcd_header(*MIXED_FIELDS, 30, 1, 30, "ascii") + "\n".join(rows).encode() + b"\n")
    check_mixed(read_cloud(path), records)


def test_lzf_back_references_match_open3d(tmp_path: Path) -> None:
    """Open3D's binary_compressed writer uses real LZF back references (long and overlapping runs)."""
    points = np.zeros((2000, 3))
    points[:, 0] = np.repeat(np.arange(20), 100) * 0.5  # long runs compress to back references
    points[:, 2] = 1.0
    points[::7, 1] = np.arange(len(points[::7])) * 0.01
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    path = tmp_path / "compressed.pcd"
    assert o3d.io.write_point_cloud(str(path), cloud, write_ascii=False, compressed=True)
    assert b"binary_compressed" in path.read_bytes()[:400]
    compressed_size = struct.unpack("<I", path.read_bytes().split(b"DATA binary_compressed\n", 1)[1][:4])[0]
    assert compressed_size < len(points) * 12 / 4, "the test data should really be compressed"
    np.testing.assert_array_equal(read_cloud(path).points, points.astype(np.float32))


def test_lzf_handles_overlapping_reference() -> None:
    # literal "ab", then a back reference of length 6 at distance 2: "abababab"
    stream = bytes([1]) + b"ab" + bytes([(4 << 5) | 0, 1])
    assert lzf_decompress(stream, 8) == b"abababab"


# ---------------------------------------------------------------------------------------------------------
# Bad input


def write(tmp_path: Path, data: bytes, name: str = "bad.pcd") -> Path:
    path = tmp_path / name
    path.write_bytes(data)
    return path


XYZ = ("x y z", "4 4 4", "F F F", "1 1 1")


@pytest.mark.parametrize(("data", "message"), [
    (b"", "empty file"),
    (b"hello world\n" * 10, "not a point cloud"),
    (b"\x89PNG\r\n\x1a\n" + bytes(100), "not a point cloud"),
    (pcd_header(*XYZ, 10, 1, 10, "binary") + bytes(12 * 9), "truncated"),
    (pcd_header(*XYZ, 3, 1, 3, "ascii") + b"1 2 3\n4 5 6\n", "truncated"),
    (pcd_header(*XYZ, 2, 1, 2, "ascii") + b"1 2 3\n4 5\n", "wrong field layout"),
    (pcd_header(*XYZ, 2, 1, 2, "ascii") + b"1 2 3\n4 five 6\n", "not a number"),
    (pcd_header("x y intensity", "4 4 4", "F F F", "1 1 1", 2, 1, 2, "binary") + bytes(24), "no 'z'"),
    (pcd_header(*XYZ, 4, 2, 10, "binary") + bytes(120), r"WIDTH\*HEIGHT"),
    (pcd_header("x y z", "4 4", "F F F", "1 1 1", 1, 1, 1, "binary") + bytes(12), "differ in length"),
    (pcd_header("x y z", "4 4 3", "F F F", "1 1 1", 1, 1, 1, "binary") + bytes(12), "unsupported TYPE"),
    (pcd_header(*XYZ, 1, 1, 1, "binary_lzma") + bytes(12), "unsupported DATA"),
    (pcd_header(*XYZ, 0, 1, 0, "binary"), "no points"),
    (pcd_header(*XYZ, 2, 1, 2, "binary_compressed") + struct.pack("<II", 5, 24) + b"\x1fabcd",
     "corrupt binary_compressed"),
    (pcd_header(*XYZ, 2, 1, 2, "binary_compressed") + struct.pack("<II", 50, 24) + b"\x00a",
     "truncated"),
    (pcd_header(*XYZ, 2, 1, 2, "binary_compressed") + struct.pack("<II", 4, 25) + b"\x00a\x00a",
     "unpacks to 25 bytes"),
    (b"VERSION 0.7\nFIELDS x y z\n" + b"SIZE 4 4 4\n" * 20000, "no end"),
    (b"ply\nformat ascii 1.0\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n3 0 1 2\n",
     "no vertex element"),
    (b"ply\nformat binary_little_endian 1.0\nelement vertex 5\nproperty float x\nproperty float y\n"
     b"property float z\nend_header\n" + bytes(12 * 4), "truncated PLY"),
    (b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n1 2\n",
     "no 'z'"),
    (b"ply\nformat binary_middle_endian 1.0\nelement vertex 1\nend_header\n", "unsupported PLY format"),
    # malformed colour fields: refused from the header, not decoded as noise
    (pcd_header("x y z rgb", "4 4 4 1", "F F F U", "1 1 1 1", 2, 1, 2, "binary") + bytes(26),
     "colour field 'rgb' must be one packed 4-byte value"),
    (pcd_header("x y z rgba", "4 4 4 4", "F F F U", "1 1 1 2", 2, 1, 2, "binary") + bytes(40),
     "colour field 'rgba' must be one packed 4-byte value.*COUNT 2"),
    (pcd_header("x y z rgb", "4 4 4 8", "F F F F", "1 1 1 1", 1, 1, 1, "ascii") + b"1 2 3 4\n",
     "SIZE 8 TYPE F"),
    (pcd_header("x y z r g b", "4 4 4 4 1 1", "F F F F U U", "1 1 1 1 1 1", 1, 1, 1, "binary") + bytes(18),
     "colour field 'r' must be one byte"),
    (b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
     b"property short red\nproperty short green\nproperty short blue\nend_header\n1 2 3 4 5 6\n",
     "colour property 'red' must be uchar.*int16"),
])
def test_bad_input_raises_cloud_format_error(tmp_path: Path, data: bytes, message: str) -> None:
    path = write(tmp_path, data)
    with pytest.raises(CloudFormatError, match=message) as error:
        read_cloud(path)
    assert "\n" not in str(error.value)
    assert str(path) in str(error.value)


def test_point_limit_is_checked_before_the_data(tmp_path: Path) -> None:
    # A header that claims a billion points over 12 bytes of data: refused for its size, not its truncation.
    path = write(tmp_path, pcd_header(*XYZ, 10**9, 1, 10**9, "binary") + bytes(12))
    with pytest.raises(CloudFormatError, match="over the limit of 5000000"):
        read_cloud(path)
    small = write(tmp_path, pcd_header(*XYZ, 10, 1, 10, "binary") + bytes(120), "small.pcd")
    with pytest.raises(CloudFormatError, match="over the limit of 5"):
        read_cloud(small, max_points=5)
    assert len(read_cloud(small, max_points=10)) == 10
    ply = write(tmp_path, b"ply\nformat binary_little_endian 1.0\nelement vertex 2000000000\n"
                b"property float x\nproperty float y\nproperty float z\nend_header\n", "huge.ply")
    with pytest.raises(CloudFormatError, match="over the limit"):
        read_cloud(ply)


def test_missing_file_is_a_cloud_format_error(tmp_path: Path) -> None:
    with pytest.raises(CloudFormatError, match="cannot read"):
        read_cloud(tmp_path / "nowhere.pcd")


@settings(max_examples=200, deadline=2000)
@given(garbage=st.binary(max_size=3000), header=st.sampled_from([b"", b"VERSION 0.7\n", b"ply\n"]))
def test_garbage_never_hangs_or_escapes(garbage: bytes, header: bytes, tmp_path_factory) -> None:
    path = tmp_path_factory.mktemp("garbage") / "garbage.pcd"
    path.write_bytes(header + garbage)
    try:
        cloud = read_cloud(path)
    except CloudFormatError:
        return
    assert cloud.points.ndim == 2 and cloud.points.shape[1] == 3


@settings(max_examples=150, deadline=2000)
@given(cut=st.integers(0, 10_000), flips=st.lists(st.integers(0, 10_000), max_size=8))
def test_damaged_compressed_pcd_is_refused_or_read(cut: int, flips: list[int], tmp_path_factory) -> None:
    """Cutting or corrupting a real binary_compressed file gives a clean error (or, rarely, some cloud)."""
    source = FIXTURES / "compressed-sample.pcd"
    data = bytearray(source.read_bytes())
    for flip in flips:
        data[flip % len(data)] ^= 0x5A
    data = data[: max(1, len(data) - cut)]
    path = tmp_path_factory.mktemp("damaged") / "damaged.pcd"
    path.write_bytes(bytes(data))
    try:
        cloud = read_cloud(path)
    except CloudFormatError:
        return
    assert cloud.points.shape[1] == 3


# ---------------------------------------------------------------------------------------------------------
# Real captures and the reference clusters


def test_reference_clusters_load() -> None:
    chair = read_cloud(FIXTURES / "chair.pcd")
    assert len(chair) == 9219 and chair.normals is None and not chair.is_organised
    with_normals = read_cloud(FIXTURES / "chair-pcl-normals.pcd")
    assert len(with_normals) == 9218
    np.testing.assert_allclose(np.linalg.norm(with_normals.normals, axis=1), 1, atol=1e-6)
    np.testing.assert_allclose(with_normals.points[0], [0.330823, 0.4188084, 2.3098845])
    np.testing.assert_allclose(with_normals.curvature[0], 0.1450014)


@pytest.mark.parametrize(("name", "finite"), [
    ("pcl_office1_kinect_officechair_desk_bin.pcd", 254_456),
    ("pcl_kinect_officechair_drawers_bottles_floor.pcd", 259_847),
])
def test_real_organised_compressed_pcd(name: str, finite: int) -> None:
    path = real(name)
    cloud = read_cloud(path)
    assert (cloud.width, cloud.height, cloud.is_organised) == (640, 480, True)
    assert np.isfinite(cloud.points).all(axis=1).sum() == finite
    reference = np.asarray(o3d.io.read_point_cloud(str(path), remove_nan_points=False).points)
    np.testing.assert_array_equal(cloud.points, reference)


@pytest.mark.parametrize(("name", "count"), [
    ("doilab_rgbd_chair_table_bin_backpack_optical.pcd", 237_191),
    ("tum_officechairs_desk_from_depth.pcd", 248_250),
    ("nyu_diningroom_f1_from_depth.pcd", 209_236),
    ("esanet_kinect2_sofa_coffeetable_from_depth_APPROX.pcd", 192_336),
])
def test_real_unorganised_compressed_pcd(name: str, count: int) -> None:
    path = real(name)
    cloud = read_cloud(path)
    assert (len(cloud), cloud.height) == (count, 1)
    np.testing.assert_array_equal(cloud.points, np.asarray(o3d.io.read_point_cloud(str(path)).points))


def test_real_binary_ply() -> None:
    path = real("sunrgbd_000017_bedroom.ply")
    cloud = read_cloud(path)
    assert len(cloud) == 50_000
    np.testing.assert_array_equal(cloud.points, np.asarray(o3d.io.read_point_cloud(str(path)).points))


def test_binary_640x480_loads_fast(tmp_path: Path) -> None:
    rng = np.random.default_rng(0)
    points = rng.normal(size=(640 * 480, 3)).astype(np.float32)
    points[rng.random(len(points)) < 0.2] = np.nan
    colours = rng.integers(0, 256, size=(640 * 480, 3), dtype=np.uint8)
    path = tmp_path / "frame.pcd"
    write_pcd(path, points, points, width=640, height=480, colours=colours)
    read_cloud(path)
    start = time.process_time()  # CPU time: other jobs on the machine do not count
    cloud = read_cloud(path)
    elapsed = time.process_time() - start
    np.testing.assert_array_equal(cloud.points, points.astype(np.float64))
    np.testing.assert_array_equal(cloud.colours, colours)
    assert elapsed < 0.1  # typically ~10 ms


# ---------------------------------------------------------------------------------------------------------
# Depth images


def test_read_intrinsics_open3d_layout() -> None:
    intrinsics = read_intrinsics(real("nyu_diningroom_intrinsics.json"))
    assert intrinsics == CameraIntrinsics(640, 480, 518.0, 519.0, 325.5, 253.5, 1000.0)
    assert read_intrinsics(real("tum_officechairs_desk_intrinsics.json")).depth_scale == 5000.0


def test_read_intrinsics_plain_keys_and_errors(tmp_path: Path) -> None:
    path = tmp_path / "k.json"
    path.write_text(json.dumps({"width": 4, "height": 3, "fx": 2.0, "fy": 3.0, "cx": 1.5, "cy": 1.0}))
    assert read_intrinsics(path) == CameraIntrinsics(4, 3, 2.0, 3.0, 1.5, 1.0, None)
    path.write_text("{not json")
    with pytest.raises(CloudFormatError, match="not an intrinsics JSON"):
        read_intrinsics(path)


def expected_back_projection(depth_metres: np.ndarray, intrinsics: CameraIntrinsics) -> np.ndarray:
    rows, columns = np.indices(depth_metres.shape)
    z = np.where(depth_metres > 0, depth_metres, np.nan)
    return np.stack([(columns - intrinsics.cx) * z / intrinsics.fx, (rows - intrinsics.cy) * z / intrinsics.fy,
                     z], axis=-1).reshape(-1, 3)


def test_png_millimetres_with_default_kinect_intrinsics(tmp_path: Path) -> None:
    rng = np.random.default_rng(1)
    depth = rng.integers(0, 6000, size=(480, 640)).astype(np.uint16)
    depth[:10] = 0
    Image.fromarray(depth).save(tmp_path / "depth.png")
    cloud = read_depth_image(tmp_path / "depth.png")
    assert (cloud.width, cloud.height, cloud.is_organised) == (640, 480, True)
    np.testing.assert_allclose(cloud.points, expected_back_projection(depth / 1000.0, KINECT_V1))
    assert np.isnan(cloud.points[: 10 * 640]).all()
    # pixel (u=400, v=300) at 2 m: x = (400 - 319.5) * 2 / 525
    depth[300, 400] = 2000
    Image.fromarray(depth).save(tmp_path / "depth.png")
    np.testing.assert_allclose(read_depth_image(tmp_path / "depth.png").points[300 * 640 + 400],
                               [80.5 * 2 / 525, 60.5 * 2 / 525, 2.0])


def test_pgm_is_big_endian(tmp_path: Path) -> None:
    depth = np.array([[0, 1000, 2561], [258, 65535, 1]], dtype=np.uint16)
    (tmp_path / "d.pgm").write_bytes(b"P5\n# NYU\n3 2\n65535\n" + depth.astype(">u2").tobytes())
    intrinsics = CameraIntrinsics(3, 2, 1.0, 1.0, 1.0, 0.5)
    cloud = read_depth_image(tmp_path / "d.pgm", intrinsics)
    np.testing.assert_allclose(cloud.points, expected_back_projection(depth / 1000.0, intrinsics))


def test_float_tiff_is_in_metres(tmp_path: Path) -> None:
    depth = np.array([[0.0, 1.25], [np.nan, 3.5]], dtype=np.float32)
    Image.fromarray(depth, mode="F").save(tmp_path / "d.tiff")
    intrinsics = CameraIntrinsics(2, 2, 2.0, 2.0, 0.5, 0.5)
    cloud = read_depth_image(tmp_path / "d.tiff", intrinsics)
    np.testing.assert_allclose(cloud.points, expected_back_projection(np.nan_to_num(depth), intrinsics))


def test_depth_image_size_must_match_intrinsics(tmp_path: Path) -> None:
    Image.fromarray(np.ones((10, 12), dtype=np.uint16)).save(tmp_path / "small.png")
    with pytest.raises(CloudFormatError, match="12x10 but the intrinsics are for 640x480"):
        read_depth_image(tmp_path / "small.png")
    Image.fromarray(np.zeros((4, 4, 3), dtype=np.uint8)).save(tmp_path / "colour.png")
    with pytest.raises(CloudFormatError, match="not a depth image"):
        read_depth_image(tmp_path / "colour.png", CameraIntrinsics(4, 4, 1, 1, 2, 2))
    (tmp_path / "bad.pgm").write_bytes(b"P5\n3 2\n65535\n" + bytes(5))
    with pytest.raises(CloudFormatError, match="truncated PGM"):
        read_depth_image(tmp_path / "bad.pgm", CameraIntrinsics(3, 2, 1, 1, 1, 1))


@pytest.mark.parametrize(("depth", "intrinsics", "derived"), [
    ("tum_officechairs_desk_depth.png", "tum_officechairs_desk_intrinsics.json",
     "tum_officechairs_desk_from_depth.pcd"),
    ("nyu_diningroom_f1_depth.pgm", "nyu_diningroom_intrinsics.json", "nyu_diningroom_f1_from_depth.pcd"),
    ("esanet_kinect2_sofa_coffeetable_depth.png", "esanet_kinect2_sofa_coffeetable_intrinsics_APPROX.json",
     "esanet_kinect2_sofa_coffeetable_from_depth_APPROX.pcd"),
])
def test_real_depth_images_match_their_derived_clouds(depth: str, intrinsics: str, derived: str) -> None:
    """The reference's derived PCDs are the same back-projection with depth-0 pixels dropped."""
    cloud = read_depth_image(real(depth), real(intrinsics))
    finite = cloud.points[np.isfinite(cloud.points).all(axis=1)]
    expected = read_cloud(real(derived)).points
    assert finite.shape == expected.shape
    np.testing.assert_allclose(finite, expected, atol=1e-6)


def test_real_depth_png_scale_argument_overrides_intrinsics() -> None:
    path, intrinsics = real("tum_officechairs_desk_depth.png"), real("tum_officechairs_desk_intrinsics.json")
    in_metres = read_depth_image(path, intrinsics)
    as_millimetres = read_depth_image(path, intrinsics, depth_scale=1000.0)
    np.testing.assert_allclose(as_millimetres.points, in_metres.points * 5, equal_nan=True)


# ---------------------------------------------------------------------------------------------------------
# Colours


byte_colours = st.integers(0, 255)


def unpack(packed: np.ndarray) -> np.ndarray:
    """Reference unpacking by shifts, independent of the reader's byte gather."""
    packed = packed.astype(np.uint32)
    return np.column_stack([(packed >> 16) & 255, (packed >> 8) & 255, packed & 255]).astype(np.uint8)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(count=st.integers(1, 50), with_normals=st.booleans(), binary=st.booleans(), data=st.data())
def test_pcd_colour_round_trip_filters_like_points(tmp_path: Path, count: int, with_normals: bool, binary: bool,
                                                   data: st.DataObject) -> None:
    """Unorganised: the colours of dropped NaN points go with them, the rest stay aligned with their points."""
    points = data.draw(arrays(np.float32, (count, 3), elements=finite_coordinates))
    points[data.draw(arrays(np.bool_, count))] = np.nan
    colours = data.draw(arrays(np.uint8, (count, 3), elements=byte_colours))
    normals = points[::-1].copy() if with_normals else None
    path = tmp_path / "colour.pcd"
    write_pcd(path, points, normals, binary=binary, colours=colours)
    cloud = read_cloud(path)
    kept = np.isfinite(points).all(axis=1)
    np.testing.assert_array_equal(cloud.points, points[kept].astype(np.float64))
    np.testing.assert_array_equal(cloud.colours, colours[kept])
    assert cloud.colours.dtype == np.uint8 and cloud.colours.shape == (kept.sum(), 3)
    if with_normals:
        np.testing.assert_array_equal(cloud.normals, normals[kept].astype(np.float64))


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(width=st.integers(2, 9), height=st.integers(2, 7), binary=st.booleans(), data=st.data())
def test_pcd_colour_round_trip_organised_keeps_every_pixel(tmp_path: Path, width: int, height: int, binary: bool,
                                                           data: st.DataObject) -> None:
    count = width * height
    points = data.draw(arrays(np.float32, (count, 3), elements=finite_coordinates))
    points[data.draw(arrays(np.bool_, count))] = np.nan
    colours = data.draw(arrays(np.uint8, (count, 3), elements=byte_colours))
    path = tmp_path / "organised.pcd"
    write_pcd(path, points, width=width, height=height, binary=binary, colours=colours)
    cloud = read_cloud(path)
    assert (cloud.width, cloud.height, len(cloud)) == (width, height, count)
    np.testing.assert_array_equal(cloud.points, points.astype(np.float64))
    np.testing.assert_array_equal(cloud.colours, colours)  # NaN points keep their pixel's colour


def test_clouds_without_colour_have_none(tmp_path: Path) -> None:
    write_pcd(tmp_path / "c.pcd", np.ones((3, 3)))
    write_ply(tmp_path / "c.ply", np.ones((3, 3)))
    assert read_cloud(tmp_path / "c.pcd").colours is None
    assert read_cloud(tmp_path / "c.ply").colours is None
    assert Cloud(np.zeros((1, 3)), None, 1, 1, None).colours is None  # positional calls still work


def packed_records(kind: str, name: str, packed: np.ndarray, points: np.ndarray) -> tuple[np.ndarray, bytes]:
    """x y z and a packed colour field of TYPE ``kind`` (F: the uint32's bits as float32), binary records."""
    dtype = np.dtype([("x", "<f4"), ("y", "<f4"), ("z", "<f4"), (name, {"F": "<f4", "U": "<u4", "I": "<i4"}[kind])])
    records = np.zeros(len(points), dtype=dtype)
    records["x"], records["y"], records["z"] = points.T
    records[name] = packed.astype("<u4").view(dtype[name])  # the same 4 bytes, whatever the TYPE
    return records, dtype


def pcd_body(records: np.ndarray, dtype: np.dtype, data: str, ascii_value=None) -> bytes:
    if data == "binary":
        return records.tobytes()
    if data == "binary_compressed":
        columns = b"".join(np.ascontiguousarray(records[name]).tobytes() for name in dtype.names)
        body = lzf_literals(columns)
        return struct.pack("<II", len(body), len(columns)) + body
    return "".join(f"{record[0]:.9g} {record[1]:.9g} {record[2]:.9g} {ascii_value(record[3])}\n"
                   for record in records).encode()


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(kind=st.sampled_from("FUI"), name=st.sampled_from(["rgb", "rgba"]),
       data_kind=st.sampled_from(["ascii", "binary", "binary_compressed"]), organised=st.booleans(),
       data=st.data())
def test_packed_colour_types(tmp_path: Path, kind: str, name: str, data_kind: str, organised: bool,
                             data: st.DataObject) -> None:
    """F (PCL's float bit-cast), U and I packed colours, in all three DATA forms; for ``rgba`` the top byte is
    alpha and ignored. ASCII F is the float text whose bits are the colour (alpha 0, so a denormal)."""
    count = 12
    points = data.draw(arrays(np.float32, (count, 3), elements=finite_coordinates))
    points[data.draw(arrays(np.bool_, count))] = np.nan
    packed = data.draw(arrays(np.uint32, count, elements=st.integers(0, 2**24 - 1)))
    if name == "rgba" and data_kind != "ascii":
        packed = packed | (data.draw(arrays(np.uint32, count, elements=st.integers(0, 255))) << 24)
    elif name == "rgba" and kind != "F":
        packed = packed | np.uint32(0xFF << 24)  # opaque; as I it prints negative
    records, dtype = packed_records(kind, name, packed, points)
    width, height = (4, 3) if organised else (count, 1)
    body = pcd_body(records, dtype, data_kind, ascii_value=lambda v: f"{v:.9g}" if kind == "F" else str(v))
    path = tmp_path / "packed.pcd"
    path.write_bytes(pcd_header(f"x y z {name}", "4 4 4 4", f"F F F {kind}", "1 1 1 1", width, height, count,
                                data_kind) + body)
    cloud = read_cloud(path)
    kept = np.ones(count, bool) if organised else np.isfinite(points).all(axis=1)
    np.testing.assert_array_equal(cloud.colours, unpack(packed)[kept])


@pytest.mark.parametrize(("kind", "text", "rgb"), [
    ("F", "4.2108e-39", (0x2D, 0xD9, 0xFF)),  # old PCL: the float's text; bits 0x002DD9FF
    ("F", "16711680", (255, 0, 0)),  # PCL >= 1.8 prints a TYPE F rgb as its uint32
    ("F", "4278190335", (0, 0, 255)),  # 0xFF0000FF: opaque blue, NaN as a float, so only the integer holds it
    ("F", "0", (0, 0, 0)),
    ("U", "4278190335", (0, 0, 255)),
    ("I", "-16776961", (0, 0, 255)),  # 0xFF0000FF as int32
    ("I", "65280", (0, 255, 0)),
])
def test_ascii_packed_rgb_text(tmp_path: Path, kind: str, text: str, rgb: tuple[int, int, int]) -> None:
    path = write(tmp_path, pcd_header("x y z rgb", "4 4 4 4", f"F F F {kind}", "1 1 1 1", 1, 1, 1, "ascii")
                 + f"1 2 3 {text}\n".encode())
    assert read_cloud(path).colours.tolist() == [list(rgb)]


@pytest.mark.parametrize("data_kind", ["ascii", "binary", "binary_compressed"])
def test_pcd_separate_rgb_bytes(tmp_path: Path, data_kind: str) -> None:
    dtype = np.dtype([("x", "<f4"), ("r", "u1"), ("y", "<f4"), ("g", "u1"), ("b", "u1"), ("z", "<f4")])
    rng = np.random.default_rng(5)
    records = np.zeros(20, dtype=dtype)
    for axis in "xyz":
        records[axis] = rng.normal(size=20)
    for channel in "rgb":
        records[channel] = rng.integers(0, 256, 20)
    records["x"][3] = np.nan
    if data_kind == "ascii":
        body = "".join(" ".join(f"{value:.9g}" for value in record) + "\n" for record in records).encode()
    else:
        body = pcd_body(records, dtype, data_kind)
    path = write(tmp_path, pcd_header("x r y g b z", "4 1 4 1 1 4", "F U F U U F", "1 1 1 1 1 1", 20, 1, 20,
                                      data_kind) + body)
    kept = np.arange(20) != 3
    np.testing.assert_array_equal(read_cloud(path).colours,
                                  np.column_stack([records["r"], records["g"], records["b"]])[kept])


def test_mixed_layout_reads_the_u4_rgb_field(tmp_path: Path) -> None:
    records, _ = mixed_layout_records(50)
    path = write(tmp_path, pcd_header(*MIXED_FIELDS, 50, 1, 50, "binary") + records.tobytes())
    np.testing.assert_array_equal(read_cloud(path).colours, unpack(records["rgb"]))


def test_open3d_compressed_colours_read_back(tmp_path: Path) -> None:
    """Open3D's binary_compressed writer (real LZF back references) with colours; and it reads ours."""
    rng = np.random.default_rng(2)
    points = np.repeat(rng.normal(size=(50, 3)), 40, axis=0)
    colours = np.repeat(rng.integers(0, 256, size=(50, 3), dtype=np.uint8), 40, axis=0)
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    cloud.colors = o3d.utility.Vector3dVector(colours / 255.0)
    path = tmp_path / "o3d.pcd"
    assert o3d.io.write_point_cloud(str(path), cloud, write_ascii=False, compressed=True)
    np.testing.assert_array_equal(read_cloud(path).colours, colours)
    for binary in (True, False):
        write_pcd(tmp_path / "ours.pcd", points, colours=colours, binary=binary)
        write_ply(tmp_path / "ours.ply", points, colours=colours, binary=binary)
        for name in ("ours.pcd", "ours.ply"):
            theirs = np.asarray(o3d.io.read_point_cloud(str(tmp_path / name)).colors)
            np.testing.assert_array_equal(np.round(theirs * 255), colours)


@settings(max_examples=50, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(points=arrays(np.float32, st.tuples(st.integers(1, 40), st.just(3)), elements=finite_coordinates),
       with_normals=st.booleans(), binary=st.booleans(), data=st.data())
def test_ply_colour_round_trip(tmp_path: Path, points: np.ndarray, with_normals: bool, binary: bool,
                               data: st.DataObject) -> None:
    colours = data.draw(arrays(np.uint8, (len(points), 3), elements=byte_colours))
    normals = -points if with_normals else None
    path = tmp_path / "colour.ply"
    write_ply(path, points, normals, binary=binary, colours=colours)
    cloud = read_cloud(path)
    np.testing.assert_array_equal(cloud.points, points.astype(np.float64))
    np.testing.assert_array_equal(cloud.colours, colours)
    assert cloud.colours.dtype == np.uint8


@pytest.mark.parametrize("names", [("red", "green", "blue"), ("diffuse_red", "diffuse_green", "diffuse_blue"),
                                   ("r", "g", "b")])
@pytest.mark.parametrize("file_format", ["ascii", "binary_little_endian", "binary_big_endian"])
def test_ply_colour_property_names(tmp_path: Path, names: tuple[str, str, str], file_format: str) -> None:
    order = ">" if file_format == "binary_big_endian" else "<"
    dtype = np.dtype([("x", order + "f4"), (names[2], "u1"), ("y", order + "f4"), ("z", order + "f4"),
                      (names[0], "u1"), ("alpha", "u1"), (names[1], "u1")])
    records = np.zeros(3, dtype=dtype)
    records["x"], records["y"], records["z"] = [1, np.nan, 3], [4, 5, 6], [7, 8, 9]
    records[names[0]], records[names[1]], records[names[2]] = [10, 20, 30], [40, 50, 60], [70, 80, 255]
    header = (f"ply\nformat {file_format} 1.0\nelement vertex 3\nproperty float x\nproperty uchar {names[2]}\n"
              f"property float y\nproperty float z\nproperty uchar {names[0]}\nproperty uchar alpha\n"
              f"property uchar {names[1]}\nend_header\n").encode()
    if file_format == "ascii":
        body = "".join(" ".join(str(value) for value in record.tolist()) + "\n" for record in records).encode()
    else:
        body = records.tobytes()
    cloud = read_cloud(write(tmp_path, header + body, "c.ply"))
    assert cloud.colours.tolist() == [[10, 40, 70], [30, 60, 255]]  # the NaN vertex and its colour dropped


def test_ply_float_colours_are_scaled(tmp_path: Path) -> None:
    path = write(tmp_path, b"ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
                 b"property float z\nproperty float red\nproperty float green\nproperty float blue\nend_header\n"
                 b"1 2 3 0 0.5 1\n4 5 6 1 0.2 0\n", "f.ply")
    assert read_cloud(path).colours.tolist() == [[0, 128, 255], [255, 51, 0]]


def test_writers_take_float_and_integer_colours_and_check_them(tmp_path: Path) -> None:
    points = np.zeros((2, 3))
    write_pcd(tmp_path / "c.pcd", points, colours=np.array([[0.0, 0.5, 1.0], [1.0, 0.2, 0.0]]))
    assert read_cloud(tmp_path / "c.pcd").colours.tolist() == [[0, 128, 255], [255, 51, 0]]
    write_ply(tmp_path / "c.ply", points, colours=np.array([[1, 2, 3], [255, 0, 9]]))
    assert read_cloud(tmp_path / "c.ply").colours.tolist() == [[1, 2, 3], [255, 0, 9]]
    with pytest.raises(ValueError, match=r"colours must be \(2, 3\)"):
        write_pcd(tmp_path / "c.pcd", points, colours=np.zeros((3, 3), np.uint8))
    with pytest.raises(ValueError, match=r"\[0, 1\]"):
        write_ply(tmp_path / "c.ply", points, colours=np.full((2, 3), 2.0))
    with pytest.raises(ValueError, match=r"\[0, 255\]"):
        write_pcd(tmp_path / "c.pcd", points, colours=np.full((2, 3), 256))


@settings(max_examples=100, deadline=2000)
@given(cut=st.integers(0, 400), flips=st.lists(st.integers(0, 400), max_size=6),
       data_kind=st.sampled_from(["ascii", "binary"]))
def test_damaged_colour_pcd_is_refused_or_read(cut: int, flips: list[int], data_kind: str,
                                               tmp_path_factory) -> None:
    directory = tmp_path_factory.mktemp("damaged")
    rng = np.random.default_rng(4)
    write_pcd(directory / "c.pcd", rng.normal(size=(8, 3)), binary=data_kind == "binary",
              colours=rng.integers(0, 256, (8, 3), dtype=np.uint8))
    data = bytearray((directory / "c.pcd").read_bytes())
    for flip in flips:
        data[flip % len(data)] ^= 0x5A
    (directory / "c.pcd").write_bytes(bytes(data[: max(1, len(data) - cut)]))
    try:
        cloud = read_cloud(directory / "c.pcd")
    except CloudFormatError as error:
        assert "\n" not in str(error)
        return
    assert cloud.colours is None or cloud.colours.shape == (len(cloud), 3)


REAL_COLOUR_CLOUDS = ["pcl_office1_kinect_officechair_desk_bin.pcd", "pcl_kinect_officechair_drawers_bottles_floor.pcd",
                      "doilab_rgbd_chair_table_bin_backpack_optical.pcd", "tum_officechairs_desk_from_depth.pcd",
                      "nyu_diningroom_f1_from_depth.pcd", "nyu_diningroom_f3_from_depth.pcd",
                      "nyu_diningroom_f5_from_depth.pcd", "esanet_kinect2_sofa_coffeetable_from_depth_APPROX.pcd",
                      "sunrgbd_000017_bedroom.ply"]


@pytest.mark.parametrize("name", REAL_COLOUR_CLOUDS)
def test_real_capture_colours_match_open3d(name: str) -> None:
    """The PCL captures' rgb is TYPE F (bit-cast), the derived ones' TYPE U; Open3D reads both the same."""
    path = real(name)
    cloud = read_cloud(path)
    assert cloud.colours is not None and cloud.colours.shape == (len(cloud), 3)
    assert cloud.colours.dtype == np.uint8
    theirs = np.asarray(o3d.io.read_point_cloud(str(path), remove_nan_points=not cloud.is_organised).colors)
    np.testing.assert_array_equal(cloud.colours, np.round(theirs * 255))
    # sensible: a real scene is neither black nor one flat colour, and its channels differ
    assert 40 < cloud.colours.mean() < 220 and cloud.colours.std(axis=0).min() > 20


def test_depth_image_with_colour_png(tmp_path: Path) -> None:
    rng = np.random.default_rng(6)
    depth = rng.integers(0, 4000, size=(6, 8)).astype(np.uint16)
    depth[0, :3] = 0
    colour = rng.integers(0, 256, size=(6, 8, 3), dtype=np.uint8)
    Image.fromarray(depth).save(tmp_path / "depth.png")
    Image.fromarray(colour).save(tmp_path / "colour.png")
    intrinsics = CameraIntrinsics(8, 6, 5.0, 5.0, 3.5, 2.5)
    cloud = read_depth_image(tmp_path / "depth.png", intrinsics, colour=tmp_path / "colour.png")
    np.testing.assert_array_equal(cloud.colours, colour.reshape(-1, 3))  # row-major, one row per pixel
    assert np.isnan(cloud.points[:3]).all()  # missing depth keeps its pixel's colour
    np.testing.assert_allclose(cloud.points, expected_back_projection(depth / 1000.0, intrinsics))
    assert read_depth_image(tmp_path / "depth.png", intrinsics).colours is None
    rgba = np.dstack([colour, np.full((6, 8), 7, np.uint8)])
    Image.fromarray(rgba).save(tmp_path / "rgba.png")
    np.testing.assert_array_equal(
        read_depth_image(tmp_path / "depth.png", intrinsics, colour=tmp_path / "rgba.png").colours,
        colour.reshape(-1, 3))


def test_colour_png_must_match_the_depth_image(tmp_path: Path) -> None:
    Image.fromarray(np.ones((6, 8), dtype=np.uint16)).save(tmp_path / "depth.png")
    Image.fromarray(np.zeros((6, 9, 3), dtype=np.uint8)).save(tmp_path / "wide.png")
    intrinsics = CameraIntrinsics(8, 6, 5.0, 5.0, 3.5, 2.5)
    cases = [("wide.png", "colour image is 9x6 but the depth image is 8x6"),
             ("depth.png", "image mode I;16 is not an 8-bit RGB colour image"),
             ("nowhere.png", "cannot read")]
    (tmp_path / "text.png").write_text("not an image")
    cases.append(("text.png", "not a colour image"))
    for name, message in cases:
        with pytest.raises(CloudFormatError, match=message) as error:
            read_depth_image(tmp_path / "depth.png", intrinsics, colour=tmp_path / name)
        assert "\n" not in str(error.value) and name in str(error.value)


@pytest.mark.parametrize(("stem", "depth", "intrinsics", "derived"), [
    ("tum_officechairs_desk", "depth.png", "tum_officechairs_desk_intrinsics.json", "from_depth.pcd"),
    ("nyu_diningroom_f1", "depth.pgm", "nyu_diningroom_intrinsics.json", "from_depth.pcd"),
    ("esanet_kinect2_sofa_coffeetable", "depth.png", "esanet_kinect2_sofa_coffeetable_intrinsics_APPROX.json",
     "from_depth_APPROX.pcd"),
])
def test_real_depth_and_colour_match_their_derived_clouds(stem: str, depth: str, intrinsics: str,
                                                          derived: str) -> None:
    """The reference's derived PCDs took each kept pixel's colour from the registered colour image."""
    cloud = read_depth_image(real(f"{stem}_{depth}"), real(intrinsics), colour=real(f"{stem}_color.png"))
    finite = np.isfinite(cloud.points).all(axis=1)
    np.testing.assert_array_equal(cloud.colours[finite], read_cloud(real(f"{stem}_{derived}")).colours)
