"""``qsn3d render SCENE -o FILE.png|.svg``: the top view (Figs. 6 and 7) and the camera view of a scene."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from kb.scene_format import load_scene
from server.facts_cli import add_parameter_option, parameters
from server.render import FORMATS, VIEWS, render_scene


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "render", help="draw a scene: top view with the LoRS/DRS regions, camera view (PNG or SVG)")
    parser.add_argument("scene", metavar="SCENE.json", help="a scene in the scene format (see README)")
    parser.add_argument("-o", "--output", metavar="FILE", required=True, help="the picture, .png or .svg")
    parser.add_argument("--view", choices=VIEWS, default="both",
                        help="top: the floor from above (Figs. 6 and 7); camera: the Kinect's image; both (default)")
    parser.add_argument("--vague", action="store_true",
                        help="shade the vague boundaries of graded locations (location_vagueness, distance_vagueness)")
    add_parameter_option(parser)
    parser.set_defaults(func=run)


def load_render_input(spec: str) -> dict[str, Any]:
    """The scene that SCENE names; only scene JSON files so far (point clouds and stored ids later)."""
    path = Path(spec)
    if path.suffix.lower() != ".json":
        raise ValueError(f"{spec}: qsn3d render reads a scene .json file (point clouds and stored ids are not "
                         "supported yet)")
    return load_scene(path)


def run(args: argparse.Namespace) -> int:
    output = Path(args.output)
    if output.suffix.lower() not in FORMATS:
        raise ValueError(f"-o {args.output}: the picture must end in .png or .svg")
    params = parameters(args.set)
    scene = load_render_input(args.scene)
    render_scene(scene, output, view=args.view, params=params, vague=args.vague)
    print(f"wrote {output}", file=sys.stderr)
    return 0
