/*  plunit tests of qsn3d_plausibility (kb/plausibility.pl): the size ranges of the categories, the
    limits of furniture and the choice of a category for a cluster.
    Run from anywhere: swipl -g run_tests -t halt tests/test_plausibility.pl
*/
:- prolog_load_context(directory, Dir),
   atom_concat(Dir, '/../kb/plausibility', Plausibility),
   use_module(Plausibility).
:- use_module(library(plunit)).

% Ranges as the bundled model's training views give them (rounded).
ranges([ [officeChair, height, 0.13, 1.28], [officeChair, width, 0.34, 0.76],
         [officeChair, depth, 0.05, 0.69], [officeChair, top, 0.13, 1.28],
         ["stool", "height", 0.09, 0.82], ["stool", "width", 0.21, 0.51],
         ["stool", "depth", 0.07, 0.50], ["stool", "top", 0.09, 0.82],
         [armChair, height, 0.05, 1.08], [armChair, width, 0.48, 1.27],
         [armChair, depth, 0.04, 1.11], [armChair, top, 0.05, 1.08] ]).

with_ranges :- ranges(Ranges), set_category_size_ranges(Ranges).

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
