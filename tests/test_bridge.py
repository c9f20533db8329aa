"""The Python-Prolog bridge (kb/prolog.py): loading, inputs, errors, threads, the home."""

from __future__ import annotations

import ast
import subprocess
import sys
import threading
from pathlib import Path

import pytest
from qsn3d.kb import prolog

ROOT = Path(__file__).resolve().parent.parent


def test_query_once_binds_inputs_and_returns_outputs() -> None:
    assert prolog.query_once("Y is X * 2", X=21) == {"Y": 42}


def test_query_once_returns_none_on_failure() -> None:
    assert prolog.query_once("member(X, [a, b])", X="c") is None


def test_query_all_enumerates_and_limits() -> None:
    assert [a["X"] for a in prolog.query_all("between(1, 5, X)")] == [1, 2, 3, 4, 5]
    assert len(prolog.query_all("between(1, inf, X)", limit=3)) == 3


def test_values_travel_as_inputs_not_as_goal_text() -> None:
    # A value that would be a goal if it were formatted into the query string stays data.
    hostile = "a), halt, (b"
    assert prolog.query_once("atom_length(A, N)", A=hostile) == {"N": len(hostile)}


def test_prolog_errors_become_python_exceptions_with_the_message() -> None:
    with pytest.raises(prolog.PrologError, match="not sufficiently instantiated"):
        prolog.query_once("atom_length(_, _)")
    with pytest.raises(prolog.PrologError, match="Unknown procedure"):
        prolog.query_once("qsn3d_model:no_such_predicate(1)")


def test_knowledge_base_is_loaded() -> None:
    answer = prolog.query_once("qsn3d_params:default_param(location_angles, A)")
    assert answer == {"A": [80, 100]}


def test_embedded_engine_uses_the_home_janus_was_built_against() -> None:
    home = prolog.query_once("current_prolog_flag(home, H)")["H"]
    expected = prolog.swi_home()
    assert expected is not None
    assert Path(home).resolve() == Path(expected).resolve()
    version = prolog.query_once("current_prolog_flag(version, V)")["V"]
    assert version >= 90112


def test_calls_from_several_threads() -> None:
    results: dict[int, list[int]] = {}
    errors: list[BaseException] = []

    def work(n: int) -> None:
        try:
            results[n] = [prolog.query_once("Y is X + 1", X=i)["Y"] for i in range(n, n + 200)]
        except BaseException as error:  # pragma: no cover - reported below
            errors.append(error)

    threads = [threading.Thread(target=work, args=(k * 1000,)) for k in range(6)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join(timeout=60)
    assert not errors
    assert all(results[k * 1000] == list(range(k * 1000 + 1, k * 1000 + 201)) for k in range(6))


def test_only_the_bridge_imports_janus() -> None:
    importers = []
    for path in ROOT.glob("*/**/*.py"):
        if {".venv", ".local", "build"} & set(path.parts):  # build/: a wheel build's copies
            continue
        tree = ast.parse(path.read_text(), filename=str(path))
        for node in ast.walk(tree):
            names = []
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module]
            if any(name.split(".")[0] in ("janus_swi", "janus") for name in names):
                importers.append(path.relative_to(ROOT).as_posix())
    assert importers == ["kb/prolog.py"]


def test_a_fresh_process_starts_the_engine_even_with_a_misleading_environment(tmp_path: Path) -> None:
    # SWI_HOME_DIR pointing elsewhere (as an old system SWI-Prolog would) must not be used.
    code = "from kb import prolog; print(prolog.query_once('current_prolog_flag(home, H)')['H'])"
    env = {"PATH": "/usr/bin:/bin", "SWI_HOME_DIR": str(tmp_path), "HOME": str(tmp_path)}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, cwd=ROOT,
                         timeout=120)
    assert out.returncode == 0, out.stderr
    assert Path(out.stdout.strip()).resolve() == Path(prolog.swi_home()).resolve()


def test_category_table_is_the_knowledge_base_s_category_model() -> None:
    from qsn3d.kb.api import category_table

    table = category_table()
    assert table["armChair"] == {"parent": "chair", "oriented": True, "noun": "armchair",
                                 "plural": "armchairs", "article": "an", "size_rank": 1}
    # The paper's hierarchy: of its seven categories only armchairs and office chairs have a parent; of the
    # furniture of ordinary rooms (issue 17), dining chairs are chairs and the three kinds of table tables.
    paper = {"armChair", "officeChair", "white-chair", "wooden-chair", "white-table", "stool", "rubbishBin"}
    assert {name for name in paper if table[name]["parent"]} == {"armChair", "officeChair"}
    assert {name: row["parent"] for name, row in table.items() if row["parent"] and name not in paper} == {
        "diningChair": "chair", "diningTable": "table", "coffeeTable": "table", "desk": "table"}
    # The categories that are never oriented (is_oriented(no, O, none) in Tables 2-9).
    assert {name for name in paper if not table[name]["oriented"]} == {"stool", "rubbishBin", "white-table"}
    assert table["officeChair"]["noun"] == "office chair" and table["officeChair"]["plural"] == "office chairs"
