#!/bin/bash
# mvnav-odom on a file literally named "{stem}.mp4" with a {stem} snapshot name: the name is
# substituted once (the stem is not searched again), and the run ends. Prints OK.
# Usage: snapshot_stem.sh ODOM SAMPLE WORK_DIR
set -euo pipefail
odom=$1; sample=$2; d=$3
rm -rf "$d"; mkdir -p "$d"
cp "$sample" "$d/{stem}.mp4"
timeout 60 "$odom" "$d/{stem}.mp4" -o "$d/rows.csv" --snapshot 3 --snapshot-dir "$d" \
  --snapshot-name '{stem}-{frame}.png' 2>/dev/null
[ -s "$d/{stem}-000003.png" ] || { echo "FAIL: no $d/{stem}-000003.png:"; ls "$d"; exit 1; }
echo OK
