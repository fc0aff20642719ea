#!/usr/bin/env bash
# Regenerates the sample run in examples/data (deterministic: fixed seed):
# the thesis robot drives 100 cm forward at 15 cm/s over the brick floor, 10 fps, mpeg4.
set -euo pipefail
here=$(cd "$(dirname "$0")/../.." && pwd)
sim="${MVNAV_SIM:-$here/build/tools/mvnav-sim}"
[ -x "$sim" ] || "$here/tools/scripts/build.sh"
"$sim" --segment 15,0,6.666667 --texture "$here/examples/data/brick.png" --texel-cm 0.3 \
       --noise-sigma 1.5 --seed 7 --codec mpeg4 \
       --output "$here/examples/data/forward_100cm_brick.mp4" \
       --truth "$here/examples/data/forward_100cm_brick_truth.csv"
