#!/usr/bin/env bash
# The validation runs of the corrected model (docs/validation.md) as continuing ensembles, in
# pieces that fit a limited device call:
#   scripts/gpu-validation.sh ICEDEM OUT_ROOT SECONDS [PACK]
# runs the stages below in order for at most SECONDS of wall time, and with PACK writes every
# stage's results without the checkpoints to the archive PACK (.tar.xz: a few MB) to carry
# them to another machine. Members run one at a time:
# two JZ20-2 members (85,056 particles) at once on one H100 ran at 0.88 times the throughput
# of one after the other (docs/performance.md, "Ensemble members at once"), and one at a time
# a call's limit stops one member only. A JZ20-2 member of 30 s takes about 145 s on an H100. A stage whose ensemble is
# complete is skipped; an unfinished one continues (`icedem run --members` on its own folder
# keeps finished members and resumes interrupted ones from the checkpoint written at
# SIGTERM). Finished members' folders may be copied back and forth between calls; the
# checkpoint.bin files are not needed for finished members. The ensembles kept in
# docs/validation/ensembles/ are such folders: copy them into OUT_ROOT first
# (cp -a docs/validation/ensembles/. OUT_ROOT/) and their stages continue where they stopped.
# STAGES (names, space-separated) picks stages; the others are not started. Without the kept
# ensembles in OUT_ROOT, a call without STAGES would start their stages again from nothing.
set -u
icedem=${1:?usage: scripts/gpu-validation.sh ICEDEM OUT_ROOT SECONDS}
root=${2:?usage}
budget=${3:?usage}
pack=${4:-}
if [ -n "$pack" ] && [ -e "$pack" ]; then
  echo "gpu-validation: $pack exists; give a new archive name" >&2
  exit 2
fi
here=$(cd "$(dirname "$0")/.." && pwd)
start=$(date +%s)
# name | scene | members | at once | duration s | extra --set KEY=VALUE, space-separated (pile
# modes: k = m (2 pi f)^2, m = 2.0e5 kg; the resolution pair: the 12 m sheet of
# docs/validation.md "Resolution", at the scene's h/D = 2.56 and at h/D = 4 with the factors of
# docs/validation/calibration-jz20-2-cone-hd4.json; beyond level ice, the spread of the single
# runs of docs/validation.md: pack ice on the cylinder rig over the scene's 40 s, about 3
# minutes a member on an H100, and the ridge on the truss rig to the end of the keel's passage
# at 41 s, 549 s a member at 941fccd, so that one member fills a call of 10 minutes: run it
# as `scripts/device-call.sh 580 0 validation`, one call a member; an interrupted member
# resumes only on the same warm machine: its checkpoint, 312 MB, does not come back)
stages=(
  "jz20-2-compliant-1.59Hz|jz20-2-cone|5|1|30|"
  "jz20-2-rigid|jz20-2-cone|5|1|30|legs.0.compliant.enabled=false"
  "jackup-truss-40s|jackup-truss|3|1|40|"
  "jackup-cylinders-40s|jackup-cylinders|3|1|40|"
  "jz20-2-compliant-0.80Hz|jz20-2-cone|3|1|30|legs.0.compliant.stiffness=5.053e6"
  "jz20-2-compliant-3.20Hz|jz20-2-cone|3|1|30|legs.0.compliant.stiffness=8.085e7"
  "jz20-2-12m-hd2.56-16s|jz20-2-cone|3|1|16|sheet.length=12 sheet.x=8"
  "jz20-2-12m-hd4-16s|jz20-2-cone|3|1|16|sheet.length=12 sheet.x=8 sheet.particle_diameter=0.0575 ice.tensile_factor=1.0673 ice.shear_factor=0.6210 ice.compressive_factor=1.2420"
  "pack-cylinders-40s|pack-cylinders|3|1|40|"
  "ridge-truss-41s|ridge-truss|3|1|41|"
)
mkdir -p "$root"
for s in "${stages[@]}"; do
  IFS='|' read -r name scene members parallel duration extra <<<"$s"
  if [ -n "${STAGES:-}" ] && ! grep -qw -- "$name" <<<"$STAGES"; then continue; fi
  dir="$root/$name"
  if [ -s "$dir/ensemble.json" ] && python3 -c "import json,sys; e=json.load(open(sys.argv[1])); sys.exit(0 if len(e['members_ok']) == e['members'] else 1)" "$dir/ensemble.json"; then
    echo "stage $name: complete"
    continue
  fi
  left=$((budget - ($(date +%s) - start)))
  if [ $left -lt 60 ]; then
    echo "stage $name: not started (${left} s left)"
    break
  fi
  sets=(--set render.enabled=false)
  for kv in $extra; do sets+=(--set "$kv"); done
  echo "stage $name: $members members of $duration s, ${left} s left"
  timeout -s TERM -k 60 "$left" "$icedem" run "$here/scenes/$scene.toml" --members "$members" --parallel "$parallel" --duration "$duration" \
    --backend cuda "${sets[@]}" --out "$dir"
  echo "stage $name: exit $?"
done
if [ -n "$pack" ]; then
  tar -C "$root" --exclude=checkpoint.bin --exclude='*.mp4' -cJf "$pack" . && echo "results (no checkpoints) in $pack"
fi
