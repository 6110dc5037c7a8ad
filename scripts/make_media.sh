#!/usr/bin/env bash
# Makes the README gallery in media/ from finished runs (under 10 MB in all; the rigs' 75 s
# films are those runs' videos re-encoded at CRF 30):
#   out/quickstart        (scripts/quickstart.sh, or icedem run scenes/quickstart.toml)
#   out/jackup-truss-1s   (icedem run scenes/jackup-truss.toml --duration 1 --set render.enabled=true
#                          --set render.width=1920 --set render.height=1080 --out out/jackup-truss-1s, on a GPU)
#   out/cone-side         (the cone-small ensemble's member 000 at h/D = 2.56 with its side film, docs/validation.md:
#                          icedem run scenes/cone-small.toml --duration 6 --set render.enabled=true --set render.camera=side
#                          --set render.width=960 --set render.height=540 --set sheet.particle_diameter=0.09
#                          --set ice.tensile_factor=1.8748 --set ice.shear_factor=0.7900 --set ice.compressive_factor=1.5801
#                          --set sheet.offset_along=-0.012048897961127946 --set sheet.offset_across=-0.05667853376594606
#                          --out out/cone-side)
#   out/pack-cylinders    (the full-size pack-ice run of docs/validation.md, "Beyond level ice at full size", on a GPU)
#   out/ridge-truss-30s   (scripts/gpu-films.sh's stage ridge-truss-30s-quad, on a GPU)
#   out/jz20-2-side       (scripts/gpu-films.sh's stage jz20-2-cone-side-30s, on a GPU)
#   out/jackup-truss-75s  (the truss rig's 75 s run with its 540p film, docs/validation.md, on a GPU)
#   out/jackup-truss-44s-quad (scripts/gpu-films.sh's stage jackup-truss-44s-quad, on a GPU)
#   out/jackup-cylinders-34s-quad (scripts/gpu-films.sh's stage jackup-cylinders-34s-quad, on a GPU)
#   out/ridge-truss-60s-quad (scripts/gpu-films.sh's stage ridge-truss-60s-quad, on a GPU: the keel's passage)
# Usage: scripts/make_media.sh [quickstart_run] [jackup_run] [cone_side_run] [pack_cylinders_run]
#                              [ridge_truss_run] [jz20_2_side_run] [jackup_truss_75s_run]
#                              [jackup_truss_quad_run] [jackup_cylinders_quad_run] [ridge_truss_passage_run]
set -euo pipefail
cd "$(dirname "$0")/.."
qs=${1:-out/quickstart}
jt=${2:-out/jackup-truss-1s}
cs=${3:-out/cone-side}
pc=${4:-out/pack-cylinders}
rt=${5:-out/ridge-truss-30s}
jz=${6:-out/jz20-2-side}
t75=${7:-out/jackup-truss-75s}
tq=${8:-out/jackup-truss-44s-quad}
cq=${9:-out/jackup-cylinders-34s-quad}
rp=${10:-out/ridge-truss-60s-quad}
mkdir -p media
ffmpeg -loglevel error -y -ss 5 -i "$qs/video.mp4" -frames:v 1 -vf scale=960:-2 -q:v 3 media/quickstart-5s.jpg
build/app/icedem render "$qs" --camera top --color floe --width 960 --height 540 --format mp4 --force >/dev/null  # this script's own render, remade
ffmpeg -loglevel error -y -ss 5.5 -i "$qs/render_top_floe.mp4" -frames:v 1 -q:v 3 media/quickstart-floes-top.jpg
ffmpeg -loglevel error -y -i "$qs/video.mp4" -vf scale=640:-2 -c:v libx264 -crf 28 -preset slow -an \
  -movflags +faststart media/quickstart.mp4
if [ -f "$jt/video.mp4" ]; then
  ffmpeg -loglevel error -y -ss 0.9 -i "$jt/video.mp4" -frames:v 1 -vf scale=960:-2 -q:v 3 media/jackup-truss.jpg
fi
if [ -f "$cs/video.mp4" ]; then
  ffmpeg -loglevel error -y -ss 3.3 -i "$cs/video.mp4" -frames:v 1 -q:v 3 media/cone-small-hd2.56-side-3.3s.jpg
  ffmpeg -loglevel error -y -i "$cs/video.mp4" -vf scale=640:-2 -c:v libx264 -crf 30 -preset slow -an \
    -movflags +faststart media/cone-small-hd2.56-side-6s.mp4
fi
if [ -f "$pc/video.mp4" ]; then
  ffmpeg -loglevel error -y -ss 30 -i "$pc/video.mp4" -frames:v 1 -q:v 6 media/pack-cylinders-30s-quad.jpg
  ffmpeg -loglevel error -y -ss 28 -i "$pc/video.mp4" -t 12 -c:v libx264 -crf 33 -preset slow -an -movflags +faststart \
    media/pack-cylinders-28-40s-540p.mp4
