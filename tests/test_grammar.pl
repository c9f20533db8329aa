:- module(test_grammar, []).

/** <module> Tests of the G(QSn3D) grammar on the paper's published scenes

Scenes 1-6 (home, Tables 2, 6 and 7): from the published facts and the published starting
object, each generated narrative equals the published one wherever the published narrative
agrees with the published facts; the three that do not are recorded below with the
difference and why.  Every published narrative, and the two control-question narratives of
section 7, parse; parsed back, a narrative states only facts of its scene.  Scenes 7-12
(office, facts only): the narratives the rules give, which parse back to their facts.

Run: swipl -g run_tests -t halt tests/test_grammar.pl
*/

:- use_module(library(plunit)).
:- use_module(library(lists)).
:- use_module(library(apply)).
:- use_module(library(http/json)).
:- use_module('../kb/grammar').
:- use_module('../kb/parsing').
:- use_module('../kb/agreement').
:- use_module('../kb/words').
:- use_module('../kb/saliency').
:- use_module('../kb/facts_file').
:- use_module('../kb/categories').

		 /*******************************
		 *           FIXTURES           *
		 *******************************/

fixture(Name, Path) :-
    module_property(test_grammar, file(File)),
    file_directory_name(File, Dir),
    atomic_list_concat([Dir, '/fixtures/published/', Name], Path).

published_scene(N, Scene) :-
    (   N =< 6 -> Name = 'published-home-scenes.json' ; Name = 'published-office-facts.json' ),
    fixture(Name, Path),
    setup_call_cleanup(open(Path, read, In), json_read_dict(In, Data), close(In)),
    member(Scene, Data.scenes),
    Scene.scene =:= N,
    !.

published_facts(N, Facts) :-
    published_scene(N, Scene),
    atomic_list_concat(Scene.facts, '\n', Text),
    read_facts_text(Text, Facts).

published_narrative(N, Which, Text) :-
    published_scene(N, Scene),
    narrative_key(Which, Key),
    get_dict(Key, Scene, Text).

narrative_key(a, narrative_A).
narrative_key(b, narrative_B).

%   published_start(+Scene, +Which, -Object): the object the published salient_A/B names
%   ("an armchair"): the one object of that category.
published_start(N, Which, Object) :-
    published_scene(N, Scene),
    (   Which == a -> Salient = Scene.salient_A ; Salient = Scene.salient_B ),
    split_string(Salient, " ", "", [_Article|Words0]),
    maplist(atom_string, Words, Words0),
    atomic_list_concat(Words, ' ', Phrase),
    published_facts(N, Facts),
    findall(O, ( member(is_categorized(O, C), Facts),
                 category_noun(C, Noun), atomic_list_concat(Noun, ' ', Phrase) ), [Object]).

saliency(a, size).
saliency(b, proximity).

generated(N, Which, Options, Text) :-
    published_facts(N, Facts),
    published_start(N, Which, Start),
    saliency(Which, Saliency),
    narrative(Facts, [saliency(Saliency), start(Start)|Options], Text).

%   normalised(+Text, -Words): the issue's comparison: case, whitespace and commas do not
%   count.
normalised(Text, Words) :-
    text_tokens(Text, Tokens),
    findall(W, ( member(token(W, _), Tokens), W \== ',' ), Words).

%   same_narrative(+Text1, +Text2): equal after normalising; the items of one list
%   ("a, b and c") may come in another order.
same_narrative(T1, T2) :-
    normalised(T1, W), normalised(T2, W), !.
same_narrative(T1, T2) :-
    sorted_sentences(T1, S),
    sorted_sentences(T2, S).

sorted_sentences(Text, Sentences) :-
    text_tokens(Text, Tokens),
    findall(W, member(token(W, _), Tokens), Words),
    once(phrase(sentences(Sentences0), Words)),
    maplist(sorted_items, Sentences0, Sentences).

sorted_items(has(R, Items0), has(R, Items)) :- !, msort(Items0, Items).
sorted_items(S, S).

parsed_agrees(Text, Facts) :-
    parse_narrative(Text, Stated),
    agrees_with_facts(Stated, Facts).

		 /*******************************
		 *     SCENES 1-6: GENERATION   *
		 *******************************/

