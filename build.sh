#!/usr/bin/env bash
# lfm build entry point for a fresh Debian 12 machine.
#   ./build.sh demo   install missing packages, build (Release, build/), run the bunny case
#   ./build.sh test   install missing packages, build, run the whole test suite (ctest)
#   ./build.sh build  install and build only
set -euo pipefail
cd "$(dirname "$0")"

# Every Debian package the project needs, and nothing installed by hand: CI runs on a fresh
# clone with only what this list brings.
PACKAGES=(
  build-essential cmake pkg-config
  libeigen3-dev libcgal-dev libcgal-demo libspectra-dev
  libopenimageio-dev openimageio-tools
  libtinyobjloader-dev nlohmann-json3-dev libcli11-dev doctest-dev libssl-dev
  libosmesa6-dev libegl-dev libgl-dev libegl-mesa0
  gnuplot-nox
  libsquish-dev zlib1g-dev emscripten
  slurm-wlm munge
  chromium
)

install_packages() {
  local missing=()
  for p in "${PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  if [ ${#missing[@]} -gt 0 ]; then
    echo "build.sh: installing ${missing[*]}" >&2
    local sudo=""
    [ "$(id -u)" -eq 0 ] || sudo="sudo"
    $sudo apt-get update -q
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q --no-install-recommends "${missing[@]}"
  fi
}

JOBS="${JOBS:-$(nproc)}"

build() {
  cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
  cmake --build build -j "$JOBS"
}

case "${1:-}" in
  build)
    install_packages; build ;;
  demo)
    install_packages; build
    ./build/lfm demo --out out
    ;;
  test)
    install_packages; build
    ctest --test-dir build --output-on-failure -j "$JOBS" --timeout 900
    ;;
  *)
    echo "usage: $0 demo|test|build" >&2; exit 2 ;;
esac
