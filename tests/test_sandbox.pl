% plunit tests of kb/sandbox.pl: the whitelist and a bounded run.
:- use_module('../kb/sandbox').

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
