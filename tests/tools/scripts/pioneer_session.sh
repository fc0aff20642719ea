#!/bin/bash
# Runs mvnav-pioneer against mvnav-pioneer-sim on a pty and checks the outcome.
# usage: pioneer_session.sh SIM TOOL WORKDIR MODE [sim flags...]
#   MODE drive:V:W:T:X_MM:Y_MM:HEADING_DEG:TOL_MM:TOL_DEG  drive, then check the sim's true pose
#   MODE interrupt:V:T_KILL      Ctrl-C mid-drive: exit 130, STOP received, robot at rest before T*V
#   MODE vanish:V                the sim is killed mid-drive: exit 3, clear error, no hang
#   MODE timeout                 the sim never answers (--silent): exit 3, timeout error within 5 s
#   MODE monitor / info / stop   the subcommand succeeds and prints what it should
set -u
. "$(dirname "${BASH_SOURCE[0]}")/wait_for_pty.sh"
sim=$1; tool=$2; dir=$3; mode=$4; shift 4
mkdir -p "$dir"
rm -f "$dir/pose.csv" "$dir/sim.out" "$dir/sim.err" "$dir/tool.out" "$dir/tool.err"
fail() { echo "FAIL: $*"; echo "--- sim stderr"; cat "$dir/sim.err"; echo "--- tool stdout"; cat "$dir/tool.out" 2>/dev/null;
         echo "--- tool stderr"; cat "$dir/tool.err" 2>/dev/null; kill "$simpid" 2>/dev/null; exit 1; }

"$sim" --exit-after-close --max-seconds 30 --pose-out "$dir/pose.csv" "$@" >"$dir/sim.out" 2>"$dir/sim.err" &
simpid=$!
dev=$(wait_for_pty_path "$dir/sim.out" "$simpid") || fail "$dev"
[ -c "$dev" ] || fail "the simulator printed '$dev', not a character device"

field() {  # field NAME -> value from the pose CSV
  awk -F, -v name="$1" 'NR==1 { for (i = 1; i <= NF; i++) col[$i] = i } NR==2 { print $col[name] }' "$dir/pose.csv"
}
near() {  # near VALUE EXPECTED TOL
  awk -v v="$1" -v e="$2" -v t="$3" 'BEGIN { d = v - e; if (d < 0) d = -d; exit !(d <= t) }'
}
finish_sim() {
  for _ in $(seq 150); do kill -0 "$simpid" 2>/dev/null || break; sleep 0.02; done
  kill -TERM "$simpid" 2>/dev/null; wait "$simpid"
  [ -s "$dir/pose.csv" ] || fail "the simulator wrote no pose file"
}

