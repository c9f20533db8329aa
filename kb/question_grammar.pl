:- module(qsn3d_question_grammar,
          [ question//1,              % ?Question
            parse_question/2,         % +Tokens, -Result
            question_tokens/2,        % +Question, -Tokens
            generated_question/2,     % -Question, -Tokens
            question_function_word/1  % ?Word
          ]).
:- use_module(library(apply)).
:- use_module(library(lists)).
:- use_module(categories).
:- use_module(words, [noun_synonym/2]).

:- discontiguous body//1.

/** <module> The grammar of questions people ask about a scene and about what changed

question//1 is one relation between a question's meaning and its words (lower-case tokens of
qsn3d_words:text_words/2): phrase/2 parses a question, and run with the meaning bound (or free)
it generates the question's canonical wording, the first rule of each nonterminal.  A meaning is
one of

    where(NP)                       where is the stool / where are the chairs
    facing(NP)                      which way does the sofa face
    what_is(Kind, Condition)        what is near the stool / which chairs are on the left
    superlative(Kind, Measure)      which chair is nearest to me / what's the largest thing
    exists(Kind, Condition)         is there a lamp / are there chairs on the right
    is(NP, Condition)               is the bin behind the sofa / is the stool on the left
    is_facing(NP, Direction)        is the armchair facing me
    faces_object(NP, NP)            is the armchair facing the stool
    which_of(NP, Condition, Condition)  is the stool on the left or on the right
    how_many(Kind, Condition)       how many chairs are there on the left
    describe                        describe the scene / what do you see
    changes(Change, Span)           what changed / what moved / what's gone / what's new
    any_change(Change, Span)        did anything move / is anything missing
    did_change(Change, NP, Span)    has the table moved / did the chair turn
    moved_to(NP, Span)              where did the stool go
    was_where(NP, Span)             where did the stool use to be
    tidy(Which, Span)               how do I put the room back / how do I put the stool back
    compare(Measure, NP, NP)        which is bigger, the stool or the bin
    is_more(Measure, NP, NP)        is the stool closer than the bin
    how_far(NP, NP or none)         how far is the stool (from the bin)
    what_faces(Kind, Direction)     what is facing me / which chairs face me
    relative(NP, NP)                where is the office chair relative to the armchair
    count_is(Comparison, N, Kind, Condition)   are there two chairs / more than one stool
    still_there(NP, Span)           is the bin still there
    stayed(NP, Span)                is the table where it was
    same(Span)                      is the room the same
    was_facing(NP, Span)            which way was the office chair facing before
    how_many_changed(Change, Span)  how many things moved
    when_changed(Change, NP)        when did the stool move
    history(NP, Condition)          in which scenes was the stool behind the armchair
    last_seen(NP, Condition)        when was the stool last on the left / last seen (none)

where NP is np(Words) (the noun's words as asked: "chairs", "office chair", "lamp") or, when
parsing, np(Words, Labels) ("the stool on the left"), Kind is `thing` or an NP, Condition is
`none`, rel(Label, NP) (Label left, right, centre -- in front --, behind or close),
between(NP, NP) or place(Labels) (deictic labels: left, centre, right, foreground,
background), Measure closest, farthest, biggest, smallest, leftmost, rightmost or
closest_to(NP), Direction front (towards the observer), back, left or right, Change changed,
moved, turned, missing, new or replaced, Which `all` or an NP, Comparison exactly, more or
at_least, and Span latest (the scene asked about against the stored one before it), first
(the first stored scene), since(Id), between(Id, Id) or since_time(Time) (Time yesterday,
morning or clock(Hour): the stored scene of that time, by the scenes' time stamps).

Nouns are read as any words that are not words of the grammar (so that "lamp" is read, and
answered "There is no lamp in this scene."); when generating, they come from the category table
(qsn3d_categories), the one source of nouns of the narratives too.  Trailing "now", "here",
"in the room", "please" and articles ("the", "a", "any") are accepted everywhere they fit.
*/

		 /*******************************
		 *            PARSING           *
		 *******************************/

%!  parse_question(+Tokens, -Result) is det.
%
%   Result is question(Q) for the first reading of Tokens, or stopped(Read, At): the words read
%   before the parser gave up and the word where it did (`end` at the end of the question).

parse_question(Tokens, Result) :-
    length(Tokens, N),
    nb_setval(qsn3d_question_reach, N),
    (   phrase(question(Q), Tokens)
    ->  Result = question(Q)
    ;   nb_getval(qsn3d_question_reach, Left),
        Read is N - Left,
        length(Before, Read),
        append(Before, After, Tokens),
        ( After = [At|_] -> true ; At = end ),
        Result = stopped(Before, At)
    ),
    nb_delete(qsn3d_question_reach).

%!  question_tokens(+Question, -Tokens) is semidet.
%
%   Tokens is the canonical wording of Question (the grammar run as a generator).

question_tokens(Question, Tokens) :-
    once(phrase(question(Question), Tokens)).

%!  generated_question(-Question, -Tokens) is nondet.
%
%   Question and its wording Tokens, generated by the grammar: for each rule of question//1,
%   at most 40 wordings (the property that each parses back to Question is tested).

generated_question(Question, Tokens) :-
    clause(body(Template, _, _), _),
    copy_term(Template, Question),
    limit(40, phrase(question(Question), Tokens)).

% reach//0 notes how far the parser got: the shortest remainder at which a word was tried.
reach(S, S) :-
    (   is_list(S), nb_current(qsn3d_question_reach, Min)
    ->  length(S, N),
        ( N < Min -> nb_setval(qsn3d_question_reach, N) ; true )
    ;   true
    ).

w(Word) --> reach, [Word].
ws([]) --> [].
ws([W|Ws]) --> w(W), ws(Ws).

		 /*******************************
		 *           QUESTIONS          *
		 *******************************/

%!  question(?Question)// is nondet.
%
%   Question is the meaning of a question (see the module comment).

question(Q) --> opening, body(Q), closing.

