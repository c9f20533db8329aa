:- module(test_grammar_rules, []).

/** <module> Tests of the rules of the G(QSn3D) grammar on small made-up scenes

Grouping, the extended style ("between the centre and the right", "in between"), definite
references to repeated categories, the DCG run both ways, the spellings the parser accepts,
and bad input.

Run: swipl -g run_tests -t halt tests/test_grammar_rules.pl
*/

:- use_module(library(plunit)).
:- use_module(library(lists)).
:- use_module(library(apply)).
:- use_module('../kb/grammar').
:- use_module('../kb/parsing').
:- use_module('../kb/agreement').
:- use_module('../kb/words').
:- use_module('../kb/saliency').
:- use_module('../kb/facts_file').

%   scene(+Objects, +Relations, -Facts): the paper's facts of made-up objects
%   o(Id, Category, Location, Distance, Direction) (Direction none: not oriented) and
%   relations r(Oriented, Other, Label) (a close object with its intrinsic location) or
%   c(Object, Other) (close, no intrinsic location), or v(Object, Volume) (a size).  Each
%   category's parent in the category model is stated, as qsn3d_model states it
%   (is_categorized(armChair, chair)); scene/4 states only the parents it is given.
scene(Objects, Relations, Facts) :-
    findall(C-P, ( member(o(_, C, _, _, _), Objects), qsn3d_categories:category_parent(C, P) ),
            Parents0),
    sort(Parents0, Parents),
    scene(Objects, Relations, Parents, Facts).

scene(Objects, Relations, Parents, Facts) :-
    maplist(object_facts(Relations), Objects, Blocks),
    findall(is_categorized(C, P), member(C-P, Parents), Hierarchy),
    findall(object_volume(O, V), member(v(O, V), Relations), Volumes),
    append([Hierarchy|Blocks], Facts0),
    append(Facts0, Volumes, Facts).

object_facts(Relations, o(O, C, L, D, Dir), Facts) :-
    findall(close_object(O, X), ( member(r(O, X, _), Relations) ; member(c(O, X), Relations) ), Close),
    findall(location_wrt_close_object(O, X, Lab), member(r(O, X, Lab), Relations), Intrinsic),
    (   Dir == none -> Oriented = is_oriented(no, O, none) ; Oriented = is_oriented(yes, O, Dir) ),
    append([ [is_categorized(O, C), location_wrt_observer(O, L), distance_wrt_observer(O, D)],
             Close, [Oriented], Intrinsic ], Facts).

say(Facts, Options, Text) :-
    narrative(Facts, Options, Text).

round_trip(Facts, Options) :-
    narrative(Facts, Options, Text),
    parse_narrative(Text, Stated),
    agrees_with_facts(Stated, Facts).

published_4(Facts) :-                         % scene 4 of the paper
    scene([ o(object_0d, officeChair, centre, background, front),
            o(object_1d, stool, centre, foreground, none) ],
          [ r(object_0d, object_1d, right), c(object_1d, object_0d) ],
          Facts).

		 /*******************************
		 *           GROUPING           *
		 *******************************/

:- begin_tests(grouping).

