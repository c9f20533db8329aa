"""``qsn3d facts SCENE.json``: the qualitative facts the knowledge base derives for a scene."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from qsn3d.kb import api
from qsn3d.kb.fact_text import prolog_text
from qsn3d.kb.scene_format import load_scene, parse_param_assignment


def add_parameter_option(parser: argparse.ArgumentParser) -> None:
    """``--set NAME=VALUE`` (repeatable): knowledge-base parameters, as in kb/params.pl."""
    parser.add_argument(
        "--set",
        metavar="NAME=VALUE",
        action="append",
        default=[],
        help="override a parameter: distance_threshold (d_n, metres), location_angles (e.g. 80,100), "
        "location_labels, distance_bounds, distance_labels, close_distance (metres), ...",
    )


def parameters(assignments: list[str]) -> dict[str, Any]:
    return dict(parse_param_assignment(text) for text in assignments)


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("facts", help="print the qualitative facts derived for a scene JSON")
    parser.add_argument("scene", metavar="SCENE.json")
    parser.add_argument("--format", choices=["prolog", "json"], default="prolog")
    add_parameter_option(parser)
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    params = parameters(args.set)
    scene = load_scene(args.scene)
    derived = api.derive(scene, params)
    if args.format == "prolog":
        sys.stdout.write(prolog_text(f"qualitative facts of scene {scene['id']} (QSn3D, Table 1)", derived["clauses"]))
    else:
        json.dump({"id": scene["id"], "facts": derived["clauses"], "terms": derived["terms"]}, sys.stdout, indent=1)
        sys.stdout.write("\n")
    return 0