be --> w(is).
be --> w(are).

% When generating, no opening or closing words: each question has one canonical wording.
opening(S0, S) :- ( var(S0) -> S0 = S ; opening_(S0, S) ).
closing(S0, S) :- ( var(S0) -> S0 = S ; closing_(S0, S) ).

opening_ --> [].
opening_ --> w(please).
opening_ --> w(so).
opening_ --> w(and).
opening_ --> w(ok).

closing_ --> [].
closing_ --> trailer, closing_.

trailer --> w(now).
trailer --> w(here).
trailer --> w(please).
trailer --> w(then).
trailer --> w(currently).
trailer --> w(right), w(now).
trailer --> w(at), w(the), w(moment).
trailer --> w(in), room_det, room.
trailer --> w(in), w(here).
trailer --> w(at), w(all).
trailer --> w(from), room_det, room.
trailer --> w(about), room_det, room.
trailer --> w(with), room_det, room.
trailer --> w(and), w(where), w(to).
room_det --> w(the).
room_det --> w(this).
room_det --> w(my).
room --> w(room).
room --> w(scene).
room --> w(picture).
room --> w(image).

% -- describing -------------------------------------------------------------------------
body(describe) --> w(describe), opt_the_scene.
body(describe) --> w(what), do_you, see_verb.
body(describe) --> w(what), be, w(there).
body(describe) --> w(what), be, w(here).
body(describe) --> w(what), be, w(in), room_det, room.
body(describe) --> w(what), be, w(in), w(here).
body(describe) --> w(tell), w(me), w(about), room_det, room.
body(describe) --> w(tell), w(me), w(what), w(you), see_verb.
body(describe) --> w(describe), w(what), w(you), see_verb.
body(how_many(thing, none)) --> w(what), thing_word, do_you, see_verb.
body(how_many(thing, none)) --> w(what), thing_word, be, w(there).
body(how_many(thing, none)) --> list_verb, w(the), thing_word.
body(how_many(thing, none)) --> list_verb, w(everything).
body(where(thing)) --> w(where), be, everything.
body(where(thing)) --> w(where), be, w(the), thing_word.

list_verb --> w(list).
list_verb --> w(name).
list_verb --> w(show), w(me).
everything --> w(everything).
everything --> w(each), w(object).
everything --> w(each), w(thing).
everything --> w(all), w(the), thing_word.

opt_the_scene --> room_det, room.
opt_the_scene --> [].
opt_the_scene --> w(everything).
do_you --> w(do), w(you).
do_you --> w(can), w(you).
see_verb --> w(see).
see_verb --> w(notice).

% -- where --------------------------------------------------------------------------------
body(where(NP)) --> w(where), be, np(NP), opt_located.
body(where(NP)) --> w(where), w(can), w(i), w(find), np(NP).
body(where(NP)) --> w(where), w(do), w(i), w(find), np(NP).
body(where(NP)) --> w(where), w(did), w(you), w(see), np(NP).

opt_located --> [].
opt_located --> w(located).
opt_located --> w(placed).
opt_located --> w(standing).
opt_located --> w(kept).
opt_located --> w(put).

% -- facing -------------------------------------------------------------------------------
body(facing(NP)) --> which_way, w(does), np(NP), face_verb.
body(facing(NP)) --> which_way, w(do), np(NP), face_verb.
body(facing(NP)) --> which_way, be, np(NP), facing_verb.
body(facing(NP)) --> w(where), be, np(NP), facing_verb.
body(facing(NP)) --> w(where), w(does), np(NP), face_verb.
body(facing(NP)) --> w(how), be, np(NP), oriented_verb.
body(facing(NP)) --> w(what), be, w(the), w(orientation), w(of), np(NP).

which_way --> w(which), w(way).
which_way --> w(what), w(way).
which_way --> w(which), w(direction).
which_way --> w(what), w(direction).
which_way --> w(in), w(which), w(direction).
which_way --> w(in), w(what), w(direction).
face_verb --> w(face).
face_verb --> w(point).
face_verb --> w(look).
facing_verb --> w(facing).
facing_verb --> w(pointing).
facing_verb --> w(turned).
facing_verb --> w(oriented).
facing_verb --> w(looking).
oriented_verb --> w(oriented).
oriented_verb --> w(turned).
oriented_verb --> w(facing).

% -- superlatives (before what_is: "what is the closest chair") -----------------------------
% First, the canonical wording of "anything" in the singular ("which object is biggest", not
% "which things is biggest", which the general rule below would generate for thing).
body(superlative(thing, M)) --> w(which), w(object), w(is), opt_the, measure(M).
body(superlative(Kind, M)) --> w(which), kind(Kind), be, opt_the, measure(M).
body(superlative(thing, M)) --> w(what), be, opt_the, measure(M).
body(superlative(Kind, M)) --> w(what), be, w(the), measure_adjective(M0), kind(Kind), complement(M0, M).
body(superlative(Kind, M)) --> w(which), be, w(the), measure_adjective(M0), kind(Kind), complement(M0, M).

% complement(+Adjective, ?Measure): "the closest chair to me", "the nearest object to the table".
complement(M, M) --> [].
complement(closest, closest) --> w(to), me.
complement(closest, closest_to(NP)) --> w(to), np(NP).
complement(farthest, farthest) --> w(from), me.
complement(farthest, farthest) --> w(away), w(from), me.
body(superlative(thing, M)) --> w(which), w(one), be, opt_the, measure(M).
body(superlative(Kind, M)) --> w(which), kind(Kind), be, w(the), measure_adjective(M), kind_again(Kind).

kind_again(_) --> w(one).
kind_again(Kind) --> kind(Kind).

% measure(?M): a superlative with its complement, e.g. "nearest to me", "biggest".
measure(closest) --> measure_adjective(closest), to_me.
measure(closest_to(NP)) --> closest_word, w(to), np(NP).
measure(farthest) --> measure_adjective(farthest), from_me.
measure(M) --> measure_adjective(M).
measure(leftmost) --> w(furthest), w(to), w(the), w(left).
measure(leftmost) --> w(most), w(to), w(the), w(left).
measure(rightmost) --> w(furthest), w(to), w(the), w(right).
measure(rightmost) --> w(most), w(to), w(the), w(right).

