#!/bin/bash
# Runs a command, sends it SIGINT once FILE holds at least MIN_BYTES (it is working, not just
# starting: a loaded machine can take seconds to open a stream), waits, and exits with the
# command's exit code. Gives up waiting after 30 s (the SIGINT is sent anyway).
# Usage: interrupt_after_output.sh FILE MIN_BYTES COMMAND [ARGS...]
file=$1; min=$2; shift 2
"$@" &
pid=$!
for _ in $(seq 300); do
  size=$(stat -c %s "$file" 2>/dev/null || echo 0)
  [ "$size" -ge "$min" ] && break
  kill -0 "$pid" 2>/dev/null || break
  sleep 0.1
done
kill -INT "$pid" 2>/dev/null
wait "$pid"
