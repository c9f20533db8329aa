"""``qsn3d render SCENE -o FILE.png|.svg``: the top view (Figs. 6 and 7) and the camera view of a scene.

SCENE is a scene JSON file, a point cloud (PCD or PLY; a ``*.layout.json`` is rendered as a
synthetic capture first) that perception segments and classifies, or the id of a stored scene
(``s3``, from the store in ``--data DIR``). For a point cloud the camera view shows the cloud itself,
coloured by cluster with the floor greyed; for a scene JSON or a stored scene (no cloud is kept) it
shows each object's box projected into the image.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

import numpy as np
from qsn3d.kb.scene_format import load_scene
from qsn3d.server.facts_cli import add_parameter_option, parameters
from qsn3d.server.render import FORMATS, VIEWS, render_scene
from qsn3d.server.store import DATABASE_NAME, SceneStore, add_store_option, default_data_dir, is_postgres_url

CLOUD_SUFFIXES = (".pcd", ".ply")
LAYOUT_SUFFIX = ".layout.json"
# Cluster labels of perception.pipeline.Segmentation that are not objects: -1 floor, -2 wall, -3 unclustered.
FLOOR, OTHER = -1, -3
CENTRE_TOLERANCE = 1e-3  # metres: perceived centres are rounded to 0.1 mm


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "render", help="draw a scene: top view with the LoRS/DRS regions, camera view (PNG or SVG)")
    parser.add_argument("scene", metavar="SCENE",
                        help="a scene .json (see README), a point cloud (.pcd, .ply) or a stored scene's id (s3)")
    parser.add_argument("-o", "--output", metavar="FILE", required=True, help="the picture, .png or .svg")
    parser.add_argument("--view", choices=VIEWS, default="both",
                        help="top: the floor from above (Figs. 6 and 7); camera: the Kinect's image; both (default)")
    parser.add_argument("--vague", action="store_true",
                        help="shade the vague boundaries of graded locations (location_vagueness, distance_vagueness)")
    add_store_option(parser, " that a stored id is read from")
    add_parameter_option(parser)
    parser.set_defaults(func=run)


def is_stored_id(spec: str) -> bool:
    """``s`` and digits, as the store gives ids (server/store.py)."""
    return len(spec) >= 2 and spec[0] == "s" and spec[1:].isdigit()


def stored_scene(identifier: str, data_dir: str | Path | None) -> dict[str, Any]:
    """The stored scene ``identifier`` from the store in ``data_dir``."""
    location = str(data_dir) if data_dir is not None else str(default_data_dir())
    if not is_postgres_url(location) and not (Path(location) / DATABASE_NAME).exists():
        raise ValueError(f"{identifier}: there is no scene store in {location} (give --store DIR|URL)")
    store = SceneStore.open(location)
    try:
        stored = store.get(identifier)
    finally:
        store.close()
    if stored is None:
        raise ValueError(f"{identifier}: no stored scene with this id in {location}")
    return stored.scene


def perceived_scene(path: Path) -> tuple[dict[str, Any], dict[str, Any]]:
    """The scene perception finds in a capture, and its cloud for the camera view.

    The cloud is the downsampled camera-frame cloud that the segmentation worked on, each point
    labelled with the index of its object in the scene (-1 floor, -3 anything else). Perception
    returns only the objects, so the segmentation is run again with the same options (it is
    deterministic, and cheap beside classification) and each accepted cluster is found by its centre.
    """
    from qsn3d.perception.pipeline import SegmentSettings, segment  # Open3D: only when a cloud is drawn
    from qsn3d.server.capture import DEFAULT_OPTIONS, perceive_points, read_capture
    points, colours = read_capture(path)
    name = path.name[: -len(LAYOUT_SUFFIX)] if path.name.lower().endswith(LAYOUT_SUFFIX) else path.stem
    scene = perceive_points(points, scene_id=name or "scene", colours=colours).scene
    segmentation = segment(points, SegmentSettings(background_facing=DEFAULT_OPTIONS["background_facing"]),
                           seed=int(DEFAULT_OPTIONS["seed"]))
    centres = np.array([obj["centre"] for obj in scene["objects"]], dtype=float).reshape(-1, 3)
    object_of_cluster = np.full(len(segmentation.clusters) + 3, OTHER, dtype=np.int64)  # index: label + 3
    object_of_cluster[FLOOR + 3] = FLOOR
    for index, cluster in enumerate(segmentation.clusters):
        if len(centres) == 0:
            break
        distance = np.abs(centres - np.asarray(cluster.geometry.centre, dtype=float)).max(axis=1)
        nearest = int(np.argmin(distance))
        if distance[nearest] <= CENTRE_TOLERANCE:
            object_of_cluster[index + 3] = nearest
    labels = object_of_cluster[segmentation.labels + 3]  # (K,) object index, -1 floor, -3 other
    return scene, {"points": segmentation.points_camera, "labels": labels}


def load_render_input(spec: str, data_dir: str | Path | None = None
                      ) -> tuple[dict[str, Any], dict[str, Any] | None]:
    """The scene that SCENE names and, for a point cloud, the cloud for the camera view."""
    path = Path(spec)
    lowered = path.name.lower()
    if lowered.endswith(CLOUD_SUFFIXES) or lowered.endswith(LAYOUT_SUFFIX):
        return perceived_scene(path)
    if lowered.endswith(".json"):
        return load_scene(path), None
    if is_stored_id(spec) and not path.exists():
        return stored_scene(spec, data_dir), None
    raise ValueError(f"{spec}: not a scene .json, a point cloud (.pcd, .ply) or a stored scene id (s1, s2, ...)")


def run(args: argparse.Namespace) -> int:
    output = Path(args.output)
    if output.suffix.lower() not in FORMATS:
        raise ValueError(f"-o {args.output}: the picture must end in .png or .svg")
    if not output.parent.is_dir():
        raise OSError(f"-o {args.output}: no such directory {str(output.parent)!r}")
    params = parameters(args.set)
    scene, cloud = load_render_input(args.scene, args.data)
    render_scene(scene, output, view=args.view, params=params, cloud=cloud, vague=args.vague)
    print(f"wrote {output}", file=sys.stderr)
    return 0
