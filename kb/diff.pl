:- module(qsn3d_diff,
          [ scene_correspondence/3,   % +Before, +After, -Pairs
            scene_changes/3,          % +Before, +After, -Changes
            scene_changes/4,          % +Before, +After, +Options, -Changes
            tidy_plan/3,              % +Before, +After, -Plan
            tidy_plan/4,              % +Before, +After, +Options, -Plan
            placement_in/4,           % +Scene, +Object, +Names, -Placement
            diff_option/3,            % +Options, +Name, -Value
            scene_with_params/3,      % +Scene, +Overrides, -Scene
            diff_lookup/3,            % +Before, +After, -Lookup
            diff_text/5,              % +Before, +After, +Changes, +Plan, -Text
            diff_report/7             % +BeforeDict, +AfterDict, +Params, +Options, -Changes, -Plan, -Text
          ]).
:- use_module(library(apply)).
:- use_module(library(lists)).
:- use_module(library(yall)).
:- use_module(library(pairs)).
:- use_module(model).
:- use_module(params, [check_params/1]).
:- use_module(tidy_grammar).
:- use_module(words).
:- use_module(janus_terms, [param_overrides/2, option_pairs/2, fact_text/2]).

/** <module> What changed between two scenes, and how to tidy it back (sections 1, 8 and 9)

The paper's larger goal is "a system able to understand *what* has been changed in space and how
to *reverse* this change" (section 8): the robot of the introduction that puts the living room
back as it was.  Given a reference scene Before and a scene After, both scene terms of
qsn3d_model:

1. scene_correspondence/3 pairs each object of Before with an object of After of the same
   category, minimising the total floor distance of the pairs (an optimal assignment per
   category, by branch and bound; greedy beyond `max_exact` objects of one category);
2. scene_changes/4 lists the changes, compared through the qualitative model:

       moved(ObjA, ObjB, Metres, QualitativeChanges)
       turned(ObjA, ObjB, FromSector, ToSector)
       replaced(ObjA, ObjB)        % an object of another category in the same place
       disappeared(ObjA)
       appeared(ObjB)

   QualitativeChanges holds location_wrt_observer(From, To), distance_wrt_observer(From, To)
   and location_wrt_close_object(RefA, From, To) (From or To `none` when the object is not close
   to the oriented object RefA).  An object is moved when its displacement reaches
   `move_threshold` metres, when its deictic location or distance changed, or when its intrinsic
   location changed with respect to an oriented object that itself stayed put;
3. tidy_plan/4 gives the actions that bring After back to Before:

       remove(ObjB)
       bring(Category, Placement)
       move(ObjB, Placement)
       turn(ObjB, Sector)

   where Placement is intrinsic(Ref, Label) -- Label of location_wrt_close_object/4 in the frame
   of the biggest oriented object close to it in Before (section 5.1 prefers the biggest) -- or
   deictic(Location, Distance) seen by the observer.  Objects are named by their id in After;
   a reference object that must be brought back is named by its id in Before.  Removals come
   first; then each object is placed (brought back or moved, then turned) after the objects it
   is placed relative to; among those ready, brought-back objects first, then oriented before
   non-oriented, bigger before smaller.

Options are a list of Name=Value (or a dict): move_threshold (metres, default 0.15),
replace_distance (metres, default 0.5), max_exact (default 8).
*/

%!  diff_option(+Options, +Name, -Value) is det.
%
%   Value of the diff option Name in Options, or its default.

diff_option(Options, Name, Value) :-
    (   option_pairs(Options, Pairs), memberchk(Name=Value0, Pairs)
    ->  Value = Value0
    ;   default_diff_option(Name, Value)
    ->  true
    ;   existence_error(qsn3d_diff_option, Name)
    ).

default_diff_option(move_threshold, V) :- qsn3d_params:default_param(move_threshold, V).
default_diff_option(replace_distance, V) :- qsn3d_params:default_param(replace_distance, V).
default_diff_option(max_exact, 8).

