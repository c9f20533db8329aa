"""Perception commands: ``describe``, ``features``, ``train``, ``render-views``, ``synth``, ``evaluate``, ``bench``.

The work is in :mod:`perception` (the pipeline, the classifier, training), :mod:`server.capture`
(describe: perception, then the knowledge base's facts and narratives) and :mod:`server.evaluation`
(evaluate); this module only parses arguments and prints.
"""

from __future__ import annotations

import argparse
import json
import sys
import threading
import time
from pathlib import Path
from typing import Any

from qsn3d.kb.fact_text import prolog_text
from qsn3d.server.facts_cli import add_parameter_option, parameters


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    describe = subparsers.add_parser(
        "describe", help="perceive a capture (PCD, PLY, depth image or layout JSON): objects, facts, narratives")
    describe.add_argument("scene", metavar="SCENE",
                          help="a .pcd/.ply cloud, a depth image (.png/.pgm, with --intrinsics), or a "
                          "*.layout.json (rendered on the fly as a synthetic Kinect frame)")
    _model_options(describe)
    describe.add_argument("--format", choices=["text", "json", "prolog"], default="text")
    describe.add_argument("--intrinsics", metavar="JSON", help="depth images: pinhole intrinsics JSON "
                          "(default: *_intrinsics*.json beside the image, else Kinect v1)")
    describe.add_argument("--depth-scale", type=float, metavar="UNITS_PER_M",
                          help="depth images: depth units per metre (default: from the intrinsics, else 1000)")
    describe.add_argument("--seed", type=int, default=0, help="layouts: the rendering seed (default 0)")
    describe.add_argument("--facing", choices=["plane", "paper"], default="plane",
                          help="an object with only a back plane faces along its normal away from the observer "
                          "(plane, default) or straight to the background (paper, section 4.3)")
    add_parameter_option(describe)
    describe.set_defaults(func=run_describe)

    features = subparsers.add_parser("features", help="print the VFH (308) and GRSD (21) of one cluster")
    features.add_argument("cluster", metavar="CLUSTER.pcd|.ply")
    features.add_argument("--json", action="store_true", help="print JSON (the default output is JSON too)")
    features.add_argument("--normal-radius", type=float, default=0.03, metavar="M",
                          help="radius of the normal estimation when the file has no normals (default 0.03)")
    features.add_argument("--grsd-radius", type=float, default=0.05, metavar="M")
    features.set_defaults(func=run_features)

    train = subparsers.add_parser("train", help="train the category SVM on DIR/<category>/*.pcd|*.ply views "
                                  "(DIR/unlabelled/ ignored, DIR/clutter/ the background, DIR/categories.json "
                                  "the words of your categories)")
    train.add_argument("directory", metavar="DIR", nargs="?", help="the labelled views (not with --convert)")
    train.add_argument("--with-bundled", action="store_true",
                       help="add the bundled model's training views to DIR's (keep its categories)")
    train.add_argument("--augment", type=int, default=40, metavar="N",
                       help="bring each of DIR's categories with fewer views to about N by perturbed copies, so "
                       "that a few real views weigh against the bundled model's hundreds (default 40; 0: none)")
    train.add_argument("--C-grid", dest="C_grid", metavar="C,...", help="the SVC's C values to try "
                       "(default 1,10,100; with --with-bundled the bundled model's C and a tenth of it)")
    train.add_argument("--gamma-grid", metavar="G,...", help="the RBF gamma values to try "
                       "(default 0.0001,0.0003,0.001,0.003; with --with-bundled the bundled model's)")
    train.add_argument("-o", "--output", metavar="MODEL", required=True, help="the model file to write (.npz)")
    train.add_argument("--convert", metavar="OLD", help="instead of training: rewrite the model file OLD of an "
                       "older format (SVCs refitted at each load) in the present one (fitted SVCs stored)")
    train.add_argument("--threshold", type=float, default=0.5,
                       help="reject clusters whose confidence is below this (default 0.5)")
    train.add_argument("--cv", type=int, default=5, help="cross-validation folds (default 5)")
    train.add_argument("--shape-weight", type=float, default=3.0, metavar="W",
                       help="weight of the standardised shape descriptor columns (default 3)")
    train.add_argument("--paper-features", action="store_true",
                       help="VFH + GRSD only, without the shape descriptor (--shape-weight 0; see "
                       "perception/classifier.py)")
    train.set_defaults(func=run_train)

    views = subparsers.add_parser("render-views", help="render labelled single-object training views")
    views.add_argument("directory", metavar="DIR")
    views.add_argument("--per-category", type=int, default=40, metavar="N")
    views.add_argument("--seed", type=int, default=None, metavar="S",
                       help="default: the seed of the bundled model's views")
    views.add_argument("--scenes", type=int, default=0, metavar="M",
                       help="also render M random rooms and write their segmented, labelled clusters "
                       "(scene_SEED_XXXX_K.pcd): views as live mode sees them")
    views.set_defaults(func=run_render_views)

    synth = subparsers.add_parser("synth", help="render a layout JSON to an organised binary PCD")
    synth.add_argument("layout", metavar="LAYOUT.json")
    synth.add_argument("-o", "--output", metavar="SCENE.pcd", required=True)
    synth.add_argument("--truth", metavar="TRUTH.json", help="write the ground truth here (scene format)")
    synth.add_argument("--seed", type=int, default=0, help="the sensor-noise seed (default 0)")
    synth.set_defaults(func=run_synth)

    evaluate = subparsers.add_parser("evaluate", help="accuracy on rendered scenes with known ground truth")
    evaluate.add_argument("--scenes", type=int, default=50)
    evaluate.add_argument("--seed", type=int, default=1)
    evaluate.add_argument("--model", metavar="MODEL", help="a model file (default: the bundled model)")
    evaluate.add_argument("--json", action="store_true")
    evaluate.add_argument("--no-colour", dest="colour", action="store_false",
                          help="perceive depth only (the paper's features), ignoring the colour image")
    evaluate.set_defaults(func=run_evaluate)

    bench = subparsers.add_parser("bench", help="time the whole chain from file to both narratives")
    bench.add_argument("scene", metavar="SCENE", nargs="?", help="one capture, described --repeat times")
    bench.add_argument("--frames", metavar="DIR", help="instead of SCENE: a live loop over the captures in DIR "
                       "(each once, by name; or one capture file, --repeat times, default 30), the model and "
                       "the knowledge base loaded once: frames per second")
    _model_options(bench)
    bench.add_argument("--repeat", type=int, default=None, metavar="N",
                       help="runs of SCENE (default 5), or of the one --frames file (default 30)")
    bench.add_argument("--json", action="store_true")
    bench.set_defaults(func=run_bench)