measure_adjective(closest) --> closest_word.
measure_adjective(farthest) --> w(farthest).
measure_adjective(farthest) --> w(furthest).
measure_adjective(farthest) --> w(most), w(distant).
measure_adjective(biggest) --> w(biggest).
measure_adjective(biggest) --> w(largest).
measure_adjective(smallest) --> w(smallest).
measure_adjective(smallest) --> w(tiniest).
measure_adjective(leftmost) --> w(leftmost).
measure_adjective(rightmost) --> w(rightmost).
closest_word --> w(closest).
closest_word --> w(nearest).
to_me --> w(to), me.
to_me --> [].
from_me --> w(from), me.
from_me --> w(away).
from_me --> [].
me --> w(me).
me --> w(you).
me --> w(us).
me --> w(the), w(observer).
me --> w(the), w(camera).
me --> w(the), w(robot).

% -- comparisons and distances ------------------------------------------------------------
body(compare(M, A, B)) --> w(which), be, comparative(M), opt_to_me, opt_comma_and, np(A), w(or), np(B).
body(compare(M, A, B)) --> w(which), kind(_), be, comparative(M), opt_to_me, opt_comma_and, np(A), w(or), np(B).
body(compare(M, A, B)) --> w(which), w(one), be, comparative(M), opt_comma_and, np(A), w(or), np(B).
body(compare(M, A, B)) --> w(what), be, comparative(M), opt_comma_and, np(A), w(or), np(B).
body(is_more(M, A, B)) --> be, np(A), comparative(M), opt_to_me, w(than), np(B).
body(how_far(NP, none)) --> w(how), w(far), be, np(NP), opt_away.
body(how_far(NP, Other)) --> w(how), w(far), be, np(NP), w(from), np(Other).
body(how_far(NP, Other)) --> w(how), w(far), w(apart), be, np(NP), w(and), np(Other).

% comparative(?Measure)//: "bigger", "closer", "further away".
comparative(biggest) --> w(bigger).
comparative(biggest) --> w(larger).
comparative(smallest) --> w(smaller).
comparative(closest) --> w(closer).
comparative(closest) --> w(nearer).
comparative(farthest) --> w(farther).
comparative(farthest) --> w(further).
comparative(farthest) --> w(further), w(away).
comparative(farthest) --> w(farther), w(away).
opt_to_me --> [].
opt_to_me --> w(to), me.
opt_to_me --> w(from), me.
opt_away --> [].
opt_away --> w(away).
opt_away --> w(from), me.
opt_away --> w(away), w(from), me.

body(what_faces(thing, D)) --> w(what), be, facing_verb, direction(D).
body(what_faces(Kind, D)) --> w(which), kind(Kind), be, facing_verb, direction(D).
body(what_faces(Kind, D)) --> w(which), kind(Kind), face_verbs, direction(D).
body(what_faces(thing, D)) --> w(what), face_verbs, direction(D).
body(what_faces(thing, D)) --> w(what), be, w(turned), direction(D).
face_verbs --> w(faces).
face_verbs --> w(face).
face_verbs --> w(points).
face_verbs --> w(point).

% -- what / which -------------------------------------------------------------------------
body(what_is(thing, C)) --> w(what), be, condition(C).
body(what_is(Kind, C)) --> w(which), kind(Kind), be, condition(C).
body(what_is(Kind, C)) --> w(what), kind(Kind), be, condition(C).
body(what_is(thing, C)) --> w(what), be, w(there), condition(C).
body(what_is(thing, C)) --> w(what), do_you, see_verb, condition(C).
body(what_is(thing, C)) --> w(which), w(one), be, condition(C).
body(what_is(thing, C)) --> w(what), w(can), w(be), w(found), condition(C).
body(what_is(thing, C)) --> w(what), be, w(standing), condition(C).
body(what_is(thing, rel(close, NP))) --> w(what), be, np(NP), near_word.
body(what_is(thing, rel(centre, NP))) --> w(what), be, np(NP), facing_verb.
body(what_is(thing, rel(centre, NP))) --> w(what), w(does), np(NP), face_verb.
body(relative(NP, Other)) --> w(where), be, np(NP), relative_to, np(Other).
body(count_is(Cmp, N, Kind, C)) --> be, w(there), count(Cmp, N), kind(Kind), opt_condition(C).
body(still_there(NP, Span)) --> be, np(NP), w(still), still_place, span(Span).
body(was_facing(NP, Span)) --> which_way, w(was), np(NP), facing_verb, before_word, span(Span).
body(was_facing(NP, Span)) --> w(how), w(was), np(NP), facing_verb, before_word, span(Span).
body(was_facing(NP, Span)) --> w(where), w(was), np(NP), facing_verb, before_word, span(Span).
body(how_many_changed(Change, Span)) --> w(how), w(many), kind(thing), change_phrase(Change), span(Span).

relative_to --> w(relative), w(to).
relative_to --> w(compared), to_with.
relative_to --> w(in), w(relation), w(to).
relative_to --> w(with), w(respect), w(to).
still_place --> w(there).
still_place --> w(here).
still_place --> w(in), room_det, room.
still_place --> w(around).

