/*  plunit tests of the QSn3D qualitative model (kb/model.pl, kb/params.pl).

    swipl -g run_tests -t halt tests/test_model.pl

works from any directory: the modules are loaded relative to this file.
*/

:- prolog_load_context(directory, Dir),
   directory_file_path(Dir, '../kb/model', Model),
   directory_file_path(Dir, '../kb/params', Params),
   use_module(Model),
   use_module(Params).
:- use_module(library(plunit)).
:- use_module(library(apply)).
:- use_module(library(lists)).

%   Scenes for the tests: one term per object, o(Id, Category, X, Z, Facing).

test_scene(Objects, Params, scene(test, Terms, Params)) :-
    maplist(object_term, Objects, Terms).

object_term(o(Id, Category, X, Z, Facing), object(Id, Category, c(X, 0.5, Z), s(0.5, 1.0, 0.5), Facing)).

one_object_scene(X, Z, Params, Scene) :-
    test_scene([o(a, stool, X, Z, none)], Params, Scene).

%   at_angle(+Degrees, +Range, -X, -Z): a floor point at Degrees of the LoRS (0 left, 180 right).
at_angle(Degrees, Range, X, Z) :-
    X is -Range * cos(Degrees * pi / 180),
    Z is Range * sin(Degrees * pi / 180).

location_at(Degrees, Params, Label) :-
    at_angle(Degrees, 2.0, X, Z),
    one_object_scene(X, Z, Params, Scene),
    location_wrt_observer(Scene, a, Label).

distance_at(Z, Params, Label) :-
    one_object_scene(0.0, Z, Params, Scene),
    distance_wrt_observer(Scene, a, Label).

%   facing(+Degrees, -Facing): the facing vector at Degrees from "towards the observer",
%   positive towards the observer's right.
facing(Degrees, f(FX, 0.0, FZ)) :-
    FX is sin(Degrees * pi / 180),
    FZ is -cos(Degrees * pi / 180).

%   The paper's own scene 3 (Table 6).
scene3(scene(scene03,
             [ object(object_0z, stool, c(0.05, 0.77, 1.8), s(0.36, 0.46, 0.36), none),
               object(object_1z, officeChair, c(-0.9, 0.5, 3.1), s(0.6, 1.0, 0.6),
                      f(0.7071, 0.0, -0.7071)) ],
             [])).

:- begin_tests(location).

test(boundary_points_are_exact) :-
    forall(member(D, [80, 100, 36, 72, 108, 144]),
           ( at_angle(D, 1.0, X, Z),
             qsn3d_model:observer_angle(c(X, 0, Z), A),
             A =:= D )).
test(eighty_is_left) :-
    location_at(80, [], left).
test(just_past_eighty_is_centre) :-
    location_at(80.0001, [], centre).
test(hundred_is_centre) :-
    location_at(100, [], centre).
test(just_past_hundred_is_right) :-
    location_at(100.0001, [], right).
test(extremes, Labels == [left, left, centre, right, right]) :-
    maplist([D, L]>>location_at(D, [], L), [0, 45, 90, 135, 180], Labels).
test(one_label_only, all(L == [centre])) :-
    location_at(90, [], L).
test(behind_the_observer_on_the_left) :-
    one_object_scene(-1.0, -2.0, [], Scene),
    location_wrt_observer(Scene, a, left).
test(behind_the_observer_on_the_right) :-
    one_object_scene(1.0, -2.0, [], Scene),
    location_wrt_observer(Scene, a, right).
test(beside_the_observer) :-
    one_object_scene(-1.0, 0.0, [], Left),
    location_wrt_observer(Left, a, left),
    one_object_scene(1.0, 0.0, [], Right),
    location_wrt_observer(Right, a, right).
test(five_location_labels, Labels == [far_left, left, centre, right, far_right]) :-
    Params = [ location_labels=[far_left, left, centre, right, far_right],
               location_angles=[36, 72, 108, 144] ],
    check_params(Params),
    maplist([D, L]>>location_at(D, Params, L), [20, 50, 90, 130, 170], Labels).
