"""Fit a quantitative layout to one of the QSn3D paper's published scenes.

The paper publishes, for scenes 1-12, only the qualitative facts its system derived; this
script searches for object positions and facings (x, z and the facing angle of each object)
from which the real rules of ``kb/model.pl`` derive exactly those facts, give or take the
differences recorded in ``tests/fixtures/published/expected-differences.json``, for facts no
layout can give under the rules.  Every candidate is judged by Prolog itself through
:mod:`kb.prolog`; the script re-implements none of the rules.

Besides the facts, a layout must be realistic: every object 1-4.5 m ahead and inside the
camera's field of view (|x| < 0.55 z), footprints that do not overlap, the published biggest
object (``salient_A``) the biggest by volume and the published closest one (``salient_B``) the
nearest to the observer.

The search runs in two phases: simulated annealing on the number of wrong facts until a
layout is acceptable, then hill climbing on its *margin*, the largest perturbation (metres of
position, and 100 degrees of facing per metre) that no tested perturbation of the layout
turns unacceptable, so that the published scenes do not sit on a boundary of the rules.

    .venv/bin/python scripts/fit_published_scene.py 2 --write      # scenes/published/scene02.json
    .venv/bin/python scripts/fit_published_scene.py 1 5 --refine   # improve the margin of existing files
"""

from __future__ import annotations

import argparse
import functools
import json
import math
import random
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from qsn3d.kb.prolog import query_once  # noqa: E402

SCENES = ROOT / "scenes" / "published"
FIXTURES = ROOT / "tests" / "fixtures" / "published"

PAPER_PREDICATES = (
    "is_categorized",
    "location_wrt_observer",
    "distance_wrt_observer",
    "close_object",
    "is_oriented",
    "location_wrt_close_object",
)

# Bounding boxes (width x, height y, depth z in metres) of the furniture of the paper.
SIZES = {
    "armChair": (0.8, 0.9, 0.8),
    "officeChair": (0.6, 1.0, 0.6),
    "stool": (0.36, 0.46, 0.36),
    "rubbishBin": (0.3, 0.35, 0.3),
    "white-table": (0.55, 0.72, 0.55),  # one-legged round table
    "wooden-chair": (0.45, 0.85, 0.5),
    "white-chair": (0.5, 0.9, 0.55),
}
# Scene 7 has the table bigger than the wooden chair, scene 8 the wooden chair bigger than the
# table: with one box per category no layout gives both, so scene 8's chair is seen a little bigger.
SCENE_SIZES = {8: {"wooden-chair": (0.5, 0.9, 0.5)}}

# Facing angle (degrees, 0 towards the observer, positive towards the observer's right) at the
# middle of each sector of is_oriented/4.
SECTOR_ANGLES = {
    "front": 0, "front_right": 45, "right": 90, "back_right": 135,
    "back": 180, "back_left": -135, "left": -90, "front_left": -45,
}

CAMERA_HEIGHT = 1.0
FIELD_OF_VIEW = 0.55  # |x| < FIELD_OF_VIEW * z
DEPTH_RANGE = (1.0, 4.5)
CLEARANCE = 0.05  # metres between footprints
DEGREES_PER_METRE = 100.0  # how a margin in metres translates to facing angles


def normalise_fact(text: str) -> str:
    """A published or derived fact as canonical text, as ``~q`` writes it: no spaces, no full
    stop, hyphenated atoms such as ``white-table`` quoted (tests/test_published_model.py reads
    facts the same way, and checks every layout this script writes)."""
    text = text.strip().removesuffix(".").replace(" ", "")
    return re.sub(r"(?<![\w'])([a-z]\w*(?:-[a-z]\w*)+)(?![\w'])", r"'\1'", text)


@functools.cache
def published_scenes() -> dict[int, dict]:
    """The twelve published scenes by number, from the test fixtures."""
    scenes = {}
    for name in ("published-home-scenes.json", "published-office-facts.json"):
        for scene in json.loads((FIXTURES / name).read_text(encoding="utf-8"))["scenes"]:
            scenes[scene["scene"]] = scene
    return scenes


