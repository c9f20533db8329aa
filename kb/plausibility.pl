:- module(qsn3d_plausibility,
          [ category_size_range/4,      % ?Category, ?Measure, ?Low, ?High
            fallback_size_range/4,      % ?Category, ?Measure, ?Low, ?High
            stage_size_range/5,         % ?Stage, ?Category, ?Measure, ?Low, ?High
            set_category_size_ranges/1, % +Ranges
            set_size_ranges/2,          % +Ranges, +FallbackRanges
            size_measure/1,             % ?Measure
            background_category/1,      % ?Category
            plausible/2,                % +Category, +Size
            stage_plausible/3,          % +Stage, +Category, +Size
            implausibility/3,           % +Category, +Size, -Reason
            stage_implausibility/4,     % +Stage, +Category, +Size, -Reason
            not_furniture/2,            % +Size, -Reason
            cluster_choice/4,           % +Candidates, +Size, +Threshold, -Choice
            stage_choice/5,             % +Stage, +Candidates, +Size, +Threshold, -Choice
            cascade_choice/6,           % +Candidates, +Threshold, +FallbackCandidates, +FallbackThreshold, +Size, -Choice
            cluster_choices/3,          % +Clusters, +Threshold, -Choices
            cluster_choices/4           % +Clusters, +Threshold, +FallbackThreshold, -Choices
          ]).
:- use_module(library(apply)).
:- use_module(library(lists)).
:- use_module(params, [plausibility_param/2]).
:- use_module(categories, [seat_category/1]).
:- use_module(janus_terms, [text_atom/2]).

/** <module> What a perceived cluster can be: the sizes of the categories

Each category of the category model has the range of sizes it can have, learnt from the training
views of the classifier in use (`perception/classifier.py`, size_ranges: robust percentiles with a
margin) and stated here as category_size_range/4 facts when a model is used
(`qsn3d.kb.api.choose_categories`).  A size is a term size(Height, Width, Depth, Top), metres, or
size(Height, Width, Depth, Top, Length) when the length of the box the cluster is reported with is
known (size/4 is read as Length = Width):

| Measure | what |
|---------|------|
| height  | from the cluster's lowest to its highest point |
| width   | its footprint's larger horizontal extent |
| depth   | its footprint's smaller horizontal extent |
| top     | the height of its top above the floor |
| (length) | the longer horizontal side of the box it is reported with (over all its points: a few centimetres more than the width); read by the rule of seats only |

Over the sizes of the categories stand the limits of furniture in general
(plausibility_param/2 of qsn3d_params): nothing whose top is higher than 2.2 m above the floor
(or lower than 0.1 m), nothing wider than 3.5 m, and no thin slab (a wall piece, a door, a curtain: thinner than 5 cm one
way and taller than 0.5 m, or thinner than 8 cm and taller or wider than 1 m) is furniture.
And a seat (seat_category/1 of qsn3d_categories: a chair of any kind, a stool) is never taller
than 1.5 m nor longer than 1.3 m, whatever its category's ranges say (implausibility/3).

Two stages
----------
A category model may have a fallback stage (`perception/classifier.py`, "A fallback stage"): a
second classifier, with categories, probabilities and size ranges of its own, for the clusters the
first one sets aside because no category's size fits, and for those it calls background that may be
furniture it never learnt.  The size ranges of each stage are facts of
their own: category_size_range/4 are the first stage's, fallback_size_range/4 the fallback's
(stage_size_range/5 reads either, Stage `first` or `fallback`); set_size_ranges/2 states both.

The choice for a cluster (cluster_choice/4, one stage), from the classifier's candidates ranked by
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

With a fallback stage (cascade_choice/6): the first stage decides as above; a cluster it sets
aside by rule 4 (no category's size fits) is what the fallback stage's choice over its own
candidates and ranges makes it, by the same rules, if that is an object; else the first stage's
reason stands.

A cluster the first stage calls background (rule 2: its most probable class is `clutter`) is what
the fallback stage's choice makes it only when that is a category the first stage does not know
(none of its candidates): a sofa or a bed is background to a stage that never saw one, but a chair
it did see and still calls background stays so.  Measured (issue 17): on the nine annotated real
captures 3 more pieces found and no more objects where none stands (asking the fallback about
every background cluster instead: the same 3 and 2 more false reports); on 40 synthetic rooms with
seeds no model saw, 101 -> 107 of 122 visible objects found, 56 -> 61 named rightly, 3 more
reports that match no object.  Unsure clusters are not asked again (no difference on the real
captures), nor those that are no furniture at all (rule 1 is the same for both stages).

A category without size ranges (a taught category before it has them) contradicts no size.
*/

