:- module(qsn3d_questions,
          [ parse_question/2,         % +Tokens, -Result
            question//1,              % ?Question
            answer_question/5,        % +Question, +Scene, +ScenePairs, -Tokens, -Facts
            ask/5                     % +Text, +SceneDict, +SceneList, +Params, -Result
          ]).
:- use_module(library(apply)).
:- use_module(library(lists)).
:- use_module(library(yall)).
:- use_module(library(pairs)).
:- use_module(model).
:- use_module(params, [check_params/1]).
:- use_module(tidy_grammar).
:- use_module(words).
:- use_module(janus_terms, [python_none/1, text_atom/2, fact_text/2]).
:- use_module(history).
:- use_module(diff).

/** <module> Questions in English about a scene and a history of scenes

A DCG (question//1) over lower-case word tokens reads:

    where is the X
    what is left of | right of | in front of | behind the X
    is the X in front of | behind | left of | right of the Y
    is the X on the left | in the centre | in the foreground ...
    which objects are in the foreground | on the left ...
    how many chairs are there
    what changed between scenes A and B
    how do I tidy scene B back to scene A
    in which scenes was the X behind the Y | on the left ...

"left of" a non-oriented object is the observer's left (the deictic frame); for an oriented
object it is the object's own left (the intrinsic frame, section 4.3); see
qsn3d_history:relative_location/4.  Nouns are resolved against the scene: a category's noun
phrase ("office chair"), its plural, a kind ("chairs" are armchairs, office chairs, wooden and
white chairs) or an object id.  The question's text becomes words, and the answer's tokens
text, with qsn3d_words; answers come with the facts that support them.  A question that
does not parse is reported with the point where the parser stopped.
*/

		 /*******************************
		 *            GRAMMAR           *
		 *******************************/

%!  parse_question(+Tokens, -Result) is det.
%
%   Result is question(Q) for the first reading of Tokens, or stopped(Read, At): the words read
%   before the parser gave up and the word where it did (`end` at the end of the question).

parse_question(Tokens, Result) :-
    length(Tokens, N),
    nb_setval(qsn3d_question_reach, N),
    (   phrase(question(Q), Tokens, Rest), reach(Rest, _), Rest == []
    ->  Result = question(Q)
    ;   nb_getval(qsn3d_question_reach, Left),
        Read is N - Left,
        length(Before, Read),
        append(Before, After, Tokens),
        ( After = [At|_] -> true ; At = end ),
        Result = stopped(Before, At)
    ),
    nb_delete(qsn3d_question_reach).

% reach//0 notes how far the parser got: the shortest remainder at which a word was tried.
reach(S, S) :-
    (   is_list(S), nb_current(qsn3d_question_reach, Min)
    ->  length(S, N),
        ( N < Min -> nb_setval(qsn3d_question_reach, N) ; true )
    ;   true
    ).

w(Word) --> reach, [Word].

%!  question(?Question)// is nondet.
%
%   Question is the meaning of a question, with noun phrases as np(Words), places as
%   place(Words) and scene ids as tokens.

question(where(X)) --> w(where), be, np(X).
question(what_relation(Label, X)) --> w(what), be, relation(Label), np(X).
question(which_place(Place)) --> which_things, be, place(Place).
question(is_relation(X, Label, Y)) --> be, np(X), relation(Label), np(Y).
question(is_place(X, Place)) --> be, np(X), place(Place).
question(how_many(Words)) --> w(how), w(many), content_words(Words), there_are.
question(changes(A, B)) -->
    w(what), changed, w(between), scene_word, scene_id(A), w(and), opt_scene_word, scene_id(B).
question(tidy(B, A)) -->
    w(how), w(do), w(i), w(tidy), opt_up, opt_scene_word, scene_id(B), back_to,
    opt_scene_word, scene_id(A).
question(history_relation(X, Label, Y)) -->
    w(in), w(which), scene_word, past_be, np(X), relation(Label), np(Y).