% count(?Comparison, ?N)//: "two", "more than one", "at least two".
count(exactly, N) --> number(N).
count(more, N) --> w(more), w(than), number(N).
count(at_least, N) --> w(at), w(least), number(N).
count(more, 1) --> w(several).
count(more, 1) --> w(many).
number(N) --> { nth1(N, [one, two, three, four, five, six, seven, eight, nine, ten], W) }, w(W).
body(exists(thing, C)) --> be, anything_word, condition(C).
body(stayed(NP, Span)) --> be, np(NP), opt_still, w(where), it_was, span(Span).
body(stayed(NP, Span)) --> be, np(NP), opt_still, w(in), w(the), w(same), w(place), span(Span).
body(stayed(NP, Span)) --> be, np(NP), opt_still, w(in), w(its), w(place), span(Span).
body(same(Span)) --> be, the_room, w(the), w(same), span(Span).
body(same(Span)) --> be, w(everything), w(where), it_was, span(Span).
body(same(Span)) --> be, w(everything), w(in), w(place), span(Span).
body(same(Span)) --> be, w(everything), w(still), w(in), w(place), span(Span).
body(same(Span)) --> be, w(everything), w(still), w(where), it_was, span(Span).
body(same(Span)) --> be, w(everything), w(as), w(before), span(Span).

it_was --> w(it), w(was).
it_was --> w(they), w(were).
it_was --> w(it), w(used), w(to), w(be).
it_was --> w(it), w(should), w(be).
near_word --> w(near).
near_word --> w(next), w(to).
near_word --> w(close), w(to).
near_word --> w(beside).
anything_word --> w(anything).
anything_word --> w(something).

% -- yes-no -------------------------------------------------------------------------------
body(exists(Kind, C)) --> be, w(there), any_kind(Kind), opt_condition(C).
body(exists(Kind, C)) --> do_you, see_verb, any_kind(Kind), opt_condition(C).
body(exists(Kind, C)) --> w(do), w(we), w(have), any_kind(Kind), opt_condition(C).
body(is_facing(NP, D)) --> be, np(NP), facing_verb, direction(D).
body(is_facing(NP, D)) --> w(does), np(NP), face_verb, direction(D).
body(faces_object(NP, Other)) --> be, np(NP), facing_verb, towards_opt, np(Other).
body(faces_object(NP, Other)) --> w(does), np(NP), face_verb, towards_opt, np(Other).
towards_opt --> [].
towards_opt --> towards.
body(which_of(NP, C1, C2)) --> be, np(NP), condition(C1), w(or), condition(C2).
body(is(NP, C)) --> be, np(NP), opt_still, condition(C).

opt_still --> [].
opt_still --> w(still).

any_kind(Kind) --> indefinite(Kind), noun(Kind).
any_kind(thing) --> w(anything).
any_kind(thing) --> w(something).
any_kind(Kind) --> kind(Kind).
any_kind(Kind) --> w(any), kind(Kind).

direction(front) --> towards, me.
direction(front) --> me.
direction(back) --> w(away), w(from), me.
direction(back) --> w(away).
direction(left) --> to_the, w(left).
direction(left) --> w(my), w(left).
direction(left) --> w(left).
direction(right) --> to_the, w(right).
direction(right) --> w(my), w(right).
direction(right) --> w(right).
direction(front) --> w(the), w(front).
direction(back) --> w(the), w(back).

towards --> w(towards).
towards --> w(toward).
towards --> w(to).
to_the --> w(to), w(the).
to_the --> w(towards), w(the).

% indefinite(?NP)//: "a" or "an"; generated, the one the noun takes.
indefinite(NP, S0, S) :-
    (   var(S0)
    ->  (   nonvar(NP), NP = np([W|_]), sub_atom(W, 0, 1, _, F), memberchk(F, [a, e, i, o, u])
        ->  S0 = [an|S]
        ;   S0 = [a|S]
        )
    ;   ( S0 = [a|S] ; S0 = [an|S] )
    ).

% -- how many -----------------------------------------------------------------------------
body(how_many(Kind, C)) --> w(how), w(many), count_kind(Kind), there_are, opt_condition(C).
body(how_many(Kind, C)) --> w(how), w(many), count_kind(Kind), be, condition(C).
body(how_many(Kind, C)) --> w(count), w(the), count_kind(Kind), opt_condition(C).

count_kind(Kind) --> kind(Kind).
there_are --> be, w(there).
there_are --> do_you, see_verb.
there_are --> w(there), be.
there_are --> w(do), w(we), w(have).
there_are --> w(can), w(i), w(see).
there_are --> [].

% -- changes over time --------------------------------------------------------------------
body(changes(Change, Span)) --> w(what), change_phrase(Change), span(Span).
body(changes(Change, Span)) --> w(which), kind(_), change_phrase(Change), span(Span).
body(changes(changed, Span)) --> w(what), be, w(the), changes_noun, span(Span).
body(any_change(Change, Span)) --> yes_no_change(Change), span(Span).
body(did_change(Change, NP, Span)) --> did_object(Change, NP), span(Span).
body(was_where(NP, Span)) --> w(where), w(was), np(NP), before_word, span(Span).
body(was_where(NP, Span)) --> w(where), w(did), np(NP), use_to_be, span(Span).
body(was_where(NP, Span)) --> w(where), w(was), np(NP), span_explicit(Span).
body(was_where(NP, Span)) --> w(where), w(used), np(NP), w(to), w(be), span(Span).
body(was_where(NP, latest)) --> w(where), be, np(NP), opt_now, w(compared), to_with, w(before).
opt_now --> [].
opt_now --> w(now).
to_with --> w(to).
to_with --> w(with).
body(moved_to(NP, Span)) --> w(where), w(did), np(NP), w(go), opt_to, span(Span).
body(moved_to(NP, Span)) --> w(where), w(did), np(NP), w(move), opt_to, span(Span).
body(moved_to(NP, Span)) --> w(where), perfect, np(NP), moved_word, opt_to, span(Span).
body(moved_to(NP, Span)) --> w(where), w(has), np(NP), w(been), moved_word, opt_to, span(Span).
body(moved_to(NP, Span)) --> w(where), w(did), someone, w(put), np(NP), span(Span).
body(moved_to(NP, Span)) --> w(where), w(did), someone, w(move), np(NP), opt_to, span(Span).
opt_to --> [].
opt_to --> w(to).
body(moved_to(NP, Span)) --> w(where), w(has), np(NP), w(gone), span(Span).
body(tidy(Which, Span)) --> how_do_i, tidy_phrase(Which), span(Span).
body(tidy(all, Span)) --> w(what), w(should), w(i), w(move), span(Span).
body(tidy(Which, Span)) --> tidy_phrase(Which), span(Span).
body(tidy(NP, Span)) --> w(where), w(should), np(NP), go_be, span(Span).
body(tidy(NP, Span)) --> w(where), w(does), np(NP), w(belong), span(Span).
body(tidy(NP, Span)) --> w(where), w(do), np(NP), w(belong), span(Span).
go_be --> w(go).
go_be --> w(be).
go_be --> w(stand).
go_be --> w(be), w(put).
body(tidy(Which, Span)) --> w(tell), w(me), w(how), w(to), tidy_phrase(Which), span(Span).
body(tidy(all, Span)) --> w(what), w(should), w(i), w(do), span(Span).
body(tidy(all, Span)) --> w(what), w(needs), w(to), w(be), w(moved), w(back), span(Span).
body(tidy(all, Span)) --> w(what), w(needs), w(to), w(be), w(done), span(Span).
body(tidy(all, Span)) --> w(what), w(needs), w(to), w(be), w(moved), span(Span).
body(changes(Change, between(A, B))) -->
    w(what), change_phrase(Change), w(between), scene_word, scene_id(A), w(and), opt_scene_word,
    scene_id(B).
