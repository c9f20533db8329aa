"""Issue 16's target, measured: teach the NYU dining room from frames 1 and 3, describe frame 5.

What a user (and the withheld check) does, on the command line:

1. ``qsn3d segment f1 f3 -o DIR`` cuts the two training frames into clusters (``DIR/unlabelled/``);
2. each cluster is labelled from OUR annotations (``tests/fixtures/real/nyu_diningroom_f{1,3}_depth.pgm.json``),
   as a user who looks at its picture would (counted or not: a user labels a chair seen only in part too). By
   default (``--labelling box``) a cluster is the piece that holds at least half of its points, a piece's
   points being, as the annotation defines them (``scripts/annotate_real.py``), those in its pixel box whose
   range lies in its range gate; of two such pieces (a chair in front of the table) the one of the smaller
   box; a cluster no piece holds is ``clutter``. A piece cut into two clusters teaches both. (Chosen on f1/f3
   alone, by looking at their clusters' pictures: the pairing by centres below gave f3's sideboard, whose
   centre lies 0.51 m from its annotated point, to ``clutter`` and a strip of the wall beside it to
   ``sideboard``.) The other two rules pair by the floor-plane distance of the cluster's centre to the
   piece's point (or a part's point), within :data:`real_evaluation.MATCH_DISTANCE` (0.5 m): one to one
   (``--labelling one-to-one``: ``real_evaluation.match``, as evaluate-real pairs reports and pieces; a piece
   cut into two clusters teaches one of them, the other is clutter) or each cluster its nearest piece
   (``--labelling nearest``: a small piece seen in part, the table's corner, takes the cluster of the chair
   in front of it). The category is the piece's name as a user would type it: ``--names name`` (default:
   "dining chair" -> ``dining-chair``, "chest of drawers" -> ``chest-of-drawers``) or ``--names category``
   (the annotation's coarse key: ``chair``, ``cabinet``, ...). Over HTTP the stored clusters' points are
   those of ``qsn3d segment``'s cluster at the same centre;
3. ``qsn3d train DIR -o MODEL --with-bundled`` (its defaults: what the user gets);
4. ``qsn3d describe f5 --model MODEL``, scored against ``nyu_diningroom_f5_depth.pgm.json``: the pieces at least
   half visible (``real_evaluation.counted``) found within 0.5 m by a reported object (one to one,
   ``real_evaluation.match``) **of the category taught for that piece** (the same naming rule), facing within one
   sector (45 degrees) where the annotation gives a ``facing``, and the false reports (reported where no
   annotated furniture stands).

Usage::

    .venv/bin/python scripts/evaluate_teaching.py [--names name|category] [--labelling box|one-to-one|nearest]
        [--http] [--keep DIR] [--json] [--train-option=--augment=0 ...] [--frame-against-frame]

``--frame-against-frame`` teaches one of f1 and f3 and describes the other, both ways: what the teaching
rules (perception/training.py) were chosen on, f5 being held out. ``scripts/diagnose_teaching.py MODEL
CAPTURE`` (with ``--keep DIR``: ``DIR/taught.npz``) prints, per cluster, the taught model's candidates, which
of them the size fits, the fallback stage's and the choice.

The target: found with the taught category >= 80 % of f5's counted furniture (4 of 5), no false report.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import re
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
FIXTURES = ROOT / "tests" / "fixtures" / "real"
REFERENCE = ROOT.parent / "shared" / "reference" / "real"
TRAINING = ("nyu_diningroom_f1_depth.pgm", "nyu_diningroom_f3_depth.pgm")
TEST = "nyu_diningroom_f5_depth.pgm"
TWIN_DISTANCE = 0.02  # metres: a stored scene's cluster and qsn3d segment's of the same capture
BOX_SHARE = 0.5  # box labelling: a cluster is a piece's when at least this share of its points are the piece's
SECTOR = 45.0  # degrees: "within one sector"


def category_name(piece: dict[str, Any], names: str) -> str:
    """The category a user would name an annotated piece: its ``name`` ("chest of drawers" ->
    ``chest-of-drawers``) or its coarse ``category`` key."""
    text = piece["name"] if names == "name" else piece["category"]
    return re.sub(r"[^A-Za-z0-9]+", "-", text.strip().lower()).strip("-")


def annotation(capture: str) -> dict[str, Any]:
    from qsn3d.server.real_evaluation import check_annotation

    path = FIXTURES / f"{capture}.json"
    return check_annotation(json.loads(path.read_text(encoding="utf-8")), str(path))


def floor_pieces(doc: dict[str, Any], transform: Any) -> list[dict[str, Any]]:
    """The annotation's furniture with ``floor`` and ``floor_parts`` (floor-frame points)."""
    from qsn3d.server.real_evaluation import _to_floor

    return [{**piece, "floor": _to_floor(transform, piece["point"]),
             "floor_parts": [_to_floor(transform, part["point"]) for part in piece.get("parts", [])]}
            for piece in doc["furniture"]]


