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
            tidy_steps/5,             % +Before, +After, +Options, -Steps, -Unrestored
            restored_scene/4,         % +Before, +After, +Steps, -Restored
            tidy_step_terms/3,        % +Before, +After, -Steps
            step_term/2,              % +Step, -Term
            diff_answer/5             % +BeforeDict, +AfterDict, +Params, +Options, -Answer
          ]).
:- use_module(library(ordsets)).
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

4. tidy_steps/5 gives the same plan as steps a robot can carry out: in the order to carry
   them out, each with the place to put the object at (its centre and facing in Before),
   anchored on an object already in place that no later step touches (or the observer), for
   no object whose facts did not change and which moved less than `move_threshold`, and
   checked: carried out on After, they must give Before's facts (restored_scene/4), or the
   facts they could not restore are listed.  diff_answer/5 is the whole answer of GET /diff.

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
%   Pairs is a list of IdA-IdB: an object with the same id and category in both scenes is
%   paired with itself; the other objects of a category are paired so that the total floor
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

% An object with the same id and category in both scenes is the same object; the others of
% the category are paired by place.
category_pairs(ObjectsA, ObjectsB, MaxExact, Category, Pairs, Tail) :-
    findall(Id-Id, ( member(object(Id, Category, _, _, _), ObjectsA),
                     memberchk(object(Id, Category, _, _, _), ObjectsB) ), Same),
    findall(Id-C, ( member(object(Id, Category, C, _, _), ObjectsA), \+ memberchk(Id-_, Same) ), As),
    findall(Id-C, ( member(object(Id, Category, C, _, _), ObjectsB), \+ memberchk(Id-_, Same) ), Bs),
    length(As, M), length(Bs, N),
    (   M =< N
    ->  assignment(As, Bs, MaxExact, ByPlace)
    ;   assignment(Bs, As, MaxExact, Flipped),
        maplist([B-A, A-B]>>true, Flipped, ByPlace)
    ),
    append(Same, ByPlace, CatPairs),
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

		 /*******************************
		 *     STEPS TO CARRY OUT       *
		 *******************************/

%!  tidy_steps(+Before, +After, +Options, -Steps, -Unrestored) is det.
%
%   Steps put After back as Before was, in the order to carry them out.  Each is
%
%       step(Action, Object, Category, To, Facing, RelativeTo, Where)
%
%   Action is remove (an object of After that Before lacks), bring (an object of Before that
%   After lacks, named by its id in Before, or that id with a suffix when After already uses
%   it), move (to its centre in Before, To = c(X,Y,Z), with its facing in Before as Facing
%   when it is oriented there) or turn (it stays; Facing is its facing in Before).  To and
%   Facing are `none` when they do not apply; a step with Facing `none` leaves the facing as
%   it is.  Where says it in words for qsn3d_tidy_grammar:step_sentence//1.
%
%   - Minimal: a step is given for an object that moved or turned (scene_changes/4), that
%     is missing or new, or whose facts still differ once the others are put back (then the
%     object of the differing fact that is furthest from its place in Before).
%   - Anchored: RelativeTo is an oriented object, other than Object, close to Object's
%     place, that no later step touches (it stays where it is, or an earlier step put it in
%     place), in whose intrinsic frame Where names Object's place (the biggest such, then
%     the nearest); else `observer`.
%   - Ordered: removals first; then an object is placed when no object still to be moved
%     stands on its place (its footprint), and when the object it is placed relative to in
%     Before is already in place; among those, brought-back objects first, then oriented
%     before non-oriented, bigger before smaller.  When every pending place is taken (two
%     objects that swapped places), the object on the best one's place is first moved out of
%     the way (a move step with Where = aside(Place), to a place nothing stands on and no
%     pending step needs), and put in its own place later.
%   - Checked: the steps are applied to After (restored_scene/4) and the facts of the result,
%     its objects named by their ids in Before, are compared with Before's.  Unrestored is []
%     when they are equal, else missing(Fact) for a fact of Before not restored and
%     extra(Fact) for a fact of the result that Before lacks.

