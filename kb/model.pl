:- module(qsn3d_model,
          [ scene_object/2,                 % +Scene, ?Object
            scene_param/3,                  % +Scene, +Name, -Value
            is_categorized/3,               % +Scene, ?Object, ?Category
            location_wrt_observer/3,        % +Scene, ?Object, ?Label
            location_degree/4,              % +Scene, ?Object, ?Label, -Degree
            distance_wrt_observer/3,        % +Scene, ?Object, ?Label
            distance_degree/4,              % +Scene, ?Object, ?Label, -Degree
            close_object/3,                 % +Scene, ?Object, ?Other
            is_oriented/4,                  % +Scene, ?Answer, ?Object, ?Direction
            location_wrt_close_object/4,    % +Scene, ?Oriented, ?Other, ?Label
            direction_label/4,              % +Scene, +Ahead, +Leftward, -Label
            in_between/4,                   % +Scene, ?Object, ?A, ?B
            object_volume/3,                % +Scene, ?Object, -Volume
            observer_range/3,               % +Scene, ?Object, -Range
            object_facts/3,                 % +Scene, ?Object, -Facts
            scene_facts/2,                  % +Scene, -Facts
            scene_extras/2,                 % +Scene, -Extras
            scene_json_facts/3,             % +Dict, +Params, -Facts
            scene_json_clauses/4            % +Dict, +Params, -Clauses, -Terms
          ]).
:- use_module(library(apply)).
:- use_module(library(lists)).
:- use_module(params).
:- reexport(categories, [category_parent/2]).
:- reexport(janus_terms, [scene_from_dict/2]).
:- use_module(janus_terms, [param_overrides/2, fact_text/2]).

/** <module> The QSn3D qualitative model: perceived objects to qualitative facts

Perception hands the knowledge base quantitative *perceived objects*; every qualitative fact
of Table 1 of the paper is derived here, never stored.  A scene is the term

    scene(Id, Objects, Params)

where Objects is a list of object(Id, Category, c(X,Y,Z), s(W,H,D), Facing), Facing is
`none` or f(FX,FY,FZ), and Params a list of Name=Value overrides of qsn3d_params.
Coordinates are the observer's floor frame in metres: x to the observer's right, y down,
z forward along the floor.  scene_from_dict/2 (of qsn3d_janus_terms, re-exported here) makes
the term of a scene in the JSON format.

Beyond the paper (its future work, section 9): location_degree/4 and distance_degree/4 give a
graded membership of every label with vague boundaries of configurable width, and in_between/4
says which object lies between two others.
*/

%!  scene_object(+Scene, ?Object) is nondet.
%
%   Object is the id of an object of Scene, in the scene's order.

scene_object(scene(_, Objects, _), Id) :-
    member(object(Id, _, _, _, _), Objects).

object(scene(_, Objects, _), Id, Category, Centre, Size, Facing) :-
    member(object(Id, Category, Centre, Size, Facing), Objects).

%!  scene_param(+Scene, +Name, -Value) is det.
%
%   Value of parameter Name for Scene (its overrides, or the default).

scene_param(scene(_, _, Params), Name, Value) :-
    param(Params, Name, Value).

%!  is_categorized(+Scene, ?Object, ?Category) is nondet.
%
%   Object of Scene was perceived as Category.

is_categorized(Scene, Id, Category) :-
    object(Scene, Id, Category, _, _, _).

		 /*******************************
		 *   LOCATION (LoRS, sec. 4.2)  *
		 *******************************/

%!  observer_angle(+Centre, -Degrees) is det.
%
%   Angle of a centre in the x-z plane from the observer's left (0) through straight ahead
%   (90) to the right (180): atan2(z, -x).  A point behind the observer is at 0 or 180.

observer_angle(c(X,_,Z), Degrees) :-
    (   Z >= 0
    ->  Degrees0 is atan2(Z, -X) * 180 / pi
    ;   X =< 0 -> Degrees0 = 0.0
    ;   Degrees0 = 180.0
    ),
    Degrees is max(0.0, min(180.0, Degrees0)).

%!  location_wrt_observer(+Scene, ?Object, ?Label) is nondet.
%
%   Label of the LoRS interval that holds the angle of Object's centre: with the default
%   granularity, (0,80] left, (80,100] centre, (100,180] right.

location_wrt_observer(Scene, Id, Label) :-
    object(Scene, Id, _, Centre, _, _),
    observer_angle(Centre, Angle),
    scene_param(Scene, location_labels, Labels),
    scene_param(Scene, location_angles, Bounds),
    interval_label(Labels, Bounds, Angle, Label).

