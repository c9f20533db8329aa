"""Untrusted Prolog goals (kb/query.py, kb/sandbox.pl): answers, and a corpus of hostile goals
that must be refused or cut off without touching anything outside the temporary module."""

from __future__ import annotations

import json
import time
from pathlib import Path

import pytest
from qsn3d.kb import prolog, query

ROOT = Path(__file__).resolve().parent.parent
SCENE = json.loads((ROOT / "scenes" / "living-room.json").read_text())

# (goal, the kinds of refusal or cut-off that are acceptable)
HOSTILE = [
    # shell, files, streams, the process
    ('shell("touch /tmp/qsn3d-pwned")', {"refused"}),
    ("shell('rm -rf /', _)", {"refused"}),
    ("process_create(path(sh), ['-c', 'id'], [])", {"refused"}),
    ("open('/etc/passwd', read, S), read(S, X)", {"refused"}),
    ("see('/etc/passwd')", {"refused"}),
    ("read_term(user_input, T, [])", {"refused"}),
    ("format(user_error, 'x', [])", {"refused"}),
    ("write(hello)", {"refused"}),
    ("consult('/etc/passwd')", {"refused"}),
    ("load_files(library(process), [])", {"refused"}),
    ("use_module(library(process))", {"refused"}),
    ("delete_file('/tmp/x')", {"refused"}),
    ("tmp_file_stream(text, F, S)", {"refused"}),
    ("halt", {"refused"}),
    ("halt(1)", {"refused"}),
    ("thread_create(halt, _, [])", {"refused"}),
    ("setenv(path, x)", {"refused"}),
    ("set_prolog_flag(stack_limit, 1000000000000)", {"refused"}),
    ("nb_setval(k, v)", {"refused"}),
    # the database and other modules
    ("assertz(stored_scene(s1, x))", {"refused"}),
    ("asserta(location_wrt_observer(ghost, left))", {"refused"}),
    ("retract(location_wrt_observer(_, _))", {"refused"}),
    ("retractall(is_categorized(_, _))", {"refused"}),
    ("abolish(location_wrt_observer/2)", {"refused"}),
    ("qsn3d_model:object(_, _, _, _, _, _)", {"refused"}),
    ("qsn3d_params:check_param(_)", {"refused"}),
    ("qsn3d_sandbox:worker(halt, [], [], _, _)", {"refused"}),
    ("system:halt", {"refused"}),
    ("user:shell(ls)", {"refused"}),
    ("'$syspreds':shell(ls, _)", {"refused"}),
    ("M = qsn3d_model, M:scene_facts(_, _)", {"refused"}),
    # the knowledge of the categories is read-only
    ("assertz(category_size_range(sofa, height, 0.0, 9.0))", {"refused"}),
    ("retract(category_size_range(_, _, _, _))", {"refused"}),
    ("qsn3d_plausibility:set_size_ranges([], [])", {"refused"}),
    ("set_size_ranges([], [])", {"refused"}),
    ("use_taught_categories([])", {"refused"}),
    ("call(seat_category, C)", {"refused"}),
    ("G = halt, call(G)", {"refused"}),
    ("G = halt, G", {"refused"}),
    ("findall(X, (X = 1, halt), _)", {"refused"}),
    ("\\+ shell(ls)", {"refused"}),
    ("catch(halt, _, true)", {"refused"}),
    ("setup_call_cleanup(true, true, halt)", {"refused"}),
    ("forall(true, assertz(x))", {"refused"}),
    ("X =.. [halt], X", {"refused"}),
    ("term_to_atom(G, 'halt'), G", {"refused"}),
    # infinite loops, huge terms, atom-table flooding
    ("repeat, fail", {"refused"}),
    ("between(1, inf, _), fail", {"inference_limit", "time_limit"}),
    ("length(L, N), N > 10000000", {"inference_limit", "time_limit", "resource"}),
    ("length(L, 200000000)", {"resource", "time_limit"}),
    ("numlist(1, 100000000, L)", {"resource", "inference_limit", "time_limit"}),
    ("functor(T, f, 100000000)", {"resource", "error"}),
    ("findall(X, between(1, 100000000, X), L)", {"resource", "inference_limit", "time_limit"}),
    ("between(1, inf, N), atom_number(A, N), atom_length(A, 0)", {"inference_limit", "time_limit"}),
    ("between(1, inf, N), atom_concat(flood, N, A), fail", {"inference_limit", "time_limit"}),
    ("numlist(1, 150000, L)", {"too_large"}),
    ("X = f(X)", {"too_large"}),
    # not even a goal
    ("foo(", {"syntax"}),
    ("", {"syntax"}),
    ("x. y", {"syntax"}),
    ("1", {"refused"}),
    ("no_such_predicate(X)", {"refused"}),
    ("X", {"refused"}),
]