test(five_labels_bounds_closed_above, Labels == [far_left, left, centre, right]) :-
    Params = [ location_labels=[far_left, left, centre, right, far_right],
               location_angles=[36, 72, 108, 144] ],
    maplist([D, L]>>location_at(D, Params, L), [36, 72, 108, 144], Labels).

:- end_tests(location).

:- begin_tests(distance).

test(default_threshold, Labels == [foreground, foreground, background]) :-
    maplist([Z, L]>>distance_at(Z, [], L), [1.0, 2.5, 2.5001], Labels).
test(distance_is_depth_not_range) :-
    one_object_scene(2.0, 2.0, [], Scene),     % range 2.83 m, depth 2 m
    distance_wrt_observer(Scene, a, foreground).
test(scene_threshold, Labels == [foreground, background]) :-
    maplist([Z, L]>>distance_at(Z, [distance_threshold=3.0], L), [2.9, 3.1], Labels).
test(three_distance_labels, Labels == [near, near, medium, medium, far]) :-
    Params = [distance_labels=[near, medium, far], distance_bounds=[1.5, 3.0]],
    check_params(Params),
    maplist([Z, L]>>distance_at(Z, Params, L), [1.0, 1.5, 2.0, 3.0, 3.5], Labels).

:- end_tests(distance).

:- begin_tests(graded).

location_degrees(Degrees, Params, Pairs) :-
    at_angle(Degrees, 2.0, X, Z),
    one_object_scene(X, Z, Params, Scene),
    findall(L-G, location_degree(Scene, a, L, G), Pairs).

distance_degrees(Z, Params, Pairs) :-
    one_object_scene(0.0, Z, Params, Scene),
    findall(L-G, distance_degree(Scene, a, L, G), Pairs).

sums_to_one(Pairs) :-
    pairs_values(Pairs, Degrees),
    sum_list(Degrees, Sum),
    abs(Sum - 1.0) < 1.0e-9.

crisp_is_max(Crisp, Pairs) :-
    memberchk(Crisp-G, Pairs),
    forall(member(_-G1, Pairs), G >= G1).

test(location_degrees_sum_to_one_and_crisp_is_max) :-
    forall(member(D, [0, 30, 74, 75, 78, 80, 80.0001, 82, 85, 90, 96, 100, 103, 105, 150, 180]),
           ( location_degrees(D, [], Pairs),
             sums_to_one(Pairs),
             location_at(D, [], Crisp),
             crisp_is_max(Crisp, Pairs) )).
test(five_labels_degrees) :-
    Params = [ location_labels=[far_left, left, centre, right, far_right],
               location_angles=[36, 72, 108, 144], location_vagueness=20 ],
    forall(between(0, 36, I),
           ( D is I * 5,
             location_degrees(D, Params, Pairs),
             sums_to_one(Pairs),
             location_at(D, Params, Crisp),
             crisp_is_max(Crisp, Pairs) )).
test(distance_degrees_sum_to_one_and_crisp_is_max) :-
    Params = [distance_labels=[near, medium, far], distance_bounds=[1.5, 3.0]],
    forall(member(Z, [0.5, 1.2, 1.4, 1.5, 1.6, 2.0, 2.8, 3.0, 3.2, 5.0]),
           ( distance_degrees(Z, Params, Pairs),
             sums_to_one(Pairs),
             distance_at(Z, Params, Crisp),
             crisp_is_max(Crisp, Pairs) )).
test(half_way_at_a_boundary) :-
    location_degrees(80, [], Pairs),
    memberchk(left-L, Pairs), memberchk(centre-C, Pairs),
    L =:= 0.5, C =:= 0.5.
test(linear_inside_the_vague_zone) :-
    location_degrees(77.5, [], Pairs),         % vague zone 75..85 by default
    memberchk(left-L, Pairs), memberchk(centre-C, Pairs),
    abs(L - 0.75) < 1.0e-9, abs(C - 0.25) < 1.0e-9.
