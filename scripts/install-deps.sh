#!/usr/bin/env bash
# Installs the Debian packages arthro builds and tests with. Idempotent: packages already
# present are left alone, so a second run costs only the dpkg query.
set -euo pipefail

packages=(
  build-essential cmake ninja-build ccache pkg-config
  libeigen3-dev libcgal-dev libbullet-dev libbullet-extras-dev libopencv-dev libpng-dev libjpeg-dev libgmp-dev libmpfr-dev libboost-dev libtbb-dev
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

# playwright-core (the report's browser test) needs Node.js 20 or newer; Debian 12's nodejs is 18.
check_node() {
  local version major
  version=$(node --version 2>/dev/null || echo none)
  major=${version#v}
  major=${major%%.*}
  if [[ ! $major =~ ^[0-9]+$ ]] || ((major < 20)); then
    echo "install-deps: warning: Node.js $version found; the report's browser test (playwright-core) needs Node.js 20 or newer." >&2
    echo "install-deps: put a Node.js >= 20 (with its npm) first on PATH and rerun; the build itself works with this one, the ReportBrowser test will fail (configure with -DARTHRO_BROWSER_TEST=OFF to build without it)." >&2
  fi
}

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if ((${#missing[@]} == 0)); then
  echo "install-deps: all ${#packages[@]} packages present"
  check_node
  exit 0
fi

echo "install-deps: installing ${missing[*]}"
sudo_cmd=()
if [[ $(id -u) -ne 0 ]]; then sudo_cmd=(sudo); fi
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
check_node
