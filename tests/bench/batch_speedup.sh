#!/bin/bash
# Batch speed-up: mvnav-odom over N recordings with --jobs 1 and --jobs 2, alternating pairs,
# wall-time medians and their ratio; checks that both give byte-identical per-file rows.
#   tests/bench/batch_speedup.sh BUILD_DIR OUT_DIR [PAIRS] [FILE...]
# Without files: 8 copies of the README sample, each with its truth file.
set -euo pipefail
build=$1; out=$2; pairs=${3:-5}; shift 3 2>/dev/null || shift $#
odom=$build/tools/mvnav-odom
here=$(cd "$(dirname "$0")/../.." && pwd)
rm -rf "$out"; mkdir -p "$out/in"
if [ $# -eq 0 ]; then
  for i in 1 2 3 4 5 6 7 8; do
    cp "$here/examples/data/forward_100cm_brick.mp4" "$out/in/run$i.mp4"
    cp "$here/examples/data/forward_100cm_brick_truth.csv" "$out/in/run${i}_truth.csv"
  done
  set -- "$out"/in/*.mp4
fi
t1=(); t2=()
for p in $(seq "$pairs"); do
  for j in 1 2; do
    s=$(date +%s.%N)
    "$odom" "$@" --jobs $j --output-dir "$out/jobs$j" 2>/dev/null
    e=$(date +%s.%N)
    d=$(awk -v a="$s" -v b="$e" 'BEGIN { printf "%.3f", b - a }')
    if [ $j = 1 ]; then t1+=("$d"); else t2+=("$d"); fi
  done
done
for f in "$out"/jobs1/*; do cmp -s "$f" "$out/jobs2/$(basename "$f")" || { echo "differs: $(basename "$f")" >&2; exit 1; }; done
med() { printf '%s\n' "$@" | sort -n | awk '{ v[NR] = $1 } END { print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2 }'; }
m1=$(med "${t1[@]}"); m2=$(med "${t2[@]}")
echo "files: $#; pairs: $pairs; --jobs 1: ${t1[*]} s (median $m1); --jobs 2: ${t2[*]} s (median $m2)"
awk -v a="$m1" -v b="$m2" 'BEGIN { printf "speed-up --jobs 2 over --jobs 1: %.2fx; per-file rows and summaries identical\n", a / b }'
