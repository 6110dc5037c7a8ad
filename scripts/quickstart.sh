#!/usr/bin/env bash
# Installs what is missing, builds icedem, and runs the main job.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup-debian.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release
cmake --build build -j "$(nproc)"
mkdir -p out
build/app/icedem bench --particles 10000 100000 --steps 100 --backend auto --json out/bench.json
