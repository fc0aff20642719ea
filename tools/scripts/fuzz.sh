#!/usr/bin/env bash
# Builds the libFuzzer targets of tests/fuzz (clang, ASan+UBSan, MVNAV_FUZZ=ON) in ./build-fuzz
# and runs each for SECONDS (default 30) from the committed seeds in tests/fuzz/corpus/NAME.
# New inputs collect in build-fuzz/corpus/NAME (kept between runs); a crashing input is written
# to build-fuzz/artifacts/NAME-* and the script exits non-zero.
# Usage: tools/scripts/fuzz.sh [SECONDS] [NAME...]   (NAME: mv_log setup_toml pioneer mv_source)
#   e.g. tools/scripts/fuzz.sh 3600 mv_log     one fuzzer for an hour
#   Extra libFuzzer flags via MVNAV_FUZZ_FLAGS, e.g. MVNAV_FUZZ_FLAGS="-runs=1000000".
set -euo pipefail
here=$(cd "$(dirname "$0")/../.." && pwd)
build="$here/build-fuzz"
secs="${1:-30}"
[ $# -gt 0 ] && shift
names=("$@")
[ ${#names[@]} -gt 0 ] || names=(mv_log setup_toml pioneer mv_source)
targets=()
for n in "${names[@]}"; do targets+=("mvnav_fuzz_$n"); done

# -O2 without NDEBUG: assertions stay on; line tables for the sanitizers' stack traces.
cmake -S "$here" -B "$build" -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=Fuzz \
      -DCMAKE_CXX_FLAGS_FUZZ="-O2 -gline-tables-only" -DMVNAV_FUZZ=ON -DMVNAV_BUILD_TESTS=OFF \
      -DMVNAV_BUILD_EXAMPLES=OFF -DMVNAV_INSTALL=OFF >/dev/null
cmake --build "$build" -j "$(nproc)" --target "${targets[@]}"

mkdir -p "$build/artifacts"
export ASAN_OPTIONS="detect_leaks=1:${ASAN_OPTIONS:-}"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:${UBSAN_OPTIONS:-}"
# The targets run side by side, as many at once as there are cores (CI's time budget).
run_one() {
  local n=$1 corpus="$build/corpus/$1"
  mkdir -p "$corpus"
  # -timeout: an input that takes 10 s is a hang; the first corpus directory receives new inputs.
  # shellcheck disable=SC2086
  if ! "$build/tests/fuzz/mvnav_fuzz_$n" -max_total_time="$secs" -timeout=10 -print_final_stats=1 \
         -artifact_prefix="$build/artifacts/$n-" ${MVNAV_FUZZ_FLAGS:-} "$corpus" "$here/tests/fuzz/corpus/$n" \
         >"$build/artifacts/$n.log" 2>&1; then
    tail -n 40 "$build/artifacts/$n.log" >&2
    echo "fuzz.sh: $n failed; reproduce with $build/tests/fuzz/mvnav_fuzz_$n $build/artifacts/$n-*" >&2
    return 1
  fi
  echo "== $n: ${secs} s, $(grep -o 'stat::number_of_executed_units: [0-9]*' "$build/artifacts/$n.log" | grep -o '[0-9]*$') inputs" >&2
}
status=0
pids=()
slots=$(nproc)
for n in "${names[@]}"; do
  run_one "$n" &
  pids+=($!)
  if [ ${#pids[@]} -ge "$slots" ]; then
    wait "${pids[0]}" || status=1
    pids=("${pids[@]:1}")
  fi
done
for p in "${pids[@]}"; do wait "$p" || status=1; done
exit $status
