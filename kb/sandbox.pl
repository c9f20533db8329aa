:- module(qsn3d_sandbox,
          [ sandbox_query/7,        % +GoalText, +Scene, +Limits, -Status, -Answers, -Truncated, -Message
            sandbox_query/8,        % +GoalText, +Key, +Scene, +Limits, -Status, -Answers, -Truncated, -Message
            scene_predicate/1,      % ?Name/Arity
            knowledge_predicate/1,  % ?Name/Arity
            allowed_builtin/1,      % ?Name/Arity
            check_goal/1            % +Goal
          ]).
:- use_module(library(sandbox)).
:- use_module(library(time)).
:- use_module(library(lists)).
:- use_module(library(apply)).
:- use_module(library(aggregate)).
:- use_module(model).
:- use_module(plausibility, []).
:- use_module(categories, []).
:- use_module(params, []).
:- use_module(janus_terms, [python_none/1]).

/** <module> Untrusted Prolog goals about one scene, checked and bounded

A goal that arrives from outside (HTTP, a file) is text.  It is read here, inside Prolog, with
its variable names (never formatted into a goal by the caller), and runs only if

  1. every predicate it calls is on the whitelist: the scene's paper facts (Table 1 of the
     paper, scene_predicate/1), the knowledge of the categories (knowledge_predicate/1: their
     hierarchy and words, the size ranges of the model in use, the limits of furniture) and a
     list of read-only built-ins (allowed_builtin/1), reached through a few control constructs;
     no module qualification, no variable as a goal; and
  2. library(sandbox)'s safe_goal/1 agrees (a second, independent check: it reads the clauses
     of the knowledge predicates, which are imported, not wrapped, so it judges their own code).

It then runs, as pengines do, in a fresh temporary module that holds nothing but the scene's
facts (from qsn3d_model:scene_facts/2) and imports of the knowledge predicates from the modules
that define them, which is destroyed afterwards, so it cannot reach or change anything else.  The
knowledge is no part of a scene: the facts remembered for a scene (sandbox_query/8) are the
scene's only, and a goal reads the knowledge as it is stated when it runs (the size ranges are
those of the model the service or command line uses, qsn3d_plausibility's).  It runs in a worker
thread with a small stack limit, under a time limit
(call_with_time_limit/2) and an inference limit (call_with_inference_limit/3); at most
`answers` answers are kept, and answers larger than `cells` cells are refused.

Status is `ok` or what stopped the goal: `syntax`, `refused`, `time_limit`, `inference_limit`,
`resource`, `too_large` or `error` (the goal raised an error of its own); Message says it in
words.
*/

%!  scene_predicate(?PI) is nondet.
%
%   The paper's facts about a scene, which an untrusted goal may query (Table 1).

scene_predicate(is_categorized/2).
scene_predicate(location_wrt_observer/2).
scene_predicate(distance_wrt_observer/2).
scene_predicate(close_object/2).
scene_predicate(is_oriented/3).
scene_predicate(location_wrt_close_object/3).

%!  knowledge_predicate(?PI) is nondet.
%
%   What the knowledge base knows of the categories, which an untrusted goal may query
%   (read-only; the goal cannot change it):
%
%     - category_size_range(?Category, ?Measure, ?Low, ?High): the sizes objects of Category
%       have (Measure height, width, depth or top, metres), learnt by the first stage of the
%       model in use; fallback_size_range/4 the same of its fallback stage (none without one);
%       size_measure(?Measure) the four measures (qsn3d_plausibility);
%     - plausibility_param(?Name, ?Value): the limits of furniture and of seats, e.g.
%       furniture_max_top 2.2, seat_max_top 1.5 (qsn3d_params);
%     - category(?Category), category_parent(?Category, ?Parent) (armChair, chair),
%       category_is_a(?Category, ?Kind) (Kind is Category or an ancestor of it),
%       category_oriented(?Category, ?Oriented) (`yes` when it has a front),
%       category_noun(?Category, ?Words), category_plural(?Category, ?Words),
%       seat_category(?Category) (a chair of any kind or a stool) (qsn3d_categories).

