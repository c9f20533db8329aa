"""``qsn3d repl``: an interactive SWI-Prolog toplevel with the knowledge base and the stored scenes.

It runs the real ``swipl`` (the one setup built or found, recorded in .local/swipl-path), so line
editing and history work in a terminal, and queries can be piped in as well.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from qsn3d.kb import prolog
from qsn3d.server.store import SceneStore, add_store_option, default_data_dir

REPL_FILE = prolog.KB_DIR / "repl.pl"


def swipl_executable() -> str:
    recorded = prolog.PROJECT_ROOT / ".local" / "swipl-path"
    if recorded.is_file():
        path = recorded.read_text().strip()
        if path and Path(path).is_file():
            return path
    found = shutil.which("swipl")
    if found is None:
        raise OSError("no swipl found: run `make setup` (or put swipl on PATH)")
    return found


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("repl", help="an interactive Prolog toplevel over the stored scenes")
    add_store_option(parser)
    parser.add_argument("--scene", metavar="ID", default=None, help="the current scene (default the most recent)")
    parser.set_defaults(func=run)


def write_scenes(path: Path, data_dir: Path | str) -> list[str]:
    """The stored scenes as a file of qsn3d_repl:stored_scene/2 facts; returns their ids."""
    store = SceneStore.open(data_dir)
    try:
        scenes = [stored.scene for stored in store.all()]
    finally:
        store.close()
    prolog.query_once("ensure_loaded(File)", File=str(REPL_FILE))
    prolog.query_once("qsn3d_repl:write_scene_file(File, Scenes)", File=str(path), Scenes=scenes)
    return [scene["id"] for scene in scenes]


def write_size_ranges(path: Path, data_dir: Path | str) -> None:
    """The size ranges of the store's active model (the bundled one unless another was made active, as the
    service perceives with it) as a file that states them in the toplevel (qsn3d_repl:write_size_range_file/1)."""
    from qsn3d.server.teaching import Models, models_directory

    Models(models_directory(data_dir)).state_active_ranges()
    prolog.query_once("ensure_loaded(File)", File=str(REPL_FILE))
    prolog.query_once("qsn3d_repl:write_size_range_file(File)", File=str(path))


def run(args: argparse.Namespace) -> int:
    swipl = swipl_executable()
    data_dir = args.data or default_data_dir()
    with tempfile.TemporaryDirectory(prefix="qsn3d-repl-") as directory:
        scenes_file = Path(directory) / "stored_scenes.pl"
        ids = write_scenes(scenes_file, data_dir)
        ranges_file = Path(directory) / "size_ranges.pl"
        write_size_ranges(ranges_file, data_dir)
        if args.scene is not None and args.scene not in ids:
            raise ValueError(f"no stored scene {args.scene!r} in {data_dir}")
        command = [swipl, "-q"]
        if args.scene is not None:
            command += ["-g", f"qsn3d_repl:use_scene({_quoted_atom(args.scene)})"]
        command += ["-g", "qsn3d_repl:banner"]
        if not sys.stdin.isatty():  # piped queries: print every answer, do not wait for ';'
            command += ["-g", "qsn3d_repl:batch", "-t", "halt"]
        # Options before the files: swipl passes whatever follows its first file to the program.
        command += [str(REPL_FILE), str(scenes_file), str(ranges_file)]
        return subprocess.run(command).returncode


def _quoted_atom(text: str) -> str:
    # Stored ids are s<digits> (checked against the store above); quote anyway.
    return "'" + text.replace("\\", "\\\\").replace("'", "\\'") + "'"
