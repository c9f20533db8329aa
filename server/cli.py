"""The ``qsn3d`` command line: one sub-command per module in ``server/``.

Each command module exposes ``add_parser(subparsers)`` that registers its sub-command and sets
``func`` (taking the parsed arguments, returning an exit status). User mistakes raise
:class:`UsageError` (or any :class:`ValueError`/:class:`OSError`) and become one line on stderr
with exit status 2, never a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from collections.abc import Sequence

# Modules that register sub-commands, in the order ``qsn3d --help`` lists them, each with the commands it
# registers: a command line imports only its command's module (``qsn3d facts`` starts without FastAPI,
# scipy or matplotlib; tests/test_startup.py checks the lists). A bare module name works too: it is
# imported whenever a command is looked for among the modules before it.
COMMAND_MODULES: list[str | tuple[str, str]] = [
    ("qsn3d.server.facts_cli", "facts"),
    ("qsn3d.server.narrate_cli", "narrate parse"),
    ("qsn3d.server.diff_cli", "diff"),
    ("qsn3d.server.ask_cli", "ask"),
    ("qsn3d.server.perception_cli", "describe features train render-views synth evaluate bench"),
    ("qsn3d.server.real_evaluation", "evaluate-real"),
    ("qsn3d.server.segment_cli", "segment"),
    ("qsn3d.server.serve_cli", "serve"),
    ("qsn3d.server.repl_cli", "repl"),
    ("qsn3d.server.render_cli", "render"),
]


class UsageError(Exception):
    """A mistake in what the user asked for: reported as one line, exit status 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # argparse's own errors: one line, status 2
        print(f"qsn3d: error: {message}", file=sys.stderr)
        raise SystemExit(2)


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The parser of every sub-command; with ``command``, only of the module that registers it (see
    :data:`COMMAND_MODULES`). An unknown ``command`` registers them all, for argparse's list of choices."""
    parser = _Parser(prog="qsn3d", description=__doc__.splitlines()[0])
    subparsers = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    entries = [(entry, "") if isinstance(entry, str) else entry for entry in COMMAND_MODULES]
    if command is not None:
        entries = [entry for entry in entries if command in entry[1].split()] or entries
    for name, _ in entries:
        importlib.import_module(name).add_parser(subparsers)
        if command is not None and command in subparsers.choices:
            break
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser(argv[0] if argv and not argv[0].startswith("-") else None)
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except BrokenPipeError:  # e.g. `qsn3d facts ... | head`: not an error of ours
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 0
    except (UsageError, ValueError, OSError) as error:
        message = str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
        print(f"qsn3d: error: {message}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