def _model_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--model", metavar="MODEL", help="a model file from `qsn3d train` (default: the bundled "
                        "model in models/)")
    parser.add_argument("--threshold", type=float, default=None,
                        help="override the model's rejection threshold (confidence in [0, 1])")
    parser.add_argument("--no-colour", dest="colour", action="store_false",
                        help="ignore the capture's colours: categories from geometry alone (the paper's features)")


def _options(args: argparse.Namespace) -> dict[str, Any]:
    options: dict[str, Any] = {"threshold": getattr(args, "threshold", None)}
    for name in ("intrinsics", "depth_scale", "seed"):
        if getattr(args, name, None) is not None:
            options[name] = getattr(args, name)
    if getattr(args, "facing", None) is not None:
        options["background_facing"] = args.facing
    if getattr(args, "colour", True) is False:
        options["colour"] = False
    return options


# --- describe -------------------------------------------------------------------------------------------


# The knowledge base's modules that describing a capture queries (the categories' words and table, the size
# checks, the facts, the narratives): loading them loads what they use (kb/prolog.py), nothing more.
_DESCRIBE_MODULES = ("categories", "plausibility", "model", "grammar")


def _start_loading(model: str | None, perception_imported: threading.Event, colour: bool = True) -> threading.Thread:
    """Start SWI-Prolog and load the modules describe queries, then load the model, in a thread of their own,
    while this one imports the perception (scipy) (issue 14, start-up): Prolog loads its files without holding
    Python's lock, and most of a model's loading is zlib and numpy, which release it too, so the two overlap
    on two cores. The model waits until this thread has imported the modules that load it (``perception_imported``:
    no module is imported by both threads at once). The first query of describe waits for Prolog's loading
    (under kb/prolog.py's lock) as it would for its own; describe finds the model loaded (the process's cache
    of model files), prepared for captures with ``colour`` or without. A failure here is left for describe to
    meet and report."""

    def load() -> None:
        try:
            from qsn3d.kb import prolog

            prolog.load(_DESCRIBE_MODULES)
        except Exception:  # describe's own first query meets and reports the same problem
            pass
        perception_imported.wait()
        try:
            from qsn3d.server.capture import load_model

            load_model(model).prepare(colour)
        except Exception:  # describe loads it again and reports why it cannot
            pass

    thread = threading.Thread(target=load, name="qsn3d-loading", daemon=True)
    thread.start()
    return thread


