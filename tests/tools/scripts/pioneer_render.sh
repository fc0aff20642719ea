#!/bin/bash
# mvnav-pioneer-sim --render-to: the closed loop's camera, end to end on a pty and a FIFO.
# usage: pioneer_render.sh SIM TOOL WORKDIR
# The sim renders from the robot's true pose into a FIFO; `cat` reads the raw gray8 frames;
# mvnav-pioneer drives the robot 200 mm/s for 2 s over the pty. Checked:
#  - the FIFO carries whole 320x240 frames, as many as the truth CSV says were delivered;
#  - frames of the robot standing still are identical (no sensor noise), frames while it
#    moves differ, and they are not blank;
#  - the truth CSV shows the commanded and true motion: x grows to ~400 mm, the camera-to-
#    edge distance falls by the same amount from 120 cm;
#  - the summary line gives the final pose, the camera-to-edge distance at the final stop
#    and "crossed the edge: no";
#  - a reader that goes away (EPIPE) does not stop the simulator.
set -u
. "$(dirname "${BASH_SOURCE[0]}")/wait_for_pty.sh"
sim=$1; tool=$2; dir=$3
W=320; H=240; FRAME=$((W * H))
mkdir -p "$dir"
rm -f "$dir"/frames.fifo "$dir"/frames.raw "$dir"/truth.csv "$dir"/sim.out "$dir"/sim.err "$dir"/tool.out "$dir"/tool.err
fail() { echo "FAIL: $*"; echo "--- sim stderr"; cat "$dir/sim.err"; echo "--- tool stderr"; cat "$dir/tool.err" 2>/dev/null
         kill "$simpid" "$catpid" 2>/dev/null; exit 1; }
mkfifo "$dir/frames.fifo" || { echo "FAIL: mkfifo"; exit 1; }

"$sim" --exit-after-close --max-seconds 20 --render-to "$dir/frames.fifo" --truth "$dir/truth.csv" \
  --surface carpet --edge-distance-cm 120 --edge-kind drop --edge-drop-cm 150 --fps 10 --size ${W}x${H} \
  >"$dir/sim.out" 2>"$dir/sim.err" &
simpid=$!
cat "$dir/frames.fifo" >"$dir/frames.raw" &
catpid=$!
dev=$(wait_for_pty_path "$dir/sim.out" "$simpid") || fail "$dev"
[ -c "$dev" ] || fail "the simulator printed '$dev', not a character device"
sleep 0.6  # a few frames of the robot standing still
"$tool" -q --port "$dev" drive --vel-mm-s 200 --seconds 2 >"$dir/tool.out" 2>"$dir/tool.err" || fail "drive failed"
for _ in $(seq 250); do kill -0 "$simpid" 2>/dev/null || break; sleep 0.02; done
kill -0 "$simpid" 2>/dev/null && { kill -TERM "$simpid"; fail "the simulator did not exit after the session closed"; }
wait "$simpid"; rc=$?
[ $rc -eq 0 ] || fail "the simulator exited $rc"
wait "$catpid"  # EOF: the simulator closed the FIFO

size=$(stat -c %s "$dir/frames.raw")
[ $((size % FRAME)) -eq 0 ] || fail "the FIFO carried $size bytes: not whole ${W}x${H} frames"
frames=$((size / FRAME))
[ -s "$dir/truth.csv" ] || fail "no truth CSV"
head -n1 "$dir/truth.csv" | grep -q '^frame,time_s,x_cm,y_cm,yaw_deg,edge_dist_cm,cmd_vel_cm_s,true_vel_cm_s,delivered$' \
  || fail "bad truth header: $(head -n1 "$dir/truth.csv")"
delivered=$(awk -F, 'NR > 1 && $9 == 1' "$dir/truth.csv" | wc -l)
rows=$(($(wc -l <"$dir/truth.csv") - 1))
[ "$delivered" -eq "$frames" ] || fail "truth says $delivered frames delivered, the FIFO carried $frames"
[ "$frames" -ge 20 ] || fail "only $frames frames in a run of $rows frame slots"

