/*  plunit tests of qsn3d_diff (kb/diff.pl): correspondence, changes, tidy plans and their English.
    Run from anywhere: swipl -g run_tests -t halt tests/test_diff.pl
*/
:- prolog_load_context(directory, Dir),
   atom_concat(Dir, '/../kb/diff', Diff),
   use_module(Diff).
:- use_module(library(plunit)).

% The bundled living room (scenes/living-room.json) as a scene term.
living_room(scene(living_room,
    [ object(armchair, armChair, c(-1.1,0.55,3.2), s(0.8,0.9,0.8), f(0.0,0.0,-1.0)),
      object(office_chair, officeChair, c(0.1,0.5,3.4), s(0.6,1.0,0.6), f(-0.38,0.0,-0.92)),
      object(bin, rubbishBin, c(-1.0,0.82,2.1), s(0.3,0.35,0.3), none),
      object(stool, stool, c(0.1,0.77,2.2), s(0.36,0.46,0.36), none)
    ], [])).

% The same room after a night: other ids, the stool pushed right, the office chair turned,
% the bin gone and a box left in the foreground.
untidy(scene(untidy,
    [ object(o1, armChair, c(-1.1,0.55,3.2), s(0.8,0.9,0.8), f(0.0,0.0,-1.0)),
      object(o2, officeChair, c(0.1,0.5,3.4), s(0.6,1.0,0.6), f(1.0,0.0,0.0)),
      object(o3, stool, c(1.0,0.77,2.2), s(0.36,0.46,0.36), none),
      object(o4, box, c(0.0,0.5,1.0), s(0.3,0.3,0.3), none)
    ], [])).

two_stools(scene(s, [ object(a, stool, c(-1.0,0.7,2.0), s(0.4,0.5,0.4), none),
                      object(b, stool, c(1.0,0.7,2.0), s(0.4,0.5,0.4), none) ], [])).

:- begin_tests(diff).

test(same_scene_no_changes_no_plan) :-
    living_room(S),
    scene_changes(S, S, Changes), assertion(Changes == []),
    tidy_plan(S, S, Plan), assertion(Plan == []).

test(correspondence_by_category_and_place) :-
    living_room(A), untidy(B),
    scene_correspondence(A, B, Pairs),
    assertion(Pairs == [armchair-o1, office_chair-o2, stool-o3]).

test(optimal_assignment_of_two_of_a_kind) :-
    two_stools(A),
    B = scene(t, [ object(y, stool, c(1.1,0.7,2.0), s(0.4,0.5,0.4), none),
                   object(x, stool, c(-0.9,0.7,2.0), s(0.4,0.5,0.4), none) ], []),
    scene_correspondence(A, B, Pairs),
    assertion(Pairs == [a-x, b-y]),
    scene_changes(A, B, Changes),
    assertion(Changes == []).

test(changes) :-
    living_room(A), untidy(B),
    scene_changes(A, B, Changes),
    assertion(memberchk(turned(office_chair, o2, front, right), Changes)),
    assertion(memberchk(disappeared(bin), Changes)),
    assertion(memberchk(appeared(o4), Changes)),
    memberchk(moved(stool, o3, Metres, Qualitative), Changes),
    assertion(abs(Metres - 0.9) < 0.01),
    assertion(memberchk(location_wrt_observer(centre, right), Qualitative)).

test(tiny_displacement_is_no_move) :-
    two_stools(A),
    B = scene(t, [ object(a, stool, c(-1.05,0.7,2.02), s(0.4,0.5,0.4), none),
                   object(b, stool, c(1.0,0.7,2.0), s(0.4,0.5,0.4), none) ], []),
    scene_changes(A, B, Changes),
    assertion(Changes == []).

test(small_displacement_across_a_boundary_is_a_move) :-
    % 2.45 m to 2.55 m crosses d_n = 2.5: foreground to background.
    A = scene(a, [object(s, stool, c(0.0,0.7,2.45), s(0.4,0.5,0.4), none)], []),
    B = scene(b, [object(s, stool, c(0.0,0.7,2.55), s(0.4,0.5,0.4), none)], []),
    scene_changes(A, B, Changes),
    assertion(Changes = [moved(s, s, _, [distance_wrt_observer(foreground, background)])]).

