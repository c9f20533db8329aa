:- module(qsn3d_tidy_grammar,
          [ category_words/2,        % ?Category, ?Words
            category_plural_words/2, % ?Category, ?Words
            category_name_words/2,   % ?Category, ?Words
            category_kind/2,         % ?Category, ?Kind
            article_words/3,         % +Article, +Words, -ArticledWords
            change_clause//2,        % +Lookup, ?Change
            change_summary//2,       % +Lookup, +Changes
            action_sentence//2,      % +Lookup, ?Action
            action_sentences//2,     % +Lookup, ?Actions
            step_sentence//1,        % +Step
            step_sentences//1,       % +Steps
            placement//2,            % +Lookup, ?Placement
            label_words//1,          % ?Label
            location_phrase//1,      % ?LocationLabel
            distance_phrase//1,      % ?DistanceLabel
            direction_phrase//1,     % ?FacingSector
            number_words//1,         % +Count
            object_list//2           % +Lookup, +Objects
          ]).
:- use_module(library(apply)).
:- use_module(library(lists)).
:- use_module(library(yall)).
:- use_module(categories).

/** <module> English for scene changes and tidy plans (QSn3D future work, sections 8 and 9)

The paper's grammar (section 5.2) names objects ("the office chair"), deictic locations ("on the
left", "in the foreground"), facing sectors ("oriented to the front right") and intrinsic
locations ("on its right").  This module reuses those words for what changed between two scenes
and for the actions that undo it:

    Move the stool to the right of the armchair.
    Turn the office chair to face the front.
    Bring back the stool to the centre of the foreground.

Noun phrases come from the category model (qsn3d_categories); a category it does not know is
named by the category atom itself (`bookShelf` -> "book shelf").

A *Lookup* is a list of Id-Category pairs, so that the grammar can name the objects that a
change or an action refers to without knowing which scene they come from.  Tokens are atoms;
qsn3d_words:words_text/2 joins them into a sentence with the punctuation attached.
*/

		 /*******************************
		 *          NOUN PHRASES        *
		 *******************************/

%!  category_words(?Category, ?Words) is nondet.
%
%   Words is the noun phrase (without article) of Category, as a list of atoms: the category
%   model's noun (qsn3d_categories), or for a category the model does not know, the category
%   atom itself in words (`bookShelf` -> "book shelf").

category_words(Category, Words) :-
    atom(Category),
    !,
    (   category_noun(Category, Words0)
    ->  Words = Words0
    ;   split_category(Category, Words)
    ).
category_words(Category, Words) :-
    category_noun(Category, Words).

%!  category_name_words(?Category, ?Words) is nondet.
%
%   Words name Category when reading a question: its noun phrase, and the category model's
%   other spellings ("wooden chair" and "wooden-chair").

category_name_words(Category, Words) :-
    category_words(Category, Words).
category_name_words(Category, Words) :-
    category_name(Category, Words).

%   split_category(+Category, -Words): camelCase and hyphens become separate lower-case words.
split_category(Category, Words) :-
    atom_codes(Category, Codes),
    phrase(category_parts(Parts), Codes),
    maplist([Cs, W]>>( atom_codes(W0, Cs), downcase_atom(W0, W) ), Parts, Words).

category_parts([Part|Parts]) -->
    part_start(C), part_rest(Cs), { Part = [C|Cs] },
    !,
    category_parts(Parts).
category_parts(Parts) --> [Sep], { memberchk(Sep, `-_ `) }, !, category_parts(Parts).
category_parts([]) --> [].
part_start(C) --> [C], { \+ memberchk(C, `-_ `) }.
part_rest([C|Cs]) --> [C], { \+ memberchk(C, `-_ `), \+ code_type(C, upper) }, !, part_rest(Cs).
part_rest([]) --> [].

%!  category_plural_words(?Category, ?Words) is nondet.
%
%   Words is the plural noun phrase of Category: the category model's plural, or for another
%   category (or a bare noun, "bin") its head noun in the plural.

category_plural_words(Category, Plural) :-
    atom(Category),
    category_plural(Category, Plural0),
    !,
    Plural = Plural0.