frame_of() { tail -c +$(($1 * FRAME + 1)) "$dir/frames.raw" | head -c $FRAME; }
# Frame indices (among the delivered ones) of the first two still frames and of two moving ones.
read -r still_a still_b move_a move_b <<<"$(awk -F, 'NR > 1 && $9 == 1 { i++; v[i - 1] = $8 }
  END { s = -1; m = -1; for (k = 0; k < i - 1; k++) { if (s < 0 && v[k] == 0 && v[k + 1] == 0) s = k;
        if (m < 0 && v[k] > 10 && v[k + 1] > 10) m = k } print s, s + 1, m, m + 1 }' "$dir/truth.csv")"
[ "$still_a" -ge 0 ] && [ "$move_a" -ge 0 ] || fail "no still/moving frame pairs (still $still_a, moving $move_a)"
cmp -s <(frame_of "$still_a") <(frame_of "$still_b") || fail "two frames of the robot standing still differ"
cmp -s <(frame_of "$move_a") <(frame_of "$move_b") && fail "two frames of the moving robot are identical"
levels=$(frame_of "$move_a" | od -An -v -tu1 | tr -s ' ' '\n' | awk 'NF { n[$1] = 1 } END { print length(n) }')
[ "$levels" -ge 32 ] || fail "a rendered frame has only $levels grey levels (blank?)"

# The motion in the truth: x from 0 to ~400 mm (200 mm/s for 2 s, symmetric ramps), the edge
# distance down by the same amount, the command 20 cm/s while driving.
read -r x0 x1 e0 e1 vmax <<<"$(awk -F, 'NR == 2 { x0 = $3; e0 = $6 } NR > 1 { x1 = $3; e1 = $6; if ($7 > v) v = $7 }
  END { print x0, x1, e0, e1, v }' "$dir/truth.csv")"
echo "frames: $frames delivered of $rows; x_cm $x0 -> $x1; edge_dist_cm $e0 -> $e1; max commanded $vmax cm/s"
awk -v a="$x0" -v b="$x1" 'BEGIN { exit !(a == 0 && b > 36 && b < 44) }' || fail "x_cm $x0 -> $x1, expected 0 -> 40 +- 4"
awk -v a="$e0" -v b="$e1" -v x="$x1" 'BEGIN { d = a - b - x; exit !(a == 120 && d < 0.01 && d > -0.01) }' \
  || fail "edge_dist_cm $e0 -> $e1 does not fall by the distance driven ($x1 cm)"
awk -v v="$vmax" 'BEGIN { exit !(v == 20) }' || fail "max commanded velocity $vmax cm/s, expected 20"
grep -Eq "render: $frames frames written, [0-9]+ not delivered; final pose x_cm=[0-9.]+ y_cm=-?0\.0 yaw_deg=-?0\.00 \(at rest\), camera-to-edge [0-9.]+ cm at the final stop, crossed the edge: no" \
  "$dir/sim.err" || fail "no or wrong summary line"
grep "render:" "$dir/sim.err"

# A reader that leaves early: the simulator keeps serving the robot and exits cleanly.
rm -f "$dir/truth.csv"
"$sim" --max-seconds 2 --render-to "$dir/frames.fifo" --truth "$dir/truth.csv" --surface tiles \
  >"$dir/sim.out" 2>"$dir/sim.err" &
simpid=$!
head -c $((3 * FRAME)) "$dir/frames.fifo" >/dev/null
wait "$simpid"; rc=$?
[ $rc -eq 0 ] || fail "with a reader that left, the simulator exited $rc"
grep -q "output closed" "$dir/sim.err" || fail "the summary does not say the output was closed"
[ -s "$dir/truth.csv" ] || fail "no truth CSV after the reader left"
echo "OK"
