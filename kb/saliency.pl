:- module(qsn3d_saliency,
          [ scene_index/2,              % +Facts, -Index
            index_objects/2,            % +Index, -Objects
            object_property/3,          % +Index, ?Object, ?Property
            most_salient/3,             % +Index, +Saliency, -Object
            description_order/4,        % +Index, +Saliency, +First, -Objects
            object_groups/2,            % +Index, -Groups
            object_describer/3,         % +Index, +Object, -Oriented
            holds_in_between/4,         % +Index, ?Object, ?A, ?B
            description_plan/3          % +Index, +Options, -Plan
          ]).
:- use_module(library(apply)).
:- use_module(library(lists)).
:- use_module(library(option)).
:- use_module(library(pairs)).
:- use_module(categories).

/** <module> Saliency and the description strategy of QSn3D (section 5.1, Algorithm 1)

What to say, and in which order, before any word is chosen.  The input is the list of
qualitative facts of a scene in the paper's predicates (and, when the facts come from a
scene JSON, the quantitative extras of qsn3d_model); the output is a *plan*, a list of

  - group(Distance, Count, Noun): "In the background there are two chairs."
  - observe(Object, Category, Distance, Location, Orientation): the object located with the
    deictic frame; Location is at(Label), between(Label1, Label2) or none, Orientation is
    oriented(Direction) or none.
  - intrinsic(Oriented, Category, Items): "The armchair has ...", Items a list of
    item(Object, Category, Label) in the oriented object's intrinsic frame.
  - in_between(Object-Category, A-CategoryA, B-CategoryB).

The rules, each with the sentence of the paper it reads (section 5.1 and Algorithm 1):

  1. The first object.  "First the most salient object is chosen, that is, either the
     biggest object in the scene or the closest object in the scene."  The biggest is the
     one with the largest object_volume/2; the closest the one with the smallest
     observer_range/2, or, from the qualitative facts alone, foreground before background
     and the centre before the sides; the first in the facts on a tie.  Facts as published
     hold no sizes: the biggest object is then the one the caller names (start(Object),
     `qsn3d narrate --start`), and no rule below reads a size the input does not give.
  2. The order.  "ObjectList = [firstObject, closeObject(1), ..., closeObject(m)]" and
     "Then, the rest of the objects are described, first considering those objects located
     at the same proximity to the observer as the most salient object (i.e. background),
     and then the other objects."  After the first object come the objects at its
     distance, then the others (foreground before background); within each, the close
     objects of the first object before the rest, then by the saliency measure (volumes,
     ranges or the proximity labels; the order of the facts when there are no sizes).
  3. Groups.  "If objects located at the same proximity belong to the same category, they
     can be referred together as a group (i.e. two chairs, ...)" and Algorithm 1's "if
     i.isInGroup() then describeGroup()".  Objects at the same distance form a group when
     they have the same category, or when the facts state a parent that their categories
     share: is_categorized(Category, Parent) (Table 2), or is_categorized(Object, Parent)
     beside the object's own category (Table 7).  Nothing else makes a group: the office
     facts state no parent for white-chair and wooden-chair, so they are never "two
     chairs".  The parent must also be the category model's (qsn3d_categories), whose
     words the narrative is read back with.  The group is announced when its first member
     is reached, if two or more members are not yet described, and its members follow one
     another.  An oriented member is then described without its observer location, as the
     published scenes 1 and 2 do ("There is an armchair (oriented to the front).").
  4. The deictic frame.  "if not(i.Described()) then ... describeObject_wrt_Observer(i)":
     each object not yet described is located with the observer's frame, an oriented one
     with its orientation.  An object is described once.
  5. The intrinsic frame.  "if i.isOriented() then for Object j in ObjectList do
     describeObject_wrt_CloseObject(j, i); setDescribed(j)" and "if an oriented object is
     selected as the most salient object, the QSn3D uses the corresponding intrinsic
     reference frame ... to describe the location of the rest of the close objects".  An
     oriented object then lists, in its intrinsic frame, each of its close objects (a
     close_object/2 fact with a location_wrt_close_object/3 fact) not yet described, in the
     order of its facts, and they count as described; an oriented object it lists takes
     its turn right after (the next of Algorithm 1's ObjectList).  The salient oriented
     object lists all of its close objects.
  6. The biggest oriented object.  "If there are two oriented objects, two relations are
     created. However, the spatial relation corresponding to the biggest oriented object
     is used."  This settles only what the salient object has not already said (rule 5):
     when every object has a size, an oriented object other than the salient one leaves
     an object that a bigger oriented object can also describe to the biggest such.  When
     sizes are not known, the first oriented object to reach it in the order of rules 2
     and 5 describes it (Algorithm 1 as written).

One rule is the reader's, not the paper's: after "two chairs" the next chairs mentioned
are taken to be those two (so does qsn3d_parsing), so while an announced group still has
members to mention, an object of the group's kind outside it is not listed by an oriented
object, and is located by the observer when its turn comes.

Bad input (an object without category or distance, a category or label without words, a
saliency by size without sizes or a named first object) is reported as
error(narrative_input(Message), _).
*/

