:- module(qsn3d_params,
          [ default_param/2,        % ?Name, ?Value
            param/3,                % +Params, +Name, -Value
            check_params/1,         % +Params
            param_name/1,           % ?Name
            plausibility_param/2    % ?Name, ?Value
          ]).

/** <module> The parameters of the QSn3D model, in one place

Every rule of the knowledge base reads its parameters from here.  The defaults are the paper's
values (section 4.2); a call overrides any of them with a list of `Name=Value` pairs, which
travels with the scene term (see qsn3d_model).

| Name                  | Default                    | Meaning |
|-----------------------|----------------------------|---------|
| location_labels       | [left,centre,right]        | LO_LAB: labels of the LoRS, from the observer's left |
| location_angles       | [80,100]                   | LO_INT: upper bounds (degrees) of all labels but the last |
| distance_labels       | [foreground,background]    | D_LAB: labels of the DRS, nearest first |
| distance_bounds       | [2.5]                      | D_INT: upper bounds (metres, along z) of all labels but the last |
| distance_threshold    | (alias)                    | d_n: sets distance_bounds to [d_n] |
| close_distance        | 2.0                        | centres at most this far apart on the floor are close objects |
| location_vagueness    | 10                         | width (degrees) of the vague boundary between two location labels |
| distance_vagueness    | 0.5                        | width (metres) of the vague boundary between two distance labels |
| intrinsic_front_angle | 45                         | half-angle (degrees) of an oriented object's front ("centre") sector |
| intrinsic_back_angle  | 135                        | beyond this angle from its front, an object is behind |
| in_between_ratio      | 0.35                       | in_between: largest offset from the line A-B, as a share of |AB| |
| move_threshold        | 0.15                       | scene diff: a smaller displacement with no qualitative change is no move |
| replace_distance      | 0.5                        | scene diff: another category this close (metres) is a replacement |

What a perceived cluster can be (qsn3d_plausibility) is read from plausibility_param/2: limits
of furniture in general, not overridden by a scene (they decide what becomes an object of it).

| Name                       | Value | Meaning |
|----------------------------|-------|---------|
| furniture_max_top          | 2.2   | metres: nothing whose top is higher above the floor is furniture |
| furniture_max_width        | 3.5   | metres: nor anything wider (its larger horizontal extent) |
| furniture_min_top          | 0.1   | metres: nor anything whose top is lower (a rug's edge, a strip of floor) |
| slab_sizes                 | [0.05-0.5, 0.08-1.0] | metres, Thickness-Extent: a cluster thinner than Thickness one way (its smaller horizontal extent) and larger than Extent (its height, its top above the floor or its width) is a slab: a wall piece, a door, a curtain |
| seat_max_top               | 1.5   | metres: no seat (seat_category/1 of qsn3d_categories: chairs, stools) has its top higher above the floor |
| seat_max_length            | 1.3   | metres: nor is any longer (the longer horizontal side of the box it is reported with) |

The slab sizes are chosen from the bundled model's training views and the real captures: 3 of
the 2440 training views of furniture (fragments of an armchair and a wooden chair) are slabs by
them, 51 of its 164 clutter views are; the first pair is the thin slab of issue 17's check of
impossible sizes (thinner than 5 cm, taller than 0.5 m).
The seat limits are issue 17's impossible sizes of a chair or a stool; they bound both stages of
a model with a fallback stage, whose own ranges (learnt from wing-back armchairs and bar stools)
may be wider.
*/

%!  default_param(?Name, ?Value) is nondet.
%
%   Value is the paper's default for the parameter Name.

default_param(location_labels,       [left, centre, right]).
default_param(location_angles,       [80, 100]).
default_param(distance_labels,       [foreground, background]).
default_param(distance_bounds,       [2.5]).
default_param(close_distance,        2.0).
default_param(location_vagueness,    10).
default_param(distance_vagueness,    0.5).
default_param(intrinsic_front_angle, 45).
default_param(intrinsic_back_angle,  135).
default_param(in_between_ratio,      0.35).
default_param(move_threshold,        0.15).
default_param(replace_distance,      0.5).

%!  plausibility_param(?Name, ?Value) is nondet.
%
%   Value is the limit Name of what a perceived cluster can be (see the table above).

plausibility_param(furniture_max_top,         2.2).
plausibility_param(furniture_max_width,       3.5).
plausibility_param(furniture_min_top,         0.1).
plausibility_param(slab_sizes,                [0.05-0.5, 0.08-1.0]).
plausibility_param(seat_max_top,              1.5).
plausibility_param(seat_max_length,           1.3).

