#!/usr/bin/env bash
# Claim: the CPU backend's quickstart gives, over its first simulated second, a loads.csv
# identical byte for byte to tests/golden/quickstart_1s_loads.csv. A change that is meant
# to leave the physics alone (a refactoring, an output change) must keep it; a change of
# the physics must say so and regenerate the file with
#   tests/cli/behaviour_unchanged.sh build/app/icedem scenes/quickstart.toml tests/golden/quickstart_1s_loads.csv --update
set -eu
icedem=$1
scene=$2
golden=$3
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$icedem" run "$scene" --backend cpu --out "$tmp/run" --duration 1 --set render.enabled=false \
  --set output.snapshot_interval=0 >"$tmp/out.txt" 2>&1 || { cat "$tmp/out.txt"; echo "FAIL: the run failed"; exit 1; }
if [ "${4:-}" = "--update" ]; then
  cp "$tmp/run/loads.csv" "$golden"
  echo "updated $golden"
  exit 0
fi
if ! cmp -s "$tmp/run/loads.csv" "$golden"; then
  echo "FAIL: loads.csv of the first second differs from $golden (first differing lines):"
  diff "$golden" "$tmp/run/loads.csv" | head -8
  exit 1
fi
echo "PASS: $(wc -l <"$golden") lines of loads.csv identical to $golden"