question(history_place(X, Place)) -->
    w(in), w(which), scene_word, past_be, np(X), place(Place).

be --> w(is).
be --> w(are).
past_be --> w(was).
past_be --> w(were).
past_be --> be.

which_things --> w(which), w(objects).
which_things --> w(what), w(objects).
which_things --> w(which), w(things).
which_things --> w(what).

there_are --> be, w(there), in_the_scene.
there_are --> be, w(in), w(the), w(scene).
there_are --> w(in), w(the), w(scene).
there_are --> [].
in_the_scene --> w(in), w(the), w(scene).
in_the_scene --> [].

changed --> w(changed).
changed --> w(has), w(changed).
changed --> w(is), w(different).

opt_up --> w(up).
opt_up --> [].
back_to --> w(back), w(to).
back_to --> w(back), w(into).
back_to --> w(to).
back_to --> w(like).

scene_word --> w(scenes).
scene_word --> w(scene).
opt_scene_word --> scene_word.
opt_scene_word --> [].
scene_id(Id) --> reach, [Id], { atom(Id), \+ function_word(Id) }.

%   relation(?Label)//: the intrinsic labels of location_wrt_close_object/4.
relation(left) --> w(left), w(of).
relation(left) --> w(to), w(the), w(left), w(of).
relation(left) --> w(on), w(the), w(left), w(of).
relation(right) --> w(right), w(of).
relation(right) --> w(to), w(the), w(right), w(of).
relation(right) --> w(on), w(the), w(right), w(of).
relation(centre) --> w(in), w(front), w(of).
relation(behind) --> w(behind).
relation(behind) --> w(at), w(the), w(back), w(of).

%   place(?place(Words))//: "on the left", "in the foreground", "in the middle".
place(place(Words)) --> preposition, w(the), label_tokens(Words).
preposition --> w(in).
preposition --> w(on).
preposition --> w(at).
label_tokens([W|Ws]) --> reach, [W], { atom(W), \+ function_word(W) }, label_more(Ws).
label_more([W|Ws]) --> reach, [W], { atom(W), \+ function_word(W) }, label_more(Ws).
label_more([]) --> [].

np(np(Words)) --> article, content_words(Words).
article --> w(the).
article --> w(a).
article --> w(an).
article --> [].

content_words([W|Ws]) --> content_word(W), content_more(Ws).
content_more([W|Ws]) --> content_word(W), content_more(Ws).
content_more([]) --> [].
content_word(W) --> reach, [W], { atom(W), \+ function_word(W), \+ relation_word(W) }.

function_word(W) :-
    memberchk(W, [is, are, was, were, in, on, at, of, to, the, a, an, and, between, what,
                  where, which, how, there, scene, scenes, many, do, i, tidy, back, into,
                  like, changed, has, different, objects, things]).
relation_word(W) :-
    memberchk(W, [left, right, behind, front]).

		 /*******************************
		 *           RESOLVING          *
		 *******************************/

%   resolve_kind(+Scenes, +Words, -Kind): a kind for object_of_kind/3 -- id(Id), a category
%   or a parent kind -- that Words name in one of Scenes; fails when they name nothing there.
%   Categories and kinds come before object ids, which differ from scene to scene.
resolve_kind(Scenes, Words, Kind) :-
    scenes_categories(Scenes, Categories),
    noun_forms(Words, Forms),
    (   member(Ws, Forms), member(C, Categories), category_name_words(C, Ws)
    ->  Kind = C
    ;   Words = [W], member(C, Categories), downcase_atom(C, W)
    ->  Kind = C
    ;   member([K], Forms), member(C, Categories), category_kind(C, K)
    ->  Kind = K
    ;   Words = [W], member(Scene, Scenes), scene_object(Scene, Id), downcase_atom(Id, W)
    ->  Kind = id(Id)
    ).

scenes_categories(Scenes, Categories) :-
    findall(C, ( member(Scene, Scenes), is_categorized(Scene, _, C) ), Cs),
    sort(Cs, Categories).

