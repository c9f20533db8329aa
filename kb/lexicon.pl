:- module(qsn3d_lexicon,
          [ category_noun/2,            % ?Category, ?Words
            category_article/2,         % ?Category, ?Article
            category_plural/2,          % ?Category, ?Words
            lexicon_parent/2,           % ?Category, ?Parent
            category_is_a/2,            % +Category, ?Kind
            category_size_rank/2,       % ?Category, ?Rank
            lexicon_category/1,         % ?Category
            lexicon_word/1              % ?Word
          ]).
:- use_module(library(lists)).

/** <module> The lexicon of G(QSn3D): category -> words

The terminal ⟨Name⟩ of the grammar of section 5.2 of the paper, as data: one line per
category gives its indefinite article, its noun phrase (a list of word tokens, lower case; a
hyphenated name such as `white-table` is one token), its parent category (the paper's
`is_categorized(armChair, chair)`; `none` at the top) and a size rank (1 is the biggest).

The size rank stands in for the objects' volumes when only the paper's facts are known (a
published fact file): it orders the saliency by size and decides which of two oriented
objects is the biggest (section 5.1).  It agrees with the published starting objects of
scenes 1-6 and 9-12; scenes 7 and 8 contradict each other (the white table is the biggest
object in scene 7, the wooden chair in scene 8), so no ranking can give both.

Adding a category is one `category/5` line.  Plurals add an "s" to the last word (all the
paper's nouns are regular); `noun_variant/2` lists other spellings that the parser accepts
(the grammar of section 5.2 writes "wooden chair", the published tables "wooden-chair").
*/

%       Category        Article Noun phrase         Parent  Size rank
category(armChair,      an,     [armchair],         chair,  1).
category(officeChair,   an,     [office, chair],    chair,  2).
category('white-chair', a,      ['white-chair'],    chair,  3).
category('white-table', a,      ['white-table'],    table,  4).
category('wooden-chair', a,     ['wooden-chair'],   chair,  5).
category(stool,         a,      [stool],            none,   6).
category(rubbishBin,    a,      [rubbish, bin],     none,   7).
% Parent categories: the nouns of groups ("two chairs"), and categories in their own right.
category(chair,         a,      [chair],            none,   3).
category(table,         a,      [table],            none,   4).

%   noun_variant(?Category, ?Words): other spellings, accepted when parsing only.
noun_variant(armChair,       [arm, chair]).
noun_variant(armChair,       ['arm-chair']).
noun_variant(officeChair,    ['office-chair']).
noun_variant(rubbishBin,     ['rubbish-bin']).
noun_variant('wooden-chair', [wooden, chair]).
noun_variant('white-chair',  [white, chair]).
noun_variant('white-table',  [white, table]).

%!  lexicon_category(?Category) is nondet.
%
%   Category has an entry in the lexicon.

lexicon_category(Category) :-
    category(Category, _, _, _, _).

%!  category_noun(?Category, ?Words) is nondet.
%
%   Words is a noun phrase (list of tokens) naming Category.  The first solution is the
%   one generation uses; the variants follow.

category_noun(Category, Words) :-
    category(Category, _, Words, _, _).
category_noun(Category, Words) :-
    noun_variant(Category, Words).

%!  category_article(?Category, ?Article) is nondet.
%
%   Article (`a` or `an`) is the indefinite article of Category's noun.

category_article(Category, Article) :-
    category(Category, Article, _, _, _).

%!  category_plural(?Category, ?Words) is nondet.
%
%   Words is the plural noun phrase of Category ("two chairs").

category_plural(Category, Words) :-
    category(Category, _, Singular, _, _),
    append(Front, [Last], Singular),
    atom_concat(Last, s, Lasts),
    append(Front, [Lasts], Words).

%!  lexicon_parent(?Category, ?Parent) is nondet.
%
%   Parent is the parent category of Category in the lexicon's hierarchy.

lexicon_parent(Category, Parent) :-
    category(Category, _, _, Parent, _),
    Parent \== none.

%!  category_is_a(+Category, ?Kind) is nondet.
%
%   Kind is Category or one of its ancestors in the lexicon's hierarchy (an armchair is a
%   chair).  Groups ("two chairs") are made, and read back, with this relation.

category_is_a(Category, Category).
category_is_a(Category, Kind) :-
    lexicon_parent(Category, Parent),
    category_is_a(Parent, Kind).

%!  category_size_rank(?Category, ?Rank) is nondet.
%
%   Rank orders categories by their usual size, 1 the biggest.

category_size_rank(Category, Rank) :-
    category(Category, _, _, _, Rank).

%!  lexicon_word(?Word) is nondet.
%
%   Word is a token of some noun phrase of the lexicon (singular, plural or variant).

lexicon_word(Word) :-
    (   category_noun(_, Words)
    ;   category_plural(_, Words)
    ;   category_article(_, Article), Words = [Article]
    ),
    member(Word, Words).
