#!/usr/bin/env bash
# Applies the committed .clang-format (Debian's clang-format-14) to every C++ file of the tree,
# or with --check changes nothing and exits 1 naming the files that differ (CI runs the check).
# Seed corpora under tests/fuzz/corpus are data, not code, and are left alone.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
command -v clang-format-14 >/dev/null || { echo "format.sh: needs clang-format-14 (scripts/setup.sh)" >&2; exit 2; }
mapfile -t files < <(cd "$here" && git ls-files '*.cpp' '*.h' | grep -v '^tests/fuzz/corpus/')
cd "$here"
if [ "${1:-}" = "--check" ]; then
  differ=()
  for f in "${files[@]}"; do
    clang-format-14 --dry-run --Werror "$f" >/dev/null 2>&1 || differ+=("$f")
  done
  if ((${#differ[@]} > 0)); then
    echo "format.sh: ${#differ[@]} file(s) differ from .clang-format (run scripts/format.sh):" >&2
    printf '  %s\n' "${differ[@]}" >&2
    exit 1
  fi
  echo "format: ${#files[@]} files match .clang-format"
else
  clang-format-14 -i "${files[@]}"
fi
