"""Re-create models/qsn3d-synthetic.npz, the bundled category model (models/README.md; on a loaded two-core
machine rendering took about 35 minutes, training 5-16):

1. the paper's seven categories as before: 150 single-object views each (``qsn3d render-views DIR
   --per-category 150``, seed 20180701) and the segmented clusters of 2 x 200 random rooms of them (seeds
   20180701 and 20180702; clusters that match no object are "clutter"), the same files as the model of
   the paper's figures was trained on;
2. more of the paper's seven: 30 views each (VARIETY_VIEWS) of instances with shape variety (``variety=True``: wing-back
   armchairs, office chairs with arms and high backs, footstools and bar stools, square bins), rendered
   through the realistic sensor profiles (missing depth on dark and shiny surfaces and at edges, flying
   pixels, quantisation, floor clutter, a hand-held camera 0.8-1.8 m high pitched 0-35 degrees down;
   Kinect v1, Kinect v2, RealSense D435);
3. the furniture of ordinary rooms (sofa, diningChair, diningTable, coffeeTable, desk, cabinet, bed): 70
   views each, 40 through the default sensor and 30 through the realistic profiles (ROOM_CATEGORY_VIEWS);
4. the segmented clusters of 250 rooms (MIXED_ROOMS) of all fourteen categories (:func:`random_room`: big pieces
   square to the walls and against them), two in three through a realistic profile with its clutter on
   the floor; each cluster labelled by the rendered pixels it is made of (at least 60 % of one object:
   that object's category, its biggest cluster and fragments at least 40 % as big; of clutter, walls or
   floor: "clutter"; mixed: left out);
5. ``qsn3d train DIR -o models/qsn3d-synthetic.npz`` (grid-searched C and gamma for each SVC).

Every instance has a seed below 2**31, so ``qsn3d evaluate`` (seeds at or above 2**31) never sees them.

    .venv/bin/python scripts/make_bundled_model.py [DIR] [--render-only | --train-only | --describe-only]
        [--with-bundled] [-o OUTPUT]
    .venv/bin/python scripts/make_bundled_model.py DIR --render-only --more-seed N [--more-views K]
        [--more-rooms R] [--only CATEGORY,...]

DIR keeps the rendered views (a temporary directory without it); ``--render-only`` renders into DIR,
``--train-only`` trains on the views already in DIR, ``--describe-only`` computes and caches the
descriptors of the views there (while another process renders); ``--with-bundled`` takes step 1 from the
bundled model's stored views (the model before this one was trained on exactly those views);
``--more-seed`` renders an extra round of steps 3 and 4 with another seed (:func:`render_extra_round`).
"""

from __future__ import annotations

import argparse
import tempfile
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from qsn3d.perception.classifier import CategoryClassifier
from qsn3d.perception.cloud_io import write_pcd
from qsn3d.perception.ground_truth import TRAINING_SEED_LIMIT, random_room
from qsn3d.perception.progress import ProgressBar
from qsn3d.perception.training import (
    DEFAULT_TRAINING_SEED,
    render_scene_views,
    render_views,
    training_report,
)

ROOT = Path(__file__).resolve().parent.parent
OUTPUT = ROOT / "models" / "qsn3d-synthetic.npz"
VIEWS_PER_CATEGORY = 150  # the paper's seven, default sensor, as the earlier bundled models
ROOMS = 200  # per seed, rooms of the paper's seven, as the earlier bundled models
VARIETY_VIEWS = 30  # more of the paper's seven: variety and realistic profiles
ROOM_CATEGORY_VIEWS = (40, 30)  # the furniture of ordinary rooms: default sensor, realistic profiles
MIXED_ROOMS = 250
# The realistic profiles of perception.synth.sensor and how often each is drawn (None: the default frame).
PROFILES = (None, "kinect-v1", "kinect-v1", "kinect-v2", "realsense-d435")
OBJECT_SHARE = 0.6  # of a cluster's points, to label it with one object's category
FRAGMENT_SHARE = 0.4  # of the object's biggest cluster, for a fragment to be labelled too
# C and gamma searched (each SVC): around the earlier models' choices (C = 100, gamma = 0.001 with colour,
# C = 10, gamma = 0.003 for geometry alone), six points instead of the default twelve.
TRAIN_GRID = ((10.0, 100.0, 1000.0), (1e-3, 3e-3))