tidy_steps(Before, After, Options, Steps, Unrestored) :-
    once(tidy_steps_(Before, After, Options, Steps, Unrestored)).

tidy_steps_(Before, After, Options, Steps, Unrestored) :-
    scene_correspondence(Before, After, Options, Pairs),
    scene_changes(Before, After, Options, Changes),
    findall(A-move, member(moved(A, _, _, _), Changes), Moved),
    findall(A-turn, ( member(turned(A, _, From, _), Changes), From \== none,
                      \+ memberchk(A-_, Moved) ),
            Turned),
    append(Moved, Turned, Stepped),
    steps_fixpoint(ctx(Before, After, Pairs, Changes), Stepped, Steps, Unrestored).

steps_fixpoint(Ctx, Stepped, Steps, Unrestored) :-
    ordered_steps(Ctx, Stepped, Steps0, Restored),
    Ctx = ctx(Before, _, _, _),
    facts_difference(Before, Restored, Difference),
    (   Difference == []
    ->  Steps = Steps0, Unrestored = []
    ;   foldl(culprit(Ctx), Difference, Stepped, Stepped1),
        Stepped1 \== Stepped
    ->  steps_fixpoint(Ctx, Stepped1, Steps, Unrestored)
    ;   Steps = Steps0, Unrestored = Difference
    ).

%!  restored_scene(+Before, +After, +Steps, -Restored) is det.
%
%   Restored is After with Steps carried out, its objects named by their ids in Before (an
%   object of After that Steps do not touch keeps the id of its counterpart in Before, found
%   by scene_correspondence/3).

restored_scene(Before, After, Steps, Restored) :-
    scene_correspondence(Before, After, Pairs),
    foldl(apply_step, Steps, After, Applied),
    findall(B-A, member(A-B, Pairs), Renames0),
    findall(W-A, ( member(step(bring, W, _, _, _, _, _), Steps), bring_origin(W, Before, A) ), Brought),
    append(Renames0, Brought, Renames),
    rename_scene(Renames, Applied, Restored).

bring_origin(W, scene(_, ObjectsA, _), A) :-
    (   memberchk(object(W, _, _, _, _), ObjectsA)
    ->  A = W
    ;   member(object(A, _, _, _, _), ObjectsA), atom_concat(A, Suffix, W),
        atom_concat('_', _, Suffix)
    ->  true
    ;   A = W
    ).

apply_step(step(remove, O, _, _, _, _, _), scene(Id, Os, P), scene(Id, Os1, P)) :-
    exclude(object_named(O), Os, Os1).
apply_step(step(bring, O, Category, To, Facing, _, Where), scene(Id, Os, P), scene(Id, Os1, P)) :-
    ( Where = place(_, _, _, Size) -> true ; Size = s(0.4, 0.5, 0.4) ),
    append(Os, [object(O, Category, To, Size, Facing)], Os1).
apply_step(step(move, O, _, To, Facing, _, _), scene(Id, Os, P), scene(Id, Os1, P)) :-
    maplist(placed(O, To, Facing), Os, Os1).
apply_step(step(turn, O, _, _, Facing, _, _), scene(Id, Os, P), scene(Id, Os1, P)) :-
    maplist(placed(O, none, Facing), Os, Os1).

placed(O, To, Facing, object(O1, C, Centre0, S, Facing0), object(O1, C, Centre, S, Facing1)) :-
    (   O1 == O
    ->  ( To == none -> Centre = Centre0 ; Centre = To ),
        ( Facing == none -> Facing1 = Facing0 ; Facing1 = Facing )
    ;   Centre = Centre0, Facing1 = Facing0
    ).

rename_scene(Renames, scene(Id, Os, P), scene(Id, Os1, P)) :-
    maplist(renamed(Renames), Os, Os1).

renamed(Renames, object(O, C, X, S, F), object(O1, C, X, S, F)) :-
    ( memberchk(O-O0, Renames) -> O1 = O0 ; O1 = O ).