category_plural_words(Category, Plural) :-
    category_words(Category, Words),
    append(Front, [Head], Words),
    plural(Head, Heads),
    append(Front, [Heads], Plural).

plural(Noun, Plural) :-
    (   irregular_plural(Noun, Plural0) -> Plural = Plural0
    ;   member(End, [s, x, z, ch, sh]), atom_concat(_, End, Noun)
    ->  atom_concat(Noun, es, Plural)
    ;   atom_concat(Stem, y, Noun), atom_length(Stem, L), L > 0,
        sub_atom(Stem, _, 1, 0, Last), \+ memberchk(Last, [a, e, i, o, u])
    ->  atom_concat(Stem, ies, Plural)
    ;   atom_concat(Noun, s, Plural)
    ).
irregular_plural(shelf, shelves).
irregular_plural(person, people).

%!  category_kind(?Category, ?Kind) is nondet.
%
%   Category counts as a Kind when a question names it: itself, its ancestors in the category
%   model's hierarchy (armchairs and office chairs are chairs), and the head noun of its name
%   (a wooden-chair is a chair, a white-table a table, a rubbish bin a bin): the English
%   reading of a noun, not a parent category, so narratives never group by it.

category_kind(Category, Category).
category_kind(Category, Kind) :-
    atom(Category),
    category_is_a(Category, Kind),
    Kind \== Category.
category_kind(Category, Head) :-
    atom(Category),
    category_words(Category, Words),
    last(Words, Last),
    atomic_list_concat(Parts, '-', Last),
    append(Front, [Head], Parts),
    (   Words = [_, _|_] -> true ; Front = [_|_] ),
    \+ category_is_a(Category, Head),
    Head \== Category.

%!  article_words(+Article, +Words, -ArticledWords) is det.
%
%   Article is `the` or `a`; `a` becomes "an" before a vowel.

article_words(the, Words, [the|Words]).
article_words(a, [W|Ws], [Article, W|Ws]) :-
    (   sub_atom(W, 0, 1, _, First), memberchk(First, [a, e, i, o, u]) -> Article = an
    ;   Article = a
    ).

lookup_category(Lookup, Id, Category) :-
    (   memberchk(Id-Category0, Lookup) -> Category = Category0 ; Category = Id ).

the_object(Lookup, Id) -->
    { lookup_category(Lookup, Id, Category), category_words(Category, Words) },
    [the], Words.

a_object(Lookup, Id) -->
    { lookup_category(Lookup, Id, Category), category_words(Category, Words),
      article_words(a, Words, Phrase) },
    Phrase.

%!  object_list(+Lookup, +Objects)// is det.
%
%   "the stool", "the stool and the bin", "the stool, the bin and the armchair".

object_list(Lookup, [O]) --> !, the_object(Lookup, O).
object_list(Lookup, [O1, O2]) --> !, the_object(Lookup, O1), [and], the_object(Lookup, O2).
object_list(Lookup, [O|Os]) --> the_object(Lookup, O), [','], object_list(Lookup, Os).

		 /*******************************
		 *            LABELS            *
		 *******************************/

%!  label_words(?Label)// is nondet.
%
%   A qualitative label as words: `front_right` is "front right".

label_words(Label) -->
    { atom(Label), atomic_list_concat(Words, '_', Label) },
    Words.

%!  location_phrase(?Label)// is nondet.
%
%   The paper's <Lo_LAB1>: "in the centre", "on the left", "on the right".

location_phrase(centre) --> [in, the, centre].
location_phrase(Label) --> { Label \== centre }, [on, the], label_words(Label).

%!  distance_phrase(?Label)// is nondet.
%
%   The paper's <D_LAB1> with its preposition: "in the foreground", "in the background".

distance_phrase(Label) --> [in, the], label_words(Label).

%!  direction_phrase(?Sector)// is nondet.
%
%   A facing sector: "the front right".

direction_phrase(Sector) --> [the], label_words(Sector).

intrinsic_side(left) --> [its, left].
intrinsic_side(right) --> [its, right].
intrinsic_side(centre) --> [its, front].
intrinsic_side(behind) --> [its, back].
intrinsic_side(none) --> [nowhere, near, it].

		 /*******************************
		 *            CHANGES           *
		 *******************************/

