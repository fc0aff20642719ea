#!/usr/bin/env bash
# The sanitizer job: the core, av and pioneer unit tests built with AddressSanitizer and
# UndefinedBehaviorSanitizer (GCC, any error fatal) in ./build-asan, then run by ctest.
# Only those three test executables are built (the libraries they need come along).
# Usage: tools/scripts/sanitize.sh [extra ctest arguments, e.g. -R '^core:']
set -euo pipefail
here=$(cd "$(dirname "$0")/../.." && pwd)
build="$here/build-asan"
flags="-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer -g1"
# -O1, the sanitizers' usual level: the tests still run in about a minute, and the build takes
# two thirds of the CPU time of -O2 (6.8 against 10.4 min here).
cmake -S "$here" -B "$build" -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS_RELEASE="-O1 -DNDEBUG" \
      -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" \
      -DMVNAV_BUILD_EXAMPLES=OFF -DMVNAV_INSTALL=OFF -DMVNAV_TEST_TIMEOUT=900 >/dev/null
cmake --build "$build" -j "$(nproc)" --target mvnav_test_core mvnav_test_av mvnav_test_pioneer
export ASAN_OPTIONS="detect_leaks=1:strict_string_checks=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
export LSAN_OPTIONS="suppressions=$here/tests/support/lsan.supp:print_suppressions=0"
ctest --test-dir "$build" --output-on-failure -j "$(nproc)" -R '^(core|av|pioneer):' "$@"