%   noun_forms(+Words, -Forms): Words, then Words with the head noun made singular.
noun_forms(Words, [Words|Singulars]) :-
    append(Front, [Head], Words),
    findall(S, singular(Head, S), Ss0),
    sort(Ss0, Ss),
    findall(F, ( member(S, Ss), append(Front, [S], F) ), Singulars).

singular(Noun, Singular) :-
    (   atom_concat(Stem, ies, Noun), Stem \== '' -> atom_concat(Stem, y, Singular)
    ;   atom_concat(Singular, es, Noun), Singular \== ''
    ;   atom_concat(Singular, s, Noun), Singular \== '', \+ atom_concat(_, s, Singular)
    ).

singular_words(Words, Singular) :-
    (   noun_forms(Words, [_, S|_]) -> Singular = S ; Singular = Words ).

%   resolve_place(+Scene, +Words, -Place): location(L) or distance(D) of the scene's labels.
resolve_place(Scene, Words0, Place) :-
    maplist(place_synonym, Words0, Words),
    atomic_list_concat(Words, '_', Label),
    scene_param(Scene, location_labels, Locations),
    scene_param(Scene, distance_labels, Distances),
    (   memberchk(Label, Locations) -> Place = location(Label)
    ;   memberchk(Label, Distances) -> Place = distance(Label)
    ).

place_synonym(center, centre) :- !.
place_synonym(middle, centre) :- !.
place_synonym(W, W).

		 /*******************************
		 *           ANSWERING          *
		 *******************************/

%!  ask(+Text, +SceneDict, +SceneList, +Params, -Result) is det.
%
%   Result is answer(String, FactTexts) for the question Text about the scene SceneDict (the
%   atom 'None' or @(none) when there is none) and the stored scenes SceneList (a list of [Id, Dict]),
%   under the parameter overrides Params; or error(Message) for a question that does not
%   parse or names a scene that is not stored.

ask(Text, SceneDict, SceneList, Params, Result) :-
    text_words(Text, Tokens),
    parse_question(Tokens, Parsed),
    (   Parsed = stopped(Read, At)
    ->  stopped_message(Tokens, Read, At, Message),
        Result = error(Message)
    ;   Parsed = question(Question),
        (   python_none(SceneDict) -> Scene = none
        ;   scene_from_dict(SceneDict, Scene0), scene_with_params(Scene0, Params, Scene),
            Scene = scene(_, _, P), check_params(P)
        ),
        maplist(stored_scene(Params), SceneList, ScenePairs),
        catch(( answer_question(Question, Scene, ScenePairs, Answer, Facts),
                words_text(Answer, String),
                maplist(fact_text, Facts, FactTexts),
                Result = answer(String, FactTexts) ),
              qsn3d_question(Message),
              Result = error(Message))
    ).

stored_scene(Params, [Id0, Dict], Id-Scene) :-
    text_atom(Id0, Id),
    scene_from_dict(Dict, scene(_, Objects, Own)),
    scene_with_params(scene(Id, Objects, Own), Params, Scene).

stopped_message([], _, _, "the question is empty") :- !.
stopped_message(_, Read, end, Message) :-
    !,
    atomic_list_concat(Read, ' ', R),
    format(string(Message), "could not understand the question: it stops too early after \"~w\"", [R]).
stopped_message(_, [], At, Message) :-
    !,
    format(string(Message), "could not understand the question: it cannot start with \"~w\"", [At]).
stopped_message(_, Read, At, Message) :-
    atomic_list_concat(Read, ' ', R),
    format(string(Message), "could not understand the question after \"~w\" (stopped at \"~w\")", [R, At]).

question_error(Format, Args) :-
    format(string(Message), Format, Args),
    throw(qsn3d_question(Message)).

%!  answer_question(+Question, +Scene, +ScenePairs, -Tokens, -Facts) is det.
%
%   Tokens is the English answer to Question about Scene (`none` if there is none) and the
%   Id-Scene pairs ScenePairs; Facts the facts it rests on.  Throws qsn3d_question(Message)
%   for a scene id that is not in ScenePairs or a question that needs a missing scene.

