#!/usr/bin/env bash
# Standard benchmark sizes on one backend; writes a table to stdout and JSON to $2.
# Usage: bench/run_bench.sh cuda|cpu [out.json] [icedem binary]
set -euo pipefail
backend=${1:-auto}
json=${2:-bench-$backend.json}
bin=${3:-build/app/icedem}
case "$backend" in
  cuda) sizes="100000 332000 1000000 4000000 16000000" ;;
  *) sizes="10000 100000" ;;
esac
exec "$bin" bench --backend "$backend" --particles $sizes --steps 200 --json "$json"