def box_owner(points: Any, pieces: list[dict[str, Any]], projection: dict[str, Any]) -> int | None:
    """The annotated piece (its index in ``pieces``) a cluster's camera-frame ``points`` belong to, as the
    annotation defines a piece: its points are those in its pixel ``box`` whose range from the camera lies
    in its ``range_gate`` (scripts/annotate_real.py). Of the pieces holding at least :data:`BOX_SHARE` of
    the cluster's points, the one of the smallest box (a chair in front of the table: both boxes hold it,
    the chair's is the tighter); None (clutter) when no piece holds that share."""
    import numpy as np

    points = np.asarray(points, dtype=np.float64)
    points = points[np.isfinite(points).all(axis=1) & (points[:, 2] > 1e-3)]
    if not len(points):
        return None
    u = projection["fx"] * points[:, 0] / points[:, 2] + projection["cx"]
    v = projection["fy"] * points[:, 1] / points[:, 2] + projection["cy"]
    distance = np.linalg.norm(points, axis=1)
    held = []
    for index, piece in enumerate(pieces):
        (u0, v0, u1, v1), (near, far) = piece["box"], piece["range_gate"]
        share = float(np.mean((u >= u0) & (u <= u1) & (v >= v0) & (v <= v1) & (distance >= near)
                              & (distance <= far)))
        if share >= BOX_SHARE:
            held.append(((u1 - u0) * (v1 - v0), -share, index))
    return min(held)[2] if held else None


def labels_for(capture: str, clusters: list[dict[str, Any]], transform: Any, names: str,
               labelling: str, points: list[Any] | None = None) -> list[dict[str, Any] | None]:
    """The annotated piece (or None: clutter) of each of a training capture's clusters (``centre`` in the floor
    frame ``transform`` puts the capture's points in; ``points``, camera frame, for ``box``), as the module
    docstring says."""
    from qsn3d.server.real_evaluation import MATCH_DISTANCE, _piece_distance, match

    doc = annotation(capture)
    pieces = floor_pieces(doc, transform)
    if labelling == "box":
        if points is None or doc["projection"].get("kind") != "pinhole":
            raise ValueError("box labelling needs the clusters' points and a pinhole projection")
        owners = [box_owner(p, pieces, doc["projection"]) for p in points]
        return [None if i is None else pieces[i] for i in owners]
    if labelling == "one-to-one":
        owner = {j: i for i, j in match(pieces, [c["centre"] for c in clusters], MATCH_DISTANCE).items()}
    else:
        owner = {}
        for j, cluster in enumerate(clusters):
            near = min(range(len(pieces)), key=lambda i, c=cluster["centre"]: _piece_distance(pieces[i], c))
            if _piece_distance(pieces[near], cluster["centre"]) <= MATCH_DISTANCE:
                owner[j] = near
    return [pieces[owner[j]] if j in owner else None for j in range(len(clusters))]


def label_clusters(directory: Path, names: str, labelling: str,
                   training: tuple[str, ...] = TRAINING) -> list[dict[str, Any]]:
    """Move every cluster of ``directory/unlabelled/`` into ``directory/<category>/`` (see the module
    docstring); what was decided, one dict per cluster."""
    from qsn3d.perception.cloud_io import read_cloud

    entries = json.loads((directory / "clusters.json").read_text(encoding="utf-8"))
    decided = []
    for capture in training:
        mine = [e for e in entries if Path(e["capture"]).name == capture]
        if not mine:
            continue
        points = [read_cloud(directory / e["file"]).points for e in mine] if labelling == "box" else None
        for entry, piece in zip(mine, labels_for(capture, mine, mine[0]["camera_to_floor"], names, labelling,
                                                 points), strict=True):
            label = category_name(piece, names) if piece is not None else "clutter"
            source = directory / entry["file"]
            (directory / label).mkdir(exist_ok=True)
            source.rename(directory / label / source.name)
            decided.append({"file": Path(entry["file"]).name, "label": label, "piece": None if piece is None
                            else piece["id"], "what": None if piece is None else piece["what"],
                            "centre": entry["centre"], "size": entry["size"], "guess": entry["guess"]})
    return decided