def _write_view(target: Path, name: str, view) -> None:
    # Camera frame -> observer floor frame (same origin, so the VFH viewpoint stays the origin).
    write_pcd(target / name, view.points @ view.camera.camera_to_floor[:3, :3].T, colours=view.colours)


def render_more_views(directory: Path, seed: int, only: Sequence[str] | None = None,
                      plan: Sequence[tuple[str, int, int]] | None = None, prefix: str = "more") -> dict[str, int]:
    """Steps 2 and 3: single-object views with variety and through the realistic profiles (``only``: of
    these categories; a view whose file is there already is not rendered again, so that a run can be
    resumed or split between processes). ``plan`` (``(category, default views, realistic views)``) and
    ``prefix`` (of the file names) are for an extra round (:func:`render_extra_round`)."""
    from qsn3d.perception import synth

    if plan is None:
        plan = [(c, 0, VARIETY_VIEWS) for c in synth.CATEGORIES]
        plan += [(c, *ROOM_CATEGORY_VIEWS) for c in synth.ROOM_CATEGORIES]
    chosen = [(index, entry) for index, entry in enumerate(plan) if only is None or entry[0] in only]
    bar = ProgressBar(sum(a + b for _, (_, a, b) in chosen), "views")
    written: dict[str, int] = {}
    for index, (category, plain, realistic) in chosen:
        rng = np.random.default_rng([seed, 0x5EED, index])
        target = directory / category
        target.mkdir(parents=True, exist_ok=True)
        for number in range(plain + realistic):
            profile = None if number < plain else PROFILES[1 + int(rng.integers(len(PROFILES) - 1))]
            view_seed = int(rng.integers(TRAINING_SEED_LIMIT))
            path = target / f"{prefix}_{'plain' if profile is None else profile}_{number:03d}.pcd"
            if not path.exists():
                (view,) = synth.render_training_views(category, 1, view_seed, variety=True, sensor=profile)
                _write_view(target, path.name, view)
            written[category] = written.get(category, 0) + 1
            bar.step()
    return written


def _cluster_labels(rendered, clusters) -> list[str | None]:
    """Each cluster's label by the rendered pixels it is made of (step 4)."""
    from qsn3d.perception.classifier import CLUTTER
    from scipy.spatial import cKDTree

    finite = np.isfinite(rendered.points).all(axis=1)
    tree = cKDTree(rendered.points[finite])
    pixel_labels = rendered.labels[finite]
    tops: list[tuple[int | None, int]] = []
    for cluster in clusters:
        distance, nearest = tree.query(cluster.points_camera, distance_upper_bound=0.03)
        found = nearest < len(pixel_labels)
        if not found.any():
            tops.append((None, 0))
            continue
        labels = pixel_labels[nearest[found]]
        labels = np.where(labels >= 0, labels, -1)  # floor, wall, clutter, none: one "not furniture" label
        values, counts = np.unique(labels, return_counts=True)
        best = int(np.argmax(counts))
        share = counts[best] / len(cluster.points_camera)
        tops.append((int(values[best]), len(cluster.points_camera)) if share >= OBJECT_SHARE else (None, 0))
    biggest: dict[int, int] = {}
    for label, size in tops:
        if label is not None and label >= 0:
            biggest[label] = max(biggest.get(label, 0), size)
    names: list[str | None] = []
    for label, size in tops:
        if label is None:
            names.append(None)
        elif label < 0:
            names.append(CLUTTER)
        elif size >= FRAGMENT_SHARE * biggest[label]:
            names.append(rendered.objects[label]["category"])
        else:
            names.append(None)
    return names


