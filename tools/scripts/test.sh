#!/usr/bin/env bash
# Install what is missing, build, run the whole test suite. Exits non-zero on any failure.
set -euo pipefail
here=$(cd "$(dirname "$0")/../.." && pwd)
"$here/tools/scripts/deps.sh"
"$here/tools/scripts/build.sh"
ctest --test-dir "$here/build" --output-on-failure -j "$(nproc)"