def run_describe(args: argparse.Namespace) -> int:
    imported = threading.Event()
    loading = _start_loading(args.model, imported, colour=args.colour)
    try:
        from qsn3d.server.capture import describe

        imported.set()
        import qsn3d.perception.pipeline  # noqa: F401 - imported now, while Prolog and the model load

        params = parameters(args.set)
    finally:
        imported.set()
        loading.join()  # the model loaded once; never Prolog left loading in a thread at exit
    result = describe(args.scene, args.model, params, options=_options(args), details=True)
    for note in result["notes"]:
        print(f"qsn3d: note: {note}", file=sys.stderr)
    if args.format == "json":
        json.dump({"objects": result["objects"], "facts": result["facts"], "narratives": result["narratives"],
                   "rejected": result["rejected"]} | ({"categories": result["categories"]}
                                                      if "categories" in result else {}), sys.stdout, indent=1)
        sys.stdout.write("\n")
    elif args.format == "prolog":
        sys.stdout.write(prolog_text(f"qualitative facts perceived in {args.scene} (QSn3D, Table 1)", result["facts"]))
    else:
        sys.stdout.write(_describe_text(result))
    return 0


def _vector(values: list[float] | None) -> str:
    return "none" if values is None else "(" + ", ".join(f"{v:.2f}" for v in values) + ")"


def _describe_text(result: dict[str, Any]) -> str:
    height = result["camera_height"]
    lines = [f"scene {result['id']}: {result['points']} points, floor found"
             + (f" (camera {height:.2f} m above it)" if height is not None else ""),
             f"objects ({len(result['objects'])}):"]
    for obj in result["objects"]:
        lines.append(f"  {obj['id']}: {obj['category']} (confidence {obj['confidence']:.2f}) "
                     f"centre {_vector(obj['centre'])} size {_vector(obj['size'])} facing {_vector(obj['facing'])}")
    if not result["objects"]:
        lines.append("  none recognised" + (f" ({len(result['rejected'])} cluster(s) found, set aside below)"
                                            if result["rejected"] else ""))
    lines.append(f"set aside ({len(result['rejected'])}, not further processed):" if result["rejected"]
                 else "set aside: none")
    for rejected in result["rejected"]:
        lines.append(f"  centre {_vector(rejected['centre'])} size {_vector(rejected['size'])}, "
                     f"{rejected['points']} points: {rejected['reason']}")
    lines.append("facts:")
    lines += [f"  {fact}" for fact in result["facts"]] or ["  none"]
    lines.append("narratives:")
    for key in ("A", "B"):
        text = result["narratives"].get(key)
        lines.append(f"  {key}: {text if text else '(none)'}")
    return "\n".join(lines) + "\n"