:- dynamic category_size_range/4.
:- dynamic fallback_size_range/4.

%!  category_size_range(?Category, ?Measure, ?Low, ?High) is nondet.
%
%   Objects of Category have a Measure (size_measure/1) from Low to High metres, as the training
%   views of the model in use show: the first stage's (set by set_category_size_ranges/1 or
%   set_size_ranges/2).

%!  fallback_size_range(?Category, ?Measure, ?Low, ?High) is nondet.
%
%   As category_size_range/4, for the fallback stage of the model in use (none when it has no
%   fallback stage; set by set_size_ranges/2).

%!  stage_size_range(?Stage, ?Category, ?Measure, ?Low, ?High) is nondet.
%
%   The size ranges of a stage: Stage `first` reads category_size_range/4, `fallback`
%   fallback_size_range/4.

stage_size_range(first, Category, Measure, Low, High) :-
    category_size_range(Category, Measure, Low, High).
stage_size_range(fallback, Category, Measure, Low, High) :-
    fallback_size_range(Category, Measure, Low, High).

%!  set_category_size_ranges(+Ranges) is det.
%
%   The category_size_range/4 facts (the first stage's) become Ranges, a list of [Category,
%   Measure, Low, High] (categories and measures as atoms or strings, as Python hands them over),
%   replacing those of the model used before; the fallback stage's are left as they are.  The
%   replacement is one transaction: a goal running in another thread sees the old facts or the
%   new ones, never a mixture.

set_category_size_ranges(Ranges) :-
    must_be(list, Ranges),
    maplist(range_fact(category_size_range), Ranges, Facts),
    transaction(( retractall(category_size_range(_, _, _, _)),
                  forall(member(Fact, Facts), assertz(Fact)) )).

%!  set_size_ranges(+Ranges, +FallbackRanges) is det.
%
%   The size ranges of both stages at once, in one transaction: category_size_range/4 become
%   Ranges and fallback_size_range/4 FallbackRanges (`[]` for a model without a fallback stage),
%   each a list as set_category_size_ranges/1 takes it.

set_size_ranges(Ranges, FallbackRanges) :-
    must_be(list, Ranges),
    must_be(list, FallbackRanges),
    maplist(range_fact(category_size_range), Ranges, Facts),
    maplist(range_fact(fallback_size_range), FallbackRanges, FallbackFacts),
    transaction(( retractall(category_size_range(_, _, _, _)),
                  retractall(fallback_size_range(_, _, _, _)),
                  forall(member(Fact, Facts), assertz(Fact)),
                  forall(member(Fact, FallbackFacts), assertz(Fact)) )).

range_fact(Name, [Category0, Measure0, Low0, High0], Fact) :-
    !,
    text_atom(Category0, Category),
    text_atom(Measure0, Measure),
    (   size_measure(Measure) -> true ; domain_error(size_measure, Measure) ),
    Low is float(Low0),
    High is float(High0),
    (   Low =< High -> true ; domain_error(range_low_below_high, Low-High) ),
    Fact =.. [Name, Category, Measure, Low, High].
range_fact(_, Range, _) :-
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

%   full_size(+Size, -Size5): a size as size/5 (size/4: its length is its width).
full_size(size(H, W, D, T), size(H, W, D, T, W)) :- !.
full_size(size(H, W, D, T, L), size(H, W, D, T, L)) :- !.
full_size(Size, _) :-
    type_error(cluster_size, Size).

