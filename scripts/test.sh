#!/usr/bin/env bash
# The whole test suite, from a fresh Debian machine: install, build, run; then the same suite
# built with AddressSanitizer + UndefinedBehaviorSanitizer; then every libFuzzer target for a short
# time (scripts/fuzz.sh, build/fuzz with clang), failing on a finding.
#   STARBENCH_SKIP_SANITIZE=1   no sanitizer build
#   STARBENCH_SKIP_FUZZ=1       no fuzzing; STARBENCH_FUZZ_SECONDS=N seconds per target (default 15)
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
bash "$here/scripts/setup.sh"
jobs=$(nproc)

echo "== format check (clang-format-14)"
bash "$here/scripts/format.sh" --check

echo "== release build"
bash "$here/scripts/build.sh" release
echo "== release tests"
(cd "$here/build/release" && ctest --output-on-failure --parallel "$jobs" --timeout 600)

if [ "${STARBENCH_SKIP_SANITIZE:-0}" != "1" ]; then
  echo "== sanitizer build (ASan + UBSan)"
  bash "$here/scripts/build.sh" sanitize
  echo "== sanitizer tests"
  (cd "$here/build/sanitize" && ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 \
     UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
     ctest --output-on-failure --parallel "$jobs" --timeout 900)
fi

if [ "${STARBENCH_SKIP_FUZZ:-0}" != "1" ]; then
  echo "== fuzz targets (${STARBENCH_FUZZ_SECONDS:-15} s each)"
  bash "$here/scripts/fuzz.sh" "${STARBENCH_FUZZ_SECONDS:-15}"
fi
