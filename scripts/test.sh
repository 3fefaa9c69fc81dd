#!/usr/bin/env bash
# The whole test suite, from a fresh Debian machine: install, build, run; then the same suite
# built with AddressSanitizer + UndefinedBehaviorSanitizer.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
bash "$here/scripts/setup.sh"
jobs=$(nproc)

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
