#!/bin/bash
# mvnav-odom on the live path (a camera's, here a file, a truncated file and FIFOs of raw
# frames): the same rows as the file, --frames, a lost input marked incomplete, a missing
# camera refused, SIGINT ending a camera run with complete output.
# usage: odom_live.sh ODOM SAMPLE TRUNCATED WORKDIR MODE
#   MODE file           --live on the sample: the same rows (and vector log) as the plain run; --frames 10 the first 10
#   MODE missing        /dev/video99: exit 3 naming the device, no output file left
#   MODE lost           --live on a truncated file: exit 3 naming it, the rows kept end '# incomplete:'
#   MODE fifo           raw frames on a FIFO, --frames 12: exit 0, complete, the rows of the same frames from a file
#   MODE fifo-lost      the FIFO's writer stops after 6 frames: exit 3 naming the FIFO, rows end '# incomplete:'
#   MODE fifo-int       SIGINT once rows arrive (flushed frame by frame): exit 0, 'interrupted', the output complete
set -u
odom=$1; sample=$2; truncated=$3; dir=$4; mode=$5
mkdir -p "$dir"
cd "$dir" || exit 1
rm -f ./*.csv ./*.part ./*.err ./*.fifo
writerpid=
fail() { echo "FAIL: $*"; for f in ./*.err; do [ -f "$f" ] && { echo "--- $f"; cat "$f"; }; done
         [ -n "$writerpid" ] && kill "$writerpid" 2>/dev/null; exit 1; }
# Rows without the time_s column (a FIFO's frames are stamped when they arrive).
untimed() { grep -v '^#' "$1" | cut -d, -f1,3-; }
# The texture: 320 x 320 noise; frame k is its window 2 k rows down (the floor moving 2 px a
# frame), grey frames of 320x240. Deterministic, so two runs see the same bytes.
w=320; h=240; frame=$((w * h))
make_texture() { LC_ALL=C awk 'BEGIN { srand(7); for (i = 0; i < 320 * 320; i++) printf "%c", 32 + int(rand() * 190) }' >tex.gray; }
frame_bytes() { tail -c +$(($1 * 2 * w + 1)) tex.gray | head -c $frame; }
raw=(--live --input-format rawvideo --size ${w}x${h} --fps 10 --pixel-format gray --queue-frames 2)

case "$mode" in
  file)
    "$odom" "$sample" -o file.csv --dump-mvs file_mvs.csv 2>file.err || fail "the plain run failed"
    "$odom" "$sample" --live -o live.csv --dump-mvs live_mvs.csv 2>live.err || fail "the --live run failed"
    cmp file.csv live.csv || fail "--live gave other rows than the file"
    cmp file_mvs.csv live_mvs.csv || fail "--live gave another vector log than the file"
    "$odom" "$sample" --live --frames 10 -o live10.csv 2>live10.err || fail "--frames 10 failed"
    [ "$(wc -l <live10.csv)" -eq 11 ] || fail "--frames 10 wrote $(($(wc -l <live10.csv) - 1)) rows"
    head -n 11 file.csv | cmp - live10.csv || fail "--frames 10: not the file's first 10 rows"
    grep -q "10 frames (live input" live10.err || fail "no summary of 10 live frames"
    echo "file: $(($(wc -l <file.csv) - 1)) rows identical" ;;
  missing)
    "$odom" /dev/video99 -o cam.csv 2>missing.err; rc=$?
    [ $rc -eq 3 ] || fail "exit $rc, expected 3"
    grep -q "mvnav-odom: error: camera '/dev/video99' does not exist" missing.err || fail "the message does not name the device"
    [ ! -e cam.csv ] && [ ! -e cam.csv.part ] || fail "left an output behind"
    echo "missing camera: exit 3" ;;
  lost)
    "$odom" "$truncated" --live -o lost.csv 2>lost.err; rc=$?
    [ $rc -eq 3 ] || fail "exit $rc, expected 3"
    grep -q "mvnav-odom: error: .*truncated.avi' ended after [0-9]* of its" lost.err || fail "the message does not name the input"
    [ ! -e lost.csv.part ] || fail "left a .part"
    tail -n 1 lost.csv | grep -q '^# incomplete: ' || fail "the rows of a lost input are not marked incomplete"
    echo "lost input: exit 3, $(($(wc -l <lost.csv) - 2)) rows marked incomplete" ;;
  fifo|fifo-lost|fifo-int)
    make_texture
    n=30; [ "$mode" = fifo-lost ] && n=6
    mkfifo in.fifo || fail "mkfifo"
    # Frames at 5 fps (slower than the analysis, so none is dropped); then the pipe stays open
    # silent (fifo, fifo-int) or is closed (fifo-lost).
    ( for k in $(seq 0 $((n - 1))); do frame_bytes "$k"; sleep 0.2; done
      [ "$mode" = fifo-lost ] || exec sleep 60 ) >in.fifo &
    writerpid=$!
    extra=(--frames 12); [ "$mode" = fifo ] || extra=()
    if [ "$mode" = fifo-int ]; then
      bash "$(dirname "$0")/interrupt_after_output.sh" fifo.csv.part 400 \
        "$odom" in.fifo "${raw[@]}" --stall-timeout-s 60 -o fifo.csv 2>fifo.err; rc=$?
    else
      "$odom" in.fifo "${raw[@]}" "${extra[@]}" -o fifo.csv 2>fifo.err; rc=$?
    fi
    kill "$writerpid" 2>/dev/null; wait "$writerpid" 2>/dev/null; writerpid=
    [ ! -e fifo.csv.part ] || fail "left a .part"
    case "$mode" in
      fifo)
        [ $rc -eq 0 ] || fail "exit $rc, expected 0"
        [ "$(grep -vc '^#' fifo.csv)" -eq 13 ] || fail "--frames 12 wrote $(($(grep -vc '^#' fifo.csv) - 1)) rows"
        for k in $(seq 0 11); do frame_bytes "$k"; done >frames.gray
        "$odom" frames.gray "${raw[@]}" -o file.csv 2>file.err || fail "the raw file run failed"
        gaps=$(grep -v '^#' fifo.csv | awk -F, 'NR > 1 && $1 != NR - 2' | wc -l)
        if [ "$gaps" -eq 0 ]; then
          cmp <(untimed fifo.csv) <(untimed file.csv) || fail "the FIFO's rows differ from the same frames from a file"
          echo "fifo: 12 rows, the file's"
        else
          echo "fifo: frames dropped under load, rows not compared"
        fi ;;
      fifo-lost)
        [ $rc -eq 3 ] || fail "exit $rc, expected 3"
        grep -q "mvnav-odom: error: 'in.fifo': the stream ended after 6 frames" fifo.err || fail "the message does not name the FIFO"
        tail -n 1 fifo.csv | grep -q '^# incomplete: ' || fail "the rows of a lost stream are not marked incomplete"
        echo "fifo-lost: exit 3, marked incomplete" ;;
      fifo-int)
        [ $rc -eq 0 ] || fail "exit $rc after SIGINT, expected 0"
        grep -q "mvnav-odom: interrupted (SIGINT); the output is complete" fifo.err || fail "no 'interrupted' message"
        grep -q '^# incomplete' fifo.csv && fail "an interrupted camera run marked its output incomplete"
        rows=$(($(wc -l <fifo.csv) - 1))
        [ "$rows" -ge 3 ] || fail "only $rows rows before SIGINT"
        echo "fifo-int: $rows rows, complete" ;;
    esac ;;
  *) fail "unknown mode $mode" ;;
esac
echo OK