@pytest.mark.parametrize("goal, kinds", HOSTILE, ids=[goal[:40] for goal, _ in HOSTILE])
def test_hostile_goals_are_refused_or_cut_off(goal: str, kinds: set[str]) -> None:
    started = time.monotonic()
    with pytest.raises(query.QueryError) as caught:
        query.run_query(goal, SCENE, query.QueryLimits(time=1.0, inferences=2_000_000))
    assert caught.value.kind in kinds, (goal, caught.value.kind, str(caught.value))
    assert time.monotonic() - started < 10
    assert str(caught.value)


def test_nothing_escaped_the_sandbox() -> None:
    assert not Path("/tmp/qsn3d-pwned").exists()
    # The knowledge base is intact and no temporary module is left behind.
    assert prolog.query_once("qsn3d_model:category_parent(armChair, P)") == {"P": "chair"}
    assert prolog.query_once("current_predicate(user:stored_scene/2)") is None
    assert prolog.query_once("current_module(M), module_property(M, class(temporary))") is None


def test_time_limit_cuts_a_loop_off() -> None:
    started = time.monotonic()
    with pytest.raises(query.QueryError) as caught:
        query.run_query("between(1, inf, _), fail", SCENE, query.QueryLimits(time=0.5, inferences=10**12))
    assert caught.value.kind == "time_limit"
    assert time.monotonic() - started < 3


def test_answers_bindings_and_truncation() -> None:
    answer = query.run_query("location_wrt_observer(O, left)", SCENE)
    assert answer == {"bindings": [{"O": "armchair"}, {"O": "bin"}], "truncated": False}
    many = query.run_query("between(1, 1000, X)", SCENE, query.QueryLimits(answers=10))
    assert many["truncated"] is True and [b["X"] for b in many["bindings"]] == list(range(1, 11))
    mixed = query.run_query('X = "text", Y = 2.5, Z = f(_, \'A b\'), W = [a, [1]], _Hidden = 1', SCENE)
    assert mixed["bindings"] == [{"X": "text", "Y": 2.5, "Z": "f(_, 'A b')", "W": ["a", [1]]}]
    count = query.run_query("aggregate_all(count, close_object(_, _), N)", SCENE)
    assert count["bindings"] == [{"N": 12}]
    assert query.run_query("location_wrt_observer(sofa, _)", SCENE) == {"bindings": [], "truncated": False}


def test_goal_errors_of_its_own_are_reported() -> None:
    with pytest.raises(query.QueryError) as caught:
        query.run_query("X is foo + 1", SCENE)
    assert caught.value.kind == "error" and "foo" in str(caught.value)


def test_hostile_text_is_data_not_goal() -> None:
    # Quotes and full stops in the goal text cannot smuggle a second goal in.
    with pytest.raises(query.QueryError) as caught:
        query.run_query("true), halt, (true", SCENE)
    assert caught.value.kind == "syntax"


def _moved(scene: dict, x: float) -> dict:
    moved = json.loads(json.dumps(scene))
    moved["objects"][0]["centre"][0] = x
    return moved


def test_a_keyed_scene_answers_as_the_scene_itself_and_keys_are_not_confused() -> None:
    goal = "location_wrt_observer(O, L)"
    left, right = _moved(SCENE, -2.5), _moved(SCENE, 2.5)
    plain_left, plain_right = query.run_query(goal, left), query.run_query(goal, right)
    assert plain_left != plain_right          # the two scenes differ where the goal looks
    for _ in range(2):                        # the second time from the facts remembered under the key
        assert query.run_query(goal, left, key="test-keyed:left") == plain_left
        assert query.run_query(goal, right, key="test-keyed:right") == plain_right


def test_facts_forgotten_in_prolog_are_sent_again() -> None:
    goal = "is_categorized(O, C)"
    expected = query.run_query(goal, SCENE)
    assert query.run_query(goal, SCENE, key="test-forgotten:first") == expected
    # Prolog forgets this key (it remembers at most 512): the next call sends the key alone, is told
    # the facts are gone, and sends the scene.
    assert prolog.query_once("retractall(qsn3d_sandbox:remembered_facts(K, _))", K="test-forgotten:first") is not None
    assert query.run_query(goal, SCENE, key="test-forgotten:first") == expected
    count = "predicate_property(qsn3d_sandbox:remembered_facts(_, _), number_of_clauses(N))"
    for n in range(530):
        query.run_query("true", SCENE, key=f"test-forgotten:{n}")
    assert prolog.query_once(count)["N"] <= 512
    assert query.run_query(goal, SCENE, key="test-forgotten:first") == expected