%!  scene_with_params(+Scene, +Overrides, -Scene2) is det.
%
%   Scene2 is Scene under the parameter Overrides (a list of Name=Value or a dict, as
%   qsn3d_model:scene_json_facts/3 takes them), which take precedence over the scene's own.

scene_with_params(scene(Id, Objects, Own), Overrides0, scene(Id, Objects, Params)) :-
    param_overrides(Overrides0, Overrides),
    findall(N=V, ( member(N=V, Own), \+ memberchk(N=_, Overrides) ), Kept),
    append(Overrides, Kept, Params).

		 /*******************************
		 *        CORRESPONDENCE        *
		 *******************************/

%!  scene_correspondence(+Before, +After, -Pairs) is det.
%
%   Pairs is a list of IdA-IdB: objects of the same category, paired so that the total floor
%   distance between paired centres is least.  With m objects of a category in Before and n in
%   After, min(m,n) pairs are made; the others are unmatched.

scene_correspondence(Before, After, Pairs) :-
    scene_correspondence(Before, After, [], Pairs).

scene_correspondence(Before, After, Options, Pairs) :-
    diff_option(Options, max_exact, MaxExact),
    Before = scene(_, ObjectsA, _),
    After = scene(_, ObjectsB, _),
    findall(C, member(object(_, C, _, _, _), ObjectsA), Cs0),
    sort(Cs0, Categories),
    foldl(category_pairs(ObjectsA, ObjectsB, MaxExact), Categories, Pairs0, []),
    order_like(ObjectsA, Pairs0, Pairs).

category_pairs(ObjectsA, ObjectsB, MaxExact, Category, Pairs, Tail) :-
    findall(Id-C, member(object(Id, Category, C, _, _), ObjectsA), As),
    findall(Id-C, member(object(Id, Category, C, _, _), ObjectsB), Bs),
    length(As, M), length(Bs, N),
    (   M =< N
    ->  assignment(As, Bs, MaxExact, CatPairs)
    ;   assignment(Bs, As, MaxExact, Flipped),
        maplist([B-A, A-B]>>true, Flipped, CatPairs)
    ),
    append(CatPairs, Tail, Pairs).

order_like(ObjectsA, Pairs0, Pairs) :-
    findall(A-B, ( member(object(A, _, _, _, _), ObjectsA), memberchk(A-B, Pairs0) ), Pairs).

%   assignment(+Rows, +Columns, +MaxExact, -Pairs)
%   Each row (Id-Centre) gets a distinct column; |Rows| =< |Columns|.  The total floor
%   distance is least (branch and bound over the rows, columns tried nearest first) when
%   there are at most MaxExact rows, else the pairs are chosen greedily, nearest first.
assignment([], _, _, []) :- !.
assignment(Rows, Columns, MaxExact, Pairs) :-
    length(Rows, N),
    (   N =< MaxExact
    ->  lower_bounds(Rows, Columns, Bounds),
        assign(Rows, Bounds, Columns, 0.0, [], best(1.0e300, []), best(_, Pairs0)),
        reverse(Pairs0, Pairs)
    ;   greedy_assignment(Rows, Columns, Pairs)
    ).

% Bounds: for each row, the sum of the nearest-column distances of the rows after it, so that
% a partial assignment whose cost plus that bound reaches the best so far is abandoned.
lower_bounds(Rows, Columns, Bounds) :-
    maplist(nearest_distance(Columns), Rows, Nearest),
    suffix_sums(Nearest, Bounds).
nearest_distance(Columns, _-C, D) :-
    aggregate_all(min(D0), ( member(_-C2, Columns), floor_distance(C, C2, D0) ), D).
suffix_sums([], []).
suffix_sums([_|Ds], [S|Ss]) :- sum_list(Ds, S), suffix_sums(Ds, Ss).

assign([], [], _, Cost, Acc, best(Cost0, Pairs0), Best) :-
    !,
    (   Cost < Cost0 -> Best = best(Cost, Acc) ; Best = best(Cost0, Pairs0) ).