%   measure(?Measure, +Size5, -Value): the value of a measure of a size/5 term.
measure(height, size(H, _, _, _, _), H).
measure(width,  size(_, W, _, _, _), W).
measure(depth,  size(_, _, D, _, _), D).
measure(top,    size(_, _, _, T, _), T).

%!  plausible(+Category, +Size) is semidet.
%
%   Size fits every size range of Category in the first stage (and Category is no background
%   class), and the rule of seats.  A category without ranges contradicts no size.

plausible(Category, Size) :-
    stage_plausible(first, Category, Size).

%!  stage_plausible(+Stage, +Category, +Size) is semidet.
%
%   As plausible/2, with the size ranges of Stage (`first` or `fallback`).

stage_plausible(Stage, Category, Size) :-
    \+ background_category(Category),
    \+ stage_implausibility(Stage, Category, Size, _).

%!  implausibility(+Category, +Size, -Reason) is nondet.
%
%   Reason (a string) says how Size is out of a size range of Category in the first stage, one
%   answer for each measure out of range (top, height, width, depth in turn), e.g. "implausible
%   size for officeChair: 3.76 m tall", then how it breaks the rule of seats when Category is a
%   seat: "implausible size for armChair: 1.36 m long (no seat is longer than 1.30 m)".

implausibility(Category, Size, Reason) :-
    stage_implausibility(first, Category, Size, Reason).

%!  stage_implausibility(+Stage, +Category, +Size, -Reason) is nondet.
%
%   As implausibility/3, with the size ranges of Stage (`first` or `fallback`); the rule of seats
%   is the same for both.

stage_implausibility(Stage, Category, Size0, Reason) :-
    full_size(Size0, Size),
    (   member(Measure, [top, height, width, depth]),
        stage_size_range(Stage, Category, Measure, Low, High),
        measure(Measure, Size, Value),
        (   Value > High ; Value < Low ),
        measure_words(Measure, Size, Words)
    ;   seat_category(Category),
        seat_words(Size, Words)
    ),
    format(string(Reason), "implausible size for ~w: ~s", [Category, Words]).

measure_words(top, size(_, _, _, T, _), Words) :-
    format(string(Words), "~2f m tall", [T]).
measure_words(height, size(H, _, _, T, _), Words) :-
    Bottom is T - H,
    format(string(Words), "~2f m from its lowest to its highest point (~2f m above the floor)", [H, Bottom]).
measure_words(width, size(_, W, _, _, _), Words) :-
    format(string(Words), "~2f m wide", [W]).
measure_words(depth, size(_, _, D, _, _), Words) :-
    format(string(Words), "~2f m deep", [D]).

%   seat_words(+Size5, -Words): how a size breaks the rule of seats (plausibility_param/2's
%   seat_max_top and seat_max_length), once for each limit it is over.
seat_words(size(_, _, _, Top, _), Words) :-
    plausibility_param(seat_max_top, Limit),
    Top > Limit,
    format(string(Words), "~2f m tall (no seat is taller than ~2f m)", [Top, Limit]).
seat_words(size(_, W, _, _, L), Words) :-
    plausibility_param(seat_max_length, Limit),
    Length is max(W, L),
    Length > Limit,
    format(string(Words), "~2f m long (no seat is longer than ~2f m)", [Length, Limit]).

%!  not_furniture(+Size, -Reason) is nondet.
%
%   A cluster of Size is no piece of furniture whatever its category, for Reason (a string):
%   "too tall for furniture: ...", "too low for furniture: ...", "too wide for furniture: ..." or
%   "wall piece: ..." (a thin slab: a wall piece, a door, a curtain).  The limits are
%   plausibility_param/2's.

not_furniture(Size0, Reason) :-
    full_size(Size0, Size),
    no_furniture(Size, Reason).

