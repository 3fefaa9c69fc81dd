#!/usr/bin/env bash
# Writes tests/fuzz/corpus/store_show/small-session.sqlite: a real store (schema, one completed
# session of 3 positions x 2 samples on the embedded simulated bench, its analysis result, events),
# vacuumed into 512-byte pages in rollback-journal mode so the seed stays small and self-contained.
#   STARBENCH=PATH  the program (default build/release/bench/starbench)
set -euo pipefail
here=$(cd "$(dirname "$0")/../.." && pwd)
exe=${STARBENCH:-$here/build/release/bench/starbench}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cat >"$work/tiny.toml" <<'T'
[campaign]
name = "fuzz-seed"
[sampling]
samples = 2
[[procedure]]
type = "scurve"
axis = "outer"
step_deg = 0.02
count = 3
T
"$exe" run "$work/tiny.toml" --db "$work/store.sqlite" --quiet >/dev/null 2>&1 || true
sqlite3 "$work/store.sqlite" "PRAGMA journal_mode = DELETE; PRAGMA page_size = 512; VACUUM;" >/dev/null
out="$here/tests/fuzz/corpus/store_show/small-session.sqlite"
cp "$work/store.sqlite" "$out"
echo "$out: $(stat -c %s "$out") bytes, $(sqlite3 "$out" "SELECT count(*) FROM positions") positions"