:- multifile prolog:error_message//1.

prolog:error_message(narrative_input(Message)) -->
    [ '~w'-[Message] ].

%   The labels the grammar has words for, in their spatial order.
distance_order([foreground, background]).
location_order([left, centre, right]).

		 /*******************************
		 *          THE INDEX           *
		 *******************************/

%!  scene_index(+Facts, -Index) is det.
%
%   Index holds the facts of one scene by object, for the lookups of this module and of
%   qsn3d_grammar, with what both narratives need computed once: the saliency keys, the
%   describer of each object (rule 6), the kind each is grouped by (rule 3) and the groups.
%   Objects are the subjects of facts other than is_categorized/2, and the first arguments
%   of is_categorized/2 facts that are no category, in the order of their first fact;
%   is_categorized(Category, Parent) facts are the hierarchy the facts state.  Throws
%   error(narrative_input(Message), _) when an object has no category or no distance from
%   the observer, or when a category or a label has no words in the grammar.

scene_index(Facts, index(Objects, Records, InBetween, Quantitative, Groups)) :-
    must_be(list, Facts),
    split_facts(Facts, Subjected, Categorized, InBetween, Firsts),
    pairs_keys(Subjected, Subjects0),
    sort(Subjects0, Subjects),
    hierarchy(Categorized, Subjects, Hierarchy),
    list_to_set(Firsts, Candidates),
    include(object_candidate(Subjects, Hierarchy), Candidates, Objects),
    sort(Objects, ObjectSet),
    include(categorized_object(ObjectSet), Categorized, Categories),
    maplist(categorized_fact, Categories, CategoryFacts),
    append(CategoryFacts, Subjected, Keyed0),
    keysort(Keyed0, Keyed1),
    group_pairs_by_key(Keyed1, Keyed),
    (   ( memberchk(object_volume(_, _), Facts) ; memberchk(observer_range(_, _), Facts) )
    ->  Quantitative = true
    ;   Quantitative = false
    ),
    foldl(object_record(Keyed, Hierarchy), Objects, Records0, 0, _),
    saliency_keys(Records0, Records1),
    describers(Records1, Describers),
    maplist(record_describer(Describers), Records1, Records),
    Index0 = index(Objects, Records, InBetween, Quantitative, []),
    groups(Index0, Groups).

%   split_facts(+Facts, -Subjected, -Categorized, -InBetween, -Firsts): Object-Fact pairs of
%   the facts about one object, X-Category pairs of is_categorized/2, the in_between/3 facts,
%   and the first argument of each of the others, in order.
split_facts([], [], [], [], []).
split_facts([F|Fs], Subjected, Categorized, InBetween, Firsts) :-
    (   fact_subject(F, O)
    ->  Subjected = [O-F|Subjected1], Firsts = [O|Firsts1],
        split_facts(Fs, Subjected1, Categorized, InBetween, Firsts1)
    ;   F = is_categorized(X, C)
    ->  Categorized = [X-C|Categorized1], Firsts = [X|Firsts1],
        split_facts(Fs, Subjected, Categorized1, InBetween, Firsts1)
    ;   F = in_between(_, _, _)
    ->  InBetween = [F|InBetween1],
        split_facts(Fs, Subjected, Categorized, InBetween1, Firsts)
    ;   split_facts(Fs, Subjected, Categorized, InBetween, Firsts)
    ).