@functools.cache
def recorded() -> dict:
    """The recorded differences, scene parameters and salient categories of the published scenes
    (tests/fixtures/published/expected-differences.json, which the published-scene test reads too)."""
    return json.loads((FIXTURES / "expected-differences.json").read_text(encoding="utf-8"))


def expected_differences() -> dict[int, dict]:
    """The recorded differences between published and derived facts, by scene number."""
    return {int(number): kinds for number, kinds in recorded()["differences"].items()}


def target_facts(number: int) -> set[str]:
    """The facts scene ``number`` must derive: published, minus missing, plus extra."""
    published = {normalise_fact(f) for f in published_scenes()[number]["facts"]}
    difference = expected_differences().get(number, {})
    missing = {normalise_fact(f) for f in difference.get("missing", ())}
    extra = {normalise_fact(f) for f in difference.get("extra", ())}
    return (published - missing) | extra


GOAL = (
    "qsn3d_model:scene_json_facts(Scene, [], _Facts),"
    "findall(_S, ( member(_F, _Facts), functor(_F, _N, _), memberchk(_N, Names),"
    " format(string(_S), '~q', [_F]) ), Strings)"
)


def derived_facts(scene: dict) -> set[str]:
    """The paper's facts that the rules derive for ``scene`` (a scene-format dict)."""
    answer = query_once(GOAL, Scene=scene, Names=list(PAPER_PREDICATES))
    return {normalise_fact(s) for s in answer["Strings"]}


