"""Re-create scenes/living-room.pcd: the living-room layout rendered as a Kinect v1 frame with colour (seed
0), its finite points on a 1.5 cm voxel grid (one colour per cube), written as an unorganised binary PCD.

    .venv/bin/python scripts/make_bundled_cloud.py
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from qsn3d.perception import synth
from qsn3d.perception.cloud_io import write_pcd
from qsn3d.perception.pipeline import voxel_grid

ROOT = Path(__file__).resolve().parent.parent
LAYOUT = ROOT / "scenes" / "layouts" / "living-room.layout.json"
OUTPUT = ROOT / "scenes" / "living-room.pcd"
VOXEL = 0.015


def main() -> None:
    rendered = synth.render_scene(json.loads(LAYOUT.read_text(encoding="utf-8")), 0)
    finite = np.isfinite(rendered.points).all(axis=1)
    points, _, one = voxel_grid(rendered.points[finite], VOXEL)
    write_pcd(OUTPUT, points, colours=rendered.colours[finite][one])
    print(f"{OUTPUT}: {len(points)} points with colour")


if __name__ == "__main__":
    main()
