:- module(qsn3d_repl,
          [ stored_scene/2,                 % ?Id, ?Scene
            use_scene/1,                    % +Id
            current_scene/1,                % -Id
            scenes/0,
            facts/0,
            is_categorized/2,               % ?Object, ?Category
            location_wrt_observer/2,        % ?Object, ?Label
            distance_wrt_observer/2,        % ?Object, ?Label
            close_object/2,                 % ?Object, ?Other
            is_oriented/3,                  % ?Answer, ?Object, ?Direction
            location_wrt_close_object/3,    % ?Oriented, ?Other, ?Label
            in_between/3,                   % ?Object, ?A, ?B
            scene_diff/3,                   % +Before, +After, -Changes
            scene_plan/3,                   % +Before, +After, -Plan
            scene_steps/3,                  % +Before, +After, -Steps
            ask/1,                          % +Question
            write_scene_file/2,             % +File, +SceneDicts
            write_size_range_file/1,        % +File
            banner/0,
            batch/0
          ]).
:- reexport(model).
:- reexport(plausibility, [category_size_range/4, fallback_size_range/4, size_measure/1]).
:- reexport(categories, [category/1, category_is_a/2, category_oriented/2, category_noun/2, category_plural/2,
                         seat_category/1]).
:- reexport(params, [plausibility_param/2]).
:- use_module(library(apply)).
:- use_module(library(lists)).

/** <module> The interactive toplevel of `qsn3d repl`: the stored scenes at hand

`qsn3d repl` writes the stored scenes to a file of stored_scene(Id, Scene) facts (Scene a
qsn3d_model scene/3 term) and starts swipl with this module and that file.  One scene is
*current* (the most recent unless use_scene/1 chose another); the paper's predicates of Table 1
without their scene argument ask about it:

    ?- location_wrt_observer(O, left).
    ?- use_scene(s2), close_object(stool, X).
    ?- scene_diff(s1, s2, Changes).
    ?- scene_steps(s1, s2, Steps).
    ?- ask("what changed?").

The three-argument predicates of qsn3d_model (location_wrt_observer(Scene, O, L), ...) are
re-exported for scene terms of your own, and so is the knowledge of the categories that an
untrusted goal may read too (qsn3d_sandbox:knowledge_predicate/1): the size ranges of the
store's active model (the bundled one unless another was made active), stated by the file
write_size_range_file/1 wrote, the limits of furniture and the category table's relations:

    ?- category_size_range(officeChair, height, Low, High).
    ?- fallback_size_range(sofa, depth, Low, High).
    ?- seat_category(C), category_noun(C, Words).
    ?- plausibility_param(seat_max_top, Limit).
*/

:- dynamic stored_scene/2, chosen_scene/1.
:- multifile stored_scene/2.

:- prolog_load_context(directory, Dir), asserta(kb_directory(Dir)).

%!  stored_scene(?Id, ?Scene) is nondet.
%
%   Scene is the scene term of the stored scene Id, oldest first.

%!  use_scene(+Id) is det.
%
%   Makes the stored scene Id the current one.

use_scene(Id) :-
    must_be(atom, Id),
    (   stored_scene(Id, _)
    ->  retractall(chosen_scene(_)), assertz(chosen_scene(Id))
    ;   existence_error(stored_scene, Id)
    ).

%!  current_scene(-Id) is semidet.
%
%   Id is the current scene: the one use_scene/1 chose, else the most recent stored one.

current_scene(Id) :-
    (   chosen_scene(Id0)
    ->  Id = Id0
    ;   findall(I, stored_scene(I, _), Ids), last(Ids, Id)
    ).

scene(Scene) :-
    (   current_scene(Id), stored_scene(Id, Scene)
    ->  true
    ;   existence_error(stored_scene, current)
    ).

%!  scenes is det.
%
%   Prints the stored scenes, marking the current one.

scenes :-
    ( current_scene(Current) -> true ; Current = none ),
    forall(stored_scene(Id, scene(_, Objects, _)),
           (   length(Objects, N),
               ( Id == Current -> Mark = '*' ; Mark = ' ' ),
               format("~w ~w~t~12|~D objects~n", [Mark, Id, N])
           )).

%!  facts is det.
%
%   Prints the paper's facts about the current scene as clauses.

facts :-
    scene(Scene),
    scene_facts(Scene, Facts),
    forall(member(F, Facts), portray_clause(F)).

