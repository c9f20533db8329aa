"""Make the annotations of the real captures, tests/fixtures/real/<capture>.json (issue 17, part 5).

The pieces of furniture (and the small things that are not furniture) were chosen by looking at each
capture's colour image — for a cloud, its points projected into an image and coloured by their rgb
(``--render DIR`` writes these pictures, with a pixel grid, and a depth picture) — and a pixel box was
drawn around each. This script turns the boxes into positions: the median of the capture's points (as
``qsn3d`` reads them: :func:`server.capture.read_capture`) that fall in the box and whose range from the
camera lies in the box's range gate (chosen from the box's range histogram, which ``--probe`` prints).

Each fixture is its own source: what was judged by eye (``capture``, ``image``, ``judged``, ``confidence``,
and per item ``what``, ``box``, ``range_gate``, for furniture also ``name``, ``category`` (one of
:data:`KEYS`), ``half_visible``, ``confidence``, and optionally ``parts``, ``fixed``, ``note``) is read from
it, and the rest (``frame``, ``projection``, ``method``, and per item ``id``, ``point``, ``points``) is
computed again. To annotate a new capture, add its projection to :data:`PICTURES`, write a fixture with the
judged fields only, and run this script on it.

    .venv/bin/python scripts/annotate_real.py                 # (re)write all nine files
    .venv/bin/python scripts/annotate_real.py NAME --render /tmp/pictures
    .venv/bin/python scripts/annotate_real.py NAME --probe 160,340,260,470

The evaluator is server/real_evaluation.py (``qsn3d evaluate-real``).
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path
from typing import Any

import numpy as np
from qsn3d.server.capture import read_capture

ROOT = Path(__file__).resolve().parent.parent
REAL = ROOT.parent / "shared" / "reference" / "real"
OUT = ROOT / "tests" / "fixtures" / "real"
KEYS = ("chair", "armchair", "sofa", "table", "desk", "cabinet", "bed", "stool", "bin")

# The picture of each capture: (fx, fy, cx, cy, width, height) of a pinhole projection; None for SUN RGB-D's
# depth2img matrix. An organised 640x480 cloud is shown pixel for pixel instead.
PICTURES: dict[str, tuple[float, float, float, float, int, int] | None] = {
    "pcl_office1_kinect_officechair_desk_bin.pcd": (525, 525, 319.5, 239.5, 640, 480),
    "pcl_kinect_officechair_drawers_bottles_floor.pcd": (525, 525, 319.5, 239.5, 640, 480),
    "doilab_rgbd_chair_table_bin_backpack_optical.pcd": (525, 525, 319.5, 239.5, 640, 480),
    "tum_officechairs_desk_depth.png": (525, 525, 319.5, 239.5, 640, 480),
    "nyu_diningroom_f1_depth.pgm": (518, 519, 325.5, 253.5, 640, 480),
    "nyu_diningroom_f3_depth.pgm": (518, 519, 325.5, 253.5, 640, 480),
    "nyu_diningroom_f5_depth.pgm": (518, 519, 325.5, 253.5, 640, 480),
    "esanet_kinect2_sofa_coffeetable_depth.png": (365.5, 365.5, 256, 212, 512, 424),
    "sunrgbd_000017_bedroom.ply": None,
}
METHOD = (
    "Pieces chosen by looking at the colour image (for a cloud, its points projected into an image and "
    "coloured by their rgb; a depth image's registered colour image); a pixel box drawn around each piece in "
    "that image; 'point' is the median of the capture's points in the box whose range from the camera lies "
    "in 'range_gate' (metres; the gate keeps the piece and drops what is behind or in front, chosen from the "
    "range histogram of the box). It is the median of the VISIBLE surface, so it lies up to half a piece's "
    "depth nearer the camera than the piece's middle."
)


class Capture:
    """A capture's finite points and colours, and where each point falls in its picture."""

    def __init__(self, name: str) -> None:
        self.name = name
        points, colours = read_capture(REAL / name)
        finite = np.isfinite(points).all(axis=1)
        self.organised = len(points) == 640 * 480 and name.endswith(".pcd")
        self.index = np.flatnonzero(finite)
        self.points = points[finite]
        self.colours = None if colours is None else colours[finite]
        self.u, self.v, self.width, self.height = self._project()
        self.range = np.linalg.norm(self.points, axis=1)

    def _project(self) -> tuple[np.ndarray, np.ndarray, int, int]:
        if self.organised:
            return (self.index % 640).astype(float), (self.index // 640).astype(float), 640, 480
        picture = PICTURES[self.name]
        if picture is None:
            matrix = np.asarray(json.loads((REAL / "sunrgbd_000017_bedroom_boxes3d.json").read_text())["depth2img"])
            uvw = self.points @ matrix.T
            with np.errstate(divide="ignore", invalid="ignore"):
                return uvw[:, 0] / uvw[:, 2], uvw[:, 1] / uvw[:, 2], 730, 530
        fx, fy, cx, cy, width, height = picture
        z = self.points[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            return fx * self.points[:, 0] / z + cx, fy * self.points[:, 1] / z + cy, width, height

    def projection(self) -> dict[str, Any]:
        if self.organised:
            return {"kind": "organised", "width": 640, "height": 480}
        picture = PICTURES[self.name]
        if picture is None:
            matrix = json.loads((REAL / "sunrgbd_000017_bedroom_boxes3d.json").read_text())["depth2img"]
            return {"kind": "sunrgbd_depth2img", "matrix": np.round(matrix, 6).tolist(), "width": 730, "height": 530}
        fx, fy, cx, cy, width, height = picture
        return {"kind": "pinhole", "fx": fx, "fy": fy, "cx": cx, "cy": cy, "width": width, "height": height}

    def in_box(self, box: list[float], gate: list[float] | None = None) -> np.ndarray:
        u0, v0, u1, v1 = box
        inside = (self.u >= u0) & (self.u <= u1) & (self.v >= v0) & (self.v <= v1)
        if gate is not None:
            inside &= (self.range >= gate[0]) & (self.range <= gate[1])
        return np.flatnonzero(inside)

    def locate(self, item: dict[str, Any], ident: str | None) -> dict[str, Any]:
        chosen = self.in_box(item["box"], item["range_gate"])
        if len(chosen) < 20:
            raise SystemExit(f"{self.name}: {item['what']}: only {len(chosen)} points in its box and gate")
        located = {
            **({"id": ident} if ident else {}),
            **item,
            "point": np.round(np.median(self.points[chosen], axis=0), 3).tolist(),
            "points": int(len(chosen)),
        }
        if "parts" in item:
            located["parts"] = [self.locate(part, None) for part in item["parts"]]
        return located

    def render(self, directory: Path, step: int = 40) -> None:
        from matplotlib import colormaps
        from PIL import Image, ImageDraw

        u, v = np.round(self.u), np.round(self.v)
        ok = np.isfinite(u) & np.isfinite(v) & (u >= 0) & (u < self.width) & (v >= 0) & (v < self.height)
        order = np.flatnonzero(ok)[np.argsort(-self.range[ok])]  # far first: the nearest point wins a pixel
        ui, vi = u[order].astype(int), v[order].astype(int)
        rgb = np.zeros((self.height, self.width, 3), np.uint8)
        rgb[vi, ui] = self.colours[order] if self.colours is not None else 128
        depth = np.zeros((self.height, self.width, 3), np.uint8)
        near, far = np.percentile(self.range[ok], [1, 98])
        depth[vi, ui] = (
            colormaps["jet"](np.clip((self.range[order] - near) / (far - near), 0, 1))[:, :3] * 255
        ).astype(np.uint8)
        for kind, image in (("rgb", rgb), ("depth", depth)):
            picture = Image.fromarray(image).resize((2 * self.width, 2 * self.height), Image.NEAREST)
            draw = ImageDraw.Draw(picture)
            for x in range(0, self.width, step):
                draw.line([(2 * x, 0), (2 * x, 2 * self.height)], fill=(90, 90, 90))
                draw.text((2 * x + 2, 2), str(x), fill=(255, 255, 0))
            for y in range(0, self.height, step):
                draw.line([(0, 2 * y), (2 * self.width, 2 * y)], fill=(90, 90, 90))
                draw.text((2, 2 * y + 2), str(y), fill=(255, 255, 0))
            picture.save(directory / f"{self.name}.{kind}.png")

    def probe(self, box: list[float]) -> str:
        chosen = self.in_box(box)
        counts, edges = np.histogram(self.range[chosen], bins=np.arange(0, 10.01, 0.25))
        top = ", ".join(
            f"{edges[i]:.2f}-{edges[i] + 0.25:.2f} m: {counts[i]}" for i in np.argsort(-counts)[:6] if counts[i]
        )
        return f"{box}: {len(chosen)} points; ranges {top}"


DERIVED = ("id", "point", "points")  # what write() computes; everything else in a fixture is judged by eye
ITEM_KEYS = {"what", "box", "range_gate", "name", "category", "half_visible", "confidence", "parts", "fixed", "note"}


def judged(item: dict[str, Any], where: str) -> dict[str, Any]:
    """An item of a fixture without what write() derives, checked: a box of four pixel bounds, a range gate of
    two, a category key of :data:`KEYS` for furniture, and its parts judged likewise."""
    kept = {key: value for key, value in item.items() if key not in DERIVED}
    unknown = set(kept) - ITEM_KEYS
    if unknown or not {"what", "box", "range_gate"} <= set(kept):
        raise SystemExit(f"{where}: an item needs what, box and range_gate (unknown keys: {sorted(unknown)})")
    if len(kept["box"]) != 4 or len(kept["range_gate"]) != 2:
        raise SystemExit(f"{where}: {kept['what']}: a box is [u0, v0, u1, v1] and a range gate [near, far]")
    if "category" in kept and kept["category"] not in KEYS:
        raise SystemExit(f"{where}: {kept['what']}: category {kept['category']!r} is not one of {', '.join(KEYS)}")
    if "parts" in kept:
        kept["parts"] = [judged(part, where) for part in kept["parts"]]
    return kept


def write(name: str) -> dict[str, Any]:
    """Recompute the derived fields of ``tests/fixtures/real/<name>.json`` from its judged ones and write it."""
    path = OUT / f"{name}.json"
    if not path.is_file():
        raise SystemExit(f"{path}: no such fixture: write its judged fields first (see the module's docstring)")
    spec = json.loads(path.read_text(encoding="utf-8"))
    capture = Capture(name)
    frame = (
        "the capture's own coordinates as qsn3d reads them (SUN RGB-D upright frame: x right, y forward, z up), metres"
        if name.endswith(".ply")
        else "camera optical frame as qsn3d reads the capture (x right, y down, z forward), metres"
    )
    doc = {
        "capture": name,
        "frame": frame,
        "image": spec["image"],
        "projection": capture.projection(),
        "method": METHOD,
        "judged": spec["judged"],
        "confidence": spec["confidence"],
        "furniture": [capture.locate(judged(item, name), f"f{i}") for i, item in enumerate(spec["furniture"])],
        "not_furniture": [
            capture.locate(judged(item, name), f"n{i}") for i, item in enumerate(spec.get("not_furniture", []))
        ],
    }
    text = json.dumps(doc, indent=1, ensure_ascii=False)
    # Number lists on one line.
    text = re.sub(
        r"\[\s+([-0-9.e,\s]+?)\s+\]", lambda m: "[" + ", ".join(x.strip() for x in m.group(1).split(",")) + "]", text
    )
    path.write_text(text + "\n", encoding="utf-8")
    return doc


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*", metavar="CAPTURE", help="captures (default: all annotated)")
    parser.add_argument("--render", metavar="DIR", help="write the pictures to DIR instead of the annotations")
    parser.add_argument(
        "--probe",
        metavar="U0,V0,U1,V1",
        action="append",
        help="print the range histogram of the capture's points in this box (repeatable)",
    )
    args = parser.parse_args(argv)
    names = args.names or list(PICTURES)
    for name in names:
        if name not in PICTURES:
            print(f"{name}: not one of the annotated captures", file=sys.stderr)
            return 2
    for name in names:
        if args.render or args.probe:
            capture = Capture(name)
            if args.render:
                Path(args.render).mkdir(parents=True, exist_ok=True)
                capture.render(Path(args.render))
            for box in args.probe or []:
                print(name, capture.probe([float(v) for v in box.split(",")]))
        else:
            doc = write(name)
            print(f"{name}: {len(doc['furniture'])} pieces of furniture, {len(doc['not_furniture'])} other things")
    return 0


if __name__ == "__main__":
    sys.exit(main())