knowledge_predicate(PI) :-
    knowledge_module(_, PIs),
    member(PI, PIs).

%   knowledge_module(?Module, ?PIs): the knowledge predicates Module defines (and exports).
knowledge_module(qsn3d_plausibility, [category_size_range/4, fallback_size_range/4, size_measure/1]).
knowledge_module(qsn3d_params,       [plausibility_param/2]).
knowledge_module(qsn3d_categories,   [category/1, category_parent/2, category_is_a/2, category_oriented/2,
                                      category_noun/2, category_plural/2, seat_category/1]).

%!  allowed_builtin(?PI) is nondet.
%
%   Read-only built-ins an untrusted goal may call: comparison, arithmetic, type tests, lists
%   and text.  Nothing that does I/O, changes the database, flags, modules or global
%   variables, or calls a goal it is handed (the control constructs are checked separately).

allowed_builtin(PI) :- allowed_builtins(PIs), member(PI, PIs).

allowed_builtins([ true/0, fail/0, false/0,
                   (=)/2, (\=)/2, (==)/2, (\==)/2, (@<)/2, (@>)/2, (@=<)/2, (@>=)/2, compare/3,
                   (is)/2, (=:=)/2, (=\=)/2, (<)/2, (>)/2, (=<)/2, (>=)/2, succ/2, plus/3,
                   var/1, nonvar/1, atom/1, number/1, integer/1, float/1, atomic/1, compound/1,
                   callable/1, is_list/1, string/1, ground/1,
                   member/2, memberchk/2, append/3, length/2, nth0/3, nth1/3, last/2, reverse/2,
                   msort/2, sort/2, sort/4, list_to_set/2, sum_list/2, max_list/2, min_list/2,
                   max_member/2, min_member/2, numlist/3, subtract/3, intersection/3, union/3,
                   delete/3, select/3,
                   between/3, atom_length/2, atom_concat/3, sub_atom/5, atom_string/2,
                   atom_number/2, upcase_atom/2, string_concat/3, string_length/2, sub_string/5,
                   functor/3, arg/3, (=..)/2, copy_term/2
                 ]).

%!  check_goal(+Goal) is det.
%
%   Throws error(permission_error(call, sandboxed, What), _) unless Goal calls only
%   scene_predicate/1, knowledge_predicate/1 and allowed_builtin/1 predicates through the control constructs
%   `,`, `;`, `->`, `*->`, `\+`, once/1, ignore/1, forall/2, findall/3,4, aggregate_all/3,
%   setof/3 and bagof/3 (with `^`).

check_goal(Goal) :-
    (   var(Goal)
    ->  throw(error(instantiation_error, sandbox(a_variable_as_a_goal)))
    ;   control(Goal, Parts)
    ->  maplist(check_goal, Parts)
    ;   Goal = Module:Inner
    ->  throw(error(permission_error(call, sandboxed, Module:Inner), sandbox(module_qualified_goal)))
    ;   callable(Goal)
    ->  functor(Goal, Name, Arity),
        (   ( scene_predicate(Name/Arity) ; knowledge_predicate(Name/Arity) ; allowed_builtin(Name/Arity) )
        ->  true
        ;   throw(error(permission_error(call, sandboxed, Name/Arity), sandbox(not_on_the_whitelist)))
        )
    ;   throw(error(type_error(callable, Goal), sandbox(not_a_goal)))
    ).

control((A, B), [A, B]).
control((A ; B), [A, B]).
control((A -> B), [A, B]).
control((A *-> B), [A, B]).
control(\+ A, [A]).
control(once(A), [A]).
control(ignore(A), [A]).
control(forall(A, B), [A, B]).
control(findall(_, G, _), [G]).
control(findall(_, G, _, _), [G]).
control(aggregate_all(_, G, _), [G]).
control(setof(_, G, _), [Inner]) :- strip_carets(G, Inner).
control(bagof(_, G, _), [Inner]) :- strip_carets(G, Inner).

strip_carets(G, G) :- var(G), !.
strip_carets(_^G0, G) :- !, strip_carets(G0, G).
strip_carets(G, G).

