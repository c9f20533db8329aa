:- module(qsn3d_words,
          [ text_tokens/2,              % +Text, -Tokens
            text_words/2,               % +Text, -Words
            words_text/2,               % +Words, -String
            noun_synonym/2              % ?Words, ?Noun
          ]).
:- use_module(library(apply)).
:- use_module(library(lists)).

/** <module> Words and text: the tokens every DCG of the knowledge base reads and writes

The DCGs of the knowledge base (the narratives of qsn3d_grammar, the questions of
qsn3d_questions, the changes and tidy plans of qsn3d_tidy_grammar) run over lists of atoms:
lower-case words and punctuation marks.  This module is the one place that turns text into
such tokens and tokens back into text.

Two readings of text differ only in which characters make words:

  - a *narrative* (text_tokens/2) is read to the character, so that a parse error can say
    where it stopped: words are letters, digits, hyphens and apostrophes (`white-table`,
    `front-right`), every other character that is not white space is a mark of its own;
  - a *question* (text_words/2) is read forgivingly: only white space and the punctuation
    `? ! . , ; : "` separate words (so that `object_3` stays one word), the marks are
    dropped, and contractions are spelt out ("what's" is "what is", "where'd" "where did";
    "isn't" is "is": a negative question asks what the positive one does).

words_text/2 writes tokens as text: words separated by spaces, punctuation attached to the
word before it and "(" to the word after it, the first word of each sentence capitalised.
*/

%!  text_tokens(+Text, -Tokens) is det.
%
%   Tokens are the words (lower case; letters, digits, hyphens and apostrophes) and the
%   punctuation marks of Text, as token(Word, Offset) with Offset the character offset of
%   the token in Text (from 0).

text_tokens(Text, Tokens) :-
    text_to_string(Text, String),
    string_codes(String, Codes),
    scan(Codes, narrative, 0, Scanned),
    maplist(offset_token, Scanned, Tokens).

offset_token(word(Word, Offset), token(Word, Offset)).
offset_token(mark(Mark, Offset), token(Mark, Offset)).

%!  text_words(+Text, -Words) is det.
%
%   Words are the lower-case words of Text read as a question: white space and
%   `? ! . , ; : "` separate words, and contractions are spelt out: a word ending in "'s" is
%   the word and `is` ("'re" are, "'ve" have, "'d" did), "isn't" is `is`.

text_words(Text, Words) :-
    text_to_string(Text, String),
    string_codes(String, Codes),
    scan(Codes, question, 0, Scanned),
    foldl(question_word, Scanned, Words, []).

question_word(word(Word, _), Words, Tail) :-
    expand_is(Word, Words, Tail).
question_word(mark(_, _), Words, Words).

expand_is(Word, Words, Tail) :-
    (   contraction(Word, Full)
    ->  append(Full, Tail, Words)
    ;   sub_atom(Word, B, _, 0, Ending), B > 0, clitic(Ending, Full)
    ->  sub_atom(Word, 0, B, _, Stem),
        ( Full == '' -> Words = [Stem|Tail] ; Words = [Stem, Full|Tail] )
    ;   Words = [Word|Tail]
    ).

%   A question's contractions.  A negative question asks what the positive one does ("isn't
%   the stool on the left?" is answered as "is the stool on the left?"), so "n't" is dropped.
clitic('\'s', is).
clitic('\'re', are).
clitic('\'ve', have).
clitic('\'d', did).
clitic('\'ll', will).
clitic('\'m', am).
clitic('n\'t', '').

contraction('can\'t', [can]).
contraction('won\'t', [will]).
contraction('don\'t', [do]).
contraction('doesn\'t', [does]).
contraction('didn\'t', [did]).
contraction('isn\'t', [is]).
contraction('aren\'t', [are]).
contraction('wasn\'t', [was]).
contraction('weren\'t', [were]).
contraction('hasn\'t', [has]).
contraction('haven\'t', [have]).
contraction('o\'clock', ['o\'clock']).
contraction('i\'m', [i, am]).

