:- module(qsn3d_janus_terms,
          [ scene_from_dict/2,          % +Dict, -Scene
            param_overrides/2,          % +DictOrList, -Overrides
            option_pairs/2,             % +DictOrList, -Pairs
            dict_atom/4,                % +Dict, +Key, +Default, -Atom
            text_atom/2,                % +Text, -Atom
            python_none/1,              % @Value
            fact_text/2                 % +Fact, -String
          ]).
:- use_module(library(apply)).

/** <module> Janus values to Prolog terms and back: the knowledge base's side of the bridge

Python reaches the knowledge base through janus (`qsn3d.kb.prolog`, the one Python module that
imports janus_swi).  What janus hands over is Python's data as Prolog sees it: a dict is a
Prolog dict, a str a string, a list a list, None the atom 'None' (or @(none), depending on
janus' version).  The rules want terms: atoms for ids, categories and labels, floats for
coordinates, Name=Value lists for parameters.  This module is the one place that converts
between the two; every predicate that Python calls goes through it.

Back towards Python, facts travel as Prolog text (fact_text/2), which `consult/1` reads back.
*/

%!  scene_from_dict(+Dict, -Scene) is det.
%
%   Scene is the scene term of qsn3d_model, scene(Id, Objects, Params), of a scene in the JSON
%   format as janus hands a Python dict over: a Prolog dict with keys id, objects and
%   optionally params; object dicts with id, category, centre, size and facing, where a null
%   facing arrives as the atom 'None'.  The Python side validates the JSON; this only converts.

scene_from_dict(Dict, scene(Id, Objects, Params)) :-
    text_atom(Dict.get(id, scene), Id),
    maplist(object_from_dict, Dict.objects, Objects),
    (   get_dict(params, Dict, ParamDict), is_dict(ParamDict)
    ->  param_overrides(ParamDict, Params)
    ;   Params = []
    ).

object_from_dict(D, object(Id, Category, c(X,Y,Z), s(W,H,L), Facing)) :-
    text_atom(D.id, Id),
    text_atom(D.category, Category),
    D.centre = [X0,Y0,Z0], maplist(to_float, [X0,Y0,Z0], [X,Y,Z]),
    D.size = [W0,H0,L0], maplist(to_float, [W0,H0,L0], [W,H,L]),
    (   get_dict(facing, D, [FX0,FY0,FZ0])
    ->  maplist(to_float, [FX0,FY0,FZ0], [FX,FY,FZ]),
        Facing = f(FX,FY,FZ)
    ;   Facing = none
    ).

to_float(N, F) :- F is float(N).

%!  param_overrides(+DictOrList, -Overrides) is det.
%
%   Overrides is the list of Name=Value of parameter overrides given as a dict (from Python:
%   string values, and strings in list values, become atoms) or already as a list; anything
%   else (None) is no overrides.

param_overrides(Dict, Overrides) :-
    is_dict(Dict),
    !,
    dict_pairs(Dict, _, Pairs),
    maplist(param_from_pair, Pairs, Overrides).
param_overrides(List, Overrides) :-
    is_list(List),
    !,
    Overrides = List.
param_overrides(_, []).

param_from_pair(Key-Value0, Key=Value) :-
    (   is_list(Value0) -> maplist(param_value, Value0, Value)
    ;   param_value(Value0, Value)
    ).
param_value(V0, V) :- ( string(V0) -> atom_string(V, V0) ; V = V0 ).

%!  option_pairs(+DictOrList, -Pairs) is det.
%
%   Pairs is the list of Name=Value of options given as a dict (values as they are) or as a
%   list; anything else is no options.

option_pairs(Options, Pairs) :-
    (   is_dict(Options)
    ->  dict_pairs(Options, _, KVs), maplist(key_value_option, KVs, Pairs)
    ;   is_list(Options) -> Pairs = Options
    ;   Pairs = []
    ).

key_value_option(K-V, K=V).

%!  dict_atom(+Dict, +Key, +Default, -Atom) is det.
%
%   Atom is the value of Key in Dict as an atom, or Default when Dict has no Key.

dict_atom(Dict, Key, Default, Value) :-
    (   get_dict(Key, Dict, Value0) -> text_atom(Value0, Value) ; Value = Default ).

%!  text_atom(+Text, -Atom) is det.
%
%   Atom is Text (an atom, or a string from Python) as an atom.

text_atom(Text, Atom) :-
    (   atom(Text) -> Atom = Text ; atom_string(Atom, Text) ).

%!  python_none(@Value) is semidet.
%
%   Value is how Python's None arrives ('None' or @(none), depending on janus' version), or
%   the atom none.

python_none(Value) :-
    (   Value == 'None' -> true
    ;   Value == @(none) -> true
    ;   Value == none
    ).

%!  fact_text(+Fact, -String) is det.
%
%   String is Fact as Prolog text that `consult/1` reads back: atoms such as 'white-table'
%   quoted, ending in a full stop.

fact_text(Fact, Text) :-
    format(string(Text), '~W.', [Fact, [quoted(true), spacing(next_argument)]]).
