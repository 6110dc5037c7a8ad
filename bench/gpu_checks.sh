#!/usr/bin/env bash
# The checks a change to the CUDA path owes before its issue is closed, on a machine with a
# GPU, within a wall-time budget: the `gpu` tests (CPU-vs-CUDA among them), the CUDA-GL interop
# and renderer tests, and the benchmarks side by side with a baseline binary, alternating,
# each binary with its own commit's scene files; both binaries time each case in both
# bond-share modes (the baseline where it takes --bond-shares). Steps that no longer fit the budget are
# listed as skipped, never cut short silently.
#
#   bench/gpu_checks.sh OUT_DIR SECONDS BIN_DIR [BASELINE_ICEDEM BASELINE_SCENES_DIR]
#
# BIN_DIR holds icedem, icedem_tests, icedem_gpu_render_tests and icedem_render_tests of the
# tree being checked (run from that tree's root: the tests read its scenes and data). OUT_DIR
# must be new or empty. Writes
# OUT_DIR/tests.txt, render.txt, bench.txt (truss and cylinder rigs' openings, quickstart, JZ20-2), lanes.txt
# (the same cases at each width of numerics.particle_lanes), big.txt (the
# 1.6e7-particle sheet), fused.txt (the kick fused into the force pass against its own pass:
# the rigs' openings and the 1.6e7 sheet), frames.txt (1080p and 4K frames of the truss scene)
# and gpu.txt.
set -u
out=${1:?usage: bench/gpu_checks.sh OUT_DIR SECONDS BIN_DIR [BASELINE_ICEDEM BASELINE_SCENES_DIR]}
budget=${2:?usage}
bin=${3:?usage}
base=${4:-}
base_scenes=${5:-}
if [ -n "$base" ] && [ -z "$base_scenes" ]; then
  echo "gpu_checks: a baseline binary needs its commit's scenes folder" >&2
  exit 2
fi
for b in icedem icedem_tests icedem_gpu_render_tests icedem_render_tests; do
  [ -x "$bin/$b" ] || { echo "gpu_checks: $bin/$b: no such executable" >&2; exit 2; }
done
[ -d scenes ] && [ -d tests/data ] || { echo "gpu_checks: run from the checked tree's root (no scenes/ or tests/data/ here)" >&2; exit 2; }
# Never into a folder that holds anything: the checks write their own files there.
if [ -e "$out" ] && [ -n "$(ls -A "$out" 2>/dev/null)" ]; then
  echo "gpu_checks: $out is not empty; give a new folder" >&2
  exit 2
fi
mkdir -p "$out" || exit 2
start=$(date +%s)
left() { echo $((budget - ($(date +%s) - start))); }
# step FILE SECONDS COMMAND...: runs it with a timeout when half of SECONDS is left.
step() {
  local f=$1 s=$2
  shift 2
  local l
  l=$(left)
  if [ "$l" -lt $((s / 2 + 10)) ]; then
    echo "== skipped ($l s left): $*" >>"$out/$f"
    return
  fi
  [ "$s" -gt $((l - 5)) ] && s=$((l - 5))
  echo "== $* (limit $s s)" >>"$out/$f"
  local t
  t=$(date +%s)
  timeout -k 10 "$s" "$@" >>"$out/$f" 2>&1
  echo "rc $? wall $(($(date +%s) - t)) s" >>"$out/$f"
}
{
  nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv 2>&1
  echo "checked: $("$bin/icedem" --version 2>&1)"
  [ -n "$base" ] && echo "baseline: $("$base" --version 2>&1)"
} >"$out/gpu.txt"

step tests.txt 120 "$bin/icedem_tests" --gtest_filter='*/cuda:*Cuda*' --gtest_brief=1
step render.txt 60 env ICEDEM_TEST_DATA="$PWD/tests/data" "$bin/icedem_gpu_render_tests" --gtest_brief=1
step render.txt 60 env ICEDEM_GOLDEN_DIR="$PWD/tests/golden" "$bin/icedem_render_tests" --gtest_brief=1
# The kick fused into the force pass (numerics.fused_kick, recomputed shares) against the kick's
# pass of its own, both in each run and again in the other order: the rigs' openings, then the
# 1.6e7-particle sheet.
for round in 1 2; do
  fk=(off on)
  [ "$round" = 2 ] && fk=(on off)
  for scene in jackup-truss jackup-cylinders; do
    step fused.txt 90 "$bin/icedem" bench --backend cuda -n 100000 --steps 400 --no-phases --scene "scenes/$scene.toml" \
      --bond-shares recomputed --fused-kick "${fk[@]}" --json "$out/$scene-fused-r$round.json"
  done
