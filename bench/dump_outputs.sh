#!/bin/bash
# Dump what the perception produces, to check that a speed-up changes nothing (issue 14):
#   bench/dump_outputs.sh CODEPATH OUTDIR [FRAME]
# CODEPATH holds qsn3d/{kb,perception,server} as bench_perception.py's --baseline/--this do ("" for the
# working tree). Writes OUTDIR/NAME.out (stdout and exit code) and NAME.err for `qsn3d describe --format json`
# of FRAME (a 640x480 frame: `qsn3d synth scenes/layouts/living-room.layout.json -o FRAME`; with colour and
# --no-colour), scenes/living-room.pcd and every capture in ../shared/reference/real/ (PCD, PGM, depth PNG,
# PLY), and `qsn3d evaluate --scenes 10 --seed 2 --json`. Compare two dumps with
#   for f in A/*.out; do cmp -s $f B/${f#A/} || echo "differs: $f"; done
# (evaluate.out differs in "seconds" alone when nothing else changed: grep -v '"seconds"' both first).
set -u
code=$1; out=$2; frame=${3:-}
root=$(cd "$(dirname "$0")/.." && pwd)
real=$root/../shared/reference/real
mkdir -p "$out"
cd "$root" || exit 2
run() {
    local name=$1; shift
    PYTHONPATH=$code nice -n 5 .venv/bin/python -m qsn3d.server.cli "$@" > "$out/$name.out" 2> "$out/$name.err"
    echo "rc=$?" >> "$out/$name.out"
}
if [ -n "$frame" ]; then
    run frame describe "$frame" --format json
    run frame_nocolour describe "$frame" --format json --no-colour
fi
run living describe scenes/living-room.pcd --format json
for capture in "$real"/*.pcd "$real"/*.pgm "$real"/*_depth.png "$real"/*.ply; do
    run "$(basename "$capture")" describe "$capture" --format json
done
run evaluate evaluate --scenes 10 --seed 2 --json