def facing_angle(vector: Any) -> float | None:
    """The angle (degrees, 0 towards the observer) of a floor-frame facing vector."""
    if vector is None:
        return None
    return math.degrees(math.atan2(float(vector[0]), -float(vector[2])))


def score_test(described: dict[str, Any], expected_category: Callable[[dict[str, Any]], str],
               taught: set[str], capture: str = TEST) -> dict[str, Any]:
    """f5's figures (or another annotated ``capture``'s): found with the taught category
    (``expected_category(piece)``, the category the user taught for an annotated piece), facing within one
    sector where the annotation gives a ``facing`` (a vector in the annotation's frame), false reports."""
    from qsn3d.server.capture import camera_to_floor
    from qsn3d.server.real_evaluation import _floor_distance, counted, score

    doc = annotation(capture)
    transform = camera_to_floor(REFERENCE / capture)
    pieces = floor_pieces(doc, transform)
    things = [{**t, "floor": [float(v) for v in (transform[:3, :3] @ t["point"] + transform[:3, 3])]}
              for t in doc.get("not_furniture", [])]
    result = score(pieces, things, described["objects"])
    objects = {obj["id"]: obj for obj in described["objects"]}
    wanted = [piece for piece in pieces if counted(piece)]
    rows = []
    for piece, row in zip(wanted, result["pieces"], strict=True):
        expected = expected_category(piece)
        reported = objects.get(row["reported"]) if row["found"] else None
        right = reported is not None and reported["category"] == expected
        facing_ok = None
        if right and piece.get("facing") is not None:
            import numpy as np

            truth = np.asarray(transform)[:3, :3] @ np.asarray(piece["facing"], dtype=float)
            said = facing_angle(reported.get("facing"))
            difference = None if said is None else abs((said - facing_angle(truth) + 180.0) % 360.0 - 180.0)
            facing_ok = difference is not None and difference <= SECTOR
        near_rejected = min(((_floor_distance(piece["floor"], r["centre"]), r) for r in described.get("rejected", [])),
                            default=None, key=lambda pair: pair[0])
        rows.append({"id": piece["id"], "what": piece["what"], "expected": expected, "taught": expected in taught,
                     "found": row["found"], "reported_category": row["reported_category"], "right": right,
                     "distance": row["distance"], "facing": None if reported is None else
                     facing_angle(reported.get("facing")), "facing_ok": facing_ok,
                     "rejected_near": None if near_rejected is None or near_rejected[0] > 0.5 else
                     {"distance": round(near_rejected[0], 2), "reason": near_rejected[1].get("reason"),
                      "size": near_rejected[1].get("size")}})
    right = [r for r in rows if r["right"] and r["facing_ok"] is not False]
    return {"furniture": len(rows), "found_any": result["found"], "found_taught": len(right),
            "share": round(len(right) / len(rows), 4) if rows else None,
            "false_reports": result["false_reports"], "pieces": rows,
            "objects": [{k: o[k] for k in ("id", "category", "centre", "size", "matched", "false_report")}
                        for o in result["objects"]]}


def evaluate(directory: Path, names: str, labelling: str, train_options: list[str],
             verbose: bool = True, training: tuple[str, ...] = TRAINING, test: str = TEST) -> dict[str, Any]:
    """Segment, label, train, describe, score (see the module docstring); ``training`` and ``test`` other
    annotated frames (``--frame-against-frame``: f1 against f3 and back)."""
    from qsn3d.server.capture import describe
    from qsn3d.server.cli import main

    def say(text: str) -> None:
        if verbose:
            print(text, file=sys.stderr, flush=True)

    times = {}
    start = time.perf_counter()
    with contextlib.redirect_stdout(sys.stderr):   # the commands' own output: stdout is the figures
        status = main(["segment", *(str(REFERENCE / c) for c in training), "-o", str(directory)])
    if status != 0:
        raise RuntimeError("qsn3d segment failed")
    times["segment"] = time.perf_counter() - start
    labels = label_clusters(directory, names, labelling, training)
    say("labels: " + ", ".join(f"{d['file']} {d['label']}" for d in labels))
    model = directory / "taught.npz"
    start = time.perf_counter()
    with contextlib.redirect_stdout(sys.stderr):
        status = main(["train", str(directory), "-o", str(model), "--with-bundled", *train_options])
    if status != 0:
        raise RuntimeError("qsn3d train failed")
    times["train"] = time.perf_counter() - start
    taught = {d["label"] for d in labels} - {"clutter"}
    start = time.perf_counter()
    described = describe(REFERENCE / test, str(model), details=True)
    times["describe"] = time.perf_counter() - start
    result = score_test(described, lambda piece: category_name(piece, names), taught, test)
    return {"names": names, "labelling": labelling, "train_options": train_options, "labels": labels,
            "training": list(training), "test": test,
            **result, "rejected": described.get("rejected", []), "narrative": described["narratives"]["A"],
            "seconds": {k: round(v, 1) for k, v in times.items()}}