%   fact_subject(+Fact, -Object): the object a fact other than is_categorized/2 is about.
fact_subject(location_wrt_observer(O, _), O).
fact_subject(distance_wrt_observer(O, _), O).
fact_subject(close_object(O, _), O).
fact_subject(is_oriented(_, O, _), O).
fact_subject(location_wrt_close_object(O, _, _), O).
fact_subject(object_volume(O, _), O).
fact_subject(observer_range(O, _), O).
fact_subject(location_degree(O, _, _), O).
fact_subject(distance_degree(O, _, _), O).

%   hierarchy(+Categorized, +Subjects, -Pairs): Category-Parent from is_categorized/2 facts
%   whose first argument is no object: one that the category model knows, or that is
%   the category of something else.
hierarchy(Categorized, Subjects, Pairs) :-
    pairs_values(Categorized, Categories0),
    sort(Categories0, Categories),
    include(hierarchy_pair(Subjects, Categories), Categorized, Pairs).

hierarchy_pair(Subjects, Categories, C-_) :-
    \+ ord_memberchk(C, Subjects),
    (   category(C) -> true ; ord_memberchk(C, Categories) ).

object_candidate(Subjects, Hierarchy, X) :-
    (   ord_memberchk(X, Subjects) -> true
    ;   \+ memberchk(X-_, Hierarchy)
    ).

categorized_object(ObjectSet, O-_) :-
    ord_memberchk(O, ObjectSet).

categorized_fact(O-C, O-is_categorized(O, C)).

