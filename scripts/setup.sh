#!/usr/bin/env bash
# Installs every Debian package the project needs to build, test and run starbench.
# Idempotent: packages already present are skipped, and `apt-get update` runs at most once.
set -euo pipefail

packages=(
  cmake g++ make ninja-build pkg-config git
  libboost-dev libserialport-dev libsqlite3-dev sqlite3
  libspdlog-dev libfmt-dev libgtest-dev libgmock-dev libbenchmark-dev
  libeigen3-dev libtomlplusplus-dev libcli11-dev nlohmann-json3-dev libexpected-dev
  libplplot-dev plplot-driver-cairo
  chromium chromium-driver python3-selenium
  postgresql libpq-dev
  clang-14 libclang-rt-14-dev clang-format-14
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if ((${#missing[@]} == 0)); then
  echo "setup: all ${#packages[@]} packages present"
  exit 0
fi

sudo=""
if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
echo "setup: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq
$sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
