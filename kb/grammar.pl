:- module(qsn3d_grammar,
          [ narrative/3,                % +Facts, +Options, -Text
            narratives/3,               % +Facts, +Options, -Narratives
            scene_narratives/3,         % +Facts, +OptionDict, -Dict
            narrative_sentences/3,      % +Facts, +Options, -Sentences
            parse_narrative/2,          % +Text, -Facts
            parsed_clauses/3,           % +Text, -Clauses, -Terms
            sentence//1,                % ?Sentence
            sentences//1,               % ?Sentences
            narrative_tokens/2,         % +Text, -Tokens
            render_tokens/2,            % +Tokens, -Text
            agrees_with_facts/2,        % +Stated, +Facts
            narrative_agreement/3       % +Stated, +Facts, -Unsupported
          ]).
:- use_module(library(apply)).
:- use_module(library(lists)).
:- use_module(library(option)).
:- use_module(library(pairs)).
:- use_module(library(error)).
:- use_module(library(solution_sequences)).
:- use_module(categories).
:- use_module(saliency).

/** <module> The grammar G(QSn3D) as a DCG: narratives from facts, facts from narratives

Section 5.2 of the paper defines a context-free grammar whose language L(G) describes a
scene starting from its most salient object.  Here it is a DCG over word tokens that runs
both ways: sentence//1 relates a sentence term to its tokens, so the same rules generate
the narrative of a plan (qsn3d_saliency) and parse a narrative back.

    Facts --description_plan--> Plan --realise--> Sentences --sentences//1--> Tokens --> Text
    Text --> Tokens --sentences//1--> Sentences --interpret--> Facts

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
is the one generation produces and the others are accepted when parsing.

Text that is not in L(G) raises error(narrative_syntax(Message), _), the message saying at
which character and word of which sentence parsing stopped and what could come there.
*/

:- multifile prolog:error_message//1.

prolog:error_message(narrative_syntax(Message)) -->
    [ '~w'-[Message] ].

		 /*******************************
		 *          GENERATION          *
		 *******************************/

