#!/usr/bin/env bash
# Claims: a 2 x 2 sweep gives four run folders and four rows in sweep.csv; array values can be
# varied (water.current=[1,0];[0.5,0.5]); `--collect` exits non-zero naming the missing cases,
# and exits 2 for a folder that is no sweep; the --emit-slurm script runs one case from any
# folder with absolute paths (checked by running its task 1 with a fake SLURM_ARRAY_TASK_ID),
# keeps its log in the case folder, requeues, and names a collect command that works.
set -eu
icedem=$1
scene=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
short=(--set time.duration=0.02 --set output.snapshot_interval=0 --set render.enabled=false --backend cpu)
"$icedem" sweep "$scene" --vary sheet.thickness=0.4,0.5 --vary drive.speed=0.5,1.0 "${short[@]}" --out "$tmp/s" >/dev/null
runs=$(ls -d "$tmp/s"/[0-9][0-9][0-9] | wc -l)
rows=$(($(wc -l < "$tmp/s/sweep.csv") - 1))
[ "$runs" -eq 4 ] && [ "$rows" -eq 4 ] || fail "$runs runs, $rows rows"
[ "$(grep -c ',ok,' "$tmp/s/sweep.csv")" -eq 4 ] || { cat "$tmp/s/sweep.csv"; fail "not every case ok"; }
grep -q "^001,0.4,1.0," "$tmp/s/sweep.csv" || fail "case 001 should be thickness 0.4, speed 1.0"
"$icedem" sweep "$scene" --vary 'water.current=[1,0];[0.5,0.5]' "${short[@]}" --out "$tmp/arr" >/dev/null ||
  fail "a sweep over array values failed"
grep -q '^001,"\[0.5,0.5\]",ok,' "$tmp/arr/sweep.csv" || { cat "$tmp/arr/sweep.csv"; fail "array values not varied"; }
grep -q "0.5" "$tmp/arr/001/resolved.toml" || fail "case 001 did not get the current [0.5, 0.5]"
# --collect: a wrong folder is exit 2; a missing case is exit 1 and named.
set +e
msg=$("$icedem" sweep "$scene" --vary sheet.thickness=0.4,0.5 --vary drive.speed=0.5,1.0 --collect --out "$tmp/nowhere" 2>&1)
rc=$?
set -e
[ $rc -eq 2 ] && grep -q "not a sweep folder" <<<"$msg" || fail "collect from a wrong folder gave $rc: $msg"
rm "$tmp/s/002/summary.json"
set +e
msg=$("$icedem" sweep "$scene" --vary sheet.thickness=0.4,0.5 --vary drive.speed=0.5,1.0 "${short[@]}" --collect --out "$tmp/s" 2>&1)
rc=$?
set -e
[ $rc -eq 1 ] && grep -q "002 (" <<<"$msg" || fail "collect with a missing case gave $rc: $msg"
grep -q "^002,0.5,0.5,\(failed\|interrupted\)" "$tmp/s/sweep.csv" || fail "sweep.csv does not mark case 002"
# Slurm: emit, then run task 1 from another folder as the scheduler would.
"$icedem" sweep "$scene" --vary sheet.thickness=0.4,0.5 --vary drive.speed=0.5,1.0 "${short[@]}" \
  --out "$tmp/slurm" --emit-slurm >/dev/null
script="$tmp/slurm/sweep.slurm"
grep -q "#SBATCH --array=0-3" "$script" || fail "job array"
grep -q "#SBATCH --requeue" "$script" || fail "no --requeue"
grep -q "#SBATCH --output=$tmp/slurm/%3a/slurm-%A_%a.out" "$script" || fail "logs are not kept in the case folders"
grep -q "^icedem='/" "$script" || fail "the script calls no absolute icedem"
grep -q -- "--vary \.\.\." "$script" && fail "the collect hint holds a literal --vary ..."
[ -d "$tmp/slurm/001" ] || fail "case folders are not made before the tasks start"
(cd / && SLURM_ARRAY_TASK_ID=1 bash "$script" >/dev/null) || fail "task 1 of the script failed"
grep -q "drive.speed.*1.0\|speed = 1.0" "$tmp/slurm/001/resolved.toml" || fail "task 1 did not run case 001"
[ -s "$tmp/slurm/001/summary.json" ] || fail "task 1 left no summary"
(cd / && SLURM_ARRAY_TASK_ID=1 bash "$script" | grep -q "already finished") || fail "a requeued finished task ran again"
collect=$(sed -n 's/^#   //p' "$script")
set +e
msg=$(cd / && bash -c "$collect" 2>&1)
rc=$?
set -e
[ $rc -eq 1 ] && grep -q "000 (missing)" <<<"$msg" || fail "the script's collect command with three cases unrun gave $rc: $msg"
for t in 0 2 3; do (cd / && SLURM_ARRAY_TASK_ID=$t bash "$script" >/dev/null) || fail "task $t failed"; done
(cd / && bash -c "$collect" >/dev/null) || fail "collect after all tasks failed"
[ "$(grep -c ',ok,' "$tmp/slurm/sweep.csv")" -eq 4 ] || fail "collected table lacks four ok rows"
echo "ok: 4 runs, 4 rows; arrays varied; collect names missing cases; the Slurm script runs its tasks from anywhere"
