"""Benchmark: a 640x480 synthetic Kinect frame (depth and colour) with four objects and two walls, from the
PCD file to both narratives. Prints per-stage medians, the total (target < 150 ms median) and peak memory (< 1 GB)."""

from __future__ import annotations

import json
import resource
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from qsn3d.perception import synth  # noqa: E402
from qsn3d.perception.cloud_io import write_pcd  # noqa: E402
from qsn3d.server.perception_cli import bench_describe  # noqa: E402

LAYOUT = ROOT / "scenes" / "layouts" / "living-room.layout.json"  # four objects, back and left walls


def main(repeat: int = 7) -> int:
    with tempfile.TemporaryDirectory() as directory:
        frame = Path(directory) / "frame.pcd"
        rendered = synth.render_scene(json.loads(LAYOUT.read_text()), 0)
        write_pcd(frame, rendered.points, width=synth.WIDTH, height=synth.HEIGHT, colours=rendered.colours)
        result = bench_describe(str(frame), repeat=repeat)
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"bench_perception: {result['points']} points, {repeat} runs, file to narratives A and B")
    for stage, value in result["stages_ms"].items():
        print(f"  {stage:<12} {value:8.1f} ms")
    total = result["total_ms"]
    print(f"  total        {total['median']:8.1f} ms median (min {total['min']:.1f}, max {total['max']:.1f}); "
          f"target < 150 ms: {'met' if total['median'] < 150 else 'NOT met'}")
    print(f"  peak memory  {peak_mb:8.0f} MB (ru_maxrss); limit 1024 MB: {'met' if peak_mb < 1024 else 'NOT met'}")
    return 0 if peak_mb < 1024 else 1


if __name__ == "__main__":
    sys.exit(main(int(sys.argv[1]) if len(sys.argv) > 1 else 7))