# --- features --------------------------------------------------------------------------------------------


def run_features(args: argparse.Namespace) -> int:
    import numpy as np
    from qsn3d.perception.cloud_io import read_cloud
    from qsn3d.perception.features import grsd, vfh
    from qsn3d.perception.normals import estimate_normals

    cloud = read_cloud(args.cluster)
    points = cloud.points
    normals = cloud.normals
    if normals is None:
        points = points[np.isfinite(points).all(axis=1)]
        normals, _ = estimate_normals(points, args.normal_radius)
    usable = np.isfinite(points).all(axis=1) & np.isfinite(normals).all(axis=1)
    if usable.sum() < 2:
        raise ValueError(f"{args.cluster}: fewer than 2 points with a normal; cannot compute VFH")
    result = {"vfh": [float(v) for v in vfh(points, normals)],
              "grsd": [float(v) for v in grsd(points, normals, radius=args.grsd_radius)]}
    json.dump(result, sys.stdout)
    sys.stdout.write("\n")
    return 0


# --- training ------------------------------------------------------------------------------------------


def run_train(args: argparse.Namespace) -> int:
    from qsn3d.perception.classifier import FORMAT_VERSION, CategoryClassifier
    from qsn3d.perception.training import train_directory, training_report

    output = Path(args.output)
    if output.is_dir():
        raise ValueError(f"{output}: is a directory; -o takes a model file name")
    if args.convert is not None:
        if args.directory is not None:
            raise ValueError("--convert rewrites a model file; it takes no DIR of views")
        start = time.perf_counter()
        CategoryClassifier.convert(args.convert, output)
        print(f"{args.convert} converted to {output} (model format version {FORMAT_VERSION}, "
              f"{output.stat().st_size // 1024} KiB, {time.perf_counter() - start:.0f} s)")
        return 0
    if args.directory is None:
        raise ValueError("train needs DIR, the labelled views (or --convert OLD)")
    if not 0.0 <= args.threshold <= 1.0:
        raise ValueError("--threshold must be in [0, 1]")
    if args.augment < 0:
        raise ValueError("--augment must not be negative")
    if args.cv < 2:
        raise ValueError("--cv must be at least 2")
    grids = {name: _grid(getattr(args, name), option) for name, option in
             (("C_grid", "--C-grid"), ("gamma_grid", "--gamma-grid")) if getattr(args, name) is not None}
    if args.with_bundled:  # the search around the bundled model's choice (see training.bundled_grid)
        from qsn3d.perception.training import bundled_grid

        grids = dict(zip(("C_grid", "gamma_grid"), bundled_grid(), strict=True)) | grids
    model = CategoryClassifier(threshold=args.threshold, cv=args.cv,
                               shape_weight=0.0 if args.paper_features else args.shape_weight, **grids)
    start = time.perf_counter()
    from qsn3d.kb.api import category_table

    model = train_directory(args.directory, output, model, progress=True, with_bundled=args.with_bundled,
                            known_categories=set(category_table()), augment_to=args.augment)
    print(training_report(model))
    print(f"model written to {output} ({output.stat().st_size // 1024} KiB, {time.perf_counter() - start:.0f} s)")
    return 0


def _grid(text: str, option: str) -> tuple[float, ...]:
    """A comma-separated list of positive numbers."""
    try:
        values = tuple(float(value) for value in text.split(","))
    except ValueError:
        raise ValueError(f"{option} takes comma-separated numbers, got {text!r}") from None
    if not values or not all(value > 0 and value < float("inf") for value in values):
        raise ValueError(f"{option} takes positive numbers, got {text!r}")
    return values