test(vagueness_zero_is_crisp) :-
    Params = [location_vagueness=0, distance_vagueness=0],
    forall(member(D, [10, 79, 80, 80.0001, 90, 100, 101, 170]),
           ( location_degrees(D, Params, Pairs),
             location_at(D, Params, Crisp),
             forall(member(L-G, Pairs), ( L == Crisp -> G =:= 1.0 ; G =:= 0.0 )) )),
    forall(member(Z, [1.0, 2.5, 2.5001, 4.0]),
           ( distance_degrees(Z, Params, Pairs),
             distance_at(Z, Params, Crisp),
             forall(member(L-G, Pairs), ( L == Crisp -> G =:= 1.0 ; G =:= 0.0 )) )).

:- end_tests(graded).

:- begin_tests(close_object).

test(symmetric) :-
    test_scene([ o(a, stool, -1.0, 2.0, none), o(b, stool, 0.5, 2.5, none),
                 o(c, stool, 1.5, 3.8, none), o(d, stool, -0.4, 4.1, none),
                 o(e, stool, 3.0, 1.0, none) ], [], Scene),
    findall(A-B, close_object(Scene, A, B), Pairs),
    Pairs \== [],
    forall(member(A-B, Pairs), memberchk(B-A, Pairs)).
test(at_the_limit, all(O == [b])) :-
    test_scene([o(a, stool, 0.0, 2.0, none), o(b, stool, 0.0, 4.0, none),
                o(c, stool, 0.0, 4.0001, none)], [], Scene),
    close_object(Scene, a, O).
test(floor_distance_only, nondet) :-
    Scene = scene(test, [ object(a, stool, c(0.0, 0.0, 2.0), s(1,1,1), none),
                          object(b, stool, c(1.9, 5.0, 2.0), s(1,1,1), none) ], []),
    close_object(Scene, a, b).
test(parameter, nondet) :-
    test_scene([o(a, stool, 0.0, 2.0, none), o(b, stool, 0.0, 4.5, none)], [close_distance=3.0], Scene),
    close_object(Scene, a, b).
test(not_itself, fail) :-
    one_object_scene(0.0, 2.0, [], Scene),
    close_object(Scene, a, _).

:- end_tests(close_object).

:- begin_tests(orientation).

test(eight_sectors, Sectors == [front, front_right, right, back_right, back, back_left, left, front_left]) :-
    findall(S, ( member(D, [0, 45, 90, 135, 180, -135, -90, -45]),
                 facing(D, F),
                 test_scene([o(a, armChair, 0.0, 3.0, F)], [], Scene),
                 is_oriented(Scene, yes, a, S) ),
            Sectors).
test(sector_edges, Sectors == [front, front, front_right, front_right, back, back]) :-
    findall(S, ( member(D, [22.4, -22.4, 22.6, 67.4, 179.9, -179.9]),
                 facing(D, F),
                 test_scene([o(a, armChair, 0.0, 3.0, F)], [], Scene),
                 is_oriented(Scene, yes, a, S) ),
            Sectors).
test(facing_need_not_be_unit) :-
    test_scene([o(a, armChair, 0.0, 3.0, f(0.7, 0.0, -0.7))], [], Scene),
    is_oriented(Scene, yes, a, front_right).
test(not_oriented, all(A-D == [no-none])) :-
    one_object_scene(0.0, 2.0, [], Scene),
    is_oriented(Scene, A, a, D).

%   intrinsic(+Facing, +X, +Z, -Label): the label of b at (X, Z) seen from a at (0, 3);
%   fails when b is not a close object of a.
intrinsic(Facing, X, Z, Label) :-
    test_scene([o(a, armChair, 0.0, 3.0, Facing), o(b, stool, X, Z, none)], [], Scene),
    findall(L, location_wrt_close_object(Scene, a, b, L), [Label]).   % one label only

test(facing_the_observer, Labels == [left, right, centre, behind]) :-
    % its left is the observer's right
    maplist([X-Z, L]>>intrinsic(f(0.0, 0.0, -1.0), X, Z, L),
            [1.0-3.0, -1.0-3.0, 0.0-2.0, 0.0-4.0], Labels).
test(facing_right, Labels == [left, right, centre, behind]) :-
    % its left is away from the observer
    maplist([X-Z, L]>>intrinsic(f(1.0, 0.0, 0.0), X, Z, L),
            [0.0-4.0, 0.0-2.0, 1.0-3.0, -1.0-3.0], Labels).
