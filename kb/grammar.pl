:- module(qsn3d_grammar,
          [ narrative/3,                % +Facts, +Options, -Text
            narratives/3,               % +Facts, +Options, -Narratives
            scene_narratives/3,         % +Facts, +OptionDict, -Dict
            narrative_sentences/3,      % +Facts, +Options, -Sentences
            sentence//1,                % ?Sentence
            sentences//1,               % ?Sentences
            grammar_word/1,             % ?Word
            ordinal_word/2              % ?Ordinal, ?Word
          ]).
:- use_module(library(apply)).
:- use_module(library(lists)).
:- use_module(library(option)).
:- use_module(library(pairs)).
:- use_module(library(error)).
:- use_module(library(solution_sequences)).
:- use_module(categories).
:- use_module(saliency).
:- use_module(words).
:- use_module(janus_terms, [dict_atom/4, text_atom/2]).

/** <module> The grammar G(QSn3D) as a DCG: narratives from facts

Section 5.2 of the paper defines a context-free grammar whose language L(G) describes a
scene starting from its most salient object.  Here it is a DCG over word tokens that runs
both ways: sentence//1 relates a sentence term to its tokens, so the same rules generate
the narrative of a plan (qsn3d_saliency, here) and parse a narrative back (qsn3d_parsing,
which also reports text that is not in L(G); qsn3d_agreement checks the facts it reads
against a scene's).

    Facts --description_plan--> Plan --realise--> Sentences --sentences//1--> Tokens --> Text
    Text --> Tokens --sentences//1--> Sentences --interpret--> Facts        (qsn3d_parsing)

Sentence terms:

  - there_is(Opener, Category, Location, Orientation): "In the foreground, there is a stool
    in the centre." Opener is in(Distance) or continued (the distance of the sentence
    before: "There is a rubbish bin on the left."); Location at(Label), between(L1, L2) or
    none; Orientation oriented(Direction) or none.
  - there_are(Opener, Count, Noun): "In the background there are two chairs."
  - has(Reference, Items): "The armchair has an office chair on the left, a rubbish bin in
    the front and a stool on the left."  Reference is ref(Category, Ordinal), Items a list
    of item(Category, Label) with Label left, right, centre ("in the front") or behind.
  - in_between(Reference, Reference1, Reference2): "The white-table is in between the
    white-chair and the wooden-chair."

A definite reference "the armchair" names the one armchair mentioned so far; when several
have been mentioned it is "the second armchair", counting mentions in order.  After "there
are two chairs" the next two chairs mentioned are those two (their distance is the
group's).  Nouns, articles and plurals come from qsn3d_categories.

Where a rule has spellings that the paper uses elsewhere (no comma after "In the
background", "front-right", the grammar's "on its left", "at its back"), the first clause
is the one generation produces and the others are accepted when parsing.  Tokens become
text, and text tokens, with qsn3d_words.
*/

		 /*******************************
		 *          GENERATION          *
		 *******************************/

%!  narrative(+Facts, +Options, -Text) is det.
%
%   Text is the narrative of the scene whose qualitative facts are Facts.  Options are those
%   of description_plan/3 (saliency(size|proximity), start(Object), between(Bool),
%   in_between(Bool), between_degree(D)) and style(paper|extended): `paper` (the default)
%   is the paper's style, `extended` turns on between and in_between unless the options
%   set them.  Facts without object_volume/2 (as published) hold no sizes: saliency by
%   size then needs start(Object), else error(narrative_input(_), _) says so.

narrative(Facts, Options, Text) :-
    narrative_sentences(Facts, Options, Sentences),
    sentences_text(Sentences, Text).

%!  narrative_sentences(+Facts, +Options, -Sentences) is det.
%
%   Sentences are the sentence terms of the narrative of Facts (see narrative/3).

narrative_sentences(Facts, Options, Sentences) :-
    scene_index(Facts, Index),
    index_sentences(Index, Options, Sentences).

index_sentences(Index, Options0, Sentences) :-
    style_options(Options0, Options),
    description_plan(Index, Options, Plan),
    realise(Plan, Sentences).

sentences_text(Sentences, Text) :-
    once(phrase(sentences(Sentences), Tokens)),
    words_text(Tokens, Text).

