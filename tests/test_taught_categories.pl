/*  plunit tests of the taught categories (kb/categories.pl, issue 16): the categories a model
    was taught, asserted by use_taught_categories/1, read by category/7 after the static table.

    swipl -g run_tests -t halt tests/test_taught_categories.pl
*/

:- prolog_load_context(directory, Dir),
   directory_file_path(Dir, '../kb/categories', Categories),
   use_module(Categories).
:- use_module(library(plunit)).
:- use_module(library(lists)).

dining_chair(["dining-chair", "chair", "yes", "a", ["dining", "chair"], ["dining", "chairs"]]).
sideboard(["sideboard", "none", "no", "a", ["sideboard"], ["sideboards"]]).

taught(Rows) :- use_taught_categories(Rows).
untaught :- use_taught_categories([]).

:- begin_tests(taught_categories, [cleanup(untaught)]).

test(words_and_parent, [setup((dining_chair(R), taught([R]))),
                        true(Facts == ['dining-chair'-chair-yes-a-[dining, chair]-[dining, chairs]])]) :-
    findall(C-P-O-A-N-Pl, ( C = 'dining-chair', qsn3d_categories:category(C, P, O, A, N, Pl, _) ), Facts).

test(is_a_its_parent, [setup((dining_chair(R), taught([R]))), nondet]) :-
    category_is_a('dining-chair', chair),
    category_parent('dining-chair', chair),
    category_oriented('dining-chair', yes).

test(rank_of_its_parent, [setup((dining_chair(R), taught([R]))), nondet, true(Rank == ChairRank)]) :-
    category_size_rank(chair, ChairRank),
    category_size_rank('dining-chair', Rank).

test(after_the_table, [setup((dining_chair(R), taught([R]))), true(Last == 'dining-chair')]) :-
    findall(C, category(C), Cs),
    last(Cs, Last).

test(name_and_words_for_parsing, [setup((dining_chair(R), taught([R]))), nondet]) :-
    category_name('dining-chair', [dining, chair]),
    category_word(dining).

test(no_parent_at_the_top, [setup((sideboard(R), taught([R]))), fail]) :-
    category_parent(sideboard, _).

test(in_the_table_for_python, [setup((sideboard(R), taught([R]))),
                               true(Noun-Oriented == "sideboard"- @(false))]) :-
    category_table(Rows),
    member(Row, Rows),
    get_dict(category, Row, "sideboard"),
    get_dict(noun, Row, Noun),
    get_dict(oriented, Row, Oriented).

test(replaced_by_the_next_model, [setup((dining_chair(D), sideboard(S), taught([D, S]), taught([S]))),
                                  true(Taught == [sideboard])]) :-
    findall(C, taught_category(C), Taught).

test(none_once_untaught, [setup((dining_chair(R), taught([R]), untaught)), fail]) :-
    category('dining-chair').

test(never_overrides_the_table, [setup(taught([["armChair", "none", "no", "a", ["arm"], ["arms"]]])),
                                 true(Nouns-Taught == [[armchair]]-[])]) :-
    findall(N, category_noun(armChair, N), Nouns),
    findall(C, taught_category(C), Taught).

test(unknown_parent_is_none, [setup(taught([["bench-seat", "pew", "no", "a", ["bench", "seat"], ["bench", "seats"]]])),
                              fail]) :-
    category_parent('bench-seat', _).

test(a_taught_parent, [setup((taught([["seat", "none", "no", "a", ["seat"], ["seats"]],
                                      ["bench-seat", "seat", "no", "a", ["bench", "seat"], ["bench", "seats"]]]))),
                       nondet]) :-
    category_is_a('bench-seat', seat).

test(bad_rows_skipped, [setup(taught([["odd", "none", "maybe", "a", ["odd"], ["odds"]],
                                      ["spaced", "none", "no", "a", ["two words"], ["x"]],
                                      ["empty", "none", "no", "a", [], []]])),
                        true(Taught == [])]) :-
    findall(C, taught_category(C), Taught).

:- end_tests(taught_categories).