test(replaced) :-
    A = scene(a, [object(s, stool, c(0.0,0.7,2.0), s(0.4,0.5,0.4), none)], []),
    B = scene(b, [object(r, rubbishBin, c(0.1,0.8,2.0), s(0.3,0.35,0.3), none)], []),
    scene_changes(A, B, Changes),
    assertion(Changes == [replaced(s, r)]),
    tidy_plan(A, B, Plan),
    assertion(Plan == [remove(r), bring(stool, deictic(centre, foreground))]).

test(plan_order_and_placements) :-
    living_room(A), untidy(B),
    tidy_plan(A, B, Plan),
    assertion(Plan == [ remove(o4),
                        bring(rubbishBin, intrinsic(o1, centre)),
                        turn(o2, front),
                        move(o3, intrinsic(o1, left)) ]).

test(reference_object_is_placed_first) :-
    % The armchair and the stool in front of it both moved: the armchair is put back first.
    A = scene(a, [ object(s, stool, c(0.0,0.7,2.0), s(0.4,0.5,0.4), none),
                   object(c, armChair, c(0.0,0.5,3.0), s(0.8,0.9,0.8), f(0.0,0.0,-1.0)) ], []),
    B = scene(b, [ object(s, stool, c(1.5,0.7,1.0), s(0.4,0.5,0.4), none),
                   object(c, armChair, c(-1.5,0.5,4.0), s(0.8,0.9,0.8), f(0.0,0.0,-1.0)) ], []),
    tidy_plan(A, B, Plan),
    assertion(Plan == [move(c, deictic(centre, background)), move(s, intrinsic(c, centre))]).

test(english) :-
    living_room(A), untidy(B),
    scene_changes(A, B, Changes), tidy_plan(A, B, Plan),
    diff_text(A, B, Changes, Plan, Text),
    assertion(sub_string(Text, _, _, _, "The office chair turned from the front to the right")),
    assertion(sub_string(Text, _, _, _, "a box appeared")),
    assertion(sub_string(Text, _, _, _,
        "Remove the box. Bring back the rubbish bin in front of the armchair. Turn the office chair to face the front. Move the stool to the left of the armchair.")).

test(english_observer_placement) :-
    A = scene(a, [object(s, stool, c(0.0,0.7,2.0), s(0.4,0.5,0.4), none)], []),
    B = scene(b, [object(s, stool, c(1.5,0.7,2.0), s(0.4,0.5,0.4), none)], []),
    tidy_plan(A, B, Plan),
    diff_text(A, B, [], Plan, Text),
    assertion(Text == "Nothing changed. Move the stool to the centre of the foreground.").

test(options_threshold) :-
    two_stools(A),
    B = scene(t, [ object(a, stool, c(-1.3,0.7,2.0), s(0.4,0.5,0.4), none),
                   object(b, stool, c(1.0,0.7,2.0), s(0.4,0.5,0.4), none) ], []),
    scene_changes(A, B, [move_threshold=0.5], Quiet), assertion(Quiet == []),
    scene_changes(A, B, [move_threshold=0.1], Loud), assertion(Loud = [moved(a, a, _, _)]).

test(identity_by_id_and_category_first) :-
    % By place the two stools did not move; by their ids they swapped places.
    two_stools(A),
    B = scene(t, [ object(a, stool, c(1.0,0.7,2.0), s(0.4,0.5,0.4), none),
                   object(b, stool, c(-1.0,0.7,2.0), s(0.4,0.5,0.4), none) ], []),
    scene_correspondence(A, B, Pairs),
    assertion(Pairs == [a-a, b-b]).

test(steps_of_the_untidy_room) :-
    living_room(A), untidy(B),
    tidy_steps(A, B, [], Steps, Unrestored),
    assertion(Unrestored == []),
    assertion(Steps = [ step(remove, o4, box, none, none, observer, _),
                        step(bring, bin, rubbishBin, c(-1.0,0.82,2.1), none, o1, _),
                        step(turn, o2, officeChair, none, f(-0.38,0.0,-0.92), observer, sector(front)),
                        step(move, o3, stool, c(0.1,0.77,2.2), none, o1, _) ]),
    restored_scene(A, B, Steps, Restored),
    qsn3d_model:scene_facts(A, FA), qsn3d_model:scene_facts(Restored, FR),
    msort(FA, SA), msort(FR, SR),
    assertion(SA == SR).