test(facing_away, Labels == [left, right, centre, behind]) :-
    maplist([X-Z, L]>>intrinsic(f(0.0, 0.0, 1.0), X, Z, L),
            [-1.0-3.0, 1.0-3.0, 0.0-4.0, 0.0-2.0], Labels).
test(front_sector_edge, Labels == [centre, left]) :-
    % 45 degrees off its front is still in front of it (closed), just beyond is its left
    maplist([X-Z, L]>>intrinsic(f(0.0, 0.0, -1.0), X, Z, L),
            [1.0-2.0, 1.0-2.0001], Labels).
test(back_sector_edge, Labels == [left, behind]) :-
    maplist([X-Z, L]>>intrinsic(f(0.0, 0.0, -1.0), X, Z, L),
            [1.0-4.0, 0.9999-4.0], Labels).
test(only_close_objects, fail) :-
    intrinsic(f(0.0, 0.0, -1.0), 0.0, 0.5, _).
test(not_for_non_oriented_objects, fail) :-
    test_scene([o(a, stool, 0.0, 3.0, none), o(b, stool, 1.0, 3.0, none)], [], Scene),
    location_wrt_close_object(Scene, a, _, _).

:- end_tests(orientation).

:- begin_tests(in_between).

between_scene(MX, MZ, Scene) :-
    test_scene([o(a, stool, -1.0, 3.0, none), o(b, stool, 1.0, 3.0, none),
                o(m, stool, MX, MZ, none)], [], Scene).

test(in_the_middle, all(A-B == [a-b])) :-
    between_scene(0.0, 3.2, Scene),
    in_between(Scene, m, A, B).
test(too_far_from_the_line, fail) :-
    between_scene(0.0, 4.0, Scene),           % offset 1 m > 0.35 * 2 m
    in_between(Scene, m, _, _).
test(beyond_the_middle_of_the_segment, fail) :-
    between_scene(0.9, 3.0, Scene),            % at 95% of the segment
    in_between(Scene, m, _, _).
test(ratio_parameter, nondet) :-
    test_scene([o(a, stool, -1.0, 3.0, none), o(b, stool, 1.0, 3.0, none),
                o(m, stool, 0.0, 4.0, none)], [in_between_ratio=0.6], Scene),
    in_between(Scene, m, a, b).

:- end_tests(in_between).

:- begin_tests(facts).

test(scene_facts_in_the_papers_order,
     Facts == [ is_categorized(object_0z, stool),
                location_wrt_observer(object_0z, centre),
                distance_wrt_observer(object_0z, foreground),
                close_object(object_0z, object_1z),
                is_oriented(no, object_0z, none),
                is_categorized(object_1z, officeChair),
                is_categorized(officeChair, chair),
                location_wrt_observer(object_1z, left),
                distance_wrt_observer(object_1z, background),
                close_object(object_1z, object_0z),
                is_oriented(yes, object_1z, front_right),
                location_wrt_close_object(object_1z, object_0z, centre) ]) :-
    scene3(Scene),
    scene_facts(Scene, Facts).
test(close_objects_in_scene_order, Others == [d, b, c]) :-
    test_scene([o(a, stool, 0.0, 2.0, none), o(d, stool, 0.5, 2.0, none),
                o(b, stool, -0.5, 2.0, none), o(c, stool, 0.0, 2.5, none)], [], Scene),
    scene_facts(Scene, Facts),
    findall(O, member(close_object(a, O), Facts), Others).
test(extras) :-
    scene3(Scene),
    scene_extras(Scene, Extras),
    memberchk(object_volume(object_1z, V), Extras), abs(V - 0.36) < 1.0e-9,
    memberchk(observer_range(object_0z, R), Extras), abs(R - sqrt(0.05**2 + 1.8**2)) < 1.0e-9,
    memberchk(location_degree(object_0z, centre, 1.0), Extras),
    memberchk(distance_degree(object_1z, background, 1.0), Extras).
test(from_a_dict) :-
    Dict = _{id: "scene03",
             objects: [ _{id: "object_0z", category: "stool", centre: [0.05, 0.77, 1.8],
                          size: [0.36, 0.46, 0.36], facing: 'None'},
                        _{id: "object_1z", category: "officeChair", centre: [-0.9, 0.5, 3.1],
                          size: [0.6, 1, 0.6], facing: [0.7071, 0, -0.7071]} ]},
    scene_from_dict(Dict, Scene),
    scene3(Scene).
