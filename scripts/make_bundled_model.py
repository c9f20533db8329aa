"""Re-create models/qsn3d-synthetic.npz, the bundled category model (about 5 minutes on two cores):

1. 150 single-object views per category (``qsn3d render-views DIR --per-category 150``, seed 20180701);
2. the segmented clusters of 2 x 200 random rooms (seeds 20180701 and 20180702), those that match no
   object labelled "clutter" (``render_scene_views``);
3. ``qsn3d train DIR -o models/qsn3d-synthetic.npz`` (grid-searched C and gamma for each SVC).

Every instance has a seed below 2**31, so ``qsn3d evaluate`` (seeds at or above 2**31) never sees them.

    .venv/bin/python scripts/make_bundled_model.py [DIR]
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

from qsn3d.perception.training import (
    DEFAULT_TRAINING_SEED,
    render_scene_views,
    render_views,
    train_directory,
    training_report,
)

ROOT = Path(__file__).resolve().parent.parent
OUTPUT = ROOT / "models" / "qsn3d-synthetic.npz"
VIEWS_PER_CATEGORY = 150
ROOMS = 200


def main(directory: Path) -> None:
    render_views(directory, VIEWS_PER_CATEGORY, DEFAULT_TRAINING_SEED)
    for seed in (DEFAULT_TRAINING_SEED, DEFAULT_TRAINING_SEED + 1):
        render_scene_views(directory, ROOMS, seed)
    model = train_directory(directory, OUTPUT)
    print(training_report(model))
    print(f"model written to {OUTPUT} ({OUTPUT.stat().st_size // 1024} KiB)")


if __name__ == "__main__":
    if len(sys.argv) > 1:
        main(Path(sys.argv[1]))
    else:
        with tempfile.TemporaryDirectory() as scratch:
            main(Path(scratch))
