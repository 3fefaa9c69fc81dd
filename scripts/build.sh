#!/usr/bin/env bash
# Configures and builds into build/<kind> (kind: release or sanitize). Targets after the kind.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
kind=${1:-release}
shift || true
case "$kind" in
  release) flags=(-DCMAKE_BUILD_TYPE=Release) ;;
  sanitize) flags=(-DCMAKE_BUILD_TYPE=Debug -DSTARBENCH_SANITIZE=ON -DSTARBENCH_BUILD_BENCHMARKS=OFF) ;;
  *) echo "build.sh: unknown build kind '$kind' (release or sanitize)" >&2; exit 2 ;;
esac
# Warnings are errors in the project's own builds (and so in CI), not in a consumer's.
flags+=(-DSTARBENCH_WERROR=ON)
dir="$here/build/$kind"
cmake -S "$here" -B "$dir" -G Ninja "${flags[@]}" >/dev/null
if (($# > 0)); then
  cmake --build "$dir" --parallel "$(nproc)" --target "$@"
else
  cmake --build "$dir" --parallel "$(nproc)"
fi