assign([Row|Rows], [Bound|Bounds], Columns, Cost, Acc, Best0, Best) :-
    Row = RowId-C,
    findall(D-Col, ( member(Col, Columns), Col = _-C2, floor_distance(C, C2, D) ), Ds0),
    keysort(Ds0, Ds),
    foldl(try_column(RowId, Rows, Bounds, Bound, Columns, Cost, Acc), Ds, Best0, Best).

try_column(RowId, Rows, Bounds, Bound, Columns, Cost, Acc, D-Col, Best0, Best) :-
    Cost1 is Cost + D,
    Best0 = best(BestCost, _),
    (   Cost1 + Bound >= BestCost
    ->  Best = Best0
    ;   Col = ColId-_,
        selectchk(Col, Columns, Columns1),
        assign(Rows, Bounds, Columns1, Cost1, [RowId-ColId|Acc], Best0, Best)
    ).

greedy_assignment(Rows, Columns, Pairs) :-
    findall(D-(R-Col), ( member(R-C1, Rows), member(Col-C2, Columns), floor_distance(C1, C2, D) ),
            All0),
    keysort(All0, All),
    pairs_values(All, Candidates),
    greedy(Candidates, [], Pairs0),
    reverse(Pairs0, Pairs).
greedy([], Pairs, Pairs).
greedy([R-C|Cs], Acc, Pairs) :-
    (   ( memberchk(R-_, Acc) ; memberchk(_-C, Acc) )
    ->  greedy(Cs, Acc, Pairs)
    ;   greedy(Cs, [R-C|Acc], Pairs)
    ).

floor_distance(c(X1,_,Z1), c(X2,_,Z2), D) :-
    D is sqrt((X1-X2)**2 + (Z1-Z2)**2).

object_centre(scene(_, Objects, _), Id, Centre) :-
    memberchk(object(Id, _, Centre, _, _), Objects).
object_category(scene(_, Objects, _), Id, Category) :-
    memberchk(object(Id, Category, _, _, _), Objects).

		 /*******************************
		 *            CHANGES           *
		 *******************************/

%!  scene_changes(+Before, +After, -Changes) is det.
%!  scene_changes(+Before, +After, +Options, -Changes) is det.
%
%   Changes are the changes from Before to After (see the module comment): first the moved and
%   turned objects in the order of Before, then replaced, disappeared and appeared objects.

scene_changes(Before, After, Changes) :-
    scene_changes(Before, After, [], Changes).

scene_changes(Before, After, Options, Changes) :-
    scene_correspondence(Before, After, Options, Pairs),
    unmatched(Before, After, Pairs, LostA, NewB),
    replacements(Before, After, Options, LostA, NewB, Replaced),
    findall(A, ( member(A, LostA), \+ memberchk(replaced(A, _), Replaced) ), Lost),
    findall(B, ( member(B, NewB), \+ memberchk(replaced(_, B), Replaced) ), New),
    diff_option(Options, move_threshold, Threshold),
    findall(C, ( member(Pair, Pairs), pair_change(Before, After, Pairs, Threshold, Pair, C) ),
            PairChanges),
    maplist([A, disappeared(A)]>>true, Lost, Disappeared),
    maplist([B, appeared(B)]>>true, New, Appeared),
    append([PairChanges, Replaced, Disappeared, Appeared], Changes).

unmatched(scene(_, ObjectsA, _), scene(_, ObjectsB, _), Pairs, LostA, NewB) :-
    findall(A, ( member(object(A, _, _, _, _), ObjectsA), \+ memberchk(A-_, Pairs) ), LostA),
    findall(B, ( member(object(B, _, _, _, _), ObjectsB), \+ memberchk(_-B, Pairs) ), NewB).