test(json_facts) :-
    scene3(scene(_, Objects, _)),
    scene_json_facts(_{id: "s", objects: []}, [], []),
    Dict = _{id: "scene03",
             objects: [ _{id: "object_0z", category: "stool", centre: [0.05, 0.77, 1.8],
                          size: [0.36, 0.46, 0.36], facing: 'None'},
                        _{id: "object_1z", category: "officeChair", centre: [-0.9, 0.5, 3.1],
                          size: [0.6, 1.0, 0.6], facing: [0.7071, 0.0, -0.7071]} ]},
    scene_json_facts(Dict, [], Facts),
    scene_facts(scene(scene03, Objects, []), Paper),
    append(Paper, _, Facts).

:- end_tests(facts).

:- begin_tests(params).

test(defaults) :-
    scene3(Scene),
    scene_param(Scene, close_distance, 2.0),
    scene_param(Scene, distance_bounds, [2.5]),
    scene_param(Scene, location_angles, [80, 100]).
test(override) :-
    param([close_distance=3.0], close_distance, 3.0),
    param([close_distance=3.0], distance_bounds, [2.5]).
test(distance_threshold_alias) :-
    param([distance_threshold=3.0], distance_bounds, [3.0]).
test(distance_bounds_win_over_the_alias) :-
    param([distance_threshold=3.0, distance_bounds=[1.0]], distance_bounds, [1.0]).
test(unknown_parameter, error(existence_error(qsn3d_parameter, nope))) :-
    param([], nope, _).
test(call_overrides_scene_params) :-
    Dict = _{id: "s", params: _{distance_threshold: 2.0},
             objects: [_{id: "a", category: "stool", centre: [0, 0.77, 2.8],
                         size: [0.36, 0.46, 0.36], facing: 'None'}]},
    scene_json_facts(Dict, [], Facts1),
    memberchk(distance_wrt_observer(a, background), Facts1),
    scene_json_facts(Dict, [distance_threshold=3.0], Facts2),
    memberchk(distance_wrt_observer(a, foreground), Facts2),
    scene_json_facts(Dict, _{distance_threshold: 3.0}, Facts3),
    memberchk(distance_wrt_observer(a, foreground), Facts3).
test(check_good) :-
    check_params([]),
    check_params([distance_threshold=3.0, close_distance=1.5, location_vagueness=0,
                  intrinsic_front_angle=30, intrinsic_back_angle=150]).
test(not_a_list, error(type_error(list, foo))) :-
    check_params(foo).
test(not_an_assignment, error(type_error(parameter_assignment, close_distance))) :-
    check_params([close_distance]).
test(unknown_name, error(existence_error(qsn3d_parameter, colour))) :-
    check_params([colour=red]).
test(negative_distance, error(domain_error(positive_number(close_distance), -1))) :-
    check_params([close_distance= -1]).
test(negative_vagueness, error(domain_error(non_negative_number(location_vagueness), -5))) :-
    check_params([location_vagueness= -5]).
test(labels_without_bounds, error(domain_error(one_bound_fewer_than_labels(location_labels), _))) :-
    check_params([location_labels=[far_left, left, centre, right, far_right]]).
test(decreasing_bounds, error(domain_error(increasing_numbers(location_angles), [100, 80]))) :-
    check_params([location_angles=[100, 80]]).
test(bound_outside_half_circle, error(domain_error(bound_inside(location_labels, 0, 180), 190))) :-
    check_params([location_angles=[80, 190]]).
test(repeated_label, error(domain_error(list_of_distinct_labels(distance_labels), [near, near]))) :-
    check_params([distance_labels=[near, near]]).
test(front_not_below_back, error(domain_error(intrinsic_front_angle_below_back_angle, 140-135))) :-
    check_params([intrinsic_front_angle=140]).
test(json_facts_checks, error(existence_error(qsn3d_parameter, colour))) :-
    scene_json_facts(_{id: "s", objects: []}, [colour=red], _).

:- end_tests(params).
