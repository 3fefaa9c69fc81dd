#!/usr/bin/env bash
# Builds the libFuzzer targets of tests/fuzz (a third build, build/fuzz: clang-14, libFuzzer +
# ASan + UBSan, only the fuzz targets) and runs every target for SECONDS each (default 30), one
# after the other on one core. Each target starts from its seeds (tests/fuzz/corpus/<target>) and
# the corpus it grew before (build/fuzz/corpus/<target>). Prints the executions per target; exits
# 1 if any target found a crash, a sanitizer report, a leak, a timeout or an out-of-memory (the
# input is kept as build/fuzz/findings/<target>/crash-* etc.; re-run it with `<binary> FILE`).
#   FUZZ_TARGETS="sensor_decoder store_show"  only these targets
#   FUZZ_FLAGS="-max_len=65536"               extra libFuzzer flags
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
seconds=${1:-30}
if ! [[ "$seconds" =~ ^[0-9]+$ ]] || ((seconds < 1)); then
  echo "fuzz.sh: SECONDS must be a whole number >= 1, not '$seconds'" >&2
  exit 2
fi
dir="$here/build/fuzz"
CC=clang-14 CXX=clang++-14 cmake -S "$here" -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DSTARBENCH_FUZZ=ON -DSTARBENCH_WERROR=ON -DSTARBENCH_BUILD_TESTS=OFF -DSTARBENCH_BUILD_BENCHMARKS=OFF >/dev/null
cmake --build "$dir" --parallel "$(nproc)" --target fuzz

targets=${FUZZ_TARGETS:-$(cd "$here/tests/fuzz" && ls -1 *.cpp | sed 's/\.cpp$//')}
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
failed=()
total=0
summary=()
for t in $targets; do
  bin="$dir/tests/fuzz/$t"
  [ -x "$bin" ] || { echo "fuzz.sh: no fuzz target '$t' ($bin)" >&2; exit 2; }
  corpus="$dir/corpus/$t"
  findings="$dir/findings/$t"
  mkdir -p "$corpus" "$findings"
  log="$dir/logs/$t.log"
  mkdir -p "$(dirname "$log")"
  echo "== fuzz $t for ${seconds}s"
  rc=0
  # shellcheck disable=SC2086  # FUZZ_FLAGS is a list of flags
  "$bin" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
    -artifact_prefix="$findings/" ${FUZZ_FLAGS:-} "$corpus" "$here/tests/fuzz/corpus/$t" >"$log" 2>&1 || rc=$?
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  execs=${execs:-0}
  total=$((total + execs))
  if ((rc != 0)); then
    failed+=("$t")
    summary+=("$(printf '%-22s %12s executions  FINDING (exit %d), see %s' "$t" "$execs" "$rc" "$log")")
    grep -E "ERROR: |runtime error|fuzz check failed|Test unit written" "$log" | head -5 >&2 || true
  else
    summary+=("$(printf '%-22s %12s executions  ok' "$t" "$execs")")
  fi
done
echo "== fuzz summary (${seconds}s per target)"
printf '%s\n' "${summary[@]}"
echo "total executions: $total"
if ((${#failed[@]} > 0)); then
  echo "fuzz.sh: findings in ${failed[*]}" >&2
  exit 1
fi
