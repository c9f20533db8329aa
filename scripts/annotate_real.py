"""Make the annotations of the real captures, tests/fixtures/real/<capture>.json (issue 17, part 5).

The pieces of furniture (and the small things that are not furniture) were chosen by looking at each
capture's colour image — for a cloud, its points projected into an image and coloured by their rgb
(``--render DIR`` writes these pictures, with a pixel grid, and a depth picture) — and a pixel box was
drawn around each. This script turns the boxes into positions: the median of the capture's points (as
``qsn3d`` reads them: :func:`server.capture.read_capture`) that fall in the box and whose range from the
camera lies in the box's range gate (chosen from the box's range histogram, which ``--probe`` prints).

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


def piece(
    what: str,
    name: str,
    key: str,
    box: list[float],
    gate: list[float],
    half: bool = True,
    confidence: str = "high",
    note: str | None = None,
    fixed: bool = False,
    parts: list[tuple[str, list[float], list[float]]] | None = None,
) -> dict[str, Any]:
    """A piece of furniture: its description, its category in plain words, its key (:data:`KEYS`)."""
    assert key in KEYS, key
    item: dict[str, Any] = {
        "what": what,
        "name": name,
        "category": key,
        "half_visible": half,
        "box": box,
        "range_gate": gate,
        "confidence": confidence,
    }
    if parts:
        item["parts"] = [{"what": w, "box": b, "range_gate": g} for w, b, g in parts]
    if fixed:
        item["fixed"] = True
    if note:
        item["note"] = note
    return item


def thing(what: str, box: list[float], gate: list[float], note: str | None = None) -> dict[str, Any]:
    """A small thing that is not furniture (a bag, a box, a person, ...)."""
    return {"what": what, "box": box, "range_gate": gate, **({"note": note} if note else {})}


SPECS: dict[str, dict[str, Any]] = {}

SPECS["pcl_office1_kinect_officechair_desk_bin.pcd"] = {
    "image": "the cloud's own rgb, organised 640x480 (pixel = point index)",
    "judged": "office seen from the desk, camera level at ~1.3 m. The office chair (back view, red seat) is clear. "
    "The desk runs along the left wall (top with keyboard and monitor, a white drawer pedestal under its "
    "near end with a green binder, a grey cabinet further back). The two wardrobes on the right are "
    "built-in and reach the ceiling (fixed: not counted as furniture to find, but a report there is not "
    "a report where no furniture stands). The README's small waste-paper bin with a white bag: a white "
    "sliver beside the chair's back, by the far wall ~4.8 m away (not half visible); a narrow black object "
    "~0.45 m tall by the wardrobe, mostly hidden, may be another bin.",
    "confidence": "chair and pedestal high; desk position medium (a long piece, seen end on); bin low",
    "furniture": [
        piece("office chair (back view, red seat)", "office chair", "chair", [160, 340, 260, 470], [2.1, 2.9]),
        piece(
            "desk along the left wall (keyboard, monitor)",
            "desk",
            "desk",
            [20, 330, 135, 395],
            [1.8, 3.7],
            confidence="medium",
        ),
        piece(
            "white drawer pedestal under the desk's near end",
            "drawer pedestal",
            "cabinet",
            [15, 395, 95, 470],
            [1.7, 2.4],
        ),
        piece(
            "grey cabinet under the desk's far end",
            "cabinet",
            "cabinet",
            [95, 350, 135, 470],
            [2.9, 3.8],
            half=False,
            confidence="medium",
            note="a narrow strip seen past the pedestal",
        ),
        piece("built-in wardrobe by the door", "wardrobe", "cabinet", [385, 20, 460, 400], [3.3, 5.0], fixed=True),
        piece("built-in wardrobe on the right", "wardrobe", "cabinet", [500, 100, 600, 400], [2.1, 3.6], fixed=True),
        piece(
            "small waste-paper bin with a white bag, by the far wall behind the chair",
            "waste-paper bin",
            "bin",
            [155, 365, 172, 405],
            [4.5, 5.3],
            half=False,
            confidence="medium",
            note="in the image it is hidden behind the chair's back but for a white sliver; it stands ~4.8 m away",
        ),
        piece(
            "black object by the wardrobe, perhaps a second bin",
            "bin",
            "bin",
            [383, 322, 399, 378],
            [4.4, 5.0],
            half=False,
            confidence="low",
        ),
    ],
    "not_furniture": [
        thing("white fabric bag on the floor", [410, 395, 470, 470], [2.8, 3.6]),
        thing("grey archive box on the floor", [475, 370, 590, 460], [2.2, 3.3]),
    ],
}
SPECS["pcl_kinect_officechair_drawers_bottles_floor.pcd"] = {
    "image": "the cloud's own rgb, organised 640x480 (pixel = point index)",
    "judged": "camera ~0.8 m up looking down at the floor. The office chair (five-star base, column, red seat, back "
    "cut off) is clearly more than half visible; the rolling drawer pedestal on the left shows two "
    "drawers and its side (its top is cut off, more than half visible).",
    "confidence": "high",
    "furniture": [
        piece(
            "office chair (five-star base, seat; backrest cut off)",
            "office chair",
            "chair",
            [145, 15, 325, 205],
            [1.2, 2.2],
        ),
        piece("rolling drawer pedestal", "drawer pedestal", "cabinet", [10, 15, 105, 230], [1.2, 2.0]),
        piece(
            "grey cabinet under the desk, behind the pedestal (its lower edge only)",
            "cabinet",
            "cabinet",
            [95, 15, 160, 70],
            [2.3, 2.7],
            half=False,
            confidence="low",
        ),
    ],
    "not_furniture": [
        thing("six-pack of bottles on the floor", [315, 130, 435, 295], [0.9, 1.5]),
        thing("cardboard boxes by the door", [320, 15, 380, 55], [3.2, 3.7]),
        thing("cloth bag on the right", [580, 120, 610, 200], [1.8, 2.4]),
    ],
}
SPECS["doilab_rgbd_chair_table_bin_backpack_optical.pcd"] = {
    "image": "the cloud's rgb, points projected with fx=fy=525, cx=319.5, cy=239.5 (unorganised cloud)",
    "judged": "camera ~0.9 m up, pitched down. The white cantilever chair fills the middle. A wooden table on the left "
    "(legs, rails and the edge of its top: more than half visible). On the right a second wooden table is "
    "mostly hidden under a draped jacket and behind the bin (not half visible). The white bin is whole.",
    "confidence": "chair, bin high; left table medium (its top is cut off by the image); right table low",
    "furniture": [
        piece("cantilever chair (plastic, Tip-Ton-like)", "chair", "chair", [145, 60, 400, 450], [0.9, 1.9]),
        piece("wooden table on the left", "table", "table", [40, 35, 195, 210], [2.1, 3.2], confidence="medium"),
        piece("white rubbish bin with a blue label", "rubbish bin", "bin", [415, 160, 465, 255], [1.9, 2.6]),
        piece(
            "wooden table on the right under the draped jacket",
            "table",
            "table",
            [460, 150, 590, 250],
            [1.8, 2.6],
            half=False,
            confidence="low",
        ),
    ],
    "not_furniture": [
        thing("black backpack on the floor", [400, 235, 550, 335], [1.4, 2.1]),
        thing("person in the background", [415, 35, 520, 135], [2.2, 3.2]),
        thing("draped jacket", [480, 80, 590, 180], [0.4, 1.2]),
    ],
}
SPECS["tum_officechairs_desk_depth.png"] = {
    "image": "tum_officechairs_desk_color.png (registered to the depth image)",
    "judged": "camera ~1.7 m up, pitched down. Two desks side by side (a partition and a white board behind them), "
    "a purple office armchair on castors in front of the left desk, a yellow swivel work chair at the "
    "right desk. All four are more than half visible.",
    "confidence": "chairs high; desks medium (long pieces: the box median is where their visible surfaces are)",
    "furniture": [
        piece("purple office chair with arms, on castors", "office chair", "chair", [10, 250, 240, 470], [1.4, 2.6]),
        piece("yellow swivel work chair", "office chair", "chair", [370, 230, 530, 445], [1.8, 2.8]),
        piece("left desk", "desk", "desk", [30, 195, 318, 260], [1.8, 2.7], confidence="medium"),
        piece("right desk", "desk", "desk", [318, 175, 605, 375], [1.8, 3.3], confidence="medium"),
    ],
    "not_furniture": [
        thing("globe on the white board", [55, 10, 160, 105], [2.5, 4.0]),
        thing("carrier bag on the right desk", [465, 95, 545, 195], [2.3, 3.5]),
        thing("yellow die on the left desk", [125, 195, 170, 245], [1.8, 2.7]),
    ],
}
SPECS["nyu_diningroom_f5_depth.pgm"] = {
    "image": "nyu_diningroom_f5_color.png (depth projected onto it, NYU intrinsics)",
    "judged": "living room, camera ~1.3 m up, pitched down. The wing-back armchair (back view) in the middle; the sofa "
    "on the right; the chest of drawers (a secretary) at the back; the sideboard with a tea set along the "
    "left (its top and front, cut by the image's left and bottom edges: more than half visible); a small "
    "glass-top side table with magazines behind the armchair's right arm (about half). A thin folding "
    "chair stands behind the armchair (mostly hidden) and a wooden dining chair is cut by the right edge "
    "(less than half): not counted.",
    "confidence": "armchair, chest, sideboard high; sofa high (position medium: its depth mixes with the wall); "
    "side table low",
    "furniture": [
        piece("wing-back armchair (back view)", "armchair", "armchair", [300, 100, 490, 350], [2.2, 3.3]),
        piece("sofa", "sofa", "sofa", [455, 130, 635, 265], [3.4, 4.4], confidence="medium"),
        piece("chest of drawers (secretary)", "chest of drawers", "cabinet", [170, 135, 265, 250], [5.1, 6.0]),
        piece(
            "sideboard with a tea set",
            "sideboard",
            "cabinet",
            [5, 225, 225, 475],
            [0.8, 2.3],
            note="a long piece seen end on (from ~1 m to ~2 m away): its near and far halves as parts",
            parts=[("near half", [5, 225, 225, 475], [0.8, 1.4]), ("far half", [5, 225, 225, 475], [1.5, 2.3])],
        ),
        piece(
            "small glass-top side table with magazines",
            "side table",
            "table",
            [470, 195, 520, 275],
            [3.3, 3.8],
            confidence="low",
        ),
        piece(
            "folding chair behind the armchair",
            "folding chair",
            "chair",
            [305, 170, 335, 260],
            [4.2, 4.9],
            half=False,
            confidence="medium",
        ),
        piece(
            "wooden dining chair cut by the right edge",
            "dining chair",
            "chair",
            [570, 140, 635, 420],
            [1.6, 2.6],
            half=False,
            confidence="low",
        ),
    ],
    "not_furniture": [
        thing("floor lamp", [490, 5, 530, 140], [5.2, 6.6]),
        thing("tea set on the sideboard", [20, 200, 110, 260], [1.8, 2.6]),
    ],
}
SPECS["nyu_diningroom_f1_depth.pgm"] = {
    "image": "nyu_diningroom_f1_color.png (depth projected onto it, NYU intrinsics)",
    "judged": "dining room, camera ~1.4 m up. The wooden dining table fills the right half; three slatted dining "
    "chairs on its near side (right, middle, left) are more than half visible; the three on its far side "
    "show only their backs above the table top (less than half). The wing-back armchair stands at the "
    "back on the left, the chest of drawers far back on the left, the china cabinet (hutch) on the right. "
    "The sofa behind the table is mostly hidden; the sideboard is a strip at the left edge.",
    "confidence": "table, near chairs, armchair, china cabinet high; chest medium (7 m away, at the depth limit)",
    "furniture": [
        piece(
            "wooden dining table",
            "dining table",
            "table",
            [240, 205, 635, 470],
            [0.9, 3.2],
            confidence="medium",
            note="a long table: the median of its visible top and legs, and its near and far ends as parts",
            parts=[("near end", [480, 300, 635, 470], [0.9, 1.8]), ("far end", [300, 205, 450, 260], [2.1, 3.0])],
        ),
        piece(
            "slatted dining chair, near side, right (nearest)",
            "dining chair",
            "chair",
            [355, 255, 505, 475],
            [0.9, 1.6],
        ),
        piece("slatted dining chair, near side, middle", "dining chair", "chair", [235, 230, 345, 470], [1.6, 2.9]),
        piece(
            "slatted dining chair, near side, left",
            "dining chair",
            "chair",
            [185, 205, 265, 415],
            [2.2, 3.1],
            confidence="medium",
        ),
        piece(
            "dining chair, far side, left (back above the table)",
            "dining chair",
            "chair",
            [240, 165, 310, 225],
            [3.6, 4.3],
            half=False,
        ),
        piece(
            "dining chair, far side, right (back above the table)",
            "dining chair",
            "chair",
            [415, 165, 480, 225],
            [2.8, 3.5],
            half=False,
        ),
        piece(
            "dining chair at the table's far end (back above the table)",
            "dining chair",
            "chair",
            [505, 170, 605, 250],
            [2.2, 3.0],
            half=False,
        ),
        piece("wing-back armchair", "armchair", "armchair", [118, 140, 210, 290], [4.1, 5.1]),
        piece("sofa behind the table", "sofa", "sofa", [300, 165, 395, 215], [4.6, 5.5], half=False, confidence="low"),
        piece(
            "chest of drawers (secretary)",
            "chest of drawers",
            "cabinet",
            [15, 160, 100, 240],
            [6.6, 7.6],
            confidence="medium",
        ),
        piece("china cabinet (hutch)", "china cabinet", "cabinet", [460, 25, 565, 235], [3.7, 4.7]),
        piece("sideboard at the left edge", "sideboard", "cabinet", [40, 225, 65, 400], [2.7, 3.4], half=False),
    ],
    "not_furniture": [
        thing("floor lamp", [265, 80, 295, 200], [4.0, 7.0]),
    ],
}
SPECS["nyu_diningroom_f3_depth.pgm"] = {
    "image": "nyu_diningroom_f3_color.png (depth projected onto it, NYU intrinsics)",
    "judged": "the same room from near the sideboard: the sideboard with a tea set on the left, the wing-back "
    "armchair (back view) in the middle, the chest of drawers at the back, a slatted dining chair in the "
    "right foreground and another at the table's end behind it (back and seat seen, about half), the sofa "
    "behind them (left arm and back seen between the chairs, about half). The table's corner at the right "
    "edge, the small side table behind the armchair's arm and the folding chair are less than half visible.",
    "confidence": "sideboard, armchair, chest, near chair high; chair behind and sofa low",
    "furniture": [
        piece("sideboard with a tea set", "sideboard", "cabinet", [80, 210, 245, 475], [1.7, 2.4]),
        piece("wing-back armchair (back view)", "armchair", "armchair", [325, 130, 460, 320], [3.1, 4.2]),
        piece("chest of drawers (secretary)", "chest of drawers", "cabinet", [218, 148, 295, 235], [6.0, 6.9]),
        piece("slatted dining chair, right foreground", "dining chair", "chair", [450, 230, 590, 475], [1.0, 1.9]),
        piece(
            "dining chair at the table's end",
            "dining chair",
            "chair",
            [495, 165, 600, 260],
            [2.6, 3.2],
            confidence="low",
        ),
        piece("sofa behind the chairs", "sofa", "sofa", [458, 160, 630, 250], [4.0, 5.0], confidence="low"),
        piece(
            "dining table (corner at the right edge)",
            "dining table",
            "table",
            [500, 250, 635, 400],
            [1.6, 2.4],
            half=False,
        ),
        piece(
            "small side table behind the armchair's arm",
            "side table",
            "table",
            [420, 210, 490, 260],
            [3.3, 4.0],
            half=False,
            confidence="low",
        ),
    ],
    "not_furniture": [
        thing("tea set on the sideboard", [90, 200, 200, 260], [1.8, 2.6]),
    ],
}
SPECS["esanet_kinect2_sofa_coffeetable_depth.png"] = {
    "image": "esanet_kinect2_sofa_coffeetable_color.png (registered to the depth image; "
    "APPROXIMATE Kinect v2 intrinsics)",
    "judged": "a corner sofa against two walls and a small wooden coffee table in front of it, on a carpet; a TV on "
    "the left wall. The corner sofa is one piece; its two wings are given as parts (a report at either "
    "wing is at the sofa).",
    "confidence": "high (positions approximate: the intrinsics are generic)",
    "furniture": [
        piece(
            "corner sofa",
            "sofa",
            "sofa",
            [0, 205, 325, 355],
            [1.8, 3.4],
            parts=[
                ("long wing along the back wall", [150, 205, 325, 350], [1.9, 3.3]),
                ("short wing along the left wall", [0, 220, 150, 345], [1.7, 3.4]),
            ],
        ),
        piece("small wooden coffee table", "coffee table", "table", [40, 275, 180, 395], [1.6, 2.35]),
    ],
    "not_furniture": [
        thing("TV on the left wall", [0, 85, 60, 175], [2.4, 4.2]),
        thing("white cushion on the sofa", [120, 225, 165, 260], [3.0, 3.4]),
    ],
}
SPECS["sunrgbd_000017_bedroom.ply"] = {
    "image": "sunrgbd_000017_bedroom_color.jpg (the cloud projected with the dataset's depth2img matrix; the cloud is "
    "subsampled to 50k points)",
    "judged": "a furniture-store bedroom: the sleigh bed fills the middle, a nightstand with a lamp on its left, a "
    "chest of drawers at the back right (far, ~7.5 m: very few depth points). The dresser with mirror "
    "behind the bed shows only its top drawers and mirror above the footboard (less than half), the "
    "armoire at the left edge is cut by the image, a vanity at the right edge likewise (no depth points: "
    "not listed).",
    "confidence": "bed, nightstand high (they agree with the dataset's boxes within 0.3 m); chest of drawers low",
    "furniture": [
        piece(
            "sleigh bed",
            "bed",
            "bed",
            [180, 148, 640, 515],
            [1.4, 3.2],
            confidence="medium",
            note="median of the visible footboard, side and mattress: nearer the camera than the bed's middle "
            "(dataset box centre x -0.01, y 2.99); a 2.3 m long piece, so its headboard and footboard "
            "are given as parts",
            parts=[("headboard", [180, 148, 400, 230], [3.3, 4.4]), ("footboard", [290, 230, 640, 515], [1.5, 2.9])],
        ),
        piece("nightstand", "nightstand", "cabinet", [55, 235, 185, 360], [3.2, 3.9]),
        piece(
            "chest of drawers at the back right",
            "chest of drawers",
            "cabinet",
            [590, 150, 690, 230],
            [6.8, 8.2],
            confidence="low",
        ),
        piece("dresser with mirror behind the bed", "dresser", "cabinet", [400, 80, 585, 235], [3.9, 5.4], half=False),
        piece("armoire at the left edge", "wardrobe", "cabinet", [0, 75, 55, 370], [3.0, 3.9], half=False),
    ],
    "not_furniture": [
        thing("table lamp on the nightstand", [75, 115, 150, 240], [3.0, 3.9]),
    ],
}


def write(name: str) -> dict[str, Any]:
    spec = SPECS[name]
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
        "furniture": [capture.locate(item, f"f{i}") for i, item in enumerate(spec["furniture"])],
        "not_furniture": [capture.locate(item, f"n{i}") for i, item in enumerate(spec.get("not_furniture", []))],
    }
    text = json.dumps(doc, indent=1, ensure_ascii=False)
    # Number lists on one line.
    text = re.sub(
        r"\[\s+([-0-9.e,\s]+?)\s+\]", lambda m: "[" + ", ".join(x.strip() for x in m.group(1).split(",")) + "]", text
    )
    (OUT / f"{name}.json").write_text(text + "\n", encoding="utf-8")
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
    names = args.names or list(SPECS)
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