body(tidy(all, between(A, B))) -->
    how_do_i, w(tidy), opt_up, opt_scene_word, scene_id(B), back_to, opt_scene_word, scene_id(A).
body(history(NP, C)) --> w(in), w(which), scene_word, w(was), np(NP), condition(C).
body(history(NP, C)) --> w(in), w(which), scene_word, w(were), np(NP), condition(C).
body(last_seen(NP, C)) --> w(when), w(was), np(NP), w(last), opt_seen, condition(C).
body(last_seen(NP, none)) --> w(when), w(was), np(NP), w(last), w(seen).
body(last_seen(NP, none)) --> w(when), w(did), someone, w(last), w(see), np(NP).
body(last_seen(NP, none)) --> w(when), w(was), np(NP), w(last), w(here).
body(last_seen(NP, C)) --> w(when), w(did), someone, w(last), w(see), np(NP), condition(C).
body(when_changed(Change, NP)) --> w(when), did_object(Change, NP).
body(when_changed(moved, NP)) --> w(when), w(was), np(NP), moved_word.
body(when_changed(moved, NP)) --> w(when), w(did), someone, w(move), np(NP).

changes_noun --> w(changes).
changes_noun --> w(difference).
changes_noun --> w(differences).

% change_phrase(?Change): the verb phrase after "what".
change_phrase(changed) --> w(changed).
change_phrase(changed) --> w(has), w(changed).
change_phrase(changed) --> w(is), w(changed).
change_phrase(changed) --> w(has), w(been), w(changed).
change_phrase(changed) --> be, w(different).
change_phrase(changed) --> w(happened).
change_phrase(changed) --> w(has), w(happened).
change_phrase(moved) --> w(moved).
change_phrase(moved) --> perfect, moved_word.
change_phrase(moved) --> w(got), w(moved).
change_phrase(moved) --> w(did), someone, w(move).
change_phrase(turned) --> w(turned).
change_phrase(turned) --> perfect, turned_word.
change_phrase(turned) --> w(rotated).
change_phrase(missing) --> be, w(missing).
change_phrase(missing) --> be, w(gone).
change_phrase(missing) --> w(disappeared).
change_phrase(missing) --> perfect, removed_word.
change_phrase(missing) --> w(has), w(disappeared).
change_phrase(missing) --> w(has), w(gone).
change_phrase(missing) --> w(went), w(missing).
change_phrase(missing) --> be, w(no), w(longer), w(there).
change_phrase(missing) --> be, w(no), w(longer), w(here).
change_phrase(new) --> be, w(new).
change_phrase(new) --> perfect, added_word.
change_phrase(new) --> w(appeared).
change_phrase(new) --> w(has), w(appeared).
change_phrase(new) --> w(was), w(brought), w(in).
change_phrase(replaced) --> perfect, w(replaced).
change_phrase(replaced) --> w(was), w(swapped).
change_phrase(replaced) --> w(has), w(been), w(swapped).

perfect --> w(was).
perfect --> w(were).
perfect --> w(has), w(been).
perfect --> w(have), w(been).
perfect --> w(is), w(been).            % "what's been moved"
perfect --> w(has).
perfect --> w(have).
perfect --> w(is).
perfect --> w(got).
moved_word --> w(moved).
moved_word --> w(shifted).
moved_word --> w(displaced).
turned_word --> w(turned).
turned_word --> w(rotated).
removed_word --> w(removed).
removed_word --> w(taken), w(away).
removed_word --> w(taken).
removed_word --> w(lost).
added_word --> w(added).
added_word --> w(brought), w(in).
added_word --> w(put), w(in).