%!  param_name(?Name) is nondet.
%
%   Name is a parameter that a call may set (the defaults, and the alias distance_threshold).

param_name(Name) :- default_param(Name, _).
param_name(distance_threshold).

%!  param(+Params, +Name, -Value) is det.
%
%   Value of parameter Name under the overrides Params (a list of Name=Value); the default
%   when Params does not set it.  `distance_threshold=D` sets distance_bounds to [D].

param(Params, distance_bounds, Value) :-
    memberchk(distance_threshold=D, Params),
    \+ memberchk(distance_bounds=_, Params),
    !,
    Value = [D].
param(Params, Name, Value) :-
    memberchk(Name=Value0, Params),
    !,
    Value = Value0.
param(_, Name, Value) :-
    default_param(Name, Value),
    !.
param(_, Name, _) :-
    existence_error(qsn3d_parameter, Name).

%!  check_params(+Params) is det.
%
%   Throws a domain, type or existence error unless Params is a list of known parameters with
%   values of the right kind and consistent granularities.

check_params(Params) :-
    must_be(list, Params),
    maplist(check_param, Params),
    param(Params, location_labels, LocationLabels),
    param(Params, location_angles, Angles),
    granularity(location_labels, LocationLabels, Angles, 0, 180),
    param(Params, distance_labels, DistanceLabels),
    param(Params, distance_bounds, Bounds),
    granularity(distance_labels, DistanceLabels, Bounds, 0, inf),
    param(Params, intrinsic_front_angle, Front),
    param(Params, intrinsic_back_angle, Back),
    (   Front < Back
    ->  true
    ;   domain_error(intrinsic_front_angle_below_back_angle, Front-Back)
    ).

check_param(Pair) :-
    (   Pair = (Name=Value), atom(Name)
    ->  true
    ;   type_error(parameter_assignment, Pair)
    ),
    (   param_name(Name)
    ->  true
    ;   existence_error(qsn3d_parameter, Name)
    ),
    check_value(Name, Value).

check_value(location_labels, Labels) :- !, label_list(location_labels, Labels).
check_value(distance_labels, Labels) :- !, label_list(distance_labels, Labels).
check_value(location_angles, Angles) :- !, number_list(location_angles, Angles).
check_value(distance_bounds, Bounds) :- !, number_list(distance_bounds, Bounds).
check_value(distance_threshold, D) :- !, positive(distance_threshold, D).
check_value(location_vagueness, W) :- !, non_negative(location_vagueness, W).
check_value(distance_vagueness, W) :- !, non_negative(distance_vagueness, W).
check_value(in_between_ratio, R) :- !, positive(in_between_ratio, R).
check_value(intrinsic_front_angle, A) :- !, angle(intrinsic_front_angle, A).
check_value(intrinsic_back_angle, A) :- !, angle(intrinsic_back_angle, A).
check_value(Name, V) :- positive(Name, V).

label_list(Name, Labels) :-
    (   is_list(Labels), Labels \== [], maplist(atom, Labels), sort(Labels, Set),
        length(Labels, N), length(Set, N)
    ->  true
    ;   domain_error(list_of_distinct_labels(Name), Labels)
    ).

number_list(Name, Numbers) :-
    (   is_list(Numbers), maplist(number, Numbers), msort(Numbers, Numbers),
        sort(Numbers, Numbers)
    ->  true
    ;   domain_error(increasing_numbers(Name), Numbers)
    ).

positive(Name, V) :-
    (   number(V), V > 0 -> true ; domain_error(positive_number(Name), V) ).
non_negative(Name, V) :-
    (   number(V), V >= 0 -> true ; domain_error(non_negative_number(Name), V) ).
angle(Name, V) :-
    (   number(V), V > 0, V < 180 -> true ; domain_error(angle_in_0_180(Name), V) ).

%   granularity(+What, +Labels, +Bounds, +Low, +High)
%   K labels need K-1 bounds, all strictly inside (Low, High).
granularity(What, Labels, Bounds, Low, High) :-
    length(Labels, K),
    length(Bounds, B),
    (   B =:= K - 1
    ->  true
    ;   domain_error(one_bound_fewer_than_labels(What), Labels-Bounds)
    ),
    forall(member(X, Bounds),
           (   X > Low, (High == inf ; X < High)
           ->  true
           ;   domain_error(bound_inside(What, Low, High), X)
           )).
