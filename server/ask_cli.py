"""``qsn3d ask "QUESTION" [--scene ID] [--data DIR] [--format text|json]``: a question in English
about the stored scenes, answered as ``POST /ask`` answers it (the same service); ``qsn3d ask --query GOAL``:
a Prolog goal run in the sandbox (kb/sandbox.pl) as ``POST /ask {"query"}`` runs it, over the scene's facts
and the categories' knowledge (the store's active model's size ranges, as the service states them)."""

from __future__ import annotations

import argparse
import json
import re
from typing import Any

from qsn3d.server.schemas import AskRequest, QueryAnswer
from qsn3d.server.service import NotFound, SceneService
from qsn3d.server.store import SceneStore, add_store_option, default_data_dir


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("ask", help="ask the stored scenes a question in English (or a Prolog goal)")
    parser.add_argument("question", nargs="?", default=None,
                        help='e.g. "where is the stool?", "what changed?"')
    parser.add_argument("--query", metavar="GOAL", default=None,
                        help='a Prolog goal instead, run in the sandbox, e.g. '
                             '"category_size_range(officeChair, height, L, H)"')
    parser.add_argument("--scene", metavar="ID", default=None, help="the scene asked about (default the most recent)")
    add_store_option(parser)
    parser.add_argument("--format", choices=["text", "json"], default="text",
                        help="text: the answer; json: {answer, facts} ({bindings, truncated} for a goal) as POST "
                             "/ask returns it")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if (args.question is None) == (args.query is None):
        raise ValueError("give a question or --query GOAL (one of them)")
    store = SceneStore.open(args.data or default_data_dir())
    try:
        service = SceneService(store)
        # A question it cannot read is a ValueError (kb.reasoning.QuestionError) whose one line ends
        # with the suggestions, a goal the sandbox refuses or stops a ValueError (kb.query.QueryError):
        # the command line prints it and exits with status 2.
        try:
            answer = service.ask(AskRequest(question=args.question, query=args.query, scene=args.scene))
        except NotFound as error:
            raise ValueError(str(error)) from None
    finally:
        store.close()
    if args.format == "json":
        print(json.dumps(answer.model_dump(), ensure_ascii=False))
    elif isinstance(answer, QueryAnswer):
        print(bindings_text(answer.bindings, answer.truncated, args.query))
    else:
        print(answer.answer)
    return 0


def bindings_text(bindings: list[dict[str, Any]], truncated: bool, goal: str = "") -> str:
    """A goal's answers much as the toplevel shows them: ``L = 0.061, H = 1.277`` a line each (the variables in
    the order they first appear in ``goal``), ``true`` for an answer that binds no variable, ``false.`` for
    none."""
    if not bindings:
        return "false."
    first = {name: number for number, name in reversed(list(enumerate(re.findall(r"\b[A-Z_]\w*", goal))))}
    lines = [", ".join(f"{name} = {_value_text(binding[name])}"
                       for name in sorted(binding, key=lambda name: (first.get(name, len(first)), name))) or "true"
             for binding in bindings]
    return "\n".join(lines) + ("\n... (more answers)" if truncated else "")


def _value_text(value: Any) -> str:
    if isinstance(value, list):
        return "[" + ", ".join(_value_text(item) for item in value) + "]"
    return str(value)
