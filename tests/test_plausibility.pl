/*  plunit tests of qsn3d_plausibility (kb/plausibility.pl): the size ranges of the categories, the
    limits of furniture, the rule of seats, and the choice of a category for a cluster by one stage
    and by a model with a fallback stage.
    Run from anywhere: swipl -g run_tests -t halt tests/test_plausibility.pl
*/
:- prolog_load_context(directory, Dir),
   atom_concat(Dir, '/../kb/plausibility', Plausibility),
   use_module(Plausibility),
   atom_concat(Dir, '/../kb/categories', Categories),
   use_module(Categories, [seat_category/1]).
:- use_module(library(plunit)).

% Ranges as the bundled model's training views give them (rounded).
ranges([ [officeChair, height, 0.13, 1.28], [officeChair, width, 0.34, 0.76],
         [officeChair, depth, 0.05, 0.69], [officeChair, top, 0.13, 1.28],
         ["stool", "height", 0.09, 0.82], ["stool", "width", 0.21, 0.51],
         ["stool", "depth", 0.07, 0.50], ["stool", "top", 0.09, 0.82],
         [armChair, height, 0.05, 1.08], [armChair, width, 0.48, 1.27],
         [armChair, depth, 0.04, 1.11], [armChair, top, 0.05, 1.08] ]).

% A fallback stage's ranges, as a model of the furniture of ordinary rooms gives them (rounded): wider
% armchairs and stools, and categories the first stage does not have.
fallback_ranges([ [armChair, height, 0.05, 1.40], [armChair, width, 0.40, 1.60],
                  [armChair, depth, 0.04, 1.20], [armChair, top, 0.05, 1.40],
                  [stool, height, 0.09, 1.05], [stool, width, 0.20, 0.55],
                  [stool, depth, 0.07, 0.55], [stool, top, 0.09, 1.05],
                  [cabinet, height, 0.30, 1.60], [cabinet, width, 0.35, 2.20],
                  [cabinet, depth, 0.20, 0.70], [cabinet, top, 0.30, 1.60],
                  ["sofa", "height", 0.05, 1.05], ["sofa", "width", 0.15, 2.70],
                  ["sofa", "depth", 0.0, 1.80], ["sofa", "top", 0.05, 1.05] ]).

with_ranges :- ranges(Ranges), set_size_ranges(Ranges, []).

with_both_stages :- ranges(Ranges), fallback_ranges(Fallback), set_size_ranges(Ranges, Fallback).

:- begin_tests(plausibility, [setup(with_ranges)]).

test(ranges_are_facts_of_the_categories) :-
    assertion(category_size_range(stool, top, 0.09, 0.82)),
    findall(M, category_size_range(officeChair, M, _, _), Measures),
    assertion(Measures == [height, width, depth, top]).

test(setting_ranges_replaces_those_of_the_model_before, [cleanup(with_ranges)]) :-
    set_category_size_ranges([[stool, top, 0.2, 0.6]]),
    assertion(\+ category_size_range(officeChair, _, _, _)),
    findall(M-L-H, category_size_range(stool, M, L, H), Facts),
    assertion(Facts == [top-0.2-0.6]).

test(bad_ranges_are_refused, [error(domain_error(size_measure, weight))]) :-
    set_category_size_ranges([[stool, weight, 1, 2]]).

test(bad_ranges_leave_the_facts_as_they_were, [cleanup(with_ranges)]) :-
    catch(set_category_size_ranges([[stool, top, 0.2, 0.6], [stool, top, 0.9, 0.1]]), _, true),
    assertion(category_size_range(officeChair, top, _, _)).

test(an_office_chair_of_its_size_is_plausible) :-
    assertion(plausible(officeChair, size(1.0, 0.6, 0.55, 1.02))).

test(a_category_without_ranges_contradicts_no_size) :-
    assertion(plausible(sofa, size(0.9, 2.2, 0.9, 0.9))).

test(the_background_class_is_never_plausible_furniture) :-
    assertion(\+ plausible(clutter, size(0.5, 0.5, 0.5, 0.5))).

test(too_tall_an_office_chair_and_why) :-
    assertion(\+ plausible(officeChair, size(0.57, 0.54, 0.2, 3.76))),
    implausibility(officeChair, size(0.57, 0.54, 0.2, 3.76), Reason),
    !,
    assertion(Reason == "implausible size for officeChair: 3.76 m tall").

