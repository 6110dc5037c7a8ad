#!/usr/bin/env bash
# Makes the README gallery in media/ from finished runs (under 5 MB in all):
#   out/quickstart        (scripts/quickstart.sh, or icedem run scenes/quickstart.toml)
#   out/jackup-truss-1s   (icedem run scenes/jackup-truss.toml --duration 1 --set render.enabled=true
#                          --set render.width=1920 --set render.height=1080 --out out/jackup-truss-1s, on a GPU)
# Usage: scripts/make_media.sh [quickstart_run] [jackup_run]
set -euo pipefail
cd "$(dirname "$0")/.."
qs=${1:-out/quickstart}
jt=${2:-out/jackup-truss-1s}
mkdir -p media
ffmpeg -loglevel error -y -ss 5 -i "$qs/video.mp4" -frames:v 1 -vf scale=960:-2 -q:v 3 media/quickstart-5s.jpg
build/app/icedem render "$qs" --camera top --color floe --width 960 --height 540 --format mp4 --force >/dev/null  # this script's own render, remade
ffmpeg -loglevel error -y -ss 5.5 -i "$qs/render_top_floe.mp4" -frames:v 1 -q:v 3 media/quickstart-floes-top.jpg
ffmpeg -loglevel error -y -i "$qs/video.mp4" -vf scale=640:-2 -c:v libx264 -crf 28 -preset slow -an \
  -movflags +faststart media/quickstart.mp4
if [ -f "$jt/video.mp4" ]; then
  ffmpeg -loglevel error -y -ss 0.9 -i "$jt/video.mp4" -frames:v 1 -vf scale=960:-2 -q:v 3 media/jackup-truss.jpg
fi
du -ch media/* | tail -1
