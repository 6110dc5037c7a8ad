#!/usr/bin/env bash
# The paper's single-leg study at full size (docs/validation.md, "The paper's single-leg
# study at full size"): the ice's thickness, flexural strength and drift speed, three values
# each, every case an ensemble of three members, on one open-truss leg (scenes/truss-leg.toml)
# and one cylindrical leg (scenes/cylinder-leg.toml), each the front leg of its rig in a
# 40 m x 40 m cut of the rig's sheet; and the base case on the rig's whole 100 m x 90 m sheet
# (`--only-leg leg1`), which measures what the cut changes. In stages that fit a limited
# device call:
#   scripts/gpu-study.sh ICEDEM OUT_ROOT SECONDS [PACK]
# runs the stages below in order for at most SECONDS of wall time; a stage starts only when
# its estimate (seconds on one H100 or H200) fits what is left. A complete stage (its
# study.json or ensemble.json with every member) is skipped; an incomplete one starts again
# from nothing (--force: a stage is a few minutes). With PACK, the results without checkpoints
# and films go into the archive PACK (.tar.xz). STAGES (names, space-separated) picks stages;
# BACKEND (default cuda) and DURATION (default each scene's 10 s) are there for a smoke run on
# the CPU.
# Each thickness and flexural strength takes the bond strength factors that `icedem calibrate`
# found for that ice (the Table 3 ice at D = 0.25 m, as the quickstart's:
# docs/validation/calibration-quickstart-thickness{0.75,1.0}.json and
# calibration-quickstart-flexural{0.6,1.1}MPa.json); the current moves with the drift.
set -u
icedem=${1:?usage: scripts/gpu-study.sh ICEDEM OUT_ROOT SECONDS [PACK]}
root=${2:?usage}
budget=${3:?usage}
pack=${4:-}
backend=${BACKEND:-cuda}
if [ -n "$pack" ] && [ -e "$pack" ]; then
  echo "gpu-study: $pack exists; give a new archive name" >&2
  exit 2
fi
here=$(cd "$(dirname "$0")/.." && pwd)
start=$(date +%s)
speed=(--vary drive.speed=0.5,1.0,1.5 --link 'water.current=[0.5,0],[1.0,0],[1.5,0]')
thickness=(--vary sheet.thickness=0.5,0.75,1.0 --link ice.tensile_factor=1.1232,1.0000,1.0654
  --link ice.shear_factor=0.8104,0.8441,0.8186 --link ice.compressive_factor=1.6208,1.6881,1.6372)
strength=(--vary ice.flexural_strength=0.6e6,0.85e6,1.1e6 --link ice.tensile_factor=1.1279,1.1232,1.1232
  --link ice.shear_factor=0.7672,0.8104,0.6126 --link ice.compressive_factor=1.5343,1.6208,1.2252)
# name | scene | what: a study axis (speed, thickness, strength) or "whole LEG" | estimate s
# (the study stages measured on an H200 at 3ccc9cf, with a margin of 12-15%: thickness 124-125
# s, speed and strength 82-83 s; the whole-sheet stages on an H100 at 9e9b33d, members of 52-55 s:
# about 165 s a stage)
stages=(
  "truss-leg-thickness|truss-leg|thickness|140"
  "cylinder-leg-thickness|cylinder-leg|thickness|140"
  "truss-leg-speed|truss-leg|speed|95"
  "cylinder-leg-speed|cylinder-leg|speed|95"
  "truss-leg-strength|truss-leg|strength|95"
  "cylinder-leg-strength|cylinder-leg|strength|95"
  "truss-leg-whole-sheet|jackup-truss|whole leg1|185"
  "cylinder-leg-whole-sheet|jackup-cylinders|whole leg1|185"
)
complete() {  # DIR: every case (a study) or every member (an ensemble) finished
  python3 - "$1" <<'PY'
import json, os, sys
d = sys.argv[1]
try:
    if os.path.exists(f"{d}/study.json"):
        s = json.load(open(f"{d}/study.json"))
        cases = s["cases"]
        ok = bool(cases) and all(c.get("status") == "ok" for c in cases)
    else:
        e = json.load(open(f"{d}/ensemble.json"))
        ok = len(e["members_ok"]) == e["members"]
except (OSError, KeyError, ValueError):
    ok = False
sys.exit(0 if ok else 1)
PY
}
mkdir -p "$root"
for s in "${stages[@]}"; do
  IFS='|' read -r name scene what estimate <<<"$s"
  if [ -n "${STAGES:-}" ] && ! grep -qw -- "$name" <<<"$STAGES"; then continue; fi
  dir="$root/$name"
  if [ -d "$dir" ] && complete "$dir"; then
    echo "stage $name: complete"
    continue
  fi
  left=$((budget - ($(date +%s) - start)))
  if [ "$left" -lt "$estimate" ]; then
    echo "stage $name: not started (${left} s left, about ${estimate} s needed)"
    continue
  fi
  common=(--backend "$backend" --set render.enabled=false --out "$dir")
  [ -e "$dir" ] && common+=(--force)
  echo "stage $name: ${left} s left"
  case "$what" in
    whole\ *)
      timeout -s TERM -k 60 "$left" "$icedem" run "$here/scenes/$scene.toml" --only-leg "${what#whole }" \
        --members 3 --parallel 1 --duration "${DURATION:-10}" "${common[@]}"
      ;;
    *)
      declare -n axis="$what"
      timeout -s TERM -k 60 "$left" "$icedem" sweep "$here/scenes/$scene.toml" "${axis[@]}" --members 3 --parallel 1 \
        ${DURATION:+--duration "$DURATION"} "${common[@]}"
      unset -n axis
      ;;
  esac
  echo "stage $name: exit $?"
done
if [ -n "$pack" ]; then
  tar -C "$root" --exclude=checkpoint.bin --exclude='*.mp4' -cJf "$pack" . && echo "results (no checkpoints) in $pack"
fi
