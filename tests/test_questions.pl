/*  plunit tests of qsn3d_questions (kb/questions.pl) and qsn3d_history (kb/history.pl).
    Run from anywhere: swipl -g run_tests -t halt tests/test_questions.pl
*/
:- prolog_load_context(directory, Dir),
   atom_concat(Dir, '/../kb/questions', Questions),
   atom_concat(Dir, '/../kb/history', History),
   atom_concat(Dir, '/../kb/tidy_grammar', Grammar),
   atom_concat(Dir, '/../kb/words', Words),
   use_module(Questions), use_module(History), use_module(Grammar), use_module(Words).
:- use_module(library(plunit)).

living_room(scene(living_room,
    [ object(armchair, armChair, c(-1.1,0.55,3.2), s(0.8,0.9,0.8), f(0.0,0.0,-1.0)),
      object(office_chair, officeChair, c(0.1,0.5,3.4), s(0.6,1.0,0.6), f(-0.38,0.0,-0.92)),
      object(bin, rubbishBin, c(-1.0,0.82,2.1), s(0.3,0.35,0.3), none),
      object(stool, stool, c(0.1,0.77,2.2), s(0.36,0.46,0.36), none)
    ], [])).
untidy(scene(untidy,
    [ object(o1, armChair, c(-1.1,0.55,3.2), s(0.8,0.9,0.8), f(0.0,0.0,-1.0)),
      object(o2, officeChair, c(0.1,0.5,3.4), s(0.6,1.0,0.6), f(1.0,0.0,0.0)),
      object(o3, stool, c(-1.1,0.77,4.0), s(0.36,0.46,0.36), none)
    ], [])).

%   answer(+Text, -Answer, -Facts): the English answer about the living room, with the
%   stored scenes s1 (the living room) and s2 (untidy).
answer(Text, Answer, Facts) :-
    living_room(S), untidy(U),
    text_words(Text, Tokens),
    parse_question(Tokens, question(Q)),
    answer_question(Q, S, [s1-S, s2-U], Words, Facts),
    words_text(Words, Answer).

:- begin_tests(questions).

test(tokens) :-
    text_words("Where's the Office Chair?", T),
    assertion(T == [where, is, the, office, chair]).

test(where) :-
    answer("Where is the stool?", A, F),
    assertion(A == "The stool is in the centre, in the foreground, to the left of the armchair and in front of the office chair."),
    assertion(memberchk(location_wrt_observer(stool, centre), F)).

test(where_missing) :-
    answer("where is the sofa", A, F),
    assertion(A == "There is no sofa in this scene."), assertion(F == []).

test(left_of_oriented_is_intrinsic) :-
    answer("What is left of the armchair?", A, _),
    assertion(A == "The armchair has the office chair and the stool on its left.").

test(behind_non_oriented_is_deictic) :-
    answer("what is behind the stool", A, F),
    assertion(A == "The office chair is behind the stool, as seen by the observer."),
    assertion(F == [deictic_location(stool, office_chair, behind)]).

test(left_of_non_oriented_is_observer_left) :-
    answer("WHAT IS TO THE LEFT OF THE STOOL", A, _),
    % The armchair is farther, but more to the left than behind the stool.
    assertion(A == "The armchair and the rubbish bin are to the left of the stool, as seen by the observer.").

test(is_in_front) :-
    answer("is the stool in front of the office chair?", A, _),
    assertion(A == "Yes, the stool is in front of the office chair.").

test(is_behind_no) :-
    answer("is the bin behind the stool", A, _),
    assertion(A == "No, the rubbish bin is to the left of the stool.").

test(is_place) :-
    answer("is the stool on the right", A, _),
    assertion(A == "No, the stool is in the centre.").

test(which_foreground) :-
    answer("Which objects are in the foreground?", A, _),
    assertion(A == "The rubbish bin and the stool are in the foreground.").

test(how_many_chairs_uses_the_hierarchy) :-
    answer("how many chairs are there?", A, _),
    assertion(A == "There are two chairs: an armchair and an office chair.").

test(how_many_wooden_chairs_are_chairs) :-
    S = scene(x, [ object(w, 'wooden-chair', c(0.0,0.5,2.0), s(0.5,0.9,0.5), f(0.0,0.0,-1.0)),
                   object(v, 'white-chair', c(1.0,0.5,2.0), s(0.5,0.9,0.5), f(0.0,0.0,-1.0)),
                   object(t, 'white-table', c(0.5,0.5,3.0), s(0.5,0.9,0.5), none) ], []),
    parse_question([how, many, chairs, are, there], question(Q)),
    answer_question(Q, S, [], Words, _),
    assertion(Words = [there, are, two, chairs|_]).

test(how_many_none) :-
    answer("how many sofas are there", A, _),
    assertion(A == "There are no sofas.").

test(changes_between_scenes) :-
    answer("what changed between scenes s1 and s2", A, F),
    assertion(sub_string(A, 0, _, _, "The office chair turned: it now faces to your right (it faced towards you).")),
    assertion(memberchk(disappeared(bin), F)).

test(tidy) :-
    answer("How do I tidy scene S2 back to scene s1?", A, F),
    assertion(sub_string(A, 0, _, _, "Bring back the rubbish bin")),
    assertion(memberchk(turn(o2, _, _, _), F)).

test(history_relation) :-
    answer("in which scenes was the stool in front of the office chair", A, F),
    assertion(A == "The stool was in front of the office chair in scene s1."),
    assertion(F == [in_scene(s1, location_wrt_close_object(office_chair, stool, centre))]).

test(history_place) :-
    answer("in which scenes was the stool in the background", A, _),
    assertion(A == "The stool was in the background in scene s2.").

test(history_behind) :-
    answer("in which scenes was the stool behind the armchair", A, _),
    assertion(A == "The stool was behind the armchair in scene s2.").

test(history_never) :-
    answer("in which scenes was the rubbish bin behind the armchair", A, _),
    assertion(A == "The rubbish bin was behind the armchair in none of the two stored scenes.").

test(unknown_scene, throws(qsn3d_question(_))) :-
    answer("what changed between scenes s1 and s9", _, _).

test(parse_stops_where_it_fails) :-
    text_words("where the stool", T),
    parse_question(T, R),
    assertion(R == stopped([where], the)).

test(parse_stops_at_end) :-
    parse_question([where, is], R),
    assertion(R == stopped([where, is], end)).

:- end_tests(questions).

:- begin_tests(history).

test(scenes_where) :-
    living_room(S), untidy(U),
    scenes_where([s1-S, s2-U], location(stool, centre), Hits),
    assertion(Hits = [s1-location_wrt_observer(stool, centre)]).

test(deictic_location_left) :-
    living_room(S),
    assertion(deictic_location(S, stool, bin, left)),
    assertion(\+ deictic_location(S, stool, bin, right)).

:- end_tests(history).
