"""``qsn3d segment CAPTURE... -o DIR [--model MODEL]``: cut captures into clusters for the user to label.

For each capture, perception up to the clusters (:func:`perception.segment.cut_capture`), then per cluster

- ``DIR/unlabelled/<capture-stem>-<n>.pcd``: its points in the capture's own frame, with colour where the
  capture has it;
- ``DIR/unlabelled/<capture-stem>-<n>.png``: a small picture of it (its points over the frame, boxed);

and one ``DIR/clusters.json``: ``[{"file", "capture", "centre", "size", "points", "guess", "confidence",
"seat", "back", "camera_to_floor", "camera_height"}]`` (``file`` relative to DIR; centre and size in the
observer floor frame; ``seat`` and ``back``: what the geometry stage found; the capture's frame -> floor
frame transform and the camera's height, with which ``qsn3d train`` puts each view, looked up by its file
name, back in the floor frame). Segmenting more captures into the same DIR adds to clusters.json; a capture
segmented again replaces its clusters there and in ``unlabelled/``.

The user labels by moving files into ``DIR/<category>/`` (``DIR/clutter/`` for what is no furniture) and
may name categories in ``DIR/categories.json`` (see :mod:`perception.training`); ``qsn3d train DIR``
ignores ``unlabelled/``.

Nothing is written half-way: every capture is perceived before anything is written, the files go to a
temporary directory inside DIR first and are moved in place, clusters.json last, atomically.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import tempfile
from pathlib import Path
from typing import Any

UNLABELLED = "unlabelled"
CLUSTERS_FILE = "clusters.json"


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    segment = subparsers.add_parser(
        "segment", help="cut captures into their clusters (DIR/unlabelled/*.pcd, *.png, DIR/clusters.json) "
        "for labelling and `qsn3d train`")
    segment.add_argument("captures", metavar="CAPTURE", nargs="+",
                         help="point clouds (.pcd/.ply), depth images (.png/.pgm) or layouts")
    segment.add_argument("-o", "--output", metavar="DIR", required=True, help="the training directory")
    segment.add_argument("--model", metavar="MODEL", help="the model whose guesses are listed (default: the "
                         "bundled model)")
    segment.add_argument("--no-colour", dest="colour", action="store_false",
                         help="ignore the captures' colours (the guesses from geometry alone, no colour "
                         "written)")
    segment.set_defaults(func=run_segment)


def cluster_entries(cut: Any, directory: Path) -> list[dict[str, Any]]:
    """The clusters.json entries of one :class:`perception.segment.CutCapture`."""
    transform = [[round(float(value), 9) + 0.0 for value in row] for row in cut.camera_to_floor]
    return [{"file": f"{UNLABELLED}/{cut.stem}-{cluster.number}.pcd", "capture": str(cut.path),
             "centre": cluster.centre, "size": cluster.size, "points": int(len(cluster.points)),
             "guess": cluster.guess, "confidence": cluster.confidence, "seat": cluster.seat, "back": cluster.back,
             "camera_to_floor": transform, "camera_height": round(cut.camera_height, 6)}
            for cluster in cut.clusters]


def read_cluster_index(directory: Path) -> list[dict[str, Any]]:
    """The entries of ``directory/clusters.json`` ([] when there is none); ValueError when it is damaged."""
    path = directory / CLUSTERS_FILE
    if not path.exists():
        return []
    try:
        entries = json.loads(path.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as error:
        raise ValueError(f"{path}: not a clusters.json written by qsn3d segment ({error})") from None
    if not isinstance(entries, list) or not all(isinstance(e, dict) and isinstance(e.get("file"), str)
                                                for e in entries):
        raise ValueError(f"{path}: not a clusters.json written by qsn3d segment (a list of {{\"file\", ...}})")
    return entries


def segment_captures(captures: list[str], directory: str | os.PathLike[str], model: str | None = None,
                     options: dict[str, Any] | None = None) -> list[dict[str, Any]]:
    """Cut ``captures`` into ``directory`` (see the module docstring); the new entries of clusters.json."""
    from qsn3d.perception.cloud_io import write_pcd
    from qsn3d.perception.segment import cluster_picture, cut_capture

    directory = Path(directory)
    if directory.exists() and not directory.is_dir():
        raise ValueError(f"{directory}: not a directory")
    stems = {}
    for capture in captures:
        from qsn3d.perception.capture import scene_id_of

        stem = scene_id_of(capture)
        if stem in stems and stems[stem] != Path(capture).resolve():
            raise ValueError(f"{capture} and {stems[stem]} would write the same cluster files ({stem}-N.pcd)")
        stems[stem] = Path(capture).resolve()
    previous = read_cluster_index(directory)  # a damaged index fails before anything is perceived
    cuts = []
    for capture in dict.fromkeys(captures):
        try:
            cuts.append(cut_capture(capture, model, options))
        except ValueError as error:
            message = str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
            raise ValueError(message if message.startswith(str(capture)) else f"{capture}: {message}") from None
    directory.mkdir(parents=True, exist_ok=True)
    entries = [entry for cut in cuts for entry in cluster_entries(cut, directory)]
    staging = Path(tempfile.mkdtemp(prefix=".segment-", dir=directory))
    try:
        for cut in cuts:
            for cluster in cut.clusters:
                name = f"{cut.stem}-{cluster.number}"
                write_pcd(staging / f"{name}.pcd", cluster.points, colours=cluster.colours)
                cluster_picture(cut, cluster).save(staging / f"{name}.png")
        done = {cut.stem for cut in cuts}
        kept = [entry for entry in previous if _stem_of(entry) not in done]
        (staging / CLUSTERS_FILE).write_text(json.dumps(kept + entries, indent=1) + "\n", encoding="utf-8")
        target = directory / UNLABELLED
        target.mkdir(exist_ok=True)
        for stem in done:  # the clusters of an earlier run on the same capture
            for old in target.glob(f"{_glob_escape(stem)}-*"):
                if old.suffix in (".pcd", ".png") and old.stem[len(stem) + 1:].isdigit():
                    old.unlink()
        for item in sorted(staging.iterdir()):
            if item.name != CLUSTERS_FILE:
                os.replace(item, target / item.name)
        os.replace(staging / CLUSTERS_FILE, directory / CLUSTERS_FILE)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return entries


def _stem_of(entry: dict[str, Any]) -> str:
    name = Path(str(entry["file"])).stem
    return name.rsplit("-", 1)[0] if "-" in name else name


def _glob_escape(text: str) -> str:
    return "".join(f"[{c}]" if c in "*?[" else c for c in text)


def run_segment(args: argparse.Namespace) -> int:
    options = {} if args.colour else {"colour": False}
    entries = segment_captures(args.captures, args.output, args.model, options)
    directory = Path(args.output)
    for entry in entries:
        guess = entry["guess"] or "none"
        print(f"{entry['file']}: {entry['points']} points, centre ({', '.join(f'{v:.2f}' for v in entry['centre'])}), "
              f"size ({', '.join(f'{v:.2f}' for v in entry['size'])}), guess {guess} ({entry['confidence']:.2f})")
    print(f"{len(entries)} cluster(s) of {len(set(e['capture'] for e in entries))} capture(s) in "
          f"{directory / UNLABELLED}; label them by moving each .pcd into {directory}/<category>/ "
          f"({directory}/clutter/ for what is no furniture), then: qsn3d train {directory} -o MODEL")
    return 0