% yes_no_change(?Change): "did anything move", "is anything missing".
yes_no_change(changed) --> w(has), anything, w(changed).
yes_no_change(changed) --> w(did), anything, w(change).
yes_no_change(changed) --> be, anything, w(different).
yes_no_change(moved) --> w(did), anything, w(move).
yes_no_change(moved) --> w(has), anything, w(moved).
yes_no_change(moved) --> w(has), anything, w(been), moved_word.
yes_no_change(moved) --> w(was), anything, moved_word.
yes_no_change(moved) --> w(did), w(someone), w(move), w(anything).
yes_no_change(moved) --> w(did), w(anyone), w(move), w(anything).
yes_no_change(turned) --> w(did), anything, w(turn).
yes_no_change(turned) --> w(has), anything, w(turned).
yes_no_change(turned) --> w(has), anything, w(been), turned_word.
yes_no_change(turned) --> w(was), anything, turned_word.
yes_no_change(missing) --> be, anything, w(missing).
yes_no_change(missing) --> be, anything, w(gone).
yes_no_change(missing) --> w(has), anything, w(disappeared).
yes_no_change(missing) --> w(has), anything, w(been), removed_word.
yes_no_change(missing) --> w(was), anything, removed_word.
yes_no_change(missing) --> w(did), anything, w(disappear).
yes_no_change(new) --> be, w(there), anything, w(new).
yes_no_change(new) --> be, anything, w(new).
yes_no_change(new) --> be, w(there), w(any), w(new), thing_word.
yes_no_change(new) --> be, w(there), w(new), thing_word.
yes_no_change(missing) --> be, w(there), w(any), thing_word, w(missing).
yes_no_change(missing) --> be, w(there), thing_word, w(missing).
yes_no_change(missing) --> be, w(there), anything, w(missing).
yes_no_change(missing) --> be, w(there), anything, w(gone).
yes_no_change(new) --> w(has), anything, w(been), added_word.
yes_no_change(new) --> w(was), anything, added_word.
yes_no_change(new) --> w(has), anything, w(appeared).
yes_no_change(replaced) --> w(has), anything, w(been), w(replaced).
yes_no_change(replaced) --> w(was), anything, w(replaced).

anything --> w(anything).
anything --> w(something).
anything --> w(any), w(object).
anything --> w(any), w(objects).
anything --> w(any), w(thing).
anything --> w(any), w(things).

% did_object(?Change, ?NP): "has the table moved", "did the chair turn".
did_object(moved, NP) --> w(has), np(NP), w(moved).
did_object(moved, NP) --> w(did), np(NP), w(move).
did_object(moved, NP) --> w(has), np(NP), w(been), moved_word.
did_object(moved, NP) --> w(was), np(NP), moved_word.
did_object(moved, NP) --> w(have), np(NP), w(moved).
did_object(moved, NP) --> w(have), np(NP), w(been), moved_word.
did_object(moved, NP) --> w(were), np(NP), moved_word.
did_object(moved, NP) --> w(did), someone, w(move), np(NP).
did_object(moved, NP) --> w(has), someone, w(moved), np(NP).
did_object(moved, NP) --> be, np(NP), w(in), w(the), w(same), w(place).
did_object(moved, NP) --> w(did), np(NP), w(change), w(place).
did_object(turned, NP) --> w(has), np(NP), w(turned).
did_object(turned, NP) --> w(did), np(NP), w(turn).
did_object(turned, NP) --> w(has), np(NP), w(been), turned_word.
did_object(turned, NP) --> w(was), np(NP), turned_word.
did_object(turned, NP) --> w(did), someone, w(turn), np(NP).
did_object(turned, NP) --> w(did), np(NP), w(rotate).
did_object(turned, NP) --> w(has), np(NP), w(rotated).
did_object(turned, NP) --> w(did), someone, w(rotate), np(NP).
did_object(changed, NP) --> w(has), np(NP), w(changed).
did_object(changed, NP) --> w(did), np(NP), w(change).
did_object(changed, NP) --> w(has), w(anything), w(happened), w(to), np(NP).
did_object(changed, NP) --> w(what), w(happened), w(to), np(NP).

someone --> w(someone).
someone --> w(anyone).
someone --> w(anybody).
someone --> w(somebody).
someone --> w(you).
someone --> w(i).
someone --> w(we).

before_word --> w(before).
before_word --> w(previously).
before_word --> w(earlier).
before_word --> w(originally).
before_word --> w(at), w(first).
before_word --> w(last), w(time).
before_word --> [].
use_to_be --> w(use), w(to), w(be).
use_to_be --> w(used), w(to), w(be).
use_to_be --> w(stand), before_word.
use_to_be --> w(used), w(to), w(stand).
use_to_be --> w(use), w(to), w(stand).

how_do_i --> w(how), w(do), w(i).
how_do_i --> w(how), w(can), w(i).
how_do_i --> w(how), w(should), w(i).
how_do_i --> w(how), w(do), w(we).
how_do_i --> w(how), w(can), w(we).
how_do_i --> w(how), w(to).
how_do_i --> w(what), w(should), w(i), w(do), w(to).
how_do_i --> w(what), w(do), w(i), w(do), w(to).
how_do_i --> w(what), w(do), w(i), w(need), w(to), w(do), w(to).
how_do_i --> w(what), w(do), w(i), w(have), w(to), w(do), w(to).
how_do_i --> w(what), w(should), w(i), w(do), w(to).
how_do_i --> w(what), w(must), w(i), w(do), w(to).

% tidy_phrase(?Which): "put the room back", "tidy up", "put the stool back".
tidy_phrase(all) --> w(put), the_room, w(back), as_it_was.
tidy_phrase(all) --> w(tidy), w(up), opt_the_room.
tidy_phrase(all) --> w(tidy), opt_the_room.
tidy_phrase(all) --> w(clean), w(up), opt_the_room.
tidy_phrase(all) --> w(restore), the_room.
tidy_phrase(all) --> w(undo), w(the), w(changes).
tidy_phrase(all) --> w(undo), w(this).
tidy_phrase(all) --> w(fix), the_room.
tidy_phrase(all) --> w(get), the_room, w(back), as_it_was.
tidy_phrase(all) --> w(make), the_room, w(look), w(like), w(before).
tidy_phrase(all) --> w(put), w(back), the_room.
tidy_phrase(all) --> w(reset), the_room.
tidy_phrase(NP) --> w(put), np(NP), w(back), as_it_was.
tidy_phrase(NP) --> w(put), w(back), np(NP).

the_room --> room_det, room.
the_room --> w(everything).
the_room --> w(things).
the_room --> w(it).
the_room --> w(it), w(all).
opt_the_room --> [].
opt_the_room --> the_room.
as_it_was --> [].
as_it_was --> w(as), w(it), w(was).
as_it_was --> w(the), w(way), w(it), w(was).
as_it_was --> w(like), w(before).
as_it_was --> w(as), w(before).
as_it_was --> w(where), w(it), w(was).
as_it_was --> w(where), w(they), w(were).
as_it_was --> w(in), w(place).
as_it_was --> w(together).