%   style_options(+Options0, -Options): the style as between/in_between options.
style_options(Options0, Options) :-
    option(style(Style), Options0, paper),
    must_be(oneof([paper, extended]), Style),
    (   Style == extended -> Default = true ; Default = false ),
    option(between(Between), Options0, Default),
    option(in_between(InBetween), Options0, Default),
    merge_options([between(Between), in_between(InBetween)], Options0, Options).

%!  narratives(+Facts, +Options, -Narratives) is det.
%
%   Narratives are the narratives A (saliency by size) and B (saliency by proximity) of
%   Facts, as a list of narrative(Name, Saliency, Start, Text), with the facts indexed once.
%   Options: saliency(both|size|proximity) (default both), start(Saliency, Object) to name
%   the salient object of one narrative, and the options of narrative/3.

narratives(Facts, Options, Narratives) :-
    scene_index(Facts, Index),
    option(saliency(Which), Options, both),
    must_be(oneof([both, size, proximity]), Which),
    (   Which == both -> Saliencies = [size, proximity] ; Saliencies = [Which] ),
    maplist(index_narrative(Index, Options), Saliencies, Narratives).

index_narrative(Index, Options0, Saliency, narrative(Name, Saliency, Start, Text)) :-
    saliency_name(Saliency, Name),
    exclude(start_or_saliency, Options0, Options1),
    (   memberchk(start(Saliency, Start), Options0)
    ->  true
    ;   index_objects(Index, []) -> Start = none
    ;   most_salient(Index, Saliency, Start)
    ),
    (   Start == none -> Options2 = Options1 ; Options2 = [start(Start)|Options1] ),
    index_sentences(Index, [saliency(Saliency)|Options2], Sentences),
    sentences_text(Sentences, Text).

saliency_name(size, 'A').
saliency_name(proximity, 'B').

start_or_saliency(start(_)).
start_or_saliency(start(_, _)).
start_or_saliency(saliency(_)).

%!  scene_narratives(+Facts, +OptionDict, -Dict) is det.
%
%   For the Python API: OptionDict has keys saliency (both, size or proximity), style
%   (paper or extended) and starts (a list of object ids: the salient object of the first
%   narrative asked for, then of the second).  Dict maps 'A' and/or 'B' to
%   _{saliency:, start:, text:}.

scene_narratives(Facts, OptionDict, Dict) :-
    dict_atom(OptionDict, saliency, both, Which),
    dict_atom(OptionDict, style, paper, Style),
    (   get_dict(starts, OptionDict, Starts0) -> maplist(text_atom, Starts0, Starts)
    ;   Starts = []
    ),
    must_be(oneof([both, size, proximity]), Which),
    (   Which == both -> Saliencies = [size, proximity] ; Saliencies = [Which] ),
    start_options(Saliencies, Starts, StartOptions),
    narratives(Facts, [saliency(Which), style(Style)|StartOptions], Narratives),
    findall(Name-_{saliency: Saliency, start: Start, text: Text},
            member(narrative(Name, Saliency, Start, Text), Narratives),
            Pairs),
    dict_pairs(Dict, narratives, Pairs).

start_options(_, [], []) :- !.
start_options([Saliency|Saliencies], [Start|Starts], [start(Saliency, Start)|Options]) :- !,
    start_options(Saliencies, Starts, Options).
start_options([], [_|_], _) :-
    throw(error(narrative_input('more starting objects than narratives'), _)).

		 /*******************************
		 *          REALISATION         *
		 *******************************/

%!  realise(+Plan, -Sentences) is det.
%
%   Sentences say Plan (see qsn3d_saliency): each event is one sentence.  The state is
%   r(Section, Mentions): the distance the last "In the ..." opened, and the objects
%   mentioned so far by category, in order (for definite references).

realise(Plan, Sentences) :-
    foldl(realise_event, Plan, Sentences, r(none, []), _).

realise_event(group(D, N, Noun), there_are(Opener, N, Noun), r(S0, M), r(D, M)) :-
    opener(S0, D, Opener).
