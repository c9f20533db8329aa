"""Regenerate the README's pictures of scenes/living-room.json in docs/pictures/.

    .venv/bin/python scripts/make_pictures.py

- ``living-room-top.png``: the top view (Figs. 6 and 7 of the paper), vague boundaries shaded;
- ``living-room-camera.png``: the camera view of a synthetic Kinect v1 frame of the scene
  (perception/synth/ ray-casts the scene's furniture; its points are coloured by object);
- ``living-room-boxes.png``: the camera view of the scene JSON alone (each object's box projected),
  which is what ``qsn3d render scenes/living-room.json`` draws.
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from qsn3d.kb.scene_format import load_scene  # noqa: E402
from qsn3d.server.render import render_scene  # noqa: E402

SCENE = ROOT / "scenes" / "living-room.json"
OUT = ROOT / "docs" / "pictures"
SYNTH_SEED = 1


def synthetic_cloud(scene: dict) -> dict:
    """A Kinect frame of the scene's furniture: points in the camera frame, labels by object."""
    from qsn3d.perception import synth

    frame = synth.render_scene(synth.layout_from_scene(scene, walls=True), seed=SYNTH_SEED)
    return {"points": frame.points, "labels": frame.labels}


def main() -> int:
    scene = load_scene(SCENE)
    OUT.mkdir(parents=True, exist_ok=True)
    written = [
        render_scene(scene, OUT / "living-room-top.png", view="top", vague=True),
        render_scene(scene, OUT / "living-room-camera.png", view="camera", cloud=synthetic_cloud(scene)),
        render_scene(scene, OUT / "living-room-boxes.png", view="camera"),
    ]
    for path in written:
        print(path.relative_to(ROOT))
    return 0


if __name__ == "__main__":
    sys.exit(main())