% span(?Span): which two scenes are compared.
span(latest) --> [].
span(S) --> span_explicit(S).
span_explicit(since_time(T)) --> w(since), time_phrase(T).
span_explicit(since_time(T)) --> w(from), time_phrase(T), w(to), w(now).
span_explicit(since(Id)) --> w(since), opt_scene_word, scene_id(Id).
span_explicit(between(A, B)) --> w(between), opt_scene_word, scene_id(A), w(and), opt_scene_word, scene_id(B).
span_explicit(between(A, B)) --> w(from), opt_scene_word, scene_id(A), w(to), opt_scene_word, scene_id(B).
span_explicit(since(Id)) --> w(in), scene_word, scene_id(Id).
span_explicit(latest) --> w(since), w(last), w(time).
span_explicit(latest) --> w(since), w(then).
span_explicit(latest) --> w(since), w(before).
span_explicit(latest) --> w(since), w(the), w(last), scene_word.
span_explicit(latest) --> w(since), w(the), w(previous), scene_word.
span_explicit(latest) --> w(since), w(earlier).
span_explicit(latest) --> w(recently).
span_explicit(latest) --> w(lately).
span_explicit(latest) --> w(from), w(before).
span_explicit(latest) --> w(than), w(before).
span_explicit(latest) --> w(compared), to_with, w(before).
span_explicit(latest) --> w(in), w(the), w(last), scene_word.
span_explicit(latest) --> w(in), w(the), w(previous), scene_word.
span_explicit(first) --> w(in), w(the), w(first), scene_word.
span_explicit(first) --> w(since), w(the), w(first), scene_word.
span_explicit(first) --> w(at), w(first).
span_explicit(first) --> w(at), w(the), w(start).

%   time_phrase(?Time)//: yesterday, this morning, clock(Hour) ("10 o'clock", "10 am", "3pm",
%   "10:30" read as 10), as the stored scenes' times (UTC) say.
time_phrase(yesterday) --> w(yesterday).
time_phrase(morning) --> w(this), w(morning).
time_phrase(morning) --> w(the), w(morning).
time_phrase(clock(H)) --> hour(H), opt_oclock.
time_phrase(clock(H)) --> hour_pm(H).
time_phrase(clock(H)) --> hour(H0), w(pm), { H is H0 + 12 }.
time_phrase(clock(H)) --> hour(H), w(am).

opt_oclock --> [].
opt_oclock --> w('o\'clock').
opt_oclock --> minutes.

hour(H, S0, S) :-
    (   var(S0) -> ( var(H) -> H = 10 ; true ), atom_number(A, H), S0 = [A|S]
    ;   reach(S0, _), S0 = [A|S], atom(A), atom_number(A, H), integer(H), between(0, 23, H)
    ).
hour_pm(H, S0, S) :-            % "3pm", "10am"
    nonvar(S0), reach(S0, _), S0 = [A|S], atom(A),
    (   atom_concat(N, pm, A), atom_number(N, H0), integer(H0), H0 < 12 -> H is H0 + 12
    ;   atom_concat(N, am, A), atom_number(N, H), integer(H), H =< 12
    ).
minutes(S0, S) :-
    nonvar(S0), S0 = [A|S], atom(A), atom_number(A, M), integer(M), between(0, 59, M).

opt_up --> w(up).
opt_up --> [].
back_to --> w(back), w(to).
back_to --> w(back), w(into).
back_to --> w(to).
back_to --> w(like).
scene_word --> w(scenes).
scene_word --> w(scene).
opt_scene_word --> scene_word.
opt_scene_word --> [].
opt_seen --> w(seen).
opt_seen --> [].

scene_id(Id, S0, S) :-
    (   var(S0)
    ->  member(Id, [s1, s2]), S0 = [Id|S]
    ;   reach(S0, _), S0 = [Id|S], atom(Id), \+ question_function_word(Id), \+ atom_number(Id, _)
    ).

		 /*******************************
		 *   CONDITIONS AND PLACES      *
		 *******************************/

condition(rel(Label, NP)) --> relation(Label), np(NP).
condition(between(A, B)) --> w(between), np(A), w(and), np(B).
condition(place(Labels)) --> place(Labels).

opt_condition(none) --> [].
opt_condition(C) --> condition(C).

%   relation(?Label)//: left, right, centre (in front), behind (qsn3d_history:relative_location/4)
%   and close (close_object/3).
relation(left) --> w(left), w(of).
relation(left) --> side_prep, w(the), w(left), opt_side, w(of).
relation(right) --> w(right), w(of).
relation(right) --> side_prep, w(the), w(right), opt_side, w(of).
relation(centre) --> w(in), w(front), w(of).
relation(centre) --> w(before).
relation(centre) --> w(facing).
relation(behind) --> w(behind).
relation(behind) --> w(at), w(the), w(back), w(of).
relation(behind) --> w(in), w(back), w(of).
relation(close) --> w(near).
relation(close) --> w(near), w(to).
relation(close) --> w(close), w(to).
relation(close) --> w(next), w(to).
relation(close) --> w(beside).
relation(close) --> w(besides).
relation(close) --> w(by).
relation(close) --> w(around).
relation(close) --> w(nearby).
relation(close) --> w(close), w(by).

side_prep --> w(to).
side_prep --> w(on).
side_prep --> w(at).
opt_side --> [].
opt_side --> w(side).
opt_side --> w(hand), w(side).

%   place(?Labels)//: one or two deictic labels (LoRS, then DRS), "on the left in the foreground".
place([L, D]) --> location_place(L), opt_comma_and, distance_place(D), of_the_room.
place([L]) --> location_place(L), of_the_room.
place([D]) --> distance_place(D), of_the_room.
place([L, D]) --> distance_place(D), opt_comma_and, location_place(L), of_the_room.

of_the_room --> [].
of_the_room --> w(of), room_det, room.

opt_comma_and --> [].
opt_comma_and --> w(and).