%   object_record(+Keyed, +Hierarchy, +Object, -Object-Record, +Position0, -Position)
%   The record of Object: its first fact of each kind (the facts' order), its lists in order.
object_record(Keyed, Hierarchy, O, O-Record, P0, P) :-
    P is P0 + 1,
    (   memberchk(O-Fs, Keyed) -> true ; Fs = [] ),
    object_fields(Fs, f(Cs, Location, Distance, Orientation, Volume, Range,
                        Degrees, Close, Intrinsic)),
    most_specific(Cs, Hierarchy, O, Category),
    check_record(O, Category, Location, Distance),
    stated_kind(Cs, Category, Hierarchy, Kind),
    Record = object(P0, Category, Location, Distance, Orientation, keys(Volume, Range),
                    Degrees, Close, Intrinsic, _Describer, Kind).

object_fields([], f([], none, none, none, none, none, [], [], [])).
object_fields([F|Fs], Fields) :-
    object_fields(Fs, Fields0),
    (   object_field(F, Fields0, Fields1) -> Fields = Fields1 ; Fields = Fields0 ).

object_field(is_categorized(_, C), f(Cs, L, D, Or, V, R, Dg, Cl, In),
             f([C|Cs], L, D, Or, V, R, Dg, Cl, In)).
object_field(location_wrt_observer(_, L), f(Cs, _, D, Or, V, R, Dg, Cl, In),
             f(Cs, L, D, Or, V, R, Dg, Cl, In)).
object_field(distance_wrt_observer(_, D), f(Cs, L, _, Or, V, R, Dg, Cl, In),
             f(Cs, L, D, Or, V, R, Dg, Cl, In)).
object_field(is_oriented(Answer, _, Direction), f(Cs, L, D, _, V, R, Dg, Cl, In),
             f(Cs, L, D, Or, V, R, Dg, Cl, In)) :-
    (   Answer == yes -> Or = Direction ; Or = none ).
object_field(object_volume(_, V), f(Cs, L, D, Or, _, R, Dg, Cl, In),
             f(Cs, L, D, Or, V, R, Dg, Cl, In)).
object_field(observer_range(_, R), f(Cs, L, D, Or, V, _, Dg, Cl, In),
             f(Cs, L, D, Or, V, R, Dg, Cl, In)).
object_field(location_degree(_, Label, Degree), f(Cs, L, D, Or, V, R, Dg, Cl, In),
             f(Cs, L, D, Or, V, R, [Label-Degree|Dg], Cl, In)).
object_field(close_object(_, X), f(Cs, L, D, Or, V, R, Dg, Cl, In),
             f(Cs, L, D, Or, V, R, Dg, [X|Cl], In)).
object_field(location_wrt_close_object(_, X, Label), f(Cs, L, D, Or, V, R, Dg, Cl, In),
             f(Cs, L, D, Or, V, R, Dg, Cl, [X-Label|In])).

%   most_specific(+Categories, +Hierarchy, +Object, -Category): the category of Object
%   that is no ancestor of another of its categories (scene 5 gives object_2e both
%   armChair and chair).
most_specific([], _, O, _) :- !,
    input_error('object ~w has no is_categorized/2 fact', [O]).
most_specific([Category], _, _, Category) :- !.
most_specific(Cs, Hierarchy, _, Category) :-
    (   member(Category, Cs),
        \+ ( member(Other, Cs), Other \== Category, ancestor(Other, Hierarchy, Category) )
    ->  true
    ;   Cs = [Category|_]
    ).

%   stated_kind(+Categories, +Category, +Hierarchy, -Kind): the kind Object is grouped by
%   (rule 3): a parent the facts state, by is_categorized(Object, Parent) beside its own
%   Category or by is_categorized(Category, Parent), that the category model agrees with;
%   else Category itself.
stated_kind(Cs, Category, Hierarchy, Kind) :-
    (   member(Parent, Cs), Parent \== Category, model_parent(Category, Parent)
    ->  Kind = Parent
    ;   memberchk(Category-Parent, Hierarchy), model_parent(Category, Parent)
    ->  Kind = Parent
    ;   Kind = Category
    ).

model_parent(Category, Parent) :-
    category(Parent),
    category_is_a(Category, Parent).

ancestor(Category, Hierarchy, Ancestor) :-
    parent(Category, Hierarchy, Parent),
    (   Ancestor = Parent
    ;   ancestor(Parent, Hierarchy, Ancestor)
    ).

parent(Category, Hierarchy, Parent) :-
    (   memberchk(Category-Parent0, Hierarchy) -> Parent = Parent0
    ;   category_parent(Category, Parent)
    ).

check_record(O, Category, Location, Distance) :-
    (   category(Category) -> true
    ;   input_error('category ~q of object ~w has no words in the lexicon \c
                     (kb/categories.pl needs a category/7 line for it)', [Category, O])
    ),
    (   Distance == none
    ->  input_error('object ~w has no distance_wrt_observer/2 fact', [O])
    ;   distance_order(Ds), memberchk(Distance, Ds) -> true
    ;   input_error('distance label ~q of object ~w has no words in the grammar \c
                     (it knows foreground and background)', [Distance, O])
    ),
    (   ( Location == none ; location_order(Ls), memberchk(Location, Ls) ) -> true
    ;   input_error('location label ~q of object ~w has no words in the grammar \c
                     (it knows left, centre and right)', [Location, O])
    ).

input_error(Format, Args) :-
    format(atom(Message), Format, Args),
    throw(error(narrative_input(Message), _)).

%   saliency_keys(+Records0, -Records): keys(Size, Proximity), smaller is more salient.
%   The volumes and ranges when every object has them; else no size key at all (rule 1:
%   facts as published hold no sizes) and the qualitative distance and location.
saliency_keys(Records0, Records) :-
    (   Records0 \== [], forall(member(_-R, Records0), ( arg(6, R, keys(V, _)), V \== none ))
    ->  Size = volume
    ;   Size = none
    ),
    (   Records0 \== [], forall(member(_-R, Records0), ( arg(6, R, keys(_, G)), G \== none ))
    ->  Proximity = range
    ;   Proximity = labels
    ),
    maplist(record_keys(Size, Proximity), Records0, Records).

record_keys(Size, Proximity, O-R0, O-R) :-
    R0 = object(P, C, L, D, Or, keys(V, G), Dg, Cl, In, De, K),
    (   Size == volume -> Minus is -V, SizeKey = Minus-P
    ;   SizeKey = none
    ),
    (   Proximity == range -> ProximityKey = G
    ;   distance_rank(D, DR),
        ( L == centre -> LR = 0 ; LR = 1 ),
        ProximityKey = DR-LR
    ),
    R = object(P, C, L, D, Or, keys(SizeKey, ProximityKey-P), Dg, Cl, In, De, K).

%   describers(+Records, -Describers): Object-Oriented, the describer of each object that
%   has one (see object_describer/3): the oriented object with the smallest size key among
%   those that have the object as a close object with an intrinsic location.  None when
%   the sizes are not known (rule 6).
describers(Records, Describers) :-
    findall(X-(Key-I),
            ( member(I-RI, Records),
              arg(5, RI, Direction), Direction \== none,
              arg(6, RI, keys(Key, _)), Key \== none,
              arg(8, RI, Close),
              arg(9, RI, Intrinsic),
              member(X-_, Intrinsic),
              X \== I,
              memberchk(X, Close)
            ),
            Pairs),
    keysort(Pairs, Sorted),
    group_pairs_by_key(Sorted, Grouped),
    maplist(smallest_key, Grouped, Describers).

smallest_key(X-Keyed, X-I) :-
    keysort(Keyed, [_-I|_]).

record_describer(Describers, O-R0, O-R) :-
    (   memberchk(O-Describer, Describers) -> true ; Describer = none ),
    R0 = object(P, C, L, D, Or, Keys, Dg, Cl, In, _, K),
    R = object(P, C, L, D, Or, Keys, Dg, Cl, In, Describer, K).

%!  index_objects(+Index, -Objects) is det.
%
%   Objects are the objects of the scene, in the order of the facts.

index_objects(index(Objects, _, _, _, _), Objects).

%!  object_property(+Index, ?Object, ?Property) is nondet.
%
%   Property holds of Object: category(C), location(L) (a label or none), distance(D),
%   orientation(Dir) (a direction or none), location_degree(L, D), close(Other),
%   intrinsic(Other, Label), describer(Oriented) (or none), kind(K) (what it is grouped
%   by: a stated parent or its category), saliency_key(Saliency, Key) (smaller is more
%   salient; no size key when the sizes are not known), position(P) (its rank in the
%   facts, from 0).

object_property(index(_, Records, _, _, _), O, Property) :-
    (   atom(O) -> memberchk(O-Record, Records) ; member(O-Record, Records) ),
    record_property(Property, Record).

record_property(position(P), R)        :- arg(1, R, P).
record_property(category(C), R)        :- arg(2, R, C).
record_property(location(L), R)        :- arg(3, R, L).
record_property(distance(D), R)        :- arg(4, R, D).
record_property(orientation(O), R)     :- arg(5, R, O).
record_property(saliency_key(size, K), R) :-
    arg(6, R, keys(K, _)), K \== none.
record_property(saliency_key(proximity, K), R) :-
    arg(6, R, keys(_, K)).
record_property(location_degree(L, D), R) :-
    arg(7, R, Ds), member(L-D, Ds).
record_property(close(X), R)           :- arg(8, R, Cs), member(X, Cs).
record_property(intrinsic(X, L), R)    :- arg(9, R, Is), member(X-L, Is).
record_property(describer(D), R)       :- arg(10, R, D).
record_property(kind(K), R)            :- arg(11, R, K).

property(Index, O, Property) :-
    object_property(Index, O, Property),
    !.

		 /*******************************
		 *           SALIENCY           *
		 *******************************/

%!  most_salient(+Index, +Saliency, -Object) is semidet.
%
%   Object is the most salient object for Saliency (`size` or `proximity`): the biggest,
%   or the closest to the observer; the first in the facts on a tie (rule 1).  Fails for a
%   scene without objects; throws error(narrative_input(_), _) for `size` when the facts
%   hold no sizes (object_volume/2): the caller names the biggest object then.

most_salient(Index, _, _) :-
    index_objects(Index, []),
    !,
    fail.
most_salient(Index, size, _) :-
    \+ object_property(Index, _, saliency_key(size, _)),
    !,
    input_error('the facts hold no sizes (object_volume/2): name the biggest object \c
                 (start(Object), qsn3d narrate --start OBJECT_ID)', []).
most_salient(Index, Saliency, Object) :-
    index_objects(Index, Objects),
    map_list_to_pairs(saliency_key(Index, Saliency), Objects, Keyed),
    keysort(Keyed, [_-Object|_]).

%   saliency_key(+Index, +Saliency, +Object, -Key): smaller is more salient (the key ends
%   with the object's position in the facts, so ties go to the first).
saliency_key(Index, Saliency, O, Key) :-
    property(Index, O, saliency_key(Saliency, Key)).

distance_rank(foreground, 0) :- !.
distance_rank(background, 1) :- !.
distance_rank(_, 99).

%!  description_order(+Index, +Saliency, +First, -Objects) is det.
%
%   Objects is Algorithm 1's ObjectList (rule 2): First, then the objects at First's
%   distance, then the others (nearer distances first); within each, the close objects of
%   First before the rest, then by Saliency (by the order of the facts for `size` when
%   there are no sizes).  The members of a group follow the first of them.

description_order(Index, Saliency, First, [First|Order]) :-
    index_objects(Index, Objects),
    exclude(==(First), Objects, Rest),
    property(Index, First, distance(D0)),
    map_list_to_pairs(order_key(Index, Saliency, First, D0), Rest, Keyed),
    keysort(Keyed, Sorted),
    pairs_values(Sorted, Order0),
    object_groups(Index, Groups),
    groups_together([First|Order0], Groups, [First|Order]).

order_key(Index, Saliency, First, D0, O, key(Same, DR, Close, Key)) :-
    property(Index, O, distance(D)),
    ( D == D0 -> Same = 0 ; Same = 1 ),
    distance_rank(D, DR),
    (   ( object_property(Index, First, close(O)) ; object_property(Index, O, close(First)) )
    ->  Close = 0
    ;   Close = 1
    ),
    (   saliency_key(Index, Saliency, O, Key0) -> Key = Key0
    ;   property(Index, O, position(Key))
    ).

%   groups_together(+Objects, +Groups, -Ordered): each group's members moved up behind its
%   first member.
groups_together([], _, []).
groups_together([O|Os], Groups, [O|Ordered]) :-
    (   member(group(_, _, Members), Groups), memberchk(O, Members)
    ->  partition(member_of(Members), Os, Others, Rest),
        append(Others, Rest1, Ordered),
        groups_together(Rest, Groups, Rest1)
    ;   groups_together(Os, Groups, Ordered)
    ).

%!  object_groups(+Index, -Groups) is det.
%
%   Groups is a list of group(Distance, Noun, Members): two or more objects at the same
%   distance of the same kind (rule 3: the same category, or a parent the facts state that
%   their categories share), Members in the order of the facts.  Noun is their category
%   when they share it (two stools), else the parent (two chairs).

object_groups(index(_, _, _, _, Groups), Groups).

groups(Index, Groups) :-
    index_objects(Index, Objects),
    findall(D-K-O,
            ( member(O, Objects),
              property(Index, O, distance(D)),
              property(Index, O, kind(K))
            ),
            Triples),
    findall(group(D, Noun, Members),
            ( setof(O, member(D-K-O, Triples), _),
              findall(O, member(D-K-O, Triples), Members),
              Members = [_, _|_],
              group_noun(Index, Members, K, Noun)
            ),
            Groups).

group_noun(Index, Members, Kind, Noun) :-
    maplist(object_category(Index), Members, Categories),
    (   sort(Categories, [Same]) -> Noun = Same ; Noun = Kind ).

member_of(List, X) :- memberchk(X, List).

object_category(Index, O, Category) :- property(Index, O, category(Category)).

%!  object_describer(+Index, +Object, -Oriented) is semidet.
%
%   Oriented is the oriented object that Object is left for (rule 6): of the oriented
%   objects that have Object as a close object with an intrinsic location, the biggest
%   (section 5.1: "the spatial relation corresponding to the biggest oriented object is
%   used").  Fails when the sizes are not known.  The salient object lists its close
%   objects whatever their describer (rule 5).

object_describer(Index, Object, Oriented) :-
    property(Index, Object, describer(Oriented)),
    Oriented \== none.

%!  holds_in_between(+Index, ?Object, ?A, ?B) is nondet.
%
%   Object lies between A and B: by the model's in_between/3 facts when the facts come from
%   a scene (they hold quantities); with the paper's facts alone, as seen by the observer:
%   Object in the centre, A on the left and B on the right.

holds_in_between(index(_, _, InBetween, true, _), O, A, B) :- !,
    member(in_between(O, A, B), InBetween).
holds_in_between(Index, O, A, B) :-
    Index = index(Objects, _, [], false, _),
    member(O, Objects), property(Index, O, location(centre)),
    member(A, Objects), property(Index, A, location(left)),
    member(B, Objects), property(Index, B, location(right)).

		 /*******************************
		 *          THE PLAN            *
		 *******************************/

%!  description_plan(+Index, +Options, -Plan) is det.
%
%   Plan says what one narrative says, in order (see the module comment).  Options:
%
%     - saliency(+Saliency): `size` (default) or `proximity`
%     - start(+Object): the most salient object, overriding Saliency's choice
%     - between(+Bool): locate an object "between" two labels when its graded location
%       (location_degree/3) gives the second label at least between_degree (default
%       false)
%     - between_degree(+Degree): default 0.25
%     - in_between(+Bool): in scenes of three objects, end with "The X is in between the
%       Y and the Z." where it holds (default false)

description_plan(Index, _, []) :-
    index_objects(Index, []),
    !.
description_plan(Index, Options, Plan) :-
    option(saliency(Saliency), Options, size),
    must_be(oneof([size, proximity]), Saliency),
    (   option(start(First), Options)
    ->  check_start(Index, First)
    ;   most_salient(Index, Saliency, First)
    ),
    description_order(Index, Saliency, First, Order),
    object_groups(Index, Groups),
    foldl(describe(Index, Groups, Options, First), Order, Plan0, s([], [], []), _),
    append(Plan0, Sentences),
    in_between_plan(Index, Options, Closing),
    append(Sentences, Closing, Plan).

check_start(Index, First) :-
    index_objects(Index, Objects),
    (   memberchk(First, Objects) -> true
    ;   atomic_list_concat(Objects, ', ', List),
        input_error('no object ~w in the scene (its objects: ~w)', [First, List])
    ).

%   describe(+Index, +Groups, +Options, +First, +Object, -Events, +State0, -State)
%   One turn of Algorithm 1's loop (rules 4 and 5), First the salient object.  State is
%   s(Described, Considered, Pending): the objects mentioned so far, the groups already
%   reached, and the members of the announced group that are still to be mentioned.
describe(Index, Groups, Options, First, I, Events, S0, S) :-
    observe(Index, Groups, Options, I, Events, Events1, S0, S1),
    turn(Index, First, I, Events1, [], S1, S).

%   turn(+Index, +First, +Oriented, -Events, ?Tail, +State0, -State)
%   Oriented describes its close objects; each oriented object it mentions takes its turn
%   right after, so that the reader follows the chain, and an object left for a bigger
%   describer (rule 6) that is mentioned before the object is reached still gets its
%   relation.
turn(Index, First, I, Events, Tail, S0, S) :-
    intrinsic(Index, First, I, Events, Events1, Items, S0, S1),
    foldl(item_turn(Index, First), Items, Events1-S1, Tail-S).

item_turn(Index, First, item(X, _, _), Events-S0, Tail-S) :-
    turn(Index, First, X, Events, Tail, S0, S).

observe(_, _, _, I, Events, Events, S, S) :-
    S = s(Described, _, _),
    memberchk(I, Described),
    !.
observe(Index, Groups, Options, I, Events, Tail, s(D0, C0, P0), s(D, C, P)) :-
    group_role(Groups, I, D0, C0, C, P0, P1, Events, Events1, Member),
    observation(Index, Options, I, Member, Event),
    Events1 = [Event|Tail],
    mentioned(I, D0, D, P1, P).

%   group_role(+Groups, +Object, +Described, +Considered0, -Considered, +Pending0, -Pending,
%              -Events, ?Tail, -Member)
%   Member is true when Object is described as a member of an announced group.  The first
%   member reached announces its group if two or more members are still to be described.
group_role(Groups, I, D0, C0, C, P0, P1, Events, Tail, Member) :-
    member(Group, Groups),
    Group = group(_, _, Members),
    memberchk(I, Members),
    !,
    (   memberchk(Group-Member0, C0)
    ->  Member = Member0, C = C0, P1 = P0, Events = Tail
    ;   announce(Group, D0, Member, Events, Tail, P0, P1),
        C = [Group-Member|C0]
    ).
group_role(_, _, _, C, C, P, P, Events, Events, false).

announce(group(Distance, Noun, Members), Described, Member, Events, Tail, P0, P) :-
    exclude(member_of(Described), Members, Undescribed),
    length(Undescribed, N),
    (   N >= 2
    ->  Member = true,
        Events = [group(Distance, N, Noun)|Tail],
        P = pending(Noun, Undescribed)
    ;   Member = false,
        Events = Tail,
        P = P0
    ).

observation(Index, Options, I, Member, observe(I, Category, Distance, Location, Orientation)) :-
    property(Index, I, category(Category)),
    property(Index, I, distance(Distance)),
    property(Index, I, orientation(Direction)),
    (   Direction == none -> Orientation = none ; Orientation = oriented(Direction) ),
    (   Member == true, Orientation \== none
    ->  Location = none                      % scenes 1 and 2: "There is an armchair (...)."
    ;   observer_location(Index, Options, I, Location)
    ).

observer_location(Index, Options, I, Location) :-
    property(Index, I, location(Label)),
    (   Label == none
    ->  Location = none
    ;   option(between(true), Options),
        between_labels(Index, Options, I, Label, First, Second)
    ->  Location = between(First, Second)
    ;   Location = at(Label)
    ).

%   between_labels(+Index, +Options, +Object, +Label, -First, -Second): the graded location
%   of Object gives the label next to its crisp Label at least between_degree.
between_labels(Index, Options, I, Label, First, Second) :-
    option(between_degree(Threshold), Options, 0.25),
    location_order(Order),
    findall(Degree-Other,
            ( object_property(Index, I, location_degree(Other, Degree)),
              Other \== Label,
              neighbours(Order, Label, Other),
              Degree >= Threshold
            ),
            Candidates),
    max_member(_-Neighbour, Candidates),
    (   nextto(Label, Neighbour, Order) -> First-Second = Label-Neighbour
    ;   First-Second = Neighbour-Label
    ).

neighbours(Order, A, B) :- nextto(A, B, Order), !.
neighbours(Order, A, B) :- nextto(B, A, Order).

%   intrinsic(+Index, +First, +Oriented, -Events, ?Tail, -Items, +State0, -State)
%   Algorithm 1's inner loop (rules 5 and 6): an oriented object describes its close
%   objects that are not yet described, except, when it is not the salient object First,
%   those left for a bigger oriented object.  While an announced group still has members
%   to mention, an object of the group's kind outside it waits: the reader, like the
%   parser, takes the next chairs after "two chairs" to be those two.
intrinsic(Index, First, I, Events, Tail, Items, S0, S) :-
    property(Index, I, orientation(Direction)),
    Direction \== none,
    findall(X-L, object_property(Index, I, intrinsic(X, L)), Relations),
    intrinsic_items(Relations, Index, First, I, Items, S0, S1),
    Items \== [],
    !,
    property(Index, I, category(Category)),
    Events = [intrinsic(I, Category, Items)|Tail],
    S = S1.
intrinsic(_, _, _, Tail, Tail, [], S, S).

intrinsic_items([], _, _, _, [], S, S).
intrinsic_items([X-Label|Relations], Index, First, I, Items, S0, S) :-
    S0 = s(D0, C, P0),
    (   \+ memberchk(X, D0),
        object_property(Index, I, close(X)),
        may_describe(Index, First, I, X),
        property(Index, X, category(Category)),
        \+ waits_for_group(X, Category, P0)
    ->  Items = [item(X, Category, Label)|Items1],
        mentioned(X, D0, D, P0, P),
        S1 = s(D, C, P)
    ;   Items = Items1,
        S1 = S0
    ),
    intrinsic_items(Relations, Index, First, I, Items1, S1, S).

%   may_describe(+Index, +First, +Oriented, +Object): Oriented may list Object (rule 6).
may_describe(_, First, I, _) :-
    I == First,
    !.
may_describe(Index, _, I, X) :-
    \+ ( object_describer(Index, X, Other), Other \== I ).

waits_for_group(X, Category, pending(Noun, Remaining)) :-
    Remaining \== [],
    \+ memberchk(X, Remaining),
    category_is_a(Category, Noun),
    !.

mentioned(X, D0, [X|D0], P0, P) :-
    (   P0 = pending(Noun, Remaining0)
    ->  exclude(==(X), Remaining0, Remaining),
        P = pending(Noun, Remaining)
    ;   P = P0
    ).

%   in_between_plan(+Index, +Options, -Events): "in between" for scenes of three objects,
%   beyond the paper (section 7: it may have told scenes 11 and 12 apart).
in_between_plan(Index, Options, Events) :-
    option(in_between(true), Options),
    index_objects(Index, [_, _, _]),
    !,
    findall(in_between(O-CO, A-CA, B-CB),
            ( holds_in_between(Index, O, A, B),
              property(Index, O, category(CO)),
              property(Index, A, category(CA)),
              property(Index, B, category(CB))
            ),
            Events0),
    first_per_object(Events0, Events).
in_between_plan(_, _, []).

in_between_of(O, in_between(X-_, _, _)) :- X == O.

first_per_object([], []).
first_per_object([E|Es], [E|Rest]) :-
    E = in_between(O-_, _, _),
    exclude(in_between_of(O), Es, Others),
    first_per_object(Others, Rest).