def render_mixed_rooms(directory: Path, rooms: int, seed: int) -> dict[str, int]:
    """Step 4: the segmented clusters of rooms of all the categories, most through a realistic profile."""
    from qsn3d.perception import synth
    from qsn3d.perception.floor import NoFloorError
    from qsn3d.perception.pipeline import segment
    from qsn3d.perception.synth.sensor import sensor_profile

    rng = np.random.default_rng([seed, 0x600D])
    bar = ProgressBar(rooms, "rooms")
    written: dict[str, int] = {}
    for index in range(rooms):
        profile = sensor_profile(PROFILES[int(rng.integers(len(PROFILES)))]) \
            if rng.random() < 2 / 3 else None
        camera = profile.hand_held_camera(rng) if profile is not None else None
        layout = random_room(rng, synth.ALL_CATEGORIES, camera=camera)
        rendered = synth.render_scene(layout, int(rng.integers(TRAINING_SEED_LIMIT)), sensor=profile)
        bar.step()
        try:
            segmentation = segment(rendered.points, seed=index, colours=rendered.colours)
        except (NoFloorError, ValueError):
            continue
        for c, (cluster, name) in enumerate(zip(segmentation.clusters,
                                                _cluster_labels(rendered, segmentation.clusters), strict=True)):
            if name is None:
                continue
            target = directory / name
            target.mkdir(parents=True, exist_ok=True)
            write_pcd(target / f"room_{seed}_{index:04d}_{c}.pcd", cluster.points, colours=cluster.colours)
            written[name] = written.get(name, 0) + 1
    return written


def render(directory: Path, paper: bool = True) -> None:
    if paper:
        print("paper views", render_views(directory, VIEWS_PER_CATEGORY, DEFAULT_TRAINING_SEED))
        for seed in (DEFAULT_TRAINING_SEED, DEFAULT_TRAINING_SEED + 1):
            print("paper rooms", seed, render_scene_views(directory, ROOMS, seed))
    print("more views", render_more_views(directory, DEFAULT_TRAINING_SEED + 2))
    print("mixed rooms", render_mixed_rooms(directory, MIXED_ROOMS, DEFAULT_TRAINING_SEED + 3))


def render_extra_round(directory: Path, seed: int, views: int, rooms: int, only: Sequence[str] | None = None,
                       ) -> None:
    """More of steps 3 and 4 with another seed (``--more-seed``), so that the instances differ from the first
    round's: ``views`` views of each room category (``only``: of these; two in five through the default
    sensor, the rest through the realistic profiles, files ``more{seed}_*.pcd``) and the clusters of
    ``rooms`` mixed rooms (files ``room_{seed}_*.pcd``)."""
    from qsn3d.perception import synth

    plain = 2 * views // 5
    plan = [(c, plain, views - plain) for c in synth.ROOM_CATEGORIES]
    if views:
        print("more views", seed, render_more_views(directory, seed, only, plan=plan, prefix=f"more{seed}"))
    if rooms:
        print("mixed rooms", seed, render_mixed_rooms(directory, rooms, seed))


def describe_views(directory: Path, model: CategoryClassifier, settle: float = 0.0, from_end: bool = False,
                   ) -> tuple[np.ndarray, np.ndarray]:
    """``(descriptors, labels)`` of every view in ``directory/<category>/``, computed as
    :func:`perception.training.load_training_directory` computes them (the file's points, normals and
    colours) and cached beside each view (``NAME.pcd.npy``), so that descriptors can be computed while
    views are still being rendered (``--describe-only``; files younger than ``settle`` seconds are left)."""
    import time

    from qsn3d.perception.cloud_io import read_cloud

    paths = sorted(p for p in directory.glob("*/*.pcd") if not p.parent.name.startswith("."))
    paths = paths[::-1] if from_end else paths  # a second --describe-only process starts from the end
    bar = ProgressBar(len(paths), "features")
    vectors, labels = [], []
    for path in paths:
        cache = path.with_name(path.name + ".npy")
        if cache.exists():
            vector = np.load(cache)
        elif settle and time.time() - path.stat().st_mtime < settle:
            bar.step()
            continue
        else:
            cloud = read_cloud(path)
            vector = model.cluster_descriptor(cloud.points, cloud.normals, cloud.colours)
            np.save(cache.with_name(cache.name + ".tmp.npy"), vector)
            cache.with_name(cache.name + ".tmp.npy").replace(cache)
        vectors.append(vector)
        labels.append(path.parent.name)
        bar.step()
    return np.vstack(vectors), np.asarray(labels)


