:- module(qsn3d_history,
          [ relative_location/4,      % +Scene, ?Reference, ?Other, ?Label
            deictic_location/4,       % +Scene, ?Reference, ?Other, ?Label
            object_of_kind/3,         % +Scene, +Kind, ?Object
            condition_holds/3,        % +Scene, +Condition, -Witness
            scenes_where/3            % +ScenePairs, +Condition, -Hits
          ]).
:- use_module(library(apply)).
:- use_module(library(lists)).
:- use_module(model).
:- use_module(tidy_grammar, [category_kind/2]).

/** <module> Qualitative relations through a history of scenes

A robot that keeps the scenes it perceived can answer "in which scenes was the stool behind the
armchair?".  A *condition* is one of

    relation(XKind, Label, YKind)   % an X is Label of a Y: left, right, centre (in front), behind
    location(XKind, Label)          % an X is at the deictic location Label (section 4.2)
    distance(XKind, Label)          % an X is at the deictic distance Label (section 4.2)

where a Kind is a category, a parent of categories (chair) or an object id (object_of_kind/3).
relative_location/4 uses the intrinsic frame of an oriented reference object (section 4.3) and,
for a non-oriented one, the deictic frame of the observer (section 2): from the observer's point
of view, an object nearer than the reference is in front of it, one farther is behind it.
Either way only close objects (close_object/3) are located relative to each other.
*/

%!  relative_location(+Scene, ?Reference, ?Other, ?Label) is nondet.
%
%   Other, a close object of Reference, is at Label (left, right, centre = in front, behind) of
%   Reference: in Reference's intrinsic frame when it is oriented, else in the deictic frame.

relative_location(Scene, Reference, Other, Label) :-
    scene_object(Scene, Reference),
    (   is_oriented(Scene, yes, Reference, _)
    ->  location_wrt_close_object(Scene, Reference, Other, Label)
    ;   deictic_location(Scene, Reference, Other, Label)
    ).

%!  deictic_location(+Scene, ?Reference, ?Other, ?Label) is nondet.
%
%   Other, a close object of Reference, is at Label of Reference seen by the observer: the
%   reference's front is the side towards the observer and its left the observer's left.  The
%   sectors are those of the intrinsic frame (intrinsic_front_angle, intrinsic_back_angle).

deictic_location(Scene, Reference, Other, Label) :-
    Scene = scene(_, Objects, _),
    member(object(Reference, _, c(XR,_,ZR), _, _), Objects),
    close_object(Scene, Reference, Other),
    memberchk(object(Other, _, c(XO,_,ZO), _, _), Objects),
    Range is sqrt(XR*XR + ZR*ZR),
    Range > 0,
    DX is XR / Range, DZ is ZR / Range,             % the observer's line of sight
    VX is XO - XR, VZ is ZO - ZR,
    Ahead is -(VX*DX + VZ*DZ),                      % towards the observer
    Leftward is VX*(-DZ) + VZ*DX,                   % the observer's left of (dx,dz) is (-dz,dx)
    direction_label(Scene, Ahead, Leftward, Label).

%!  object_of_kind(+Scene, +Kind, ?Object) is nondet.
%
%   Object of Scene is of Kind: its id, its category, or a kind of its category
%   (qsn3d_tidy_grammar:category_kind/2).

object_of_kind(Scene, id(Id), Id) :-
    !,
    scene_object(Scene, Id).
object_of_kind(Scene, Kind, Object) :-
    is_categorized(Scene, Object, Category),
    once(category_kind(Category, Kind)).

%!  condition_holds(+Scene, +Condition, -Witness) is nondet.
%
%   Condition holds in Scene; Witness is the qualitative fact that shows it.

condition_holds(Scene, relation(XKind, Label, YKind), Witness) :-
    object_of_kind(Scene, YKind, Y),
    object_of_kind(Scene, XKind, X),
    X \== Y,
    relative_location(Scene, Y, X, Label),
    (   is_oriented(Scene, yes, Y, _)
    ->  Witness = location_wrt_close_object(Y, X, Label)
    ;   Witness = deictic_location(Y, X, Label)
    ).
condition_holds(Scene, location(XKind, Label), location_wrt_observer(X, Label)) :-
    object_of_kind(Scene, XKind, X),
    location_wrt_observer(Scene, X, Label).
condition_holds(Scene, distance(XKind, Label), distance_wrt_observer(X, Label)) :-
    object_of_kind(Scene, XKind, X),
    distance_wrt_observer(Scene, X, Label).

%!  scenes_where(+ScenePairs, +Condition, -Hits) is det.
%
%   ScenePairs is a list of Id-Scene; Hits the Id-Witness pairs, in the same order, of the
%   scenes where Condition holds (the first witness of each).

scenes_where(ScenePairs, Condition, Hits) :-
    findall(Id-Witness,
            ( member(Id-Scene, ScenePairs),
              once(condition_holds(Scene, Condition, Witness)) ),
            Hits).
