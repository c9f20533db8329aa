"""Why a taught model says what it says of a capture's clusters (issue 16's diagnosis).

For each cluster of ``CAPTURE`` perceived with ``MODEL``: its centre, size (the measures the size ranges are
read against), points, the model's most probable candidates (each marked ``*`` when the cluster's size fits
the category's learnt range, ``-`` when not, ``?`` when the category has no range), the fallback stage's
first candidates, and what was chosen and why. Then the learnt size ranges of the taught categories.

Usage::

    .venv/bin/python scripts/diagnose_teaching.py MODEL CAPTURE [--top 5]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any


def fits(size: dict[str, float], ranges: dict[str, list[float]] | None) -> str:
    """``*`` when every measure of ``size`` lies in ``ranges``, ``-`` (with the first that does not) when one
    does not, ``?`` without ranges."""
    if not ranges:
        return "?"
    for measure, (low, high) in ranges.items():
        value = size.get(measure)
        if value is not None and not low <= value <= high:
            return f"-({measure} {value:.2f} not in {low:.2f}-{high:.2f})"
    return "*"


def diagnose(model_path: str, capture: str, top: int = 5) -> list[dict[str, Any]]:
    from qsn3d.perception.capture import load_model
    from qsn3d.server.capture import choose, perceive_file

    model = load_model(model_path)
    perceived = perceive_file(capture, model_path, details=True)
    choices = choose(perceived.readings, model.threshold, model)
    info = getattr(model, "category_info", None) or {}
    rows = []
    for number, (reading, choice) in enumerate(zip(perceived.readings, choices, strict=True)):
        rows.append({"n": number, "centre": [round(v, 2) for v in reading.centre],
                     "size": {k: round(v, 2) for k, v in reading.size.items()}, "points": reading.points,
                     "candidates": [(c, round(p, 3), fits(reading.size, (info.get(c) or {}).get("size")))
                                    for c, p in reading.candidates[:top]],
                     "fallback": [(c, round(p, 3)) for c, p in reading.fallback_candidates[:3]],
                     "choice": choice})
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("model")
    parser.add_argument("capture")
    parser.add_argument("--top", type=int, default=5)
    args = parser.parse_args(argv)
    for path in (args.model, args.capture):
        if not Path(path).exists():
            print(f"diagnose_teaching: {path}: no such file", file=sys.stderr)
            return 2
    for row in diagnose(args.model, args.capture, args.top):
        size = ", ".join(f"{k} {v:.2f}" for k, v in row["size"].items())
        print(f"cluster {row['n']}: centre {row['centre']}, {row['points']} points, {size}")
        print("  candidates: " + "; ".join(f"{c} {p:.3f} {f}" for c, p, f in row["candidates"]))
        if row["fallback"]:
            print("  fallback:   " + "; ".join(f"{c} {p:.3f}" for c, p in row["fallback"]))
        category, confidence, reason = row["choice"]
        print(f"  chosen: {category} ({confidence:.2f})" + (f", reason: {reason}" if reason else ""))
    from qsn3d.perception.capture import load_model

    model = load_model(args.model)
    for name, entry in sorted((getattr(model, "category_info", None) or {}).items()):
        if "noun" in entry:  # a taught category
            print(f"range {name}: " + ", ".join(f"{k} {lo:.2f}-{hi:.2f}" for k, (lo, hi) in
                                                 sorted((entry.get("size") or {}).items())))
    return 0


if __name__ == "__main__":
    sys.exit(main())
