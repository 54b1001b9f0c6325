#!/usr/bin/env bash
# Installs the Debian packages arthro builds and tests with. Idempotent: packages already
# present are left alone, so a second run costs only the dpkg query.
set -euo pipefail

packages=(
  build-essential cmake ninja-build ccache pkg-config
  libeigen3-dev libcgal-dev libbullet-dev libbullet-extras-dev libopencv-dev libgmp-dev libmpfr-dev libboost-dev libtbb-dev
  libassimp-dev
  libcli11-dev libyaml-cpp-dev nlohmann-json3-dev libfmt-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  admesh prusa-slicer
  libnlopt-dev
  clang libclang-rt-14-dev
  chromium
  slurm-wlm
)
# Node.js and npm (the report's plotly.js and the browser test's playwright-core come from the
# npm registry at configure time): the machine's own when present (playwright-core needs
# Node.js 20), else Debian's.
if ! command -v npm > /dev/null; then packages+=(nodejs npm); fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if ((${#missing[@]} == 0)); then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

echo "install-deps: installing ${missing[*]}"
sudo_cmd=()
if [[ $(id -u) -ne 0 ]]; then sudo_cmd=(sudo); fi
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