%!  change_clause(+Lookup, ?Change)// is det.
%
%   One change as a clause of the summary sentence, e.g. "the stool moved 0.85 m (from the
%   centre to the right)", "a rubbish bin appeared".

change_clause(Lookup, moved(A, _, Metres, Changes)) -->
    the_object(Lookup, A), [moved], metres(Metres),
    qualitative_changes(Lookup, Changes).
change_clause(Lookup, turned(A, _, From, To)) -->
    the_object(Lookup, A), turn_words(From, To).
change_clause(Lookup, appeared(B)) -->
    a_object(Lookup, B), [appeared].
change_clause(Lookup, disappeared(A)) -->
    the_object(Lookup, A), [disappeared].
change_clause(Lookup, replaced(A, B)) -->
    the_object(Lookup, A), [was, replaced, by], a_object(Lookup, B).

metres(Metres) --> { format(atom(M), '~2f', [Metres]) }, [M, m].

turn_words(From, none) --> !, [is, no, longer, oriented, '(', it, faced], direction_phrase(From), [')'].
turn_words(none, To) --> !, [became, oriented, to], direction_phrase(To).
turn_words(From, To) --> [turned, from], direction_phrase(From), [to], direction_phrase(To).

qualitative_changes(_, []) --> !.
qualitative_changes(Lookup, Changes) --> ['('], qualitative_list(Lookup, Changes), [')'].

qualitative_list(Lookup, [C]) --> !, qualitative_change(Lookup, C).
qualitative_list(Lookup, [C|Cs]) --> qualitative_change(Lookup, C), [','], qualitative_list(Lookup, Cs).

qualitative_change(_, location_wrt_observer(From, To)) -->
    [from, the], label_words(From), [to, the], label_words(To).
qualitative_change(_, distance_wrt_observer(From, To)) -->
    [from, the], label_words(From), [to, the], label_words(To).
qualitative_change(Lookup, location_wrt_close_object(Ref, From, To)) -->
    [relative, to], the_object(Lookup, Ref), [from], intrinsic_side(From), [to], intrinsic_side(To).

%!  change_summary(+Lookup, +Changes)// is det.
%
%   One sentence for all the changes: "The stool moved 0.85 m, and a bin appeared." or
%   "Nothing changed."

change_summary(_, []) --> !, [nothing, changed, '.'].
change_summary(Lookup, Changes) --> clauses(Lookup, Changes), ['.'].

clauses(Lookup, [C]) --> !, change_clause(Lookup, C).
clauses(Lookup, [C1, C2]) --> !, change_clause(Lookup, C1), [and], change_clause(Lookup, C2).
clauses(Lookup, Changes) --> more_clauses(Lookup, Changes).

% Clauses may hold commas of their own, so that three or more are separated by semicolons.
more_clauses(Lookup, [C]) --> !, [and], change_clause(Lookup, C).
more_clauses(Lookup, [C|Cs]) --> change_clause(Lookup, C), [';'], more_clauses(Lookup, Cs).

		 /*******************************
		 *            ACTIONS           *
		 *******************************/

%!  action_sentence(+Lookup, ?Action)// is det.
%
%   One action of a tidy plan as an imperative sentence.

action_sentence(Lookup, remove(O)) -->
    [remove], the_object(Lookup, O), ['.'].
action_sentence(Lookup, bring(Category, Placement)) -->
    { category_words(Category, Words) },
    [bring, back, the], Words, placement(Lookup, Placement), ['.'].
action_sentence(Lookup, move(O, Placement)) -->
    [move], the_object(Lookup, O), placement(Lookup, Placement), ['.'].
action_sentence(Lookup, turn(O, Sector)) -->
    [turn], the_object(Lookup, O), [to, face], direction_phrase(Sector), ['.'].

%!  action_sentences(+Lookup, ?Actions)// is det.
%
%   One sentence per action of a plan.

action_sentences(_, []) --> [].
action_sentences(Lookup, [A|As]) --> action_sentence(Lookup, A), action_sentences(Lookup, As).

