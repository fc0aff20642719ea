#!/bin/bash
# The default path's wall time next to bare decoding, in alternating pairs: `ffmpeg -threads 1
# -flags2 +export_mvs -i FILE -f null -` then `mvnav-odom FILE`, PAIRS times per file; medians
# and their ratio. Run by hand (needs the ffmpeg command, tests/bench/bench-packages.txt):
#   tests/bench/decode_cost.sh build/tools/mvnav-odom [PAIRS] FILE...
# A long clip: 4,011 frames of one continuous run, e.g. a slow straight run or a fast arc,
#   build/tools/mvnav-sim -q --segment 10,0,400 (or 15,15,400) --fps 10 --surface carpet --frames-dir D
#   ffmpeg -framerate 10 -i D/frame_%05d.png -pix_fmt yuv420p -c:v mpeg4 [-bf 2] mpeg4.mp4 (or -c:v libx264 [-bf 0]);
# or the frames of a foreign_encoders.sh run looped (-stream_loop 65: 4,026 frames from 61, a cut every 61).
set -euo pipefail
odom=$1; shift
pairs=5
if [[ ${1:-} =~ ^[0-9]+$ ]]; then pairs=$1; shift; fi
rows=$(mktemp)
trap 'rm -f "$rows"' EXIT
median() { sort -n | awk '{ v[NR] = $1 } END { print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2 }'; }
for f in "$@"; do
  a=(); b=()
  for _ in $(seq "$pairs"); do
    t0=$(date +%s%N); ffmpeg -v error -threads 1 -flags2 +export_mvs -i "$f" -f null -; t1=$(date +%s%N)
    "$odom" "$f" -o "$rows" 2>/dev/null; t2=$(date +%s%N)  # a regular file: never a device
    a+=($(( (t1 - t0) / 1000000 ))); b+=($(( (t2 - t1) / 1000000 )))
  done
  ma=$(printf '%s\n' "${a[@]}" | median); mb=$(printf '%s\n' "${b[@]}" | median)
  echo "$(basename "$f"): bare decode median ${ma} ms, mvnav-odom median ${mb} ms, ratio $(awk -v a="$ma" -v b="$mb" 'BEGIN { printf "%.2f", b / a }') (ms: ${a[*]} | ${b[*]})"
done
