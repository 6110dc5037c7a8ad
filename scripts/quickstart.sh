#!/usr/bin/env bash
# Installs what is missing, builds icedem, and runs the main job: the quickstart scene
# (a cylinder leg breaking a small sheet), results in out/quickstart/.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup-debian.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release
cmake --build build -j "$(nproc)" --target icedem
build/app/icedem run scenes/quickstart.toml --force
