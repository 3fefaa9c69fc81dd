#!/usr/bin/env bash
# The main job, from a fresh Debian machine: install, build starbench, run it.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
bash "$here/scripts/setup.sh"
bash "$here/scripts/build.sh" release starbench
exe="$here/build/release/bench/starbench"
"$exe" model scurve --sigma 0.5 --fill-factor 0.8 --side right