%   replacements(+Before, +After, +Options, +LostA, +NewB, -Replaced)
%   An unmatched object of Before and an unmatched one of After (necessarily of different
%   categories) within replace_distance of each other: nearest pairs first.
replacements(Before, After, Options, LostA, NewB, Replaced) :-
    diff_option(Options, replace_distance, Limit),
    findall(D-(A-B),
            ( member(A, LostA), member(B, NewB),
              object_centre(Before, A, CA), object_centre(After, B, CB),
              floor_distance(CA, CB, D), D =< Limit ),
            Candidates0),
    keysort(Candidates0, Candidates1),
    pairs_values(Candidates1, Candidates),
    greedy(Candidates, [], Pairs0),
    order_like_list(LostA, Pairs0, Pairs),
    maplist([A-B, replaced(A, B)]>>true, Pairs, Replaced).

order_like_list(Order, Pairs0, Pairs) :-
    findall(A-B, ( member(A, Order), memberchk(A-B, Pairs0) ), Pairs).

pair_change(Before, After, Pairs, Threshold, A-B, Change) :-
    (   moved(Before, After, Pairs, Threshold, A-B, Change)
    ;   turned(Before, After, A-B, Change)
    ).

moved(Before, After, Pairs, Threshold, A-B, moved(A, B, Metres, Changes)) :-
    object_centre(Before, A, CA), object_centre(After, B, CB),
    floor_distance(CA, CB, D),
    Metres is round(D * 100) / 100,
    findall(C, observer_change(Before, After, A-B, C), Observer),
    findall(Stayed-C, intrinsic_change(Before, After, Pairs, Threshold, A-B, Stayed, C), Intrinsic),
    (   D >= Threshold
    ->  true
    ;   Observer \== []
    ->  true
    ;   memberchk(stayed-_, Intrinsic)
    ),
    pairs_values(Intrinsic, IntrinsicChanges),
    append(Observer, IntrinsicChanges, Changes).

observer_change(Before, After, A-B, location_wrt_observer(From, To)) :-
    location_wrt_observer(Before, A, From),
    location_wrt_observer(After, B, To),
    From \== To.
observer_change(Before, After, A-B, distance_wrt_observer(From, To)) :-
    distance_wrt_observer(Before, A, From),
    distance_wrt_observer(After, B, To),
    From \== To.

%   intrinsic_change(+Before, +After, +Pairs, +Threshold, +A-B, -Stayed, -Change)
%   The location of A in the frame of an oriented object RefA close to it (in Before, or its
%   counterpart RefB close to B in After) changed.  Stayed is `stayed` when the reference object
%   kept its place and its facing sector, so that the change is this object's doing.
intrinsic_change(Before, After, Pairs, Threshold, A-B, Stayed,
                 location_wrt_close_object(RefA, From, To)) :-
    member(RefA-RefB, Pairs),
    RefA \== A,
    (   is_oriented(Before, yes, RefA, _) -> true ; is_oriented(After, yes, RefB, _) ),
    intrinsic_label(Before, RefA, A, From),
    intrinsic_label(After, RefB, B, To),
    From \== To,
    (   object_centre(Before, RefA, RA), object_centre(After, RefB, RB),
        floor_distance(RA, RB, RD), RD < Threshold,
        is_oriented(Before, _, RefA, Dir), is_oriented(After, _, RefB, Dir)
    ->  Stayed = stayed
    ;   Stayed = moved
    ).

intrinsic_label(Scene, Ref, Object, Label) :-
    (   location_wrt_close_object(Scene, Ref, Object, Label0) -> Label = Label0 ; Label = none ).

turned(Before, After, A-B, turned(A, B, From, To)) :-
    is_oriented(Before, _, A, From),
    is_oriented(After, _, B, To),
    From \== To.

		 /*******************************
		 *           TIDY PLAN          *
		 *******************************/

%!  tidy_plan(+Before, +After, -Plan) is det.
%!  tidy_plan(+Before, +After, +Options, -Plan) is det.
%
%   Plan is the list of actions that bring After back to Before (see the module comment).

tidy_plan(Before, After, Plan) :-
    tidy_plan(Before, After, [], Plan).

tidy_plan(Before, After, Options, Plan) :-
    scene_changes(Before, After, Options, Changes),
    changes_plan(Before, After, Options, Changes, Plan).

