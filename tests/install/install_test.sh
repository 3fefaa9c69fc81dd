#!/usr/bin/env bash
# Installs the build into a fresh temporary prefix and runs the installed program from an
# unrelated directory (no source tree, no build tree) on an installed example campaign:
#   install_test.sh CMAKE BUILD_DIR
# Fails on the first step that does not do what a lab installing starbench on a bench PC needs.
set -euo pipefail
cmake_exe=$1
build_dir=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
prefix="$work/prefix"
unset STARBENCH_SOURCE_DIR STARBENCH_EXE

fail() {
  echo "install_test: $*" >&2
  exit 1
}

"$cmake_exe" --install "$build_dir" --prefix "$prefix" >"$work/install.log" || {
  cat "$work/install.log" >&2
  fail "cmake --install failed"
}

exe="$prefix/bin/starbench"
share="$prefix/share/starbench/configs"
for file in "$exe" "$share/benches/sim.toml" "$share/benches/fast.toml" "$share/campaigns/scurve-center-x.toml" \
  "$prefix/share/doc/starbench/README.md" "$prefix/share/doc/starbench/architecture.md"; do
  [ -e "$file" ] || fail "not installed: ${file#"$prefix"/}"
done
[ -x "$exe" ] || fail "bin/starbench is not executable"

# Run where nothing of the project is: the program must need only what was installed.
cd "$work"
"$exe" run --help >"$work/help.txt" || fail "starbench run --help failed"
grep -q "CAMPAIGN" "$work/help.txt" || fail "starbench run --help does not name CAMPAIGN"
"$exe" check >"$work/check.txt" 2>&1 || {
  cat "$work/check.txt" >&2
  fail "starbench check (embedded bench) failed"
}

store="$work/store.sqlite"
"$exe" run "$share/campaigns/scurve-center-x.toml" --bench "$share/benches/sim.toml" --db "$store" --quiet \
  >"$work/run.txt" 2>&1 || {
  cat "$work/run.txt" >&2
  fail "starbench run of the installed scurve-center-x campaign failed"
}
"$exe" sessions --db "$store" >"$work/sessions.txt" || fail "starbench sessions failed"
grep -Eq "^ *1 +completed .*scurve-center-x\.toml +150 +3000 " "$work/sessions.txt" || {
  cat "$work/sessions.txt" >&2
  fail "the store does not hold the completed session (150 positions, 3000 samples)"
}
echo "install_test: installed into a temporary prefix; check, run and sessions of the installed program OK"
