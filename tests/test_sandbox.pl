% plunit tests of kb/sandbox.pl: the whitelist and a bounded run.
:- use_module('../kb/sandbox').
:- use_module('../kb/plausibility', [set_size_ranges/2, category_size_range/4]).
:- use_module(library(sandbox), [safe_goal/1]).

scene(scene(t, [ object(a, stool, c(0.1,0.7,2.0), s(0.4,0.5,0.4), none),
                 object(b, armChair, c(-1.0,0.5,3.0), s(0.8,0.9,0.8), f(0.0,0.0,-1.0)) ], [])).
limits(_{time:1.0, inferences:1000000, answers:5, cells:100000, stack:64000000, text:4000}).

run(Text, Status, Answers) :-
    scene(S), limits(L),
    sandbox_query(Text, S, L, Status, Answers, _, _).

:- begin_tests(sandbox).

test(whitelisted_goal) :-
    check_goal((location_wrt_observer(O, L), \+ L == right, findall(X, member(X, [O]), _))).
test(shell, [throws(error(permission_error(call, sandboxed, shell/1), _))]) :-
    check_goal(shell(ls)).
test(qualified, [throws(error(permission_error(call, sandboxed, _), _))]) :-
    check_goal(qsn3d_model:scene_facts(_, _)).
test(variable_goal, [throws(error(instantiation_error, _))]) :-
    check_goal((G = halt, G)).
test(answers) :-
    run("location_wrt_observer(O, L)", ok, Answers),
    assertion(Answers = [_{'O':a, 'L':centre}, _{'O':b, 'L':left}]).
test(inference_limit) :-
    run("between(1, inf, _), fail", inference_limit, []).
test(stack) :-
    run("length(_L, 300000000)", Status, []),
    assertion(memberchk(Status, [resource, time_limit])).
test(no_temporary_module_left) :-
    run("is_categorized(X, Y)", ok, _),
    \+ ( current_module(M), module_property(M, class(temporary)) ).

:- end_tests(sandbox).

% The knowledge of the categories (knowledge_predicate/1): read, never changed, not per scene.

ranges(first, [[officeChair, height, 0.5, 1.3], [officeChair, top, 0.5, 1.3], [stool, height, 0.3, 0.9]],
       [[sofa, depth, 0.6, 1.1]]).
ranges(second, [[officeChair, height, 0.6, 1.2]], []).

use_ranges(Which) :-
    ranges(Which, Ranges, Fallback),
    set_size_ranges(Ranges, Fallback).

run_keyed(Text, Key, Status, Answers) :-
    scene(S), limits(L),
    sandbox_query(Text, Key, S, L, Status, Answers, _, _).

refused(Text) :-
    run(Text, Status, Answers),
    assertion(Status == refused),
    assertion(Answers == []).

:- begin_tests(knowledge, [setup(use_ranges(first)), cleanup(set_size_ranges([], []))]).

test(whitelisted) :-
    forall(knowledge_predicate(Name/Arity),
           ( functor(Goal, Name, Arity), check_goal(Goal) )),
    check_goal((is_categorized(O, C), category_is_a(C, chair), category_size_range(C, height, _, H), H > 1.0,
                \+ fallback_size_range(C, _, _, _), O \== C)).
test(size_ranges) :-
    run("category_size_range(officeChair, height, L, H)", ok, Answers),
    assertion(Answers = [_{'L':0.5, 'H':1.3}]),
    run("fallback_size_range(C, M, L, H)", ok, Fallback),
    assertion(Fallback = [_{'C':sofa, 'M':depth, 'L':0.6, 'H':1.1}]),
    run("aggregate_all(count, category_size_range(_, _, _, _), N)", ok, [Count]),
    assertion(Count = _{'N':3}).
test(categories_and_limits) :-
    run("category_parent(C, chair)", ok, Chairs),
    assertion(memberchk(_{'C':armChair}, Chairs)),
    run("category_is_a(armChair, K)", ok, Kinds),
    assertion(Kinds = [_{'K':armChair}, _{'K':chair}]),
    run("seat_category(stool), \\+ seat_category(sofa), category_oriented(stool, O), category_noun(officeChair, W)",
        ok, Stool),
    assertion(Stool = [_{'O':no, 'W':[office, chair]}]),
    run("plausibility_param(seat_max_top, T), size_measure(M)", ok, [First|_]),
    assertion(First = _{'T':1.5, 'M':height}).
