#!/usr/bin/env bash
# Where a scene's legs cost the force pass on the GPU, line by line: Nsight Compute (ncu)
# collects one launch of the force pass (`particle_` kernels) in the scene's bench case with
# its legs and one in the case without them, with the source counters (warp stall samples and
# instructions executed a SASS instruction, mapped to the CUDA lines where the binary was
# built with -lineinfo) beside the speed-of-light, occupancy, launch and warp-state sections.
# Writes legs.ncu-rep and no-legs.ncu-rep, each one's details page (details-*.txt), its
# source page as CSV (source-*.csv, some MB) and that page summed by file and line
# (source-*-summary.txt, bench/source_counters_summary.py), for reading the two side by side.
#
#   bench/gpu_source_profile.sh ICEDEM OUT_DIR [SCENE N STEPS SHARES]
#
# ICEDEM: a binary built with CMAKE_CUDA_FLAGS=-lineinfo for the CUDA lines (without it the
# SASS only). SCENE (default quickstart), N: the bench's sheet before the scene (default
# 3420), STEPS a case (default 60), SHARES the bond-share mode (default recomputed, with the
# fused kick). Run from the tree's root (the scenes). OUT_DIR must be new or empty.
set -u
icedem=${1:?usage: bench/gpu_source_profile.sh ICEDEM OUT_DIR [SCENE N STEPS SHARES]}
out=${2:?usage}
scene=${3:-quickstart}
n=${4:-3420}
steps=${5:-60}
shares=${6:-recomputed}
warmup=20
command -v ncu >/dev/null || { echo "gpu_source_profile: no ncu on this machine" >&2; exit 2; }
if [ -e "$out" ] && [ -n "$(ls -A "$out" 2>/dev/null)" ]; then
  echo "gpu_source_profile: $out is not empty; give a new folder" >&2
  exit 2
fi
mkdir -p "$out" || exit 2
args=(bench --backend cuda -n "$n" --warmup "$warmup" --steps "$steps" --no-phases --scene "scenes/$scene.toml"
  --bond-shares "$shares")
[ "$shares" = recomputed ] && args+=(--fused-kick on)
# The bench runs three cases in turn (the sheet, the scene with its legs, the scene without),
# each its warmup and its steps, one force pass a step: the launch halfway into a case's steps.
per_case=$((warmup + steps))
declare -A skip=([legs]=$((per_case + warmup + steps / 2)) [no-legs]=$((2 * per_case + warmup + steps / 2)))
for c in legs no-legs; do
  ncu --clock-control none --kernel-name regex:particle_ --launch-skip "${skip[$c]}" --launch-count 1 \
    --import-source yes --section SourceCounters --section SpeedOfLight --section Occupancy \
    --section LaunchStats --section WarpStateStats --section SchedulerStats --section MemoryWorkloadAnalysis \
    -o "$out/$c" "$icedem" "${args[@]}" >"$out/ncu-$c.txt" 2>&1
  ncu --import "$out/$c.ncu-rep" --page details >"$out/details-$c.txt" 2>&1
  ncu --import "$out/$c.ncu-rep" --page source --csv --print-source cuda,sass >"$out/source-$c.csv" 2>"$out/source-$c.err" ||
    ncu --import "$out/$c.ncu-rep" --page source --csv --print-source sass >"$out/source-$c.csv" 2>>"$out/source-$c.err"
  python3 "$(dirname "$0")/source_counters_summary.py" "$out/source-$c.csv" 40 >"$out/source-$c-summary.txt" 2>&1
done
for c in legs no-legs; do
  echo "== $c: $(grep -m1 -o 'particle_[a-z_]*' "$out/details-$c.txt")"
  grep -E "Duration|Registers Per Thread|Achieved Occupancy|Warp Cycles Per Issued|Executed Instructions  " "$out/details-$c.txt"
done
