"""``qsn3d ask "QUESTION" [--scene ID] [--data DIR] [--format text|json]``: a question in English
about the stored scenes, answered as ``POST /ask`` answers it (the same service)."""

from __future__ import annotations

import argparse
import json

from qsn3d.server.schemas import AskRequest
from qsn3d.server.service import NotFound, SceneService
from qsn3d.server.store import SceneStore, add_store_option, default_data_dir


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("ask", help="ask the stored scenes a question in English")
    parser.add_argument("question", help='e.g. "where is the stool?", "what changed?"')
    parser.add_argument("--scene", metavar="ID", default=None, help="the scene asked about (default the most recent)")
    add_store_option(parser)
    parser.add_argument("--format", choices=["text", "json"], default="text",
                        help="text: the answer; json: {answer, facts} as POST /ask returns it")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    store = SceneStore.open(args.data or default_data_dir())
    try:
        service = SceneService(store)
        # A question it cannot read is a ValueError (kb.reasoning.QuestionError) whose one line ends
        # with the suggestions: the command line prints it and exits with status 2.
        try:
            answer = service.ask(AskRequest(question=args.question, scene=args.scene))
        except NotFound as error:
            raise ValueError(str(error)) from None
    finally:
        store.close()
    if args.format == "json":
        print(json.dumps(answer.model_dump(), ensure_ascii=False))
    else:
        print(answer.answer)
    return 0