test(one_reason_for_each_measure_out_of_range, all(R == ["implausible size for stool: 0.91 m tall",
        "implausible size for stool: 0.62 m wide"])) :-
    implausibility(stool, size(0.51, 0.62, 0.26, 0.91), R).

test(too_small_is_implausible_too) :-
    once(implausibility(armChair, size(0.02, 0.87, 0.17, 0.06), Reason)),
    assertion(sub_string(Reason, 0, _, _, "implausible size for armChair: 0.02 m from its lowest")).

test(limits_of_furniture, all(R == ["too tall for furniture: 2.30 m tall",
        "too wide for furniture: 3.60 m wide"])) :-
    not_furniture(size(2.0, 3.6, 1.0, 2.3), R).

test(a_strip_of_floor_is_no_furniture) :-
    once(not_furniture(size(0.03, 1.1, 0.2, 0.06), Reason)),
    assertion(Reason == "too low for furniture: 0.06 m tall").

test(a_thin_slab_is_a_wall_piece) :-
    not_furniture(size(1.63, 0.31, 0.06, 2.2), Reason),
    assertion(sub_string(Reason, 0, _, _, "wall piece")).

test(a_thin_slab_of_half_a_metre_is_a_wall_piece) :-
    assertion(not_furniture(size(0.3, 0.4, 0.04, 0.6), _)),
    assertion(\+ not_furniture(size(0.3, 0.4, 0.04, 0.45), _)).

test(a_thin_chair_back_is_no_slab) :-
    assertion(\+ not_furniture(size(0.9, 0.5, 0.06, 0.95), _)),
    assertion(\+ not_furniture(size(1.2, 1.1, 0.09, 1.2), _)).

test(choice_the_predicted_category_when_it_fits) :-
    cluster_choice([officeChair-0.8, armChair-0.19], size(0.93, 0.72, 0.56, 0.95), 0.5, Choice),
    assertion(Choice == object(officeChair, 0.8)).

test(choice_the_most_probable_candidate_that_fits) :-
    % An office chair seen from behind, taken for a stool: too tall a top for a stool.
    cluster_choice([stool-0.51, officeChair-0.27, clutter-0.16], size(0.51, 0.56, 0.26, 0.91), 0.5, Choice),
    assertion(Choice == object(officeChair, 0.27)).

test(choice_weighs_the_candidates_the_size_allows) :-
    % The size rules the stool out (its top); what is left is weighed against the background class: the
    % office chair is chosen when it has at least the threshold's share of what the size allows.
    Size = size(0.51, 0.56, 0.26, 0.91),
    cluster_choice([stool-0.9, officeChair-0.07, clutter-0.01], Size, 0.5, Alone),
    assertion(Alone == object(officeChair, 0.07)),
    cluster_choice([stool-0.9, officeChair-0.05, clutter-0.05], Size, 0.5, Even),
    assertion(Even == object(officeChair, 0.05)),
    cluster_choice([stool-0.9, officeChair-0.04, clutter-0.06], Size, 0.5, Less),
    assertion(Less == rejected("unsure")).

