"""``qsn3d evaluate-real``: what describe reports on real sensor captures, against annotations made by looking
at them (issue 17, part 5).

The annotations, ``tests/fixtures/real/<capture>.json`` (one per capture of ``../shared/reference/real/``), give
each piece of furniture seen in the colour image — its words (``what``), a coarse key (:data:`CATEGORY_KEYS`),
whether at least half of it is visible — and a ``point``: the median of the capture's points in a pixel box
around the piece, within a range gate, in the coordinates the capture's points are read in (the camera optical
frame, x right, y down, z forward; SUN RGB-D's upright frame for its PLY). The annotation does not depend on the
pipeline's floor: the evaluator takes the pipeline's own camera -> floor transform
(:func:`server.capture.camera_to_floor`) to put the annotated points in the floor frame the reported objects
are in, and compares on the floor plane (x, z).

The figures, per capture and in total:

* **found**: annotated pieces that count (at least half visible, not ``fixed``: built-in wardrobes are
  furniture but not asked for) with a reported object of any category within :data:`MATCH_DISTANCE` on the
  floor plane, one-to-one (a maximum matching, nearer pairs first);
* **false reports**: reported objects farther than :data:`MATCH_DISTANCE` from every annotated piece
  (counted or not): reported where no furniture stands — a bag, a box, a person, a wall piece, or nothing;
* **impossible**: reported objects of an impossible size (:func:`impossible_size`);
* **named sensibly** (of those found): the reported category's words give the piece's key
  (:func:`named_sensibly`: an office chair for a chair, a desk or a table for either; an armchair for a
  dining chair is not).
* **segmented** (reporting only, to tell segmentation from classification): annotated pieces that count with a
  cluster of the segmentation — reported or set aside — within :data:`MATCH_DISTANCE`, one-to-one: the
  pieces that came out as a cluster of their own, whatever describe then made of it.

Clusters describe set aside (``rejected``) are not reports; ``--verbose`` lists them.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
DEFAULT_FIXTURES = ROOT / "tests" / "fixtures" / "real"
DEFAULT_REFERENCE = ROOT.parent / "shared" / "reference" / "real"

CATEGORY_KEYS = ("chair", "armchair", "sofa", "table", "desk", "cabinet", "bed", "stool", "bin")
MATCH_DISTANCE = 0.5  # metres on the floor plane
# Impossible sizes (metres; size = [width (x), height (y), depth (z)] in the floor frame).
SEAT_MAX_HEIGHT = 1.5  # a chair, armchair or stool
SEAT_MAX_LENGTH = 1.3  # its longer horizontal extent
MAX_HEIGHT = 2.2  # anything
SLAB_MAX_THICKNESS = 0.05  # a thin slab: smallest horizontal extent below this ...
SLAB_MIN_HEIGHT = 0.5  # ... and taller than this


class AnnotationError(ValueError):
    """An annotation file that does not follow the schema."""


# --- annotations ---------------------------------------------------------------------------------------------


def _finite_vector(value: Any, length: int) -> bool:
    return (isinstance(value, list) and len(value) == length
            and all(isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v) for v in value))


def check_annotation(doc: Any, name: str = "annotation") -> dict[str, Any]:
    """``doc`` if it is a well-formed annotation, else :class:`AnnotationError` saying what is wrong."""
    def fail(message: str) -> AnnotationError:
        return AnnotationError(f"{name}: {message}")

    if not isinstance(doc, dict):
        raise fail("not a JSON object")
    for key in ("capture", "frame", "method", "judged", "confidence"):
        if not isinstance(doc.get(key), str) or not doc[key].strip():
            raise fail(f"'{key}' must be a non-empty string")
    if not isinstance(doc.get("furniture"), list) or not isinstance(doc.get("not_furniture", []), list):
        raise fail("'furniture' (and 'not_furniture') must be lists")
    ids: set[str] = set()
    for section in ("furniture", "not_furniture"):
        for index, item in enumerate(doc.get(section, [])):
            where = f"{section}[{index}]"
            if not isinstance(item, dict):
                raise fail(f"{where} is not an object")
            if not isinstance(item.get("id"), str) or item["id"] in ids:
                raise fail(f"{where}: 'id' must be a string, unique in the file")
            ids.add(item["id"])
            if not isinstance(item.get("what"), str) or not item["what"].strip():
                raise fail(f"{where}: 'what' (plain words) is missing")
            if not _finite_vector(item.get("point"), 3):
                raise fail(f"{where}: 'point' must be 3 finite numbers")
            if not _finite_vector(item.get("box"), 4) or not (item["box"][0] < item["box"][2]
                                                               and item["box"][1] < item["box"][3]):
                raise fail(f"{where}: 'box' must be [u0, v0, u1, v1] with u0 < u1, v0 < v1")
            for part_index, part in enumerate(item.get("parts", [])):
                if not isinstance(part, dict) or not _finite_vector(part.get("point"), 3):
                    raise fail(f"{where}: parts[{part_index}] needs a 'point' of 3 finite numbers")
            if section == "furniture":
                if not isinstance(item.get("name"), str) or not item["name"].strip():
                    raise fail(f"{where}: 'name' (its category in plain words) is missing")
                if item.get("category") not in CATEGORY_KEYS:
                    raise fail(f"{where}: 'category' must be one of {', '.join(CATEGORY_KEYS)}")
                if not isinstance(item.get("half_visible"), bool):
                    raise fail(f"{where}: 'half_visible' must be true or false")
                if not isinstance(item.get("fixed", False), bool):
                    raise fail(f"{where}: 'fixed' must be true or false")
    return doc


def counted(piece: dict[str, Any]) -> bool:
    """Whether an annotated piece is furniture to be found: at least half visible and not built in."""
    return bool(piece["half_visible"]) and not piece.get("fixed", False)


def load_annotations(directory: str | Path) -> list[dict[str, Any]]:
    """The annotation files of ``directory`` (``*.json``), checked, in name order."""
    directory = Path(directory)
    if not directory.is_dir():
        raise FileNotFoundError(f"{directory}: no annotation directory")
    docs = []
    for path in sorted(directory.glob("*.json")):
        try:
            doc = json.loads(path.read_text(encoding="utf-8"))
        except json.JSONDecodeError as error:
            raise AnnotationError(f"{path}: invalid JSON ({error.msg} at line {error.lineno})") from None
        docs.append(check_annotation(doc, str(path)))
    if not docs:
        raise FileNotFoundError(f"{directory}: no annotation file (*.json)")
    return docs


# --- scoring (no perception: testable on hand-made inputs) ---------------------------------------------------


def _floor_distance(a: Sequence[float], b: Sequence[float]) -> float:
    return math.hypot(a[0] - b[0], a[2] - b[2])


def _segment_distance(a: Sequence[float], b: Sequence[float], centre: Sequence[float]) -> float:
    """Floor-plane distance from ``centre`` to the segment from ``a`` to ``b``."""
    ax, az, bx, bz = a[0], a[2], b[0], b[2]
    dx, dz = bx - ax, bz - az
    length = dx * dx + dz * dz
    t = 0.0 if length == 0.0 else min(1.0, max(0.0, ((centre[0] - ax) * dx + (centre[2] - az) * dz) / length))
    return math.hypot(centre[0] - (ax + t * dx), centre[2] - (az + t * dz))


def _piece_distance(piece: dict[str, Any], centre: Sequence[float]) -> float:
    """Floor-plane distance from a reported centre to an annotated piece: to its point or, for a big piece
    annotated in parts (a corner sofa's wings, a bed's head and foot, a long table's ends), to the nearest
    of the segments that join its point to its parts: a report between a bed's foot and its head stands on
    the bed. (Segments from the point, not the parts' hull: the hull of a corner sofa's wings would take in
    the floor inside the corner.)"""
    point = piece["floor"]
    parts = piece.get("floor_parts", [])
    if not parts:
        return _floor_distance(point, centre)
    return min(_segment_distance(point, part, centre) for part in parts)


def is_seat(category: str, parents: dict[str, str | None] | None = None) -> bool:
    """Whether a reported category is a chair, an armchair or a stool: its name says so, or the knowledge
    base's hierarchy (``parents``: category -> parent) puts it under a chair or a stool."""
    seen: set[str] = set()
    current: str | None = category
    while current is not None and current not in seen:
        if any(word in current.lower() for word in ("chair", "stool")):
            return True
        seen.add(current)
        current = (parents or {}).get(current)
    return False


# Words of a category's name (lower case) -> the annotations' coarse key, the first that matches.
_KEY_WORDS = (("armchair", "armchair"), ("sofa", "sofa"), ("couch", "sofa"), ("stool", "stool"), ("bin", "bin"),
              ("desk", "desk"), ("nightstand", "cabinet"), ("bedside", "cabinet"), ("cabinet", "cabinet"),
              ("drawer", "cabinet"), ("chest", "cabinet"), ("sideboard", "cabinet"), ("dresser", "cabinet"),
              ("wardrobe", "cabinet"), ("pedestal", "cabinet"), ("bed", "bed"), ("table", "table"),
              ("chair", "chair"))
# Keys that name the same piece sensibly enough (a desk is a table to work at).
_SAME_KEYS = ({"table", "desk"},)


def category_key(category: str, parents: dict[str, str | None] | None = None) -> str | None:
    """The coarse key of a reported category (:data:`CATEGORY_KEYS`), from the words of its name or, failing
    that, of its ancestors in the knowledge base's hierarchy; None for a category none of them names."""
    seen: set[str] = set()
    current: str | None = category
    while current is not None and current not in seen:
        lowered = current.lower().replace("-", "").replace("_", "").replace(" ", "")
        for word, key in _KEY_WORDS:
            if word in lowered:
                return key
        seen.add(current)
        current = (parents or {}).get(current)
    return None


def named_sensibly(annotated_key: str, category: str, parents: dict[str, str | None] | None = None) -> bool:
    """Whether a reported category names an annotated piece in words a person would use for it."""
    key = category_key(category, parents)
    return key == annotated_key or any({key, annotated_key} <= same for same in _SAME_KEYS)


def impossible_size(obj: dict[str, Any], parents: dict[str, str | None] | None = None) -> str | None:
    """Why a reported object's size is impossible for furniture, or None."""
    width, height, depth = (float(v) for v in obj["size"])
    if height > MAX_HEIGHT:
        return f"{height:.2f} m tall (over {MAX_HEIGHT} m)"
    if min(width, depth) < SLAB_MAX_THICKNESS and height > SLAB_MIN_HEIGHT:
        return f"a thin slab ({min(width, depth):.2f} m thin, {height:.2f} m tall)"
    if is_seat(str(obj["category"]), parents):
        if height > SEAT_MAX_HEIGHT:
            return f"a {obj['category']} {height:.2f} m tall (over {SEAT_MAX_HEIGHT} m)"
        if max(width, depth) > SEAT_MAX_LENGTH:
            return f"a {obj['category']} {max(width, depth):.2f} m long (over {SEAT_MAX_LENGTH} m)"
    return None


def match(pieces: Sequence[dict[str, Any]], reported: Sequence[Sequence[float]],
          distance: float = MATCH_DISTANCE) -> dict[int, int]:
    """A one-to-one matching ``{piece index: reported index}`` of annotated pieces (``floor``, optionally
    ``floor_parts``: floor-frame points) and reported centres within ``distance`` on the floor plane, as many
    pairs as possible (augmenting paths, trying nearer candidates first)."""
    candidates = [sorted((j for j in range(len(reported)) if _piece_distance(p, reported[j]) <= distance),
                         key=lambda j, p=p: _piece_distance(p, reported[j])) for p in pieces]
    owner: dict[int, int] = {}  # reported index -> piece index

    def augment(i: int, visited: set[int]) -> bool:
        for j in candidates[i]:
            if j in visited:
                continue
            visited.add(j)
            if j not in owner or augment(owner[j], visited):
                owner[j] = i
                return True
        return False

    # Pieces with fewer candidates first, then the nearest pair: a greedy start the augmenting paths repair.
    for i in sorted(range(len(pieces)), key=lambda i: (len(candidates[i]), i)):
        augment(i, set())
    return {i: j for j, i in owner.items()}


def score(furniture: Sequence[dict[str, Any]], not_furniture: Sequence[dict[str, Any]],
          reported: Sequence[dict[str, Any]], parents: dict[str, str | None] | None = None,
          distance: float = MATCH_DISTANCE) -> dict[str, Any]:
    """The figures of one capture. ``furniture`` and ``not_furniture`` carry ``floor`` (their annotated point
    in the floor frame; a piece in parts also ``floor_parts``) besides their annotation; ``reported`` are
    describe's objects (``id``, ``category``, ``centre``, ``size``)."""
    wanted = [piece for piece in furniture if counted(piece)]
    pairs = match(wanted, [obj["centre"] for obj in reported], distance)
    pieces_out = []
    for i, piece in enumerate(wanted):
        j = pairs.get(i)
        pieces_out.append({
            "id": piece["id"], "what": piece["what"], "name": piece.get("name"), "category": piece["category"],
            "floor": piece["floor"],
            "found": j is not None,
            "named": j is not None and named_sensibly(piece["category"], reported[j]["category"], parents),
            "reported": None if j is None else reported[j]["id"],
            "reported_category": None if j is None else reported[j]["category"],
            "distance": None if j is None else round(_piece_distance(piece, reported[j]["centre"]), 3)})
    matched = {j: wanted[i]["id"] for i, j in pairs.items()}
    objects_out = []
    for j, obj in enumerate(reported):
        near = min(((_piece_distance(p, obj["centre"]), p) for p in furniture), default=None,
                   key=lambda pair: pair[0])
        near_thing = min(((_floor_distance(t["floor"], obj["centre"]), t) for t in not_furniture), default=None,
                         key=lambda pair: pair[0])
        false = near is None or near[0] > distance
        objects_out.append({
            "id": obj["id"], "category": obj["category"], "centre": obj["centre"], "size": obj["size"],
            "matched": matched.get(j), "false_report": false,
            "nearest_furniture": None if near is None else {"id": near[1]["id"], "what": near[1]["what"],
                                                            "distance": round(near[0], 3)},
            "near_not_furniture": (near_thing[1]["what"] if false and near_thing is not None
                                   and near_thing[0] <= distance else None),
            "impossible": impossible_size(obj, parents)})
    return {"furniture": len(wanted), "found": len(pairs), "named": sum(p["named"] for p in pieces_out),
            "false_reports": sum(o["false_report"] for o in objects_out),
            "impossible": sum(o["impossible"] is not None for o in objects_out),
            "pieces": pieces_out, "objects": objects_out}


# --- the real captures ---------------------------------------------------------------------------------------


def _to_floor(transform: Any, point: Sequence[float]) -> list[float]:
    import numpy as np

    floor = np.asarray(transform, dtype=float)[:3, :3] @ np.asarray(point, dtype=float) \
        + np.asarray(transform, dtype=float)[:3, 3]
    return [round(float(v), 4) for v in floor]


def category_parents() -> dict[str, str | None]:
    """category -> parent, as the knowledge base states them."""
    from qsn3d.kb import api

    return {name: row["parent"] for name, row in api.category_table().items()}


def evaluate_capture(annotation: dict[str, Any], reference: str | Path, model: Any = None,
                     parents: dict[str, str | None] | None = None) -> dict[str, Any]:
    """describe on one annotated capture, scored against its annotation."""
    from qsn3d.server.capture import camera_to_floor, describe

    path = Path(reference) / annotation["capture"]
    if not path.exists():
        raise FileNotFoundError(f"{path}: no such capture (annotated in the fixtures)")
    described = describe(path, model, details=True)
    transform = camera_to_floor(path)
    furniture = [{**piece, "floor": _to_floor(transform, piece["point"]),
                  "floor_parts": [_to_floor(transform, part["point"]) for part in piece.get("parts", [])]}
                 for piece in annotation["furniture"]]
    things = [{**thing, "floor": _to_floor(transform, thing["point"])} for thing in annotation.get("not_furniture", [])]
    result = score(furniture, things, described["objects"], parents if parents is not None else category_parents())
    wanted = [piece for piece in furniture if counted(piece)]
    centres = [obj["centre"] for obj in described["objects"]] + [r["centre"] for r in described.get("rejected", [])]
    result["segmented"] = len(match(wanted, centres))
    return {"capture": annotation["capture"], **result, "camera_height": described["camera_height"],
            "rejected": [{"centre": r.get("centre"), "size": r.get("size"),
                          "reason": r.get("reason", r.get("category"))} for r in described.get("rejected", [])]}


def evaluate(fixtures: str | Path = DEFAULT_FIXTURES, reference: str | Path = DEFAULT_REFERENCE,
             model: Any = None, captures: Iterable[str] | None = None) -> dict[str, Any]:
    """Every annotated capture (or those named in ``captures``), and the totals."""
    if not Path(reference).is_dir():
        raise FileNotFoundError(f"{reference}: no reference directory of real captures")
    annotations = load_annotations(fixtures)
    if captures is not None:
        names = set(captures)
        unknown = sorted(names - {a["capture"] for a in annotations})
        if unknown:
            raise ValueError(f"{unknown[0]}: not an annotated capture (see {fixtures})")
        annotations = [a for a in annotations if a["capture"] in names]
    parents = category_parents()
    results = [evaluate_capture(a, reference, model, parents) for a in annotations]
    furniture = sum(r["furniture"] for r in results)
    found = sum(r["found"] for r in results)
    return {"captures": results,
            "total": {"captures": len(results), "furniture": furniture, "found": found,
                      "found_share": round(found / furniture, 4) if furniture else None,
                      "named": sum(r["named"] for r in results),
                      "segmented": sum(r["segmented"] for r in results),
                      "false_reports": sum(r["false_reports"] for r in results),
                      "impossible": sum(r["impossible"] for r in results)}}


# --- the command ---------------------------------------------------------------------------------------------


def _share(found: int, n: int) -> str:
    return f"{100.0 * found / n:.0f} %" if n else "-"


def text_report(report: dict[str, Any], verbose: bool = False) -> str:
    lines = []
    for r in report["captures"]:
        lines.append(f"{r['capture']}: found {r['found']} of {r['furniture']} ({_share(r['found'], r['furniture'])}), "
                     f"named sensibly {r['named']}, false reports {r['false_reports']}, impossible {r['impossible']}, "
                     f"segmented {r['segmented']}")
        if verbose:
            for p in r["pieces"]:
                state = (f"found as {p['reported_category']} {p['reported']} at {p['distance']:.2f} m"
                         f"{'' if p['named'] else ' (wrong words)'}" if p["found"] else "not found")
                lines.append(f"  piece {p['id']} {p['what']} ({p['category']}) at x {p['floor'][0]:.2f} "
                             f"z {p['floor'][2]:.2f}: {state}")
            for o in r["objects"]:
                x, _, z = o["centre"]
                w, h, d = o["size"]
                tags = []
                if o["matched"]:
                    tags.append(f"matches {o['matched']}")
                elif not o["false_report"]:
                    tags.append(f"near {o['nearest_furniture']['what']}")
                else:
                    tags.append("FALSE" + (f" (near {o['near_not_furniture']})" if o["near_not_furniture"] else ""))
                if o["impossible"]:
                    tags.append(f"IMPOSSIBLE: {o['impossible']}")
                lines.append(f"  reported {o['id']} {o['category']} at x {x:.2f} z {z:.2f}, "
                             f"{w:.2f} x {h:.2f} x {d:.2f} m: {'; '.join(tags)}")
            for rej in r["rejected"]:
                lines.append(f"  rejected {rej['reason']} at {rej['centre']}, size {rej['size']}")
    t = report["total"]
    lines.append(f"total ({t['captures']} captures): found {t['found']} of {t['furniture']} "
                 f"({_share(t['found'], t['furniture'])}), named sensibly {t['named']}, "
                 f"false reports {t['false_reports']}, "
                 f"impossible {t['impossible']}, segmented {t['segmented']} of {t['furniture']}")
    return "\n".join(lines)


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "evaluate-real", help="describe the annotated real captures and count furniture found, false reports "
        "and impossible sizes")
    parser.add_argument("--fixtures", metavar="DIR", default=str(DEFAULT_FIXTURES),
                        help="the annotation files (default: tests/fixtures/real)")
    parser.add_argument("--reference", metavar="DIR", default=str(DEFAULT_REFERENCE),
                        help="the real captures (default: ../shared/reference/real)")
    parser.add_argument("--model", metavar="MODEL", help="a model file from `qsn3d train` (default: the bundled "
                        "model in models/)")
    parser.add_argument("--capture", action="append", metavar="NAME", help="only this capture (repeatable)")
    parser.add_argument("--json", action="store_true", help="print the figures as JSON")
    parser.add_argument("--verbose", "-v", action="store_true", help="one line per annotated piece and reported object")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    # A ValueError (or OSError) is the command line's one line on stderr and exit status 2 (server/cli.py).
    if not Path(args.reference).is_dir():
        raise ValueError(f"{args.reference}: no reference directory of real captures")
    if not Path(args.fixtures).is_dir():
        raise ValueError(f"{args.fixtures}: no annotation directory")
    if args.model is not None and not Path(args.model).is_file():
        raise ValueError(f"{args.model}: no such model file")
    report = evaluate(args.fixtures, args.reference, args.model, args.capture)
    if args.json:
        json.dump(report, sys.stdout, indent=1)
        sys.stdout.write("\n")
    else:
        print(text_report(report, args.verbose))
    return 0