def twin_points(capture: str, clusters: list[dict[str, Any]]) -> list[Any]:
    """The camera-frame points of a stored scene's clusters (``GET /scenes/{id}/clusters`` gives their centres,
    not their points): those of the cluster that ``qsn3d segment`` cuts out of the same capture at the same
    place (the same pipeline: the same centre, within :data:`TWIN_DISTANCE`)."""
    import numpy as np
    from qsn3d.perception.segment import cut_capture

    cut = cut_capture(REFERENCE / capture)
    centres = np.asarray([c.centre for c in cut.clusters], dtype=np.float64).reshape(-1, 3)
    points = []
    for cluster in clusters:
        gaps = np.linalg.norm(centres - np.asarray(cluster["centre"], dtype=np.float64), axis=1)
        if not len(gaps) or gaps.min() > TWIN_DISTANCE:
            raise RuntimeError(f"{capture}: cluster {cluster['n']} at {cluster['centre']}: no cluster of qsn3d "
                               f"segment there")
        points.append(cut.clusters[int(gaps.argmin())].points)
    return points


def evaluate_http(directory: Path, names: str, labelling: str, verbose: bool = True,
                  url: str | None = None) -> dict[str, Any]:
    """The same over HTTP: post f1 and f3 (depth image, intrinsics, colour frame), label their clusters
    (``POST /scenes/{id}/clusters/{n}/label``, pieces paired with ``GET /scenes/{id}/clusters``' centres as
    above), ``POST /models {"with_bundled": true}``, follow it to ready, ``PUT /models/active``, post f5, score
    its objects. To the service at ``url`` (its store must hold no labelled cluster: training takes them
    all), else in this process (FastAPI's TestClient over a store in ``directory``)."""
    import httpx
    from qsn3d.server.capture import camera_to_floor

    def in_process() -> Any:
        from fastapi.testclient import TestClient
        from qsn3d.server.app import create_app

        return TestClient(create_app(directory))

    intrinsics = REFERENCE / "nyu_diningroom_intrinsics.json"

    def post(client: Any, capture: str) -> dict[str, Any]:
        colour = REFERENCE / capture.replace("_depth.pgm", "_color.png")
        files = {"depth": (capture, (REFERENCE / capture).read_bytes()),
                 "intrinsics": (intrinsics.name, intrinsics.read_bytes()),
                 "colour": (colour.name, colour.read_bytes())}
        response = client.post("/scenes", files=files)
        if response.status_code != 201:
            raise RuntimeError(f"POST /scenes {capture}: {response.status_code} {response.text}")
        return response.json()

    times: dict[str, float] = {}
    decided = []
    start = time.perf_counter()
    with (httpx.Client(base_url=url, timeout=900) if url else in_process()) as client:
        for capture in TRAINING:
            scene = post(client, capture)["id"]
            clusters = client.get(f"/scenes/{scene}/clusters").json()["clusters"]
            transform = camera_to_floor(REFERENCE / capture)
            points = twin_points(capture, clusters) if labelling == "box" else None
            for cluster, piece in zip(clusters, labels_for(capture, clusters, transform, names, labelling, points),
                                      strict=True):
                label = category_name(piece, names) if piece is not None else "clutter"
                response = client.post(f"/scenes/{scene}/clusters/{cluster['n']}/label", json={"category": label})
                if response.status_code != 200:
                    raise RuntimeError(f"label {label}: {response.status_code} {response.text}")
                decided.append({"file": f"{capture}#{cluster['n']}", "label": label,
                                "piece": None if piece is None else piece["id"], "centre": cluster["centre"],
                                "size": cluster["size"], "guess": cluster["guess"]})
        times["post and label"] = time.perf_counter() - start
        if verbose:
            print("labels: " + ", ".join(f"{d['file']} {d['label']}" for d in decided), file=sys.stderr)
        start = time.perf_counter()
        response = client.post("/models", json={"name": "taught", "with_bundled": True})
        if response.status_code != 202:
            raise RuntimeError(f"POST /models: {response.status_code} {response.text}")
        deadline = time.monotonic() + 3600
        while (status := client.get("/models/taught").json())["status"] == "training":
            if time.monotonic() > deadline:
                raise RuntimeError("training took over an hour")
            time.sleep(2.0)
        if status["status"] != "ready":
            raise RuntimeError(f"training failed: {status}")
        times["train"] = time.perf_counter() - start
        if client.put("/models/active", json={"name": "taught"}).status_code != 200:
            raise RuntimeError("PUT /models/active failed")
        start = time.perf_counter()
        created = post(client, TEST)
        times["describe"] = time.perf_counter() - start
    taught = {d["label"] for d in decided} - {"clutter"}
    result = score_test(created, lambda piece: category_name(piece, names), taught)
    return {"names": names, "labelling": f"{labelling}, over HTTP", "train_options": [], "labels": decided,
            **result, "rejected": created.get("rejected", []), "narrative": created["narratives"]["A"],
            "seconds": {k: round(v, 1) for k, v in times.items()}}