test(same_category_groups_under_its_own_noun) :-
    scene([ o(s1, stool, centre, foreground, none), o(s2, stool, left, foreground, none),
            o(a, armChair, right, background, front) ], [], Facts),
    say(Facts, [start(s1)], Text),
    assertion(Text == "In the foreground there are two stools. There is a stool in the centre. \c
                       There is a stool on the left. In the background, there is an armchair on \c
                       the right (oriented to the front)."),
    assertion(round_trip(Facts, [start(s1)])).

% The third chair is a plain chair: a white-chair has no parent in the category model (nor in
% the published office facts), so it is no member of a group of chairs since issue 10.
test(three_chairs_members_follow_each_other) :-
    scene([ o(a, armChair, left, background, front), o(s, stool, centre, foreground, none),
            o(o, officeChair, centre, background, front), o(w, chair, right, background, left) ],
          [ r(a, s, centre) ], Facts),
    say(Facts, [start(a)], Text),
    assertion(Text == "In the background there are three chairs. There is an armchair (oriented to \c
                       the front). The armchair has a stool in the front. There is an office chair \c
                       (oriented to the front). There is a chair (oriented to the left)."),
    assertion(round_trip(Facts, [start(a)])).

% After "two chairs", the next chairs mentioned are taken to be those two: a chair at another
% distance that the first member could describe waits, and is located by the observer.  (A
% plain chair: a white-chair is no chair in the category model since issue 10.)
test(a_chair_outside_the_group_waits) :-
    scene([ o(a, armChair, centre, foreground, front), o(o, officeChair, right, foreground, front),
            o(w, chair, left, background, front) ],
          [ r(a, w, left), r(a, o, right) ], Facts),
    say(Facts, [start(a)], Text),
    assertion(Text == "In the foreground there are two chairs. There is an armchair (oriented to \c
                       the front). The armchair has an office chair on the right. In the background, \c
                       there is a chair on the left (oriented to the front)."),
    assertion(round_trip(Facts, [start(a)])).

test(no_group_when_one_member_is_left) :-
    scene([ o(w, 'white-chair', centre, foreground, front), o(a, armChair, left, background, front),
            o(o, officeChair, centre, background, front) ],
          [ r(w, a, right) ], Facts),
    say(Facts, [start(w)], Text),
    assertion(Text == "In the foreground, there is a white-chair in the centre (oriented to the \c
                       front). The white-chair has an armchair on the right. In the background, \c
                       there is an office chair in the centre (oriented to the front)."),
    assertion(round_trip(Facts, [start(w)])).

test(different_parents_are_not_grouped) :-
    scene([ o(s, stool, centre, background, none), o(o, officeChair, left, background, front_right) ],
          [], Facts),
    say(Facts, [start(s)], Text),
    assertion(\+ sub_string(Text, _, _, _, "there are")).

test(groups_by_the_category_hierarchy) :-
    scene([ o(a, armChair, left, background, front), o(o, officeChair, centre, background, front) ],
          [], Facts),
    scene_index(Facts, Index),
    object_groups(Index, Groups),
    assertion(Groups == [group(background, chair, [a, o])]).

% Rule 3 (issue 11): a group needs a parent the facts state.  Without is_categorized(armChair,
% chair) and is_categorized(officeChair, chair) an armchair and an office chair are two objects.
test(no_group_without_a_stated_parent) :-
    Objects = [ o(a, armChair, left, background, front), o(o, officeChair, centre, background, front) ],
    forall(member(Parents, [[], [armChair-chair], [officeChair-chair]]),
           ( scene(Objects, [], Parents, Facts),
             scene_index(Facts, Index),
             object_groups(Index, Groups),
             assertion(Groups == []),
             say(Facts, [start(a)], Text),
             assertion(\+ sub_string(Text, _, _, _, "there are")),
             assertion(round_trip(Facts, [start(a)])) )).

% Table 7's form, is_categorized(Object, chair) beside the object's own category, states the
% parent too.
test(a_parent_stated_of_the_objects) :-
    scene([ o(a, armChair, left, background, front), o(o, officeChair, centre, background, front) ],
          [], [], Facts0),
    append(Facts0, [is_categorized(a, chair), is_categorized(o, chair)], Facts),
    scene_index(Facts, Index),
    object_groups(Index, Groups),
    assertion(Groups == [group(background, chair, [a, o])]).

% A parent the category model does not know has no words to be read back with: no group.
test(a_stated_parent_the_model_does_not_know) :-
    scene([ o(w, 'white-chair', left, background, front), o(d, 'wooden-chair', centre, background, front) ],
          [], ['white-chair'-chair, 'wooden-chair'-chair], Facts),
    scene_index(Facts, Index),
    object_groups(Index, Groups),
    assertion(Groups == []).

:- end_tests(grouping).

		 /*******************************
		 *      ALGORITHM 1'S RULES     *
		 *******************************/

:- begin_tests(algorithm_1).

% Rule 5 (Algorithm 1: "if i.isOriented() then for Object j in ObjectList do
% describeObject_wrt_CloseObject(j, i); setDescribed(j)"): the salient office chair lists all
% its close objects, the stool too, although the bigger armchair could describe it.  (Until
% issue 11 the stool was left for the armchair: "... The office chair has an armchair behind.
% The armchair has a stool in the front.")
test(the_salient_oriented_object_lists_all_its_close_objects) :-
    scene([ o(o, officeChair, centre, foreground, front), o(s, stool, left, foreground, none),
            o(a, armChair, left, background, front) ],
          [ r(o, s, right), r(o, a, behind), r(a, s, centre), v(o, 0.3), v(s, 0.05), v(a, 0.6) ],
          Facts),
    say(Facts, [start(o)], Text),
    assertion(Text == "In the foreground, there is an office chair in the centre (oriented to the \c
                       front). The office chair has a stool on the right and an armchair behind."),
    assertion(round_trip(Facts, [start(o)])).

% Rule 6, section 5.1: "If there are two oriented objects, two relations are created. However,
% the spatial relation corresponding to the biggest oriented object is used."  What the salient
% stool does not say: the bin, close to the office chair and to the bigger armchair, is left
% for the armchair when the sizes are known; from facts without sizes, the first oriented
% object to reach it (the office chair, at the stool's distance) describes it.
test(the_biggest_oriented_object_describes_what_the_salient_one_does_not) :-
    Objects = [ o(s, stool, centre, foreground, none), o(o, officeChair, left, foreground, front),
                o(a, armChair, right, background, front), o(b, rubbishBin, centre, background, none) ],
    Relations = [ c(s, o), r(o, b, right), r(a, b, centre) ],
    scene(Objects, [v(s, 0.05), v(o, 0.3), v(a, 0.6), v(b, 0.03)|Relations], Sized),
    say(Sized, [start(s)], WithSizes),
    assertion(WithSizes == "In the foreground, there is a stool in the centre. There is an office \c
                            chair on the left (oriented to the front). In the background, there is \c
                            an armchair on the right (oriented to the front). The armchair has a \c
                            rubbish bin in the front."),
    assertion(round_trip(Sized, [start(s)])),
    scene(Objects, Relations, Facts),
    say(Facts, [start(s)], WithoutSizes),
    assertion(WithoutSizes == "In the foreground, there is a stool in the centre. There is an \c
                               office chair on the left (oriented to the front). The office chair \c
                               has a rubbish bin on the right. In the background, there is an \c
                               armchair on the right (oriented to the front)."),
    assertion(round_trip(Facts, [start(s)])).

% Rule 1: without sizes, saliency by size needs its first object named.
test(size_without_sizes_needs_a_start) :-
    published_4(Facts),
    message_contains(narrative(Facts, [saliency(size)], _), ['no sizes', '--start']),
    say(Facts, [saliency(size), start(object_0d)], _),
    scene([ o(s, stool, centre, foreground, none), o(b, rubbishBin, left, foreground, none) ],
          [ v(s, 0.05), v(b, 0.03) ], Sized),
    say(Sized, [saliency(size)], Text),
    assertion(sub_string(Text, 0, _, _, "In the foreground, there is a stool")).

% Same distance as the salient object first, then the others; a described object is not
% described again.
test(same_distance_first) :-
    scene([ o(b, rubbishBin, centre, foreground, none), o(x, stool, left, background, none),
            o(y, stool, right, foreground, none) ], [], Facts),
    say(Facts, [start(b)], Text),
    assertion(Text == "In the foreground, there is a rubbish bin in the centre. There is a stool on \c
                       the right. In the background, there is a stool on the left.").

% Algorithm 1's ObjectList starts with the close objects of the first object.
test(close_objects_of_the_first_come_first) :-
    scene([ o(b, rubbishBin, centre, foreground, none), o(x, stool, left, background, none),
            o(y, 'white-table', right, background, none) ], [c(b, y)], Facts),
    say(Facts, [start(b)], Text),
    assertion(Text == "In the foreground, there is a rubbish bin in the centre. In the background, \c
                       there is a white-table on the right. There is a stool on the left.").

% A new category needs one line in kb/categories.pl: every category there narrates and parses back.
test(every_category_round_trips, [forall(qsn3d_categories:category(C))]) :-
    scene([ o(x, C, left, background, front), o(y, C, right, background, none) ], [r(x, y, left)],
          Facts),
    assertion(round_trip(Facts, [start(x)])),
    assertion(round_trip(Facts, [saliency(proximity)])).

:- end_tests(algorithm_1).

		 /*******************************
		 *        EXTENDED STYLE        *
		 *******************************/

graded(Facts0, Degrees, Facts) :-
    append(Facts0, Degrees, Facts).

:- begin_tests(extended_style).

% Section 7: scene 4's office chair was "mostly on the right" although its crisp label is centre.
test(between_two_labels) :-
    published_4(F0),
    graded(F0, [location_degree(object_0d, centre, 0.6), location_degree(object_0d, right, 0.4)], Facts),
    say(Facts, [start(object_0d), style(extended)], Extended),
    assertion(Extended == "In the background, there is an office chair between the centre and the \c
                           right (oriented to the front). The office chair has a stool on the right."),
    say(Facts, [start(object_0d), style(paper)], Paper),
    assertion(Paper == "In the background, there is an office chair in the centre (oriented to the \c
                        front). The office chair has a stool on the right."),
    say(Facts, [start(object_0d), style(extended), between(false)], Off),
    assertion(Off == Paper),
    say(Facts, [start(object_0d), style(paper), between(true)], On),
    assertion(On == Extended),
    assertion(round_trip(Facts, [start(object_0d), style(extended)])).

test(between_parses_to_its_own_fact) :-
    parse_narrative("In the background, there is an office chair between the centre and the right \c
                     (oriented to the front).", Facts),
    assertion(memberchk(location_between_wrt_observer(object_0, centre, right), Facts)),
    assertion(\+ memberchk(location_wrt_observer(object_0, _), Facts)).

test(between_needs_the_second_label_strong_enough) :-
    published_4(F0),
    graded(F0, [location_degree(object_0d, centre, 0.8), location_degree(object_0d, right, 0.2)], Facts),
    say(Facts, [start(object_0d), style(extended)], Text),
    assertion(sub_string(Text, _, _, _, "in the centre")),
    say(Facts, [start(object_0d), style(extended), between_degree(0.1)], Lower),
    assertion(sub_string(Lower, _, _, _, "between the centre and the right")).

test(between_the_left_and_the_centre) :-
    scene([o(s, stool, left, foreground, none)], [], F0),
    graded(F0, [location_degree(s, left, 0.55), location_degree(s, centre, 0.45)], Facts),
    say(Facts, [start(s), style(extended)], Text),
    assertion(Text == "In the foreground, there is a stool between the left and the centre.").

% Section 7: scenes 11 and 12 were confused; "in between" tells them apart.  With the paper's
% facts alone it holds as seen by the observer (centre, between left and right).
test(in_between_in_scenes_of_three, [forall(member(N-Sentence,
        [ 11-"The wooden-chair is in between the white-table and the white-chair.",
          12-"The white-table is in between the wooden-chair and the white-chair." ]))]) :-
    office(N, Facts, Start),
    say(Facts, [start(Start), style(extended)], Extended),
    say(Facts, [start(Start), style(paper)], Paper),
    atomic_list_concat([Paper, ' ', Sentence], Expected0),
    atom_string(Expected0, Expected),
    assertion(Extended == Expected),
    say(Facts, [start(Start), style(extended), in_between(false)], Off),
    assertion(Off == Paper),
    assertion(round_trip(Facts, [start(Start), style(extended)])).

test(in_between_from_the_model_facts) :-
    scene([ o(a, armChair, left, background, front), o(s, stool, centre, background, none),
            o(b, rubbishBin, right, foreground, none) ], [], F0),
    append(F0, [ object_volume(a, 0.5), object_volume(s, 0.06), object_volume(b, 0.03),
                 observer_range(a, 3.0), observer_range(s, 2.9), observer_range(b, 2.0),
                 in_between(b, a, s) ], Facts),
    say(Facts, [style(extended)], Text),
    assertion(sub_string(Text, _, _, _, "The rubbish bin is in between the armchair and the stool.")),
    % With quantities, only the model's in_between/3 facts count, not the labels.
    exclude(==(in_between(b, a, s)), Facts, Without),
    say(Without, [style(extended)], Plain),
    assertion(\+ sub_string(Plain, _, _, _, "in between")),
    assertion(round_trip(Facts, [style(extended)])).

test(no_in_between_beyond_three_objects) :-
    scene([ o(a, armChair, left, background, front), o(s, stool, centre, background, none),
            o(b, rubbishBin, right, foreground, none), o(t, stool, right, background, none) ], [], Facts),
    say(Facts, [start(a), style(extended)], Text),
    assertion(\+ sub_string(Text, _, _, _, "in between")).

:- end_tests(extended_style).

office(N, Facts, Start) :-
    (   N =:= 11
    ->  scene([ o(object_0h, 'white-table', left, foreground, none),
                o(object_1h, 'wooden-chair', centre, foreground, back),
                o(object_2h, 'white-chair', right, foreground, front_left) ],
              [ r(object_1h, object_0h, left), r(object_1h, object_2h, right),
                r(object_2h, object_0h, right), r(object_2h, object_1h, right),
                c(object_0h, object_1h), c(object_0h, object_2h) ], Facts),
        Start = object_2h
    ;   scene([ o(object_0i, 'white-chair', right, background, front),
                o(object_1i, 'wooden-chair', left, foreground, back),
                o(object_2i, 'white-table', centre, background, none) ],
              [ r(object_0i, object_1i, right), r(object_0i, object_2i, right),
                r(object_1i, object_0i, right), r(object_1i, object_2i, right),
                c(object_2i, object_0i), c(object_2i, object_1i) ], Facts),
        Start = object_0i
    ).

		 /*******************************
		 *     DEFINITE REFERENCES      *
		 *******************************/

:- begin_tests(definite_references).

test(second_of_a_category) :-
    scene([ o(a1, armChair, left, foreground, front), o(s, stool, centre, foreground, none),
            o(a2, armChair, right, background, front), o(b, rubbishBin, centre, background, none) ],
          [ r(a1, s, right), r(a2, b, left) ], Facts),
    say(Facts, [start(a1)], Text),
    assertion(Text == "In the foreground, there is an armchair on the left (oriented to the front). \c
                       The armchair has a stool on the right. In the background, there is an \c
                       armchair on the right (oriented to the front). The second armchair has a \c
                       rubbish bin on the left."),
    assertion(round_trip(Facts, [start(a1)])).

test(first_of_a_category) :-
    scene([ o(a1, armChair, centre, foreground, front), o(a2, armChair, left, background, front),
            o(s, stool, right, background, none) ], [], Facts),
    say(Facts, [start(a1), style(extended)], Text),
    assertion(sub_string(Text, _, _, _,
                         "The first armchair is in between the second armchair and the stool.")),
    assertion(round_trip(Facts, [start(a1), style(extended)])).

test(ambiguous_reference_is_an_error,
     [error(narrative_syntax(Message))]) :-
    parse_narrative("In the foreground, there is a stool in the centre. There is a stool on the \c
                     left. The stool has a rubbish bin behind.", _),
    assertion(sub_atom(Message, _, _, _, ambiguous)).

:- end_tests(definite_references).

		 /*******************************
		 *      THE DCG BOTH WAYS       *
		 *******************************/

:- begin_tests(dcg_both_ways).

test(parse_a_sentence, all(S == [there_is(in(foreground), stool, at(centre), none)])) :-
    phrase(sentence(S), [in, the, foreground, ',', there, is, a, stool, in, the, centre, '.']).

test(generate_a_sentence) :-
    once(phrase(sentence(has(ref(armChair, none), [item(officeChair, left), item(rubbishBin, centre),
                                                     item(stool, behind)])), Tokens)),
    assertion(Tokens == [the, armchair, has, an, office, chair, on, the, left, ',', a, rubbish, bin,
                         in, the, front, and, a, stool, behind, '.']).

test(tokens_and_text_round_trip) :-
    T = "In the background, there is an office chair on the left (oriented to the front right). \c
         The office chair has a stool in the front.",
    text_tokens(T, Tokens),
    findall(W, member(token(W, _), Tokens), Words),
    words_text(Words, T2),
    assertion(T2 == T).

test(other_spellings_parse_to_the_same_sentences,
     [forall(member(Variant-Canonical,
        [ "In the background there is an office chair on the left (oriented to the front-right)."
          - "In the background, there is an office chair on the left (oriented to the front right).",
          "In the background, there are two chairs. There is an armchair (oriented to the front)."
          - "In the background there are two chairs. There is an armchair (oriented to the front).",
          "IN THE FOREGROUND ,THERE IS A STOOL IN THE CENTER ."
          - "In the foreground, there is a stool in the centre.",
          "In the background, there is an armchair on the left (oriented to the front). The \c
           armchair has an office chair on its left, a rubbish bin at its back, and a stool on its front."
          - "In the background, there is an armchair on the left (oriented to the front). The \c
           armchair has an office chair on the left, a rubbish bin behind and a stool in the front.",
          "In the background, there is a wooden chair in the centre (oriented to the back)."
          - "In the background, there is a wooden-chair in the centre (oriented to the back)."
        ]))]) :-
    parse_narrative(Variant, F1),
    parse_narrative(Canonical, F2),
    assertion(F1 == F2).

test(counts_in_words_and_digits) :-
    parse_narrative("In the background there are 13 chairs.", F13),
    aggregate_all(count, member(is_categorized(_, chair), F13), 13),
    once(phrase(sentence(there_are(in(background), 13, chair)), T13)),
    assertion(T13 == [in, the, background, there, are, '13', chairs, '.']),
    once(phrase(sentence(there_are(in(background), 3, stool)), T3)),
    assertion(T3 == [in, the, background, there, are, three, stools, '.']).

test(ordinals_beyond_twenty) :-
    numlist(1, 22, Ns),
    findall(o(S, stool, left, foreground, none), ( member(N, Ns), atom_concat(s, N, S) ), Stools),
    scene([o(a, armChair, centre, foreground, front)|Stools],
          [r(a, s22, left)], Facts0),
    append(Facts0, [in_between(s22, a, s1)], Facts),
    once(phrase(sentence(has(ref(stool, 21), [item(stool, left)])), Tokens)),
    assertion(Tokens == [the, '21st', stool, has, a, stool, on, the, left, '.']),
    assertion(phrase(sentence(has(ref(stool, 21), [item(stool, left)])), Tokens)),
    assertion(round_trip(Facts, [start(a)])).

test(empty_scene_empty_narrative) :-
    narrative([], [], Text),
    assertion(Text == "").

:- end_tests(dcg_both_ways).

		 /*******************************
		 *           BAD INPUT          *
		 *******************************/

message_contains(Goal, Parts) :-
    catch(( Goal, Message = '' ), error(Formal, _), message(Formal, Message)),
    forall(member(P, Parts), assertion(sub_atom(Message, _, _, _, P))).

message(facts_syntax(Where, What), Message) :- !,
    format(atom(Message), '~w: ~w', [Where, What]).
message(Formal, Message) :-
    arg(1, Formal, Message).

:- begin_tests(bad_input).

test(text_outside_the_language_says_where) :-
    message_contains(parse_narrative("In the foreground, there is a stool in the centre. In the \c
                                      background, there is a blue sofa.", _),
                     ['sentence 2', 'character 81', '"blue"', 'expected one of', '"chair"']).

test(wrong_article) :-
    message_contains(parse_narrative("In the background, there is a armchair.", _),
                     ['sentence 1', '"armchair"', 'expected one of']).

test(unfinished_sentence) :-
    message_contains(parse_narrative("In the foreground, there is a stool in the centre", _),
                     ['ends in the middle of sentence 1', '"."']).

test(not_a_sentence) :-
    message_contains(parse_narrative("Hello world.", _),
                     ['sentence 1', 'character 0', '"hello"', '"in"', '"there"']).

test(empty_text) :-
    message_contains(parse_narrative("   ", _), [empty]).

test(reference_to_nothing) :-
    message_contains(parse_narrative("In the foreground, there is a stool in the centre. The \c
                                      armchair has a stool behind.", _),
                     ['sentence 2', '"the armchair" names no armchair']).

test(category_without_words) :-
    scene([o(x, hammock, left, background, front)], [], Facts),
    message_contains(narrative(Facts, [], _), [hammock, 'lexicon']).

test(object_without_distance) :-
    message_contains(narrative([is_categorized(x, stool), location_wrt_observer(x, left)], [], _),
                     ['object x', 'distance_wrt_observer']).

test(object_without_category) :-
    message_contains(narrative([location_wrt_observer(x, left), distance_wrt_observer(x, background)], [], _),
                     ['object x', 'is_categorized']).

test(label_without_words) :-
    message_contains(narrative([is_categorized(x, stool), location_wrt_observer(x, far_left),
                                distance_wrt_observer(x, background)], [], _),
                     [far_left]).

test(unknown_start) :-
    published_4(Facts),
    message_contains(narrative(Facts, [start(object_9)], _),
                     ['no object object_9', 'object_0d, object_1d']).

test(facts_file_errors) :-
    message_contains(read_facts_text("is_categorized(o, stool).\nlocation_wrt_observer(o left).", _),
                     ['line 2', 'syntax error']),
    message_contains(read_facts_text("is_categorized(o, stool).\nfoo(o).", _),
                     ['line 2', 'foo/1 is not a QSn3D fact']),
    message_contains(read_facts_text("is_categorized(O, stool).", _),
                     ['line 1', variables]).

test(fact_file_directives_and_comments_skipped) :-
    read_facts_text("% facts\n:- discontiguous is_categorized/2.\nis_categorized(o, white-table).", Facts),
    assertion(Facts == [is_categorized(o, 'white-table')]).

:- end_tests(bad_input).