object_named(Id, object(O, _, _, _, _)) :- O == Id.
object_named_in(Ids, object(O, _, _, _, _)) :- memberchk(O, Ids).
key_is(Key, K-_) :- K == Key.

%   facts_difference(+Before, +Restored, -Difference)
facts_difference(Before, Restored, Difference) :-
    scene_facts(Before, FA0), sort(FA0, FA),
    scene_facts(Restored, FR0), sort(FR0, FR),
    ord_subtract(FA, FR, Missing),
    ord_subtract(FR, FA, Extra),
    findall(missing(F), member(F, Missing), Ms),
    findall(extra(F), member(F, Extra), Es),
    append(Ms, Es, Difference).

%   culprit(+Ctx, +Difference, +Stepped0, -Stepped)
%   The object of a differing fact that is furthest from its place in Before, among those that
%   no step puts exactly back, gets a step (or its turn becomes a move).
culprit(ctx(Before, After, Pairs, _), Difference, Stepped0, Stepped) :-
    ( Difference = missing(Fact) ; Difference = extra(Fact) ),
    !,
    findall(Score-(A-Kind),
            ( fact_object(Fact, A),
              memberchk(A-B, Pairs),
              displacement(Before, After, A-B, Metres, Angle),
              (   memberchk(A-turn, Stepped0) -> Metres > 0, Kind = move
              ;   memberchk(A-_, Stepped0) -> fail
              ;   Metres > 0 -> Kind = move
              ;   Angle > 0, is_oriented(Before, yes, A, _) -> Kind = turn
              ),
              Score is -(Metres + Angle * 0.5) ),
            Candidates),
    (   msort(Candidates, [_-(A-Kind)|_])
    ->  exclude(key_is(A), Stepped0, Rest),
        append(Rest, [A-Kind], Stepped)
    ;   Stepped = Stepped0
    ).

fact_object(location_wrt_observer(O, _), O).
fact_object(distance_wrt_observer(O, _), O).
fact_object(close_object(O, _), O).
fact_object(close_object(_, O), O).
fact_object(is_oriented(_, O, _), O).
fact_object(location_wrt_close_object(O, _, _), O).
fact_object(location_wrt_close_object(_, O, _), O).

% How far an object of After is from its place in Before: metres on the floor, and the angle
% in radians between its facings (pi when only one has a front).
displacement(Before, After, A-B, Metres, Angle) :-
    Before = scene(_, ObjectsA, _), After = scene(_, ObjectsB, _),
    memberchk(object(A, _, CA, _, FA), ObjectsA),
    memberchk(object(B, _, CB, _, FB), ObjectsB),
    floor_distance(CA, CB, Metres),
    facing_angle(FA, FB, Angle).

facing_angle(none, none, 0.0) :- !.
facing_angle(f(X1,_,Z1), f(X2,_,Z2), Angle) :- !,
    D is abs(atan2(X1, Z1) - atan2(X2, Z2)),
    Angle is min(D, 2*pi - D).
facing_angle(_, _, Angle) :- Angle is pi.

%   ordered_steps(+Ctx, +Stepped, -Steps, -Restored)
%   The steps for the objects Stepped (A-move or A-turn, of Before) and for the missing and
%   new objects, in order; Restored is After with them carried out, named as Before.
ordered_steps(ctx(Before, After, Pairs, Changes), Stepped, Steps, Restored) :-
    After = scene(IdB, ObjectsB, ParamsB),
    findall(B, ( member(C, Changes), ( C = appeared(B) ; C = replaced(_, B) ) ), Removed),
    maplist(removal_step(After, Before, Changes), Removed, Removals),
    exclude(object_named_in(Removed), ObjectsB, Kept),
    W0 = scene(IdB, Kept, ParamsB),
    findall(A, ( member(C, Changes), ( C = disappeared(A) ; C = replaced(A, _) ) ), Missing),
    foldl(bring_item(Before, Kept), Missing, Brings, [], _),
    findall(Item, ( member(A-Kind, Stepped), memberchk(A-B, Pairs),
                    pair_item(Before, After, A, B, Kind, Item) ),
            Placings),
    append(Brings, Placings, Items),
    place_items(Items, Before, W0, Placements, W),
    append(Removals, Placements, Steps),
    findall(B-A, member(A-B, Pairs), Renames0),
    findall(W1-A, member(item(A, W1, bring, _, _, _), Brings), Renames1),
    append(Renames0, Renames1, Renames),
    rename_scene(Renames, W, Restored).