answer_question(Question, Scene, ScenePairs, Tokens, Facts) :-
    once(answer_question_(Question, Scene, ScenePairs, Tokens, Facts)).

answer_question_(Question, Scene, ScenePairs, Tokens, Facts) :-
    (   scene_question(Question)
    ->  (   Scene == none
        ->  question_error("this question is about a scene, and none was given", [])
        ;   answer(Question, Scene, ScenePairs, Tokens, Facts)
        )
    ;   answer(Question, Scene, ScenePairs, Tokens, Facts)
    ).

scene_question(where(_)).
scene_question(what_relation(_, _)).
scene_question(which_place(_)).
scene_question(is_relation(_, _, _)).
scene_question(is_place(_, _)).
scene_question(how_many(_)).

scene_lookup(scene(_, Objects, _), Lookup) :-
    findall(Id-C, member(object(Id, C, _, _, _), Objects), Lookup).

%   with_objects(+Scene, +np(Words), -Ids, -Missing): the objects Words name, or Missing
%   is the tokens of "There is no ... in this scene."
np_objects(Scene, np(Words), Ids) :-
    resolve_kind([Scene], Words, Kind),
    findall(Id, object_of_kind(Scene, Kind, Id), Ids),
    Ids \== [].

missing(np(Words), Tokens) :-
    singular_words(Words, Singular),
    article_words(a, Singular, [Article|Noun]),
    ( Article == an -> Det = no ; Det = no ),
    append([[there, is, Det], Noun, [in, this, scene, '.']], Tokens).

answer(where(NP), Scene, _, Tokens, Facts) :-
    (   np_objects(Scene, NP, Ids)
    ->  scene_lookup(Scene, Lookup),
        findall(F, ( member(Id, Ids), where_fact(Scene, Id, F) ), Facts),
        (   Ids = [Id]
        ->  phrase(where_sentence(Scene, Lookup, Id), Tokens)
        ;   NP = np(Words),
            length(Ids, N),
            phrase(( [there, are], number_words(N), plural(Words), [':'],
                     where_many(Scene, Lookup, Ids) ), Tokens)
        )
    ;   missing(NP, Tokens), Facts = []
    ).
answer(what_relation(Label, NP), Scene, _, Tokens, Facts) :-
    (   np_objects(Scene, NP, Refs)
    ->  scene_lookup(Scene, Lookup),
        findall(F, ( member(R, Refs), relation_fact(Scene, R, _, Label, F) ), Facts),
        foldl(relation_answer(Scene, Lookup, Label), Refs, [], Tokens)
    ;   missing(NP, Tokens), Facts = []
    ).
answer(is_relation(XNP, Label, YNP), Scene, _, Tokens, Facts) :-
    (   \+ np_objects(Scene, XNP, _) -> missing(XNP, Tokens), Facts = []
    ;   \+ np_objects(Scene, YNP, _) -> missing(YNP, Tokens), Facts = []
    ;   np_objects(Scene, XNP, Xs), np_objects(Scene, YNP, Ys),
        scene_lookup(Scene, Lookup),
        (   member(X, Xs), member(Y, Ys), X \== Y, relation_fact(Scene, Y, X, Label, F)
        ->  Facts = [F],
            phrase(( [yes, ','], object_list(Lookup, [X]), [is],
                     placement(Lookup, intrinsic(Y, Label)), ['.'] ), Tokens)
        ;   member(X, Xs), member(Y, Ys), X \== Y, relation_fact(Scene, Y, X, Other, F)
        ->  Facts = [F],
            phrase(( [no, ','], object_list(Lookup, [X]), [is],
                     placement(Lookup, intrinsic(Y, Other)), ['.'] ), Tokens)
        ;   Xs = [X|_], Ys = [Y|_],
            Facts = [],
            phrase(( [no, ','], object_list(Lookup, [X]), [is, not, close, to],
                     object_list(Lookup, [Y]), ['.'] ), Tokens)
        )
    ).
