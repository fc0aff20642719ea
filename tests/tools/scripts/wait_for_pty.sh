# Sourced by the tests that talk to mvnav-pioneer-sim over its pty.
# wait_for_pty_path OUT PID: prints the first line the simulator (PID) wrote to OUT, its pty
# path, as soon as it is there. Gives up when the simulator exits first, or after
# MVNAV_TEST_PTY_TIMEOUT_S whole seconds (default 60: a sanitizer build needs ~15 s to start);
# then it prints why and returns 1.  Use: dev=$(wait_for_pty_path OUT PID) || fail "$dev"
wait_for_pty_path() {
  local out=$1 pid=$2 limit=${MVNAV_TEST_PTY_TIMEOUT_S:-60}
  case $limit in
    '' | *[!0-9]*) echo "MVNAV_TEST_PTY_TIMEOUT_S='$limit': expected whole seconds"; return 1 ;;
  esac
  # EPOCHREALTIME without its (locale's) decimal point: microseconds.
  local alive end_us=$((${EPOCHREALTIME//[!0-9]/} + limit * 1000000))
  while :; do
    alive=0; kill -0 "$pid" 2>/dev/null && alive=1
    # A whole line (the path and its newline) in the file, checked after the liveness test:
    # a simulator that printed its path and exited still counts.
    if [ -s "$out" ] && [ "$(wc -l <"$out")" -ge 1 ]; then head -n1 "$out"; return 0; fi
    [ $alive -eq 1 ] || { echo "the simulator exited before printing its pty path"; return 1; }
    [ "${EPOCHREALTIME//[!0-9]/}" -lt $end_us ] || { echo "no pty path from the simulator within $limit s (MVNAV_TEST_PTY_TIMEOUT_S)"; return 1; }
    sleep 0.05
  done
}
