#!/usr/bin/env bash
# One device call (run from the tree's root on the GPU machine, after `. .gl/prologue.sh`):
# unpacks the binaries that scripts/device-pack.sh put in .gpu/, runs bench/gpu_checks.sh once
# a machine (CHECKS seconds; 0: none), then continues the stages of scripts/gpu-validation.sh
# (WHAT = validation), scripts/gpu-films.sh (WHAT = films) or scripts/gpu-study.sh (WHAT =
# study, the single-leg study at full size) for the rest of TOTAL seconds.
# Their folders live in /tmp on the device, so a later call on the same (warm) machine
# continues interrupted members and films from their checkpoints; on a fresh machine the
# validation stages start from the kept ensembles (docs/validation/ensembles/) and from
# .gpu/val-back.tar.xz when one was carried. Results come back in $OUT: checks.tar.xz,
# val.tar.xz (no checkpoints), the films with their results, study.tar.xz (the study's
# results; a study stage is a few minutes and starts again from nothing when a call cut it).
#   bash scripts/device-call.sh TOTAL CHECKS [validation|films|study]
set -u
total=${1:?usage: scripts/device-call.sh TOTAL CHECKS [validation|films|study]}
checks=${2:?usage}
what=${3:-validation}
: "${OUT:?device-call: OUT, the folder that comes back from the device, is not set}"
start=$(date +%s)
bin=/tmp/icedem-bin
if [ ! -x $bin/icedem ] || [ "$(cat $bin/commit 2>/dev/null)" != "$(cat .gpu/commits.txt)" ]; then
  mkdir -p $bin
  for f in .gpu/*.xz; do
    b=$(basename "$f" .xz)
    xz -dc "$f" >"$bin/$b" && chmod +x "$bin/$b"
  done
  cp .gpu/commits.txt $bin/commit
fi
nvidia-smi --query-gpu=name,memory.used,memory.total --format=csv,noheader
$bin/icedem --version
if [ "$checks" -gt 0 ] && [ ! -e /tmp/icedem-checks/gpu.txt ]; then
  base=()  # a baseline binary and its commit's scenes, when device-pack.sh packed them
  if [ -x $bin/base-icedem ] && [ -f .gpu/base-scenes.tar ]; then
    mkdir -p /tmp/base-scenes && tar -C /tmp/base-scenes -xf .gpu/base-scenes.tar
    base=("$bin/base-icedem" /tmp/base-scenes/scenes)
  fi
  bash bench/gpu_checks.sh /tmp/icedem-checks "$checks" $bin "${base[@]}"
  tar -C /tmp -cJf "$OUT/checks.tar.xz" icedem-checks
fi
left=$((total - ($(date +%s) - start)))
case "$what" in
  validation)
    root=/tmp/icedem-val
    # Without the kept ensembles (scripts/device-slim.sh away films moves them) every kept
    # stage would start again from nothing: only the stages STAGES names then.
    if [ ! -d $root ] && ! ls docs/validation/ensembles/*/.icedem-ensemble >/dev/null 2>&1 && [ -z "${STAGES:-}" ]; then
      echo "device-call: docs/validation/ensembles/ is not here (slimmed away?); name the stages to run in STAGES" >&2
      exit 2
    fi
    if [ ! -d $root ]; then
      mkdir -p $root
      cp -a docs/validation/ensembles/. $root/
      [ -f .gpu/val-back.tar.xz ] && tar -C $root -xJf .gpu/val-back.tar.xz
    else
      echo "continuing in $root (warm machine)"
    fi
    bash scripts/gpu-validation.sh $bin/icedem $root "$left" "$OUT/val.tar.xz"
    ;;
  films)
    bash scripts/gpu-films.sh $bin/icedem /tmp/icedem-films "$left" "$OUT"
    ;;
  study)
    bash scripts/gpu-study.sh $bin/icedem /tmp/icedem-study "$left" "$OUT/study.tar.xz"
    ;;
  *)
    echo "device-call: $what: validation, films or study" >&2
    exit 2
    ;;
esac
echo "call wall $(($(date +%s) - start)) s"
