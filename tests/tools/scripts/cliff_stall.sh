#!/bin/bash
# mvnav-cliff --pioneer when the camera stalls: the closed loop of cliff_pioneer.sh on a
# flat floor without an edge, the robot driven at 25 cm/s, frames rendered at 10 fps into a
# FIFO (raw gray8, stamped on arrival by mvnav-cliff).
#   MODE stall   the simulator's camera delivers nothing for 1 s, 3 s into the run
#                (--camera-stall 3,1): PANIC (frame gap) while the stall lasts, within
#                0.3 s of its start (the time the first missing frame was due), measured on
#                mvnav-cliff's arrival stamps; the robot receives a stop; exit 10.
#   MODE steady  the same stream without the stall: no PANIC in 6 s; then SIGTERM ends it
#                within 1 s (exit 143) with the robot stopped.
# usage: cliff_stall.sh SIM CLIFF WORKDIR MODE
set -u
sim=$1; cliff=$2; dir=$3; mode=$4
mkdir -p "$dir"
rm -f "$dir"/frames.fifo "$dir"/sim.out "$dir"/sim.err "$dir"/pose.csv "$dir"/truth.csv "$dir"/cliff.csv "$dir"/cliff.err
fail() { echo "FAIL: $*"; echo "--- sim stderr"; cat "$dir/sim.err"; echo "--- cliff stderr"; cat "$dir/cliff.err" 2>/dev/null
         echo "--- cliff csv (tail)"; tail -n 20 "$dir/cliff.csv" 2>/dev/null; kill "$simpid" 2>/dev/null; exit 1; }
now_ms() { echo $(($(date +%s%N) / 1000000)); }
mkfifo "$dir/frames.fifo" || { echo "FAIL: mkfifo"; exit 1; }
stall=()
[ "$mode" = stall ] && stall=(--camera-stall 3,1)
"$sim" --exit-after-close --max-seconds 40 --pose-out "$dir/pose.csv" --render-to "$dir/frames.fifo" \
  --truth "$dir/truth.csv" --surface carpet --noise-sigma 1.5 --fps 10 --size 320x240 "${stall[@]}" \
  >"$dir/sim.out" 2>"$dir/sim.err" &
simpid=$!
for _ in $(seq 300); do [ -s "$dir/sim.out" ] && break; sleep 0.02; done
dev=$(head -n1 "$dir/sim.out")
[ -c "$dev" ] || fail "the simulator printed '$dev', not a character device"
finish_sim() {
  for _ in $(seq 250); do kill -0 "$simpid" 2>/dev/null || break; sleep 0.02; done
  kill -0 "$simpid" 2>/dev/null && { kill -TERM "$simpid"; sleep 0.5; }
  wait "$simpid"
  stops=$(awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "stop_commands") c = i } NR > 1 { v = $c } END { print v + 0 }' \
          "$dir/pose.csv")
  [ "$stops" -ge 1 ] || fail "the robot received no stop command (pose.csv: $(tail -n1 "$dir/pose.csv"))"
}
args=("$dir/frames.fifo" --input-format rawvideo --size 320x240 --fps 10 --pixel-format gray --pioneer "$dev"
      --drive-cm-s 25 --stop-on-panic -o "$dir/cliff.csv")

case "$mode" in
  stall)
    "$cliff" "${args[@]}" 2>"$dir/cliff.err"
    rc=$?
    [ $rc -eq 10 ] || fail "mvnav-cliff exited $rc, expected 10 (stopped at PANIC)"
    finish_sim
    grep -q 'PANIC at frame [0-9]* (.*, frame gap): stopping' "$dir/cliff.err" || fail "the PANIC is not a frame gap"
    tail -n1 "$dir/cliff.csv" | grep -q ',STALL,.*,1,PANIC,' || fail "the last row is not a STALL PANIC"
    # No PANIC before the stall; the STALL row comes within 0.3 s of the first missing frame's
    # due time (last arrival + one period), on mvnav-cliff's own arrival clock.
    read -r before last stalled <<<"$(awk -F, 'NR > 1 && $3 != "STALL" { if ($6 == 1) p++; t = $2 }
                                         NR > 1 && $3 == "STALL" { print p + 0, t, $2; exit }' "$dir/cliff.csv")"
    [ -n "$stalled" ] || fail "no STALL row"
    [ "$before" -eq 0 ] || fail "$before PANIC rows before the stall"
    latency=$(awk -v a="$last" -v b="$stalled" 'BEGIN { printf "%.3f", b - (a + 0.1) }')
    awk -v l="$latency" 'BEGIN { exit !(l >= 0 && l <= 0.3) }' \
      || fail "PANIC $latency s after the stall's start (last frame at $last s, STALL row at $stalled s)"
    # The robot was driving at speed when the camera stalled (the truth's first withheld frame).
    vel=$(awk -F, 'NR > 1 && $9 == 1 { seen = 1 } NR > 1 && seen && $9 == 0 { print $8; exit }' "$dir/truth.csv")
    awk -v v="$vel" 'BEGIN { exit !(v >= 20) }' || fail "the robot moved at '$vel' cm/s when the camera stalled"
    grep -q 'withheld by --camera-stall' "$dir/sim.err" || fail "the simulator withheld no frame"
    echo "stall at ${last} s + 0.1 s (robot at $vel cm/s): PANIC (frame gap) at ${stalled} s, $latency s after the stall's start" ;;
  steady)
    "$cliff" "${args[@]}" 2>"$dir/cliff.err" &
    pid=$!
    sleep 6
    kill -0 "$pid" 2>/dev/null || fail "mvnav-cliff ended by itself (PANIC?)"
    t0=$(now_ms); kill -TERM "$pid"
    for _ in $(seq 500); do kill -0 "$pid" 2>/dev/null || break; sleep 0.01; done
    t=$(($(now_ms) - t0))
    kill -0 "$pid" 2>/dev/null && { kill -KILL "$pid"; fail "still running 5 s after SIGTERM"; }
    wait "$pid"; rc=$?
    [ $rc -eq 143 ] || fail "mvnav-cliff exited $rc after SIGTERM, expected 143"
    [ "$t" -lt 1000 ] || fail "took $t ms to end after SIGTERM"
    grep -q 'interrupted (SIGTERM): robot stopped' "$dir/cliff.err" || fail "no 'interrupted: robot stopped' message"
    finish_sim
    read -r rows panics span <<<"$(awk -F, 'NR > 1 { n++; if ($6 == 1) p++; t = $2 } END { print n + 0, p + 0, t + 0 }' \
                                   "$dir/cliff.csv")"
    [ "$panics" -eq 0 ] || fail "$panics PANIC rows on a steady stream"
    awk -v s="$span" 'BEGIN { exit !(s >= 3.5) }' || fail "the run covered only $span s ($rows frames)"
    echo "steady: $rows frames over $span s, no PANIC; SIGTERM ended it in $t ms" ;;
  *) fail "unknown mode $mode" ;;
esac
echo OK