def run_render_views(args: argparse.Namespace) -> int:
    from qsn3d.perception.training import DEFAULT_TRAINING_SEED, render_views

    seed = DEFAULT_TRAINING_SEED if args.seed is None else args.seed
    written = render_views(args.directory, args.per_category, seed, progress=True)
    for category, count in written.items():
        print(f"{count} views of {category} in {Path(args.directory) / category}")
    if args.scenes:
        from qsn3d.perception.training import render_scene_views

        clusters = render_scene_views(args.directory, args.scenes, seed, progress=True)
        for category, count in sorted(clusters.items()):
            print(f"{count} scene clusters of {category} in {Path(args.directory) / category}")
    return 0


def run_synth(args: argparse.Namespace) -> int:
    from qsn3d.perception import synth
    from qsn3d.perception.capture import DescribeError
    from qsn3d.perception.cloud_io import write_pcd

    path = Path(args.layout)
    try:
        layout = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise DescribeError(f"{path}: no such file") from None
    except (UnicodeDecodeError, json.JSONDecodeError) as error:
        raise DescribeError(f"{path}: not a layout JSON ({error})") from None
    if not isinstance(layout, dict) or not isinstance(layout.get("objects"), list):
        raise DescribeError(f"{path}: a layout is a JSON object with 'objects' (see perception/synth/)")
    if layout["objects"] and all(isinstance(o, dict) and "centre" in o for o in layout["objects"]):
        layout = synth.layout_from_scene(layout, walls=layout.get("walls", True))
    try:
        rendered = synth.render_scene(layout, args.seed)
    except (KeyError, TypeError) as error:
        raise DescribeError(f"{path}: bad layout ({type(error).__name__}: {error})") from None
    except ValueError as error:  # e.g. a bad "colour"
        raise DescribeError(f"{path}: bad layout ({error})") from None
    truth = rendered.objects
    write_pcd(args.output, rendered.points, width=synth.WIDTH, height=synth.HEIGHT, colours=rendered.colours)
    scene = {"id": path.name.split(".")[0], "objects": truth}
    if args.truth:
        Path(args.truth).write_text(json.dumps(scene, indent=1) + "\n", encoding="utf-8")
    print(f"{args.output}: {synth.WIDTH}x{synth.HEIGHT} organised cloud with colour, {len(truth)} objects"
          + (f"; ground truth in {args.truth}" if args.truth else ""))
    return 0


# --- evaluation and benchmark --------------------------------------------------------------------------


def run_evaluate(args: argparse.Namespace) -> int:
    from qsn3d.server.evaluation import evaluate, report

    result = evaluate(args.scenes, args.seed, args.model, progress=True, colour=args.colour)
    if args.json:
        json.dump(result, sys.stdout, indent=1)
        sys.stdout.write("\n")
    else:
        print(report(result))
    return 0


def bench_describe(scene: str, model: str | None = None, repeat: int = 5, options: dict[str, Any] | None = None,
                   ) -> dict[str, Any]:
    """Per-stage medians (ms) and total min/median/max of ``repeat`` runs of describe, file to narratives.

    The model is loaded (and the knowledge base started) once before timing, as a long-running service would.
    """
    import statistics

    from qsn3d.server.capture import describe, load_model

    if repeat < 1:
        raise ValueError("--repeat must be at least 1")
    classifier = load_model(model)
    describe(scene, classifier, options=options, details=True)  # warm-up: Prolog, imports, caches
    stages: dict[str, list[float]] = {}
    totals = []
    points = 0
    for _ in range(repeat):
        start = time.perf_counter()
        result = describe(scene, classifier, options=options, details=True)
        totals.append(1000.0 * (time.perf_counter() - start))
        points = result["points"]
        for stage, milliseconds in result["timings"].items():
            stages.setdefault(stage, []).append(milliseconds)
    return {"points": points, "repeat": repeat,
            "stages_ms": {stage: round(statistics.median(values), 2) for stage, values in stages.items()},
            "total_ms": {"min": round(min(totals), 2), "median": round(statistics.median(totals), 2),
                         "max": round(max(totals), 2)}}


