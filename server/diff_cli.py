"""``qsn3d diff A B``: what changed from scene A to scene B, and the steps that put B back as A was.

A and B are each a scene JSON file (a path that exists, or any argument ending in ``.json``) or the
id of a stored scene in the scene store (``--data DIR``). The steps are checked in Prolog before
they are printed (kb/diff.pl, tidy_steps/5): applied to B they must give A's facts.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from qsn3d.kb import reasoning
from qsn3d.kb.scene_format import SceneError, load_scene
from qsn3d.server.store import SceneStore, add_store_option, default_data_dir, is_postgres_url


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("diff", help="what changed between two scenes, and the steps to tidy it back")
    parser.add_argument("before", metavar="A", help="the tidy scene: a scene JSON file or a stored scene id")
    parser.add_argument("after", metavar="B", help="the later scene: a scene JSON file or a stored scene id")
    add_store_option(parser, ", for stored ids")
    parser.add_argument("--format", choices=["text", "json"], default="text")
    parser.set_defaults(func=run)


def is_file_argument(argument: str) -> bool:
    return argument.endswith(".json") or Path(argument).is_file()


def load_scenes(arguments: list[str], data: str | None) -> list[dict[str, Any]]:
    """The scenes the arguments name; the store is opened only when a stored id is named."""
    scenes: list[dict[str, Any] | None] = [load_scene(a) if is_file_argument(a) else None for a in arguments]
    if any(scene is None for scene in scenes):
        data_dir = data if data and is_postgres_url(data) else Path(data) if data else default_data_dir()
        if isinstance(data_dir, Path) and not data_dir.is_dir():
            raise SceneError(f"no scene store at {data_dir} (and no such scene file)")
        store = SceneStore.open(data_dir)
        try:
            for i, argument in enumerate(arguments):
                if scenes[i] is None:
                    stored = store.get(argument)
                    if stored is None:
                        raise SceneError(f"no stored scene {argument[:40]!r} in {data_dir} (and no such scene file)")
                    scenes[i] = stored.scene
        finally:
            store.close()
    return [scene for scene in scenes if scene is not None]


def run(args: argparse.Namespace) -> int:
    before, after = load_scenes([args.before, args.after], args.data)
    result = reasoning.diff(before, after)
    if args.format == "json":
        json.dump(result, sys.stdout, indent=1)
        sys.stdout.write("\n")
        return 0
    out = sys.stdout
    out.write("changes:\n")
    for change in result["changes"] or ["none"]:
        out.write(f"  {change}\n")
    out.write("steps:\n")
    for number, step in enumerate(result["steps"], 1):
        out.write(f"  {number}. {step['text']}\n")
    if not result["steps"]:
        out.write("  none: the scenes agree\n")
    if result["verified"]:
        out.write("verified: the steps applied to B give A's facts\n")
    else:
        out.write("not verified: the steps applied to B leave these facts different from A's:\n")
        for fact in result["unrestored"]:
            out.write(f"  {fact}\n")
    return 0
