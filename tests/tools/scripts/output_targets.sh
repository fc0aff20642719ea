#!/bin/bash
# -o, --dump-mvs onto what is not a regular file: a FIFO, a character device, a symlink.
# Each must still be what it was afterwards and have received the rows; a regular file is
# still replaced atomically. As root, the whole check runs again as the user nobody.
# usage: output_targets.sh ODOM INPUT WORKDIR [--as-nobody]
set -u
odom=$1; input=$2; dir=$3; mode=${4:-}
fail() { echo "FAIL ($(id -un)): $*"; exit 1; }
rm -rf "$dir"; mkdir -p "$dir"; chmod 0777 "$dir"

# A FIFO: its reader gets every row, and it is still a FIFO.
mkfifo "$dir/rows.fifo"
cat "$dir/rows.fifo" >"$dir/fifo_got.csv" &
reader=$!
timeout 120 "$odom" "$input" -o "$dir/rows.fifo" 2>"$dir/fifo.err" || fail "-o FIFO: exit $?: $(cat "$dir/fifo.err")"
wait "$reader"
[ -p "$dir/rows.fifo" ] || fail "the FIFO was replaced"
[ ! -e "$dir/rows.fifo.part" ] || fail "a .part was left next to the FIFO"
head -n1 "$dir/fifo_got.csv" | grep -q '^frame,time_s,type' || fail "the FIFO's reader got no header"
fifo_rows=$(($(wc -l <"$dir/fifo_got.csv") - 1))
[ "$fifo_rows" -gt 10 ] || fail "the FIFO's reader got $fifo_rows rows"

# The same run to a regular file: the FIFO's reader got exactly these bytes.
timeout 120 "$odom" "$input" -o "$dir/plain.csv" 2>/dev/null || fail "-o plain.csv failed"
cmp -s "$dir/plain.csv" "$dir/fifo_got.csv" || fail "the FIFO got other rows than a plain file"

# --dump-mvs onto a FIFO too (a second writer in the same run).
mkfifo "$dir/mvs.fifo"
cat "$dir/mvs.fifo" >"$dir/mvs_got.csv" &
reader=$!
timeout 120 "$odom" "$input" -o /dev/null --dump-mvs "$dir/mvs.fifo" 2>"$dir/mvs.err" \
  || fail "--dump-mvs FIFO: exit $?: $(cat "$dir/mvs.err")"
wait "$reader"
[ -p "$dir/mvs.fifo" ] || fail "the --dump-mvs FIFO was replaced"
[ "$(wc -l <"$dir/mvs_got.csv")" -gt 10 ] || fail "the --dump-mvs FIFO's reader got too little"

# A character device. As root, a private null device (a broken tool must not get to replace
# the system's /dev/null); as anyone else /dev/null itself, which they cannot replace.
dev=/dev/null
if [ "$(id -u)" -eq 0 ] && mknod "$dir/null" c 1 3 2>/dev/null; then dev=$dir/null; fi
timeout 120 "$odom" "$input" -o "$dev" 2>"$dir/dev.err" || fail "-o $dev: exit $?: $(cat "$dir/dev.err")"
[ -c "$dev" ] || fail "$dev is no longer a character device"
[ -c /dev/null ] || fail "/dev/null is no longer a character device"
[ ! -e "$dev.part" ] || fail "a .part was left next to $dev"

# A symlink (relative, into another directory): still the same symlink, its target has the rows.
mkdir -p "$dir/real"; chmod 0777 "$dir/real"
echo old >"$dir/real/target.csv"
ln -s real/target.csv "$dir/link.csv"
timeout 120 "$odom" "$input" -o "$dir/link.csv" 2>"$dir/link.err" || fail "-o symlink: exit $?: $(cat "$dir/link.err")"
[ -L "$dir/link.csv" ] || fail "the symlink was replaced by a file"
[ "$(readlink "$dir/link.csv")" = real/target.csv ] || fail "the symlink now points to $(readlink "$dir/link.csv")"
cmp -s "$dir/plain.csv" "$dir/real/target.csv" || fail "the symlink's target did not get the rows"
[ ! -e "$dir/real/target.csv.part" ] && [ ! -e "$dir/link.csv.part" ] || fail "a .part was left"

# A dangling symlink: its target is created.
ln -s real/new.csv "$dir/dangling.csv"
timeout 120 "$odom" "$input" -o "$dir/dangling.csv" 2>/dev/null || fail "-o dangling symlink failed"
[ -L "$dir/dangling.csv" ] && cmp -s "$dir/plain.csv" "$dir/real/new.csv" || fail "the dangling symlink's target was not written"

echo "ok as $(id -un): FIFO $fifo_rows rows, $dev, symlinks"
if [ "$mode" = --as-nobody ] && [ "$(id -u)" -eq 0 ]; then
  # The same checks without root; the build tree must be readable by nobody.
  setpriv --reuid=65534 --regid=65534 --clear-groups bash "$0" "$odom" "$input" "$dir/nobody" || exit 1
fi
echo OK