def text_report(report: dict[str, Any]) -> str:
    lines = [f"labels ({report['names']}, {report['labelling']}): " + ", ".join(
        f"{d['file'].removeprefix('nyu_diningroom_').removesuffix('.pcd').replace('_depth.pgm#', '_depth-')} "
        f"{d['label']}" for d in report["labels"])]
    for p in report["pieces"]:
        state = (f"found as {p['reported_category']} at {p['distance']:.2f} m" if p["found"] else "not found")
        facing = "" if p["facing"] is None else f", facing {p['facing']:.0f} deg"
        extra = "" if p["found"] or p["rejected_near"] is None else f" (set aside near it: {p['rejected_near']})"
        lines.append(f"  {p['id']} {p['what']} [{p['expected']}{'' if p['taught'] else ', never taught'}]: "
                     f"{state}{facing}{' RIGHT' if p['right'] else ''}{extra}")
    for o in report["objects"]:
        if o["false_report"]:
            lines.append(f"  FALSE report {o['id']} {o['category']} at {o['centre']}, size {o['size']}")
    lines.append(f"f5: found with the taught category {report['found_taught']} of {report['furniture']} "
                 f"({100 * report['share']:.0f} %), found as anything {report['found_any']}, false reports "
                 f"{report['false_reports']}; seconds {report['seconds']}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--names", choices=("name", "category"), default="name",
                        help="label with the annotation's 'name' (default) or its coarse 'category' key")
    parser.add_argument("--labelling", choices=("box", "one-to-one", "nearest"), default="box")
    parser.add_argument("--keep", metavar="DIR", help="work in DIR (kept) instead of a temporary directory")
    parser.add_argument("--train-option", action="append", default=[], metavar="OPT",
                        help="an extra option for qsn3d train (repeatable), e.g. --train-option=--augment=0")
    parser.add_argument("--http", action="store_true", help="over HTTP: post the frames, label, train and "
                        "post f5 through the service (in this process)")
    parser.add_argument("--frame-against-frame", action="store_true", help="instead of f1 + f3 -> f5: teach "
                        "f1 and describe f3, then teach f3 and describe f1 (the data the teaching rules were "
                        "chosen on; f5 is held out)")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    if not (REFERENCE / TEST).exists():
        print(f"evaluate_teaching: {REFERENCE / TEST}: no such capture", file=sys.stderr)
        return 2
    if args.frame_against_frame:
        reports = []
        for taught_on, described_on in ((TRAINING[0], TRAINING[1]), (TRAINING[1], TRAINING[0])):
            with tempfile.TemporaryDirectory(prefix="teach-") as temporary:
                reports.append(evaluate(Path(temporary) / "teach", args.names, args.labelling, args.train_option,
                                        training=(taught_on,), test=described_on))
        if args.json:
            json.dump(reports, sys.stdout, indent=1)
            sys.stdout.write("\n")
        else:
            for report in reports:
                print(f"taught on {report['training'][0]}, described {report['test']}:")
                print(text_report(report).replace("f5:", f"{report['test'][15:17]}:"))
        return 0
    with tempfile.TemporaryDirectory(prefix="teach-") as temporary:
        directory = Path(args.keep) if args.keep else Path(temporary) / "teach"
        if directory.exists() and any(directory.iterdir()):
            print(f"evaluate_teaching: {directory}: not empty", file=sys.stderr)
            return 2
        report = (evaluate_http(directory, args.names, args.labelling) if args.http else
                  evaluate(directory, args.names, args.labelling, args.train_option))
    if args.json:
        json.dump(report, sys.stdout, indent=1)
        sys.stdout.write("\n")
    else:
        print(text_report(report))
    return 0


if __name__ == "__main__":
    sys.exit(main())