%!  sandbox_query(+Text, +Scene, +Limits, -Status, -Answers, -Truncated, -Message) is det.
%
%   Reads Text as one goal and runs it against the facts of Scene (a scene dict, as janus
%   hands a Python dict over, or a scene/3 term).  Limits is a dict with keys time (seconds),
%   inferences, answers, cells, stack (bytes) and text (characters).  Answers is a list of
%   dicts, one per answer, from the goal's variable names (those not starting with `_`) to
%   their values (atoms, numbers, strings and lists as themselves, other terms as their
%   quoted text); Truncated is true when there were more than `answers` answers.

sandbox_query(Text, Scene, Limits, Status, Answers, Truncated, Message) :-
    sandbox_query(Text, none, Scene, Limits, Status, Answers, Truncated, Message).

%!  sandbox_query(+Text, +Key, +Scene, +Limits, -Status, -Answers, -Truncated, -Message) is det.
%
%   As sandbox_query/7, the scene's facts remembered under Key (text naming the scene's content,
%   which never changes under it; `none` or None: not remembered): the facts of a scene asked about again
%   are not derived again.  Scene may then be None: the remembered facts are used, or Status is
%   `no_scene` when they are not remembered (any more), and the caller asks again with the scene.
%   At most 512 scenes' facts are remembered, the oldest forgotten first.

sandbox_query(Text, Key, Scene, Limits, Status, Answers, Truncated, Message) :-
    catch(sandbox_query_(Text, Key, Scene, Limits, Answers, Truncated),
          Error,
          true),
    (   var(Error)
    ->  Status = ok, Message = ""
    ;   Answers = [], Truncated = false,
        error_status(Error, Status),
        error_message(Error, Message)
    ).

sandbox_query_(Text, Key, Scene, Limits, Answers, Truncated) :-
    read_goal(Text, Limits, Goal, Names),
    check_goal(Goal),
    facts_of(Key, Scene, Facts),
    get_dict(stack, Limits, Stack),
    get_dict(time, Limits, Seconds),
    in_worker(goal(Goal, Names, Facts, Limits), Stack, Seconds, Result),
    (   Result = answers(Answers, Truncated)
    ->  true
    ;   Result = failed(Error),
        throw(Error)
    ).

read_goal(Text0, Limits, Goal, Names) :-
    must_be(text, Text0),
    atom_string(Text0, Text),
    string_length(Text, Length),
    get_dict(text, Limits, MaxLength),
    (   Length =< MaxLength
    ->  true
    ;   throw(sandbox(too_large, "the goal text is longer than ~D characters"-[MaxLength]))
    ),
    split_string(Text, "", " \t\r\n", [Trimmed0]),
    (   string_concat(Trimmed, ".", Trimmed0) -> true ; Trimmed = Trimmed0 ),
    string_concat(Trimmed, " .", Clause),
    catch(setup_call_cleanup(
              open_string(Clause, In),
              ( read_term(In, Goal, [variable_names(Names), syntax_errors(error)]),
                read_term(In, Rest, [syntax_errors(error)]) ),
              close(In)),
          error(syntax_error(What), _),
          throw(sandbox(syntax, "syntax error: ~w"-[What]))),
    (   Goal == end_of_file
    ->  throw(sandbox(syntax, "the goal is empty"-[]))
    ;   Rest \== end_of_file
    ->  throw(sandbox(syntax, "give one goal, not several clauses"-[]))
    ;   true
    ).

scene_term(Scene, Scene) :- compound(Scene), Scene = scene(_, _, _), !.
scene_term(Dict, Scene) :- scene_from_dict(Dict, Scene).

%   facts_of(+Key, +Scene, -Facts): the paper's facts of Scene, remembered under Key.
:- dynamic remembered_facts/2.          % Key, Facts (oldest first)

facts_of(Key, _, Facts) :-
    \+ python_none(Key),
    remembered_facts(Key, Facts0),
    !,
    Facts = Facts0.
facts_of(_, Scene, _) :-
    python_none(Scene),
    !,
    throw(sandbox(no_scene, "the scene's facts are not remembered: send the scene"-[])).
