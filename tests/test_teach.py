"""Teaching it your room (issue 16, parts 2-3): labelled clusters, categories the user names with their words
and knowledge, `qsn3d train DIR -o MODEL --with-bundled`, and the narratives of a model that was taught.

The end-to-end test is the loop a user goes through on real captures (NYU Depth v2's dining room, from
../shared/reference/real/): segment frames 1 and 3, label their clusters (tests/fixtures/teach/nyu_labels.json,
judged by eye, see its note), name the categories (tests/fixtures/teach/categories.json), train with the
bundled views, and describe frame 5, which was not trained on.
"""

from __future__ import annotations

import importlib.util
import json
import math
import shutil
import time
from pathlib import Path
from types import ModuleType

import pytest
from qsn3d.perception.classifier import CategoryClassifier
from qsn3d.perception.training import article_of, derived_words, noun_of, plural_of, render_views
from qsn3d.server.cli import main

from tests.support import SHARED_REFERENCE, needs_reference

ROOT = Path(__file__).resolve().parent.parent
FIXTURES = ROOT / "tests" / "fixtures" / "teach"
REAL = SHARED_REFERENCE / "real"


def run(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    status = main(list(args))
    captured = capsys.readouterr()
    return status, captured.out, captured.err


# --- the words of a category the user names --------------------------------------------------------------


@pytest.mark.parametrize(("name", "noun", "plural", "article"), [
    ("dining-chair", "dining chair", "dining chairs", "a"),
    ("sideTable", "side table", "side tables", "a"),
    ("chest_of_drawers", "chest of drawers", "chests of drawers", "a"),
    ("armoire", "armoire", "armoires", "an"),
    ("umbrella-stand", "umbrella stand", "umbrella stands", "an"),
    ("unit-shelf", "unit shelf", "unit shelves", "a"),
    ("hourglass", "hourglass", "hourglasses", "an"),
    ("bookcase", "bookcase", "bookcases", "a"),
    ("toy-library", "toy library", "toy libraries", "a"),
    ("sofa2", "sofa2", "sofa2s", "a"),
])
def test_words_from_the_name(name: str, noun: str, plural: str, article: str) -> None:
    assert (noun_of(name), plural_of(noun_of(name)), article_of(noun_of(name))) == (noun, plural, article)


def test_given_words_win_and_oriented_comes_from_half_the_views() -> None:
    words = derived_words("dining-chair", {"parent": "chair", "plural": "dining chairs"}, [True, False, True])
    assert words == {"parent": "chair", "noun": "dining chair", "plural": "dining chairs", "article": "a",
                     "oriented": True}
    # A front (a seat or a back) in half of the views is enough: a view from behind hides the seat.
    assert derived_words("bench", None, [True, False])["oriented"] is True
    assert derived_words("bench", None, [False, True, False])["oriented"] is False
    assert derived_words("bench", {"oriented": False}, [True])["oriented"] is False
    assert derived_words("bench", {"oriented": True}, [False])["oriented"] is True
    assert derived_words("bench", None, [])["oriented"] is False


# --- a taught category in the knowledge base ---------------------------------------------------------------

DINING_CHAIR = {"parent": "chair", "noun": "dining chair", "plural": "dining chairs", "article": "a",
                "oriented": True, "size": {"height": [0.7, 1.1]}}


def chair(identifier: str, category: str, x: float, z: float, facing: list[float] | None) -> dict:
    return {"id": identifier, "category": category, "centre": [x, 0.5, z], "size": [0.5, 0.9, 0.5], "facing": facing}


ROOM = {"id": "before", "objects": [chair("o1", "dining-chair", 0.5, 2.0, [0, 0, -1]),
                                    chair("o2", "dining-chair", 1.2, 2.2, [0, 0, -1]),
                                    chair("o3", "armChair", -0.8, 3.0, [0, 0, -1]),
                                    chair("o4", "sideboard", -1.5, 1.5, None)]}


def test_a_taught_category_is_narrated_grouped_asked_about_and_tidied() -> None:
    from qsn3d.kb import api, narrative, reasoning

    taught = api.use_category_words({"dining-chair": DINING_CHAIR, "armChair": {"noun": "arm", "size": {}},
                                     "sideboard": {"noun": "sideboard", "plural": "sideboards", "article": "a",
                                                   "parent": None, "oriented": False}})
    assert taught == ["dining-chair", "sideboard"]  # armChair is the table's: its words stay the paper's
    try:
        texts = narrative.narratives(ROOM)
        assert "two dining chairs" in texts["A"] and "a sideboard" in texts["A"] and "an armchair" in texts["A"]
        assert "is_categorized('dining-chair', chair)." in api.fact_clauses(ROOM)
        assert reasoning.ask("how many dining chairs are there?", ROOM)["answer"] == "There are two dining chairs."
        assert reasoning.ask("how many chairs are there?", ROOM)["answer"].startswith("There are three chairs")
        assert reasoning.ask("where is the sideboard?", ROOM)["answer"].startswith("The sideboard is on the left")
        after = {"id": "after", "objects": [chair("o1", "dining-chair", -0.2, 3.6, [1, 0, 0]), *ROOM["objects"][1:]]}
        steps = reasoning.diff(ROOM, after)["steps"]
        assert steps and steps[0]["category"] == "dining-chair" and "Put the dining chair back" in steps[0]["text"]
    finally:
        api.use_category_words({})
    with pytest.raises(Exception, match="no words in the lexicon"):  # untaught again
        narrative.narratives(ROOM)


def test_narrate_reads_the_words_a_described_scene_carries(tmp_path: Path,
                                                           capsys: pytest.CaptureFixture[str]) -> None:
    scene = tmp_path / "scene.json"
    scene.write_text(json.dumps({"objects": ROOM["objects"][:2], "categories": {"dining-chair": DINING_CHAIR}}))
    status, out, err = run(capsys, "narrate", str(scene))
    assert status == 0 and "two dining chairs" in out, err
    from qsn3d.kb import api

    api.use_category_words({})  # as in a fresh process: without the words the scene carried, exit 2
    scene.write_text(json.dumps({"objects": ROOM["objects"][:2]}))
    status, _, err = run(capsys, "narrate", str(scene))
    assert status == 2 and "dining-chair" in err


# --- training on a directory ------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def views(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Rendered single-object views of two categories, renamed as the user's: footstool and waste-bin."""
    directory = tmp_path_factory.mktemp("views")
    render_views(directory, 4, seed=5, categories=["stool", "rubbishBin"], progress=False)
    (directory / "stool").rename(directory / "footstool")
    (directory / "rubbishBin").rename(directory / "waste-bin")
    return directory


def copy_of(views: Path, tmp_path: Path) -> Path:
    target = tmp_path / "teach"
    shutil.copytree(views, target)
    return target


def test_train_writes_the_words_into_the_model(views: Path, tmp_path: Path,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    directory = copy_of(views, tmp_path)
    (directory / "categories.json").write_text(json.dumps({"footstool": {"parent": "stool", "oriented": False},
                                                           "waste-bin": {"parent": "receptacle", "noun": None},
                                                           "receptacle": {"parent": "none"}, "unused": {}}))
    (directory / "unlabelled").mkdir()
    (directory / "unlabelled" / "junk.pcd").write_text("not a cloud: unlabelled/ is never read")
    model = tmp_path / "model.npz"
    status, out, err = run(capsys, "train", str(directory), "-o", str(model), "--cv", "2", "--augment", "0",
                           "--C-grid", "10", "--gamma-grid", "0.001")
    assert status == 0, err
    info = CategoryClassifier.load(model).category_info
    assert info["footstool"] | {"size": None} == {"parent": "stool", "noun": "footstool", "plural": "footstools",
                                                 "article": "a", "oriented": False, "size": None}
    assert info["waste-bin"]["noun"] == "waste bin" and info["waste-bin"]["parent"] == "receptacle"
    assert info["receptacle"]["noun"] == "receptacle" and "unused" not in info  # a parent without views
    assert info["receptacle"]["parent"] is None
    assert "cross-validated accuracy per category: footstool" in out and "confusion matrix" in out
    assert "warning: footstool has only 4 view(s) (fewer than 10)" in out
    assert "category footstool: a footstool, footstools; parent stool; not oriented" in out


def test_augmented_copies_weigh_few_views(views: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    directory = copy_of(views, tmp_path)
    model = tmp_path / "model.npz"
    status, out, err = run(capsys, "train", str(directory), "-o", str(model), "--augment", "12",
                           "--C-grid", "10", "--gamma-grid", "0.001")
    assert status == 0, err
    assert CategoryClassifier.load(model).describe()["views"] == {"footstool": 12, "waste-bin": 12}
    assert "views: 24 (footstool 12 (4 yours, 8 perturbed copies), waste-bin 12 (4 yours, 8 perturbed copies))" in out
    assert "warning: footstool has only 4 view(s) (fewer than 10), brought to 12 by perturbed copies" in out


@pytest.mark.parametrize(("document", "message"), [
    ("{", "invalid JSON"),
    ("[]", "expected an object"),
    ('{"foot stool": {}}', "'foot stool' is not a valid category name"),
    ('{"footstool": {"oriented": "yes"}}', "footstool.oriented: wrong type str"),
    ('{"footstool": {"noun": "Foot  Stool"}}', "is not lower-case words"),
    ('{"footstool": {"article": "the"}}', "is not 'a' or 'an'"),
    ('{"footstool": {"colour": "red"}}', "unknown key 'colour'"),
    ('{"footstool": {"parent": "footstool"}}', "not its own parent"),
    ('{"footstool": {"parent": "hammock"}}', "'hammock' is no category the knowledge base knows"),
    ('{"footstool": []}', "expected an object of parent"),
])
def test_a_bad_categories_file_is_exit_2_and_nothing_written(views: Path, tmp_path: Path, document: str,
                                                              message: str, capsys: pytest.CaptureFixture[str]) -> None:
    directory = copy_of(views, tmp_path)
    (directory / "categories.json").write_text(document)
    model = tmp_path / "model.npz"
    status, _, err = run(capsys, "train", str(directory), "-o", str(model), "--augment", "0")
    assert status == 2 and message in err and len(err.strip().splitlines()) == 1, err
    assert not model.exists() and [p.name for p in tmp_path.iterdir()] == ["teach"]


def test_bad_directories_are_exit_2(views: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    directory = copy_of(views, tmp_path)
    model = tmp_path / "model.npz"
    (directory / "waste bin").mkdir()
    status, _, err = run(capsys, "train", str(directory), "-o", str(model))
    assert status == 2 and "'waste bin' is not a valid category name" in err
    (directory / "waste bin").rmdir()
    shutil.rmtree(directory / "waste-bin")
    status, _, err = run(capsys, "train", str(directory), "-o", str(model))
    assert status == 2 and "at least 2 categories" in err
    status, _, err = run(capsys, "train", str(directory), "-o", str(model), "--C-grid", "ten")
    assert status == 2 and "--C-grid" in err
    assert not model.exists()


# --- the loop on real captures ------------------------------------------------------------------------------


@needs_reference(REAL / "nyu_diningroom_f5_depth.pgm")
def test_teach_the_dining_room_then_describe_a_frame_not_trained_on(tmp_path: Path,
                                                                    capsys: pytest.CaptureFixture[str]) -> None:
    labels = json.loads((FIXTURES / "nyu_labels.json").read_text())["labels"]
    directory, model = tmp_path / "teach", tmp_path / "room.npz"
    start = time.perf_counter()
    status, _, err = run(capsys, "segment", str(REAL / "nyu_diningroom_f1_depth.pgm"),
                         str(REAL / "nyu_diningroom_f3_depth.pgm"), "-o", str(directory))
    assert status == 0, err
    entries = json.loads((directory / "clusters.json").read_text())
    # The user's labelling, moving files into DIR/<category>/: each judged cluster's label goes to the cluster
    # now nearest to where it was judged (floor plane, within 0.3 m, one to one). Segmentation has cut more
    # pieces out of the far walls since the labels were judged; those new pieces stay unlabelled.
    pairs = sorted((math.dist((entry["centre"][0], entry["centre"][2]), (label["centre"][0], label["centre"][2])),
                    Path(entry["file"]).name, name) for entry in entries for name, label in labels.items()
                   if Path(entry["file"]).name.split("-")[0] == name.split("-")[0])
    taken: set[str] = set()
    matched: dict[str, str] = {}
    for distance, file, name in pairs:
        if distance <= 0.3 and file not in taken and name not in matched:
            taken.add(file)
            matched[name] = file
    furniture = {name for name, label in labels.items() if label["category"] not in (None, "clutter")}
    assert furniture <= set(matched), furniture - set(matched)  # every judged piece of furniture is still there
    for name, label in labels.items():  # (the far-wall blobs judged clutter are cut into pieces now)
        if label["category"] is not None and name in matched:
            (directory / label["category"]).mkdir(exist_ok=True)
            (directory / "unlabelled" / matched[name]).rename(directory / label["category"] / matched[name])
    shutil.copy(FIXTURES / "categories.json", directory / "categories.json")
    status, out, err = run(capsys, "train", str(directory), "-o", str(model), "--with-bundled")
    assert status == 0, err
    trained = time.perf_counter() - start
    taught = CategoryClassifier.load(model)
    assert {"dining-chair", "wing-chair", "sideboard", "armChair", "stool", "clutter"} <= set(taught.classes_)
    assert taught.category_info["dining-chair"]["noun"] == "dining chair"
    assert taught.category_info["sideboard"] | {"size": None} == {  # no entry in categories.json: derived
        "parent": None, "noun": "sideboard", "plural": "sideboards", "article": "a", "oriented": False, "size": None}
    assert "warning: sideboard has only 2 view(s)" in out and "cross-validated accuracy per category" in out

    # A frame trained on: the taught words, grouped ("two dining chairs").
    status, out, err = run(capsys, "describe", str(REAL / "nyu_diningroom_f1_depth.pgm"), "--model", str(model),
                           "--format", "json")
    assert status == 0, err
    f1 = json.loads(out)
    # The three dining chairs of the table's near side (the right one cut from the table at its weak links,
    # clusters.split_weak_links; before that, two).
    assert [obj["category"] for obj in f1["objects"]].count("dining-chair") == 3
    # Narrated in the taught words. Grouped ("dining chairs") when they are the narrative's salient objects;
    # since the fallback stage names the table-and-chair cluster left unlabelled (a "bed", kb/plausibility.pl:
    # background to the first stage, a category it does not know), the bed is, and its chairs are said one by
    # one around it ("The bed has a dining chair in the front, ...").
    narrative_f1 = f1["narratives"]["A"]
    assert ("dining chairs" in narrative_f1 or "a dining chair" in narrative_f1) and "a wing chair" in narrative_f1

    # The frame not trained on: what it finds of the taught categories is narrated with their words. (Which
    # of f5's clusters it finds is another matter: with two views of the sideboard and four of the dining
    # chairs, a change of one label moves it; see the report of issue 16.)
    status, out, err = run(capsys, "describe", str(REAL / "nyu_diningroom_f5_depth.pgm"), "--model", str(model),
                           "--format", "json")
    assert status == 0, err
    f5 = json.loads(out)
    print(f"f5 objects: {[(o['category'], o['centre']) for o in f5['objects']]}; narratives: {f5['narratives']}; "
          f"segment + train {trained:.0f} s")
    found = {obj["category"] for obj in f5["objects"]} & {"dining-chair", "wing-chair", "sideboard"}
    # Its wing-back armchair is a cluster of its own since the weak-link cuts (it was one with the sofa and the
    # side table), and the taught model finds it: a wing chair within 0.5 m of where it stands (x 0.35, z 2.57
    # on the floor plane, as evaluate-real puts its annotation, tests/fixtures/real). What else it finds is
    # held to its words rather than to being right (the chest at the back is taken for a wing chair too).
    assert any(obj["category"] == "wing-chair" and math.hypot(obj["centre"][0] - 0.35, obj["centre"][2] - 2.57) < 0.5
               for obj in f5["objects"]), f5["objects"]
    assert set(f5.get("categories", {})) == found
    # Scored as the target scores it (scripts/evaluate_teaching.py against the annotations of
    # tests/fixtures/real): the armchair found as the wing chair it was taught as, nothing reported where no
    # furniture stands.
    taught_as = {"armchair": "wing-chair", "dining chair": "dining-chair", "sideboard": "sideboard"}
    scored = evaluate_teaching().score_test(f5, lambda piece: taught_as.get(piece["name"], "-"),
                                            set(taught_as.values()))
    assert scored["found_taught"] >= 1 and scored["false_reports"] == 0, scored
    for category in found:
        words = taught.category_info[category]
        assert f5["categories"][category] == {key: words[key] for key in ("parent", "noun", "plural", "article",
                                                                          "oriented")}
        narrative_a = f5["narratives"]["A"]
        assert f"{words['article']} {words['noun']}" in narrative_a or words["plural"] in narrative_a
        assert any("is_categorized(object_" in fact and category in fact for fact in f5["facts"])


def evaluate_teaching() -> ModuleType:
    """scripts/evaluate_teaching.py as a module."""
    spec = importlib.util.spec_from_file_location("evaluate_teaching", ROOT / "scripts" / "evaluate_teaching.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


# The floor of issue 16's target as scripts/evaluate_teaching.py measures it (the README gives the figures):
# f5's pieces found with the category taught from f1's and f3's clusters labelled by the annotations. Still 2
# (the armchair, the sofa) since the box labelling and the few-view size ranges (session 7): the chest of
# drawers is more like the two armchair views than like the one chest view in the classifier's own feature
# space, the sideboard's cluster (with its tea set and a strip of the wall, 1.46 m tall) is taken for
# clutter, and the side table has no cluster of its own in f3 or f5 (the segmentation joins it to the sofa).
F5_FOUND_WITH_THE_TAUGHT_CATEGORY = 2


@needs_reference(REAL / "nyu_diningroom_f5_depth.pgm")
def test_the_target_f1_f3_labelled_by_the_annotations_then_f5(tmp_path: Path) -> None:
    """What the issue's withheld check does, with our annotations: segment f1 and f3, label their clusters by
    the annotated pieces (the piece whose box and range gate hold half a cluster's points, else clutter:
    evaluate_teaching's box labelling) with the piece's name as a user would type it,
    train with the bundled views, describe f5. The armchair, seen from behind, is found as the armchair it was
    taught as and faces away (its views show a seat or a back in half of them: oriented); nothing is reported
    where no furniture stands. (About 5 minutes: segmentation, features, training with the bundled views.)"""
    module = evaluate_teaching()
    report = module.evaluate(tmp_path / "teach", "name", "box", [], verbose=False)
    # The box labelling teaches f3's sideboard cluster as the sideboard (the pairing by centres gave it to
    # clutter, its centre being 0.51 m from the annotated point, and a strip of the wall to the sideboard).
    labels = {d["file"]: d["label"] for d in report["labels"]}
    assert labels["nyu_diningroom_f3_depth-1.pcd"] == "sideboard", labels
    print(module.text_report(report))
    assert_f5_floor(report, module)


def assert_f5_floor(report: dict, module: object) -> None:
    """The floor of issue 16's target on f5 (scripts/evaluate_teaching.py's report): the pieces found with the
    taught category, no false report, the armchair seen from behind facing away."""
    text = module.text_report(report)  # type: ignore[attr-defined]
    assert report["furniture"] == 5
    assert report["found_taught"] >= F5_FOUND_WITH_THE_TAUGHT_CATEGORY, text
    assert report["false_reports"] == 0, text
    armchair = next(piece for piece in report["pieces"] if piece["expected"] == "armchair")
    assert armchair["right"] and armchair["facing"] is not None and abs(armchair["facing"]) > 90.0, armchair
