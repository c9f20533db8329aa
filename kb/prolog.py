"""The one bridge between Python and the embedded SWI-Prolog (janus-swi).

Every other Python module talks to Prolog through :func:`query_once` and :func:`query_all`.
Goals are constant strings; values travel as query inputs (``query_once("p(X, Y)", X=1)``),
never formatted into the goal: janus caches every distinct goal string for the life of the
process, and interpolating user values would be an injection hole.

Before ``janus_swi`` is imported the embedded engine is pointed at the home of the SWI-Prolog
it was built against (``SWI_HOME_DIR``): with an older system SWI-Prolog also installed, the
engine would otherwise load that one's boot file and abort with "incompatible VM-signature".

janus gives each Python thread that calls Prolog its own engine, so calls from several threads
work. A goal loads, once and under a lock, the modules it names (``qsn3d_model:...`` loads
``kb/model.pl`` and what that uses): ``qsn3d facts`` starts without compiling the grammar, the
questions and the sandbox (a third of a second). A goal that names no module of the knowledge base,
and :func:`load`, load all of :data:`KB_MODULES`. Every module loads what it calls with
``use_module`` (tests/test_startup.py checks each alone with ``list_undefined``).
"""

from __future__ import annotations

import os
import re
import threading
from collections.abc import Sequence
from pathlib import Path
from typing import Any

KB_DIR = Path(__file__).resolve().parent
PROJECT_ROOT = KB_DIR.parent

# The Prolog modules of the knowledge base, in load order; all are loaded before the first query.
KB_MODULES = ["params", "model", "saliency", "grammar", "parsing", "agreement", "facts_file",
              "tidy_grammar", "history", "diff", "questions", "sandbox"]


class PrologError(RuntimeError):
    """A Prolog goal raised an exception; the message is Prolog's own, on one line."""

    def __init__(self, message: str, term: Any = None) -> None:
        super().__init__(message)
        self.term = term


def _home_from_extension() -> str | None:
    """The home of the libswipl that janus_swi's extension links against (read with ldd)."""
    import importlib.util
    import subprocess

    spec = importlib.util.find_spec("janus_swi")
    if spec is None or spec.submodule_search_locations is None:
        return None
    for directory in spec.submodule_search_locations:
        for extension in Path(directory).glob("_swipl*.so"):
            try:
                out = subprocess.run(["ldd", str(extension)], capture_output=True, text=True, timeout=10)
            except (OSError, subprocess.SubprocessError):
                return None
            match = re.search(r"libswipl\.so[.\d]*\s+=>\s+(\S+)", out.stdout)
            if match:
                # <home>/lib/<arch>/libswipl.so.N  ->  <home>
                home = Path(match.group(1)).resolve().parent.parent.parent
                if (home / "boot.prc").exists():
                    return str(home)
    return None


def swi_home() -> str | None:
    """The SWI-Prolog home to embed: $QSN3D_SWI_HOME, setup's record, or the linked library's."""
    explicit = os.environ.get("QSN3D_SWI_HOME")
    if explicit:
        return explicit
    recorded = PROJECT_ROOT / ".local" / "swipl-home"
    if recorded.is_file():
        home = recorded.read_text().strip()
        if home and Path(home, "boot.prc").exists():
            return home
    return _home_from_extension()


_import_lock = threading.Lock()
_janus: Any = None
_loaded: set[str] = set()  # the files of KB_MODULES (and others named by goals) loaded so far
_MODULE_PREFIX = re.compile(r"\bqsn3d_(\w+):")


def _modules_of(goal: str | None) -> tuple[str, ...]:
    """The knowledge-base files ``goal`` needs: those of the ``qsn3d_<name>:`` modules it names, else all."""
    named = tuple(dict.fromkeys(_MODULE_PREFIX.findall(goal or "")))
    if named and all((KB_DIR / f"{name}.pl").is_file() for name in named):
        return named
    return tuple(KB_MODULES)


def _engine(goal: str | None = None, modules: Sequence[str] | None = None) -> Any:
    """janus_swi, imported once with the right home, with the modules ``goal`` needs (or ``modules``, names of
    ``kb/<name>.pl`` files) loaded."""
    global _janus
    needed = tuple(modules) if modules is not None else _modules_of(goal)
    if _janus is not None and _loaded.issuperset(needed):
        return _janus
    with _import_lock:
        if _janus is None:
            home = swi_home()
            if home:
                os.environ["SWI_HOME_DIR"] = home
            import janus_swi

            _janus = janus_swi
        for name in needed:
            if name not in _loaded:
                _call(_janus.query_once, "ensure_loaded(File)", {"File": str(KB_DIR / f"{name}.pl")})
                _loaded.add(name)
    return _janus


def load(modules: Sequence[str] | None = None) -> None:
    """Load the knowledge base (idempotent; a query loads what it names): the files ``kb/<name>.pl`` of
    ``modules`` (and what they use), or all of it."""
    if modules is not None:
        unknown = [name for name in modules if not (KB_DIR / f"{name}.pl").is_file()]
        if unknown:
            raise ValueError(f"{unknown[0]}: no such knowledge-base module in {KB_DIR}")
    _engine(modules=modules)


def _message(error: Exception) -> str:
    text = str(error)
    # janus renders the Prolog error term as text; keep it on one line.
    return " ".join(text.split()) or type(error).__name__


def _call(function: Any, goal: str, inputs: dict[str, Any]) -> Any:
    try:
        return function(goal, inputs)
    except Exception as error:  # janus.PrologError and friends
        term = getattr(error, "term", None)
        raise PrologError(_message(error), term) from None


def query_once(goal: str, /, **inputs: Any) -> dict[str, Any] | None:
    """The first answer of ``goal`` with ``inputs`` bound, as a dict of its other variables.

    Returns None when the goal fails.
    """
    janus = _engine(goal)
    answer = _call(janus.query_once, goal, inputs)
    if answer.get("truth") is False:
        return None
    answer.pop("truth", None)
    return answer


def query_all(goal: str, /, limit: int | None = None, **inputs: Any) -> list[dict[str, Any]]:
    """All answers of ``goal`` (at most ``limit``), each a dict of its variables."""
    janus = _engine(goal)
    answers: list[dict[str, Any]] = []
    try:
        query = janus.query(goal, inputs)
    except Exception as error:
        raise PrologError(_message(error), getattr(error, "term", None)) from None
    try:
        while limit is None or len(answers) < limit:
            try:
                answer = query.next()
            except Exception as error:
                raise PrologError(_message(error), getattr(error, "term", None)) from None
            if answer is None:
                break
            if isinstance(answer, dict):
                answer.pop("truth", None)
                answers.append(answer)
            else:
                answers.append({})
    finally:
        query.close()
    return answers