realise_event(observe(O, Category, D, Location, Orientation),
              there_is(Opener, Category, Location, Orientation),
              r(S0, M0), r(D, M)) :-
    opener(S0, D, Opener),
    mention(O, Category, M0, M).
realise_event(intrinsic(I, Category, Items0), has(Ref, Items), r(S, M0), r(S, M)) :-
    reference(I, Category, M0, Ref),
    foldl(realise_item, Items0, Items, M0, M).
realise_event(in_between(O-C, A-CA, B-CB), in_between(Ref, RefA, RefB), R, R) :-
    R = r(_, M),
    reference(O, C, M, Ref),
    reference(A, CA, M, RefA),
    reference(B, CB, M, RefB).

realise_item(item(X, Category, Label), item(Category, Label), M0, M) :-
    mention(X, Category, M0, M).

opener(Section, D, continued) :- Section == D, !.
opener(_, D, in(D)).

mention(O, Category, M0, [Category-Os|M1]) :-
    (   selectchk(Category-Os0, M0, M1) -> append(Os0, [O], Os)
    ;   M1 = M0, Os = [O]
    ).

reference(O, Category, Mentions, ref(Category, Ordinal)) :-
    memberchk(Category-Os, Mentions),
    (   Os = [_] -> Ordinal = none ; once(nth1(Ordinal, Os, O)) ).

		 /*******************************
		 *       THE DCG: G(QSn3D)      *
		 *******************************/

%!  sentences(?Sentences)// is nondet.
%
%   A narrative: a sequence of sentences.

sentences([]) --> [].
sentences([S|Ss]) --> sentence(S), sentences(Ss).

%!  sentence(?Sentence)// is nondet.
%
%   One sentence of L(G), in tokens (lower case words and punctuation).

sentence(there_is(Opener, Category, Location, Orientation)) -->
    opener(Opener, singular), [there, is],
    indefinite(Category),
    observer_location(Location),
    orientation(Orientation),
    ['.'].
sentence(there_are(Opener, Count, Noun)) -->
    opener(Opener, plural), [there, are],
    count(Count),
    plural_noun(Noun),
    ['.'].
sentence(has(Ref, Items)) -->
    definite(Ref), [has],
    close_objects(Items),
    ['.'].
sentence(in_between(Ref, Ref1, Ref2)) -->
    definite(Ref), [is, in, between],
    definite(Ref1), [and], definite(Ref2),
    ['.'].

% ⟨SaliencyBySize⟩ → In the ⟨D_LAB⟩, there is ⟨ObjDesc⟩.  The published groups have no comma.
opener(in(D), Number) --> [in, the], distance_label(D), opener_comma(Number).
opener(continued, _) --> [].

opener_comma(singular) --> [','].
opener_comma(singular) --> [].
opener_comma(plural) --> [].
opener_comma(plural) --> [','].

distance_label(foreground) --> [foreground].
distance_label(background) --> [background].

% ⟨Lo_LAB⟩ → in the centre | on the left | on the right
observer_location(at(Label)) --> location_phrase(Label).
observer_location(between(L1, L2)) -->
    [between, the], location_label(L1), [and, the], location_label(L2),
    { adjacent_locations(L1, L2) }.
observer_location(none) --> [].

location_phrase(centre) --> [in, the, centre].
location_phrase(left) --> [on, the, left].
location_phrase(right) --> [on, the, right].
location_phrase(centre) --> [in, the, center].

location_label(left) --> [left].
location_label(centre) --> [centre].
location_label(right) --> [right].
location_label(centre) --> [center].

adjacent_locations(left, centre).
adjacent_locations(centre, right).

% ⟨Orientation⟩ → (oriented to the ⟨LoD_LAB⟩)
orientation(oriented(Direction)) -->
    ['(', oriented, to, the], direction(Direction), [')'].
orientation(none) --> [].

direction(front) --> [front].
direction(front_right) --> [front, right].
direction(right) --> [right].
direction(back_right) --> [back, right].
direction(back) --> [back].
direction(back_left) --> [back, left].
direction(left) --> [left].
direction(front_left) --> [front, left].
direction(front_right) --> ['front-right'].
direction(back_right) --> ['back-right'].
direction(back_left) --> ['back-left'].
direction(front_left) --> ['front-left'].
direction(front) --> ['front-centre'].
direction(back) --> ['back-centre'].

