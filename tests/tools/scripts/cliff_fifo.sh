#!/bin/bash
# mvnav-cliff on a FIFO: opening is bounded and signals end it at every stage.
# usage: cliff_fifo.sh CLIFF WORKDIR MODE
#   MODE open-timeout     nobody writes: exit 3 after --open-timeout-s, the message names the FIFO
#   MODE open:SIG         SIGTERM/SIGINT while it waits for a writer: exit 128+n within 1 s
#   MODE running:SIG      the same while running, during a silent writer (the pipe stays open)
set -u
cliff=$1; dir=$2; mode=$3
mkdir -p "$dir"
fifo="$dir/nowriter.fifo"
rm -f "$fifo" "$dir/cliff.csv" "$dir/cliff.err"
writerpid=
fail() { echo "FAIL: $*"; echo "--- cliff stderr"; cat "$dir/cliff.err" 2>/dev/null
         [ -n "$writerpid" ] && kill "$writerpid" 2>/dev/null; exit 1; }
mkfifo "$fifo" || { echo "FAIL: mkfifo"; exit 1; }
raw=(--input-format rawvideo --size 320x240 --fps 10 --pixel-format gray -o "$dir/cliff.csv")
now_ms() { echo $(($(date +%s%N) / 1000000)); }
signum() { case "$1" in TERM) echo 15 ;; INT) echo 2 ;; *) echo 0 ;; esac; }

IFS=: read -r kind sig <<<"$mode"
case "$kind" in
  open-timeout)
    t0=$(now_ms)
    "$cliff" "$fifo" "${raw[@]}" --open-timeout-s 1.5 2>"$dir/cliff.err"
    rc=$?; t=$(($(now_ms) - t0))
    [ $rc -eq 3 ] || fail "exited $rc, expected 3"
    grep -q "cannot open '.*nowriter.fifo': nothing arrived within 1.5 s" "$dir/cliff.err" \
      || fail "the message does not name the FIFO and the timeout"
    # Generous upper bound: the machine may be loaded; the old code never returned.
    [ "$t" -ge 1400 ] && [ "$t" -le 8000 ] || fail "gave up after $t ms, expected about 1500"
    echo "unopened FIFO: exit 3 after $t ms" ;;
  open|running)
    if [ "$kind" = running ]; then
      # Ten noise frames at about 10 fps, then silence with the pipe held open.
      ( for _ in $(seq 10); do head -c 76800 /dev/urandom; sleep 0.1; done; exec sleep 60 ) >"$fifo" &
      writerpid=$!
    fi
    "$cliff" "$fifo" "${raw[@]}" --open-timeout-s 60 --stall-timeout-s 60 2>"$dir/cliff.err" &
    pid=$!
    if [ "$kind" = running ]; then
      # Signal once the writer has gone quiet (its frames took ~1 s; the pipe is open).
      sleep 2.5
    else
      sleep 0.5
    fi
    kill -0 "$pid" 2>/dev/null || fail "mvnav-cliff ended before the signal"
    t0=$(now_ms); kill -"$sig" "$pid"
    for _ in $(seq 500); do kill -0 "$pid" 2>/dev/null || break; sleep 0.01; done
    t=$(($(now_ms) - t0))
    kill -0 "$pid" 2>/dev/null && { kill -KILL "$pid"; fail "still running 5 s after SIG$sig"; }
    wait "$pid"; rc=$?
    [ -n "$writerpid" ] && kill "$writerpid" 2>/dev/null
    expect=$((128 + $(signum "$sig")))
    [ $rc -eq $expect ] || fail "exited $rc after SIG$sig, expected $expect"
    grep -q "interrupted (SIG$sig)" "$dir/cliff.err" || fail "no 'interrupted (SIG$sig)' message"
    [ "$t" -lt 1000 ] || fail "took $t ms to end after SIG$sig"
    if [ "$kind" = running ]; then
      rows=$(($(wc -l <"$dir/cliff.csv") - 1))
      [ "$rows" -ge 5 ] || fail "only $rows frames before the signal"
    fi
    echo "$kind: SIG$sig ended it in $t ms, exit $rc" ;;
  *) fail "unknown mode $mode" ;;
esac
echo OK
