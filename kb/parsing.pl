:- module(qsn3d_parsing,
          [ parse_narrative/2,          % +Text, -Facts
            parsed_clauses/3            % +Text, -Clauses, -Terms
          ]).
:- use_module(library(apply)).
:- use_module(library(lists)).
:- use_module(library(pairs)).
:- use_module(categories).
:- use_module(grammar, [sentence//1, grammar_word/1, ordinal_word/2]).
:- use_module(words).
:- use_module(janus_terms, [fact_text/2]).

/** <module> Reading narratives back into facts, with errors that say where (G(QSn3D), sec. 5.2)

The sentences of L(G) are the DCG of qsn3d_grammar, sentence//1, the same rules that generate
the narratives: here they run the other way.

    Text --text_tokens--> Tokens --sentence//1--> Sentences --interpret--> Facts

Text that is not in L(G) raises error(narrative_syntax(Message), _), the message saying at
which character and word of which sentence parsing stopped and what could come there; a
definite reference that names nothing mentioned before ("the armchair" with no armchair, or
two of them) raises the same error, saying which sentence.
*/

:- multifile prolog:error_message//1.

prolog:error_message(narrative_syntax(Message)) -->
    [ '~w'-[Message] ].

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
    text_tokens(Text, Tokens),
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
    maplist(fact_text, Facts, Clauses),
    maplist(=.., Facts, Terms).