removal_step(After, Before, Changes, B,
             step(remove, B, Category, none, none, observer, Where)) :-
    After = scene(_, ObjectsB, _),
    memberchk(object(B, Category, c(_,_,Z), _, _), ObjectsB),
    location_wrt_observer(After, B, Location),
    Place = place(observer(Location), Z, none, none),
    (   memberchk(replaced(A, B), Changes)
    ->  object_category(Before, A, CategoryA),
        Where = replacing(CategoryA, Place)
    ;   Where = Place
    ).

% A brought-back object keeps its id in Before, unless an object that stays in After has it.
bring_item(Before, Kept, A, item(A, W, bring, Centre, Facing, Size), Used0, Used) :-
    Before = scene(_, ObjectsA, _),
    memberchk(object(A, _, Centre, Size, Facing), ObjectsA),
    free_id(A, Kept, Used0, 1, W),
    Used = [W|Used0].

free_id(A, Kept, Used, N, W) :-
    (   N =:= 1 -> W0 = A ; format(atom(W0), '~w_~d', [A, N]) ),
    (   ( memberchk(object(W0, _, _, _, _), Kept) ; memberchk(W0, Used) )
    ->  N1 is N + 1, free_id(A, Kept, Used, N1, W)
    ;   W = W0
    ).

pair_item(Before, After, A, B, Kind, item(A, B, Kind, Target, Facing, Size)) :-
    Before = scene(_, ObjectsA, _), After = scene(_, ObjectsB, _),
    memberchk(object(A, _, CentreA, _, Facing), ObjectsA),
    memberchk(object(B, _, _, Size, _), ObjectsB),
    ( Kind == move -> Target = CentreA ; Target = none ).

%   place_items(+Items, +Before, +W0, -Steps, -W)
%   Items are item(A, WId, Kind, Target, Facing, Size); W0 the scene being tidied.
place_items([], _, W, [], W) :- !.
place_items(Items, Before, W0, [Step|Steps], W) :-
    include(place_free(Items, W0), Items, Free),
    exclude(waiting(Before, Items), Free, Ready),
    (   Ready = [_|_] -> Candidates = Ready
    ;   Free = [_|_] -> Candidates = Free
    ;   Candidates = Items
    ),
    map_list_to_pairs(item_rank(Before), Candidates, Ranked),
    keysort(Ranked, [_-Item|_]),
    (   Free == [],
        aside_step(Items, W0, Item, Step0, W1)
    ->  % Objects that took each other's places: one of them is moved out of the way first.
        Step = Step0,
        place_items(Items, Before, W1, Steps, W)
    ;   selectchk(Item, Items, Rest),
        apply_item(Before, Item, W0, W1),
        item_step(Before, Rest, W1, Item, Step),
        place_items(Rest, Before, W1, Steps, W)
    ).

