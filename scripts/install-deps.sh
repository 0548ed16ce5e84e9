#!/usr/bin/env bash
# Installs the Debian packages volflow builds against, only those that are missing.
set -euo pipefail
packages=(build-essential cmake ninja-build pkg-config clang-format clang libclang-rt-14-dev lld
  libtbb-dev libembree-dev libglm-dev libopenimageio-dev
  libgtest-dev libgmock-dev libbenchmark-dev nlohmann-json3-dev libcli11-dev
  libpugixml-dev zlib1g-dev libopenmpi-dev openmpi-bin python3 python3-matplotlib
  # The Python module (python/) and its tests.
  pybind11-dev python3-dev python3-numpy python3-pytest
  # The VTK peers of the bench and their test (bench/peers/vtk_peer.py, offscreen under xvfb-run):
  # 30 packages, about 35 s to install from a warm package cache.
  python3-vtk9 xvfb xauth)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all packages present"
  exit 0
fi
echo "install-deps: installing ${missing[*]}"
sudo_cmd=()
[ "$(id -u)" -eq 0 ] || sudo_cmd=(sudo)
"${sudo_cmd[@]}" apt-get update -qq
DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