answer(is_place(NP, place(Words)), Scene, _, Tokens, Facts) :-
    (   np_objects(Scene, NP, [X|_])
    ->  place_or_error(Scene, Words, Place),
        scene_lookup(Scene, Lookup),
        place_fact(Scene, Place, X, Actual, F),
        Facts = [F],
        (   place_label(Place, Actual)
        ->  phrase(( [yes, ','], object_list(Lookup, [X]), [is], place_words(Place), ['.'] ), Tokens)
        ;   same_kind(Place, Actual, ActualPlace),
            phrase(( [no, ','], object_list(Lookup, [X]), [is], place_words(ActualPlace), ['.'] ),
                   Tokens)
        )
    ;   missing(NP, Tokens), Facts = []
    ).
answer(which_place(place(Words)), Scene, _, Tokens, Facts) :-
    place_or_error(Scene, Words, Place),
    place_label(Place, Label),
    scene_lookup(Scene, Lookup),
    findall(X-F, ( scene_object(Scene, X), place_fact(Scene, Place, X, Label, F) ), XFs),
    pairs_keys_values(XFs, Xs, Facts),
    (   Xs == []
    ->  phrase(( [nothing, is], place_words(Place), ['.'] ), Tokens)
    ;   ( Xs = [_] -> Be = is ; Be = are ),
        phrase(( object_list(Lookup, Xs), [Be], place_words(Place), ['.'] ), Tokens)
    ).
answer(how_many(Words), Scene, _, Tokens, Facts) :-
    (   resolve_kind([Scene], Words, Kind)
    ->  findall(X, object_of_kind(Scene, Kind, X), Xs)
    ;   Kind = none, Xs = []
    ),
    length(Xs, N),
    findall(is_categorized(X, C), ( member(X, Xs), is_categorized(Scene, X, C) ), Facts),
    (   N =:= 0
    ->  phrase(( [there, are, no], plural(Words), ['.'] ), Tokens)
    ;   N =:= 1
    ->  singular_words(Words, Singular),
        phrase(( [there, is, one], Singular, kinds_listed(Scene, Kind, Xs), ['.'] ), Tokens)
    ;   phrase(( [there, are], number_words(N), plural(Words), kinds_listed(Scene, Kind, Xs), ['.'] ),
               Tokens)
    ).
answer(changes(IdA, IdB), _, ScenePairs, Tokens, Changes) :-
    stored(ScenePairs, IdA, _, A),
    stored(ScenePairs, IdB, _, B),
    scene_changes(A, B, Changes),
    diff_lookup_changes(A, B, Lookup),
    phrase(change_summary(Lookup, Changes), Tokens).
answer(tidy(IdB, IdA), _, ScenePairs, Tokens, Plan) :-
    stored(ScenePairs, IdA, NameA, A),
    stored(ScenePairs, IdB, NameB, B),
    tidy_plan(A, B, Plan),
    diff_lookup(A, B, Lookup),
    (   Plan == []
    ->  Tokens = [scene, NameB, already, looks, like, scene, NameA, ':', there, is, nothing, to, tidy, '.']
    ;   phrase(action_sentences(Lookup, Plan), Tokens)
    ).
answer(history_relation(np(XWords), Label, np(YWords)), _, ScenePairs, Tokens, Facts) :-
    pairs_values(ScenePairs, Scenes),
    (   resolve_kind(Scenes, XWords, XKind), resolve_kind(Scenes, YWords, YKind)
    ->  scenes_where(ScenePairs, relation(XKind, Label, YKind), Hits)
    ;   Hits = []
    ),
    history_facts(Hits, Facts),
    singular_words(XWords, X), singular_words(YWords, Y),
    phrase(( [the], X, [was], relation_words(Label), [the], Y, history_scenes(ScenePairs, Hits), ['.'] ),
           Tokens).
