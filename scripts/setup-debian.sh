#!/usr/bin/env bash
# Installs the Debian 12 packages icedem needs to build, test and render.
# The CUDA toolkit is optional: without nvcc the build is CPU-only.
set -euo pipefail
pkgs=(
  build-essential cmake ninja-build pkg-config git
  libgtest-dev libgmock-dev libomp-dev
  libeigen3-dev libtomlplusplus-dev libcli11-dev libstb-dev
  libegl-dev libgl-dev libepoxy-dev libegl-mesa0 libgl1-mesa-dri
  libavcodec-dev libavformat-dev libswscale-dev libavutil-dev
  nlohmann-json3-dev zlib1g-dev libxml2-utils libtinyxml2-dev gnuplot-nox ffmpeg clang-format
)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  sudo=""; [ "$(id -u)" -ne 0 ] && sudo=sudo
  export DEBIAN_FRONTEND=noninteractive
  $sudo apt-get update -qq
  $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
echo "setup: all packages present"