no_furniture(size(_, _, _, Top, _), Reason) :-
    plausibility_param(furniture_max_top, Limit),
    Top > Limit,
    format(string(Reason), "too tall for furniture: ~2f m tall", [Top]).
no_furniture(size(_, _, _, Top, _), Reason) :-
    plausibility_param(furniture_min_top, Limit),
    Top < Limit,
    format(string(Reason), "too low for furniture: ~2f m tall", [Top]).
no_furniture(size(_, Width, _, _, _), Reason) :-
    plausibility_param(furniture_max_width, Limit),
    Width > Limit,
    format(string(Reason), "too wide for furniture: ~2f m wide", [Width]).
no_furniture(size(Height, Width, Depth, Top, _), Reason) :-
    plausibility_param(slab_sizes, Slabs),
    max_list([Height, Width, Top], Extent),
    once(( member(Thin-Large, Slabs), Depth < Thin, Extent > Large )),
    format(string(Reason), "wall piece: ~2f m thin, ~2f m tall or wide", [Depth, Extent]).

%!  cluster_choice(+Candidates, +Size, +Threshold, -Choice) is det.
%
%   Choice is what a cluster of Size is by the first stage (see the module comment):
%   object(Category, Probability) or rejected(Reason), Reason a string ("clutter", "unsure", "too
%   tall for furniture: ...", "implausible size for ...").  Candidates is the classifier's answer,
%   a list of Category-Probability from the most probable down; Threshold the classifier's
%   rejection threshold.  An empty list of candidates (a cluster that could not be described) is
%   unsure.

cluster_choice(Candidates, Size, Threshold, Choice) :-
    stage_choice(first, Candidates, Size, Threshold, Choice).

%!  stage_choice(+Stage, +Candidates, +Size, +Threshold, -Choice) is det.
%
%   As cluster_choice/4, with the size ranges of Stage (`first` or `fallback`).

stage_choice(Stage, Candidates, Size, Threshold, Choice) :-
    stage_decision(Stage, Candidates, Size, Threshold, Decision),
    (   Decision = no_size_fits(Reason)
    ->  Choice = rejected(Reason)
    ;   Choice = Decision
    ).

%   stage_decision(+Stage, +Candidates, +Size, +Threshold, -Decision): object(C, P), rejected(Reason),
%   or no_size_fits(Reason) when the size allows none but the background class (rule 4).
stage_decision(_, _, Size, _, rejected(Reason)) :-
    not_furniture(Size, Reason),
    !.
stage_decision(_, [Best-_|_], _, _, rejected("clutter")) :-
    background_category(Best),
    !.
stage_decision(_, [], _, _, rejected("unsure")) :-
    !.
stage_decision(Stage, Candidates, Size, Threshold, Decision) :-
    include(allowed_by_size(Stage, Size), Candidates, Allowed),
    foldl(add_probability, Allowed, 0.0, Total),
    (   Allowed = [Category-Probability|_],
        \+ background_category(Category)
    ->  (   Total > 0.0,
            Probability / Total >= Threshold
        ->  Decision = object(Category, Probability)
        ;   Decision = rejected("unsure")
        )
    ;   Candidates = [Best-_|_],
        once(stage_implausibility(Stage, Best, Size, Reason))
    ->  Decision = no_size_fits(Reason)
    ;   Decision = rejected("clutter")
    ).

%   allowed_by_size(+Stage, +Size, +Candidate): the background class allows any size; a category, the
%   sizes of its ranges in Stage and the rule of seats.
allowed_by_size(_, _, Category-_) :-
    background_category(Category),
    !.
allowed_by_size(Stage, Size, Category-_) :-
    stage_plausible(Stage, Category, Size).

add_probability(_-Probability, Sum0, Sum) :-
    Sum is Sum0 + Probability.

%!  cascade_choice(+Candidates, +Threshold, +FallbackCandidates, +FallbackThreshold, +Size, -Choice) is det.
%
%   What a cluster of Size is by a model with a fallback stage (see "Two stages" in the module
%   comment): the first stage's cluster_choice/4 over Candidates with Threshold, unless it sets
%   the cluster aside because no category's size fits; then, if the fallback stage's choice
%   (stage_choice/5 with its ranges) over FallbackCandidates with FallbackThreshold is an object,
%   Choice is fallback(Category, Probability, Reason), Reason the first stage's; else the first
%   stage's rejected(Reason).  A cluster the first stage calls background is
%   fallback(Category, Probability, "clutter") when the fallback stage's choice is an object of a
%   Category that is not among Candidates (the first stage does not know it), else
%   rejected("clutter").  FallbackCandidates `[]` (no fallback stage) gives cluster_choice/4's
%   choice.

cascade_choice(Candidates, Threshold, FallbackCandidates, FallbackThreshold, Size, Choice) :-
    stage_decision(first, Candidates, Size, Threshold, First),
    (   First = no_size_fits(Reason)
    ->  stage_decision(fallback, FallbackCandidates, Size, FallbackThreshold, Second),
        (   Second = object(Category, Probability)
        ->  Choice = fallback(Category, Probability, Reason)
        ;   Choice = rejected(Reason)
        )
    ;   First = rejected("clutter"),
        Candidates = [Best-_|_],
        background_category(Best),
        stage_decision(fallback, FallbackCandidates, Size, FallbackThreshold, object(Category, Probability)),
        \+ memberchk(Category-_, Candidates)
    ->  Choice = fallback(Category, Probability, "clutter")
    ;   Choice = First
    ).

%!  cluster_choices(+Clusters, +Threshold, -Choices) is det.
%
%   cluster_choices/4 with the fallback stage's threshold Threshold too.

cluster_choices(Clusters, Threshold, Choices) :-
    cluster_choices(Clusters, Threshold, Threshold, Choices).

%!  cluster_choices(+Clusters, +Threshold, +FallbackThreshold, -Choices) is det.
%
%   cascade_choice/6 for each cluster of a frame, as Python hands them over and takes them back
%   (`qsn3d.kb.api.choose_categories`): each cluster a dict with `candidates`, a list of
%   [Category, Probability] from the most probable down, optionally `fallback_candidates` (the
%   fallback stage's, the same way; none: `[]`), and `size`, a dict of height, width, depth and
%   top, and optionally length (the reported box's longer side); each choice a dict
%   `_{category: C, confidence: P}`, `_{category: C, confidence: P, stage: fallback, set_aside: R}`
%   (the fallback stage's object, R the first stage's reason) or `_{reason: R}`.

cluster_choices(Clusters, Threshold, FallbackThreshold, Choices) :-
    maplist(dict_choice(Threshold, FallbackThreshold), Clusters, Choices).

dict_choice(Threshold, FallbackThreshold, Cluster, Choice) :-
    maplist(candidate_pair, Cluster.candidates, Candidates),
    (   get_dict(fallback_candidates, Cluster, FallbackList)
    ->  maplist(candidate_pair, FallbackList, FallbackCandidates)
    ;   FallbackCandidates = []
    ),
    Dimensions = Cluster.size,
    maplist(float_of, [Dimensions.height, Dimensions.width, Dimensions.depth, Dimensions.top], [H, W, D, T]),
    (   get_dict(length, Dimensions, Length0)
    ->  L is float(Length0)
    ;   L = W
    ),
    cascade_choice(Candidates, Threshold, FallbackCandidates, FallbackThreshold, size(H, W, D, T, L), Decided),
    choice_dict(Decided, Choice).

candidate_pair([Category0, Probability0], Category-Probability) :-
    text_atom(Category0, Category),
    Probability is float(Probability0).

float_of(Number, Float) :- Float is float(Number).

choice_dict(object(Category, Probability), _{category: Category, confidence: Probability}).
choice_dict(fallback(Category, Probability, Reason),
            _{category: Category, confidence: Probability, stage: fallback, set_aside: Reason}).
choice_dict(rejected(Reason), _{reason: Reason}).