% ⟨CloseObj⟩ → ⟨ObjName⟩ ⟨MoreCloseObjs⟩: "a, b and c"
close_objects([Item]) --> close_object(Item).
close_objects([Item, Next|Items]) -->
    close_object(Item),
    list_separator(Items),
    close_objects([Next|Items]).

list_separator([]) --> [and].
list_separator([_|_]) --> [','].
list_separator([]) --> [',', and].

close_object(item(Category, Label)) --> indefinite(Category), intrinsic_location(Label).

% ⟨IntrinsicLoc⟩: the published narratives' words first, then the grammar's of section 5.2.
intrinsic_location(left) --> [on, the, left].
intrinsic_location(right) --> [on, the, right].
intrinsic_location(centre) --> [in, the, front].
intrinsic_location(behind) --> [behind].
intrinsic_location(left) --> [on, its, left].
intrinsic_location(right) --> [on, its, right].
intrinsic_location(centre) --> [on, its, front].
intrinsic_location(centre) --> [in, its, front].
intrinsic_location(centre) --> [in, front].
intrinsic_location(behind) --> [at, its, back].
intrinsic_location(behind) --> [at, the, back].

% ⟨ObjName⟩ → ⟨Article⟩ ⟨Name⟩
indefinite(Category) -->
    [Article], noun(Category),
    { category_article(Category, Article) }.

definite(ref(Category, Ordinal)) --> [the], ordinal(Ordinal), noun(Category).

noun(Category) --> { category_name(Category, Words) }, words(Words).

plural_noun(Category) --> { category_plural(Category, Words) }, words(Words).

words([]) --> [].
words([W|Ws]) --> [W], words(Ws).

count(N) --> [Word], { count_word(N, Word) }.

ordinal(none) --> [].
ordinal(N) --> [Word], { ordinal_word(N, Word) }.

count_word(N, Word) :-
    (   atom(Word), atom_number(Word, N0)
    ->  integer(N0), N0 >= 2, N = N0
    ;   integer(N), N > 12
    ->  atom_number(Word, N)
    ;   nth1(N, [one, two, three, four, five, six, seven, eight, nine, ten, eleven, twelve],
             Word),
        N >= 2
    ).

%!  ordinal_word(?Ordinal, ?Word) is nondet.
%
%   Word is the ordinal Ordinal ("second", "21st") of a definite reference.

ordinal_word(N, Word) :-
    Words = [first, second, third, fourth, fifth, sixth, seventh, eighth, ninth, tenth,
             eleventh, twelfth, thirteenth, fourteenth, fifteenth, sixteenth, seventeenth,
             eighteenth, nineteenth, twentieth],
    (   integer(N), N > 20
    ->  ordinal_suffix(N, Suffix),
        format(atom(Word), '~d~w', [N, Suffix])
    ;   atom(Word), \+ memberchk(Word, Words)
    ->  member(Suffix, [st, nd, rd, th]),
        atom_concat(Digits, Suffix, Word),
        atom_number(Digits, N), integer(N), N > 20,
        ordinal_suffix(N, Suffix)
    ;   nth1(N, Words, Word)
    ).

ordinal_suffix(N, Suffix) :-
    Teens is N mod 100,
    Last is N mod 10,
    (   between(11, 13, Teens) -> Suffix = th
    ;   nth0(Last, [th, st, nd, rd, th, th, th, th, th, th], Suffix)
    ).

%!  grammar_word(?Word) is nondet.
%
%   Word is a terminal of the grammar: its vocabulary, for "expected ..." in parse errors.
grammar_word(Word) :-
    member(Word, [in, the, there, is, are, has, and, between, on, its, at, oriented, to,
                  foreground, background, centre, center, left, right, front, back, behind,
                  'front-right', 'back-right', 'back-left', 'front-left',
                  'front-centre', 'back-centre',
                  ',', '.', '(', ')']).
grammar_word(Word) :- category_word(Word).
grammar_word(Word) :- count_word(_, Word).
grammar_word(Word) :- ordinal_word(_, Word).