class Problem:
    """One published scene: its objects, what they must derive, and what a layout looks like."""

    def __init__(self, number: int):
        self.number = number
        published = published_scenes()[number]
        self.target = target_facts(number)
        self.objects = []  # (id, category, sector or None)
        sectors = {}
        for fact in published["facts"]:
            fact = normalise_fact(fact)
            if match := re.fullmatch(r"is_oriented\((yes|no),(\w+),(\w+)\)", fact):
                sectors[match[2]] = match[3] if match[1] == "yes" else None
        for fact in published["facts"]:
            match = re.fullmatch(r"is_categorized\((object_\w+),'?([\w-]+)'?\)", normalise_fact(fact))
            # only the first category of an object: scenes 5 and 6 also give it its parent
            if match and match[1] not in {obj_id for obj_id, _, _ in self.objects}:
                self.objects.append((match[1], match[2], sectors.get(match[1])))
        sizes = {**SIZES, **SCENE_SIZES.get(number, {})}
        self.sizes = [sizes[category] for _, category, _ in self.objects]
        salient = recorded()["salient_categories"]  # the published salient object's name -> category
        self.biggest = salient[published["salient_A"]]
        self.closest = salient[published["salient_B"]]
        self.params = None

    # A layout is a list of [x, z, facing angle or None] per object.
    def random_layout(self, rng: random.Random) -> list[list]:
        layout = []
        for _, _, sector in self.objects:
            z = rng.uniform(1.3, 4.2)
            x = rng.uniform(-0.5, 0.5) * z
            angle = None if sector is None else SECTOR_ANGLES[sector] + rng.uniform(-15, 15)
            layout.append([x, z, angle])
        return layout

    def scene(self, layout: list[list]) -> dict:
        """The scene-format dict of ``layout``, rounded as it would be written."""
        objects = []
        for (obj_id, category, _), size, (x, z, angle) in zip(self.objects, self.sizes, layout, strict=True):
            facing = None
            if angle is not None:
                radians = math.radians(angle)
                facing = [round(math.sin(radians), 4), 0.0, round(-math.cos(radians), 4)]
            objects.append({
                "id": obj_id,
                "category": category,
                "centre": [round(x, 2), round(CAMERA_HEIGHT - size[1] / 2, 3), round(z, 2)],
                "size": list(size),
                "facing": facing,
            })
        scene = {"id": f"scene{self.number:02d}", "objects": objects}
        if self.params:
            scene["params"] = self.params
        return scene

    def realism_violations(self, scene: dict) -> list[str]:
        """Why ``scene`` is not a realistic picture of the published one (empty when it is)."""
        problems = []
        objects = scene["objects"]
        for obj in objects:
            x, _, z = obj["centre"]
            if not DEPTH_RANGE[0] <= z <= DEPTH_RANGE[1]:
                problems.append(f"{obj['id']} at depth {z}")
            if abs(x) >= FIELD_OF_VIEW * z:
                problems.append(f"{obj['id']} outside the field of view")
        for i, a in enumerate(objects):
            for b in objects[i + 1:]:
                dx = abs(a["centre"][0] - b["centre"][0])
                dz = abs(a["centre"][2] - b["centre"][2])
                if (dx < (a["size"][0] + b["size"][0]) / 2 + CLEARANCE
                        and dz < (a["size"][2] + b["size"][2]) / 2 + CLEARANCE):
                    problems.append(f"{a['id']} overlaps {b['id']}")
        volumes = sorted(((math.prod(o["size"]), o["category"]) for o in objects), reverse=True)
        if volumes[0][1] != self.biggest or volumes[0][0] == volumes[1][0]:
            problems.append(f"the biggest object is not the {self.biggest}")
        ranges = sorted((math.hypot(o["centre"][0], o["centre"][2]), o["category"]) for o in objects)
        if ranges[0][1] != self.closest or ranges[1][0] - ranges[0][0] < 0.02:
            problems.append(f"the closest object is not the {self.closest}")
        return problems

    def cost(self, layout: list[list]) -> int:
        """Wrong facts plus realism violations: 0 for an acceptable layout."""
        scene = self.scene(layout)
        return len(derived_facts(scene) ^ self.target) + len(self.realism_violations(scene))

    def directions(self, count: int, seed: int = 7) -> list[list[list[float]]]:
        """Unit perturbations: each coordinate alone, both ways, then ``count`` joint ones."""
        rng = random.Random(seed)
        coordinates = [(i, k) for i, (_, _, sector) in enumerate(self.objects)
                       for k in range(3) if k < 2 or sector is not None]
        result = []
        for i, k in coordinates:
            for sign in (1.0, -1.0):
                d = [[0.0, 0.0, 0.0] for _ in self.objects]
                d[i][k] = sign
                result.append(d)
        for _ in range(count):
            d = [[0.0, 0.0, 0.0] for _ in self.objects]
            for i, k in coordinates:
                d[i][k] = rng.choice((-1.0, 1.0)) * rng.uniform(0.5, 1.0)
            result.append(d)
        return result

    def margin(self, layout: list[list], directions: list, step: float = 0.01,
               limit: float = 0.30) -> float:
        """The largest tested perturbation (metres) that keeps ``layout`` acceptable."""
        if self.cost(layout) != 0:
            return -1.0
        size = step
        while size <= limit + 1e-9:
            for d in directions:
                moved = [[x + size * dx, z + size * dz,
                          None if a is None else a + size * DEGREES_PER_METRE * da]
                         for (x, z, a), (dx, dz, da) in zip(layout, d, strict=True)]
                if self.cost(moved) != 0:
                    return size - step
            size += step
        return limit


def layout_of(problem: Problem, scene: dict) -> list[list]:
    """The layout of an existing scene file (objects matched by id)."""
    by_id = {o["id"]: o for o in scene["objects"]}
    layout = []
    for obj_id, _, _ in problem.objects:
        obj = by_id[obj_id]
        angle = None
        if obj.get("facing") is not None:
            fx, _, fz = obj["facing"]
            angle = math.degrees(math.atan2(fx, -fz))
        layout.append([obj["centre"][0], obj["centre"][2], angle])
    return layout


def anneal(problem: Problem, rng: random.Random, iterations: int) -> list[list] | None:
    """A layout of cost 0 found by simulated annealing with restarts, or None."""
    for _restart in range(20):
        layout = problem.random_layout(rng)
        cost = problem.cost(layout)
        for step in range(iterations):
            if cost == 0:
                return layout
            temperature = 2.0 * (1 - step / iterations) + 0.05
            candidate = [list(o) for o in layout]
            for obj in rng.sample(candidate, rng.randint(1, len(candidate))):
                obj[0] += rng.gauss(0, 0.25)
                obj[1] += rng.gauss(0, 0.25)
                if obj[2] is not None:
                    obj[2] += rng.gauss(0, 8)
            new_cost = problem.cost(candidate)
            if new_cost <= cost or rng.random() < math.exp((cost - new_cost) / temperature):
                layout, cost = candidate, new_cost
    return None


