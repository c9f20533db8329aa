:- module(qsn3d_plausibility,
          [ category_size_range/4,      % ?Category, ?Measure, ?Low, ?High
            set_category_size_ranges/1, % +Ranges
            size_measure/1,             % ?Measure
            background_category/1,      % ?Category
            plausible/2,                % +Category, +Size
            implausibility/3,           % +Category, +Size, -Reason
            not_furniture/2,            % +Size, -Reason
            cluster_choice/4,           % +Candidates, +Size, +Threshold, -Choice
            cluster_choices/3           % +Clusters, +Threshold, -Choices
          ]).
:- use_module(library(apply)).
:- use_module(library(lists)).
:- use_module(params, [plausibility_param/2]).
:- use_module(janus_terms, [text_atom/2]).

/** <module> What a perceived cluster can be: the sizes of the categories

Each category of the category model has the range of sizes it can have, learnt from the training
views of the classifier in use (`perception/classifier.py`, size_ranges: robust percentiles with a
margin) and stated here as category_size_range/4 facts when a model is used
(`qsn3d.kb.api.choose_categories`).  A size is a term size(Height, Width, Depth, Top), metres:

| Measure | what |
|---------|------|
| height  | from the cluster's lowest to its highest point |
| width   | its footprint's larger horizontal extent |
| depth   | its footprint's smaller horizontal extent |
| top     | the height of its top above the floor |

Over the sizes of the categories stand the limits of furniture in general
(plausibility_param/2 of qsn3d_params): nothing whose top is higher than 2.2 m above the floor
(or lower than 0.1 m), nothing wider than 3.5 m, and no thin slab (a wall piece, a door, a curtain: thinner than 5 cm one
way and taller than 0.5 m, or thinner than 8 cm and taller or wider than 1 m) is furniture.

The choice for a cluster (cluster_choice/4), from the classifier's candidates ranked by
probability:

  1. a cluster that cannot be furniture at all is not an object (the reason says why);
  2. nor is one whose most probable class is the background class (`clutter`) ...
  3. the candidates its size allows are weighed: the background class allows any size, a category
     the sizes of its ranges.  The most probable of them, if it is a category, is what the cluster
     is when it has at least the classifier's threshold of the probability the size allows (its
     probability given that the size is what it is); with less it is `unsure` (paper section 4.1:
     "not further processed").  A cluster whose most probable category fits its size is so judged
     as the paper judges it, unless the size rules a competitor out: a stool at 0.45 against an
     armchair at 0.40 that the size cannot be is a stool;
  4. if the size allows none but the background class, it is not an object, for the most probable
     category's reason: "implausible size for officeChair: 3.76 m tall".

A category without size ranges (a taught category before it has them) contradicts no size.
*/

:- dynamic category_size_range/4.

%!  category_size_range(?Category, ?Measure, ?Low, ?High) is nondet.
%
%   Objects of Category have a Measure (size_measure/1) from Low to High metres, as the training
%   views of the model in use show (set by set_category_size_ranges/1).

%!  set_category_size_ranges(+Ranges) is det.
%
%   The category_size_range/4 facts become Ranges, a list of [Category, Measure, Low, High]
%   (categories and measures as atoms or strings, as Python hands them over), replacing those of
%   the model used before.  The replacement is one transaction: a goal running in another thread
%   sees the old facts or the new ones, never a mixture.

set_category_size_ranges(Ranges) :-
    must_be(list, Ranges),
    maplist(range_fact, Ranges, Facts),
    transaction(( retractall(category_size_range(_, _, _, _)),
                  forall(member(Fact, Facts), assertz(Fact)) )).

range_fact([Category0, Measure0, Low0, High0], category_size_range(Category, Measure, Low, High)) :-
    !,
    text_atom(Category0, Category),
    text_atom(Measure0, Measure),
    (   size_measure(Measure) -> true ; domain_error(size_measure, Measure) ),
    Low is float(Low0),
    High is float(High0),
    (   Low =< High -> true ; domain_error(range_low_below_high, Low-High) ).
range_fact(Range, _) :-
    type_error(category_size_range, Range).

%!  size_measure(?Measure) is nondet.
%
%   Measure is one of the measures of a size, in the order of size/4's arguments.

size_measure(height).
size_measure(width).
size_measure(depth).
size_measure(top).

%!  background_category(?Category) is nondet.
%
%   Category is the classifier's background class: clusters that are no piece of furniture.

background_category(clutter).

%   measure(?Measure, +Size, -Value): the value of a measure of a size term.
measure(height, size(H, _, _, _), H).
measure(width,  size(_, W, _, _), W).
measure(depth,  size(_, _, D, _), D).
measure(top,    size(_, _, _, T), T).

%!  plausible(+Category, +Size) is semidet.
%
%   Size fits every size range of Category (and Category is no background class).  A category
%   without ranges contradicts no size.

plausible(Category, Size) :-
    \+ background_category(Category),
    \+ implausibility(Category, Size, _).

%!  implausibility(+Category, +Size, -Reason) is nondet.
%
%   Reason (a string) says how Size is out of a size range of Category, one answer for each
%   measure out of range (top, height, width, depth in turn), e.g. "implausible size for
%   officeChair: 3.76 m tall".