answer(history_place(np(XWords), place(Words)), _, ScenePairs, Tokens, Facts) :-
    (   ScenePairs = [_-S0|_] -> true ; S0 = scene(none, [], []) ),
    place_or_error(S0, Words, Place),
    pairs_values(ScenePairs, Scenes),
    (   resolve_kind(Scenes, XWords, XKind)
    ->  place_condition(Place, XKind, Condition),
        scenes_where(ScenePairs, Condition, Hits)
    ;   Hits = []
    ),
    history_facts(Hits, Facts),
    singular_words(XWords, X),
    phrase(( [the], X, [was], place_words(Place), history_scenes(ScenePairs, Hits), ['.'] ), Tokens).

stored(ScenePairs, Token, Id, Scene) :-
    (   member(Id-Scene, ScenePairs), downcase_atom(Id, Token)
    ->  true
    ;   pairs_keys(ScenePairs, Ids),
        (   Ids == []
        ->  question_error("unknown scene id '~w' (no scenes are stored)", [Token])
        ;   atomic_list_concat(Ids, ', ', Known),
            question_error("unknown scene id '~w' (known: ~w)", [Token, Known])
        )
    ).

diff_lookup_changes(scene(_, ObjectsA, _), scene(_, ObjectsB, _), Lookup) :-
    findall(Id-C, member(object(Id, C, _, _, _), ObjectsA), LA),
    findall(Id-C, member(object(Id, C, _, _, _), ObjectsB), LB),
    append(LA, LB, Lookup).

place_or_error(Scene, Words, Place) :-
    (   resolve_place(Scene, Words, Place0)
    ->  Place = Place0
    ;   atomic_list_concat(Words, ' ', W),
        question_error("unknown place '~w' (not a location or distance label of the scene)", [W])
    ).

place_label(location(L), L).
place_label(distance(D), D).
same_kind(location(_), L, location(L)).
same_kind(distance(_), D, distance(D)).

place_condition(location(L), Kind, location(Kind, L)).
place_condition(distance(D), Kind, distance(Kind, D)).

place_fact(Scene, location(_), X, L, location_wrt_observer(X, L)) :-
    location_wrt_observer(Scene, X, L).
place_fact(Scene, distance(_), X, D, distance_wrt_observer(X, D)) :-
    distance_wrt_observer(Scene, X, D).

place_words(location(L)) --> location_phrase(L).
place_words(distance(D)) --> distance_phrase(D).

relation_words(left) --> [to, the, left, of].
relation_words(right) --> [to, the, right, of].
relation_words(centre) --> [in, front, of].
relation_words(behind) --> [behind].

%   relation_fact(+Scene, +Ref, ?Other, ?Label, -Fact): Other is at Label of Ref.
relation_fact(Scene, Ref, Other, Label, Fact) :-
    relative_location(Scene, Ref, Other, Label),
    (   is_oriented(Scene, yes, Ref, _)
    ->  Fact = location_wrt_close_object(Ref, Other, Label)
    ;   Fact = deictic_location(Ref, Other, Label)
    ).

relation_answer(Scene, Lookup, Label, Ref, Tokens0, Tokens) :-
    findall(O, relative_location(Scene, Ref, O, Label), Others),
    (   Others == []
    ->  phrase(( [nothing, is], placement(Lookup, intrinsic(Ref, Label)), ['.'] ), Ws)
    ;   is_oriented(Scene, yes, Ref, _)
    ->  phrase(( object_list(Lookup, [Ref]), [has], object_list(Lookup, Others),
                 intrinsic_words(Label), ['.'] ), Ws)
    ;   ( Others = [_] -> Be = is ; Be = are ),
        phrase(( object_list(Lookup, Others), [Be], placement(Lookup, intrinsic(Ref, Label)),
                 [',', as, seen, by, the, observer, '.'] ), Ws)
    ),
    append(Tokens0, Ws, Tokens).

% The paper's <IntrinsicLoc> (section 5.2).
intrinsic_words(left) --> [on, its, left].
intrinsic_words(right) --> [on, its, right].
intrinsic_words(centre) --> [in, front, of, it].
intrinsic_words(behind) --> [behind, it].

