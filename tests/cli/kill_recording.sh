#!/usr/bin/env bash
# Claims: with only the wall-clock checkpoint interval set (output.checkpoint_wall_interval),
# a recording run killed with SIGKILL leaves (a) a video.mp4 that decodes up to its last
# fragment (at least one second of film, no error), and (b) a checkpoint from which
# `--resume` finishes the run with loads.csv byte-identical to an uninterrupted run.
set -eu
icedem=$1
scene=$2
tmp=$(mktemp -d)
trap 'kill -9 $pid 2>/dev/null || true; rm -rf "$tmp"' EXIT
pid=0
fail() { echo "FAIL: $*"; exit 1; }
command -v ffprobe >/dev/null || fail "ffprobe (Debian package ffmpeg) is needed to decode the film"
# 100 frames a simulated second: the film's first fragment (one second of film) is on disk
# after about 1.4 s of simulated time (the encoder holds about 40 frames back).
args=(--backend cpu --set time.duration=2.0 --set render.width=160 --set render.height=90 --set render.fps=100
      --set output.checkpoint_interval=0 --set output.snapshot_interval=0 --set output.checkpoint_wall_interval=0.3)
"$icedem" run "$scene" --out "$tmp/straight" "${args[@]}" >/dev/null
"$icedem" run "$scene" --out "$tmp/killed" "${args[@]}" >/dev/null &
pid=$!
# Kill once at least one fragment (one second of film, 100 frames) is on disk and a checkpoint exists.
for _ in $(seq 600); do
  frames=$(ffprobe -v error -count_frames -select_streams v:0 -show_entries stream=nb_read_frames -of csv=p=0 \
           "$tmp/killed/video.mp4" 2>/dev/null || true)
  [ -n "$frames" ] && [ "$frames" -ge 100 ] 2>/dev/null && [ -s "$tmp/killed/checkpoint.bin" ] && break
  sleep 0.2
done
kill -9 $pid
wait $pid 2>/dev/null || true
grep -q "^t = 2.000" "$tmp/killed/log.txt" && fail "the run finished before it was killed"
err=$(ffprobe -v error -count_frames -select_streams v:0 -show_entries stream=nb_read_frames -of csv=p=0 \
      "$tmp/killed/video.mp4" 2>&1 >/dev/null || true)
frames=$(ffprobe -v error -count_frames -select_streams v:0 -show_entries stream=nb_read_frames -of csv=p=0 \
         "$tmp/killed/video.mp4" 2>/dev/null)
[ "$frames" -ge 100 ] || fail "the killed run's video.mp4 decodes to $frames frames"
[ -z "$err" ] || fail "decoding the killed run's video.mp4 reported: $err"
"$icedem" run --resume "$tmp/killed" --backend cpu >/dev/null
cmp "$tmp/straight/loads.csv" "$tmp/killed/loads.csv" || fail "the resumed loads differ from the uninterrupted run's"
ls "$tmp/killed"/video_from_*.mp4 >/dev/null || fail "the resumed run recorded no film of its own part"
echo "ok: killed while recording: video.mp4 decodes to $frames frames; resumed from the wall-clock checkpoint to identical loads"