implausibility(Category, Size, Reason) :-
    member(Measure, [top, height, width, depth]),
    category_size_range(Category, Measure, Low, High),
    measure(Measure, Size, Value),
    (   Value > High ; Value < Low ),
    measure_words(Measure, Size, Words),
    format(string(Reason), "implausible size for ~w: ~s", [Category, Words]).

measure_words(top, size(_, _, _, T), Words) :-
    format(string(Words), "~2f m tall", [T]).
measure_words(height, size(H, _, _, T), Words) :-
    Bottom is T - H,
    format(string(Words), "~2f m from its lowest to its highest point (~2f m above the floor)", [H, Bottom]).
measure_words(width, size(_, W, _, _), Words) :-
    format(string(Words), "~2f m wide", [W]).
measure_words(depth, size(_, _, D, _), Words) :-
    format(string(Words), "~2f m deep", [D]).

%!  not_furniture(+Size, -Reason) is nondet.
%
%   A cluster of Size is no piece of furniture whatever its category, for Reason (a string):
%   "too tall for furniture: ...", "too low for furniture: ...", "too wide for furniture: ..." or
%   "wall piece: ..." (a thin slab: a wall piece, a door, a curtain).  The limits are
%   plausibility_param/2's.

not_furniture(size(_, _, _, Top), Reason) :-
    plausibility_param(furniture_max_top, Limit),
    Top > Limit,
    format(string(Reason), "too tall for furniture: ~2f m tall", [Top]).
not_furniture(size(_, _, _, Top), Reason) :-
    plausibility_param(furniture_min_top, Limit),
    Top < Limit,
    format(string(Reason), "too low for furniture: ~2f m tall", [Top]).
not_furniture(size(_, Width, _, _), Reason) :-
    plausibility_param(furniture_max_width, Limit),
    Width > Limit,
    format(string(Reason), "too wide for furniture: ~2f m wide", [Width]).
not_furniture(size(Height, Width, Depth, Top), Reason) :-
    plausibility_param(slab_sizes, Slabs),
    max_list([Height, Width, Top], Extent),
    once(( member(Thin-Large, Slabs), Depth < Thin, Extent > Large )),
    format(string(Reason), "wall piece: ~2f m thin, ~2f m tall or wide", [Depth, Extent]).

%!  cluster_choice(+Candidates, +Size, +Threshold, -Choice) is det.
%
%   Choice is what a cluster of Size is (see the module comment): object(Category, Probability)
%   or rejected(Reason), Reason a string ("clutter", "unsure", "too tall for furniture: ...",
%   "implausible size for ...").  Candidates is the classifier's answer, a list of
%   Category-Probability from the most probable down; Threshold the classifier's rejection
%   threshold.  An empty list of candidates (a cluster that could not be described) is unsure.

cluster_choice(_, Size, _, rejected(Reason)) :-
    not_furniture(Size, Reason),
    !.
cluster_choice([Best-_|_], _, _, rejected("clutter")) :-
    background_category(Best),
    !.
cluster_choice([], _, _, rejected("unsure")) :-
    !.
cluster_choice(Candidates, Size, Threshold, Choice) :-
    include(allowed_by_size(Size), Candidates, Allowed),
    foldl(add_probability, Allowed, 0.0, Total),
    (   Allowed = [Category-Probability|_],
        \+ background_category(Category)
    ->  (   Total > 0.0,
            Probability / Total >= Threshold
        ->  Choice = object(Category, Probability)
        ;   Choice = rejected("unsure")
        )
    ;   Candidates = [Best-_|_],
        once(implausibility(Best, Size, Reason))
    ->  Choice = rejected(Reason)
    ;   Choice = rejected("clutter")
    ).

%   allowed_by_size(+Size, +Candidate): the background class allows any size; a category, the sizes of
%   its ranges.
allowed_by_size(_, Category-_) :-
    background_category(Category),
    !.
allowed_by_size(Size, Category-_) :-
    plausible(Category, Size).

add_probability(_-Probability, Sum0, Sum) :-
    Sum is Sum0 + Probability.

%!  cluster_choices(+Clusters, +Threshold, -Choices) is det.
%
%   cluster_choice/4 for each cluster of a frame, as Python hands them over and takes them back
%   (`qsn3d.kb.api.choose_categories`): each cluster a dict with `candidates`, a list of
%   [Category, Probability] from the most probable down, and `size`, a dict of height, width,
%   depth and top; each choice a dict `_{category: C, confidence: P}` or `_{reason: R}`.

cluster_choices(Clusters, Threshold, Choices) :-
    maplist(dict_choice(Threshold), Clusters, Choices).

dict_choice(Threshold, Cluster, Choice) :-
    maplist(candidate_pair, Cluster.candidates, Candidates),
    Dimensions = Cluster.size,
    maplist(float_of, [Dimensions.height, Dimensions.width, Dimensions.depth, Dimensions.top], [H, W, D, T]),
    cluster_choice(Candidates, size(H, W, D, T), Threshold, Decided),
    choice_dict(Decided, Choice).

candidate_pair([Category0, Probability0], Category-Probability) :-
    text_atom(Category0, Category),
    Probability is float(Probability0).

float_of(Number, Float) :- Float is float(Number).

choice_dict(object(Category, Probability), _{category: Category, confidence: Probability}).
choice_dict(rejected(Reason), _{reason: Reason}).