changes_plan(Before, After, Options, Changes, Plan) :-
    once(changes_plan_(Before, After, Options, Changes, Plan)).

changes_plan_(Before, After, Options, Changes, Plan) :-
    scene_correspondence(Before, After, Options, Pairs),
    % Objects of Before are named by their counterpart in After, when they have one.
    Names = Pairs,
    findall(remove(B), ( member(C, Changes), ( C = appeared(B) ; C = replaced(_, B) ) ), Removals),
    findall(A-step(bring(Category, P), []),
            ( member(C, Changes), ( C = disappeared(A) ; C = replaced(A, _) ),
              object_category(Before, A, Category),
              placement_in(Before, A, Names, P) ),
            Brings),
    findall(A-step(move(B, P), []),
            ( member(moved(A, B, _, _), Changes), placement_in(Before, A, Names, P) ),
            Moves),
    findall(A-turn(B, Sector),
            ( member(turned(A, B, Sector, _), Changes), Sector \== none ),
            Turns),
    placement_groups(Brings, Moves, Turns, Groups),
    order_groups(Before, Names, Groups, Ordered),
    foldl([_-G, S0, S]>>( group_actions(G, As), append(S0, As, S) ), Ordered, Removals, Plan).

%   A group is everything done to one object of Before: its placement (bring or move) and/or
%   its turn, as group(Placement, Turn) with `none` for a missing part.
placement_groups(Brings, Moves, Turns, Groups) :-
    findall(A, ( member(A-_, Brings) ; member(A-_, Moves) ; member(A-_, Turns) ), As0),
    list_to_set(As0, As),
    findall(A-group(Place, Turn),
            ( member(A, As),
              (   memberchk(A-step(Place0, _), Brings) -> Place = Place0
              ;   memberchk(A-step(Place0, _), Moves) -> Place = Place0
              ;   Place = none
              ),
              ( memberchk(A-Turn0, Turns) -> Turn = Turn0 ; Turn = none ) ),
            Groups).

group_actions(group(Place, Turn), Actions) :-
    exclude(==(none), [Place, Turn], Actions).

%   order_groups(+Before, +Names, +Groups, -Ordered)
%   A group placed relative to the object of another group comes after it; among the groups
%   ready, the best by group_rank/3 first.  A cycle is broken by the best group of the rest.
order_groups(_, _, [], []) :- !.
order_groups(Before, Names, Groups, [G|Ordered]) :-
    pairs_keys(Groups, Pending),
    include(ready(Names, Pending), Groups, Ready0),
    (   Ready0 == [] -> Ready = Groups ; Ready = Ready0 ),
    map_list_to_pairs(group_rank(Before), Ready, Ranked),
    keysort(Ranked, [_-G|_]),
    selectchk(G, Groups, Rest),
    order_groups(Before, Names, Rest, Ordered).

ready(Names, Pending, A-group(Place, _)) :-
    (   placement_reference(Place, RefName),
        reference_object(Names, RefName, RefA),
        RefA \== A,
        memberchk(RefA, Pending)
    ->  fail
    ;   true
    ).

placement_reference(bring(_, intrinsic(Ref, _)), Ref).
placement_reference(move(_, intrinsic(Ref, _)), Ref).