test(with_the_scene) :-
    % the scene's stool fits the stool's range; a goal joins the scene's facts with the knowledge
    run("is_categorized(O, C), seat_category(C), category_size_range(C, height, L, H)", ok, Answers),
    assertion(Answers = [_{'O':a, 'C':stool, 'L':0.3, 'H':0.9}]).
test(as_stated_when_the_goal_runs, [cleanup(use_ranges(first))]) :-
    % a scene's remembered facts hold none of the knowledge: a goal about the same scene (the same
    % key) reads the ranges stated when it runs
    Goal = "category_size_range(officeChair, height, L, H)",
    run_keyed(Goal, "test-knowledge:t", ok, First),
    assertion(First = [_{'L':0.5, 'H':1.3}]),
    use_ranges(second),
    run_keyed(Goal, "test-knowledge:t", ok, Second),
    assertion(Second = [_{'L':0.6, 'H':1.2}]),
    qsn3d_sandbox:remembered_facts("test-knowledge:t", Facts),
    assertion(\+ ( member(Fact, Facts), functor(Fact, Name, Arity), knowledge_predicate(Name/Arity) )),
    run_keyed("is_categorized(a, C)", "test-knowledge:t", ok, Scene),
    assertion(Scene = [_{'C':stool}]).
test(read_only) :-
    forall(member(Text, [ "assertz(category_size_range(sofa, height, 0.0, 9.0))",
                          "asserta(seat_category(sofa))",
                          "retract(category_size_range(_, _, _, _))",
                          "retractall(fallback_size_range(_, _, _, _))",
                          "abolish(category_size_range/4)",
                          "set_size_ranges([], [])",
                          "set_category_size_ranges([])",
                          "use_taught_categories([])",
                          "category_size_range(C, M, L, H), assertz(category_size_range(C, M, 0.0, H))",
                          "forall(category(C), retract(category_size_range(C, _, _, _)))",
                          "qsn3d_plausibility:category_size_range(C, M, L, H)",
                          "qsn3d_plausibility:set_size_ranges([], [])",
                          "qsn3d_categories:use_taught_categories([])",
                          "M = qsn3d_plausibility, M:category_size_range(C, H, L, W)",
                          "call(category_size_range, C, M, L, H)",
                          "G = category_size_range(C, M, L, H), G",
                          "call(category_size_range(C, M, L, H))",
                          "findall(C, call(seat_category, C), Cs)",
                          "catch(category(C), _, true)",
                          "stage_size_range(first, C, M, L, H)",
                          "plausible(officeChair, size(1.0, 0.5, 0.5, 1.0))",
                          "taught_category(C, P, O, A, N, Pl, R)",
                          "category_table(Rows)",
                          "default_param(close_distance, D)",
                          "shell(ls)" ]),
           refused(Text)),
    % nothing changed
    aggregate_all(count, category_size_range(_, _, _, _), Count),
    assertion(Count == 3).
test(safe_goal_reads_imported_code, [setup(helper_module)]) :-
    % the knowledge predicates are imported into the goal's module, so library(sandbox) judges
    % their clauses: an imported predicate that runs a shell command is refused by it
    in_temporary_module(M,
                        ( @(import(sandbox_test_helper:runs_a_command/1), M),
                          @(import(qsn3d_categories:seat_category/1), M) ),
                        ( safe_goal(M:seat_category(_)),
                          catch(safe_goal(M:runs_a_command(_)), Error, true) )),
    assertion(subsumes_term(error(permission_error(call, sandboxed, _), _), Error)).

:- end_tests(knowledge).

% helper_module: a module exporting a predicate that runs a shell command.
helper_module :-
    setup_call_cleanup(
        open_string(":- module(sandbox_test_helper, [runs_a_command/1]).
                     runs_a_command(X) :- shell(X).", In),
        load_files(sandbox_test_helper, [stream(In), silent(true)]),
        close(In)).
