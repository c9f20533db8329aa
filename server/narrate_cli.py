"""``qsn3d narrate`` and ``qsn3d parse``: the grammar G(QSn3D) both ways (section 5 of the paper).

``narrate INPUT`` tells a scene as narrative A (from the biggest object) and/or B (from the closest);
INPUT is a scene JSON (sizes and positions give the saliency) or a file of facts in the paper's
format, as published (``--start`` then names the salient object, since the facts hold no sizes).
``parse TEXT`` prints the facts a narrative states.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from qsn3d.kb import api, narrative
from qsn3d.kb.fact_text import prolog_text
from qsn3d.kb.scene_format import SceneError, validate_scene
from qsn3d.server.facts_cli import add_parameter_option, parameters


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    narrate = subparsers.add_parser(
        "narrate",
        help="tell a scene in natural language (narratives A and B of the paper)",
        description="Narrative A starts from the biggest object, B from the one closest to the observer.",
    )
    narrate.add_argument("input", metavar="INPUT",
                         help="a scene JSON, or a Prolog file of facts in the paper's format ('-': stdin)")
    narrate.add_argument("--saliency", choices=["size", "proximity", "both"], default="both",
                         help="size: narrative A; proximity: narrative B; both (default)")
    narrate.add_argument("--start", metavar="OBJECT_ID", action="append", default=[],
                         help="the salient object of the first narrative asked for (A with 'both'); "
                         "give it twice for A and B. Narrative A of a fact file needs it: its facts hold "
                         "no sizes")
    narrate.add_argument("--style", choices=["paper", "extended"], default="paper",
                         help="paper: as published; extended: also 'between the centre and the right' "
                         "and, in scenes of three objects, 'in between'")
    narrate.add_argument("--format", choices=["text", "json"], default="text")
    add_parameter_option(narrate)
    narrate.set_defaults(func=run_narrate)

    parse = subparsers.add_parser(
        "parse",
        help="read a narrative back into the facts it states",
        description="Objects get invented ids object_0, object_1, ... in the order of mention.",
    )
    parse.add_argument("text", metavar="TEXT", help="a narrative in the language of G(QSn3D) ('-': stdin)")
    parse.add_argument("--format", choices=["prolog", "json"], default="prolog")
    parse.set_defaults(func=run_parse)


def _read(source: str, what: str) -> tuple[str, str]:
    """(text, name) of a file argument, or of stdin for '-'."""
    if source == "-":
        return sys.stdin.read(), "<stdin>"
    path = Path(source)
    if path.is_dir():
        raise SceneError(f"{path}: is a directory, not {what}")
    try:
        return path.read_text(encoding="utf-8"), str(path)
    except FileNotFoundError:
        raise SceneError(f"{path}: no such file") from None
    except UnicodeDecodeError:
        raise SceneError(f"{path}: not a UTF-8 text file") from None


def narrate_input(
    text: str, name: str, saliency: str, style: str, starts: list[str], params: dict[str, Any]
) -> dict[str, dict[str, Any]]:
    """The narratives of a scene JSON or a fact file's text (told apart by a leading '{')."""
    if not text.strip():
        raise SceneError(f"{name}: empty input")
    if text.lstrip().startswith("{"):
        try:
            data = json.loads(text)
        except json.JSONDecodeError as error:
            raise SceneError(f"{name}: invalid JSON ({error.msg} at line {error.lineno})") from None
        try:
            scene = validate_scene(data)
        except SceneError as error:
            raise SceneError(f"{name}: {error}") from None
        if isinstance(data, dict) and isinstance(data.get("categories"), dict):  # taught words (qsn3d train)
            api.use_category_words(data["categories"])
        return narrative.narrate(scene, saliency, style, starts or None, params)
    if params:
        raise SceneError("--set applies to a scene JSON; a fact file's facts are already qualitative")
    try:
        return narrative.narrate_facts(text, saliency, style, starts or None)
    except narrative.NarrativeError as error:
        raise narrative.NarrativeError(f"{name}: {error}") from None


def run_narrate(args: argparse.Namespace) -> int:
    params = parameters(args.set)
    text, name = _read(args.input, "a scene or fact file")
    told = narrate_input(text, name, args.saliency, args.style, args.start, params)
    if args.format == "json":
        json.dump({"input": name, "style": args.style, "narratives": told}, sys.stdout, indent=1)
        sys.stdout.write("\n")
    elif len(told) == 1:
        sys.stdout.write(next(iter(told.values()))["text"] + "\n")
    else:
        for key, told_one in told.items():
            sys.stdout.write(f"{key}: {told_one['text']}\n")
    return 0


def run_parse(args: argparse.Namespace) -> int:
    if args.text == "-":
        text = sys.stdin.read()
    else:
        text = args.text
    parsed = narrative.parse(text)
    if args.format == "json":
        json.dump({"facts": parsed["clauses"], "terms": parsed["terms"]}, sys.stdout, indent=1)
        sys.stdout.write("\n")
    else:
        sys.stdout.write(prolog_text("facts stated by the narrative (QSn3D, Table 1)", parsed["clauses"]))
    return 0