test(choice_none_allowed_but_the_background_class) :-
    % Nothing but clutter fits (nyu_diningroom_f3's wing-back armchair, 1.26 m tall and 0.80 m wide): not an
    % object, and the reason is the most probable category's size.
    cluster_choice([armChair-0.89, officeChair-0.1, clutter-0.01], size(1.24, 0.80, 0.72, 1.26), 0.5, Choice),
    assertion(Choice == rejected("implausible size for armChair: 1.26 m tall")).

test(choice_none_fits_not_an_object_and_why) :-
    % The sideboard of nyu_diningroom_f5, taken for an armchair.
    cluster_choice([armChair-0.82, clutter-0.17], size(1.46, 1.69, 0.45, 1.46), 0.5, Choice),
    assertion(Choice == rejected("implausible size for armChair: 1.46 m tall")).

test(choice_clutter_and_unsure) :-
    cluster_choice([clutter-0.9, stool-0.1], size(0.5, 0.4, 0.3, 0.5), 0.5, Clutter),
    assertion(Clutter == rejected("clutter")),
    cluster_choice([stool-0.45, officeChair-0.35, clutter-0.2], size(0.5, 0.4, 0.3, 0.5), 0.5, Unsure),
    assertion(Unsure == rejected("unsure")),
    % Below the threshold, but the size rules out the one competitor: sure enough of what is left.
    cluster_choice([stool-0.45, armChair-0.4, clutter-0.15], size(0.5, 0.4, 0.3, 0.5), 0.5, Allowed),
    assertion(Allowed == object(stool, 0.45)),
    cluster_choice([], size(0.5, 0.4, 0.3, 0.5), 0.5, Nothing),
    assertion(Nothing == rejected("unsure")).

test(choice_no_furniture_first) :-
    cluster_choice([clutter-0.97], size(3.55, 4.45, 2.07, 3.58), 0.5, Choice),
    assertion(Choice == rejected("too tall for furniture: 3.58 m tall")).

test(choices_of_a_frame_as_python_hands_them_over) :-
    cluster_choices([ _{candidates: [["officeChair", 0.8], ["armChair", 0.19]],
                        size: _{height: 0.93, width: 0.72, depth: 0.56, top: 0.95}},
                      _{candidates: [["armChair", 0.82]], size: _{height: 1.46, width: 1.69, depth: 0.45, top: 1.46}}
                    ], 0.5, Choices),
    assertion(Choices = [_{category: officeChair, confidence: 0.8},
                         _{reason: "implausible size for armChair: 1.46 m tall"}]).

:- end_tests(plausibility).

% --- the rule of seats (seat_category/1 of qsn3d_categories, seat limits of qsn3d_params) ---------------

:- begin_tests(seats, [setup(with_ranges)]).

test(which_categories_are_seats) :-
    forall(member(Seat, [armChair, officeChair, diningChair, 'white-chair', 'wooden-chair', stool, chair]),
           assertion(seat_category(Seat))),
    forall(member(Other, [sofa, bed, cabinet, desk, rubbishBin, 'white-table', diningTable, table]),
           assertion(\+ seat_category(Other))).

test(no_seat_is_taller_than_one_and_a_half_metres) :-
    % A dining chair has no ranges in this model, so nothing but the rule of seats speaks against it.
    assertion(plausible(diningChair, size(1.45, 0.5, 0.5, 1.48))),
    findall(R, implausibility(diningChair, size(1.6, 0.5, 0.5, 1.63), R), Reasons),
    assertion(Reasons == ["implausible size for diningChair: 1.63 m tall (no seat is taller than 1.50 m)"]).

test(no_seat_is_longer_than_one_point_three_metres) :-
    % The box a cluster is reported with (its fifth measure) is what a person reads: 1.36 m long, though
    % its robust width, 1.27 m, is in the armchair's range (nyu_diningroom_f1, behind the table).
    Size = size(0.37, 1.27, 0.29, 0.68, 1.36),
    assertion(\+ plausible(armChair, Size)),
    findall(R, implausibility(armChair, Size, R), Reasons),
    assertion(Reasons == ["implausible size for armChair: 1.36 m long (no seat is longer than 1.30 m)"]),
    assertion(plausible(armChair, size(0.37, 1.27, 0.29, 0.68))),      % size/4: the length is the width
    assertion(\+ plausible(diningChair, size(0.9, 1.35, 0.5, 0.9))).

test(other_furniture_may_be_long_and_tall) :-
    assertion(plausible(sofa, size(0.9, 2.2, 0.9, 0.9, 2.3))),
    assertion(plausible(cabinet, size(1.8, 1.2, 0.5, 1.9))).

test(the_rule_of_seats_bounds_the_fallback_stage_too, [setup(with_both_stages), cleanup(with_ranges)]) :-
    % The fallback stage's armchairs may be 1.60 m wide, no seat longer than 1.30 m.
    assertion(stage_plausible(fallback, armChair, size(1.0, 1.25, 0.8, 1.0, 1.28))),
    assertion(\+ stage_plausible(fallback, armChair, size(1.0, 1.25, 0.8, 1.0, 1.36))),
    once(stage_implausibility(fallback, stool, size(1.5, 0.5, 0.4, 1.6), Reason)),
    assertion(sub_string(Reason, 0, _, _, "implausible size for stool: 1.60 m tall")).

:- end_tests(seats).

% --- two stages: the fallback stage for what the first one's sizes set aside ---------------------------

:- begin_tests(stages, [setup(with_both_stages), cleanup(with_ranges)]).

test(each_stage_has_its_ranges) :-
    assertion(fallback_size_range(cabinet, top, 0.30, 1.60)),
    assertion(\+ category_size_range(cabinet, _, _, _)),
    assertion(stage_size_range(fallback, sofa, width, 0.15, 2.70)),
    assertion(stage_size_range(first, stool, top, 0.09, 0.82)),
    assertion(stage_size_range(fallback, stool, top, 0.09, 1.05)).

test(setting_the_first_stage_alone_keeps_the_fallback_ranges, [cleanup(with_both_stages)]) :-
    set_category_size_ranges([[stool, top, 0.2, 0.6]]),
    assertion(fallback_size_range(cabinet, top, _, _)),
    set_size_ranges([[stool, top, 0.2, 0.6]], []),
    assertion(\+ fallback_size_range(_, _, _, _)).

test(bad_fallback_ranges_leave_both_as_they_were, [cleanup(with_both_stages)]) :-
    catch(set_size_ranges([[stool, top, 0.2, 0.6]], [[sofa, top, 2.0, 1.0]]), _, true),
    assertion(category_size_range(officeChair, top, _, _)),
    assertion(fallback_size_range(cabinet, top, _, _)).

test(what_no_first_stage_category_fits_is_the_fallback_stages_object) :-
    % nyu_diningroom_f5's sideboard, taken for an armchair by the first stage.
    Size = size(1.46, 1.69, 0.45, 1.46),
    cascade_choice([armChair-0.82, clutter-0.17], 0.5, [cabinet-0.7, sofa-0.2, clutter-0.1], 0.5, Size, Choice),
    assertion(Choice == fallback(cabinet, 0.7, "implausible size for armChair: 1.46 m tall")).

test(the_fallback_stage_weighs_its_candidates_by_its_own_ranges) :-
    % A bar stool 0.95 m tall: too tall for the first stage's stools, not for the fallback's; the
    % fallback's armchair, more probable, breaks the rule of seats (1.36 m long).
    Size = size(0.93, 0.45, 0.40, 0.95, 1.36),
    cascade_choice([stool-0.9, clutter-0.1], 0.5, [armChair-0.5, stool-0.45, clutter-0.05], 0.5, Size, Long),
    assertion(Long == rejected("implausible size for stool: 0.95 m tall")),
    cascade_choice([stool-0.9, clutter-0.1], 0.5, [armChair-0.5, stool-0.45, clutter-0.05], 0.5,
                   size(0.93, 0.45, 0.40, 0.95, 0.47), Short),
    assertion(Short == fallback(armChair, 0.5, "implausible size for stool: 0.95 m tall")),
    % ... and the fallback's cabinet is too thin for its cabinets: its stool it is.
    cascade_choice([stool-0.9, clutter-0.1], 0.5, [cabinet-0.5, stool-0.45, clutter-0.05], 0.5,
                   size(0.93, 0.45, 0.15, 0.95, 0.47), Stool),
    assertion(Stool == fallback(stool, 0.45, "implausible size for stool: 0.95 m tall")).

test(when_the_fallback_stage_has_no_object_the_first_reason_stands) :-
    Size = size(1.46, 1.69, 0.45, 1.46),
    Reason = "implausible size for armChair: 1.46 m tall",
    cascade_choice([armChair-0.82, clutter-0.17], 0.5, [clutter-0.6, cabinet-0.4], 0.5, Size, Clutter),
    assertion(Clutter == rejected(Reason)),
    % Unsure: a cabinet and a sofa both fit a low, wide cluster, neither with half of the probability.
    cascade_choice([armChair-0.82, clutter-0.17], 0.5, [cabinet-0.4, sofa-0.35, clutter-0.25], 0.5,
                   size(0.9, 1.69, 0.45, 0.9), Unsure),
    assertion(Unsure == rejected("implausible size for armChair: 1.69 m wide")),
    % The fallback's own sizes fit nothing: a stool 1.2 m tall.
    cascade_choice([armChair-0.82, clutter-0.17], 0.5, [stool-0.9, clutter-0.1], 0.5,
                   size(1.1, 0.5, 0.4, 1.2), Tall),
    assertion(Tall == rejected("implausible size for armChair: 1.20 m tall")),
    cascade_choice([armChair-0.82, clutter-0.17], 0.5, [], 0.5, Size, None),
    assertion(None == rejected(Reason)).

test(what_the_first_stage_decides_otherwise_stands) :-
    Fallback = [sofa-0.9, clutter-0.1],
    % an object of the first stage
    cascade_choice([officeChair-0.8, armChair-0.19], 0.5, Fallback, 0.5, size(0.93, 0.72, 0.56, 0.95), Object),
    assertion(Object == object(officeChair, 0.8)),
    % unsure is not asked again
    cascade_choice([stool-0.45, officeChair-0.35, clutter-0.2], 0.5, Fallback, 0.5, size(0.5, 0.4, 0.3, 0.5),
                   Unsure),
    assertion(Unsure == rejected("unsure")),
    % nor what is no furniture at all
    cascade_choice([armChair-0.9], 0.5, Fallback, 0.5, size(1.63, 0.31, 0.06, 2.2), Slab),
    assertion(Slab = rejected(_)), Slab = rejected(Why),
    assertion(sub_string(Why, 0, _, _, "wall piece")).

test(background_to_the_first_stage_is_the_fallbacks_object_of_a_category_it_does_not_know) :-
    % esanet's corner sofa: background to a first stage that never saw a sofa.
    First = [clutter-0.97, 'white-table'-0.02, armChair-0.01],
    cascade_choice(First, 0.5, [sofa-0.9, clutter-0.1], 0.5, size(0.7, 1.97, 1.29, 0.72), Sofa),
    assertion(Sofa == fallback(sofa, 0.9, "clutter")),
    % A category the first stage knows (armChair is among its candidates) stays background.
    cascade_choice(First, 0.5, [armChair-0.8, clutter-0.2], 0.5, size(0.7, 0.9, 0.6, 0.72), Known),
    assertion(Known == rejected("clutter")),
    % The fallback's own background, its unsure, and its size ranges are its own rules as for rule 4.
    cascade_choice(First, 0.5, [clutter-0.6, sofa-0.4], 0.5, size(0.7, 1.97, 1.29, 0.72), Clutter),
    assertion(Clutter == rejected("clutter")),
    cascade_choice(First, 0.5, [sofa-0.45, bed-0.3, desk-0.25], 0.5, size(0.7, 1.97, 1.29, 0.72), Unsure),
    assertion(Unsure == rejected("clutter")),
    % ... and no fallback stage: background.
    cascade_choice(First, 0.5, [], 0.5, size(0.7, 1.97, 1.29, 0.72), None),
    assertion(None == rejected("clutter")).

test(background_asks_the_fallback_within_its_size_ranges) :-
    % with_both_stages: the fallback's sofas are at most 2.70 m wide.
    cascade_choice([clutter-0.9, stool-0.1], 0.5, [sofa-0.9, clutter-0.1], 0.5, size(0.7, 1.9, 0.9, 0.72), Sofa),
    assertion(Sofa == fallback(sofa, 0.9, "clutter")),
    cascade_choice([clutter-0.9, stool-0.1], 0.5, [sofa-0.9, clutter-0.1], 0.5, size(0.7, 2.9, 0.9, 0.72), Wide),
    assertion(Wide == rejected("clutter")).

test(the_fallback_stage_has_its_own_threshold) :-
    Size = size(0.9, 1.69, 0.45, 0.9),     % both a cabinet and a sofa by the fallback's ranges
    cascade_choice([armChair-0.82, clutter-0.17], 0.5, [cabinet-0.55, sofa-0.45], 0.6, Size, Choice),
    assertion(Choice == rejected("implausible size for armChair: 1.69 m wide")),
    cascade_choice([armChair-0.82, clutter-0.17], 0.9, [cabinet-0.55, sofa-0.45], 0.5, Size, Sure),
    assertion(Sure == fallback(cabinet, 0.55, "implausible size for armChair: 1.69 m wide")).

test(choices_of_a_frame_with_a_fallback_stage_as_python_hands_them_over) :-
    cluster_choices([ _{candidates: [["armChair", 0.82], ["clutter", 0.17]],
                        fallback_candidates: [["cabinet", 0.7], ["sofa", 0.2], ["clutter", 0.1]],
                        size: _{height: 1.46, width: 1.69, depth: 0.45, top: 1.46, length: 1.7}},
                      _{candidates: [["armChair", 0.83], ["clutter", 0.17]],
                        fallback_candidates: [["armChair", 0.59], ["clutter", 0.29]],
                        size: _{height: 0.37, width: 1.27, depth: 0.29, top: 0.68, length: 1.36}},
                      _{candidates: [["officeChair", 0.8], ["armChair", 0.19]],
                        size: _{height: 0.93, width: 0.72, depth: 0.56, top: 0.95}}
                    ], 0.5, 0.5, Choices),
    assertion(Choices = [_{category: cabinet, confidence: 0.7, stage: fallback,
                           set_aside: "implausible size for armChair: 1.46 m tall"},
                         _{reason: "implausible size for armChair: 1.36 m long (no seat is longer than 1.30 m)"},
                         _{category: officeChair, confidence: 0.8}]).

:- end_tests(stages).