facts_of(Key, Scene, Facts) :-
    scene_term(Scene, SceneTerm),
    scene_facts(SceneTerm, Facts),
    (   python_none(Key)
    ->  true
    ;   with_mutex(qsn3d_sandbox_facts, remember_facts(Key, Facts))
    ).

remember_facts(Key, Facts) :-
    (   remembered_facts(Key, _)
    ->  true
    ;   assertz(remembered_facts(Key, Facts)),
        predicate_property(remembered_facts(_, _), number_of_clauses(Count)),
        (   Count > 512
        ->  once(retract(remembered_facts(_, _)))
        ;   true
        )
    ).

%   Goals run in worker threads with the goal's stack limit, kept for the next goal: a thread
%   created for each goal, with the temporary module made in it, cost about 2 ms of CPU a goal,
%   more than most goals themselves.  Each worker has a queue of its own and is given one goal
%   at a time, only while idle (idle_worker(Stack, Queue)); a goal that finds no idle worker
%   starts one more (kb/query.py lets only a few goals run at once), so no goal ever waits
%   behind another, as with a thread per goal.
:- dynamic idle_worker/2.

%   in_worker(+Job, +Stack, +Seconds, -Result)
%   Result of goal(Goal, Names, Facts, Limits) run by an idle worker; a worker that does not
%   answer well after the goal's time limit is given up on (and never given another goal).
in_worker(Job, Stack, Seconds, Result) :-
    with_mutex(qsn3d_sandbox_pool, take_worker(Stack, Queue)),
    message_queue_create(Reply),
    Wait is Seconds * 2 + 5,
    call_cleanup(
        (   thread_send_message(Queue, job(Job, Reply)),
            thread_get_message(Reply, Result0, [timeout(Wait)])
        ->  Result = Result0,
            with_mutex(qsn3d_sandbox_pool, assertz(idle_worker(Stack, Queue)))
        ;   Result = failed(sandbox(error, "the sandbox did not answer in ~w seconds"-[Wait]))
        ),
        message_queue_destroy(Reply)).

take_worker(Stack, Queue) :-
    (   retract(idle_worker(Stack, Queue))
    ->  true
    ;   message_queue_create(Queue),
        thread_create(serve_jobs(Queue), _, [stack_limit(Stack), detached(true)])
    ).

%   serve_jobs(+Queue): a worker's life: each goal against its facts (and the knowledge
%   predicates, imported) in a temporary module of its own, destroyed afterwards, then the stacks given back.  Nothing ends it: whatever is
%   raised (also a signal that arrives late, between goals) is caught.
serve_jobs(Queue) :-
    repeat,
    catch(serve_job(Queue), _, true),
    fail.

serve_job(Queue) :-
    thread_get_message(Queue, job(goal(Goal, Names, Facts, Limits), Reply)),
    catch(in_temporary_module(Module, prepare_module(Module, Facts),
                              answers(Module, Goal, Names, Limits, Result)),
          Error,
          Result = failed(Error)),
    catch(thread_send_message(Reply, Result), _, true),   % its caller may have given up
    garbage_collect,
    trim_stacks.

prepare_module(Module, Facts) :-
    set_module(Module:base(system)),
    forall(scene_predicate(Name/Arity), dynamic(Module:Name/Arity)),
    forall(( knowledge_module(Source, PIs), member(PI, PIs) ),
           @(import(Source:PI), Module)),
    forall(member(Fact, Facts), assertz(Module:Fact)).

