"""Benchmark: a 640x480 synthetic Kinect frame (depth and colour) with four objects and two walls, from the
PCD file to both narratives. Prints per-stage medians, the total (target < 150 ms median), the live loop's
frames per second (``qsn3d bench --frames``), the start-up of whole ``qsn3d`` processes (describe of the frame,
facts and narrate of a scene JSON: wall time, median of 5) and peak memory (< 1 GB).

With ``--baseline DIR`` (a directory holding ``qsn3d/{kb,perception,server}`` of an older commit, e.g. links
into a ``git worktree``), every figure is measured for the older code too, interleaved run by run in the same
process tree, so that both columns see the same machine:

    git worktree add /tmp/base <commit>; ln -s $PWD/.local /tmp/base/.local
    mkdir -p /tmp/basepath/qsn3d; for d in kb perception server; do ln -s /tmp/base/$d /tmp/basepath/qsn3d/$d; done
    .venv/bin/python bench/bench_perception.py --baseline /tmp/basepath

``--this DIR`` measures the code under DIR (laid out the same way) as the new column instead of the working
tree, e.g. a commit without the uncommitted changes of others in a shared tree. Either may also be a checkout
itself (DIR/{kb,perception,server}, e.g. ``--this .`` or ``--baseline /tmp/base``): the bench links its folders
as ``qsn3d/...`` in a temporary directory. Each column's code is checked to be imported from where it was asked.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
LAYOUT = ROOT / "scenes" / "layouts" / "living-room.layout.json"  # four objects, back and left walls
SCENE = ROOT / "scenes" / "living-room.json"


PACKAGES = ("kb", "perception", "server")   # qsn3d.kb, qsn3d.perception, qsn3d.server


def _code_path(directory: str | None, links: Path) -> str | None:
    """What to put on PYTHONPATH for the code under ``directory`` (None: the working tree, as installed):
    ``directory`` itself when it holds ``qsn3d/{kb,perception,server}``; for a checkout (``kb/``, ... at its
    top) ``links``, made a directory of ``qsn3d/...`` links to its folders (None for this repository, which the
    installed package maps already). SystemExit(2) for anything else."""
    if directory is None:
        return None
    path = Path(directory).resolve()        # relative to where the bench was started (its runs cd to ROOT)
    if all((path / "qsn3d" / package).is_dir() for package in PACKAGES):
        return str(path)
    if all((path / package).is_dir() for package in PACKAGES):
        if path == ROOT:
            return None
        (links / "qsn3d").mkdir(parents=True)
        for package in PACKAGES:
            (links / "qsn3d" / package).symlink_to(path / package, target_is_directory=True)
        return str(links)
    print(f"bench_perception: {directory}: neither qsn3d/{{kb,perception,server}} nor kb/, perception/ and "
          f"server/ are there", file=sys.stderr)
    raise SystemExit(2)


def _check_code(path: str | None, directory: str | None) -> None:
    """SystemExit(2) unless the code on ``path`` (PYTHONPATH) is imported from ``directory`` (None: ROOT)."""
    imported = subprocess.run([sys.executable, "-c", "import qsn3d.perception as p; print(p.__path__[0])"],
                              capture_output=True, text=True, env=_environment(path), cwd=ROOT, check=True)
    where = Path(imported.stdout.strip()).resolve()
    top = Path(directory) if directory is not None else ROOT
    expected = (top / "qsn3d" / "perception" if (top / "qsn3d" / "perception").is_dir() else top / "perception")
    if where != expected.resolve():
        print(f"bench_perception: {directory or 'the working tree'}: the code imported is {where}'s",
              file=sys.stderr)
        raise SystemExit(2)


def _environment(baseline: str | None) -> dict[str, str]:
    env = dict(os.environ)
    env.pop("PYTHONPATH", None)
    if baseline:
        env["PYTHONPATH"] = baseline
    return env


def _qsn3d(args: list[str], baseline: str | None) -> tuple[float, str]:
    """Wall seconds of a whole ``qsn3d ARGS`` process, and its stdout."""
    start = time.perf_counter()
    completed = subprocess.run([sys.executable, "-m", "qsn3d.server.cli", *args], capture_output=True, text=True,
                               env=_environment(baseline), cwd=ROOT, check=True)
    return time.perf_counter() - start, completed.stdout


def _median_round(runs: list[dict[str, object]]) -> dict[str, object]:
    """Per stage and for the total, the median over rounds of each round's median."""
    stages = dict.fromkeys(stage for run in runs for stage in run["stages_ms"])  # type: ignore[union-attr]
    return {"points": runs[0]["points"],
            "stages_ms": {stage: statistics.median(run["stages_ms"].get(stage, 0.0)  # type: ignore[union-attr]
                                                   for run in runs) for stage in stages},
            "total_ms": {"median": statistics.median(run["total_ms"]["median"] for run in runs)}}  # type: ignore[index]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7, help="runs of the frame (default 7)")
    parser.add_argument("--baseline", metavar="DIR", help="also measure the code under DIR/qsn3d (PYTHONPATH)")
    parser.add_argument("--this", metavar="DIR", help="measure the code under DIR/qsn3d as the new column "
                                                       "(default: the working tree)")
    args = parser.parse_args()
    asked = {"this": args.this} | ({"baseline": args.baseline} if args.baseline else {})
    with tempfile.TemporaryDirectory() as directory:
        versions = {name: _code_path(code, Path(directory) / f"{name}-code") for name, code in asked.items()}
        for name, path in versions.items():
            _check_code(path, asked[name])
        frame = Path(directory) / "frame.pcd"
        _qsn3d(["synth", str(LAYOUT), "-o", str(frame)], None)
        rounds: dict[str, list[dict[str, object]]] = {name: [] for name in versions}
        for _ in range(3):  # interleaved rounds: each version sees the same load
            for name, path in versions.items():
                rounds[name].append(json.loads(_qsn3d(["bench", str(frame), "--repeat", str(args.repeat), "--json"],
                                                      path)[1]))
        frames = {name: _median_round(runs) for name, runs in rounds.items()}
        loops = {name: json.loads(_qsn3d(["bench", "--frames", str(frame), "--repeat", "20", "--json"],
                                         versions["this"])[1])
                 for name in ("this",)}  # --frames is new: no baseline
        startup: dict[str, dict[str, list[float]]] = {name: {} for name in versions}
        commands = {"describe": ["describe", str(frame)], "facts": ["facts", str(SCENE)],
                    "narrate": ["narrate", str(SCENE)]}
        for path in versions.values():  # once each first: compiled bytecode, the disk cache
            for command in commands.values():
                _qsn3d(command, path)
        for _ in range(5):
            for label, command in commands.items():
                for name, path in versions.items():  # interleaved: both see the same load
                    startup[name].setdefault(label, []).append(_qsn3d(command, path)[0])
    peak_mb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    names = list(versions)
    print(f"bench_perception: a 640x480 frame, {frames['this']['points']} points, 3 rounds of {args.repeat} runs, "
          f"file to narratives A and B; load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    print(f"  {'stage (median ms)':<22}" + "".join(f"{name:>12}" for name in names))
    stages = dict.fromkeys(stage for name in names for stage in frames[name]["stages_ms"])
    for stage in stages:
        print(f"  {stage:<22}" + "".join(f"{frames[name]['stages_ms'].get(stage, float('nan')):12.1f}"
                                         for name in names))
    print(f"  {'total':<22}" + "".join(f"{frames[name]['total_ms']['median']:12.1f}" for name in names)
          + f"   (target < 150 ms: {'met' if frames['this']['total_ms']['median'] < 150 else 'NOT met'})")
    loop = loops["this"]
    print(f"  live loop (bench --frames, 20 frames): {loop['frames_per_second']:.1f} frames per second, "
          f"{loop['frame_ms']['median']:.1f} ms a frame (median)")
    print(f"  {'start-up (median s)':<22}" + "".join(f"{name:>12}" for name in names))
    for label in commands:
        print(f"  {'qsn3d ' + label:<22}" + "".join(f"{statistics.median(startup[name][label]):12.2f}"
                                                   for name in names))
    print(f"  peak memory  {peak_mb:8.0f} MB (ru_maxrss of a child); limit 1024 MB: "
          f"{'met' if peak_mb < 1024 else 'NOT met'}")
    return 0 if peak_mb < 1024 else 1


if __name__ == "__main__":
    sys.exit(main())
