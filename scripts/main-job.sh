#!/usr/bin/env bash
# The main job, from a fresh Debian machine: install, build starbench, then run every procedure of
# the paper's sections 4 and 5 (configs/campaigns/paper.toml: 100 random positions, the centre
# S-curves along x and y, the scans across the field, the 81-position calibration grid, the centre
# revisited every 150 positions; 20 samples each) on the embedded simulated bench (in-process,
# simulated time), and print its analysis in the paper's layout with the paper's figures beside.
# The session and its analysis land in out/main-job.sqlite (one new session per run;
# `starbench sessions --db out/main-job.sqlite` lists them), and the session's compensation model
# file in out/main-job-model.json (docs/model-file.md), and its report in
# out/main-job-report/index.html (docs/report.md).
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
bash "$here/scripts/setup.sh"
bash "$here/scripts/build.sh" release starbench
exe="$here/build/release/bench/starbench"
mkdir -p "$here/out"
"$exe" run "$here/configs/campaigns/paper.toml" --db "$here/out/main-job.sqlite" | tee "$here/out/main-job.txt"
session=$(tail -n 1 "$here/out/main-job.txt" | awk '$1 == "session" { print $2 }')
"$exe" model export "$session" --db "$here/out/main-job.sqlite" --out "$here/out/main-job-model.json"
# The test report an engineer files: index.html with every table and figure (docs/report.md).
"$exe" report "$session" --db "$here/out/main-job.sqlite" --out "$here/out/main-job-report" --force