is_categorized(O, C)                :- scene(S), qsn3d_model:is_categorized(S, O, C).
is_categorized(C, P)                :- scene(_), category_parent(C, P).
location_wrt_observer(O, L)         :- scene(S), qsn3d_model:location_wrt_observer(S, O, L).
distance_wrt_observer(O, D)         :- scene(S), qsn3d_model:distance_wrt_observer(S, O, D).
close_object(O1, O2)                :- scene(S), qsn3d_model:close_object(S, O1, O2).
is_oriented(A, O, D)                :- scene(S), qsn3d_model:is_oriented(S, A, O, D).
location_wrt_close_object(O1, O2, L) :- scene(S), qsn3d_model:location_wrt_close_object(S, O1, O2, L).
in_between(O, A, B)                 :- scene(S), qsn3d_model:in_between(S, O, A, B).

%!  scene_diff(+Before, +After, -Changes) is det.
%
%   Changes from the stored scene Before to the stored scene After (qsn3d_diff:scene_changes/3):
%   moved/4, turned/4, replaced/2, disappeared/1, appeared/1.

scene_diff(BeforeId, AfterId, Changes) :-
    stored_pair(BeforeId, AfterId, Before, After),
    diff_loaded,
    qsn3d_diff:scene_changes(Before, After, Changes).

%!  scene_plan(+Before, +After, -Plan) is det.
%
%   The actions that put the stored scene After back as Before was (qsn3d_diff:tidy_plan/3).

scene_plan(BeforeId, AfterId, Plan) :-
    stored_pair(BeforeId, AfterId, Before, After),
    diff_loaded,
    qsn3d_diff:tidy_plan(Before, After, Plan).

%!  scene_steps(+Before, +After, -Steps) is det.
%
%   The steps, in the order to carry them out, that put the stored scene After back as Before
%   was (qsn3d_diff:tidy_step_terms/3): remove(Object, none, none, observer),
%   bring(Object, c(X,Y,Z), Facing, RelativeTo), move(Object, c(X,Y,Z), Facing, RelativeTo),
%   turn(Object, none, Facing, observer).  RelativeTo is the object already in place that the
%   step is anchored on, or `observer`; Facing is f(FX,FY,FZ), or `none` to leave it as it is.

scene_steps(BeforeId, AfterId, Steps) :-
    stored_pair(BeforeId, AfterId, Before, After),
    diff_loaded,
    qsn3d_diff:tidy_step_terms(Before, After, Steps).

%!  ask(+Question) is det.
%
%   Prints the English answer to Question (a string, as POST /ask takes it) about the current
%   scene and the stored scenes (qsn3d_questions), or where the question could not be read
%   and the questions closest to it.

ask(Question) :-
    questions_loaded,
    scene(Scene),
    findall(Id-S, stored_scene(Id, S), ScenePairs),
    qsn3d_questions:scene_ask(Question, Scene, ScenePairs, 3, Result),
    (   Result = answer(Answer, _)
    ->  format("~w~n", [Answer])
    ;   Result = error(Message, _),
        format("Not understood: ~w~n", [Message])
    ).

questions_loaded :-
    current_predicate(qsn3d_questions:scene_ask/5),
    !.
questions_loaded :-
    kb_directory(Dir),
    directory_file_path(Dir, 'questions.pl', File),
    use_module(File, []).

stored_pair(BeforeId, AfterId, Before, After) :-
    (   stored_scene(BeforeId, Before) -> true ; existence_error(stored_scene, BeforeId) ),
    (   stored_scene(AfterId, After) -> true ; existence_error(stored_scene, AfterId) ).

diff_loaded :-
    current_predicate(qsn3d_diff:scene_changes/3),
    !.
diff_loaded :-
    kb_directory(Dir),
    directory_file_path(Dir, 'diff.pl', File),
    (   exists_file(File)
    ->  use_module(File)
    ;   existence_error(knowledge_base_module, File)
    ).

%!  write_scene_file(+File, +SceneDicts) is det.
%
%   Writes the scenes (dicts in the scene format, each with its stored id) to File as
%   stored_scene/2 clauses of this module, which consult/1 reads back.

