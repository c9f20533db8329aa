:- module(qsn3d_questions,
          [ answer_question/5,        % +Question, +Scene, +ScenePairs, -Tokens, -Facts
            question_suggestions/3,   % +Tokens, +Scenes, -Suggestions
            ask/5,                    % +Text, +SceneDict, +SceneList, +Params, -Result
            ask/6,                    % +Text, +SceneDict, +SceneList, +Params, +Limit, -Result
            scene_ask/5,              % +Text, +Scene, +ScenePairs, +Limit, -Result
            question_needs_scenes/2   % +Text, -Needs
          ]).
:- use_module(library(apply)).
:- use_module(library(lists)).
:- use_module(library(pairs)).
:- use_module(library(yall)).
:- use_module(model).
:- use_module(params, [check_params/1]).
:- use_module(categories, [category_plural/2]).
:- use_module(tidy_grammar, [category_words/2, category_plural_words/2, category_name_words/2,
                              category_kind/2, article_words/3, step_sentences//1,
                              location_phrase//1, distance_phrase//1, direction_phrase//1,
                              number_words//1]).
:- use_module(words, [text_words/2, words_text/2, noun_synonym/2]).
:- use_module(janus_terms, [python_none/1, text_atom/2, fact_text/2]).
:- use_module(history, [relative_location/4, object_of_kind/3, scenes_where/3]).
:- use_module(diff, [scene_changes/3, tidy_steps/5, step_term/2, scene_correspondence/3,
                     scene_with_params/3]).
:- reexport(question_grammar, [question//1, parse_question/2]).
:- use_module(question_grammar).

:- discontiguous answer/5.
:- use_module(grammar, []).

/** <module> Answers in English to questions about a scene and a history of scenes

The questions are read by qsn3d_question_grammar (question//1); this module resolves their noun
phrases against the scene and answers them from the qualitative model (qsn3d_model,
qsn3d_history) and, for what changed, the scene diff (qsn3d_diff).  Answers are tokens, made
text with qsn3d_words, and come with the facts that support them.

Nouns are resolved against the scene: a category's noun phrase ("office chair"), its plural, a
kind ("chairs" are armchairs and office chairs; "bin" is a rubbish bin) or an object id.  A noun
the scene does not have is answered ("There is no lamp in this scene.").  Objects of the same
category are told apart by their deictic location ("the stool on the left"), or distance, or
both.  "left of" a non-oriented object is the observer's left (the deictic frame); for an
oriented object it is the object's own left (the intrinsic frame, section 4.3).

A question that does not parse is reported with the point where the parser stopped and two or
three questions of the grammar, about the nouns asked of, that are closest to it.
*/

		 /*******************************
		 *             ASKING           *
		 *******************************/

%!  ask(+Text, +SceneDict, +SceneList, +Params, -Result) is det.
%!  ask(+Text, +SceneDict, +SceneList, +Params, +Limit, -Result) is det.
%
%   Result is answer(String, FactTexts) for the question Text about the scene SceneDict (the
%   atom 'None' or @(none) when there is none) and the stored scenes SceneList (a list of [Id,
%   Dict], oldest first), under the parameter overrides Params; or error(Message, Suggestions)
%   for a question that does not parse (Suggestions are 2-3 questions of the grammar, as
%   strings) or that names a scene that is not stored (Suggestions = []).

ask(Text, SceneDict, SceneList, Params, Result) :-
    ask(Text, SceneDict, SceneList, Params, 3, Result).

ask(Text, SceneDict, SceneList, Params, Limit, Result) :-
    (   python_none(SceneDict) -> Scene = none
    ;   scene_from_dict(SceneDict, Scene0), scene_with_params(Scene0, Params, Scene),
        Scene = scene(_, _, P), check_params(P)
    ),
    scene_ask(Text, Scene, pairs_of(Params, SceneList), Limit, Result0),
    (   Result0 = answer(String, Facts)
    ->  maplist(fact_text, Facts, FactTexts),
        Result = answer(String, FactTexts)
    ;   Result = Result0
    ).

%!  scene_ask(+Text, +Scene, +ScenePairs, +Limit, -Result) is det.
%
%   As ask/6 for scene terms: Scene (or `none`) and the stored scenes ScenePairs, a list of
%   Id-Scene (oldest first) or pairs_of(Params, SceneList) to make them from dicts only when the
%   question needs them.  Result is answer(String, Facts) with the facts as terms, or
%   error(Message, Suggestions) with at most Limit suggestions.

scene_ask(Text, Scene, ScenePairs0, Limit, Result) :-
    text_words(Text, Tokens),
    parse_question(Tokens, Parsed),
    (   Parsed = stopped(Read, At)
    ->  stopped_message(Tokens, Read, At, Message0),
        ( Scene == none -> Scenes = [] ; Scenes = [Scene] ),
        question_suggestions(Tokens, Scenes, Suggestions0),
        length(Suggestions0, N0), N is min(N0, Limit),
        length(Suggestions, N), append(Suggestions, _, Suggestions0),
        suggestion_message(Message0, Suggestions, Message),
        Result = error(Message, Suggestions)
    ;   Parsed = question(Question0),
        (   \+ needs_history(Question0) -> ScenePairs = [], Times = []
        ;   ScenePairs0 = pairs_of(Params, SceneList)
        ->  maplist(stored_scene(Params), SceneList, ScenePairs),
            convlist(stored_time, SceneList, Times)
        ;   ScenePairs = ScenePairs0, Times = []
        ),
        catch(( time_span(Question0, Times, Question),
                answer_question(Question, Scene, ScenePairs, Answer, Facts),
                answer_text(Answer, String),
                Result = answer(String, Facts) ),
              qsn3d_question(Message),
              Result = error(Message, []))
    ).

%!  question_needs_scenes(+Text, -Needs) is det.
%
%   Needs is `true` when the question Text reads as one about the stored scenes (what changed,
%   where something was, how to tidy up), else `false`: the caller then need not hand them over.

question_needs_scenes(Text, Needs) :-
    text_words(Text, Tokens),
    (   parse_question(Tokens, question(Q)), needs_history(Q) -> Needs = true ; Needs = false ).

answer_text(text(String), String) :- !.
answer_text(Tokens, String) :- words_text(Tokens, String).

needs_history(changes(_, _)).
needs_history(any_change(_, _)).
needs_history(did_change(_, _, _)).
needs_history(was_where(_, _)).
needs_history(tidy(_, _)).
needs_history(history(_, _)).
needs_history(last_seen(_, _)).
needs_history(stayed(_, _)).
needs_history(same(_)).
needs_history(when_changed(_, _)).
needs_history(moved_to(_, _)).
needs_history(still_there(_, _)).
needs_history(was_facing(_, _)).
needs_history(how_many_changed(_, _)).

stored_time([Id0, _, Time], Id-Time) :-
    number(Time),
    text_atom(Id0, Id).

%   time_span(+Question0, +Times, -Question): a span since_time(When) made since(Id), Id the
%   stored scene of that time: the last one stored at or before it (else the first one).
%   Times are Id-Stamp (seconds since the epoch, UTC); hours are the latest scene's day's.
time_span(Q0, Times, Q) :-
    Q0 =.. L0,
    append(Front, [since_time(When)], L0),
    !,
    (   Times == [] -> question_error("the stored scenes have no times to compare with", []) ; true ),
    aggregate_all(max(T), member(_-T, Times), Latest),
    stamp_date_time(Latest, date(Y, M, D, _, _, _, _, _, _), 'UTC'),
    date_time_stamp(date(Y, M, D, 0, 0, 0, 0, -, -), Midnight),
    reference_time(When, Midnight, Latest, Reference),
    (   findall(T-Id, ( member(Id-T, Times), T =< Reference ), Earlier), Earlier \== []
    ->  max_member(_-Id, Earlier)
    ;   findall(T-I, member(I-T, Times), All), min_member(_-Id, All)
    ),
    append(Front, [since(Id)], L),
    Q =.. L.
time_span(Q, _, Q).

reference_time(yesterday, Midnight, _, Reference) :- Reference is Midnight - 1.
reference_time(morning, Midnight, _, Reference) :- Reference is Midnight + 6 * 3600.
reference_time(clock(H), Midnight, Latest, Reference) :-
    R0 is Midnight + H * 3600,
    ( R0 > Latest -> Reference is R0 - 86400 ; Reference = R0 ).

stored_scene(Params, [Id0, Dict|_], Id-Scene) :-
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

suggestion_message(Message, [], Message) :- !.
suggestion_message(Message0, Suggestions, Message) :-
    atomic_list_concat(Suggestions, ' / ', S),
    format(string(Message), "~w. Did you mean: ~w", [Message0, S]).

question_error(Format, Args) :-
    format(string(Message), Format, Args),
    throw(qsn3d_question(Message)).

		 /*******************************
		 *          SUGGESTIONS         *
		 *******************************/

%!  question_suggestions(+Tokens, +Scenes, -Suggestions) is det.
%
%   Suggestions are questions of the grammar (strings ending in "?"), closest first to the
%   words Tokens: the grammar's canonical questions about the nouns Tokens name (or, when they
%   name none, the objects of Scenes), ranked by the words they share with Tokens.

question_suggestions(Tokens, Scenes, Suggestions) :-
    suggestion_nouns(Tokens, Scenes, Nouns),
    findall(Q, ( suggestion_template(Q, Nouns) ), Qs),
    findall(Score-Text,
            ( member(Q, Qs), question_tokens(Q, Ws),
              similarity(Tokens, Ws, Score),
              append(Ws, ['?'], Ws1), atomic_list_concat(Ws1, ' ', T0),
              sub_atom(T0, 0, _, 2, Stem), atom_concat(Stem, '?', T1), atom_string(T1, Text) ),
            Scored0),
    sort(0, @>=, Scored0, Scored),
    pairs_values(Scored, Texts0),
    list_to_set(Texts0, Texts),
    ( length(Top, 3), append(Top, _, Texts) -> Suggestions = Top ; Suggestions = Texts ).

%   The nouns of the question that the scenes have (longest first), else the scene's own nouns.
suggestion_nouns(Tokens, Scenes, Nouns) :-
    findall(Ws, ( append(_, Rest, Tokens), append(Ws, _, Rest), Ws = [_|_], length(Ws, L), L =< 3,
                  \+ ( member(W, Ws), question_function_word(W) ),
                  ( Scenes == [] -> true ; resolve_kind(Scenes, Ws, _) ) ), Found0),
    (   Found0 \== []
    ->  list_to_set(Found0, Found), Nouns = Found
    ;   findall(Ws, ( member(S, Scenes), is_categorized(S, _, C), category_words(C, Ws) ), Ws0),
        list_to_set(Ws0, Nouns1),
        ( Nouns1 == [] -> Nouns = [[chair]] ; Nouns = Nouns1 )
    ).

suggestion_template(Q, Nouns) :-
    member(Ws, Nouns),
    NP = np(Ws),
    member(Q, [where(NP), what_is(thing, rel(close, NP)), facing(NP), exists(NP, none),
               what_is(thing, rel(left, NP)), what_is(thing, rel(behind, NP)),
               did_change(moved, NP, latest), was_where(NP, latest)]).
suggestion_template(Q, _) :-
    member(Q, [describe, changes(changed, latest), tidy(all, latest), how_many(thing, none),
               superlative(thing, closest), superlative(thing, biggest),
               what_is(thing, place([left])), any_change(moved, latest)]).

shared_word(Candidate, W, S0, S) :-
    (   memberchk(W, Candidate)
    ->  ( question_function_word(W) -> S is S0 + 1 ; S is S0 + 2 )
    ;   S = S0
    ).

%   similarity(+Asked, +Candidate, -Score): shared words (content words count double), a
%   bonus for the same first word, less a little for each word of difference in length.
similarity(Asked, Candidate, Score) :-
    foldl(shared_word(Candidate), Asked, 0, Shared),
    ( Asked = [F|_], Candidate = [F|_] -> Bonus = 2 ; Bonus = 0 ),
    length(Asked, LA), length(Candidate, LC),
    Score is Shared + Bonus - 0.1 * abs(LA - LC).

		 /*******************************
		 *           RESOLVING          *
		 *******************************/

%   resolve_kind(+Scenes, +Words, -Kind): a kind for object_of_kind/3 -- id(Id), a category
%   or a parent kind -- that Words name in one of Scenes; fails when they name nothing there.
%   Categories and kinds come before object ids, which differ from scene to scene.
resolve_kind(Scenes, Words, Kind) :-
    (   resolve_kind_(Scenes, Words, Kind0) -> Kind = Kind0
    ;   noun_synonym(Words, Noun), Noun \== Words, resolve_kind_(Scenes, Noun, Kind0) -> Kind = Kind0
    ).

resolve_kind_(Scenes, Words, Kind) :-
    scenes_categories(Scenes, Categories),
    noun_forms(Words, Forms),
    (   member(Ws, Forms), member(C, Categories), category_name_words(C, Ws)
    ->  Kind = C
    ;   member(Ws, Forms), member(C, Categories), category_plural_words(C, Ws)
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
    (   category_plural(_, Words), category_noun_of_plural(Words, S) -> Singular = S
    ;   noun_forms(Words, [_, S|_]) -> Singular = S
    ;   Singular = Words
    ).
category_noun_of_plural(Plural, Noun) :-
    category_plural(C, Plural), category_words(C, Noun).

%   kind_objects(+Scene, +Kind, -Objects): the objects of a question's Kind (thing or np(Words)),
%   or fails when the words name nothing in Scene.
kind_objects(Scene, thing, Objects) :- !,
    findall(O, scene_object(Scene, O), Objects).
kind_objects(Scene, np(Words), Objects) :-
    resolve_kind([Scene], Words, Kind),
    findall(O, object_of_kind(Scene, Kind, O), Objects),
    Objects \== [].
kind_objects(Scene, np(Words, Labels), Objects) :-
    kind_objects(Scene, np(Words), Objects0),
    include(at_place(Scene, Labels), Objects0, Objects),
    Objects \== [].

at_place(Scene, Labels, O) :- place_facts(Scene, Labels, O, _).

%   missing(+Kind, -Tokens): "There is no lamp in this scene."
missing(np(Words), Tokens) :-
    singular_words(Words, Singular),
    append([[there, is, no], Singular, [in, this, scene, '.']], Tokens).
missing(np(Words, Labels), Tokens) :-
    singular_words(Words, Singular),
    phrase(place_label_words(Labels), Place),
    append([[there, is, no], Singular, Place, [in, this, scene, '.']], Tokens).

no_prefix(Tokens, [no, ','|Tokens]).

%   plural_np(+NP): the noun phrase is a plural ("the chairs").
plural_np(NP) :-
    arg(1, NP, Words),
    (   category_plural(_, Words) -> true
    ;   Words \= [_, _|_], noun_forms(Words, [_, _|_]), \+ category_name_words(_, Words)
    ).

%   kind_noun(+Kind, -Words): the singular noun of a Kind ("object" for things).
kind_noun(thing, [object]).
kind_noun(np(Words), Singular) :- singular_words(Words, Singular).
kind_noun(np(Words, _), Singular) :- singular_words(Words, Singular).
kind_plural(thing, [objects]).
kind_plural(np(Words), Plural) :- phrase(plural(Words), Plural).
kind_plural(np(Words, _), Plural) :- phrase(plural(Words), Plural).

plural(Words) -->
    { (   category_plural(_, Words) -> Plural = Words
      ;   noun_forms(Words, [_, _|_]) -> Plural = Words
      ;   append(Front, [Head], Words),
          category_plural_words(Head, [Heads]) -> append(Front, [Heads], Plural)
      ;   Plural = Words
      ) },
    Plural.

		 /*******************************
		 *        NAMING OBJECTS        *
		 *******************************/

%   the_name(+Scene, +Id)//: "the stool", or for one of several stools "the stool on the left".
the_name(Scene, Id) --> { name_words(Scene, Id, Ws) }, [the], Ws.
a_name(Scene, Id) -->
    { is_categorized(Scene, Id, C), category_words(C, Ws), article_words(a, Ws, Phrase) },
    Phrase.

name_words(Scene, Id, Words) :-
    is_categorized(Scene, Id, C),
    category_words(C, Noun),
    findall(O, is_categorized(Scene, O, C), Os),
    (   Os = [_] -> Words = Noun
    ;   distinguishing(Scene, Id, Os, Extra) -> append(Noun, Extra, Words)
    ;   append(Noun, ['(', Id, ')'], Words)
    ).

distinguishing(Scene, Id, Os, Extra) :-
    location_wrt_observer(Scene, Id, L),
    \+ ( member(O, Os), O \== Id, location_wrt_observer(Scene, O, L) ),
    !,
    phrase(location_phrase(L), Extra).
distinguishing(Scene, Id, Os, Extra) :-
    distance_wrt_observer(Scene, Id, D),
    \+ ( member(O, Os), O \== Id, distance_wrt_observer(Scene, O, D) ),
    !,
    phrase(distance_phrase(D), Extra).
distinguishing(Scene, Id, Os, Extra) :-
    location_wrt_observer(Scene, Id, L), distance_wrt_observer(Scene, Id, D),
    \+ ( member(O, Os), O \== Id, location_wrt_observer(Scene, O, L),
         distance_wrt_observer(Scene, O, D) ),
    phrase(( location_phrase(L), distance_phrase(D) ), Extra).

names(Scene, [O]) --> !, the_name(Scene, O).
names(Scene, [O1, O2]) --> !, the_name(Scene, O1), [and], the_name(Scene, O2).
names(Scene, [O|Os]) --> the_name(Scene, O), [','], names(Scene, Os).

a_names(Scene, [O]) --> !, a_name(Scene, O).
a_names(Scene, [O1, O2]) --> !, a_name(Scene, O1), [and], a_name(Scene, O2).
a_names(Scene, [O|Os]) --> a_name(Scene, O), [','], a_names(Scene, Os).

be_for([_]) --> !, [is].
be_for(_) --> [are].

		 /*******************************
		 *           ANSWERING          *
		 *******************************/

%!  answer_question(+Question, +Scene, +ScenePairs, -Tokens, -Facts) is det.
%
%   Tokens is the English answer to Question about Scene (`none` if there is none) and the
%   Id-Scene pairs ScenePairs (oldest first); Facts the facts it rests on.  Throws
%   qsn3d_question(Message) for a scene id that is not in ScenePairs or a question that needs
%   a missing scene.  Tokens may also be text(String) (a narrative).

answer_question(Question, Scene, ScenePairs, Tokens, Facts) :-
    (   \+ needs_history(Question), Scene == none
    ->  question_error("this question is about a scene, and none was given", [])
    ;   once(answer(Question, Scene, ScenePairs, Tokens, Facts))
    ).

% -- describe -----------------------------------------------------------------------------
%   Narratives A and B (qsn3d_grammar); for categories the narratives' lexicon lacks, each
%   object and where it is.
answer(describe, Scene, _, Answer, []) :-
    scene_facts(Scene, Paper), scene_extras(Scene, Extras), append(Paper, Extras, Facts),
    (   catch(qsn3d_grammar:narratives(Facts, [], Narratives), _, fail)
    ->  findall(T, member(narrative(_, _, _, T), Narratives), Texts),
        atomic_list_concat(Texts, ' ', Joined),
        atom_string(Joined, Text),
        Answer = text(Text)
    ;   findall(O, scene_object(Scene, O), Os), length(Os, N),
        phrase(( [there, are], number_words(N), [objects, ':'], where_many(Scene, Os) ), Answer)
    ).

% -- where --------------------------------------------------------------------------------
answer(where(NP), Scene, _, Tokens, Facts) :-
    (   kind_objects(Scene, NP, Ids)
    ->  findall(F, ( member(Id, Ids), where_fact(Scene, Id, F) ), Facts),
        (   Ids = [Id]
        ->  phrase(where_sentence(Scene, Id), Tokens)
        ;   kind_plural(NP, Plural), length(Ids, N),
            phrase(( [there, are], number_words(N), Plural, [':'],
                     where_many(Scene, Ids) ), Tokens)
        )
    ;   missing(NP, Tokens), Facts = []
    ).

% -- facing -------------------------------------------------------------------------------
answer(facing(NP), Scene, _, Tokens, Facts) :-
    (   kind_objects(Scene, NP, Ids)
    ->  findall(is_oriented(A, Id, D), ( member(Id, Ids), is_oriented(Scene, A, Id, D) ), Facts),
        phrase(facing_sentences(Scene, Ids), Tokens)
    ;   missing(NP, Tokens), Facts = []
    ).

% -- what / which ------------------------------------------------------------------------
answer(what_is(Kind, Condition), Scene, _, Tokens, Facts) :-
    (   \+ kind_objects(Scene, Kind, _) -> missing(Kind, Tokens), Facts = []
    ;   condition_missing(Scene, Condition, Tokens) -> Facts = []
    ;   kind_objects(Scene, Kind, Candidates),
        condition_refs(Scene, Condition, Refs),
        answer_what(Scene, Kind, Candidates, Condition, Refs, Tokens, Facts)
    ).

% -- superlatives -------------------------------------------------------------------------
answer(superlative(Kind, Measure), Scene, _, Tokens, Facts) :-
    (   \+ kind_objects(Scene, Kind, _) -> missing(Kind, Tokens), Facts = []
    ;   Measure = closest_to(NP), \+ kind_objects(Scene, NP, _) -> missing(NP, Tokens), Facts = []
    ;   kind_objects(Scene, Kind, Candidates0),
        (   Measure = closest_to(NP)
        ->  kind_objects(Scene, NP, [Ref|_]), exclude(==(Ref), Candidates0, Candidates)
        ;   Ref = none, Candidates = Candidates0
        ),
        (   Candidates == []
        ->  kind_plural(Kind, Plural), phrase(( [there, are, no, other], Plural ), Ws),
            append(Ws, ['.'], Tokens), Facts = []
        ;   findall(V-O, ( member(O, Candidates), measure_value(Scene, Measure, Ref, O, V) ), VOs),
            keysort(VOs, Sorted),
            ( measure_order(Measure, min) -> Sorted = [_-Best|_] ; last(Sorted, _-Best) ),
            superlative_facts(Scene, Measure, Best, Facts),
            kind_noun(Kind, Noun),
            phrase(( the_name(Scene, Best), [is, the], measure_words(Measure, Scene, Noun), [':', it, is],
                     where_short(Scene, Best), ['.'] ), Tokens)
        )
    ).

% -- yes-no -------------------------------------------------------------------------------
answer(exists(Kind, Condition), Scene, _, Tokens, Facts) :-
    (   \+ kind_objects(Scene, Kind, _) -> missing(Kind, T0), no_prefix(T0, Tokens), Facts = []
    ;   condition_missing(Scene, Condition, T0) -> no_prefix(T0, Tokens), Facts = []
    ;   kind_objects(Scene, Kind, Candidates),
        condition_refs(Scene, Condition, Refs),
        matching(Scene, Candidates, Condition, Refs, Xs, Facts0),
        (   Xs == []
        ->  Facts = Facts0, kind_noun(Kind, Noun),
            phrase(( [no, ',', there, is, no], Noun, condition_words(Scene, Condition, Refs), ['.'] ), Tokens)
        ;   Condition == none
        ->  findall(is_categorized(X, C), ( member(X, Xs), is_categorized(Scene, X, C) ), Facts),
            length(Xs, N),
            (   N =:= 1
            ->  Xs = [X], phrase(( [yes, ',', there, is], a_name(Scene, X), where_short(Scene, X), ['.'] ), Tokens)
            ;   kind_plural(Kind, Plural),
                phrase(( [yes, ',', there, are], number_words(N), Plural, [':'], a_names(Scene, Xs), ['.'] ),
                       Tokens)
            )
        ;   Facts = Facts0,
            phrase(( [yes, ','], names(Scene, Xs), be_for(Xs), condition_words(Scene, Condition, Refs), ['.'] ),
                   Tokens)
        )
    ).
answer(is(NP, Condition), Scene, _, Tokens, Facts) :-
    (   \+ kind_objects(Scene, NP, _) -> missing(NP, Tokens), Facts = []
    ;   condition_missing(Scene, Condition, Tokens) -> Facts = []
    ;   kind_objects(Scene, NP, Xs),
        condition_refs(Scene, Condition, Refs),
        matching(Scene, Xs, Condition, Refs, Yes, Facts0),
        (   Yes \== [], plural_np(NP), length(Yes, NY), length(Xs, NX), NY < NX
        ->  Facts = Facts0,       % "are the chairs on the left?" of two chairs, one on the left
            phrase(( [no, ',', only], names(Scene, Yes), be_for(Yes), condition_words(Scene, Condition, Refs), ['.'] ),
                   Tokens)
        ;   Yes \== []
        ->  Facts = Facts0,
            phrase(( [yes, ','], names(Scene, Yes), be_for(Yes), condition_words(Scene, Condition, Refs), ['.'] ),
                   Tokens)
        ;   Condition = rel(Label, _), Label \== close, Refs = [Y|_], Xs = [X|_], X \== Y,
            far_relation(Scene, Y, X, Label)
        ->  Facts = [],
            phrase(( [yes, ','], the_name(Scene, X), [is], relation_words(Label), the_name(Scene, Y),
                     ['(', though, not, close, to, it, ')', '.'] ), Tokens)
        ;   Xs = [X|_],
            actual_condition(Scene, X, Condition, Refs, Tokens, Facts)
        )
    ).

%   far_relation(+Scene, +Ref, +X, ?Label): X is at Label of Ref although the two are not close
%   objects: the sectors of relative_location/4 (the intrinsic frame of an oriented Ref, else
%   the observer's) over any distance, for a yes-no question about two objects far apart.
far_relation(Scene, Ref, X, Label) :-
    Scene = scene(_, Objects, _),
    memberchk(object(Ref, _, c(XR,_,ZR), _, Facing), Objects),
    memberchk(object(X, _, c(XO,_,ZO), _, _), Objects),
    VX is XO - XR, VZ is ZO - ZR,
    (   Facing = f(FX,_,FZ)
    ->  Ahead is VX*FX + VZ*FZ, Leftward is VX*(-FZ) + VZ*FX
    ;   Range is sqrt(XR*XR + ZR*ZR), Range > 0,
        DX is XR / Range, DZ is ZR / Range,
        Ahead is -(VX*DX + VZ*DZ), Leftward is VX*(-DZ) + VZ*DX
    ),
    direction_label(Scene, Ahead, Leftward, Label).
answer(is_facing(NP, Direction), Scene, _, Tokens, Facts) :-
    (   kind_objects(Scene, NP, Xs)
    ->  findall(X, ( member(X, Xs), is_oriented(Scene, yes, X, S), sector_towards(S, Direction) ), Yes),
        (   Yes = [X|_]
        ->  is_oriented(Scene, yes, X, Sector), Facts = [is_oriented(yes, X, Sector)],
            phrase(( [yes, ','], the_name(Scene, X), [faces], sector_words(Sector), ['.'] ), Tokens)
        ;   Xs = [X|_],
            is_oriented(Scene, A, X, Sector), Facts = [is_oriented(A, X, Sector)],
            (   A == yes
            ->  phrase(( [no, ','], the_name(Scene, X), [faces], sector_words(Sector), ['.'] ), Tokens)
            ;   phrase(( [no, ','], the_name(Scene, X), [has, no, front, ':', it, does, not, face, any, way, '.'] ),
                       Tokens)
            )
        )
    ;   missing(NP, T0), no_prefix(T0, Tokens), Facts = []
    ).

answer(which_of(NP, C1, C2), Scene, _, Tokens, Facts) :-
    (   \+ kind_objects(Scene, NP, _) -> missing(NP, Tokens), Facts = []
    ;   kind_objects(Scene, NP, [X|_]),
        (   member(C, [C1, C2]), \+ condition_missing(Scene, C, _),
            condition_refs(Scene, C, Refs), once(holds(Scene, C, Refs, X, F))
        ->  flatten_facts([F], Facts),
            phrase(( the_name(Scene, X), [is], condition_words(Scene, C, Refs), ['.'] ), Tokens)
        ;   condition_refs(Scene, C1, Refs),
            actual_condition(Scene, X, C1, Refs, [no, ','|Tokens], Facts)
        )
    ).

% -- comparisons, distances, facing ------------------------------------------------------
answer(compare(M, A, B), Scene, _, Tokens, Facts) :-
    (   \+ kind_objects(Scene, A, _) -> missing(A, Tokens), Facts = []
    ;   \+ kind_objects(Scene, B, _) -> missing(B, Tokens), Facts = []
    ;   kind_objects(Scene, A, [X|_]), kind_objects(Scene, B, [Y|_]),
        compared(Scene, M, X, Y, More, Less, Facts),
        phrase(( the_name(Scene, More), [is], comparative_words(M), the_name(Scene, Less), ['.'] ), Tokens)
    ).
answer(is_more(M, A, B), Scene, _, Tokens, Facts) :-
    (   \+ kind_objects(Scene, A, _) -> missing(A, Tokens), Facts = []
    ;   \+ kind_objects(Scene, B, _) -> missing(B, Tokens), Facts = []
    ;   kind_objects(Scene, A, [X|_]), kind_objects(Scene, B, [Y|_]),
        compared(Scene, M, X, Y, More, Less, Facts),
        ( More == X -> Yes = yes ; Yes = no ),
        phrase(( [Yes, ','], the_name(Scene, More), [is], comparative_words(M), the_name(Scene, Less), ['.'] ),
               Tokens)
    ).
answer(how_far(NP, Other), Scene, _, Tokens, Facts) :-
    (   \+ kind_objects(Scene, NP, _) -> missing(NP, Tokens), Facts = []
    ;   Other \== none, \+ kind_objects(Scene, Other, _) -> missing(Other, Tokens), Facts = []
    ;   kind_objects(Scene, NP, Xs),
        (   Other == none
        ->  findall(observer_range(X, R), ( member(X, Xs), observer_range(Scene, X, R0), R is round(R0*10)/10 ), Facts),
            phrase(far_sentences(Scene, Facts), Tokens)
        ;   kind_objects(Scene, Other, [Y|_]), Xs = [X|_],
            measure_value(Scene, closest_to(_), Y, X, D0), D is round(D0*10)/10,
            ( close_object(Scene, X, Y) -> Close = [',', so, they, are, close] ; Close = [] ),
            Facts = [floor_distance(X, Y, D)],
            format(atom(DA), '~1f', [D]),
            phrase(( the_name(Scene, X), [is, DA, m, from], the_name(Scene, Y), Close, ['.'] ), Tokens)
        )
    ).
answer(what_faces(Kind, D), Scene, _, Tokens, Facts) :-
    (   \+ kind_objects(Scene, Kind, _) -> missing(Kind, Tokens), Facts = []
    ;   kind_objects(Scene, Kind, Xs),
        findall(X-is_oriented(yes, X, S), ( member(X, Xs), is_oriented(Scene, yes, X, S), sector_towards(S, D) ), XFs),
        pairs_keys_values(XFs, Ys, Facts),
        (   Ys == []
        ->  nothing_is(Kind, Ws0), phrase(( Ws0, [facing], direction_words(D), ['.'] ), Tokens)
        ;   phrase(( names(Scene, Ys), be_for(Ys), [facing], direction_words(D), ['.'] ), Tokens)
        )
    ).

compared(Scene, M, X, Y, More, Less, [F1, F2]) :-
    measure_value(Scene, M, none, X, VX), measure_value(Scene, M, none, Y, VY),
    superlative_fact(M, X, VX, F1), superlative_fact(M, Y, VY, F2),
    (   measure_order(M, max) -> ( VX >= VY -> More = X, Less = Y ; More = Y, Less = X )
    ;   ( VX =< VY -> More = X, Less = Y ; More = Y, Less = X )
    ).
superlative_fact(M, O, V0, F) :-
    V is round(V0 * 100) / 100,
    ( memberchk(M, [closest, farthest]) -> F = observer_range(O, V) ; F = object_volume(O, V) ).

comparative_words(biggest) --> [bigger, than].
comparative_words(smallest) --> [smaller, than].
comparative_words(closest) --> [closer, to, you, than].
comparative_words(farthest) --> [farther, from, you, than].

direction_words(front) --> [towards, you].
direction_words(back) --> [away, from, you].
direction_words(left) --> [to, your, left].
direction_words(right) --> [to, your, right].

far_sentences(_, []) --> [].
far_sentences(Scene, [observer_range(X, R)|Fs]) -->
    { format(atom(RA), '~1f', [R]), distance_wrt_observer(Scene, X, D) },
    the_name(Scene, X), [is, about, RA, m, from, you, '('], distance_phrase(D), [')', '.'],
    far_sentences(Scene, Fs).

answer(relative(NP, Other), Scene, _, Tokens, Facts) :-
    (   \+ kind_objects(Scene, NP, _) -> missing(NP, Tokens), Facts = []
    ;   \+ kind_objects(Scene, Other, _) -> missing(Other, Tokens), Facts = []
    ;   kind_objects(Scene, NP, [X|_]), kind_objects(Scene, Other, Ys),
        exclude(==(X), Ys, [Y|_]),
        (   relation_fact(Scene, Y, X, Label, F)
        ->  Facts = [F],
            phrase(( the_name(Scene, X), [is], relation_words(Label), the_name(Scene, Y), ['.'] ), Tokens)
        ;   far_relation(Scene, Y, X, Label)
        ->  Facts = [],
            phrase(( the_name(Scene, X), [is], relation_words(Label), the_name(Scene, Y),
                     ['(', though, not, close, to, it, ')', '.'] ), Tokens)
        )
    ).
answer(count_is(Cmp, N, Kind, Condition), Scene, ScenePairs, Tokens, Facts) :-
    answer(how_many(Kind, Condition), Scene, ScenePairs, Tokens0, Facts),
    (   kind_objects(Scene, Kind, Candidates), \+ condition_missing(Scene, Condition, _)
    ->  condition_refs(Scene, Condition, Refs),
        matching(Scene, Candidates, Condition, Refs, Xs, _), length(Xs, Count)
    ;   Count = 0
    ),
    (   count_holds(Cmp, Count, N) -> Yes = yes ; Yes = no ),
    Tokens = [Yes, ','|Tokens0].
answer(still_there(NP, Span), Scene, ScenePairs, Tokens, Facts) :-
    span_scenes(Span, Scene, ScenePairs, Before, After),
    (   kind_objects(After, NP, [B|_])
    ->  findall(F, where_fact(After, B, F), Facts0), include(observer_fact, Facts0, Facts),
        phrase(( [yes, ','], the_name(After, B), [is, still, here, ':', it, is], where_short(After, B), ['.'] ), Tokens)
    ;   kind_objects(Before, NP, [A|_])
    ->  Facts = [disappeared(A)],
        phrase(( [no, ','], the_name(Before, A), [is, gone, '(', it, was], where_short(Before, A), [')', '.'] ), Tokens)
    ;   missing(NP, T0), no_prefix(T0, Tokens), Facts = []
    ).
answer(was_facing(NP, Span), Scene, ScenePairs, Tokens, Facts) :-
    span_scenes(Span, Scene, ScenePairs, Before, After),
    Before = scene(IdA, _, _),
    (   kind_objects(Before, NP, [A|_])
    ->  is_oriented(Before, Oriented, A, Sector), Facts = [is_oriented(Oriented, A, Sector)],
        scene_correspondence(Before, After, Pairs),
        (   memberchk(A-B, Pairs), is_oriented(After, _, B, Now) -> true ; Now = gone ),
        phrase(( the_name(Before, A), facing_then(Sector), [in, scene, IdA], now_facing(Now), ['.'] ), Tokens)
    ;   arg(1, NP, Words), singular_words(Words, Noun), Facts = [],
        append([[there, was, no], Noun, [in, scene, IdA, '.']], Tokens)
    ).
answer(how_many_changed(Change, Span), Scene, ScenePairs, Tokens, Facts) :-
    span_scenes(Span, Scene, ScenePairs, Before, After),
    scene_changes(Before, After, Changes0),
    include(change_kind(Change), Changes0, Facts),
    length(Facts, N),
    (   N =:= 0
    ->  phrase(nothing_changed(Change), Tokens)
    ;   maplist(change_seen_as(Change), Facts, Seen),
        ( N =:= 1 -> Objects = [object] ; Objects = [objects] ),
        phrase(( number_words(N), Objects, [':'], change_sentences(Before, After, Seen) ), Tokens)
    ).

change_verb(moved) --> [moved].
change_verb(turned) --> [turned].
change_verb(changed) --> [changed].
change_base(moved) --> [move].
change_base(turned) --> [turn].
change_base(changed) --> [change].

observer_fact(location_wrt_observer(_, _)).
observer_fact(distance_wrt_observer(_, _)).

count_holds(exactly, Count, N) :- Count =:= N.
count_holds(more, Count, N) :- Count > N.
count_holds(at_least, Count, N) :- Count >= N.

now_facing(gone) --> !, [';', it, is, gone, now].
now_facing(S) --> [';', it, now], facing_now(S).

answer(faces_object(NP, Other), Scene, _, Tokens, Facts) :-
    (   \+ kind_objects(Scene, NP, _) -> missing(NP, T0), no_prefix(T0, Tokens), Facts = []
    ;   \+ kind_objects(Scene, Other, _) -> missing(Other, T0), no_prefix(T0, Tokens), Facts = []
    ;   kind_objects(Scene, NP, [X|_]), kind_objects(Scene, Other, Ys), exclude(==(X), Ys, [Y|_]),
        (   \+ is_oriented(Scene, yes, X, _)
        ->  Facts = [is_oriented(no, X, none)],
            phrase(( [no, ','], the_name(Scene, X), [has, no, front, '.'] ), Tokens)
        ;   (   location_wrt_close_object(Scene, X, Y, centre) -> Facts = [location_wrt_close_object(X, Y, centre)]
            ;   far_relation(Scene, X, Y, centre) -> Facts = []
            )
        ->  phrase(( [yes, ','], the_name(Scene, X), [faces], the_name(Scene, Y), ['.'] ), Tokens)
        ;   is_oriented(Scene, yes, X, Sector), Facts = [is_oriented(yes, X, Sector)],
            phrase(( [no, ','], the_name(Scene, X), [faces], sector_words(Sector), ['.'] ), Tokens)
        )
    ).

% -- how many -----------------------------------------------------------------------------
answer(how_many(Kind, Condition), Scene, _, Tokens, Facts) :-
    (   condition_missing(Scene, Condition, Tokens) -> Facts = []
    ;   (   kind_objects(Scene, Kind, Candidates)
        ->  condition_refs(Scene, Condition, Refs),
            matching(Scene, Candidates, Condition, Refs, Xs, Facts0)
        ;   Xs = [], Facts0 = [], Refs = []
        ),
        length(Xs, N),
        findall(is_categorized(X, C), ( member(X, Xs), is_categorized(Scene, X, C) ), Cats),
        exclude(=(is_object(_)), Facts0, Facts1),
        append(Cats, Facts1, Facts),
        (   N =:= 0
        ->  kind_plural(Kind, Plural),
            phrase(( [there, are, no], Plural, condition_words(Scene, Condition, Refs), ['.'] ), Tokens)
        ;   N =:= 1
        ->  kind_noun(Kind, Noun),
            phrase(( [there, is, one], Noun, condition_words(Scene, Condition, Refs),
                     listed(Scene, Kind, Xs), ['.'] ), Tokens)
        ;   kind_plural(Kind, Plural),
            phrase(( [there, are], number_words(N), Plural, condition_words(Scene, Condition, Refs),
                     listed(Scene, Kind, Xs), ['.'] ), Tokens)
        )
    ).

% -- changes over time --------------------------------------------------------------------
answer(changes(Change, Span), Scene, ScenePairs, Tokens, Facts) :-
    span_scenes(Span, Scene, ScenePairs, Before, After),
    scene_changes(Before, After, Changes0),
    include(change_kind(Change), Changes0, Facts),
    (   Facts == []
    ->  phrase(nothing_changed(Change), Tokens)
    ;   maplist(change_seen_as(Change), Facts, Seen),
        phrase(change_sentences(Before, After, Seen), Tokens)
    ).
answer(any_change(Change, Span), Scene, ScenePairs, Tokens, Facts) :-
    span_scenes(Span, Scene, ScenePairs, Before, After),
    scene_changes(Before, After, Changes0),
    include(change_kind(Change), Changes0, Facts),
    (   Facts == []
    ->  phrase(( [no, ','], nothing_changed(Change) ), Tokens)
    ;   maplist(change_seen_as(Change), Facts, Seen),
        phrase(( [yes, ','], change_sentences(Before, After, Seen) ), Tokens)
    ).
answer(did_change(Change, NP, Span), Scene, ScenePairs, Tokens, Facts) :-
    span_scenes(Span, Scene, ScenePairs, Before, After),
    (   \+ kind_objects(Before, NP, _), \+ kind_objects(After, NP, _)
    ->  missing(NP, Tokens), Facts = []
    ;   scene_changes(Before, After, Changes0),
        ( kind_objects(Before, NP, As) -> true ; As = [] ),
        ( kind_objects(After, NP, Bs) -> true ; Bs = [] ),
        include(change_of(As, Bs), Changes0, Mine),
        include(object_change_kind(Change), Mine, Facts),
        (   Facts \== [], forall(member(F, Facts), new_object(F, As))
        ->  Facts = [F|_], ( F = appeared(B) ; F = replaced(_, B) ), !,
            phrase(( [no, ','], the_name(After, B), [is, new, ':', it, is], where_short(After, B), ['.'] ), Tokens)
        ;   Facts \== []
        ->  phrase(( [yes, ','], change_sentences(Before, After, Facts) ), Tokens)
        ;   Bs = [B|_]
        ->  phrase(( [no, ','], the_name(After, B), unchanged(Change), where_short(After, B), ['.'] ), Tokens)
        ;   As = [A|_],
            phrase(( [no, ','], the_name(Before, A), [is, not, in, the, later, scene, '.'] ), Tokens)
        )
    ).
answer(stayed(NP, Span), Scene, ScenePairs, Tokens, Facts) :-
    answer(did_change(moved, NP, Span), Scene, ScenePairs, Tokens0, Facts),
    (   Tokens0 = [yes, ','|Rest] -> Tokens = [no, ','|Rest]
    ;   Tokens0 = [no, ','|Rest] -> Tokens = [yes, ','|Rest]
    ;   Tokens = Tokens0
    ).
answer(moved_to(NP, Span), Scene, ScenePairs, Tokens, Facts) :-
    answer(did_change(moved, NP, Span), Scene, ScenePairs, Tokens0, Facts),
    (   Tokens0 = [yes, ','|Tokens] -> true
    ;   Tokens0 = [no, ','|Tokens] -> true
    ;   Tokens = Tokens0
    ).
%   The last pair of consecutive stored scenes (up to the one asked about) in which the
%   object changed.
answer(when_changed(Change, NP), Scene, ScenePairs, Tokens, Facts) :-
    current_scene(Scene, ScenePairs, Current),
    Current = scene(IdNow, _, _),
    (   append(UpTo, [IdNow-_|_], ScenePairs) -> append(UpTo, [IdNow-Current], History)
    ;   History = ScenePairs
    ),
    findall(IdA-IdB-C,
            ( append(_, [IdA-A, IdB-B|_], History),
              ( kind_objects(A, NP, As) -> true ; As = [] ),
              ( kind_objects(B, NP, Bs) -> true ; Bs = [] ),
              ( As \== [] ; Bs \== [] ),
              scene_changes(A, B, Cs), member(C, Cs), change_of(As, Bs, C),
              object_change_kind(Change, C) ),
            Hits),
    (   last(Hits, IdA-IdB-C)
    ->  Facts = [in_scene(IdB, C)],
        arg(1, NP, Words), singular_words(Words, Noun),
        phrase(( [the], Noun, [last], change_verb(Change), [between, scene, IdA, and, scene, IdB, '.'] ), Tokens)
    ;   \+ ( member(_-S, History), kind_objects(S, NP, _) )
    ->  missing(NP, Tokens), Facts = []
    ;   arg(1, NP, Words), singular_words(Words, Noun), Facts = [],
        phrase(( [the], Noun, [did, not], change_base(Change), [in, any, of, the, stored, scenes, '.'] ), Tokens)
    ).
answer(same(Span), Scene, ScenePairs, Tokens, Facts) :-
    answer(any_change(changed, Span), Scene, ScenePairs, Tokens0, Facts),
    (   Tokens0 = [yes, ','|Rest] -> Tokens = [no, ','|Rest]
    ;   Tokens0 = [no, ','|Rest] -> Tokens = [yes, ','|Rest]
    ).
answer(was_where(NP, Span), Scene, ScenePairs, Tokens, Facts) :-
    span_scenes(Span, Scene, ScenePairs, Before, After),
    Before = scene(IdA, _, _),
    (   kind_objects(Before, NP, As)
    ->  scene_correspondence(Before, After, Pairs),
        findall(F, ( member(A, As), ( location_wrt_observer(Before, A, L), F = location_wrt_observer(A, L)
                                    ; distance_wrt_observer(Before, A, D), F = distance_wrt_observer(A, D) ) ),
                Facts),
        phrase(was_sentences(Before, After, Pairs, As, IdA), Tokens)
    ;   arg(1, NP, Words), singular_words(Words, Noun), Facts = [],
        append([[there, was, no], Noun, [in, scene, IdA, '.']], Tokens)
    ).
%   How to put the room back: the tidy steps of diff.pl (ordered, anchored, checked), the same
%   instructions as GET /diff; a kind keeps the steps of its objects in either scene.
answer(tidy(Which, Span), Scene, ScenePairs, Tokens, Plan) :-
    span_scenes(Span, Scene, ScenePairs, Before, After),
    tidy_steps(Before, After, [], Steps0, _Unrestored),
    (   Which == all -> Steps = Steps0
    ;   ( kind_objects(Before, Which, As) -> true ; As = [] ),
        ( kind_objects(After, Which, Bs0) -> true ; Bs0 = [] ),
        scene_correspondence(Before, After, Pairs),
        findall(B, ( member(A, As), memberchk(A-B, Pairs) ), Counterparts),
        append([As, Bs0, Counterparts], Objects),
        include(step_of(Objects), Steps0, Steps)
    ),
    maplist(step_term, Steps, Plan),
    Before = scene(IdA, _, _), After = scene(IdB, _, _),
    (   Steps == []
    ->  (   Which == all
        ->  Tokens = [nothing, to, do, ':', scene, IdB, already, looks, like, scene, IdA, '.']
        ;   arg(1, Which, Words), singular_words(Words, Noun),
            append([[nothing, to, do, ':', the], Noun, [is, where, it, was, in, scene, IdA, '.']], Tokens)
        )
    ;   phrase(step_sentences(Steps), Tokens)
    ).
answer(history(np(XWords), Condition), _, ScenePairs, Tokens, Facts) :-
    history_hits(ScenePairs, XWords, Condition, Hits, Words),
    history_facts(Hits, Facts),
    singular_words(XWords, X),
    phrase(( [the], X, [was], Words, history_scenes(ScenePairs, Hits), ['.'] ), Tokens).
answer(last_seen(NP, none), _, ScenePairs, Tokens, Facts) :-
    !,
    findall(Id-S, ( member(Id-S, ScenePairs), kind_objects(S, NP, _) ), Seen),
    (   last(Seen, Id-S)
    ->  kind_objects(S, NP, [X|_]),
        Facts = [in_scene(Id, is_categorized(X, C))], is_categorized(S, X, C),
        phrase(( the_name(S, X), [was, last, seen, in, scene, Id, '(', it, was], where_short(S, X), [')', '.'] ),
               Tokens)
    ;   arg(1, NP, Words), singular_words(Words, Noun), Facts = [],
        phrase(( [no], Noun, [is, in, any, of, the, stored, scenes, '.'] ), Tokens)
    ).
answer(last_seen(np(XWords), Condition), _, ScenePairs, Tokens, Facts) :-
    history_hits(ScenePairs, XWords, Condition, Hits, Words),
    singular_words(XWords, X),
    (   last(Hits, Id-W)
    ->  Facts = [in_scene(Id, W)],
        phrase(( [the], X, [was, last], Words, [in, scene, Id, '.'] ), Tokens)
    ;   Facts = [],
        phrase(( [the], X, [was, never], Words, history_scenes(ScenePairs, []), ['.'] ), Tokens)
    ).

		 /*******************************
		 *          CONDITIONS          *
		 *******************************/

%   condition_missing(+Scene, +Condition, -Tokens): a reference object the scene lacks.
condition_missing(Scene, rel(_, NP), Tokens) :- \+ kind_objects(Scene, NP, _), missing(NP, Tokens).
condition_missing(Scene, between(A, B), Tokens) :-
    (   \+ kind_objects(Scene, A, _) -> missing(A, Tokens)
    ;   \+ kind_objects(Scene, B, _) -> missing(B, Tokens)
    ).
condition_missing(Scene, place(Labels), _) :-
    \+ maplist(scene_label(Scene), Labels),
    atomic_list_concat(Labels, ' ', W),
    question_error("unknown place '~w' (not a location or distance label of the scene)", [W]).

scene_label(Scene, Label) :-
    scene_param(Scene, location_labels, Ls), scene_param(Scene, distance_labels, Ds),
    ( memberchk(Label, Ls) ; memberchk(Label, Ds) ), !.

%   condition_refs(+Scene, +Condition, -Refs): the reference objects of a condition.
condition_refs(Scene, rel(_, NP), Refs) :- !, kind_objects(Scene, NP, Refs).
condition_refs(Scene, between(A, B), As-Bs) :- !, kind_objects(Scene, A, As), kind_objects(Scene, B, Bs).
condition_refs(_, _, []).

%   holds(+Scene, +Condition, +Refs, +X, -Fact): X satisfies Condition.
holds(_, none, _, X, is_object(X)).
holds(Scene, place(Labels), _, X, Fact) :-
    place_facts(Scene, Labels, X, Facts),
    ( Facts = [Fact] -> true ; Fact = Facts ).
holds(Scene, rel(close, _), Refs, X, close_object(R, X)) :-
    member(R, Refs), R \== X, close_object(Scene, R, X).
holds(Scene, rel(Label, _), Refs, X, Fact) :-
    Label \== close,
    member(R, Refs), R \== X, relation_fact(Scene, R, X, Label, Fact).
holds(Scene, between(_, _), As-Bs, X, in_between(X, A, B)) :-
    member(A, As), member(B, Bs), A \== B,
    ( in_between(Scene, X, A, B) ; in_between(Scene, X, B, A) ).

place_facts(Scene, Labels, X, Facts) :-
    maplist(place_fact(Scene, X), Labels, Facts).
place_fact(Scene, X, Label, location_wrt_observer(X, Label)) :-
    scene_param(Scene, location_labels, Ls), memberchk(Label, Ls), !,
    location_wrt_observer(Scene, X, Label).
place_fact(Scene, X, Label, distance_wrt_observer(X, Label)) :-
    distance_wrt_observer(Scene, X, Label).

matching(Scene, Candidates, Condition, Refs, Xs, Facts) :-
    findall(X-F, ( member(X, Candidates), once(holds(Scene, Condition, Refs, X, F)) ), XFs),
    pairs_keys_values(XFs, Xs, Facts0),
    flatten_facts(Facts0, Facts).

flatten_facts(Fs0, Fs) :-
    foldl([F, A0, A]>>( is_list(F) -> append(A0, F, A) ; append(A0, [F], A) ), Fs0, [], Fs).

%   relation_fact(+Scene, +Ref, ?Other, ?Label, -Fact): Other is at Label of Ref.
relation_fact(Scene, Ref, Other, Label, Fact) :-
    relative_location(Scene, Ref, Other, Label),
    (   is_oriented(Scene, yes, Ref, _)
    ->  Fact = location_wrt_close_object(Ref, Other, Label)
    ;   Fact = deictic_location(Ref, Other, Label)
    ).

condition_words(_, none, _) --> [].
condition_words(_, place(Labels), _) --> place_label_words(Labels).
condition_words(Scene, rel(Label, _), [R|_]) --> relation_words(Label), the_name(Scene, R).
condition_words(Scene, between(_, _), [A|_]-[B|_]) --> [between], the_name(Scene, A), [and], the_name(Scene, B).

place_label_words([L]) --> !, label_phrase(L).
place_label_words([L, D]) --> label_phrase(L), [','], label_phrase(D).
label_phrase(L) --> { memberchk(L, [foreground, background]) }, !, distance_phrase(L).
label_phrase(L) --> { atom_concat(_, ground, L) }, !, distance_phrase(L).
label_phrase(L) --> location_phrase(L).

relation_words(left) --> [to, the, left, of].
relation_words(right) --> [to, the, right, of].
relation_words(centre) --> [in, front, of].
relation_words(behind) --> [behind].
relation_words(close) --> [near].

answer_what(Scene, Kind, Candidates, Condition, Refs, Tokens, Facts) :-
    (   Condition = rel(Label, _), Label \== close, Refs = [Ref], is_oriented(Scene, yes, Ref, _)
    ->  exclude(==(Ref), Candidates, Cs),
        matching(Scene, Cs, Condition, Refs, Xs, Facts),
        (   Xs == []
        ->  nothing_is(Kind, Ws0), phrase(( Ws0, relation_words(Label), the_name(Scene, Ref), ['.'] ), Tokens)
        ;   phrase(( the_name(Scene, Ref), [has], names(Scene, Xs), intrinsic_words(Label), ['.'] ), Tokens)
        )
    ;   matching(Scene, Candidates, Condition, Refs, Xs0, Facts),
        (   Condition = rel(_, _) -> subtract(Xs0, Refs, Xs) ; Xs = Xs0 ),
        (   Xs == []
        ->  nothing_is(Kind, Ws0), phrase(( Ws0, condition_words(Scene, Condition, Refs), ['.'] ), Tokens)
        ;   Condition = rel(Label, _), Label \== close
        ->  phrase(( names(Scene, Xs), be_for(Xs), condition_words(Scene, Condition, Refs),
                     [',', as, seen, by, the, observer, '.'] ), Tokens)
        ;   phrase(( names(Scene, Xs), be_for(Xs), condition_words(Scene, Condition, Refs), ['.'] ), Tokens)
        )
    ).

nothing_is(thing, [nothing, is]).
nothing_is(NP, Ws) :- arg(1, NP, Words), singular_words(Words, Noun), append([[no], Noun, [is]], Ws).

% The paper's <IntrinsicLoc> (section 5.2).
intrinsic_words(left) --> [on, its, left].
intrinsic_words(right) --> [on, its, right].
intrinsic_words(centre) --> [in, front, of, it].
intrinsic_words(behind) --> [behind, it].

%   actual_condition: the "No, ..." of a yes-no question, saying what is true instead.
actual_condition(Scene, X, place(Labels), _, Tokens, Facts) :-
    findall(F, ( member(L, Labels), place_kind_fact(Scene, X, L, F) ), Facts),
    findall(A, member(location_wrt_observer(_, A), Facts), As),
    findall(D, member(distance_wrt_observer(_, D), Facts), Ds),
    append(As, Ds, Actual),
    phrase(( [no, ','], the_name(Scene, X), [is], place_label_words(Actual), ['.'] ), Tokens).
actual_condition(Scene, X, rel(close, _), [Y|_], Tokens, []) :-
    phrase(( [no, ','], the_name(Scene, X), [is, not, near], the_name(Scene, Y), ['.'] ), Tokens).
actual_condition(Scene, X, rel(_, _), Ys, Tokens, [F]) :-
    member(Y, Ys), Y \== X, relation_fact(Scene, Y, X, Other, F), !,
    phrase(( [no, ','], the_name(Scene, X), [is], relation_words(Other), the_name(Scene, Y), ['.'] ), Tokens).
actual_condition(Scene, X, rel(_, _), [Y|_], Tokens, []) :-
    phrase(( [no, ','], the_name(Scene, X), [is, not, close, to], the_name(Scene, Y), ['.'] ), Tokens).
actual_condition(Scene, X, between(_, _), [A|_]-[B|_], Tokens, []) :-
    phrase(( [no, ','], the_name(Scene, X), [is, not, between], the_name(Scene, A), [and],
             the_name(Scene, B), ['.'] ), Tokens).

place_kind_fact(Scene, X, L, location_wrt_observer(X, A)) :-
    scene_param(Scene, location_labels, Ls), memberchk(L, Ls), !,
    location_wrt_observer(Scene, X, A).
place_kind_fact(Scene, X, _, distance_wrt_observer(X, D)) :-
    distance_wrt_observer(Scene, X, D).

% "There are two chairs: an armchair and an office chair." (for a kind, not for a category)
listed(Scene, Kind, Xs) -->
    (   { Kind == thing ; Kind = np(W), resolve_kind([Scene], W, K), atom(K),
          \+ ( member(X, Xs), is_categorized(Scene, X, K) ) }
    ->  [':'], a_names(Scene, Xs)
    ;   []
    ).

		 /*******************************
		 *       WHERE AND FACING       *
		 *******************************/

where_fact(Scene, Id, location_wrt_observer(Id, L)) :- location_wrt_observer(Scene, Id, L).
where_fact(Scene, Id, distance_wrt_observer(Id, D)) :- distance_wrt_observer(Scene, Id, D).
where_fact(Scene, Id, is_oriented(A, Id, Dir)) :- is_oriented(Scene, A, Id, Dir).
where_fact(Scene, Id, location_wrt_close_object(R, Id, L)) :- location_wrt_close_object(Scene, R, Id, L).

where_sentence(Scene, Id) -->
    the_name(Scene, Id), [is], where_details(Scene, Id), ['.'].

where_many(Scene, [Id]) --> !, a_name(Scene, Id), [is], where_details(Scene, Id), ['.'].
where_many(Scene, [Id|Ids]) -->
    a_name(Scene, Id), [is], where_details(Scene, Id), [';'], where_many(Scene, Ids).

where_details(Scene, Id) -->
    where_short(Scene, Id),
    orientation_words(Scene, Id),
    { findall(intrinsic(R, Label), location_wrt_close_object(Scene, R, Id, Label), Ps) },
    placements(Scene, Ps).

where_short(Scene, Id) -->
    { location_wrt_observer(Scene, Id, L), distance_wrt_observer(Scene, Id, D) },
    location_phrase(L), [','], distance_phrase(D).

orientation_words(Scene, Id) -->
    (   { is_oriented(Scene, yes, Id, Dir) }
    ->  ['(', oriented, to], direction_phrase(Dir), [')']
    ;   []
    ).

placements(_, []) --> [].
placements(Scene, [P|Ps]) --> [','], placement_words(Scene, P), more_placements(Scene, Ps).
more_placements(_, []) --> [].
more_placements(Scene, [P|Ps]) --> [and], placement_words(Scene, P), more_placements(Scene, Ps).
placement_words(Scene, intrinsic(R, Label)) --> relation_words(Label), the_name(Scene, R).

facing_sentences(_, []) --> [].
facing_sentences(Scene, [Id|Ids]) --> facing_sentence(Scene, Id), facing_sentences(Scene, Ids).
facing_sentence(Scene, Id) -->
    (   { is_oriented(Scene, yes, Id, Sector) }
    ->  the_name(Scene, Id), [faces], sector_words(Sector), ['(', oriented, to], direction_phrase(Sector), [')', '.']
    ;   the_name(Scene, Id), [has, no, front, ':', it, does, not, face, any, particular, way, '.']
    ).

%   sector_words(?Sector)//: the paper's eight facing sectors seen from the observer, in words.
sector_words(front) --> [towards, you].
sector_words(back) --> [away, from, you].
sector_words(left) --> [to, your, left].
sector_words(right) --> [to, your, right].
sector_words(front_left) --> [towards, you, and, to, your, left].
sector_words(front_right) --> [towards, you, and, to, your, right].
sector_words(back_left) --> [away, from, you, and, to, your, left].
sector_words(back_right) --> [away, from, you, and, to, your, right].

%   sector_towards(+Sector, +Direction): the sector faces Direction, or half-way to it.
sector_towards(S, S) :- !.
sector_towards(S, D) :- atomic_list_concat(Parts, '_', S), memberchk(D, Parts).

		 /*******************************
		 *          SUPERLATIVES        *
		 *******************************/

measure_order(closest, min).
measure_order(closest_to(_), min).
measure_order(farthest, max).
measure_order(biggest, max).
measure_order(smallest, min).
measure_order(leftmost, min).
measure_order(rightmost, max).

measure_value(Scene, closest, _, O, V) :- observer_range(Scene, O, V).
measure_value(Scene, farthest, _, O, V) :- observer_range(Scene, O, V).
measure_value(Scene, biggest, _, O, V) :- object_volume(Scene, O, V).
measure_value(Scene, smallest, _, O, V) :- object_volume(Scene, O, V).
measure_value(Scene, leftmost, _, O, V) :- object_angle(Scene, O, V).
measure_value(Scene, rightmost, _, O, V) :- object_angle(Scene, O, V).
measure_value(Scene, closest_to(_), Ref, O, V) :-
    Scene = scene(_, Objects, _),
    memberchk(object(Ref, _, c(XR,_,ZR), _, _), Objects),
    memberchk(object(O, _, c(X,_,Z), _, _), Objects),
    V is sqrt((X-XR)**2 + (Z-ZR)**2).

% The angle from the observer's left (0) to the right (180), as the LoRS of section 4.2.
object_angle(scene(_, Objects, _), O, Angle) :-
    memberchk(object(O, _, c(X,_,Z), _, _), Objects),
    Angle is atan2(max(Z, 0.0), -X).

superlative_facts(Scene, closest_to(_), O, [F]) :- !, where_fact(Scene, O, F).
superlative_facts(Scene, Measure, O, [F]) :-
    measure_value(Scene, Measure, none, O, V0), V is round(V0 * 100) / 100,
    (   memberchk(Measure, [closest, farthest]) -> F = observer_range(O, V)
    ;   memberchk(Measure, [biggest, smallest]) -> F = object_volume(O, V)
    ;   location_wrt_observer(Scene, O, L), F = location_wrt_observer(O, L)
    ).

measure_words(closest, _, Noun) --> [closest], Noun, [to, you].
measure_words(farthest, _, Noun) --> [farthest], Noun, [from, you].
measure_words(biggest, _, Noun) --> [biggest], Noun.
measure_words(smallest, _, Noun) --> [smallest], Noun.
measure_words(leftmost, _, Noun) --> Noun, [farthest, to, the, left].
measure_words(rightmost, _, Noun) --> Noun, [farthest, to, the, right].
measure_words(closest_to(NP), Scene, Noun) -->
    { kind_objects(Scene, NP, [Ref|_]) }, [closest], Noun, [to], the_name(Scene, Ref).

		 /*******************************
		 *            CHANGES           *
		 *******************************/

%   span_scenes(+Span, +Scene, +ScenePairs, -Before, -After): the two scenes a question about
%   changes compares.  `latest` is the scene asked about (or the most recent stored one) and
%   the stored scene before it.
span_scenes(between(A, B), _, ScenePairs, Before, After) :- !,
    stored(ScenePairs, A, Before), stored(ScenePairs, B, After).
span_scenes(since(A), Scene, ScenePairs, Before, After) :- !,
    stored(ScenePairs, A, Before),
    current_scene(Scene, ScenePairs, After).
span_scenes(first, Scene, ScenePairs, Before, After) :- !,
    (   ScenePairs = [_-Before|_] -> true ; question_error("no scenes are stored", []) ),
    current_scene(Scene, ScenePairs, After).
span_scenes(latest, Scene, ScenePairs, Before, After) :-
    current_scene(Scene, ScenePairs, After),
    After = scene(IdB, _, _),
    (   append(Earlier, [IdB-_|_], ScenePairs) -> true ; Earlier = ScenePairs ),
    (   last(Earlier, _-Before0), Before0 = scene(IdA, _, _), IdA \== IdB
    ->  Before = Before0
    ;   question_error("there is no earlier stored scene to compare scene ~w with", [IdB])
    ).

current_scene(Scene, ScenePairs, After) :-
    (   Scene = scene(Id, _, _), memberchk(Id-Stored, ScenePairs) -> After = Stored
    ;   Scene = scene(_, _, _) -> After = Scene
    ;   last(ScenePairs, _-Last) -> After = Last
    ;   question_error("no scenes are stored", [])
    ).

stored(ScenePairs, Token, Scene) :-
    (   member(Id-Scene, ScenePairs), downcase_atom(Id, Token)
    ->  true
    ;   pairs_keys(ScenePairs, Ids),
        (   Ids == []
        ->  question_error("unknown scene id '~w' (no scenes are stored)", [Token])
        ;   atomic_list_concat(Ids, ', ', Known),
            question_error("unknown scene id '~w' (known: ~w)", [Token, Known])
        )
    ).

change_kind(changed, _).
change_kind(moved, moved(_, _, _, _)).
change_kind(turned, turned(_, _, _, _)).
change_kind(missing, disappeared(_)).
change_kind(missing, replaced(_, _)).
change_kind(new, appeared(_)).
change_kind(new, replaced(_, _)).
change_kind(replaced, replaced(_, _)).

% "What is gone?" of a replaced object: it is gone; "what is new?": its replacement is new.
change_seen_as(missing, replaced(A, _), disappeared(A)) :- !.
change_seen_as(new, replaced(_, B), appeared(B)) :- !.
change_seen_as(_, C, C).

% "Has the table moved?" of a table that is new: no, it is new.
new_object(appeared(_), _).
new_object(replaced(A, _), As) :- \+ memberchk(A, As).

% "Has the bin moved?" of a bin that is gone: yes, it is gone.
object_change_kind(Change, C) :- change_kind(Change, C), !.
object_change_kind(moved, disappeared(_)).
object_change_kind(moved, replaced(_, _)).

change_of(As, Bs, Change) :-
    (   Change = moved(A, B, _, _) ; Change = turned(A, B, _, _) ; Change = replaced(A, B)
    ;   Change = disappeared(A), B = none ; Change = appeared(B), A = none ),
    ( memberchk(A, As) ; memberchk(B, Bs) ), !.

nothing_changed(changed) --> [nothing, changed, '.'].
nothing_changed(moved) --> [nothing, moved, '.'].
nothing_changed(turned) --> [nothing, turned, '.'].
nothing_changed(missing) --> [nothing, is, missing, '.'].
nothing_changed(new) --> [nothing, is, new, '.'].
nothing_changed(replaced) --> [nothing, was, replaced, '.'].

unchanged(moved) --> [has, not, moved, ':', it, is, still].
unchanged(turned) --> [has, not, turned, ':', it, is, still].
unchanged(changed) --> [has, not, changed, ':', it, is, still].

change_sentences(_, _, []) --> [].
change_sentences(Before, After, [C|Cs]) --> change_sentence(Before, After, C), change_sentences(Before, After, Cs).

change_sentence(Before, After, moved(A, B, Metres, _)) -->
    the_name(Before, A), [moved], metres(Metres), [':', it, is, now], where_short(After, B),
    ['(', it, was], where_short(Before, A), [')', '.'].
change_sentence(Before, _, turned(A, _, From, To)) -->
    the_name(Before, A), [turned, ':', it, now], facing_now(To), ['(', it], facing_then(From), [')', '.'].
change_sentence(Before, _, disappeared(A)) -->
    the_name(Before, A), [is, gone, '(', it, was], where_short(Before, A), [')', '.'].
change_sentence(_, After, appeared(B)) -->
    a_name(After, B), [is, new, ':', it, is], where_short(After, B), ['.'].
change_sentence(Before, After, replaced(A, B)) -->
    the_name(Before, A), [was, replaced, by], a_name(After, B), ['('], where_short(After, B), [')', '.'].

facing_now(none) --> !, [has, no, front].
facing_now(S) --> [faces], sector_words(S).
facing_then(none) --> !, [had, no, front].
facing_then(S) --> [faced], sector_words(S).

metres(Metres) --> { format(atom(M), '~2f', [Metres]) }, [M, m].

was_sentences(_, _, _, [], _) --> [].
was_sentences(Before, After, Pairs, [A|As], IdA) -->
    the_name(Before, A), [was], where_short(Before, A), [',', in, scene, IdA],
    (   { memberchk(A-B, Pairs) }
    ->  [';', it, is, now], where_short(After, B)
    ;   [';', it, is, gone, now]
    ),
    ['.'],
    was_sentences(Before, After, Pairs, As, IdA).

%   step_of(+Objects, +Step): Step moves, turns, brings or removes one of Objects.
step_of(Objects, step(_, O, _, _, _, _, _)) :-
    memberchk(O, Objects).

		 /*******************************
		 *            HISTORY           *
		 *******************************/

history_hits(ScenePairs, XWords, Condition, Hits, Words) :-
    pairs_values(ScenePairs, Scenes),
    (   Condition = rel(Label, np(YWords))
    ->  singular_words(YWords, Y),
        phrase(( relation_words(Label), [the], Y ), Words),
        (   resolve_kind(Scenes, XWords, XKind), resolve_kind(Scenes, YWords, YKind)
        ->  scenes_where(ScenePairs, relation(XKind, Label, YKind), Hits)
        ;   Hits = []
        )
    ;   Condition = place([Label])
    ->  phrase(label_phrase(Label), Words),
        (   resolve_kind(Scenes, XWords, XKind)
        ->  (   memberchk(Label, [foreground, background])
            ->  scenes_where(ScenePairs, distance(XKind, Label), Hits)
            ;   scenes_where(ScenePairs, location(XKind, Label), Hits)
            )
        ;   Hits = []
        )
    ;   question_error("this question about the stored scenes needs a relation or one place", [])
    ).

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
