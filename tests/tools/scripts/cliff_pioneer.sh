#!/bin/bash
# mvnav-cliff --pioneer end to end: the closed loop with the real tools. mvnav-pioneer-sim
# serves a simulated Pioneer on a pty and renders, in real time, what the camera sees from
# the robot's TRUE pose into a FIFO (raw gray8 frames); mvnav-cliff reads the FIFO as a raw
# camera (re-encoding it for its vectors), drives the robot forward over the pty and must
# stop it before the stairwell edge 120 cm ahead. Checked:
#  - mvnav-cliff exits 10 (--stop-on-panic), its last CSV row is PANIC;
#  - the robot received a stop command and came to rest before the edge (the simulator's
#    summary: "crossed the edge: no", camera-to-edge distance at the final stop > 0);
#  - the wheel log (--wheel-log) has one row per frame with the wheel odometry next to the
#    visual one, and the two agree within 6 cm after 40 cm of travel.
# usage: cliff_pioneer.sh SIM CLIFF WORKDIR SPEED_CM_S
set -u
. "$(dirname "${BASH_SOURCE[0]}")/wait_for_pty.sh"
sim=$1; cliff=$2; dir=$3; speed=$4
mkdir -p "$dir"
rm -f "$dir"/frames.fifo "$dir"/sim.out "$dir"/sim.err "$dir"/pose.csv "$dir"/truth.csv "$dir"/cliff.csv \
      "$dir"/cliff.err "$dir"/wheel.csv
fail() { echo "FAIL: $*"; echo "--- sim stderr"; cat "$dir/sim.err"; echo "--- cliff stderr"; cat "$dir/cliff.err" 2>/dev/null
         kill "$simpid" 2>/dev/null; exit 1; }
mkfifo "$dir/frames.fifo" || { echo "FAIL: mkfifo"; exit 1; }
"$sim" --exit-after-close --max-seconds 40 --pose-out "$dir/pose.csv" --render-to "$dir/frames.fifo" \
  --truth "$dir/truth.csv" --surface carpet --edge-distance-cm 120 --edge-kind drop --edge-drop-cm 150 \
  --edge-lower-gain 0.6 --noise-sigma 1.5 --fps 10 --size 320x240 >"$dir/sim.out" 2>"$dir/sim.err" &
simpid=$!
dev=$(wait_for_pty_path "$dir/sim.out" "$simpid") || fail "$dev"
[ -c "$dev" ] || fail "the simulator printed '$dev', not a character device"
"$cliff" "$dir/frames.fifo" --input-format rawvideo --size 320x240 --fps 10 --pixel-format gray \
  --pioneer "$dev" --drive-cm-s "$speed" --stop-on-panic --wheel-log "$dir/wheel.csv" -o "$dir/cliff.csv" \
  2>"$dir/cliff.err"
rc=$?
[ $rc -eq 10 ] || fail "mvnav-cliff exited $rc, expected 10 (stopped at PANIC)"
for _ in $(seq 250); do kill -0 "$simpid" 2>/dev/null || break; sleep 0.02; done
kill -0 "$simpid" 2>/dev/null && { kill -TERM "$simpid"; sleep 0.5; }
wait "$simpid"
tail -n1 "$dir/cliff.csv" | grep -q ',1,PANIC,' || fail "the last CSV row is not PANIC: $(tail -n1 "$dir/cliff.csv")"
stops=$(awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "stop_commands") c = i } NR > 1 { v = $c } END { print v + 0 }' \
        "$dir/pose.csv")
[ "$stops" -ge 1 ] || fail "the robot received no stop command (pose.csv: $(tail -n1 "$dir/pose.csv"))"
summary=$(grep 'crossed the edge' "$dir/sim.err" | tail -n1)
echo "$summary" | grep -q 'crossed the edge: no' || fail "the robot crossed the edge: $summary"
gap=$(echo "$summary" | sed -n 's/.*camera-to-edge \([-0-9.]*\) cm at the final stop.*/\1/p')
[ -n "$gap" ] || fail "no camera-to-edge distance in: $summary"
awk -v g="$gap" 'BEGIN { exit !(g > 0) }' || fail "camera-to-edge distance at the final stop is $gap cm"
[ "$(head -n1 "$dir/wheel.csv")" = "frame,time_s,visual_distance_cm,visual_angle_deg,wheel_x_cm,wheel_y_cm,wheel_yaw_deg,wheel_distance_cm,wheel_vel_cm_s,commanded_forward" ] \
  || fail "bad wheel-log header: $(head -n1 "$dir/wheel.csv")"
rows=$(($(wc -l <"$dir/wheel.csv") - 1)); frames=$(($(wc -l <"$dir/cliff.csv") - 1))
[ "$rows" -eq "$frames" ] || fail "wheel log has $rows rows for $frames frames"
# Before the edge reaches the evaluated area (the first row with 40 cm of wheel travel),
# visual and wheel travel agree within 6 cm (the SIPs lag the camera by up to 100 ms).
read -r vis wheel <<<"$(awk -F, 'NR > 1 && $8 >= 40 { print $3, $8; exit }' "$dir/wheel.csv")"
[ -n "$wheel" ] || fail "the wheel log never reaches 40 cm of travel"
awk -v a="$vis" -v b="$wheel" 'BEGIN { d = a - b; if (d < 0) d = -d; exit !(d <= 6) }' \
  || fail "visual $vis cm vs wheel $wheel cm after 40 cm of travel"
echo "speed $speed cm/s: PANIC after $frames frames; at 40 cm: visual $vis cm, wheel $wheel cm; $summary"
echo OK