where_fact(Scene, Id, location_wrt_observer(Id, L)) :- location_wrt_observer(Scene, Id, L).
where_fact(Scene, Id, distance_wrt_observer(Id, D)) :- distance_wrt_observer(Scene, Id, D).
where_fact(Scene, Id, is_oriented(A, Id, Dir)) :- is_oriented(Scene, A, Id, Dir).
where_fact(Scene, Id, location_wrt_close_object(R, Id, L)) :- location_wrt_close_object(Scene, R, Id, L).

where_sentence(Scene, Lookup, Id) -->
    object_list(Lookup, [Id]), [is], where_details(Scene, Lookup, Id), ['.'].

where_many(Scene, Lookup, [Id]) --> !, a_phrase(Scene, Id), [is], where_details(Scene, Lookup, Id), ['.'].
where_many(Scene, Lookup, [Id|Ids]) -->
    a_phrase(Scene, Id), [is], where_details(Scene, Lookup, Id), [';'], where_many(Scene, Lookup, Ids).

where_details(Scene, Lookup, Id) -->
    { location_wrt_observer(Scene, Id, L), distance_wrt_observer(Scene, Id, D) },
    location_phrase(L), [','], distance_phrase(D),
    orientation_words(Scene, Id),
    { findall(intrinsic(R, Label), location_wrt_close_object(Scene, R, Id, Label), Ps) },
    placements(Lookup, Ps).

orientation_words(Scene, Id) -->
    (   { is_oriented(Scene, yes, Id, Dir) }
    ->  ['(', oriented, to], direction_phrase(Dir), [')']
    ;   []
    ).

placements(_, []) --> [].
placements(Lookup, [P|Ps]) --> [','], placement(Lookup, P), more_placements(Lookup, Ps).
more_placements(_, []) --> [].
more_placements(Lookup, [P|Ps]) --> [and], placement(Lookup, P), more_placements(Lookup, Ps).

plural(Words) -->
    { (   noun_forms(Words, [_, _|_]) -> Plural = Words          % already plural
      ;   append(Front, [Head], Words),
          category_plural_words(Head, [Heads]) -> append(Front, [Heads], Plural)
      ;   Plural = Words
      ) },
    Plural.

% "There are two chairs: an armchair and an office chair." (for a kind, not for a category)
kinds_listed(Scene, Kind, Xs) -->
    (   { atom(Kind), \+ ( member(X, Xs), is_categorized(Scene, X, Kind) ) }
    ->  [':'], a_list(Scene, Xs)
    ;   []
    ).

a_list(Scene, [X]) --> !, a_phrase(Scene, X).
a_list(Scene, [X1, X2]) --> !, a_phrase(Scene, X1), [and], a_phrase(Scene, X2).
a_list(Scene, [X|Xs]) --> a_phrase(Scene, X), [','], a_list(Scene, Xs).
a_phrase(Scene, X) -->
    { is_categorized(Scene, X, C), category_words(C, Ws), article_words(a, Ws, Phrase) },
    Phrase.

history_facts(Hits, Facts) :-
    findall(in_scene(Id, W), member(Id-W, Hits), Facts).

history_scenes(ScenePairs, []) -->
    !,
    { length(ScenePairs, N) },
    (   { N =:= 0 } -> [in, no, scene, '(', no, scenes, are, stored, ')']
    ;   { N =:= 1 } -> [in, no, scene, '(', of, the, one, stored, ')']
    ;   [in, none, of, the], number_words(N), [stored, scenes]
    ).
history_scenes(_, [Id-_]) --> !, [in, scene, Id].
history_scenes(_, Hits) --> { pairs_keys(Hits, Ids) }, [in, scenes], id_list(Ids).

id_list([Id]) --> !, [Id].
id_list([A, B]) --> !, [A, and, B].
id_list([Id|Ids]) --> [Id, ','], id_list(Ids).
