#!/usr/bin/env bash
# What a film adds to a run's wall time (issue 19's cost of a 1080p30 film), as a ratio in
# one call: the same scene and duration on the GPU without a film and with one, alternating
# (ROUNDS times each), each command's whole wall time (set-up and the film's last frames
# included) beside the stepping's own ("done: ... s wall" in its log).
#
#   bench/film_share.sh ICEDEM OUT_DIR [SCENE] [DURATION_S] [ROUNDS] [WIDTHxHEIGHT]
#
# Defaults: scenes/jackup-truss.toml, 8 s, 2 rounds, 1920x1080 (at the scene's fps, 30, and
# the renderer's defaults: 4 samples, depth cues). OUT_DIR must be new or empty; the runs'
# folders are written in it and kept. Prints each run's wall and the film's share. BACKEND
# (default cuda) picks the backend.
set -u
icedem=${1:?usage: bench/film_share.sh ICEDEM OUT_DIR [SCENE] [DURATION_S] [ROUNDS] [WIDTHxHEIGHT]}
out=${2:?usage}
scene=${3:-scenes/jackup-truss.toml}
duration=${4:-8}
rounds=${5:-2}
size=${6:-1920x1080}
[ -x "$icedem" ] || { echo "film_share: $icedem: no such executable" >&2; exit 2; }
[ -f "$scene" ] || { echo "film_share: $scene: no such scene file" >&2; exit 2; }
[[ "$size" =~ ^[0-9]+x[0-9]+$ ]] || { echo "film_share: $size: give WIDTHxHEIGHT" >&2; exit 2; }
if [ -e "$out" ] && [ -n "$(ls -A "$out" 2>/dev/null)" ]; then
  echo "film_share: $out is not empty; give a new folder" >&2
  exit 2
fi
mkdir -p "$out" || exit 2
w=${size%x*}
h=${size#*x}
stepping_wall() { sed -n 's/^done: .* steps in \([0-9.e+]*\) s wall.*/\1/p' "$1/log.txt" | tail -1; }
# timed NAME ARGS...: runs icedem with ARGS into $out/NAME, prints its whole wall in seconds.
timed() {
  local name=$1 t0 t1
  shift
  t0=$(date +%s.%N)
  "$icedem" run "$scene" --backend "${BACKEND:-cuda}" --duration "$duration" "$@" --out "$out/$name" >"$out/$name.txt" 2>&1 ||
    { echo "film_share: the run $name failed ($out/$name.txt)" >&2; exit 1; }
  t1=$(date +%s.%N)
  python3 -c "import sys; print(f'{float(sys.argv[2]) - float(sys.argv[1]):.2f}')" "$t0" "$t1"
}
plain=()
film=()
for ((r = 1; r <= rounds; r++)); do
  plain+=("$(timed "plain-r$r" --set render.enabled=false)") || exit 1
  film+=("$(timed "film-r$r" --set render.enabled=true --set render.width="$w" --set render.height="$h")") || exit 1
  echo "round $r: without a film ${plain[-1]} s (stepping $(stepping_wall "$out/plain-r$r") s)," \
    "with the $size film ${film[-1]} s (stepping $(stepping_wall "$out/film-r$r") s)"
done
python3 - "${plain[*]}" "${film[*]}" <<'PY'
import sys
p = [float(x) for x in sys.argv[1].split()]
f = [float(x) for x in sys.argv[2].split()]
shares = [b / a - 1 for a, b in zip(p, f)]
print("film's share of the wall: " + ", ".join(f"{100 * s:.1f}%" for s in shares) +
      f" (rounds); {100 * (sum(f) / sum(p) - 1):.1f}% over them")
PY