def widen(problem: Problem, layout: list[list], rng: random.Random, iterations: int,
          joint: int = 24) -> tuple[list[list], float]:
    """Hill climbing on the margin of an acceptable layout."""
    directions = problem.directions(joint)
    best = problem.margin(layout, directions)
    for step in range(iterations):
        sigma = 0.12 * (1 - step / iterations) + 0.02
        candidate = [[x + rng.gauss(0, sigma), z + rng.gauss(0, sigma),
                      None if a is None else a + rng.gauss(0, sigma * 50)] for x, z, a in layout]
        if problem.cost(candidate) != 0:
            continue
        margin = problem.margin(candidate, directions)
        if margin >= best:  # drift along plateaus too
            layout, best = candidate, margin
    return layout, best


READABLE = {
    "armChair": "armchair", "officeChair": "office chair", "stool": "stool",
    "rubbishBin": "rubbish bin", "white-table": "white table", "wooden-chair": "wooden chair",
    "white-chair": "white chair",
}


def write_scene(problem: Problem, layout: list[list], path: Path) -> None:
    scene = problem.scene(layout)
    place = "Home" if problem.number <= 6 else "Office"
    things = [READABLE[category] for _, category, _ in problem.objects]
    name = f"{place} scene {problem.number}: " + ", ".join(things[:-1]) + " and " + things[-1]
    table = "Table 2" if problem.number <= 2 else "Table 6" if problem.number <= 4 else (
        "Table 7" if problem.number <= 6 else "Table 8" if problem.number <= 9 else "Table 9")
    ordered = {"id": scene["id"], "name": name,
               "source": f"QSn3D paper, {table}, scene {problem.number}"}
    if "params" in scene:
        ordered["params"] = scene["params"]
    ordered["objects"] = scene["objects"]
    lines = ",\n    ".join(json.dumps(o) for o in ordered.pop("objects"))
    head = json.dumps(ordered, indent=1)[:-2]
    path.write_text(f'{head},\n "objects": [\n    {lines}\n ]\n}}\n', encoding="utf-8")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenes", nargs="+", type=int, help="scene numbers, 1-12")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--iterations", type=int, default=3000, help="annealing steps per restart")
    parser.add_argument("--widen", type=int, default=400, help="hill-climbing steps on the margin")
    parser.add_argument("--refine", action="store_true", help="start from the existing scene file")
    parser.add_argument("--write", action="store_true", help="write scenes/published/sceneNN.json")
    parser.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                        help="a parameter the scene carries (e.g. distance_threshold=3.0)")
    args = parser.parse_args(argv)
    params = {name: float(value) for name, value in (s.split("=", 1) for s in args.set)}
    status = 0
    for number in args.scenes:
        problem = Problem(number)
        problem.params = params or None
        rng = random.Random(args.seed * 1000 + number)
        path = SCENES / f"scene{number:02d}.json"
        if args.refine and path.exists():
            existing = json.loads(path.read_text(encoding="utf-8"))
            problem.params = existing.get("params") or problem.params
            layout = layout_of(problem, existing)
        else:
            layout = anneal(problem, rng, args.iterations)
        if layout is None or problem.cost(layout) != 0:
            scene = problem.scene(layout) if layout else None
            print(f"scene {number}: no acceptable layout found", file=sys.stderr)
            if scene:
                print("  wrong facts:", sorted(derived_facts(scene) ^ problem.target), file=sys.stderr)
                print("  realism:", problem.realism_violations(scene), file=sys.stderr)
            status = 1
            continue
        layout, margin = widen(problem, layout, rng, args.widen)
        print(f"scene {number}: margin {margin:.2f} m")
        print("  " + json.dumps(problem.scene(layout)["objects"]))
        if args.write:
            SCENES.mkdir(parents=True, exist_ok=True)
            write_scene(problem, layout, path)
    return status


if __name__ == "__main__":
    raise SystemExit(main())