def train(directory: Path, output: Path, with_bundled: bool = False) -> None:
    """Step 5, as :func:`perception.training.train_directory` does it for a directory of views (and with
    ``with_bundled``, the bundled model's stored views), the descriptors from :func:`describe_views`."""
    import os

    from qsn3d.perception.training import bundled_training_set

    model = CategoryClassifier(C_grid=TRAIN_GRID[0], gamma_grid=TRAIN_GRID[1])
    features_matrix, labels = describe_views(directory, model)
    own = dict(zip(*np.unique(labels, return_counts=True), strict=True))
    if with_bundled:
        bundled_features, bundled_labels = bundled_training_set(model)
        features_matrix = np.vstack([features_matrix, bundled_features])
        labels = np.concatenate([labels, bundled_labels])
    model.fit(features_matrix, labels)
    model.training_sources_ = {str(name): int(count) for name, count in own.items()}
    temporary = output.with_name(f".{output.name}.tmp")
    try:
        model.save(temporary)
        os.replace(temporary, output)
    finally:
        temporary.unlink(missing_ok=True)
    print(training_report(model))
    print(f"model written to {output} ({output.stat().st_size // 1024} KiB)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("directory", nargs="?", type=Path)
    parser.add_argument("-o", "--output", type=Path, default=OUTPUT)
    stage = parser.add_mutually_exclusive_group()
    stage.add_argument("--render-only", action="store_true")
    stage.add_argument("--train-only", action="store_true")
    stage.add_argument("--describe-only", action="store_true",
                       help="compute and cache the descriptors of the views in DIR (older than 30 s), nothing else")
    parser.add_argument("--from-end", action="store_true", help="--describe-only from the last view backwards")
    parser.add_argument("--with-bundled", action="store_true",
                        help="step 1 from the bundled model's stored views instead of rendering it again (the "
                             "model before this one was trained on exactly those views)")
    parser.add_argument("--more-seed", type=int,
                        help="render an extra round into DIR with this seed instead of steps 1-4 (e.g. "
                             "DEFAULT_TRAINING_SEED + 4): --more-views of each room category, --more-rooms rooms")
    parser.add_argument("--more-views", type=int, default=0, help="with --more-seed: views per room category")
    parser.add_argument("--more-rooms", type=int, default=0, help="with --more-seed: mixed rooms")
    parser.add_argument("--only", help="with --more-seed: the room categories to render, comma-separated (to "
                                       "split a round between processes)")
    arguments = parser.parse_args()
    if arguments.more_seed is not None:
        if arguments.directory is None or not arguments.render_only:
            parser.error("--more-seed needs DIR and --render-only")
        only = arguments.only.split(",") if arguments.only else None
        from qsn3d.perception.synth import ROOM_CATEGORIES
        if only is not None and not set(only) <= set(ROOM_CATEGORIES):
            parser.error(f"--only: room categories are {', '.join(ROOM_CATEGORIES)}")
        render_extra_round(arguments.directory, arguments.more_seed, arguments.more_views, arguments.more_rooms,
                           only)
        return
    if arguments.directory is None:
        if arguments.render_only or arguments.train_only or arguments.describe_only:
            parser.error("--render-only, --train-only and --describe-only need DIR")
        with tempfile.TemporaryDirectory() as scratch:
            render(Path(scratch), paper=not arguments.with_bundled)
            train(Path(scratch), arguments.output, arguments.with_bundled)
        return
    if arguments.describe_only:
        describe_views(arguments.directory, CategoryClassifier(), settle=30.0, from_end=arguments.from_end)
        return
    if not arguments.train_only:
        render(arguments.directory, paper=not arguments.with_bundled)
    if not arguments.render_only:
        train(arguments.directory, arguments.output, arguments.with_bundled)


if __name__ == "__main__":
    main()