location_place(left) --> side_prep, w(the), w(left), opt_side.
location_place(centre) --> w(in), w(the), w(centre).
location_place(right) --> side_prep, w(the), w(right), opt_side.
location_place(centre) --> w(in), w(the), w(center).
location_place(centre) --> w(in), w(the), w(middle).
location_place(left) --> w(on), w(your), w(left).
location_place(right) --> w(on), w(your), w(right).
location_place(centre) --> w(at), w(the), w(centre).
location_place(centre) --> w(straight), w(ahead).
location_place(left) --> side_prep, w(the), w(left), w(of), me.
location_place(right) --> side_prep, w(the), w(right), w(of), me.
location_place(left) --> w(on), w(the), w(far), w(left).
location_place(right) --> w(on), w(the), w(far), w(right).
location_place(left) --> w(on), w(my), w(left).
location_place(right) --> w(on), w(my), w(right).
location_place(left) --> w(left).
location_place(right) --> w(right).

distance_place(foreground) --> w(in), w(front), w(of), me.
distance_place(foreground) --> w(in), w(the), w(foreground).
distance_place(background) --> w(in), w(the), w(background).
distance_place(foreground) --> w(at), w(the), w(front).
distance_place(foreground) --> w(in), w(the), w(front).
distance_place(foreground) --> w(in), w(front).
distance_place(foreground) --> w(near), me.
distance_place(foreground) --> w(close), w(to), me.
distance_place(foreground) --> w(nearby).
distance_place(background) --> w(at), w(the), w(back).
distance_place(background) --> w(in), w(the), w(back).
distance_place(background) --> w(far), w(away).
distance_place(background) --> w(far), w(from), me.
distance_place(background) --> w(in), w(the), w(distance).

		 /*******************************
		 *         NOUN PHRASES         *
		 *******************************/

%   kind(?Kind)//: "things", "objects", or a noun phrase.
kind(thing) --> thing_word.
kind(NP) --> opt_article, noun(NP).

thing_word --> w(things).
thing_word --> w(objects).
thing_word --> w(object).
thing_word --> w(thing).
thing_word --> w(items).
thing_word --> w(item).
thing_word --> w(furniture).
thing_word --> w(pieces), w(of), w(furniture).

np(NP) --> article, noun(NP0), np_place(NP0, NP).
np(NP) --> [], noun(NP0), np_place(NP0, NP).

% "the stool on the left": np(Words, Labels), read when parsing only (generated, it would read
% back as a question about a place).
np_place(NP, NP) --> [].
np_place(np(Words), np(Words, Labels), S0, S) :-
    nonvar(S0),
    place(Labels, S0, S).

article --> w(the).
article --> w(a).
article --> w(an).
article --> w(any).
article --> w(some).
article --> w(my).
article --> w(this).
article --> w(that).
article --> w(these).
article --> w(those).
opt_article --> [].
opt_article --> article.
opt_the --> [].
opt_the --> w(the).

%   noun(?np(Words))//: any words that are not the grammar's; generated from the category table.
noun(np(Words), S0, S) :-
    (   var(S0)
    ->  ( var(Words) -> generated_noun(Words) ; true ),
        append(Words, S, S0)
    ;   content_words(Words, S0, S)
    ;   lexicon_noun(Words), append(Words, S, S0)    % "trash can": a noun with a grammar word
    ).

lexicon_noun(Words) :-
    (   noun_synonym(Words, _) ; category_name(_, Words) ; category_plural(_, Words) ),
    member(W, Words), function_word(W), !.

generated_noun(Words) :-
    (   category_noun(_, Words) ; category_plural(_, Words) ; Words = [bin] ; Words = [lamp] ).

content_words([W|Ws]) --> content_word(W), content_more(Ws).
content_more([W|Ws]) --> content_word(W), content_more(Ws).
content_more([]) --> [].
content_word(W) --> reach, [W], { atom(W), \+ question_function_word(W) }.

%!  question_function_word(?Word) is nondet.
%
%   Word is a word of the grammar (every word a rule reads with w//1, collected from the rules
%   themselves when the module is loaded, and a few more), which cannot be part of a noun.

question_function_word(W) :-
    function_word(W).

function_word(W) :-
    grammar_word(W),
    !.
function_word(W) :-
    memberchk(W, [is, are, was, were, be, been, in, on, at, of, to, the, a, an, and, between, what,
                  where, which, how, there, scene, scenes, many, do, does, did, i, tidy, back, into,
                  like, changed, has, have, different, objects, things, object, thing, now, here,
                  please, left, right, behind, front, near, close, next, beside, besides, by,
                  around, nearby, before, facing, face, turned, oriented, pointing, looking,
                  located, placed, standing, kept, put, moved, move, turn, since, from, me, you,
                  us, my, any, some, this, that, these, those, anything, something, still, last,
                  seen, when, why, who, it, way, direction, closest, nearest, farthest, furthest,
                  biggest, largest, smallest, tiniest, leftmost, rightmost, most, one, room, with,
                  foreground, background, centre, center, middle, go, gone, use, used, missing,
                  new, away, far, than, or, not, yes, two, three, four, five, several, relative, apart, compared, first, its, your, each, everything, list, name, yesterday, morning, am, pm, no, then, currently, moment, all, side]).

:- dynamic grammar_word/1.

%   The words of the rules: each w(Word) of a grammar rule (w/3 once translated).
collect_grammar_words :-
    retractall(grammar_word(_)),
    forall(( current_predicate(qsn3d_question_grammar:Name/Arity), Arity >= 2,
             functor(Head, Name, Arity), \+ predicate_property(qsn3d_question_grammar:Head, dynamic),
             clause(qsn3d_question_grammar:Head, Body), body_word(Body, Word), atom(Word),
             \+ grammar_word(Word) ),
           assertz(grammar_word(Word))).

body_word(Body, Word) :-
    sub_term(Sub, Body), compound(Sub), Sub = w(Word, _, _).

:- initialization(collect_grammar_words).
