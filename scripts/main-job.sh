#!/usr/bin/env bash
# The main job, from a fresh Debian machine: install, build starbench, then run the paper's
# field-centre S-curve campaign (outer frame 0.0004 deg x 150 positions, 20 samples each) on the
# embedded simulated bench (in-process, simulated time) and print its analysis: the sine fit and
# the std before and after compensation. The session lands in out/main-job.sqlite (one new session
# per run; `starbench sessions --db out/main-job.sqlite` lists them).
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
bash "$here/scripts/setup.sh"
bash "$here/scripts/build.sh" release starbench
exe="$here/build/release/bench/starbench"
mkdir -p "$here/out"
"$exe" run "$here/configs/campaigns/scurve-center-x.toml" --db "$here/out/main-job.sqlite"
