:- module(qsn3d_categories,
          [ category/1,                 % ?Category
            category_parent/2,          % ?Category, ?Parent
            category_is_a/2,            % +Category, ?Kind
            category_oriented/2,        % ?Category, ?Oriented
            category_article/2,         % ?Category, ?Article
            category_noun/2,            % ?Category, ?Words
            category_plural/2,          % ?Category, ?Words
            category_size_rank/2,       % ?Category, ?Rank
            category_name/2,            % ?Category, ?Words
            category_word/1,            % ?Word
            category_table/1,           % -Rows
            use_taught_categories/1,    % +Rows
            taught_category/1,          % ?Category
            seat_category/1             % ?Category
          ]).
:- use_module(library(apply)).
:- use_module(library(lists)).

/** <module> The category model of QSn3D: one table, read by every other module

Everything the knowledge base knows about a category is stated here, once: its parent in the
hierarchy (`none` at the top), whether objects of the category have a front (the paper's
`is_oriented(no, O, none)` holds for every stool, bin and table of Tables 2-9), the indefinite
article, the noun phrase and its plural (the terminal ⟨Name⟩ of the grammar of section 5.2; a
list of lower-case word tokens, a hyphenated name such as `white-table` is one token) and a size
rank (1 is the biggest).

The hierarchy is the paper's: `is_categorized(armChair, chair)` and
`is_categorized(officeChair, chair)` are its only parent facts.  The published office facts
categorise objects as `white-chair`, `wooden-chair` and `white-table` and state no parent, so
those categories have none here either: the facts (qsn3d_model), the questions and the tidy
plans all read this one hierarchy.  A narrative groups objects ("two chairs", qsn3d_saliency)
by the parents its facts state -- for a scene JSON the ones qsn3d_model states from this
table -- and only by parents this table agrees with, whose words the parser reads back.

The size rank is the usual size order of the categories (1 the biggest), handed to Python with
the table.  No narrative rule reads it (issue 11): from a published fact file there are no
sizes, and a rank cannot stand in for them -- scenes 7 and 8 contradict each other (the white
table is the biggest object in scene 7, the wooden chair in scene 8) -- so the biggest object is
named (`qsn3d narrate --start`); from a scene JSON the objects' own volumes decide
(qsn3d_saliency, rule 1).

Adding a category is one category/7 line.  noun_variant/2 lists other spellings that the
parsers accept (the grammar of section 5.2 writes "wooden chair", the published tables
"wooden-chair").

category_table/1 hands the table to Python (`qsn3d.kb.api.category_table()`), so that
perception reads, for instance, the categories that are never oriented from here.

Taught categories (issue 16): a category the user named when training a model (`qsn3d train`,
its words and knowledge stored in the model file) is asserted as a taught_category/7 row by
use_taught_categories/1 when that model perceives (`qsn3d.kb.api.use_category_words()`), and
category/7 reads those rows after the static table.  A taught row never overrides the table: a
name the table has is skipped, so a model that retrains `armChair` keeps the paper's words.  A
taught category is then narrated, grouped under its parent, parsed, asked about and tidied as
the table's are, for every module reads categories through category/7.
*/

:- dynamic taught_category/7.

%       Category        Parent  Oriented Article Noun              Plural             Size rank
category(armChair,      chair,  yes,     an,     [armchair],       [armchairs],       1).
category(officeChair,   chair,  yes,     an,     [office, chair],  [office, chairs],  2).
category('white-chair', none,   yes,     a,      ['white-chair'],  ['white-chairs'],  3).
category('white-table', none,   no,      a,      ['white-table'],  ['white-tables'],  4).
category('wooden-chair', none,  yes,     a,      ['wooden-chair'], ['wooden-chairs'], 5).
category(stool,         none,   no,      a,      [stool],          [stools],          6).
category(rubbishBin,    none,   no,      a,      [rubbish, bin],   [rubbish, bins],   7).
% The furniture of ordinary rooms (issue 17), beyond the paper's seven.  Ranks may tie.
category(sofa,          none,   yes,     a,      [sofa],           [sofas],           1).
category(bed,           none,   yes,     a,      [bed],            [beds],            1).
category(diningTable,   table,  no,      a,      [dining, table],  [dining, tables],  1).
category(desk,          table,  no,      a,      [desk],           [desks],           2).
category(cabinet,       none,   no,      a,      [cabinet],        [cabinets],        2).
category(coffeeTable,   table,  no,      a,      [coffee, table],  [coffee, tables],  5).
category(diningChair,   chair,  yes,     a,      [dining, chair],  [dining, chairs],  5).
% Parent categories: the nouns of groups ("two chairs"), and categories in their own right.
category(chair,         none,   yes,     a,      [chair],          [chairs],          3).
category(table,         none,   no,      a,      [table],          [tables],          4).
% Taught categories, after the static table (keep this clause the last of category/7).
category(Category, Parent, Oriented, Article, Noun, Plural, Rank) :-
    taught_category(Category, Parent, Oriented, Article, Noun, Plural, Rank).