write_scene_file(File, Dicts) :-
    setup_call_cleanup(
        open(File, write, Out, [encoding(utf8)]),
        ( format(Out, "% The stored scenes of qsn3d, written by qsn3d repl.~n", []),
          format(Out, ":- encoding(utf8).~n", []),
          forall(member(Dict, Dicts),
                 (   scene_from_dict(Dict, Scene),
                     Scene = scene(Id, _, _),
                     format(Out, "~q.~n", [qsn3d_repl:stored_scene(Id, Scene)])
                 )) ),
        close(Out)).

%!  write_size_range_file(+File) is det.
%
%   Writes the size ranges stated now (category_size_range/4, fallback_size_range/4) to File as
%   a directive that states them again (qsn3d_plausibility:set_size_ranges/2) when the file is
%   loaded: `qsn3d repl` states its model's ranges, then hands this file to swipl.

write_size_range_file(File) :-
    findall([C, M, L, H], category_size_range(C, M, L, H), Ranges),
    findall([C, M, L, H], fallback_size_range(C, M, L, H), FallbackRanges),
    setup_call_cleanup(
        open(File, write, Out, [encoding(utf8)]),
        ( format(Out, "% The size ranges of the model qsn3d repl uses, written by qsn3d repl.~n", []),
          format(Out, ":- encoding(utf8).~n", []),
          format(Out, ":- ~q.~n", [qsn3d_plausibility:set_size_ranges(Ranges, FallbackRanges)]) ),
        close(Out)).

%!  banner is det.
%
%   Greets the user with the stored scenes and a few queries to try.

banner :-
    aggregate_all(count, stored_scene(_, _), N),
    (   current_scene(Id)
    ->  format("qsn3d: ~D stored scenes; the current scene is ~w (use_scene(Id) chooses another; scenes. lists them).~n",
               [N, Id])
    ;   format("qsn3d: no stored scenes yet (POST some to qsn3d serve).~n", [])
    ),
    format("Try: location_wrt_observer(O, left).  close_object(O1, O2).  facts.  scene_diff(s1, s2, C).  ask(\"what changed?\").~n", []),
    format("     category_size_range(officeChair, height, Low, High).  seat_category(C).~n", []).

%!  batch is det.
%
%   The toplevel for piped input (`echo "location_wrt_observer(O, left)." | qsn3d repl`): reads
%   queries from user_input up to its end and prints every answer (at most 100 per query) as the
%   interactive toplevel would, without asking for `;`.

batch :-
    repeat,
    catch(read_term(user_input, Goal, [variable_names(Names)]), Error,
          ( print_message(error, Error), fail )),
    (   Goal == end_of_file
    ->  !
    ;   batch_query(Goal, Names),
        fail
    ).

batch_query(Goal, Names) :-
    \+ \+ ( maplist([Name = Var]>>( Var = '$VAR'(Name) ), Names),
            term_variables(Goal, Unnamed), maplist(=('$VAR'('_')), Unnamed),
            format("?- ~W.~n", [Goal, [quoted(true), numbervars(true), portray(true), spacing(next_argument)]]) ),
    exclude(anonymous, Names, Shown),
    (   catch(findnsols(101, Shown, user:Goal, Answers), Error, ( print_message(error, Error), fail ))
    ->  !, print_answers(Answers, Shown)
    ;   true
    ),
    nl.

anonymous(Name = _) :- sub_atom(Name, 0, _, _, '_').

print_answers([], _) :- !, format("false.~n").
print_answers(_, []) :- !, format("true.~n").
print_answers(Answers, _) :-
    length(Answers, N),
    (   N > 100 -> length(Shown, 100), append(Shown, _, Answers), More = true
    ;   Shown = Answers, More = false
    ),
    print_each(Shown, More).

print_each([Answer], More) :- !,
    print_bindings(Answer),
    (   More == true -> format(" ;~n... (more than 100 answers)~n") ; format(".~n") ).
print_each([Answer|Rest], More) :-
    print_bindings(Answer), format(" ;~n"),
    print_each(Rest, More).

print_bindings(Bindings) :-
    \+ \+ ( bind_names(Bindings),
            foldl(print_binding, Bindings, "", _) ).

bind_names(Bindings) :- maplist([Name = Value]>>( var(Value) -> Value = '$VAR'(Name) ; true ), Bindings).

print_binding(Name = Value, Separator, ",\n") :-
    (   Value == '$VAR'(Name)
    ->  true
    ;   format("~w~w = ~W", [Separator, Name, Value,
                             [quoted(true), numbervars(true), portray(true), spacing(next_argument)]])
    ).
