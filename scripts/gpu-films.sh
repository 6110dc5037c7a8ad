#!/usr/bin/env bash
# The full-size films of docs/validation.md and the README's gallery (the rigs in the quad
# layout through their jamming moments, the ridge meeting the truss rig, the JZ20-2 cone from
# the side) as stages that fit limited device calls:
#   scripts/gpu-films.sh ICEDEM OUT_ROOT SECONDS [PACK_DIR]
# runs the stages below in order for at most SECONDS of wall time. A finished stage (its
# summary.json covers the stage's duration) is skipped; an interrupted one (a checkpoint.bin,
# written at SIGTERM) resumes with `icedem run --resume`, which records the rest of its film as
# video_from_<t>s.mp4 beside video.mp4; a new one starts. With PACK_DIR, each stage's films and
# its results without checkpoints (summary, log, loads, jam.csv, floes) are copied there, the
# results as RUN.tar.xz (a few MB): the device's output folder. The stills and short clips of
# the gallery are cut from the films afterwards (scripts/make_media.sh, ffmpeg). FILM_STAGES
# (names separated by spaces) runs only those stages, in the order of the list below. A timed
# stage (its last field) starts only in a call that can hold it whole.
set -u
icedem=${1:?usage: scripts/gpu-films.sh ICEDEM OUT_ROOT SECONDS [PACK_DIR]}
root=${2:?usage}
budget=${3:?usage}
pack=${4:-}
here=$(cd "$(dirname "$0")/.." && pwd)
start=$(date +%s)
quad="render.enabled=true render.layout=quad render.width=960 render.height=540 render.crf=28"
# name | scene | duration s | --set KEY=VALUE, space-separated | seconds it needs in one call
# (a timed stage: its wall time is the measurement, so it is not split over calls; it starts
# only when that much is left; empty: any stage may resume in a later call)
stages=(
  "ridge-truss-30s-quad|ridge-truss|30|$quad"
  "ridge-truss-60s-quad|ridge-truss|60|$quad"  # the keel's whole passage, the scene's 60 s: two calls, the second resuming on the warm machine
  "jackup-truss-75s-quad|jackup-truss|75|$quad"
  # issue 20's run and issue 19's film share: the scene's 75 s with its 1920x1080, 30 fps film
  # at the renderer's defaults, and the same without a film (two calls on one warm machine)
  # (H200, 045f2d9: 456.7 s and 417.8 s)
  "jackup-truss-75s-1080p|jackup-truss|75|render.enabled=true render.width=1920 render.height=1080|540"
  "jackup-truss-75s-plain|jackup-truss|75|render.enabled=false|500"
  "jackup-truss-44s-quad|jackup-truss|44|$quad"  # to just past the jam of 41-43 s, where a call cannot hold 75 s
  "jackup-cylinders-75s-quad|jackup-cylinders|75|$quad"
  "jackup-cylinders-34s-quad|jackup-cylinders|34|$quad"  # past the rear leg's peak of 29 s (the 40 s run), where a call cannot hold 75 s
  "jz20-2-cone-side-30s|jz20-2-cone|30|render.enabled=true render.camera=side render.width=960 render.height=540 render.crf=28"
)
covered() {  # the run in $1 has a summary that reaches $2 simulated seconds
  [ -s "$1/summary.json" ] && python3 -c "import json,sys; s=json.load(open(sys.argv[1])); sys.exit(0 if s['simulated_s'] >= float(sys.argv[2]) - 1e-6 else 1)" "$1/summary.json" "$2"
}
mkdir -p "$root"
for s in "${stages[@]}"; do
  IFS='|' read -r name scene duration extra whole <<<"$s"
  if [ -n "${FILM_STAGES:-}" ] && [[ " $FILM_STAGES " != *" $name "* ]]; then continue; fi
  dir="$root/$name"
  if covered "$dir" "$duration"; then
    echo "stage $name: complete"
  else
    left=$((budget - ($(date +%s) - start)))
    if [ $left -lt 60 ]; then
      echo "stage $name: not started (${left} s left)"
      break
    fi
    if [ -n "$whole" ] && [ ! -s "$dir/checkpoint.bin" ] && [ $left -lt "$whole" ]; then
      echo "stage $name: not started (${left} s left; its wall time is measured, so it runs in one call of ${whole} s)"
      continue
    fi
    if [ -s "$dir/checkpoint.bin" ]; then
      echo "stage $name: resuming, ${left} s left"
      timeout -s TERM -k 60 "$left" "$icedem" run --resume "$dir"
    else
      sets=()
      for kv in $extra; do sets+=(--set "$kv"); done
      echo "stage $name: $duration s, ${left} s left"
      timeout -s TERM -k 60 "$left" "$icedem" run "$here/scenes/$scene.toml" --duration "$duration" --backend cuda \
        "${sets[@]}" --out "$dir"
    fi
    echo "stage $name: exit $?"
  fi
  if [ -n "$pack" ] && [ -d "$dir" ]; then
    mkdir -p "$pack"
    for v in "$dir"/*.mp4; do [ -f "$v" ] && cp "$v" "$pack/$name.$(basename "$v")"; done
    tar -C "$root" --exclude=checkpoint.bin --exclude='*.mp4' --exclude=vtk -cJf "$pack/$name.tar.xz" "$name"
  fi
  [ -n "${FILM_STAGES:-}" ] || covered "$dir" "$duration" || break  # the next stage waits for this one
done
