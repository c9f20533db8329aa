"""`qsn3d repl`: the real swipl toplevel over the stored scenes, in a pseudo-terminal and piped."""

from __future__ import annotations

import copy
import json
import os
import pty
import select
import subprocess
import sys
import time
from pathlib import Path

import pytest
from qsn3d.server.store import SceneStore

ROOT = Path(__file__).resolve().parent.parent
SCENE = json.loads((ROOT / "scenes" / "living-room.json").read_text())


@pytest.fixture(scope="module")
def data(tmp_path_factory: pytest.TempPathFactory) -> Path:
    directory = tmp_path_factory.mktemp("repl")
    moved = copy.deepcopy(SCENE)
    moved["objects"][0]["centre"] = [1.2, 0.55, 3.2]       # the armchair moves to the right
    store = SceneStore.open(directory)
    store.add(SCENE)
    store.add(moved)
    store.close()
    return directory


def repl_piped(data: Path, text: str, *args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "qsn3d.server.cli", "repl", "--data", str(data), *args], input=text,
                          capture_output=True, text=True, timeout=60, cwd=ROOT)


def test_piped_queries_print_every_answer(data: Path) -> None:
    result = repl_piped(data, "location_wrt_observer(O, left).\n"
                              "use_scene(s1), location_wrt_observer(O, left).\n"
                              "scenes.\n"
                              "location_wrt_observer(sofa, _).\n")
    assert result.returncode == 0, result.stderr
    out = result.stdout
    assert "the current scene is s2" in out
    assert "?- location_wrt_observer(O, left).\nO = bin.\n" in out
    assert "O = armchair ;\nO = bin.\n" in out
    assert "* s1" in out and "  s2" in out      # s1 became the current scene
    assert "?- location_wrt_observer(sofa, _).\nfalse.\n" in out


def test_scene_diff_on_stored_ids(data: Path) -> None:
    result = repl_piped(data, "scene_diff(s1, s2, C).\n")
    assert result.returncode == 0, result.stderr
    assert "C = [moved(armchair, armchair" in result.stdout


def test_scene_steps_on_stored_ids(data: Path) -> None:
    result = repl_piped(data, "scene_steps(s1, s2, Steps).\n")
    assert result.returncode == 0 and "ERROR" not in result.stderr, result.stderr
    assert "Steps = [move(armchair, c(-1.1, 0.55, 3.2), f(0.0, 0.0, -1.0), office_chair)]." in result.stdout


def test_scene_option_and_errors(data: Path) -> None:
    result = repl_piped(data, "current_scene(S).\nuse_scene(s99).\nfoo(.\ntrue.\n", "--scene", "s1")
    assert "S = s1." in result.stdout
    assert "stored_scene" in result.stderr and "Syntax error" in result.stderr
    assert "?- true.\ntrue." in result.stdout      # it goes on after an error
    bad = subprocess.run([sys.executable, "-m", "qsn3d.server.cli", "repl", "--data", str(data), "--scene", "nope"],
                         capture_output=True, text=True, timeout=60, cwd=ROOT, stdin=subprocess.DEVNULL)
    assert bad.returncode == 2 and "no stored scene 'nope'" in bad.stderr


class Terminal:
    """The repl on a pseudo-terminal, as a user at a keyboard would have it."""

    def __init__(self, data: Path) -> None:
        self.master, slave = pty.openpty()
        self.process = subprocess.Popen([sys.executable, "-m", "qsn3d.server.cli", "repl", "--data", str(data)],
                                        stdin=slave, stdout=slave, stderr=slave, cwd=ROOT, close_fds=True)
        os.close(slave)

    def expect(self, token: bytes, timeout: float = 30) -> bytes:
        seen = b""
        deadline = time.monotonic() + timeout
        while token not in seen:
            if time.monotonic() > deadline:
                raise AssertionError(f"{token!r} not seen in {seen!r}")
            ready, _, _ = select.select([self.master], [], [], 0.2)
            if ready:
                try:
                    seen += os.read(self.master, 4096)
                except OSError:
                    break
        return seen

    def send(self, keys: bytes) -> None:
        os.write(self.master, keys)

    def close(self) -> None:
        if self.process.poll() is None:
            self.process.kill()
        self.process.wait(timeout=10)
        os.close(self.master)


def test_terminal_toplevel_with_line_editing_and_history(data: Path) -> None:
    terminal = Terminal(data)
    try:
        terminal.expect(b"?- ")
        terminal.send(b"use_scene(s1), location_wrt_observer(O, left).\n")
        terminal.expect(b"O = armchair")
        terminal.send(b";")                       # the next answer, as in any swipl toplevel
        terminal.expect(b"O = bin")
        terminal.send(b"\n")
        terminal.expect(b"?- ")
        terminal.send(b"\x1b[A\n")                # up arrow: the previous query from the history
        terminal.expect(b"O = armchair")
        terminal.send(b"\n")
        terminal.expect(b"?- ")
        terminal.send(b"close_object(stool, binx\x7f).\n")   # backspace edits the line
        terminal.expect(b"true")
        terminal.send(b"\n")
        terminal.expect(b"?- ")
        terminal.send(b"halt.\n")
        assert terminal.process.wait(timeout=20) == 0
    finally:
        terminal.close()