IFS=: read -r kind a b c d e f g h <<<"$mode"
case "$kind" in
  drive)
    "$tool" -q --port "$dev" drive --vel-mm-s "$a" --rvel-deg-s "$b" --seconds "$c" >"$dir/tool.out" 2>"$dir/tool.err"
    rc=$?; [ $rc -eq 0 ] || fail "drive exited $rc"
    grep -q "^drove" "$dir/tool.out" || fail "no drive summary"
    finish_sim
    x=$(field true_x_mm); y=$(field true_y_mm); th=$(field true_heading_deg)
    echo "true pose: x_mm=$x y_mm=$y heading_deg=$th (expected $d, $e, $f +- $g mm / $h deg)"
    near "$x" "$d" "$g" || fail "x_mm $x, expected $d +- $g"
    near "$y" "$e" "$g" || fail "y_mm $y, expected $e +- $g"
    near "$th" "$f" "$h" || fail "heading_deg $th, expected $f +- $h"
    [ "$(field sessions_closed)" -ge 1 ] || fail "the session was not closed"
    [ "$(field watchdog_trips)" -eq 0 ] || fail "the watchdog fired during the drive"
    [ "$(field stop_commands)" -ge 1 ] || fail "no STOP reached the robot" ;;
  interrupt)
    "$tool" -q --port "$dev" drive --vel-mm-s "$a" --seconds 20 >"$dir/tool.out" 2>"$dir/tool.err" &
    toolpid=$!
    sleep "$b"; kill -INT "$toolpid"; wait "$toolpid"; rc=$?
    [ $rc -eq 130 ] || fail "interrupted drive exited $rc, expected 130"
    grep -q "interrupted: STOP and CLOSE sent" "$dir/tool.err" || fail "no interruption message"
    finish_sim
    x=$(field true_x_mm)
    [ "$(field stop_commands)" -ge 1 ] || fail "no STOP reached the robot"
    awk -v x="$x" -v lim="$(awk -v v="$a" -v t="$b" 'BEGIN{print v*(t+1)}')" 'BEGIN{exit !(x > 10 && x < lim)}' \
      || fail "x_mm $x: expected motion, stopped well short of 20 s of driving"
    echo "interrupted after ${b} s: robot at rest at x_mm=$x" ;;
  vanish)
    "$tool" -q --port "$dev" drive --vel-mm-s "$a" --seconds 20 >"$dir/tool.out" 2>"$dir/tool.err" &
    toolpid=$!
    sleep 1.5; kill -KILL "$simpid"; wait "$simpid" 2>/dev/null
    for _ in $(seq 250); do kill -0 "$toolpid" 2>/dev/null || break; sleep 0.02; done
    kill -0 "$toolpid" 2>/dev/null && { kill -KILL "$toolpid"; fail "mvnav-pioneer hung after the port vanished"; }
    wait "$toolpid"; rc=$?
    [ $rc -eq 3 ] || fail "exit $rc after the port vanished, expected 3"
    grep -q "mvnav-pioneer: error: .*$dev" "$dir/tool.err" || fail "the error does not name the device"
    cat "$dir/tool.err" ;;
  timeout)
    start=$(date +%s.%N)
    "$tool" --port "$dev" info >"$dir/tool.out" 2>"$dir/tool.err"; rc=$?
    took=$(awk -v s="$start" -v e="$(date +%s.%N)" 'BEGIN{print e - s}')
    kill -TERM "$simpid"; wait "$simpid"
    [ $rc -eq 3 ] || fail "exit $rc for a silent robot, expected 3"
    grep -q "no reply to SYNC0 after 4 tries" "$dir/tool.err" || fail "no clear timeout message"
    awk -v t="$took" 'BEGIN{exit !(t < 5)}' || fail "took $took s to give up"
    echo "gave up after $took s: $(cat "$dir/tool.err")" ;;
  monitor)
    "$tool" --port "$dev" monitor --seconds 1 >"$dir/tool.out" 2>"$dir/tool.err"; rc=$?
    finish_sim
    [ $rc -eq 0 ] || fail "monitor exited $rc"
    head -n1 "$dir/tool.out" | grep -q "^time_s,x_mm,y_mm,heading_deg,vel_mm_s,rotvel_deg_s" || fail "bad CSV header"
    rows=$(($(wc -l <"$dir/tool.out") - 1))
    [ $rows -ge 7 ] || fail "only $rows SIP rows in 1 s"
    echo "$rows SIP rows" ;;
  info)
    "$tool" --port "$dev" info >"$dir/tool.out" 2>"$dir/tool.err"; rc=$?
    finish_sim
    [ $rc -eq 0 ] || fail "info exited $rc"
    grep -q "^name: $a$" "$dir/tool.out" || fail "no name line"
    grep -q "^subclass: $b$" "$dir/tool.out" || fail "no subclass line"
    grep -q "^sip: type=0x32 " "$dir/tool.out" || fail "no decoded SIP"
    cat "$dir/tool.out" ;;
  stop)
    "$tool" --port "$dev" stop >"$dir/tool.out" 2>"$dir/tool.err"; rc=$?
    finish_sim
    [ $rc -eq 0 ] || fail "stop exited $rc"
    grep -q "^stopped$" "$dir/tool.out" || fail "no 'stopped'"
    [ "$(field stop_commands)" -ge 1 ] || fail "no STOP reached the robot" ;;
  *) echo "unknown mode $mode"; exit 2 ;;
esac
echo "OK"
