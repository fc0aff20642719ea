#!/usr/bin/env bash
# Function length and cyclomatic complexity of libmvnav/src, tools/ and examples/ with pmccabe
# (Debian's pmccabe; apt-get install pmccabe), worst first. pmccabe 2.8 silently skips files
# that use C++17 nested namespaces (`namespace a::b {`), so they are flattened in a copy first.
# Columns: modified complexity, traditional, statements, first line, lines, file(line): name.
#   tools/scripts/complexity.sh [lines|complexity] [N]
set -euo pipefail
here=$(cd "$(dirname "$0")/../.." && pwd)
command -v pmccabe >/dev/null || { echo "complexity.sh: needs pmccabe (apt-get install pmccabe)" >&2; exit 2; }
key=$([ "${1:-lines}" = complexity ] && echo 1 || echo 5)
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
cd "$here"
find libmvnav/src tools examples -name '*.cpp' -o -name '*.hpp' | while read -r f; do
  mkdir -p "$tmp/$(dirname "$f")"
  sed -E '/^\s*(inline\s+)?namespace\s+[A-Za-z_0-9:]+\s*\{/ s/::/__/g' "$f" >"$tmp/$f"
done
set +o pipefail  # head may close the pipe early
(cd "$tmp" && find . -name '*.[ch]pp' -print0 | xargs -0 pmccabe 2>/dev/null) | sed 's#\./##' | sort -k"$key" -n -r | head -n "${2:-15}"
