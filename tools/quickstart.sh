#!/usr/bin/env bash
# backdrive quick start.
#   tools/quickstart.sh run    install what is missing, build (release), run the demo, print its summary, draw out/demo.png
#   tools/quickstart.sh test   install what is missing, build (release), run ctest
#   tools/quickstart.sh deps   only install what is missing (and the CAN VM's kernel, tools/vm/can-vm.sh)
#   tools/quickstart.sh build [PRESET]   install, configure and build a preset (release|debug|asan)
# Idempotent; works as root or through sudo. Debian 12 packages only.
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$here"

# Debian package names, one per line. Later issues append theirs here.
PACKAGES=(
  cmake ninja-build g++ pkg-config
  libeigen3-dev liburdfdom-dev libyaml-cpp-dev
  liblcm-dev liblcm-bin liblcm-java libglib2.0-dev default-jdk-headless
  libceres-dev libgtest-dev libgmock-dev libbenchmark-dev
  libcli11-dev nlohmann-json3-dev
  rt-tests liborocos-kdl-dev gnuplot-nox
  qemu-system-x86 busybox-static cpio can-utils iproute2
  libimgui-dev libstb-dev libglfw3-dev libgl-dev xvfb xauth libgl1-mesa-dri xdotool
  clang libclang-rt-14-dev
)

say() { printf '[quickstart] %s\n' "$*"; }
die() { printf '[quickstart] error: %s\n' "$*" >&2; exit 1; }

usage() {
  sed -n '2,7p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'
}

as_root() {
  if [ "$(id -u)" -eq 0 ]; then "$@";
  elif command -v sudo >/dev/null 2>&1; then sudo "$@";
  else die "need root for '$*': run as root or install sudo"; fi
}

install_deps() {
  local missing=()
  for p in "${PACKAGES[@]}"; do
    if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
      missing+=("$p")
    fi
  done
  if [ ${#missing[@]} -eq 0 ]; then
    say "all ${#PACKAGES[@]} Debian packages are installed"
    return
  fi
  say "installing ${#missing[@]} missing Debian packages: ${missing[*]}"
  as_root env DEBIAN_FRONTEND=noninteractive apt-get update -qq
  as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}"
}

build() {
  local preset=${1:-release}
  say "configuring (cmake --preset $preset)"
  cmake --preset "$preset" >/dev/null
  say "building with Ninja (cmake --build --preset $preset, -j2)"
  cmake --build --preset "$preset"
}

cmd=${1:-}
case "$cmd" in
  deps) install_deps; tools/vm/can-vm.sh prepare ;;
  build) install_deps; build "${2:-release}" ;;
  test)
    install_deps
    # the CAN VM of the vm-labelled tests (a Debian kernel with SocketCAN; docs/can.md)
    tools/vm/can-vm.sh prepare
    build release
    say "running ctest (release)"
    ctest --preset release
    ;;
  run)
    install_deps
    build release
    mkdir -p out
    if [ -x build/bin/backdrive-run ]; then
      say "running the demo: simulated MIT-MANUS, simple impedance, simulated patient, 30 s -> out/demo.lcmlog"
      build/bin/backdrive-run --config robots/manus.yaml --duration 30 --log out/demo.lcmlog
      say "the session:"
      build/bin/backdrive-replay summary out/demo.lcmlog
      say "its picture (hand path over the targets, distances, forces, torques, stiffness, loop period):"
      build/bin/backdrive-replay plot out/demo.lcmlog -o out/demo.png
      say "more: build/bin/backdrive-replay info|csv|play|rerun out/demo.lcmlog (docs/telemetry.md)"
    else
      say "printing the clock-task ellipsoid tables (paper 004, Tables I-IV)"
      build/bin/backdrive-ellipses --robot manus
      build/bin/backdrive-ellipses --robot motus
    fi
    ;;
  -h|--help|help) usage ;;
  *) usage; exit 2 ;;
esac