answers(Module, Goal, Names, Limits, answers(Answers, Truncated)) :-
    safe_goal(Module:Goal),
    include(public_name, Names, Template),
    get_dict(answers, Limits, MaxAnswers),
    get_dict(time, Limits, Seconds),
    get_dict(inferences, Limits, Inferences),
    Wanted is MaxAnswers + 1,
    call_with_time_limit(
        Seconds,
        call_with_inference_limit(once(findnsols(Wanted, Template, Module:Goal, Solutions)),
                                  Inferences, Outcome)),
    (   Outcome == inference_limit_exceeded
    ->  throw(sandbox(inference_limit, "the goal used more than ~D inferences"-[Inferences]))
    ;   true
    ),
    length(Solutions, Count),
    (   Count > MaxAnswers
    ->  Truncated = true, length(Kept, MaxAnswers), append(Kept, _, Solutions)
    ;   Truncated = false, Kept = Solutions
    ),
    get_dict(cells, Limits, MaxCells),
    (   acyclic_term(Kept)
    ->  true
    ;   throw(sandbox(too_large, "an answer is a cyclic term"-[]))
    ),
    (   term_size(Kept, Cells), Cells =< MaxCells
    ->  true
    ;   throw(sandbox(too_large, "the answers are larger than ~D cells"-[MaxCells]))
    ),
    maplist(answer_dict, Kept, Answers).

public_name(Name = _) :- \+ sub_atom(Name, 0, _, _, '_').

answer_dict(Bindings, Dict) :-
    maplist(binding_pair, Bindings, Pairs),
    dict_create(Dict, _, Pairs).

binding_pair(Name = Value, Name - Out) :- answer_value(Value, Out).

%   answer_value(+Term, -Value): what JSON can carry.
answer_value(V, "_") :- var(V), !.
answer_value(V, V) :- atom(V), !.
answer_value(V, V) :- string(V), !.
answer_value(V, V) :- integer(V), !.
answer_value(V, Out) :- float(V), !, ( V =:= V, abs(V) =\= inf -> Out = V ; format(string(Out), "~w", [V]) ).
answer_value(V, Out) :- is_list(V), !, maplist(answer_value, V, Out).
answer_value(V, Out) :-
    copy_term(V, Copy),
    term_variables(Copy, Variables),
    maplist(=('$VAR'('_')), Variables),
    format(string(Out), "~W", [Copy, [quoted(true), numbervars(true), spacing(next_argument)]]).

error_status(sandbox(Status, _), Status) :- !.
error_status(time_limit_exceeded, time_limit) :- !.
error_status(error(resource_error(_), _), resource) :- !.
error_status(error(permission_error(call, sandboxed, _), _), refused) :- !.
error_status(error(instantiation_error, sandbox(_, _)), refused) :- !.
error_status(error(instantiation_error, sandbox(_)), refused) :- !.
error_status(error(_, sandbox(_)), refused) :- !.
error_status(error(existence_error(procedure, _), sandbox(_, _)), refused) :- !.
error_status(_, error).

error_message(sandbox(_, Format-Args), Message) :- !, format(string(Message), Format, Args).
error_message(time_limit_exceeded, "the goal ran out of time") :- !.
error_message(error(resource_error(What), _), Message) :- !,
    format(string(Message), "the goal ran out of ~w", [What]).
error_message(error(permission_error(call, sandboxed, What), sandbox(Why)), Message) :- !,
    format(string(Message), "refused: ~q is not allowed (~w)", [What, Why]).
error_message(error(permission_error(call, sandboxed, What), _), Message) :- !,
    format(string(Message), "refused by the sandbox: ~q", [What]).
error_message(error(instantiation_error, sandbox(Why)), Message) :- atom(Why), !,
    format(string(Message), "refused: ~w", [Why]).
error_message(error(instantiation_error, sandbox(_, _)), Message) :- !,
    Message = "refused by the sandbox: a goal it cannot check (a variable as a goal)".
error_message(Error, Message) :-
    catch(( '$messages':translate_message(Error, Lines, []),
            with_output_to(string(Message0), print_message_lines(current_output, '', Lines)) ),
          _, fail),
    !,
    split_string(Message0, "\n", " ", Parts0), exclude(==(""), Parts0, Parts),
    atomic_list_concat(Parts, ' ', Message1),
    truncated(Message1, Message).
error_message(Error, Message) :-
    format(string(Message0), "~q", [Error]),
    truncated(Message0, Message).

truncated(Text, Short) :-
    (   string_length(Text, N), N > 300
    ->  sub_string(Text, 0, 300, _, Head), string_concat(Head, "...", Short)
    ;   atom_string(Text, Short)
    ).