%!  placement(+Lookup, ?Placement)// is nondet.
%
%   Where an object goes: intrinsic(Ref, Label) in the frame of the oriented object Ref
%   (section 4.3: centre is in front of it), or deictic(Location, Distance) seen by the observer.

placement(Lookup, intrinsic(Ref, left))   --> [to, the, left, of], the_object(Lookup, Ref).
placement(Lookup, intrinsic(Ref, right))  --> [to, the, right, of], the_object(Lookup, Ref).
placement(Lookup, intrinsic(Ref, centre)) --> [in, front, of], the_object(Lookup, Ref).
placement(Lookup, intrinsic(Ref, behind)) --> [behind], the_object(Lookup, Ref).
placement(_, deictic(Location, Distance)) -->
    [to, the], label_words(Location), [of, the], label_words(Distance).

		 /*******************************
		 *     STEPS TO CARRY OUT       *
		 *******************************/

%!  step_sentence(+Step)// is det.
%
%   One step of qsn3d_diff:tidy_steps/5 as an instruction that names its anchor: the object
%   it is placed relative to, or the observer ("you"), with how far ahead of the observer:
%
%       Take away the box in the centre, 1.0 m ahead of you.
%       Bring back the rubbish bin in front of the armchair, 2.1 m ahead of you.
%       Put the armchair back on your right, 3.2 m ahead of you, oriented to the front.
%       Turn the office chair back to face the front, as you see it.
%       Move the stool out of the way for now, on your left, 2.0 m ahead of you.

step_sentence(step(remove, _, Category, _, _, _, replacing(Replaced, Place))) -->
    !,
    [take, away, the], noun(Category), step_place(Place),
    [':', it, replaced, the], noun(Replaced), ['.'].
step_sentence(step(remove, _, Category, _, _, _, Place)) -->
    [take, away, the], noun(Category), step_place(Place), ['.'].
step_sentence(step(bring, _, Category, _, _, _, Place)) -->
    [bring, back, the], noun(Category), step_place(Place), ['.'].
step_sentence(step(move, _, Category, _, _, _, aside(Place))) -->
    !,
    [move, the], noun(Category), [out, of, the, way, for, now, ','], step_place(Place), ['.'].
step_sentence(step(move, _, Category, _, _, _, Place)) -->
    [put, the], noun(Category), [back], step_place(Place), ['.'].
step_sentence(step(turn, _, Category, _, _, _, sector(Sector))) -->
    [turn, the], noun(Category), [back, to, face], direction_phrase(Sector), [',', as, you, see, it, '.'].

%!  step_sentences(+Steps)// is det.
%
%   One sentence per step, in the steps' order.

step_sentences([]) --> [].
step_sentences([S|Ss]) --> step_sentence(S), step_sentences(Ss).

noun(Category) --> { category_words(Category, Words) }, Words.

step_place(place(Where, Ahead, Sector, _)) -->
    step_where(Where), ahead(Ahead), oriented_to(Sector).

step_where(intrinsic(left, Ref))   --> [to, the, left, of, the], noun(Ref).
step_where(intrinsic(right, Ref))  --> [to, the, right, of, the], noun(Ref).
step_where(intrinsic(centre, Ref)) --> [in, front, of, the], noun(Ref).
step_where(intrinsic(behind, Ref)) --> [behind, the], noun(Ref).
step_where(observer(centre)) --> !, [in, the, centre].
step_where(observer(Location)) --> [on, your], label_words(Location).

ahead(Z) -->
    { format(atom(M), '~1f', [abs(Z)]) },
    (   { Z >= 0 } -> [',', M, m, ahead, of, you] ; [',', M, m, behind, you] ).

oriented_to(none) --> !.
oriented_to(Sector) --> [',', oriented, to], direction_phrase(Sector).

		 /*******************************
		 *            NUMBERS           *
		 *******************************/

%!  number_words(+Count)// is det.
%
%   Small counts in words ("two"), larger ones in digits.

number_words(N) -->
    (   { nth0(N, [no, one, two, three, four, five, six, seven, eight, nine, ten], W) }
    ->  [W]
    ;   { atom_number(A, N) }, [A]
    ).