done
step fused.txt 150 "$bin/icedem" bench --backend cuda -n 16000000 --steps 200 --no-phases --bond-shares recomputed \
  --fused-kick off on --json "$out/sheet16M-fused.json"

# scene | particles of the bench sheet beside it | timed steps
# (the cylinder rig: legs of 4 m diameter on a scene past "auto"'s threshold, whose cost with recomputed
# shares the truss scene's bucketed members do not show)
cases=("jackup-truss|100000|400" "jackup-cylinders|100000|400" "quickstart|3420|2000" "jz20-2-cone|85056|1000")
# The CUDA threads a particle (numerics.particle_lanes): each width on a case in one run, then
# in the reverse order (the widths "auto" should take for each size); the small cases first.
lane_cases=("quickstart|3420|2000|1 2 4 8 16 32" "jz20-2-cone|85056|1000|1 2 4 8" "jackup-truss|100000|400|1 2 4")
for c in "${lane_cases[@]}"; do
  IFS='|' read -r scene n steps widths <<<"$c"
  read -ra up <<<"$widths"
  down=()
  for ((k = ${#up[@]} - 1; k >= 0; k--)); do down+=("${up[k]}"); done
  step lanes.txt 90 "$bin/icedem" bench --backend cuda -n "$n" --steps "$steps" --no-phases --scene "scenes/$scene.toml" \
    --lanes "${up[@]}" --json "$out/$scene-lanes-r1.json"
  step lanes.txt 90 "$bin/icedem" bench --backend cuda -n "$n" --steps "$steps" --no-phases --scene "scenes/$scene.toml" \
    --lanes "${down[@]}" --json "$out/$scene-lanes-r2.json"
done
# Both bond-share modes in each run (the order swapped in the second round): which one "auto"
# should take for a scene of this size with these legs. The baseline times both too where it
# takes --bond-shares (its default alone where it does not), so that each mode has its ratio.
base_shares=0
[ -n "$base" ] && "$base" bench --help 2>&1 | grep -q -- '--bond-shares' && base_shares=1
for round in 1 2; do
  modes=(gathered recomputed)
  [ "$round" = 2 ] && modes=(recomputed gathered)
  base_modes=()
  [ "$base_shares" = 1 ] && base_modes=(--bond-shares "${modes[@]}")
  for c in "${cases[@]}"; do
    IFS='|' read -r scene n steps <<<"$c"
    step bench.txt 90 "$bin/icedem" bench --backend cuda -n "$n" --steps "$steps" --scene "scenes/$scene.toml" \
      --bond-shares "${modes[@]}" --json "$out/$scene-checked-r$round.json"
    [ -n "$base" ] && step bench.txt 60 "$base" bench --backend cuda -n "$n" --steps "$steps" --no-phases \
      --scene "$base_scenes/$scene.toml" "${base_modes[@]}"
  done
done
step big.txt 180 "$bin/icedem" bench --backend cuda -n 16000000 --steps 200 --no-phases --bond-shares gathered recomputed \
  --json "$out/sheet16M-checked.json"
[ -n "$base" ] && step big.txt 120 "$base" bench --backend cuda -n 16000000 --steps 200 --no-phases
for size in 1920x1080 3840x2160; do
  step frames.txt 60 "$bin/icedem" bench --backend cuda -n 1000 --steps 20 --no-phases --scene scenes/jackup-truss.toml \
    --render "$size" --render-frames 20 --render-spheres compute raster  # both ways, side by side
done
# The baseline's frame in the same call (its own renderer and scenes), for the ratio.
[ -n "$base" ] && step frames.txt 60 "$base" bench --backend cuda -n 1000 --steps 20 --no-phases \
  --scene "$base_scenes/jackup-truss.toml" --render 1920x1080 --render-frames 20
echo "wall $(($(date +%s) - start)) s of $budget" >>"$out/gpu.txt"
grep -hE "PASSED|FAILED|SKIPPED|^== skipped" "$out"/tests.txt "$out"/render.txt
grep -hE "^== skipped|particle-steps|cuda  " "$out"/fused.txt "$out"/bench.txt "$out"/lanes.txt "$out"/big.txt | cut -c1-130
grep -h "render " "$out"/frames.txt
