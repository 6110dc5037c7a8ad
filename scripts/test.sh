#!/usr/bin/env bash
# Installs what is missing, builds, and runs the whole test suite except the on-demand
# `slow` validation runs. Tests that need a CUDA device are reported as skipped here.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup-debian.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DICEDEM_WERROR=ON
cmake --build build -j "$(nproc)"
cd build
# ctest runs as many tests at once as there are cores; one OpenMP thread each keeps the cores
# from being oversubscribed (OpenMP's spinning barriers slow several-fold when they are).
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-1}
set +e
ctest --output-on-failure -j "$(nproc)" -LE slow 2>&1 | tee ctest.log
rc=${PIPESTATUS[0]}
set -e
passed=$(grep -cE "Test +#[0-9]+: .* Passed" ctest.log || true)
failed=$(grep -cE "Test +#[0-9]+: .*(\*\*\*Failed|\*\*\*Exception|\*\*\*Timeout|Not Run)" ctest.log || true)
skipped=$(grep -cE "Test +#[0-9]+: .*\*\*\*Skipped" ctest.log || true)
if [ "$skipped" -gt 0 ]; then
  echo "skipped here (they need a CUDA device; run them on a GPU with: ctest -L gpu):"
  grep -E "Test +#[0-9]+: .*\*\*\*Skipped" ctest.log | sed -E 's/.*Test +#[0-9]+: ([^ ]+).*/  \1/'
fi
echo "$passed passed, $failed failed, $skipped skipped"
exit "$rc"