%!  narrative(+Facts, +Options, -Text) is det.
%
%   Text is the narrative of the scene whose qualitative facts are Facts.  Options are those
%   of description_plan/3 (saliency(size|proximity), start(Object), between(Bool),
%   in_between(Bool), between_degree(D)) and style(paper|extended): `paper` (the default)
%   is the paper's style, `extended` turns on between and in_between unless the options
%   set them.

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
    render_tokens(Tokens, Text).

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
    (   get_dict(starts, OptionDict, Starts0) -> maplist(to_atom, Starts0, Starts)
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

dict_atom(Dict, Key, Default, Value) :-
    (   get_dict(Key, Dict, Value0) -> to_atom(Value0, Value) ; Value = Default ).

to_atom(Text, Atom) :-
    (   atom(Text) -> Atom = Text ; atom_string(Atom, Text) ).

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

%   grammar_word(?Word): the vocabulary of the grammar, for "expected ..." in errors.
grammar_word(Word) :-
    member(Word, [in, the, there, is, are, has, and, between, on, its, at, oriented, to,
                  foreground, background, centre, center, left, right, front, back, behind,
                  'front-right', 'back-right', 'back-left', 'front-left',
                  'front-centre', 'back-centre',
                  ',', '.', '(', ')']).
grammar_word(Word) :- category_word(Word).
grammar_word(Word) :- count_word(_, Word).
grammar_word(Word) :- ordinal_word(_, Word).

		 /*******************************
		 *      TOKENS AND TEXT         *
		 *******************************/

%!  narrative_tokens(+Text, -Tokens) is det.
%
%   Tokens are the words (lower case; letters, digits, hyphens and apostrophes) and the
%   punctuation marks of Text, as token(Word, Offset) with Offset the character offset
%   of the token in Text (from 0).

narrative_tokens(Text, Tokens) :-
    string_codes(Text, Codes),
    tokens(Codes, 0, Tokens).

tokens([], _, []).
tokens([C|Cs], I, Tokens) :-
    (   code_type(C, space)
    ->  I1 is I + 1,
        tokens(Cs, I1, Tokens)
    ;   word_code(C)
    ->  word_codes(Cs, Ws, Rest),
        length(Ws, N),
        atom_codes(Word0, [C|Ws]),
        downcase_atom(Word0, Word),
        Tokens = [token(Word, I)|Tokens1],
        I1 is I + N + 1,
        tokens(Rest, I1, Tokens1)
    ;   char_code(Mark, C),
        Tokens = [token(Mark, I)|Tokens1],
        I1 is I + 1,
        tokens(Cs, I1, Tokens1)
    ).

word_codes([C|Cs], [C|Ws], Rest) :-
    word_code(C),
    !,
    word_codes(Cs, Ws, Rest).
word_codes(Rest, [], Rest).

word_code(C) :- code_type(C, alnum), !.
word_code(0'-).
word_code(0'').

%!  render_tokens(+Tokens, -Text) is det.
%
%   Text is the narrative whose tokens are Tokens: words separated by spaces, no space
%   before , . ) or after (, and a capital at the start of each sentence.

render_tokens(Tokens, Text) :-
    render(Tokens, start, Pieces),
    atomic_list_concat(Pieces, Atom),
    atom_string(Atom, Text).

render([], _, []).
render([T|Ts], Before, Pieces) :-
    (   Before == start -> Word = T, Pieces = [Capital|Pieces1], capitalised(Word, Capital)
    ;   no_space_before(T) -> Pieces = [T|Pieces1]
    ;   Before == '(' -> Pieces = [T|Pieces1]
    ;   Before == '.' -> Pieces = [' ', Capital|Pieces1], capitalised(T, Capital)
    ;   Pieces = [' ', T|Pieces1]
    ),
    render(Ts, T, Pieces1).

no_space_before(',').
no_space_before('.').
no_space_before(')').

capitalised(Word, Capital) :-
    sub_atom(Word, 0, 1, _, First),
    sub_atom(Word, 1, _, 0, Rest),
    upcase_atom(First, Upper),
    atom_concat(Upper, Rest, Capital).

		 /*******************************
		 *            PARSING           *
		 *******************************/

%!  parse_narrative(+Text, -Facts) is det.
%
%   Facts are the qualitative facts that the narrative Text states, in the paper's
%   predicates, object by object (ids object_0, object_1, ... in order of mention).  Each
%   object has is_categorized(Object, Category), followed by its category's parent from the
%   category model (is_categorized(armChair, chair)) the first time; then what the narrative says:
%   location_wrt_observer/2, distance_wrt_observer/2, close_object/2 and
%   location_wrt_close_object/3 (from "The X has ..."), is_oriented/3 (yes with its
%   direction, or no for an object located by the observer without an orientation).  The
%   extended style adds location_between_wrt_observer(Object, Label1, Label2) and
%   in_between(Object, A, B).  Throws error(narrative_syntax(Message), _) for text that is
%   not in L(G) or whose references cannot be resolved.

parse_narrative(Text, Facts) :-
    narrative_tokens(Text, Tokens),
    (   Tokens == []
    ->  syntax_error('the narrative is empty', [])
    ;   true
    ),
    parse_sentences(Tokens, 1, Sentences),
    interpret(Sentences, Facts).

%   parse_sentences(+Tokens, +Number, -Sentences): Sentences paired with their numbers and
%   offsets, number-offset-sentence.
parse_sentences([], _, []) :- !.
parse_sentences(Tokens, N, [N-Offset-Sentence|Sentences]) :-
    pairs_words(Tokens, Words),
    Tokens = [token(_, Offset)|_],
    (   phrase(sentence(Sentence), Words, RestWords)
    ->  length(Words, All),
        length(RestWords, Left),
        Used is All - Left,
        length(SentenceTokens, Used),
        append(SentenceTokens, Rest, Tokens),
        N1 is N + 1,
        parse_sentences(Rest, N1, Sentences)
    ;   sentence_syntax_error(Tokens, Words, N)
    ).

pairs_words(Tokens, Words) :-
    maplist(token_word, Tokens, Words).

token_word(token(Word, _), Word).

%   sentence_syntax_error(+Tokens, +Words, +Number): where the sentence stops being a prefix
%   of any sentence of L(G), and which words could come there.
sentence_syntax_error(Tokens, Words, N) :-
    longest_viable_prefix(Words, [], Prefix),
    length(Prefix, K),
    findall(W, ( grammar_word(W), append(Prefix, [W], Longer), viable_prefix(Longer) ), Ws0),
    sort(Ws0, Ws),
    expected_text(Ws, Expected),
    (   nth0(K, Tokens, token(Word, Offset))
    ->  K1 is K + 1,
        syntax_error('cannot parse sentence ~w at character ~w (word ~w, "~w"): expected ~w',
                     [N, Offset, K1, Word, Expected])
    ;   syntax_error('the narrative ends in the middle of sentence ~w: expected ~w',
                     [N, Expected])
    ).

longest_viable_prefix([W|Ws], Prefix0, Prefix) :-
    append(Prefix0, [W], Prefix1),
    viable_prefix(Prefix1),
    !,
    longest_viable_prefix(Ws, Prefix1, Prefix).
longest_viable_prefix(_, Prefix, Prefix).

%   viable_prefix(+Words): some sentence of L(G) starts with Words.
viable_prefix(Words) :-
    append(Words, _, Open),
    once(phrase(sentence(_), Open, _)).

expected_text(Words, Text) :-
    length(Words, N),
    (   N > 12 -> length(Shown, 12), append(Shown, _, Words), More = ', ...'
    ;   Shown = Words, More = ''
    ),
    maplist(quoted_word, Shown, Quoted),
    (   Quoted = [One] -> Text = One
    ;   atomic_list_concat(Quoted, ', ', List),
        format(atom(Text), 'one of ~w~w', [List, More])
    ).

quoted_word(Word, Quoted) :- format(atom(Quoted), '"~w"', [Word]).

syntax_error(Format, Args) :-
    format(atom(Message), Format, Args),
    throw(error(narrative_syntax(Message), _)).

%!  interpret(+Sentences, -Facts) is det.
%
%   The facts that Sentences state.  The state is p(Section, Objects, Pending, Stated):
%   Section the distance of the last opener; Objects the objects mentioned, as
%   Id-Category in order; Pending the announced groups whose members are still to be
%   mentioned, group(Noun, Distance, Count); Stated the facts so far, newest first.

interpret(Sentences, Facts) :-
    foldl(interpret_numbered, Sentences, p(none, [], [], []), p(_, Objects0, Pending, Stated0)),
    foldl(unmentioned_members, Pending, Objects0-Stated0, Objects-Stated1),
    reverse(Stated1, Stated),
    ordered_facts(Objects, Stated, Facts).

interpret_numbered(N-Offset-Sentence, P0, P) :-
    catch(interpret_sentence(Sentence, P0, P),
          reference_error(Format, Args),
          ( format(atom(What), Format, Args),
            syntax_error('sentence ~w (at character ~w): ~w', [N, Offset, What]) )).

interpret_sentence(there_is(Opener, Category, Location, Orientation), P0, P) :-
    open_section(Opener, P0, P1),
    P1 = p(Section, _, _, _),
    new_object(Category, P1, P2, O),
    located_fact(Location, O, Located),
    (   Section == none -> Distance = none ; Distance = distance_wrt_observer(O, Section) ),
    (   Orientation = oriented(Direction) -> Oriented = is_oriented(yes, O, Direction)
    ;   Oriented = is_oriented(no, O, none)
    ),
    state_facts(P2, P, [Located, Distance, Oriented]).
interpret_sentence(there_are(Opener, Count, Noun), P0, P) :-
    open_section(Opener, P0, p(Section, Objects, Pending0, Stated)),
    foldl(unmentioned_members, Pending0, Objects-Stated, Objects1-Stated1),
    (   Section == none
    ->  throw(reference_error('"there are" needs a distance ("In the foreground there are ...")', []))
    ;   true
    ),
    P = p(Section, Objects1, [group(Noun, Section, Count)], Stated1).
interpret_sentence(has(Ref, Items), P0, P) :-
    resolve(Ref, P0, I),
    foldl(close_item(I), Items, P0, P).
interpret_sentence(in_between(Ref, Ref1, Ref2), P0, P) :-
    resolve(Ref, P0, O),
    resolve(Ref1, P0, A),
    resolve(Ref2, P0, B),
    state_facts(P0, P, [in_between(O, A, B)]).

close_item(I, item(Category, Label), P0, P) :-
    new_object(Category, P0, P1, O),
    state_facts(P1, P, [close_object(I, O), location_wrt_close_object(I, O, Label)]).

located_fact(at(Label), O, location_wrt_observer(O, Label)).
located_fact(between(L1, L2), O, location_between_wrt_observer(O, L1, L2)).
located_fact(none, _, none).

%   open_section(+Opener, +P0, -P): "In the D, ..." opens the distance D; announced groups
%   at another distance whose members were not all mentioned are closed.
open_section(in(D), p(_, Os0, Pending0, Stated0), p(D, Os, Pending, Stated)) :-
    partition(group_at(D), Pending0, Pending, Closed),
    foldl(unmentioned_members, Closed, Os0-Stated0, Os-Stated).
open_section(continued, P, P).

group_at(D, group(_, GD, _)) :- GD == D.

state_facts(p(S, Os, Pending, Stated0), p(S, Os, Pending, Stated), Facts) :-
    exclude(==(none), Facts, New),
    reverse(New, Reversed),
    append(Reversed, Stated0, Stated).

%   new_object(+Category, +P0, -P, -Object): a new object is mentioned; if an announced
%   group of its kind has members to be mentioned, it is one of them and takes the group's
%   distance.
new_object(Category, p(S, Os, Pending0, Stated0), p(S, Os1, Pending, Stated), O) :-
    length(Os, N),
    format(atom(O), 'object_~w', [N]),
    append(Os, [O-Category], Os1),
    (   select(group(Noun, D, K), Pending0, Rest),
        category_is_a(Category, Noun)
    ->  K1 is K - 1,
        ( K1 > 0 -> Pending = [group(Noun, D, K1)|Rest] ; Pending = Rest ),
        Stated = [distance_wrt_observer(O, D), is_categorized(O, Category)|Stated0]
    ;   Pending = Pending0,
        Stated = [is_categorized(O, Category)|Stated0]
    ).

%   Group members never mentioned by name are objects of the group's noun at its distance.
unmentioned_members(group(Noun, D, K), Os0-Stated0, Os-Stated) :-
    numlist(1, K, Ns),
    foldl(unmentioned_member(Noun, D), Ns, Os0-Stated0, Os-Stated).

unmentioned_member(Noun, D, _, Os0-Stated0, Os-Stated) :-
    length(Os0, N),
    format(atom(O), 'object_~w', [N]),
    append(Os0, [O-Noun], Os),
    Stated = [distance_wrt_observer(O, D), is_categorized(O, Noun)|Stated0].

%   resolve(+Reference, +State, -Object): "the armchair" is the one armchair mentioned so
%   far; "the second armchair" the second one mentioned.
resolve(ref(Category, Ordinal), p(_, Os, _, _), O) :-
    findall(X, member(X-Category, Os), Xs),
    category_noun(Category, Words),
    !,
    atomic_list_concat(Words, ' ', Noun),
    (   Xs == []
    ->  throw(reference_error('"the ~w" names no ~w mentioned before', [Noun, Noun]))
    ;   Ordinal == none
    ->  (   Xs = [O] -> true
        ;   length(Xs, K),
            throw(reference_error('"the ~w" is ambiguous: ~w of them were mentioned \c
                                   (say "the first ~w", "the second ~w", ...)',
                                  [Noun, K, Noun, Noun]))
        )
    ;   nth1(Ordinal, Xs, O) -> true
    ;   length(Xs, K), ordinal_word(Ordinal, Word),
        throw(reference_error('"the ~w ~w": only ~w ~w(s) were mentioned before',
                              [Word, Noun, K, Noun]))
    ).

%   ordered_facts(+Objects, +Stated, -Facts): object by object in the paper's order, each
%   category's parent after its first object.
ordered_facts(Objects, Stated0, Facts) :-
    list_to_set(Stated0, Stated),
    foldl(object_block(Stated), Objects, Blocks, [], _),
    append(Blocks, ObjectFacts),
    findall(in_between(O, A, B), member(in_between(O, A, B), Stated), InBetween),
    append(ObjectFacts, InBetween, Facts).

object_block(Stated, O-Category, Block, Seen0, Seen) :-
    (   \+ memberchk(Category, Seen0), category_parent(Category, Parent)
    ->  Hierarchy = [is_categorized(Category, Parent)], Seen = [Category|Seen0]
    ;   Hierarchy = [], Seen = Seen0
    ),
    findall(F, ( fact_order(Pattern, O), member(F, Stated), subsumes_term(Pattern, F) ),
            Ordered),
    Ordered = [Categorized|Rest],
    append([Categorized|Hierarchy], Rest, Block).

fact_order(is_categorized(O, _), O).
fact_order(location_wrt_observer(O, _), O).
fact_order(location_between_wrt_observer(O, _, _), O).
fact_order(distance_wrt_observer(O, _), O).
fact_order(close_object(O, _), O).
fact_order(is_oriented(_, O, _), O).
fact_order(location_wrt_close_object(O, _, _), O).

%!  parsed_clauses(+Text, -Clauses, -Terms) is det.
%
%   For the Python API: the facts of parse_narrative/2 as clause strings (quoted, with a full
%   stop) and as [Predicate, Arg, ...] lists.

parsed_clauses(Text, Clauses, Terms) :-
    parse_narrative(Text, Facts),
    maplist(clause_text, Facts, Clauses),
    maplist(=.., Facts, Terms).

clause_text(Fact, Text) :-
    format(string(Text), '~W.', [Fact, [quoted(true), spacing(next_argument)]]).

		 /*******************************
		 *          AGREEMENT           *
		 *******************************/

%!  agrees_with_facts(+Stated, +Facts) is semidet.
%
%   The facts Stated (as parse_narrative/2 reads them from a narrative) are true of the
%   scene with facts Facts: there is a one-to-one map from the stated objects onto the
%   scene's objects under which every stated fact holds.  A category holds of an object of
%   that category or of a sub-category; location_between_wrt_observer(O, L1, L2) holds when
%   O's location is L1 or L2; in_between/3 as holds_in_between/4 says.  The map is searched
%   depth first, each fact checked as soon as its objects are mapped: quick when the facts
%   agree, but a narrative that disagrees with a scene of many indistinguishable objects
%   (same category and labels) can take time exponential in their number.

agrees_with_facts(Stated, Facts) :-
    agreement_problem(Stated, Facts, Index, Objects, Stated1, SceneObjects),
    checks_by_object(Objects, Stated1, Checks),
    once(consistent_map(Checks, Index, SceneObjects, [])).

%!  narrative_agreement(+Stated, +Facts, -Unsupported) is semidet.
%
%   Unsupported are the facts of Stated that do not hold of Facts, under the map from stated
%   objects onto the scene's objects that leaves the fewest of them (ids as stated): [] when
%   agrees_with_facts/2 holds.  Otherwise the maps that respect the stated objects' own
%   facts (category, location, distance, orientation) are compared, or, if there are none,
%   those that respect their categories (at most 10,000 of them).  Fails when the narrative
%   does not mention as many objects as the scene has, or no map respects the categories.

narrative_agreement(Stated, Facts, Unsupported) :-
    agreement_problem(Stated, Facts, Index, Objects, Stated1, SceneObjects),
    checks_by_object(Objects, Stated1, Checks),
    (   once(consistent_map(Checks, Index, SceneObjects, []))
    ->  Unsupported = []
    ;   (   agreement_candidates(own_facts, Objects, Stated1, Index, SceneObjects, Candidates),
            Candidates \== []
        ->  true
        ;   agreement_candidates(category, Objects, Stated1, Index, SceneObjects, Candidates)
        ),
        keysort(Candidates, [_-Unsupported|_])
    ).

agreement_problem(Stated, Facts, Index, Objects, Stated1, SceneObjects) :-
    scene_index(Facts, Index),
    exclude(hierarchy_fact, Stated, Stated1),
    findall(O, member(is_categorized(O, _), Stated1), Objects0),
    list_to_set(Objects0, Objects),
    index_objects(Index, SceneObjects),
    length(Objects, N),
    length(SceneObjects, N).

%   A hierarchy fact (is_categorized(armChair, chair)) is the category model's, not the scene's.
hierarchy_fact(is_categorized(Category, _)) :-
    category(Category).

%   checks_by_object(+Objects, +Stated, -Checks): Object-Facts, each stated fact with the
%   last of its objects in the order of Objects, so that it is checked as soon as all its
%   objects are mapped.
checks_by_object(Objects, Stated, Checks) :-
    findall(Last-F,
            ( member(F, Stated),
              F =.. [_|Args],
              findall(I, ( member(A, Args), atom(A), nth0(I, Objects, A) ), Is),
              max_list(Is, Max),
              nth0(Max, Objects, Last)
            ),
            Pairs),
    maplist(object_checks(Pairs), Objects, Checks).

object_checks(Pairs, O, O-Facts) :-
    findall(F, member(O-F, Pairs), Facts).

%   consistent_map(+Checks, +Index, +SceneObjects, +Map0): each stated object maps to a
%   different scene object, and each stated fact holds once its objects are mapped.
consistent_map([], _, _, _).
consistent_map([O-Facts|Checks], Index, SceneObjects, Map0) :-
    select(X, SceneObjects, Rest),
    Map = [O-X|Map0],
    maplist(holds_under(Index, Map), Facts),
    consistent_map(Checks, Index, Rest, Map).

agreement_candidates(Constraint, Objects, Stated, Index, SceneObjects, Candidates) :-
    findall(Count-Missing,
            limit(10000,
                  ( object_map(Objects, Constraint, Stated, Index, SceneObjects, Map),
                    exclude(holds_under(Index, Map), Stated, Missing),
                    length(Missing, Count)
                  )),
            Candidates).

%   object_map(+Objects, +Constraint, +Stated, +Index, +SceneObjects, -Map): Map pairs each
%   stated object with a different scene object of its category (Constraint `category`) or
%   of which all its own facts hold (`own_facts`).
object_map([], _, _, _, _, []).
object_map([O|Os], Constraint, Stated, Index, SceneObjects, [O-X|Map]) :-
    select(X, SceneObjects, Rest),
    forall(( member(F, Stated), own_fact(Constraint, F, O) ),
           holds_under(Index, [O-X], F)),
    object_map(Os, Constraint, Stated, Index, Rest, Map).

own_fact(_, is_categorized(O, _), O).
own_fact(own_facts, Fact, O) :- own_fact(Fact, O).

own_fact(location_wrt_observer(O, _), O).
own_fact(location_between_wrt_observer(O, _, _), O).
own_fact(distance_wrt_observer(O, _), O).
own_fact(is_oriented(_, O, _), O).

holds_under(Index, Map, Fact) :-
    mapped(Fact, Map, Mapped),
    holds(Mapped, Index).

mapped(Fact, Map, Mapped) :-
    Fact =.. [Name|Args],
    maplist(map_argument(Map), Args, MappedArgs, Changed),
    memberchk(true, Changed),
    Mapped =.. [Name|MappedArgs].

map_argument(Map, A, X, true) :- atom(A), memberchk(A-X, Map), !.
map_argument(_, A, A, false).

holds(is_categorized(X, C), Index) :-
    object_property(Index, X, category(C0)),
    category_is_a(C0, C).
holds(location_wrt_observer(X, L), Index) :-
    object_property(Index, X, location(L)).
holds(location_between_wrt_observer(X, L1, L2), Index) :-
    object_property(Index, X, location(L)),
    memberchk(L, [L1, L2]).
holds(distance_wrt_observer(X, D), Index) :-
    object_property(Index, X, distance(D)).
holds(is_oriented(yes, X, Direction), Index) :-
    object_property(Index, X, orientation(Direction)),
    Direction \== none.
holds(is_oriented(no, X, none), Index) :-
    object_property(Index, X, orientation(none)).
holds(close_object(X, Y), Index) :-
    object_property(Index, X, close(Y)), !.
holds(location_wrt_close_object(X, Y, L), Index) :-
    object_property(Index, X, intrinsic(Y, L)), !.
holds(in_between(X, A, B), Index) :-
    (   holds_in_between(Index, X, A, B) ; holds_in_between(Index, X, B, A) ),
    !.
