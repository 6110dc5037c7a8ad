#!/usr/bin/env bash
# Claim: a 2 x 2 sweep gives four run folders and four rows in sweep.csv; --emit-slurm writes a
# four-task job array.
set -eu
icedem=$1
scene=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$icedem" sweep "$scene" --vary sheet.thickness=0.4,0.5 --vary drive.speed=0.5,1.0 --set time.duration=0.02 \
  --set output.snapshot_interval=0 --set output.checkpoint_interval=0 --backend cpu --out "$tmp/s" >/dev/null
runs=$(ls -d "$tmp/s"/[0-9][0-9][0-9] | wc -l)
rows=$(($(wc -l < "$tmp/s/sweep.csv") - 1))
[ "$runs" -eq 4 ] && [ "$rows" -eq 4 ] || { echo "FAIL: $runs runs, $rows rows"; exit 1; }
[ "$(grep -c ',ok,' "$tmp/s/sweep.csv")" -eq 4 ] || { echo "FAIL: not every case ok"; cat "$tmp/s/sweep.csv"; exit 1; }
grep -q "^001,0.4,1.0," "$tmp/s/sweep.csv" || { echo "FAIL: case 001 should be thickness 0.4, speed 1.0"; exit 1; }
"$icedem" sweep "$scene" --vary sheet.thickness=0.4,0.5 --vary drive.speed=0.5,1.0 --out "$tmp/slurm" --emit-slurm >/dev/null
grep -q "#SBATCH --array=0-3" "$tmp/slurm/sweep.slurm" || { echo "FAIL: job array"; exit 1; }
[ "$(wc -l < "$tmp/slurm/cases.txt")" -eq 4 ] || { echo "FAIL: cases.txt"; exit 1; }
echo "ok: 4 runs, 4 rows, 4-task job array"
