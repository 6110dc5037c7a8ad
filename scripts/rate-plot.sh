#!/usr/bin/env bash
# The step rate and the neighbour-list builds of a run, interval by interval, from its log.txt:
# RUN/rate.csv (t_s, particle_steps_per_s, list_builds_per_simulated_s over each progress
# interval) and RUN/rate.png (gnuplot). Refuses to replace either unless --force.
# Usage: scripts/rate-plot.sh RUN_DIR [--force]
set -euo pipefail
run=${1:?usage: scripts/rate-plot.sh RUN_DIR [--force]}
force=${2:-}
log="$run/log.txt"
summary="$run/summary.json"
[ -f "$log" ] || { echo "rate-plot: $log: no such file (not a run folder?)" >&2; exit 2; }
[ -f "$run/.icedem-run" ] || { echo "rate-plot: $run/.icedem-run: no such file (writes only into a run folder icedem made)" >&2; exit 2; }
[ -f "$summary" ] || { echo "rate-plot: $summary: no such file (the run has not written its summary)" >&2; exit 2; }
csv="$run/rate.csv"
png="$run/rate.png"
if [ "$force" != "--force" ]; then
  for f in "$csv" "$png"; do [ -e "$f" ] && { echo "rate-plot: $f exists; --force replaces it" >&2; exit 2; }; done
fi
command -v gnuplot >/dev/null || { echo "rate-plot: gnuplot is not installed" >&2; exit 2; }
num() { sed -n "s/.*\"$1\": *\([-0-9.eE+]*\).*/\1/p" "$summary" | head -1; }
dt=$(num dt_s)
particles=$(num particles)
[ -n "$dt" ] && [ -n "$particles" ] || { echo "rate-plot: $summary lacks dt_s or particles" >&2; exit 2; }
tmp=$(mktemp "$run/.rate.csv.XXXXXX")  # a name of its own, removed unless it becomes rate.csv
trap 'rm -f "$tmp"' EXIT
# Progress lines: "t = T / D s (...) ... wall W s  list builds L". An interval whose wall time
# does not grow (a resumed command restarts its clock) is left out.
awk -v dt="$dt" -v n="$particles" '
  BEGIN { print "t_s,particle_steps_per_s,list_builds_per_simulated_s"; have = 0 }
  /^t = .* wall .* list builds / {
    t = $3; w = ""; l = ""
    for (i = 1; i <= NF; ++i) { if ($i == "wall") w = $(i + 1); if ($i == "builds") l = $(i + 1) }
    if (w == "" || l == "") next
    if (have && w > w0 && t > t0)
      printf "%.4f,%.4g,%.4g\n", t, n * (t - t0) / dt / (w - w0), (l - l0) / (t - t0)
    t0 = t; w0 = w; l0 = l; have = 1
  }' "$log" >"$tmp"
rows=$(($(wc -l <"$tmp") - 1))
[ "$rows" -ge 1 ] || { echo "rate-plot: $log has fewer than two progress lines with wall time and list builds" >&2; exit 2; }
mv "$tmp" "$csv"
gnuplot <<GP
set terminal pngcairo size 900,600 font ",10"
set output "$png"
set datafile separator ","
set multiplot layout 2,1 title "$(basename "$run"): step rate and list builds over the run"
set grid
set ylabel "particle-steps/s"
unset xlabel
plot "$csv" using 1:2 skip 1 with lines lw 2 title "rate over each progress interval"
set ylabel "list builds per simulated s"
set xlabel "simulated time (s)"
plot "$csv" using 1:3 skip 1 with fsteps lw 2 title "list builds"
unset multiplot
GP
echo "rate-plot: $rows intervals in $csv and $png"
