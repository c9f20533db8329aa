:- module(qsn3d_agreement,
          [ agrees_with_facts/2,        % +Stated, +Facts
            narrative_agreement/3       % +Stated, +Facts, -Unsupported
          ]).
:- use_module(library(apply)).
:- use_module(library(lists)).
:- use_module(library(pairs)).
:- use_module(library(solution_sequences)).
:- use_module(categories).
:- use_module(saliency).

/** <module> Does a narrative agree with a scene?  Stated facts against a scene's facts

A narrative read back by qsn3d_parsing states facts about objects object_0, object_1, ... in
order of mention; a scene's facts name its own objects.  The narrative agrees with the scene
when its objects can be mapped one to one onto the scene's so that every stated fact holds
(section 7 of the paper asks this of its control narratives).  Categories are checked with
the hierarchy of qsn3d_categories: "a chair" holds of an armchair.
*/

		 /*******************************
		 *          AGREEMENT           *
		 *******************************/

%!  agrees_with_facts(+Stated, +Facts) is semidet.
%
%   The facts Stated (as parse_narrative/2 reads them from a narrative) are true of the
%   scene with facts Facts: there is a one-to-one map from the stated objects onto the
%   scene's objects under which every stated fact holds.  A category holds of an object of
%   that category or of a sub-category; location_between_wrt_observer(O, L1, L2) holds when
%   O's location is L1 or L2; in_between/3 as holds_in_between/4 says.  The map is searched
%   depth first, each fact checked as soon as its objects are mapped: quick when the facts
%   agree, but a narrative that disagrees with a scene of many indistinguishable objects
%   (same category and labels) can take time exponential in their number.

agrees_with_facts(Stated, Facts) :-
    agreement_problem(Stated, Facts, Index, Objects, Stated1, SceneObjects),
    checks_by_object(Objects, Stated1, Checks),
    once(consistent_map(Checks, Index, SceneObjects, [])).

%!  narrative_agreement(+Stated, +Facts, -Unsupported) is semidet.
%
%   Unsupported are the facts of Stated that do not hold of Facts, under the map from stated
%   objects onto the scene's objects that leaves the fewest of them (ids as stated): [] when
%   agrees_with_facts/2 holds.  Otherwise the maps that respect the stated objects' own
%   facts (category, location, distance, orientation) are compared, or, if there are none,
%   those that respect their categories (at most 10,000 of them).  Fails when the narrative
%   does not mention as many objects as the scene has, or no map respects the categories.

narrative_agreement(Stated, Facts, Unsupported) :-
    agreement_problem(Stated, Facts, Index, Objects, Stated1, SceneObjects),
    checks_by_object(Objects, Stated1, Checks),
    (   once(consistent_map(Checks, Index, SceneObjects, []))
    ->  Unsupported = []
    ;   (   agreement_candidates(own_facts, Objects, Stated1, Index, SceneObjects, Candidates),
            Candidates \== []
        ->  true
        ;   agreement_candidates(category, Objects, Stated1, Index, SceneObjects, Candidates)
        ),
        keysort(Candidates, [_-Unsupported|_])
    ).

agreement_problem(Stated, Facts, Index, Objects, Stated1, SceneObjects) :-
    scene_index(Facts, Index),
    exclude(hierarchy_fact, Stated, Stated1),
    findall(O, member(is_categorized(O, _), Stated1), Objects0),
    list_to_set(Objects0, Objects),
    index_objects(Index, SceneObjects),
    length(Objects, N),
    length(SceneObjects, N).

%   A hierarchy fact (is_categorized(armChair, chair)) is the category model's, not the scene's.
hierarchy_fact(is_categorized(Category, _)) :-
    category(Category).

%   checks_by_object(+Objects, +Stated, -Checks): Object-Facts, each stated fact with the
%   last of its objects in the order of Objects, so that it is checked as soon as all its
%   objects are mapped.
checks_by_object(Objects, Stated, Checks) :-
    findall(Last-F,
            ( member(F, Stated),
              F =.. [_|Args],
              findall(I, ( member(A, Args), atom(A), nth0(I, Objects, A) ), Is),
              max_list(Is, Max),
              nth0(Max, Objects, Last)
            ),
            Pairs),
    maplist(object_checks(Pairs), Objects, Checks).

object_checks(Pairs, O, O-Facts) :-
    findall(F, member(O-F, Pairs), Facts).

%   consistent_map(+Checks, +Index, +SceneObjects, +Map0): each stated object maps to a
%   different scene object, and each stated fact holds once its objects are mapped.
consistent_map([], _, _, _).
consistent_map([O-Facts|Checks], Index, SceneObjects, Map0) :-
    select(X, SceneObjects, Rest),
    Map = [O-X|Map0],
    maplist(holds_under(Index, Map), Facts),
    consistent_map(Checks, Index, Rest, Map).

agreement_candidates(Constraint, Objects, Stated, Index, SceneObjects, Candidates) :-
    findall(Count-Missing,
            limit(10000,
                  ( object_map(Objects, Constraint, Stated, Index, SceneObjects, Map),
                    exclude(holds_under(Index, Map), Stated, Missing),
                    length(Missing, Count)
                  )),
            Candidates).

%   object_map(+Objects, +Constraint, +Stated, +Index, +SceneObjects, -Map): Map pairs each
%   stated object with a different scene object of its category (Constraint `category`) or
%   of which all its own facts hold (`own_facts`).
object_map([], _, _, _, _, []).
object_map([O|Os], Constraint, Stated, Index, SceneObjects, [O-X|Map]) :-
    select(X, SceneObjects, Rest),
    forall(( member(F, Stated), own_fact(Constraint, F, O) ),
           holds_under(Index, [O-X], F)),
    object_map(Os, Constraint, Stated, Index, Rest, Map).

own_fact(_, is_categorized(O, _), O).
own_fact(own_facts, Fact, O) :- own_fact(Fact, O).

own_fact(location_wrt_observer(O, _), O).
own_fact(location_between_wrt_observer(O, _, _), O).
own_fact(distance_wrt_observer(O, _), O).
own_fact(is_oriented(_, O, _), O).

holds_under(Index, Map, Fact) :-
    mapped(Fact, Map, Mapped),
    holds(Mapped, Index).

mapped(Fact, Map, Mapped) :-
    Fact =.. [Name|Args],
    maplist(map_argument(Map), Args, MappedArgs, Changed),
    memberchk(true, Changed),
    Mapped =.. [Name|MappedArgs].

map_argument(Map, A, X, true) :- atom(A), memberchk(A-X, Map), !.
map_argument(_, A, A, false).

holds(is_categorized(X, C), Index) :-
    object_property(Index, X, category(C0)),
    category_is_a(C0, C).
holds(location_wrt_observer(X, L), Index) :-
    object_property(Index, X, location(L)).
holds(location_between_wrt_observer(X, L1, L2), Index) :-
    object_property(Index, X, location(L)),
    memberchk(L, [L1, L2]).
holds(distance_wrt_observer(X, D), Index) :-
    object_property(Index, X, distance(D)).
holds(is_oriented(yes, X, Direction), Index) :-
    object_property(Index, X, orientation(Direction)),
    Direction \== none.
holds(is_oriented(no, X, none), Index) :-
    object_property(Index, X, orientation(none)).
holds(close_object(X, Y), Index) :-
    object_property(Index, X, close(Y)), !.
holds(location_wrt_close_object(X, Y, L), Index) :-
    object_property(Index, X, intrinsic(Y, L)), !.
holds(in_between(X, A, B), Index) :-
    (   holds_in_between(Index, X, A, B) ; holds_in_between(Index, X, B, A) ),
    !.
