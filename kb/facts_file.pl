:- module(qsn3d_facts_file,
          [ read_facts_file/2,          % +File, -Facts
            read_facts_text/2,          % +Text, -Facts
            normalise_fact/2,           % +Fact0, -Fact
            scene_fact_indicator/1      % ?Name/Arity
          ]).
:- use_module(library(apply)).
:- use_module(library(lists)).
:- use_module(library(readutil)).

/** <module> Reading facts in the paper's format

The paper prints its facts as Prolog clauses (Tables 2 and 6-9), one per line:

    is_categorized(object_0b, white-table).
    location_wrt_observer(object_0b, left).

Those files are read here as data, never consulted: a fact file is a list of ground terms
of the paper's predicates (Table 1 and location_wrt_close_object/3) and the quantitative
extras of qsn3d_model (object_volume/2, observer_range/2, location_degree/3,
distance_degree/3, in_between/3).  `:- discontiguous` directives, as `qsn3d facts` writes
them, are skipped.

The published facts write `white-table` unquoted, which Prolog reads as the term
white-table, i.e. -(white, table): normalise_fact/2 turns such terms into the atom
'white-table'.

Errors are thrown as error(facts_syntax(Where, Message), _), printed "Where: Message".
*/

:- multifile prolog:error_message//1.

prolog:error_message(facts_syntax(Where, Message)) -->
    [ '~w: ~w'-[Where, Message] ].

%!  scene_fact_indicator(?Name/Arity) is nondet.
%
%   Name/Arity is a predicate that a fact file may hold.

scene_fact_indicator(is_categorized/2).
scene_fact_indicator(location_wrt_observer/2).
scene_fact_indicator(distance_wrt_observer/2).
scene_fact_indicator(close_object/2).
scene_fact_indicator(is_oriented/3).
scene_fact_indicator(location_wrt_close_object/3).
scene_fact_indicator(object_volume/2).
scene_fact_indicator(observer_range/2).
scene_fact_indicator(location_degree/3).
scene_fact_indicator(distance_degree/3).
scene_fact_indicator(in_between/3).

%!  read_facts_file(+File, -Facts) is det.
%
%   Facts are the facts of File, in the file's order, normalised.  Throws
%   error(facts_syntax(Where, Message), _) for anything that is not such a fact.

read_facts_file(File, _) :-
    exists_directory(File),
    !,
    throw(error(facts_syntax(File, 'is a directory, not a fact file'), _)).
read_facts_file(File, Facts) :-
    catch(read_file_to_string(File, Text, [encoding(utf8)]),
          error(Formal, _),
          file_error(File, Formal)),
    read_facts_text(Text, Facts).

file_error(File, existence_error(source_sink, _)) :- !,
    throw(error(facts_syntax(File, 'no such file'), _)).
file_error(File, permission_error(_, _, _)) :- !,
    throw(error(facts_syntax(File, 'cannot be read (permission denied)'), _)).
file_error(_, Formal) :-
    throw(error(Formal, _)).

%!  read_facts_text(+Text, -Facts) is det.
%
%   As read_facts_file/2, for facts held in a string.

read_facts_text(Text, Facts) :-
    setup_call_cleanup(
        open_string(Text, Stream),
        read_clauses(Stream, Facts),
        close(Stream)).

read_clauses(Stream, Facts) :-
    catch(read_term(Stream, Term, [ syntax_errors(error),
                                    variable_names(Variables),
                                    term_position(Position),
                                    module(qsn3d_facts_file)
                                  ]),
          error(syntax_error(What), Context),
          syntax_error(What, Context)),
    stream_position_data(line_count, Position, Line),
    (   Term == end_of_file
    ->  Facts = []
    ;   clause_facts(Term, Variables, Line, Facts, Rest),
        read_clauses(Stream, Rest)
    ).

syntax_error(What, Context) :-
    (   Context = stream(_, Line, _, _)
    ->  format(atom(Where), 'line ~w', [Line])
    ;   Where = 'facts'
    ),
    (   atom(What) -> atomic_list_concat(Words, '_', What), atomic_list_concat(Words, ' ', Why)
    ;   format(atom(Why), '~w', [What])
    ),
    format(atom(Message), 'syntax error: ~w', [Why]),
    throw(error(facts_syntax(Where, Message), _)).

%   clause_facts(+Term, +Variables, +Line, -Facts, ?Tail)
clause_facts((:- discontiguous(_)), _, _, Facts, Facts) :- !.
clause_facts(Term, Variables, Line, [Fact|Facts], Facts) :-
    format(atom(Where), 'line ~w', [Line]),
    (   Variables == [], ground(Term)
    ->  true
    ;   throw(error(facts_syntax(Where, 'a fact must not hold variables'), _))
    ),
    (   callable(Term), functor(Term, Name, Arity), scene_fact_indicator(Name/Arity)
    ->  true
    ;   clause_shape(Term, Shape),
        format(atom(Message), '~w is not a QSn3D fact (is_categorized/2, \c
                               location_wrt_observer/2, distance_wrt_observer/2, \c
                               close_object/2, is_oriented/3, location_wrt_close_object/3 \c
                               or an extra of the model)', [Shape]),
        throw(error(facts_syntax(Where, Message), _))
    ),
    normalise_fact(Term, Fact).

clause_shape(Term, Shape) :-
    (   callable(Term), Term \= (_ :- _), Term \= (:- _)
    ->  functor(Term, Name, Arity), Shape = Name/Arity
    ;   format(atom(Shape), '~q', [Term])
    ).

%!  normalise_fact(+Fact0, -Fact) is det.
%
%   Fact is Fact0 with every argument of the form A-B (atoms) joined into the atom 'A-B':
%   the published `white-table` becomes 'white-table'.

normalise_fact(Fact0, Fact) :-
    Fact0 =.. [Name|Args0],
    maplist(normalise_argument, Args0, Args),
    Fact =.. [Name|Args].

normalise_argument(Term, Atom) :-
    hyphenated(Term, Parts),
    !,
    atomic_list_concat(Parts, -, Atom).
normalise_argument(Term, Term).

hyphenated(A-B, Parts) :-
    atom(B),
    (   atom(A) -> Parts = [A, B]
    ;   hyphenated(A, Front), append(Front, [B], Parts)
    ).
