#!/usr/bin/env bash
# Regenerates the README pictures of the bundled sample run with the built mvnav-odom:
#   examples/data/sample_overlay.png  the overlay of frame 40 (grid, the planar fit's inliers and
#                                     outliers, virtual square, vanishing point, motion and distance)
#   examples/data/sample_map.svg      the trajectory map with the simulator's truth
# Usage: tools/scripts/make_readme_pictures.sh   (MVNAV_ODOM=path/to/mvnav-odom to pick a build)
set -euo pipefail
here=$(cd "$(dirname "$0")/../.." && pwd)
odom="${MVNAV_ODOM:-$here/build/tools/mvnav-odom}"
[ -x "$odom" ] || "$here/tools/scripts/build.sh"
data="$here/examples/data"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# The default (planar) method: inliers in the dominant motion's colour, outliers red.
"$odom" "$data/forward_100cm_brick.mp4" -o "$tmp/odom.csv" \
        --snapshot 40 --snapshot-dir "$tmp" --snapshot-name sample_overlay.png \
        --plot "$tmp/sample_map.svg" --truth "$data/forward_100cm_brick_truth.csv"
mv "$tmp/sample_overlay.png" "$data/sample_overlay.png"
mv "$tmp/sample_map.svg" "$data/sample_map.svg"
echo "wrote $data/sample_overlay.png and $data/sample_map.svg"
