#!/usr/bin/env bash
# Where a small scene's step goes on the GPU: Nsight Compute (ncu) times every kernel of a
# short `icedem bench --scene` run (one metric, one pass a kernel: the kernels' own durations,
# without the gaps between launches), and reads the force pass's sections (speed of light,
# occupancy, launch, warp states) on a few of its launches; the same bench run without ncu
# gives the step's wall time, so that the step minus its kernels is the launch overhead.
# Each case in each bond-share mode (with the fused kick where the mode is recomputed).
#
#   bench/gpu_profile.sh ICEDEM OUT_DIR [SCENE|N|STEPS|NCU_STEPS ...]
#
# Run from the tree's root (the scenes). OUT_DIR must be new or empty. Writes, per case and
# mode, CASE-MODE.durations.csv (NCU_STEPS steps a case; the bench alone STEPS) (ncu's CSV: one row a kernel launch), CASE-MODE.sections.txt
# and CASE-MODE.bench.json, and profile.txt, the summary: per kernel name, launches and mean
# microseconds, and the bench's microseconds a step.
set -u
icedem=${1:?usage: bench/gpu_profile.sh ICEDEM OUT_DIR [SCENE|N|STEPS|NCU_STEPS ...]}
out=${2:?usage}
shift 2
cases=("$@")
[ ${#cases[@]} -eq 0 ] && cases=("quickstart|3420|2000|100" "jz20-2-cone|85056|1000|60")
command -v ncu >/dev/null || { echo "gpu_profile: no ncu on this machine" >&2; exit 2; }
if [ -e "$out" ] && [ -n "$(ls -A "$out" 2>/dev/null)" ]; then
  echo "gpu_profile: $out is not empty; give a new folder" >&2
  exit 2
fi
mkdir -p "$out" || exit 2
summary=$out/profile.txt
for c in "${cases[@]}"; do
  IFS='|' read -r scene n steps ncu_steps <<<"$c"
  skip=$((ncu_steps + 20 + ncu_steps / 2))  # the force pass's launches: into the scene's case with its legs
  for mode in gathered recomputed; do
    tag=$scene-$mode
    args=(bench --backend cuda -n "$n" --warmup 20 --no-phases --scene "scenes/$scene.toml" --bond-shares "$mode")
    [ "$mode" = recomputed ] && args+=(--fused-kick on)
    "$icedem" "${args[@]}" --steps "$steps" --json "$out/$tag.bench.json" >"$out/$tag.bench.txt" 2>&1
    args+=(--steps "$ncu_steps")
    ncu --clock-control none --csv --metrics gpu__time_duration.sum "$icedem" "${args[@]}" \
      >"$out/$tag.durations.csv" 2>"$out/$tag.ncu.err"
    ncu --clock-control none --kernel-name regex:particle_ --launch-skip "$skip" --launch-count 2 \
      --section SpeedOfLight --section Occupancy --section LaunchStats --section WarpStateStats \
      --section SchedulerStats --section MemoryWorkloadAnalysis "$icedem" "${args[@]}" \
      >"$out/$tag.sections.txt" 2>&1
    {
      echo "== $tag (n $n; bench $steps steps a case, ncu $ncu_steps)"
      python3 - "$out/$tag.durations.csv" "$out/$tag.bench.json" <<'PY'
import csv, json, sys, collections
rows = [r for r in csv.reader(l for l in open(sys.argv[1]) if l.startswith('"'))]
head, rows = rows[0], rows[1:]
k, v, u = head.index("Kernel Name"), head.index("Metric Value"), head.index("Metric Unit")
scale = {"ns": 1e-3, "nsecond": 1e-3, "us": 1.0, "usecond": 1.0, "ms": 1e3, "msecond": 1e3}
d = collections.OrderedDict()
for r in rows:
    name = r[k].split("(")[0].replace("void ", "")  # the functor stays: for_each_kernel<icedem::KickDrift>
    d.setdefault(name, []).append(float(r[v].replace(",", "")) * scale.get(r[u], float("nan")))
for name, t in d.items():
    print(f"  {name:40s} {len(t):6d} launches, mean {sum(t)/len(t):8.2f} us, min {min(t):8.2f}")
# The bench runs three cases in turn (the sheet, the scene with its legs, without), each of
# as many steps: the force pass's launches in thirds, one a case.
passes = [t for name, t in d.items() if "particle_" in name]
if passes:
    t = passes[0]
    third = len(t) // 3
    for c, part in zip(("sheet", "scene", "scene (no legs)"), (t[:third], t[third:2 * third], t[2 * third:])):
        if part:
            print(f"  force pass, {c:16s} mean {sum(part)/len(part):8.2f} us over {len(part)} launches")
    print(f"  all kernels: {sum(sum(t) for t in d.values()):.1f} us")
try:
    for r in json.load(open(sys.argv[2]))["results"]:
        print(f"  bench {r['case']:40s} {1e3 * r['ms_per_step']:8.2f} us a step, {r['particle_steps_per_s']:.4g} p-steps/s, lanes {r['particle_lanes']}")
except (OSError, ValueError, KeyError) as e:
    print("  bench json:", e)
PY
    } >>"$summary"
  done
done
cat "$summary"
