/*  The question corpus (tests/fixtures/questions/corpus.txt) through the question grammar and
    its answers (kb/questions.pl), and the grammar run as a generator: every question it
    generates parses back to the same question term.
    Run: swipl -g run_tests -t halt tests/test_question_corpus.pl
*/
:- prolog_load_context(directory, Dir),
   atom_concat(Dir, '/../kb/questions', Questions),
   atom_concat(Dir, '/../kb/question_grammar', Grammar),
   use_module(Questions), use_module(Grammar),
   asserta(test_dir(Dir)).
:- use_module(library(plunit)).
:- use_module(library(http/json)).
:- use_module(library(readutil)).
:- use_module(library(apply)).
:- use_module(library(lists)).

fixture(Name, Path) :- test_dir(Dir), atomic_list_concat([Dir, '/fixtures/questions/', Name], Path).

scenes(Dict) :-
    fixture('scenes.json', Path),
    setup_call_cleanup(open(Path, read, In), json_read_dict(In, Dict), close(In)).

%   corpus_case(-Scene, -Question, -Must, -MustNot): a line of the corpus.
corpus_case(Scene, Question, Must, MustNot) :-
    fixture('corpus.txt', Path),
    read_file_to_string(Path, Text, []),
    split_string(Text, "\n", "", Lines),
    member(Line, Lines),
    \+ sub_string(Line, 0, _, _, "#"),
    split_string(Line, "|", " ", [Scene, Question, MustText, MustNotText]),
    parts(MustText, Must), parts(MustNotText, MustNot).

parts("", []) :- !.
parts(Text, Parts) :- split_string(Text, ";", " ", Parts).

asked(SceneName, Question, Answer) :-
    scenes(D),
    atom_string(Key, SceneName), get_dict(Key, D, Scene),
    ask(Question, Scene, [["t1", D.t1], ["t2", D.t2]], [], Result),
    (   Result = answer(Answer, _) -> true
    ;   Result = error(Message, _), format(user_error, "~n~w: ~q~n  refused: ~w~n", [SceneName, Question, Message]),
        fail
    ).

satisfies(Answer, Must) :-
    (   sub_string(Must, 0, 1, _, "=") -> sub_string(Must, 1, _, 0, Whole), Answer == Whole
    ;   sub_string(Must, 0, 1, _, "^") -> sub_string(Must, 1, _, 0, Start), sub_string(Answer, 0, _, _, Start)
    ;   sub_string(Answer, _, _, _, Must)
    ).
mentions(Answer, Word) :- sub_string(Answer, _, _, _, Word).

:- begin_tests(question_corpus).

test(corpus_has_150_questions) :-
    aggregate_all(count, corpus_case(_, _, _, _), N),
    assertion(N >= 150).

test(answer, [forall(corpus_case(Scene, Question, Must, MustNot))]) :-
    asked(Scene, Question, Answer),
    findall(must(M), ( member(M, Must), \+ satisfies(Answer, M) ), Missed),
    findall(must_not(M), ( member(M, MustNot), mentions(Answer, M) ), Wrong),
    append(Missed, Wrong, Problems),
    (   Problems == [] -> true
    ;   format(user_error, "~n~w: ~q~n  answer: ~w~n  problems: ~q~n", [Scene, Question, Answer, Problems]),
        fail
    ).

:- end_tests(question_corpus).

:- begin_tests(question_generation).

%   Each kind of question the grammar has, generated (at most 40 wordings each), parses back
%   to the same term as its first reading.
test(generated_questions_parse_back, [forall(generated_question(T, Tokens))]) :-
    parse_question(Tokens, Parsed),
    (   Parsed == question(T) -> true
    ;   format(user_error, "~n~q~n  parses as ~q~n", [Tokens, Parsed]), fail
    ).

test(canonical_wording) :-
    question_tokens(where(np([stool])), Ws),
    assertion(Ws == [where, is, the, stool]).

:- end_tests(question_generation).

:- begin_tests(question_suggestions).

test(unreadable_question_has_suggestions) :-
    scenes(D),
    ask("wher is the stool", D.t1, [], [], error(Message, Suggestions)),
    assertion(sub_string(Message, _, _, _, "cannot start with \"wher\"")),
    assertion(sub_string(Message, _, _, _, "Did you mean: where is the stool?")),
    length(Suggestions, N), assertion(between(2, 3, N)),
    assertion(Suggestions = ["where is the stool?"|_]).

test(suggestions_are_questions_of_the_grammar) :-
    scenes(D),
    ask("what near the table", D.t1, [], [], error(_, Suggestions)),
    assertion(memberchk("what is near the table?", Suggestions)),
    forall(member(S, Suggestions),
           ( ask(S, D.t1, [["t1", D.t1], ["t2", D.t2]], [], R), assertion(R = answer(_, _)) )).

:- end_tests(question_suggestions).