%   aside_step(+Items, +W0, +Item, -Step, -W)
%   Every pending place is taken: the object still to be moved that stands on Item's place is
%   moved out of the way, 1 to 3 m from where it stands, to a place that no object stands on
%   and that no pending step needs, in front of the observer.
aside_step(Items, W0, item(A, _, _, Target, _, Size), Step, W) :-
    W0 = scene(_, Objects, _),
    member(item(A2, O, move, _, _, _), Items), A2 \== A,
    memberchk(object(O, Category, Centre, SizeO, _), Objects),
    footprints_overlap(Target, Size, Centre, SizeO),
    !,
    Centre = c(X, Y, Z),
    member(Metres, [1.0, 1.5, 2.0, 3.0]),
    member(Degrees, [0, 180, 90, 270, 45, 135, 225, 315]),
    X1 is X + Metres * cos(Degrees * pi / 180),
    Z1 is Z + Metres * sin(Degrees * pi / 180),
    Z1 >= 0.5,
    Spot = c(X1, Y, Z1),
    \+ ( member(object(O2, _, C2, S2, _), Objects), O2 \== O,
         footprints_overlap(Spot, SizeO, C2, S2) ),
    \+ ( member(item(_, O3, Kind, T3, _, S3), Items), Kind \== turn, O3 \== O,
         footprints_overlap(Spot, SizeO, T3, S3) ),
    !,
    maplist(placed(O, Spot, none), Objects, Objects1),
    W0 = scene(Id, _, P), W = scene(Id, Objects1, P),
    location_wrt_observer(W, O, Location),
    Step = step(move, O, Category, Spot, none, observer, aside(place(observer(Location), Z1, none, SizeO))).

footprints_overlap(c(X1,_,Z1), s(W1,_,D1), c(X2,_,Z2), s(W2,_,D2)) :-
    abs(X1 - X2) < (W1 + W2) / 2,
    abs(Z1 - Z2) < (D1 + D2) / 2.

% No object still to be moved stands on the place of Item (their footprints overlap).
place_free(_, _, item(_, _, turn, _, _, _)) :- !.
place_free(Items, W, item(A, _, _, Target, _, Size)) :-
    W = scene(_, Objects, _),
    \+ ( member(item(A2, O, move, _, _, _), Items), A2 \== A,
         memberchk(object(O, _, Centre, SizeO, _), Objects),
         footprints_overlap(Target, Size, Centre, SizeO) ).

% Item is placed relative to an object in Before that is still to be placed.
waiting(Before, Items, item(A, _, Kind, _, _, _)) :-
    Kind \== turn,
    preferred_reference(Before, A, Ref),
    memberchk(item(Ref, _, _, _, _, _), Items),
    Ref \== A.

preferred_reference(Before, A, Ref) :-
    placement_in(Before, A, [], intrinsic(Ref, _)).

item_rank(Before, item(A, _, Kind, _, _, _), rank(K, Oriented, NegVolume, A)) :-
    ( Kind == bring -> K = 0 ; K = 1 ),
    ( is_oriented(Before, yes, A, _) -> Oriented = 0 ; Oriented = 1 ),
    object_volume(Before, A, Volume),
    NegVolume is -Volume.

apply_item(Before, item(A, W, bring, Centre, Facing, Size), scene(Id, Os, P), scene(Id, Os1, P)) :-
    !,
    object_category(Before, A, Category),
    append(Os, [object(W, Category, Centre, Size, Facing)], Os1).
apply_item(_, item(_, W, _, Target, Facing, _), scene(Id, Os, P), scene(Id, Os1, P)) :-
    maplist(placed(W, Target, Facing), Os, Os1).

item_step(_, _, W1, item(_, O, turn, _, Facing, _), step(turn, O, Category, none, Facing, observer, sector(Sector))) :-
    !,
    object_category(W1, O, Category),
    is_oriented(W1, _, O, Sector).
item_step(_, Rest, W1, item(_, O, Kind, Target, Facing, Size),
          step(Kind, O, Category, Target, Facing, RelativeTo, place(Where, Z, Sector, Size))) :-
    object_category(W1, O, Category),
    Target = c(_,_,Z),
    (   is_oriented(W1, yes, O, Sector0) -> Sector = Sector0 ; Sector = none ),
    findall(NegVolume-D-(Ref-Label),
            ( location_wrt_close_object(W1, Ref, O, Label),
              Ref \== O,
              \+ memberchk(item(_, Ref, _, _, _, _), Rest),
              object_volume(W1, Ref, Volume), NegVolume is -Volume,
              object_centre(W1, Ref, CR), floor_distance(CR, Target, D) ),
            Anchors),
    (   msort(Anchors, [_-_-(Ref-Label)|_])
    ->  RelativeTo = Ref,
        object_category(W1, Ref, RefCategory),
        Where = intrinsic(Label, RefCategory)
    ;   RelativeTo = observer,
        location_wrt_observer(W1, O, Location),
        Where = observer(Location)
    ).