test(steps_never_anchored_on_an_object_still_to_be_moved) :-
    % Each chair moved, and in the tidy room each is close to the other.
    A = scene(a, [ object(ac, armChair, c(-0.5,0.5,3.0), s(0.8,0.9,0.8), f(0.0,0.0,-1.0)),
                   object(oc, officeChair, c(0.5,0.5,3.0), s(0.6,1.0,0.6), f(0.0,0.0,-1.0)) ], []),
    B = scene(b, [ object(ac, armChair, c(1.5,0.5,3.0), s(0.8,0.9,0.8), f(0.0,0.0,-1.0)),
                   object(oc, officeChair, c(-1.5,0.5,3.0), s(0.6,1.0,0.6), f(0.0,0.0,-1.0)) ], []),
    tidy_step_terms(A, B, Steps),
    assertion(Steps == [ move(ac, c(-0.5,0.5,3.0), f(0.0,0.0,-1.0), observer),
                         move(oc, c(0.5,0.5,3.0), f(0.0,0.0,-1.0), ac) ]).

test(no_step_for_a_small_displacement) :-
    two_stools(A),
    B = scene(t, [ object(a, stool, c(-0.98,0.7,2.01), s(0.4,0.5,0.4), none),
                   object(b, stool, c(1.0,0.7,2.0), s(0.4,0.5,0.4), none) ], []),
    tidy_steps(A, B, [], Steps, Unrestored),
    assertion(Steps == []), assertion(Unrestored == []).

test(a_small_displacement_that_changes_a_fact_gets_a_step) :-
    % 5 cm, no change scene_changes/4 reports, but the stools 2.0 m apart are no longer close.
    two_stools(A),
    B = scene(t, [ object(a, stool, c(-1.05,0.7,2.02), s(0.4,0.5,0.4), none),
                   object(b, stool, c(1.0,0.7,2.0), s(0.4,0.5,0.4), none) ], []),
    scene_changes(A, B, Changes), assertion(Changes == []),
    tidy_steps(A, B, [], Steps, Unrestored),
    assertion(Steps = [step(move, a, stool, c(-1.0,0.7,2.0), none, observer, _)]),
    assertion(Unrestored == []).

test(removal_before_the_bring_it_makes_room_for) :-
    A = scene(a, [object(s, stool, c(0.0,0.7,2.0), s(0.4,0.5,0.4), none)], []),
    B = scene(b, [object(r, rubbishBin, c(0.1,0.8,2.0), s(0.3,0.35,0.3), none)], []),
    tidy_steps(A, B, [], Steps, []),
    assertion(Steps = [step(remove, r, rubbishBin, none, none, observer, replacing(stool, _)),
                       step(bring, s, stool, c(0.0,0.7,2.0), none, observer, _)]),
    maplist([S, T]>>( phrase(qsn3d_tidy_grammar:step_sentence(S), W), qsn3d_words:words_text(W, T) ),
            Steps, Texts),
    assertion(Texts == ["Take away the rubbish bin in the centre, 2.0 m ahead of you: it replaced the stool.",
                        "Bring back the stool in the centre, 2.0 m ahead of you."]).

test(a_brought_back_object_whose_id_is_taken) :-
    % The later scene's chair x is the tidy room's chair y; the tidy room's stool x is missing.
    A = scene(a, [ object(x, stool, c(0.0,0.7,2.0), s(0.4,0.5,0.4), none),
                   object(y, officeChair, c(1.0,0.5,3.0), s(0.6,1.0,0.6), f(0.0,0.0,-1.0)) ], []),
    B = scene(b, [ object(x, officeChair, c(1.0,0.5,3.0), s(0.6,1.0,0.6), f(0.0,0.0,-1.0)) ], []),
    tidy_steps(A, B, [], Steps, Unrestored),
    assertion(Unrestored == []),
    assertion(Steps = [step(bring, x_2, stool, c(0.0,0.7,2.0), none, x, _)]).

test(what_cannot_be_restored_is_said) :-
    % The tidy stool had no front; the later one has one, and no step takes a front away.
    A = scene(a, [object(s, stool, c(0.0,0.7,2.0), s(0.4,0.5,0.4), none)], []),
    B = scene(b, [object(s, stool, c(0.0,0.7,2.0), s(0.4,0.5,0.4), f(1.0,0.0,0.0))], []),
    tidy_steps(A, B, [], Steps, Unrestored),
    assertion(Steps == []),
    assertion(Unrestored == [missing(is_oriented(no, s, none)), extra(is_oriented(yes, s, right))]).

:- end_tests(diff).