%!  location_degree(+Scene, ?Object, ?Label, -Degree) is nondet.
%
%   Degree in [0,1] to which Object is at the location Label.  Each boundary between two
%   labels is vague over location_vagueness degrees, centred on the crisp bound; the degrees
%   of one object sum to 1 and the crisp label has the largest.

location_degree(Scene, Id, Label, Degree) :-
    object(Scene, Id, _, Centre, _, _),
    observer_angle(Centre, Angle),
    scene_param(Scene, location_labels, Labels),
    scene_param(Scene, location_angles, Bounds),
    scene_param(Scene, location_vagueness, Width),
    graded_label(Labels, Bounds, Width, Angle, Label, Degree).

		 /*******************************
		 *   DISTANCE (DRS, sec. 4.2)   *
		 *******************************/

%!  distance_wrt_observer(+Scene, ?Object, ?Label) is nondet.
%
%   Label of the DRS interval that holds Object's depth z: by default z =< d_n is the
%   foreground, beyond it the background.

distance_wrt_observer(Scene, Id, Label) :-
    object(Scene, Id, _, c(_,_,Z), _, _),
    scene_param(Scene, distance_labels, Labels),
    scene_param(Scene, distance_bounds, Bounds),
    interval_label(Labels, Bounds, Z, Label).

%!  distance_degree(+Scene, ?Object, ?Label, -Degree) is nondet.
%
%   Graded membership of Object's depth in the distance Label (see location_degree/4).

distance_degree(Scene, Id, Label, Degree) :-
    object(Scene, Id, _, c(_,_,Z), _, _),
    scene_param(Scene, distance_labels, Labels),
    scene_param(Scene, distance_bounds, Bounds),
    scene_param(Scene, distance_vagueness, Width),
    graded_label(Labels, Bounds, Width, Z, Label, Degree).

%   interval_label(+Labels, +Bounds, +Value, ?Label)
%   Label i holds (bound(i-1), bound(i)]; the first interval is closed below.
interval_label([Label], [], _, Label) :- !.
interval_label([L|Ls], [B|Bs], Value, Label) :-
    (   Value =< B
    ->  Label = L
    ;   interval_label(Ls, Bs, Value, Label)
    ).

%   graded_label(+Labels, +Bounds, +Width, +Value, ?Label, -Degree)
%   A fuzzy partition: label i rises linearly over [b(i-1)-W/2, b(i-1)+W/2] and falls over
%   [b(i)-W/2, b(i)+W/2]; with W = 0 it is the crisp partition.
graded_label(Labels, Bounds, Width, Value, Label, Degree) :-
    graded_label_(Labels, none, Bounds, Width, Value, Label, Degree).

graded_label_([L|Ls], Lower, Bounds, Width, Value, Label, Degree) :-
    (   Bounds = [Upper|Rest] -> true ; Upper = none, Rest = [] ),
    (   Label = L,
        rise(Lower, Width, Value, Up),
        fall(Upper, Width, Value, Down),
        Degree is min(Up, Down)
    ;   Ls \== [],
        graded_label_(Ls, Upper, Rest, Width, Value, Label, Degree)
    ).

rise(none, _, _, 1.0) :- !.
rise(Bound, Width, Value, Degree) :-
    (   Width =:= 0
    ->  ( Value > Bound -> Degree = 1.0 ; Degree = 0.0 )
    ;   Degree is max(0.0, min(1.0, (Value - Bound)/Width + 0.5))
    ).
fall(none, _, _, 1.0) :- !.
fall(Bound, Width, Value, Degree) :-
    rise(Bound, Width, Value, Up),
    Degree is 1.0 - Up.

		 /*******************************
		 *        CLOSE OBJECTS         *
		 *******************************/

floor_distance(c(X1,_,Z1), c(X2,_,Z2), D) :-
    D is sqrt((X1-X2)**2 + (Z1-Z2)**2).

%!  close_object(+Scene, ?Object, ?Other) is nondet.
%
%   Object and Other are distinct objects whose centres are at most close_distance apart on
%   the floor plane.  The relation is symmetric.

close_object(Scene, Id1, Id2) :-
    object(Scene, Id1, _, C1, _, _),
    scene_param(Scene, close_distance, Limit),
    object(Scene, Id2, _, C2, _, _),
    Id1 \== Id2,
    floor_distance(C1, C2, D),
    D =< Limit.

		 /*******************************
		 *   ORIENTATION (sec. 4.3)     *
		 *******************************/

%!  is_oriented(+Scene, ?Answer, ?Object, ?Direction) is nondet.
%
%   is_oriented(yes, O, Dir) for an object with a front: Dir is the sector of 45 degrees that
%   holds its facing direction seen by the observer, `front` meaning towards the observer
%   (-z) and `right` towards the observer's right (+x).  is_oriented(no, O, none) otherwise.