%!  tidy_step_terms(+Before, +After, -Steps) is det.
%
%   The steps of tidy_steps/5 (default options) as Action(Object, To, Facing, RelativeTo)
%   terms: remove(box, none, none, observer), move(stool, c(0.1,0.77,2.2), none, armchair).

tidy_step_terms(Before, After, Steps) :-
    tidy_steps(Before, After, [], Steps0, _),
    maplist(step_term, Steps0, Steps).

%!  step_term(+Step, -Term) is det.
%
%   A step of tidy_steps/5 as the term Action(Object, To, Facing, RelativeTo).

step_term(step(Action, O, _, To, Facing, R, _), Term) :-
    Term =.. [Action, O, To, Facing, R].

%!  diff_answer(+BeforeDict, +AfterDict, +Params, +Options, -Answer) is det.
%
%   The diff of two scenes in the JSON format (see qsn3d_model:scene_from_dict/2) under the
%   parameter overrides Params and the diff Options, as a dict: changes and plan (strings of
%   Prolog text, each ending in a full stop), steps (dicts with action, object, category, to, facing,
%   relative_to and text; @(none) for null), verified (true or false), unrestored (the facts
%   the steps could not restore, "missing: F" or "extra: F") and text: the summary of the
%   changes, then one sentence per step.

diff_answer(BeforeDict, AfterDict, Params, Options, Answer) :-
    scene_from_dict(BeforeDict, Before0),
    scene_from_dict(AfterDict, After0),
    scene_with_params(Before0, Params, Before),
    scene_with_params(After0, Params, After),
    Before = scene(_, _, PA), After = scene(_, _, PB),
    check_params(PA), check_params(PB),
    option_pairs(Options, OptionList),
    scene_changes(Before, After, OptionList, Changes),
    changes_plan(Before, After, OptionList, Changes, Plan),
    tidy_steps(Before, After, OptionList, Steps, Unrestored),
    maplist(fact_text, Changes, ChangeTexts),
    maplist(fact_text, Plan, PlanTexts),
    maplist(step_dict, Steps, StepDicts),
    maplist(unrestored_text, Unrestored, UnrestoredTexts),
    ( Unrestored == [] -> Verified = true ; Verified = false ),
    change_lookup(Before, After, Lookup),
    (   Changes == [], Steps \== []
    ->  Summary = [nothing, moved, or, turned, enough, to, count, ',', but, not, every, fact, is, as,
                   it, was, '.']
    ;   phrase(change_summary(Lookup, Changes), Summary)
    ),
    phrase(step_sentences(Steps), StepWords),
    append(Summary, StepWords, Tokens),
    words_text(Tokens, Text),
    Answer = _{changes: ChangeTexts, plan: PlanTexts, steps: StepDicts, verified: Verified,
               unrestored: UnrestoredTexts, text: Text}.

step_dict(Step, _{action: Action, object: O, category: Category, to: To, facing: Facing,
                  relative_to: RelativeTo, text: Text}) :-
    Step = step(Action, O, Category, To0, Facing0, R, _),
    json_vector(To0, To),
    json_vector(Facing0, Facing),
    ( R == observer -> RelativeTo = @(none) ; RelativeTo = R ),
    phrase(step_sentence(Step), Words),
    words_text(Words, Text).

json_vector(none, @(none)).
json_vector(c(X,Y,Z), [X,Y,Z]).
json_vector(f(X,Y,Z), [X,Y,Z]).

unrestored_text(missing(F), Text) :- fact_text(F, T), string_concat("missing: ", T, Text).
unrestored_text(extra(F), Text) :- fact_text(F, T), string_concat("extra: ", T, Text).
