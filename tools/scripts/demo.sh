#!/usr/bin/env bash
# The main job: install what is missing, build, then run mvnav-odom on the sample run
# shipped in examples/data (forward 100 cm at 15 cm/s on a brick floor, simulated).
set -euo pipefail
here=$(cd "$(dirname "$0")/../.." && pwd)
"$here/tools/scripts/deps.sh"
"$here/tools/scripts/build.sh"
sample="$here/examples/data/forward_100cm_brick.mp4"
"$here/build/tools/mvnav-odom" "$sample" "$@"