fi
if [ -f "$rt/video.mp4" ]; then
  ffmpeg -loglevel error -y -ss 23 -i "$rt/video.mp4" -frames:v 1 -q:v 6 media/ridge-truss-23s-quad.jpg
  ffmpeg -loglevel error -y -ss 19 -i "$rt/video.mp4" -t 8 -c:v libx264 -crf 33 -preset slow -an -movflags +faststart \
    media/ridge-truss-19-27s-quad.mp4
fi
if [ -f "$jz/video.mp4" ]; then
  ffmpeg -loglevel error -y -ss 20 -i "$jz/video.mp4" -frames:v 1 -q:v 4 media/jz20-2-cone-side-20s.jpg
  ffmpeg -loglevel error -y -i "$jz/video.mp4" -vf scale=640:-2 -c:v libx264 -crf 32 -preset slow -an \
    -movflags +faststart media/jz20-2-cone-side-30s.mp4
fi
if [ -f "$t75/video.mp4" ]; then
  ffmpeg -loglevel error -y -i "$t75/video.mp4" -vf scale=960:-2 -c:v libx264 -crf 34 -preset slow -an \
    -movflags +faststart media/jackup-truss-75s-540p.mp4
  ffmpeg -loglevel error -y -ss 38 -i "$t75/video.mp4" -t 8 -vf scale=960:-2 -c:v libx264 -crf 30 -preset slow -an \
    -movflags +faststart media/jackup-truss-jam-38-46s-540p.mp4
fi
# rear_peak RUN: the moment of the rear legs' largest load (leg2's or leg3's Fx_max in the run's
# loads.csv), where the ice between the legs is seen in the quad films; and a start 3 s before it.
rear_peak() {
  python3 - "$1/loads.csv" <<'PY'
import csv, sys
best = (0.0, -1.0)
for r in csv.DictReader(open(sys.argv[1])):
    for leg in ("leg2", "leg3"):
        f = float(r[leg + "_Fx_max_N"])
        if f > best[1]:
            best = (float(r["time_s"]), f)
print(f"{best[0]:.1f} {max(0.0, best[0] - 3):.1f}")
PY
}
# The rigs in the quad layout at their rear legs' peaks: a still there and a 6 s clip around it.
for rig in "jackup-truss|$tq" "jackup-cylinders|$cq"; do
  IFS='|' read -r name run <<<"$rig"
  [ -f "$run/video.mp4" ] || continue
  read -r peak start <<<"$(rear_peak "$run")"
  echo "$name: the rear legs' peak at $peak s"
  ffmpeg -loglevel error -y -ss "$peak" -i "$run/video.mp4" -frames:v 1 -q:v 6 "media/$name-rear-peak-quad.jpg"
  ffmpeg -loglevel error -y -ss "$start" -i "$run/video.mp4" -t 6 -c:v libx264 -crf 33 -preset slow -an \
    -movflags +faststart "media/$name-rear-peak-quad.mp4"
done
# The ridge's keel passing the rig: a still at the rear legs' peak and the 8 s before it (the
# keel's crest and back half on the front leg, the rubble reaching the rear legs).
if [ -f "$rp/video.mp4" ]; then
  read -r peak _ <<<"$(rear_peak "$rp")"
  start=$(python3 -c "import sys; print(f'{max(0.0, float(sys.argv[1]) - 7):.1f}')" "$peak")
  echo "ridge-truss: the rear legs' peak at $peak s"
  ffmpeg -loglevel error -y -ss "$peak" -i "$rp/video.mp4" -frames:v 1 -q:v 6 media/ridge-truss-passage-rear-peak-quad.jpg
  ffmpeg -loglevel error -y -ss "$start" -i "$rp/video.mp4" -t 8 -c:v libx264 -crf 33 -preset slow -an \
    -movflags +faststart media/ridge-truss-passage-quad.mp4
  # The sheet behind the ridge at 57.1 s: from the film segment that holds that moment (a run
  # resumed at T writes video_from_Ts.mp4 beside video.mp4).
  at=57.1 seg="$rp/video.mp4" from=0
  for f in "$rp"/video_from_*s.mp4; do
    [ -f "$f" ] || continue
    t0=$(basename "$f" .mp4); t0=${t0#video_from_}; t0=${t0%s}
    if python3 -c "import sys; t, a, f = map(float, sys.argv[1:]); sys.exit(not f < t <= a)" "$t0" "$at" "$from"; then
      seg=$f from=$t0
    fi
  done
  offset=$(python3 -c "import sys; print(f'{float(sys.argv[1]) - float(sys.argv[2]):.2f}')" "$at" "$from")
  ffmpeg -loglevel error -y -ss "$offset" -i "$seg" -frames:v 1 -q:v 9 media/ridge-truss-57s-quad.jpg
fi
du -ch media/* | tail -1