def frame_files(frames: str | Path, repeat: int | None = None) -> list[Path]:
    """The captures of a live loop: the capture files in a directory (by name; not the ``*.json``
    intrinsics or ground truth beside them, only ``*.layout.json`` layouts), or one file ``repeat`` times."""
    from qsn3d.perception.capture import DEPTH_SUFFIXES, LAYOUT_SUFFIX

    path = Path(frames)
    if path.is_file():
        count = 30 if repeat is None else repeat
        if count < 1:
            raise ValueError("--repeat must be at least 1")
        return [path] * count
    if not path.is_dir():
        raise ValueError(f"{path}: no such directory or file")
    files = sorted(candidate for candidate in path.iterdir() if candidate.is_file() and (
        candidate.suffix.lower() in (".pcd", ".ply") or candidate.name.lower().endswith(LAYOUT_SUFFIX)
        or (candidate.suffix.lower() in DEPTH_SUFFIXES and "_colo" not in candidate.name
            and "_rgb" not in candidate.name)))
    if not files:
        raise ValueError(f"{path}: no capture files (.pcd, .ply, depth images, *.layout.json)")
    return files * (1 if repeat is None else max(1, repeat))


def bench_frames(frames: str | Path, model: str | None = None, repeat: int | None = None,
                 options: dict[str, Any] | None = None) -> dict[str, Any]:
    """A robot's loop: each capture of :func:`frame_files`, file to narratives, one after the other, with the
    model loaded and the knowledge base started once before (and one untimed warm-up frame, the first).
    Frames per second over the whole loop, per-frame and per-stage medians (ms)."""
    import statistics

    from qsn3d.server.capture import describe, load_model

    files = frame_files(frames, repeat)
    classifier = load_model(model)
    describe(files[0], classifier, options=options, details=True)  # warm-up: Prolog, lazy imports, caches
    stages: dict[str, list[float]] = {}
    per_frame = []
    start = time.perf_counter()
    for path in files:
        begin = time.perf_counter()
        result = describe(path, classifier, options=options, details=True)
        per_frame.append(1000.0 * (time.perf_counter() - begin))
        for stage, milliseconds in result["timings"].items():
            stages.setdefault(stage, []).append(milliseconds)
    seconds = time.perf_counter() - start
    return {"frames": len(files), "distinct_files": len(set(files)), "seconds": round(seconds, 3),
            "frames_per_second": round(len(files) / seconds, 2),
            "frame_ms": {"min": round(min(per_frame), 2), "median": round(statistics.median(per_frame), 2),
                         "max": round(max(per_frame), 2)},
            "stages_ms": {stage: round(statistics.median(values), 2) for stage, values in stages.items()}}


def run_bench(args: argparse.Namespace) -> int:
    if (args.scene is None) == (args.frames is None):
        raise ValueError("bench takes SCENE or --frames DIR (one of the two)")
    if args.frames is not None:
        loop = bench_frames(args.frames, args.model, args.repeat, _options(args))
        if args.json:
            json.dump(loop, sys.stdout)
            sys.stdout.write("\n")
        else:
            frame = loop["frame_ms"]
            print(f"{loop['frames']} frames ({loop['distinct_files']} files) in {loop['seconds']:.2f} s: "
                  f"{loop['frames_per_second']:.1f} frames per second")
            print(f"  frame        {frame['median']:8.1f} ms median ({frame['min']:.1f} min, {frame['max']:.1f} max)")
            for stage, value in loop["stages_ms"].items():
                print(f"  {stage:<12} {value:8.1f} ms (median)")
        return 0
    result = bench_describe(args.scene, args.model, 5 if args.repeat is None else args.repeat, _options(args))
    if args.json:
        json.dump(result, sys.stdout)
        sys.stdout.write("\n")
    else:
        print(f"{result['points']} points, {result['repeat']} runs")
        for stage, value in result["stages_ms"].items():
            print(f"  {stage:<12} {value:8.1f} ms (median)")
        total = result["total_ms"]
        print(f"  total        {total['median']:8.1f} ms median ({total['min']:.1f} min, {total['max']:.1f} max)")
    return 0
