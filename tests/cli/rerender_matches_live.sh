#!/usr/bin/env bash
# Claim: `icedem render` of a finished run's snapshots draws the frames the live render drew.
# A CPU run of the tiny scene (1.2 s: its ice meets the leg at 0.6 s and crushes before it
# breaks) records PNG frames with a snapshot at every frame (interval
# 1 / fps) while its ice breaks; re-rendering the run then gives, for the first frame, the
# last frame and one in between, an image that differs from the live one in at most 0.1% of
# its bytes and by at least 60 dB PSNR. They cannot be identical to the bit: the snapshots
# hold positions in Float32 (the live render packs them from double), which moves an edge
# pixel by a level here and there.
# Then: a second render of the same run takes a new name and leaves the first untouched;
# --at peak:1 writes one still of the first leg's peak and a log; a bad --at is refused.
set -eu
icedem=$1
scene=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
"$icedem" run "$scene" --backend cpu --out "$tmp/run" --duration 1.2 --set render.enabled=true --set render.format=png \
  --set render.width=160 --set render.height=90 --set render.fps=20 --set output.snapshot_interval=0.05 \
  --set output.checkpoint_interval=0 >"$tmp/run.txt" 2>&1 || { cat "$tmp/run.txt"; fail "the run failed"; }
"$icedem" render "$tmp/run" --format png --width 160 --height 90 --fps 20 >"$tmp/render.txt" 2>&1 ||
  { cat "$tmp/render.txt"; fail "icedem render failed"; }
live=$(ls "$tmp/run/frames" | wc -l)
again=$(ls "$tmp/run"/render_oblique_bond_state_frames | wc -l)
[ "$live" -eq "$again" ] || fail "the live render made $live frames, the re-render $again"
last=$(ls "$tmp/run/frames" | tail -1)
for f in frame_000000.png frame_000007.png "$last"; do
  a="$tmp/run/frames/$f" b="$tmp/run/render_oblique_bond_state_frames/$f"
  ffmpeg -loglevel error -i "$a" -f rawvideo -pix_fmt rgb24 "$tmp/a.raw"
  ffmpeg -loglevel error -i "$b" -f rawvideo -pix_fmt rgb24 "$tmp/b.raw"
  python3 - "$tmp/a.raw" "$tmp/b.raw" "$f" <<'PY' || exit 1
import math, sys
a = open(sys.argv[1], "rb").read(); b = open(sys.argv[2], "rb").read(); f = sys.argv[3]
assert len(a) == len(b) and len(a) > 0, (f, len(a), len(b))
diff = [x - y for x, y in zip(a, b) if x != y]
mse = sum(d * d for d in diff) / len(a)
psnr = float("inf") if mse == 0 else 10 * math.log10(255 ** 2 / mse)
print(f"{f}: {len(diff)} of {len(a)} bytes differ, PSNR {psnr:.1f} dB")
if len(diff) > 0.001 * len(a) or psnr < 60:
    print(f"FAIL: {f} of the re-render is not the live frame"); sys.exit(1)
PY
  rm -f "$tmp/a.raw" "$tmp/b.raw"
done
# The last frame must show broken ice, or the claim is not about breaking.
python3 - "$tmp/run/summary.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
assert s["broken_bonds"] > 0, "no bond broke: the test shows nothing about broken bonds"
PY
first=$(cat "$tmp/run"/render_oblique_bond_state_frames/*.png | md5sum)
"$icedem" render "$tmp/run" --format png --width 160 --height 90 --fps 20 >"$tmp/render2.txt" 2>&1 ||
  { cat "$tmp/render2.txt"; fail "the second icedem render failed"; }
[ -d "$tmp/run/render_oblique_bond_state_2_frames" ] || fail "the second render did not take a new name"
[ "$(cat "$tmp/run"/render_oblique_bond_state_frames/*.png | md5sum)" = "$first" ] ||
  fail "the second render changed the first one's frames"
[ -f "$tmp/run/render_oblique_bond_state_2.log" ] || fail "the second render kept no log"
grep -q "renderer: " "$tmp/run/render_oblique_bond_state_2.log" || fail "the render log does not name the renderer"
"$icedem" render "$tmp/run" --at peak:1 --width 160 --height 90 >"$tmp/still.txt" 2>&1 ||
  { cat "$tmp/still.txt"; fail "icedem render --at peak:1 failed"; }
ls "$tmp/run"/still_oblique_bond_state_peak_*_t*.png >/dev/null 2>&1 || fail "no still of the peak"
if "$icedem" render "$tmp/run" --at soon >"$tmp/bad.txt" 2>&1; then fail "--at soon was accepted"; fi
grep -q -- "--at soon" "$tmp/bad.txt" || { cat "$tmp/bad.txt"; fail "the refusal of --at soon does not name it"; }
echo "PASS: $live frames, the re-render matches the live render; renders never overwrite, stills of a peak"