%   The published narratives that agree with their facts.
agreeing(1, b).
agreeing(2, b).
agreeing(3, a).
agreeing(3, b).
agreeing(4, a).
agreeing(4, b).
agreeing(5, a).
agreeing(5, b).
agreeing(6, b).

%!  disagreeing(?Scene, ?Which, ?Generated, ?Unsupported, ?Why)
%
%   A published narrative that states something its own facts do not: what the grammar says
%   instead, the published statements (as parsed, ids in order of mention) that no fact
%   supports, and why.

disagreeing(1, a,
    "In the background there are two chairs. There is an armchair (oriented to the front). \c
     The armchair has an office chair on the left and a rubbish bin in the front. \c
     The office chair has a stool in the front.",
    [ close_object(object_0, object_3),
      location_wrt_close_object(object_0, object_3, left)
    ],
    "The published A puts the stool on the left of the armchair, but no close_object(object_0b, \c
     object_3b) or location_wrt_close_object(object_0b, object_3b, _) fact exists: the stool is \c
     a close object of the office chair only, which has it in front \c
     (location_wrt_close_object(object_1b, object_3b, centre)).").
disagreeing(2, a,
    "In the background there are two chairs. There is an armchair (oriented to the right). \c
     The armchair has an office chair on the left and a stool on the right. \c
     The office chair has a rubbish bin on the left.",
    [ close_object(object_0, object_2),
      location_wrt_close_object(object_0, object_2, right)
    ],
    "The published A puts the rubbish bin on the right of the armchair, but no \c
     close_object(object_0c, object_2c) fact exists: the bin is a close object of the office \c
     chair only, which has it on its left (location_wrt_close_object(object_1c, object_2c, \c
     left)).").
disagreeing(6, a,
    "In the background, there is an office chair on the left (oriented to the front right). \c
     The office chair has a stool on the left. \c
     In the foreground, there is a rubbish bin in the centre.",
    [ close_object(object_0, object_1),
      location_wrt_close_object(object_0, object_1, left)
    ],
    "The published A puts the rubbish bin on the left of the office chair, but the office chair \c
     has one close object, the stool (close_object(object_2w, object_1w)); the bin is close to \c
     the stool only (close_object(object_0w, object_1w)), which is not oriented, so the bin is \c
     located with the deictic frame instead.").

%!  home_word_for_word(-Count, -Of) is det.
%
%   Count of the Of published home narratives (scenes 1-6, A and B) that the grammar says
%   word for word from their facts and published starting objects: the README's figure.
%   $(cat .local/swipl-path) -g "test_grammar:home_word_for_word(N, Of), format('~w of ~w~n', [N, Of])" -t halt tests/test_grammar.pl

home_word_for_word(Count, Of) :-
    findall(N-W, ( between(1, 6, N), member(W, [a, b]) ), All),
    length(All, Of),
    aggregate_all(count,
                  ( member(N-W, All),
                    generated(N, W, [], Text),
                    published_narrative(N, W, Published),
                    atom_string(Published, Text) ),
                  Count).

:- begin_tests(published_generation).

test(agreeing_narratives_reproduced, [forall(agreeing(N, Which))]) :-
    generated(N, Which, [], Text),
    published_narrative(N, Which, Published),
    assertion(same_narrative(Text, Published)).

% Stronger than the issue asks: word for word, commas included.
test(agreeing_narratives_verbatim, [forall(agreeing(N, Which))]) :-
    generated(N, Which, [], Text),
    published_narrative(N, Which, Published),
    atom_string(Published, P),
    assertion(Text == P).

test(disagreeing_narratives_recorded, [forall(disagreeing(N, Which, Expected, _, _))]) :-
    generated(N, Which, [], Text),
    published_narrative(N, Which, Published),
    assertion(Text == Expected),
    assertion(\+ same_narrative(Text, Published)).

test(disagreements_are_what_the_facts_lack,
     [forall(disagreeing(N, Which, _, Unsupported, _))]) :-
    published_facts(N, Facts),
    published_narrative(N, Which, Published),
    parse_narrative(Published, Stated),
    narrative_agreement(Stated, Facts, Missing),
    assertion(Missing == Unsupported).

test(every_published_narrative_accounted_for, [forall(( between(1, 6, N), member(W, [a, b]) ))]) :-
    assertion(( agreeing(N, W) ; disagreeing(N, W, _, _, _) )).

% From the qualitative labels alone, proximity finds the published closest object.
test(without_start_proximity_picks_the_published_object, [forall(between(1, 6, N))]) :-
    published_facts(N, Facts),
    scene_index(Facts, Index),
    most_salient(Index, proximity, Object),
    published_start(N, b, Start),
    assertion(Object == Start).

% Rule 1 (issue 11): the published facts hold no sizes, so saliency by size needs the biggest
% object named; no size rank of the category model stands in for it.
test(without_start_size_needs_the_biggest_object_named, [forall(between(1, 12, N))]) :-
    published_facts(N, Facts),
    scene_index(Facts, Index),
    catch(( most_salient(Index, size, _), Outcome = found ),
          error(narrative_input(Message), _),
          Outcome = Message),
    assertion(sub_atom(Outcome, _, _, _, 'no sizes')).

test(nine_of_twelve_home_narratives_word_for_word) :-
    home_word_for_word(Count, Of),
    assertion(Count-Of == 9-12).

% No location_degree/3 facts, and in the three-object scenes 5 and 6 no object is in the centre
% between one on the left and one on the right: the extended style has nothing to add.
test(extended_style_adds_nothing_here, [forall(( between(1, 6, N), member(W, [a, b]) ))]) :-
    generated(N, W, [style(paper)], Paper),
    generated(N, W, [style(extended)], Extended),
    assertion(Paper == Extended).

:- end_tests(published_generation).

		 /*******************************
		 *      SCENES 1-6: PARSING     *
		 *******************************/

:- begin_tests(published_parsing).

test(all_published_narratives_parse, [forall(( between(1, 6, N), member(W, [a, b]) ))]) :-
    published_narrative(N, W, Text),
    parse_narrative(Text, Facts),
    assertion(Facts \== []).

test(agreeing_narratives_state_only_their_facts, [forall(agreeing(N, W))]) :-
    published_narrative(N, W, Text),
    published_facts(N, Facts),
    assertion(parsed_agrees(Text, Facts)).

test(scene_1_b_facts) :-
    published_narrative(1, b, Text),
    parse_narrative(Text, Facts),
    assertion(Facts ==
        [ is_categorized(object_0, stool),
          location_wrt_observer(object_0, centre),
          distance_wrt_observer(object_0, foreground),
          is_oriented(no, object_0, none),
          is_categorized(object_1, rubbishBin),
          location_wrt_observer(object_1, left),
          distance_wrt_observer(object_1, foreground),
          is_oriented(no, object_1, none),
          is_categorized(object_2, officeChair),
          is_categorized(officeChair, chair),
          distance_wrt_observer(object_2, background),   % one of "two chairs"
          close_object(object_2, object_3),
          is_oriented(yes, object_2, front),
          location_wrt_close_object(object_2, object_3, right),
          is_categorized(object_3, armChair),
          is_categorized(armChair, chair),
          distance_wrt_observer(object_3, background)    % the other of "two chairs"
        ]).

test(generated_narratives_round_trip,
     [forall(( between(1, 6, N), member(W, [a, b]), member(Style, [paper, extended]) ))]) :-
    generated(N, W, [style(Style)], Text),
    published_facts(N, Facts),
    assertion(parsed_agrees(Text, Facts)).

test(generated_words_are_in_the_error_vocabulary, [forall(( between(1, 12, N), member(W, [a, b]) ))]) :-
    generated(N, W, [style(extended)], Text),
    text_tokens(Text, Tokens),
    forall(member(token(Word, _), Tokens), assertion(qsn3d_grammar:grammar_word(Word))).

:- end_tests(published_parsing).

		 /*******************************
		 *   SECTION 7: CONTROL QUESTION *
		 *******************************/

control_narrative(a, "In the background, there is a white-table on the left. There is a white-chair \c
                      on the right (oriented to the back).").
control_narrative(b, "In the background, there is a white-chair on the right (oriented to the back). \c
                      The white-chair has a white-table on the left.").

:- begin_tests(control_question).

test(parses, [forall(control_narrative(_, Text))]) :-
    parse_narrative(Text, Facts),
    assertion(memberchk(is_oriented(yes, _, back), Facts)).

% The parsed facts state no parent for white-table and white-chair: the category model has
% none for them, as the published office facts state none (it used to add
% is_categorized('white-table', table) and is_categorized('white-chair', chair) from the
% lexicon's own hierarchy, issue 10).
test(control_a_facts) :-
    control_narrative(a, Text),
    parse_narrative(Text, Facts),
    assertion(Facts ==
        [ is_categorized(object_0, 'white-table'),
          location_wrt_observer(object_0, left),
          distance_wrt_observer(object_0, background),
          is_oriented(no, object_0, none),
          is_categorized(object_1, 'white-chair'),
          location_wrt_observer(object_1, right),
          distance_wrt_observer(object_1, background),
          is_oriented(yes, object_1, back)
        ]).

% "there is no white chair facing to the back in any of the scenes" (section 7).
test(matches_no_published_scene, [forall(( control_narrative(_, Text), between(1, 12, N) ))]) :-
    parse_narrative(Text, Stated),
    published_facts(N, Facts),
    assertion(\+ agrees_with_facts(Stated, Facts)).

% Our generator, given the scene the control narratives describe, says the same.
test(generator_says_the_control_narratives) :-
    Facts = [ is_categorized(t, 'white-table'), location_wrt_observer(t, left),
              distance_wrt_observer(t, background), close_object(t, c), is_oriented(no, t, none),
              is_categorized(c, 'white-chair'), location_wrt_observer(c, right),
              distance_wrt_observer(c, background), close_object(c, t),
              is_oriented(yes, c, back), location_wrt_close_object(c, t, left) ],
    narrative(Facts, [start(t)], A),
    narrative(Facts, [start(c)], B),
    control_narrative(a, PA), control_narrative(b, PB),
    assertion(same_narrative(A, PA)),
    assertion(same_narrative(B, PB)).

:- end_tests(control_question).

		 /*******************************
		 *     SCENES 7-12: OFFICE      *
		 *******************************/

%!  office_narrative(?Scene, ?Which, ?Text)
%
%   What the rules say for the office scenes from their published facts and starting objects
%   (the paper's Tables 8 and 9 are not in the reference copy).  The published office facts
%   state no parent for white-chair and wooden-chair, so scenes 10 and 11 do not group them
%   as "two chairs" (rule 3 of kb/saliency.pl: a group needs a parent the facts state; the
%   paper's office narratives never say "two chairs", issue 11): each chair is located on its
%   own ("In the background, there is a white-chair in the centre ...").
%
%   In 10B, 11B and 12B the salient wooden chair lists both its close objects, the other
%   chair and the table (rule 5, Algorithm 1: "if i.isOriented() then for Object j in
%   ObjectList do describeObject_wrt_CloseObject(j, i); setDescribed(j)"); until issue 11 the
%   table was left for the white chair, "bigger" by a size rank the facts do not give
%   ("... The wooden-chair has a white-chair on the right. The white-chair has a white-table
%   on the right.").

office_narrative(7, a, "In the foreground, there is a white-table on the left. There is a \c
    wooden-chair in the centre (oriented to the back).").
office_narrative(7, b, "In the foreground, there is a wooden-chair in the centre (oriented to the \c
    back). The wooden-chair has a white-table on the left.").
office_narrative(8, a, "In the background, there is a wooden-chair on the right (oriented to the \c
    left). The wooden-chair has a white-table in the front.").
office_narrative(8, b, "In the foreground, there is a white-table in the centre. In the background, \c
    there is a wooden-chair on the right (oriented to the left).").
office_narrative(9, a, "In the background, there is a white-chair in the centre (oriented to the \c
    front right). The white-chair has a white-table in the front.").
office_narrative(9, b, "In the foreground, there is a white-table on the right. In the background, \c
    there is a white-chair in the centre (oriented to the front right).").
office_narrative(10, a, "In the background, there is a white-chair in the centre (oriented to the \c
    front). The white-chair has a wooden-chair on the left and a white-table on the right.").
office_narrative(10, b, "In the background, there is a wooden-chair on the right (oriented to the \c
    front). The wooden-chair has a white-chair on the right and a white-table on the right.").
office_narrative(11, a, "In the foreground, there is a white-chair on the right (oriented to the \c
    front left). The white-chair has a white-table on the right and a wooden-chair on the right.").
office_narrative(11, b, "In the foreground, there is a wooden-chair in the centre (oriented to the \c
    back). The wooden-chair has a white-table on the left and a white-chair on the right.").
office_narrative(12, a, "In the background, there is a white-chair on the right (oriented to the \c
    front). The white-chair has a wooden-chair on the right and a white-table on the right.").
office_narrative(12, b, "In the foreground, there is a wooden-chair on the left (oriented to the \c
    back). The wooden-chair has a white-chair on the right and a white-table on the right.").

:- begin_tests(office_scenes).

test(narratives, [forall(office_narrative(N, W, Expected))]) :-
    generated(N, W, [], Text),
    assertion(Text == Expected).

test(round_trip, [forall(( between(7, 12, N), member(W, [a, b]), member(Style, [paper, extended]) ))]) :-
    generated(N, W, [style(Style)], Text),
    published_facts(N, Facts),
    assertion(parsed_agrees(Text, Facts)).

% The published white-table is the term white-table; it is read as the atom 'white-table'.
test(white_table_read_as_an_atom) :-
    published_facts(7, Facts),
    assertion(memberchk(is_categorized(object_0b, 'white-table'), Facts)).

% Scene 11's facts give the non-oriented white table intrinsic relations
% (location_wrt_close_object(object_0h, object_1h, behind), ...): a non-oriented object has no
% intrinsic frame, so the narratives never use them.
test(scene_11_intrinsic_facts_of_a_non_oriented_table_are_not_used) :-
    published_facts(11, Facts),
    assertion(memberchk(location_wrt_close_object(object_0h, object_1h, behind), Facts)),
    forall(member(W, [a, b]),
           ( generated(11, W, [], Text),
             sub_string(Text, _, _, _, "white-table"),
             assertion(\+ sub_string(Text, _, _, _, "The white-table has")) )).

% Scene 10's published closest object is the wooden chair, in the background, while the white
% table is in the foreground: by its own facts the table is closer, which is what proximity
% finds without --start.
test(scene_10_published_closest_object_is_in_the_background) :-
    published_facts(10, Facts),
    published_start(10, b, Published),
    assertion(Published == object_11),
    assertion(memberchk(distance_wrt_observer(object_11, background), Facts)),
    assertion(memberchk(distance_wrt_observer(object_21, foreground), Facts)),
    scene_index(Facts, Index),
    most_salient(Index, proximity, Object),
    assertion(Object == object_21).

% Scenes 7 and 8 disagree on sizes (the white table is the biggest in 7, the wooden chair in 8):
% no ranking of categories gives both, which is why no rule reads a size the facts do not give
% (rule 1): --start names the biggest object.
test(scenes_7_and_8_disagree_on_sizes) :-
    published_start(7, a, Start7), published_facts(7, Facts7),
    assertion(memberchk(is_categorized(Start7, 'white-table'), Facts7)),
    published_start(8, a, Start8), published_facts(8, Facts8),
    assertion(memberchk(is_categorized(Start8, 'wooden-chair'), Facts8)).

% Rule 5: a salient oriented object lists every close object it has an intrinsic relation to.
test(salient_oriented_object_lists_all_its_close_objects, [forall(( between(7, 12, N), member(W, [a, b]) ))]) :-
    published_facts(N, Facts),
    published_start(N, W, Start),
    (   memberchk(is_oriented(yes, Start, _), Facts)
    ->  findall(X, ( member(location_wrt_close_object(Start, X, _), Facts),
                     memberchk(close_object(Start, X), Facts) ), Xs),
        length(Xs, K),
        generated(N, W, [], Text),
        text_tokens(Text, Tokens),
        findall(Word, member(token(Word, _), Tokens), Words),
        once(phrase(sentences(Sentences), Words)),
        assertion(once(( member(has(_, Items), Sentences), length(Items, K) )))
    ;   true
    ).

test(office_facts_make_no_groups, [forall(between(7, 12, N))]) :-
    published_facts(N, Facts),
    scene_index(Facts, Index),
    object_groups(Index, Groups),
    assertion(Groups == []).

:- end_tests(office_scenes).
