#!/usr/bin/env bash
# mvnav-cliff on a file, twice, while two busy loops load both cores: every decoded frame
# gets one row (frames 0..N-1, N from the simulator's truth file), and both runs give the
# same rows, latency aside.   cliff_repeat.sh CLIFF CLIP TRUTH DIR
set -u
cliff=$1 clip=$2 truth=$3 dir=$4
mkdir -p "$dir"
rm -f "$dir"/run1.csv "$dir"/run2.csv
fail() { echo "FAIL: $*"; kill "${load[@]}" 2>/dev/null; exit 1; }
load=()
for _ in 1 2; do
  bash -c 'while :; do :; done' &
  load+=($!)
done
for run in 1 2; do
  "$cliff" "$clip" -o "$dir/run$run.csv" 2>"$dir/run$run.err" || fail "run $run: exit $?: $(cat "$dir/run$run.err")"
done
kill "${load[@]}" 2>/dev/null
wait 2>/dev/null
frames=$(($(wc -l <"$truth") - 1))
for run in 1 2; do
  rows=$(awk -F, 'NR > 1 { if ($1 != NR - 2) { print "gap at row " NR ": frame " $1; exit 1 } n++ } END { print n + 0 }' \
           "$dir/run$run.csv") || fail "run $run: $rows"
  [ "$rows" -eq "$frames" ] || fail "run $run: $rows rows for the file's $frames frames"
  grep -q ' 0 dropped' "$dir/run$run.err" || fail "run $run dropped frames: $(tail -n1 "$dir/run$run.err")"
done
strip() { awk -F, 'BEGIN { OFS = "," } { NF = NF - 1; print }' "$1"; }
diff <(strip "$dir/run1.csv") <(strip "$dir/run2.csv") >"$dir/diff.txt" || fail "the runs differ: $(head -n 8 "$dir/diff.txt")"
echo "$frames frames, identical rows in both runs under load"
echo OK