is_oriented(Scene, Answer, Id, Direction) :-
    object(Scene, Id, _, _, _, Facing),
    (   Facing = f(FX,_,FZ)
    ->  Answer = yes,
        Angle is atan2(FX, -FZ) * 180 / pi,        % 0 = towards the observer, + = right
        facing_sector(Angle, Direction)
    ;   Answer = no,
        Direction = none
    ).

%   facing_sector(+Degrees, -Sector): Degrees in [-180,180], 0 towards the observer.
facing_sector(Angle, Sector) :-
    Index is round(Angle / 45) mod 8,
    nth0(Index, [front, front_right, right, back_right, back, back_left, left, front_left],
         Sector).

%!  location_wrt_close_object(+Scene, ?Oriented, ?Other, ?Label) is nondet.
%
%   Label locates Other, a close object of the oriented object Oriented, in Oriented's
%   intrinsic frame: its front along its facing direction, its left on its own left (the
%   intrinsic left of an object facing the observer is the observer's right).  Label is
%   centre (in front of it, within intrinsic_front_angle), behind (beyond
%   intrinsic_back_angle), left or right.

location_wrt_close_object(Scene, Id1, Id2, Label) :-
    object(Scene, Id1, _, C1, _, f(FX,_,FZ)),
    close_object(Scene, Id1, Id2),
    object(Scene, Id2, _, C2, _, _),
    C1 = c(X1,_,Z1), C2 = c(X2,_,Z2),
    DX is X2 - X1, DZ is Z2 - Z1,
    Ahead is DX*FX + DZ*FZ,
    Leftward is DX*(-FZ) + DZ*FX,                   % left of a front (fx,fz) is (-fz,fx)
    direction_label(Scene, Ahead, Leftward, Label).

%!  direction_label(+Scene, +Ahead, +Leftward, -Label) is det.
%
%   Label of a direction given by its components along a front (Ahead) and that front's left
%   (Leftward): centre within intrinsic_front_angle of the front, behind beyond
%   intrinsic_back_angle, left or right otherwise.

direction_label(Scene, Ahead, Leftward, Label) :-
    Angle is atan2(Leftward, Ahead) * 180 / pi,
    scene_param(Scene, intrinsic_front_angle, Front),
    scene_param(Scene, intrinsic_back_angle, Back),
    (   abs(Angle) =< Front -> Label = centre
    ;   abs(Angle) > Back   -> Label = behind
    ;   Angle > 0           -> Label = left
    ;   Label = right
    ).

		 /*******************************
		 *          IN BETWEEN          *
		 *******************************/

%!  in_between(+Scene, ?Object, ?A, ?B) is nondet.
%
%   Object lies between A and B on the floor: its centre projects inside the middle of the
%   segment A-B (between 20% and 80% of its length) and no further from the line than
%   in_between_ratio times the length of A-B.  A and B come in the scene's order.

in_between(Scene, Id, IdA, IdB) :-
    scene_param(Scene, in_between_ratio, Ratio),
    Scene = scene(_, Objects, _),
    append(_, [object(IdA, _, CA, _, _)|Rest], Objects),
    member(object(IdB, _, CB, _, _), Rest),
    object(Scene, Id, _, C, _, _),
    Id \== IdA, Id \== IdB,
    CA = c(XA,_,ZA), CB = c(XB,_,ZB), C = c(X,_,Z),
    DX is XB - XA, DZ is ZB - ZA,
    Length2 is DX*DX + DZ*DZ,
    Length2 > 0,
    T is ((X-XA)*DX + (Z-ZA)*DZ) / Length2,
    T >= 0.2, T =< 0.8,
    Offset is abs((X-XA)*DZ - (Z-ZA)*DX) / sqrt(Length2),
    Offset =< Ratio * sqrt(Length2).

		 /*******************************
		 *      QUANTITATIVE EXTRAS     *
		 *******************************/

%!  object_volume(+Scene, ?Object, -Volume) is nondet.
%
%   Volume of Object's bounding box in cubic metres (saliency by size, section 5.1).

object_volume(Scene, Id, Volume) :-
    object(Scene, Id, _, _, s(W,H,D), _),
    Volume is W*H*D.

%!  observer_range(+Scene, ?Object, -Range) is nondet.
%
%   Distance of Object's centre from the observer on the floor (saliency by proximity).

observer_range(Scene, Id, Range) :-
    object(Scene, Id, _, c(X,_,Z), _, _),
    Range is sqrt(X*X + Z*Z).

		 /*******************************
		 *            FACTS             *
		 *******************************/

%!  object_facts(+Scene, ?Object, -Facts) is nondet.
%
%   Facts is the list of the paper's facts about Object, in the order the paper prints
%   them: is_categorized (and its category's parent), location_wrt_observer,
%   distance_wrt_observer, close_object, is_oriented, location_wrt_close_object.

object_facts(Scene, Id, Facts) :-
    object(Scene, Id, Category, _, _, _),
    findall(F, object_fact(Scene, Id, Category, F), Facts).

object_fact(_, Id, Category, is_categorized(Id, Category)).
object_fact(_, _, Category, is_categorized(Category, Parent)) :-
    category_parent(Category, Parent).
object_fact(Scene, Id, _, location_wrt_observer(Id, L)) :-
    location_wrt_observer(Scene, Id, L).
object_fact(Scene, Id, _, distance_wrt_observer(Id, D)) :-
    distance_wrt_observer(Scene, Id, D).
object_fact(Scene, Id, _, close_object(Id, Other)) :-
    close_object(Scene, Id, Other).
object_fact(Scene, Id, _, is_oriented(Answer, Id, Dir)) :-
    is_oriented(Scene, Answer, Id, Dir).
object_fact(Scene, Id, _, location_wrt_close_object(Id, Other, L)) :-
    location_wrt_close_object(Scene, Id, Other, L).

%!  scene_facts(+Scene, -Facts) is det.
%
%   Facts is the list of the paper's facts about every object of Scene, object by object.

scene_facts(Scene, Facts) :-
    findall(F, ( scene_object(Scene, Id), object_facts(Scene, Id, Fs), member(F, Fs) ), Facts).

%!  scene_extras(+Scene, -Extras) is det.
%
%   The quantitative and graded facts beyond the paper that the grammar may use:
%   object_volume/2, observer_range/2, location_degree/3, distance_degree/3, in_between/3.

scene_extras(Scene, Extras) :-
    findall(E, scene_extra(Scene, E), Extras).

scene_extra(Scene, object_volume(Id, V)) :- object_volume(Scene, Id, V).
scene_extra(Scene, observer_range(Id, R)) :- observer_range(Scene, Id, R).
scene_extra(Scene, location_degree(Id, L, D)) :- location_degree(Scene, Id, L, D), D > 0.
scene_extra(Scene, distance_degree(Id, L, D)) :- distance_degree(Scene, Id, L, D), D > 0.
scene_extra(Scene, in_between(Id, A, B)) :- in_between(Scene, Id, A, B).

%!  scene_json_facts(+Dict, +Params, -Facts) is det.
%
%   Facts are the paper's facts and the extras of the scene Dict (see scene_from_dict/2),
%   under the parameter overrides Params (a list of Name=Value, or a dict), which take
%   precedence over the scene's own.

scene_json_facts(Dict, Params0, Facts) :-
    scene_from_dict(Dict, scene(Id, Objects, SceneParams)),
    override_params(Params0, SceneParams, Params),
    check_params(Params),
    Scene = scene(Id, Objects, Params),
    scene_facts(Scene, Paper),
    scene_extras(Scene, Extras),
    append(Paper, Extras, Facts).

%!  override_params(+Overrides, +Base, -Params) is det.
%
%   Params are the Base parameters with Overrides taking precedence.  distance_threshold=D
%   is read as distance_bounds=[D] first, so that either spelling overrides the other.
override_params(Overrides0, Base0, Params) :-
    param_overrides(Overrides0, Overrides1),
    maplist(canonical_param, Overrides1, Overrides),
    maplist(canonical_param, Base0, Base),
    findall(N=V, ( member(N=V, Base), \+ memberchk(N=_, Overrides) ), Kept),
    append(Overrides, Kept, Params).

canonical_param(distance_threshold=D, distance_bounds=[D]) :- !.
canonical_param(Pair, Pair).

%!  scene_json_clauses(+Dict, +Params, -Clauses, -Terms) is det.
%
%   Clauses are the paper's facts about the scene Dict as strings of Prolog text that
%   `consult/1` reads back (atoms such as 'white-table' quoted, each ending in a full stop);
%   Terms are the same facts as [Predicate, Arg, ...] lists, for JSON.

scene_json_clauses(Dict, Params0, Clauses, Terms) :-
    scene_from_dict(Dict, scene(Id, Objects, SceneParams)),
    override_params(Params0, SceneParams, Params),
    check_params(Params),
    scene_facts(scene(Id, Objects, Params), Facts),
    maplist(fact_text, Facts, Clauses),
    maplist(=.., Facts, Terms).