%   noun_variant(?Category, ?Words): other spellings, accepted when parsing only.
noun_variant(armChair,       [arm, chair]).
noun_variant(armChair,       ['arm-chair']).
noun_variant(officeChair,    ['office-chair']).
noun_variant(rubbishBin,     ['rubbish-bin']).
noun_variant('wooden-chair', [wooden, chair]).
noun_variant('white-chair',  [white, chair]).
noun_variant('white-table',  [white, table]).
noun_variant(sofa,           [couch]).
noun_variant(diningTable,    ['dining-table']).
noun_variant(coffeeTable,    ['coffee-table']).
noun_variant(diningChair,    ['dining-chair']).
noun_variant(cabinet,        [cupboard]).
noun_variant(cabinet,        [sideboard]).
noun_variant(cabinet,        [chest, of, drawers]).

%!  category(?Category) is nondet.
%
%   Category is a category of the model, in the table's order.

category(Category) :-
    category(Category, _, _, _, _, _, _).

%!  category_parent(?Category, ?Parent) is nondet.
%
%   Parent is the parent category of Category (armchairs and office chairs are chairs).

category_parent(Category, Parent) :-
    category(Category, Parent, _, _, _, _, _),
    Parent \== none.

%!  category_is_a(+Category, ?Kind) is nondet.
%
%   Kind is Category or one of its ancestors (an armchair is a chair).  Groups ("two
%   chairs") are made, and read back, with this relation.

category_is_a(Category, Category).
category_is_a(Category, Kind) :-
    category_parent(Category, Parent),
    category_is_a(Parent, Kind).

%!  seat_category(?Category) is nondet.
%
%   Category is a seat: a chair of any kind (a category that is a chair: armchair, office chair,
%   dining chair, a taught chair), the white and the wooden chair (which the paper's table gives
%   no parent), or a stool.  No seat is taller or longer than plausibility_param/2's seat limits
%   (qsn3d_plausibility).

seat_category(Category) :-
    category(Category),
    once(( category_is_a(Category, Kind), seat_kind(Kind) )).

%   seat_kind(?Kind): the categories whose kinds are seats.
seat_kind(chair).
seat_kind('white-chair').
seat_kind('wooden-chair').
seat_kind(stool).

%!  category_oriented(?Category, ?Oriented) is nondet.
%
%   Oriented is `yes` when objects of Category have a front, `no` when they never do.

category_oriented(Category, Oriented) :-
    category(Category, _, Oriented, _, _, _, _).

%!  category_article(?Category, ?Article) is nondet.
%
%   Article (`a` or `an`) is the indefinite article of Category's noun.

category_article(Category, Article) :-
    category(Category, _, _, Article, _, _, _).

%!  category_noun(?Category, ?Words) is nondet.
%
%   Words is the noun phrase (list of tokens) that generation uses for Category.

category_noun(Category, Words) :-
    category(Category, _, _, _, Words, _, _).

%!  category_plural(?Category, ?Words) is nondet.
%
%   Words is the plural noun phrase of Category ("two chairs").

category_plural(Category, Words) :-
    category(Category, _, _, _, _, Words, _).

%!  category_size_rank(?Category, ?Rank) is nondet.
%
%   Rank orders categories by their usual size, 1 the biggest.  Not a saliency: the
%   narratives read the objects' volumes, or a named biggest object (qsn3d_saliency).

category_size_rank(Category, Rank) :-
    category(Category, _, _, _, _, _, Rank).

%!  category_name(?Category, ?Words) is nondet.
%
%   Words name Category when parsing: its noun phrase first, then the other spellings.

category_name(Category, Words) :-
    category_noun(Category, Words).
category_name(Category, Words) :-
    noun_variant(Category, Words).

%!  category_word(?Word) is nondet.
%
%   Word is a token of some noun phrase of the table (singular, plural, variant or article).

category_word(Word) :-
    (   category_name(_, Words)
    ;   category_plural(_, Words)
    ;   category_article(_, Article), Words = [Article]
    ),
    member(Word, Words).

%!  category_table(-Rows) is det.
%
%   Rows is the table as a list of dicts, one per category, as janus hands them to Python:
%   category, parent (`@(none)` at the top), oriented (`@(true)` or `@(false)`), noun,
%   plural and article (strings) and size_rank (an integer).

category_table(Rows) :-
    findall(Row, category_row(Row), Rows).

category_row(_{category: Name, parent: ParentValue, oriented: OrientedValue,
               noun: Noun, plural: Plural, article: ArticleText, size_rank: Rank}) :-
    category(Category, Parent, Oriented, Article, NounWords, PluralWords, Rank),
    atom_string(Category, Name),
    (   Parent == none -> ParentValue = @(none) ; atom_string(Parent, ParentValue) ),
    (   Oriented == yes -> OrientedValue = @(true) ; OrientedValue = @(false) ),
    atom_string(Article, ArticleText),
    atomic_list_concat(NounWords, ' ', NounAtom), atom_string(NounAtom, Noun),
    atomic_list_concat(PluralWords, ' ', PluralAtom), atom_string(PluralAtom, Plural).

%!  use_taught_categories(+Rows) is det.
%
%   The taught categories are exactly Rows (those asserted before are retracted).  Each row is
%   a list [Name, Parent, Oriented, Article, Noun, Plural] of strings (Oriented `yes` or `no`,
%   Parent `none` at the top) as janus hands Python's lists over, Noun and Plural lists of
%   word strings.  A row whose Name the static table has, or whose words are not lower-case
%   atoms, is skipped; a Parent that is no category (of the table or of Rows) becomes `none`.
%   A taught category's size rank is its parent's, else after the table's.

use_taught_categories(Rows) :-
    retractall(taught_category(_, _, _, _, _, _, _)),
    maplist(taught_row, Rows, Terms0),
    exclude(==(skip), Terms0, Terms),
    findall(Name, member(taught(Name, _, _, _, _, _), Terms), Names),
    aggregate_all(max(R), category(_, _, _, _, _, _, R), MaxRank),
    forall(member(taught(Name, Parent0, Oriented, Article, Noun, Plural), Terms),
           (   (   Parent0 == none -> Parent = none
               ;   category(Parent0) -> Parent = Parent0
               ;   memberchk(Parent0, Names) -> Parent = Parent0
               ;   Parent = none
               ),
               (   Parent \== none, category_size_rank(Parent, Rank) -> true ; Rank is MaxRank + 1 ),
               assertz(taught_category(Name, Parent, Oriented, Article, Noun, Plural, Rank))
           )).

taught_row([NameS, ParentS, OrientedS, ArticleS, NounS, PluralS], Term) :-
    atom_string(Name, NameS),
    atom_string(Parent, ParentS),
    atom_string(Oriented, OrientedS),
    atom_string(Article, ArticleS),
    maplist(word_atom, NounS, Noun),
    maplist(word_atom, PluralS, Plural),
    (   \+ category(Name, _, _, _, _, _, _),
        memberchk(Oriented, [yes, no]),
        memberchk(Article, [a, an]),
        Noun = [_|_], Plural = [_|_]
    ->  Term = taught(Name, Parent, Oriented, Article, Noun, Plural)
    ;   Term = skip
    ),
    !.
taught_row(_, skip).

word_atom(String, Word) :-
    atom_string(Word, String),
    atom_codes(Word, Codes),
    Codes = [_|_],
    forall(member(C, Codes), code_type(C, csym) ; C == 0'- ; C == 0'').

%!  taught_category(?Category) is nondet.
%
%   Category is a taught category (asserted by use_taught_categories/1), not one of the table.

taught_category(Category) :-
    taught_category(Category, _, _, _, _, _, _).