%   scan(+Codes, +Reading, +Offset, -Tokens): the words and marks of Codes, as
%   word(Atom, Offset) (lower case) and mark(Atom, Offset).
scan([], _, _, []).
scan([C|Cs], Reading, I, Tokens) :-
    code_reading(Reading, C, Kind),
    (   Kind == space
    ->  I1 is I + 1,
        scan(Cs, Reading, I1, Tokens)
    ;   Kind == word
    ->  word_codes(Cs, Reading, Ws, Rest),
        length(Ws, N),
        atom_codes(Word0, [C|Ws]),
        downcase_atom(Word0, Word),
        Tokens = [word(Word, I)|Tokens1],
        I1 is I + N + 1,
        scan(Rest, Reading, I1, Tokens1)
    ;   char_code(Mark, C),
        Tokens = [mark(Mark, I)|Tokens1],
        I1 is I + 1,
        scan(Cs, Reading, I1, Tokens1)
    ).

word_codes([C|Cs], Reading, [C|Ws], Rest) :-
    code_reading(Reading, C, word),
    !,
    word_codes(Cs, Reading, Ws, Rest).
word_codes(Rest, _, [], Rest).

%   code_reading(+Reading, +Code, -Kind): Code is white space, part of a word or a mark.
code_reading(narrative, C, Kind) :-
    (   code_type(C, space) -> Kind = space
    ;   ( code_type(C, alnum) ; C == 0'- ; C == 0'' ) -> Kind = word
    ;   Kind = mark
    ).
code_reading(question, C, Kind) :-
    (   memberchk(C, ` \t\n\r`) -> Kind = space
    ;   memberchk(C, `?!.,;:"`) -> Kind = mark
    ;   Kind = word
    ).

%!  words_text(+Words, -String) is det.
%
%   String is the text of the tokens Words: the first letter of each sentence capitalised,
%   punctuation attached to the word before it and "(" to the word after it.

words_text(Tokens, String) :-
    capitalise_sentences(Tokens, true, Capitalised),
    join_tokens(Capitalised, Codes, []),
    string_codes(String, Codes).

capitalise_sentences([], _, []).
capitalise_sentences([T|Ts], Start, [C|Cs]) :-
    (   Start == true, \+ punctuation(T) -> capitalise(T, C) ; C = T ),
    (   memberchk(T, ['.', '?', '!']) -> Next = true
    ;   punctuation(T) -> Next = Start
    ;   Next = false
    ),
    capitalise_sentences(Ts, Next, Cs).

capitalise(T, C) :-
    atom_codes(T, [F|Rest]),
    code_type(U, to_upper(F)),
    atom_codes(C, [U|Rest]).

punctuation(T) :- memberchk(T, ['.', ',', ';', ':', '?', '!', ')', '(']).

join_tokens([]) --> [].
join_tokens([T|Ts]) --> atom_codes_dcg(T), join_rest(T, Ts).
join_rest(_, []) --> !.
join_rest(Prev, [T|Ts]) -->
    (   { memberchk(T, ['.', ',', ';', ':', '?', '!', ')']) ; Prev == '(' }
    ->  []
    ;   " "
    ),
    atom_codes_dcg(T), join_rest(T, Ts).
atom_codes_dcg(T, Codes, Tail) :- atom_codes(T, Cs), append(Cs, Tail, Codes).

%!  noun_synonym(?Words, ?Noun) is nondet.
%
%   Words are what people also call the thing that the category model's noun Noun names ("trash
%   can" for "rubbish bin"): read when a question names an object, never generated.  The nouns
%   themselves are the category table's (qsn3d_categories).

noun_synonym([trash, can], [rubbish, bin]).
noun_synonym([trash, bin], [rubbish, bin]).
noun_synonym([trash], [rubbish, bin]).
noun_synonym([waste, bin], [rubbish, bin]).
noun_synonym([wastebasket], [rubbish, bin]).
noun_synonym([waste, basket], [rubbish, bin]).
noun_synonym([wastepaper, basket], [rubbish, bin]).
noun_synonym([dustbin], [rubbish, bin]).
noun_synonym([garbage, can], [rubbish, bin]).
noun_synonym([garbage, bin], [rubbish, bin]).
noun_synonym([litter, bin], [rubbish, bin]).
noun_synonym([desk, chair], [office, chair]).
noun_synonym([swivel, chair], [office, chair]).
noun_synonym([computer, chair], [office, chair]).
noun_synonym([easy, chair], [armchair]).
noun_synonym([armchairs], [armchairs]).
noun_synonym([seat], [chair]).
noun_synonym([seats], [chairs]).
noun_synonym([desk], [table]).
noun_synonym([desks], [tables]).
noun_synonym([stools], [stools]).
noun_synonym([footstool], [stool]).