% The object of Before that a reference name denotes (its counterpart's id, or its own).
reference_object(Names, Name, A) :-
    (   memberchk(A0-Name, Names) -> A = A0 ; A = Name ).

group_rank(Before, A-group(Place, _), rank(Kind, Oriented, NegVolume, A)) :-
    ( Place = bring(_, _) -> Kind = 0 ; Kind = 1 ),
    ( is_oriented(Before, yes, A, _) -> Oriented = 0 ; Oriented = 1 ),
    object_volume(Before, A, Volume),
    NegVolume is -Volume.

%!  placement_in(+Scene, +Object, +Names, -Placement) is det.
%
%   Where Object is in Scene, as an action would say it: intrinsic(Ref, Label) for the biggest
%   oriented object close to it (named through Names, a list of Id-Name, when it has a name
%   there), else deictic(Location, Distance).

placement_in(Scene, Object, Names, Placement) :-
    findall(NegVolume-D-(Ref-Label),
            ( location_wrt_close_object(Scene, Ref, Object, Label),
              object_volume(Scene, Ref, Volume), NegVolume is -Volume,
              object_centre(Scene, Ref, CR), object_centre(Scene, Object, CO),
              floor_distance(CR, CO, D) ),
            Candidates),
    (   msort(Candidates, [_-_-(Ref-Label)|_])
    ->  ( memberchk(Ref-Name, Names) -> true ; Name = Ref ),
        Placement = intrinsic(Name, Label)
    ;   location_wrt_observer(Scene, Object, Location),
        distance_wrt_observer(Scene, Object, Distance),
        Placement = deictic(Location, Distance)
    ).

		 /*******************************
		 *            ENGLISH           *
		 *******************************/

%!  diff_lookup(+Before, +After, -Lookup) is det.
%
%   Lookup is the Id-Category list that the grammar needs to name the objects of changes and
%   plans: those of After first, then those of Before (brought-back objects are named by their
%   id in Before).

diff_lookup(scene(_, ObjectsA, _), scene(_, ObjectsB, _), Lookup) :-
    findall(Id-C, member(object(Id, C, _, _, _), ObjectsB), LB),
    findall(Id-C, ( member(object(Id, C, _, _, _), ObjectsA), \+ memberchk(Id-_, LB) ), LA),
    append(LB, LA, Lookup).

%!  diff_text(+Before, +After, +Changes, +Plan, -Text) is det.
%
%   Text is a sentence summarising Changes followed by one sentence per action of Plan.
%   Changes name objects of Before first (their category is the same in both scenes, except
%   for replaced objects, named from their own scene).

diff_text(Before, After, Changes, Plan, Text) :-
    once(diff_text_(Before, After, Changes, Plan, Text)).

diff_text_(Before, After, Changes, Plan, Text) :-
    change_lookup(Before, After, LookupChanges),
    diff_lookup(Before, After, LookupPlan),
    phrase(change_summary(LookupChanges, Changes), Summary),
    phrase(action_sentences(LookupPlan, Plan), PlanWords),
    append(Summary, PlanWords, Tokens),
    words_text(Tokens, Text).

% Changes name A-side objects first (moved, turned, disappeared, replaced(A, _)) and B-side
% ones for appeared and replaced(_, B): Before first, then After.
change_lookup(scene(_, ObjectsA, _), scene(_, ObjectsB, _), Lookup) :-
    findall(Id-C, member(object(Id, C, _, _, _), ObjectsA), LA),
    findall(Id-C, member(object(Id, C, _, _, _), ObjectsB), LB),
    append(LA, LB, Lookup).

%!  diff_report(+BeforeDict, +AfterDict, +Params, +Options, -Changes, -Plan, -Text) is det.
%
%   The diff of two scenes in the JSON format (see qsn3d_model:scene_from_dict/2) under the
%   parameter overrides Params and the diff Options: Changes and Plan as strings of Prolog
%   text (each ending in a full stop), Text the English summary and plan.

diff_report(BeforeDict, AfterDict, Params, Options, ChangeTexts, PlanTexts, Text) :-
    scene_from_dict(BeforeDict, Before0),
    scene_from_dict(AfterDict, After0),
    scene_with_params(Before0, Params, Before),
    scene_with_params(After0, Params, After),
    Before = scene(_, _, PA), After = scene(_, _, PB),
    check_params(PA), check_params(PB),
    option_pairs(Options, OptionList),
    scene_changes(Before, After, OptionList, Changes),
    changes_plan(Before, After, OptionList, Changes, Plan),
    maplist(fact_text, Changes, ChangeTexts),
    maplist(fact_text, Plan, PlanTexts),
    diff_text(Before, After, Changes, Plan, Text).
