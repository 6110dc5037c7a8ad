#!/usr/bin/env bash
# Claims: a run folder holds resolved.toml (which reruns to the same loads), loads.csv with a
# unit header and one row per sample, summary.json, log.txt, loads.png, well-formed VTK files
# whose count matches the run, a .pvd listing each snapshot, the video, floes.csv (every
# particle in the parent sheet or in one listed piece); the summary counts at
# least one neighbour-list build (the one at set-up) and its pairs, and times every build
# after set-up (their time within the run's wall time); an existing run folder is
# not overwritten without --force; a summary of a time window goes to its own file; a loads.csv
# without the interval columns is refused (exit 2) with the missing column named; the log
# names the bond shares' mode that ran (gathered on the CPU under the default "auto") and the
# fused kick where it acts (and that it does not, with gathered shares); `bench
# --bond-shares gathered recomputed` times each case in both modes, rows and JSON named by mode.
set -eu
icedem=$1
scene=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$icedem" run "$scene" --out "$tmp/a" --backend cpu >/dev/null
for f in resolved.toml loads.csv floes.csv summary.json log.txt loads.png checkpoint.bin video.mp4 vtk/ice.pvd vtk/legs.vtp; do
  [ -s "$tmp/a/$f" ] || { echo "FAIL: $f missing"; exit 1; }
done
head -1 "$tmp/a/loads.csv" | grep -q "time_s,cylinder_Fx_N" || { echo "FAIL: loads.csv header"; exit 1; }
rows=$(($(wc -l < "$tmp/a/loads.csv") - 1))
samples=$(sed -n 's/.*"load_samples": \([0-9]*\).*/\1/p' "$tmp/a/summary.json")
[ "$rows" -eq "$samples" ] && [ "$rows" -ge 70 ] || { echo "FAIL: $rows rows, summary says $samples"; exit 1; }
builds=$(sed -n 's/.*"list_builds": \([0-9]*\).*/\1/p' "$tmp/a/summary.json")
pairs=$(sed -n 's/.*"list_pairs_last_build": \([0-9]*\).*/\1/p' "$tmp/a/summary.json")
[ -n "$builds" ] && [ "$builds" -ge 1 ] && [ -n "$pairs" ] || { echo "FAIL: list builds '$builds', pairs '$pairs'"; exit 1; }
timed=$(sed -n 's/.*"list_builds_this_command": \([0-9]*\).*/\1/p' "$tmp/a/summary.json")
build_s=$(sed -n 's/.*"list_build_s": \([0-9.eE+-]*\).*/\1/p' "$tmp/a/summary.json")
wall_s=$(sed -n 's/.*"wall_s": \([0-9.eE+-]*\).*/\1/p' "$tmp/a/summary.json")
[ "$timed" = "$((builds - 1))" ] || { echo "FAIL: $timed builds timed of the $builds (the set-up build is not)"; exit 1; }
awk -v b="$build_s" -v w="$wall_s" 'BEGIN { exit !(b >= 0 && b < w) }' ||
  { echo "FAIL: list builds took $build_s s of a $wall_s s run"; exit 1; }
grep -q "list builds: $builds over the run" "$tmp/a/log.txt" || { echo "FAIL: the log does not state the list builds"; exit 1; }
# numerics.bond_shares = "auto" resolves to the CPU's mode, and the log says which ran.
grep -q "^backend cpu on .*, bond shares gathered$" "$tmp/a/log.txt" || { echo "FAIL: the log does not state the bond shares' mode"; exit 1; }
grep -Eq "^bond_shares = [\"']auto[\"']" "$tmp/a/resolved.toml" || { echo "FAIL: resolved.toml does not keep bond_shares = auto"; exit 1; }
# numerics.fused_kick (on by default) is named in the log where it acts (recomputed shares);
# where a scene asks for gathered shares with it, the log says that the kick keeps its own
# pass; under "auto" shares that resolve to gathered ones (the default run above) no note is
# written. resolved.toml keeps the key.
grep -q "^note: numerics.fused_kick" "$tmp/a/log.txt" && { echo "FAIL: a default run notes the fused kick"; exit 1; }
grep -q "^fused_kick = true" "$tmp/a/resolved.toml" || { echo "FAIL: resolved.toml does not keep fused_kick (default true)"; exit 1; }
"$icedem" run "$scene" --out "$tmp/k" --backend cpu --duration 0.01 --set render.enabled=false \
  --set numerics.bond_shares=gathered >/dev/null
grep -q "^note: numerics.fused_kick acts with recomputed bond shares only" "$tmp/k/log.txt" ||
  { echo "FAIL: a fused kick that cannot act under gathered shares is not named in the log"; exit 1; }
"$icedem" run "$scene" --out "$tmp/u" --backend cpu --duration 0.01 --set render.enabled=false \
  --set numerics.bond_shares=recomputed --set numerics.fused_kick=false >/dev/null
grep -q "^backend cpu on .*, bond shares recomputed$" "$tmp/u/log.txt" ||
  { echo "FAIL: the log names a fused kick that was turned off"; exit 1; }
"$icedem" run "$scene" --out "$tmp/r" --backend cpu --duration 0.01 --set render.enabled=false \
  --set numerics.bond_shares=recomputed >/dev/null
grep -q "^backend cpu on .*, bond shares recomputed, the kick fused into the force pass$" "$tmp/r/log.txt" ||
  { echo "FAIL: the log does not state the fused kick"; exit 1; }
# The fastest particle after the ramp is named with where it was when the check found it: its
# speed there is the summary's largest speed after the ramp, its nearest leg the cylinder.
"$icedem" run "$scene" --out "$tmp/f" --backend cpu --set render.enabled=false --set drive.ramp=0.05 >/dev/null
python3 - "$tmp/f/summary.json" <<'PY' || { echo "FAIL: the fastest particle's reading"; exit 1; }
import json, math, sys
s = json.load(open(sys.argv[1]))["physical_sanity"]
f = s["fastest_after_ramp"]
speed = math.sqrt(sum(c * c for c in f["velocity_m_s"]))
assert f["particle"] >= 0 and f["bonds"] >= f["intact_bonds"] >= 0, f
assert abs(speed - s["max_particle_speed_after_ramp_m_s"]) <= 1e-5 * speed, (speed, s)
assert f["nearest_leg"] == "cylinder" and f["distance_to_nearest_leg_m"] > -0.1, f
assert 0.05 < f["time_s"] <= 0.4 + 1e-9, f
PY
grep -q "^fastest particle after the ramp: " "$tmp/f/log.txt" || { echo "FAIL: the log does not name the fastest particle"; exit 1; }
"$icedem" bench -n 600 --steps 2 --warmup 0 --no-phases --backend cpu --bond-shares gathered recomputed \
  --scene "$scene" --json "$tmp/bench.json" >"$tmp/bench.txt"
for row in "sheet [0-9]*, gathered " "sheet [0-9]*, recomputed " "tiny, gathered " "tiny (no legs), recomputed "; do
  grep -q "^$row" "$tmp/bench.txt" || { echo "FAIL: bench has no row '$row'"; cat "$tmp/bench.txt"; exit 1; }
done
[ "$(grep -c '"bond_shares": "recomputed"' "$tmp/bench.json")" -eq 3 ] && [ "$(grep -c '"bond_shares": "gathered"' "$tmp/bench.json")" -eq 3 ] ||
  { echo "FAIL: bench's JSON does not name each case's mode"; exit 1; }
snaps=$(ls "$tmp/a/vtk"/ice_*.vtp | wc -l)
listed=$(grep -c '<DataSet .*part="0"' "$tmp/a/vtk/ice.pvd")
legs=$(grep -c '<DataSet .*part="1" name="legs" file="legs.vtp"' "$tmp/a/vtk/ice.pvd")
[ "$snaps" -eq 5 ] && [ "$listed" -eq 5 ] || { echo "FAIL: $snaps snapshots, $listed in the .pvd, expected 5"; exit 1; }
[ "$legs" -eq 5 ] || { echo "FAIL: the legs are listed at $legs of the 5 times in the .pvd"; exit 1; }
# The .pvd is XML; a .vtp is an XML head followed by raw appended data (VTK's binary form).
xmllint --noout "$tmp/a/vtk/ice.pvd" || { echo "FAIL: malformed ice.pvd"; exit 1; }
for f in "$tmp/a/vtk"/*.vtp; do
  { sed -n '/<AppendedData/q;p' "$f"; echo "</VTKFile>"; } | xmllint --noout - ||
    { echo "FAIL: malformed XML head in $(basename "$f")"; exit 1; }
  tail -c 40 "$f" | grep -aq "</AppendedData>" || { echo "FAIL: $(basename "$f") does not end its appended data"; exit 1; }
done
particles=$(sed -n 's/.*"particles": \([0-9]*\).*/\1/p' "$tmp/a/summary.json")
grep -q "NumberOfPoints=\"$particles\"" "$tmp/a/vtk/ice_000004.vtp" || { echo "FAIL: snapshot point count"; exit 1; }
# Every particle is in the parent sheet or in one piece of floes.csv.
head -1 "$tmp/a/floes.csv" | grep -q "^label,particles,mass_kg" || { echo "FAIL: floes.csv header"; exit 1; }
parent=$(sed -n 's/.*"parent_particles": \([0-9]*\).*/\1/p' "$tmp/a/summary.json")
pieces=$(awk -F, 'NR > 1 { n += $2 } END { print n + 0 }' "$tmp/a/floes.csv")
[ -n "$parent" ] && [ $((parent + pieces)) -eq "$particles" ] ||
  { echo "FAIL: parent '$parent' + pieces $pieces != $particles particles"; exit 1; }
# A window's summary counts only the samples inside it, goes to its own file and leaves
# summary.json as it was; a window past the record's end, or reversed, is refused.
end=$(tail -1 "$tmp/a/loads.csv" | cut -d, -f1)
from=$(awk -v e="$end" 'BEGIN { printf "%.4f", e / 4 }')
to=$(awk -v e="$end" 'BEGIN { printf "%.4f", e * 3 / 4 }')
before=$(md5sum < "$tmp/a/summary.json")
"$icedem" summary "$tmp/a" --from "$from" --to "$to" --output "$tmp/window.json" >/dev/null
inside=$(awk -F, -v f="$from" -v t="$to" 'NR > 1 && $1 >= f && $1 <= t { n++ } END { print n + 0 }' "$tmp/a/loads.csv")
wsamples=$(sed -n 's/.*"load_samples": \([0-9]*\).*/\1/p' "$tmp/window.json")
[ "$wsamples" -eq "$inside" ] && [ "$inside" -lt "$rows" ] && [ "$inside" -gt 2 ] ||
  { echo "FAIL: window $from-$to s summarised $wsamples samples, $inside lie inside it"; exit 1; }
grep -q '"window_s"' "$tmp/window.json" || { echo "FAIL: window summary lacks window_s"; exit 1; }
[ "$(md5sum < "$tmp/a/summary.json")" = "$before" ] || { echo "FAIL: a window changed summary.json"; exit 1; }
for bad in "--to $(awk -v e="$end" 'BEGIN { print e * 2 }')" "--from $to --to $from" "--from $from --output $tmp/a/summary.json --force" \
           "--from $from --output $tmp/a/./summary.json --force"; do
  rc=0; "$icedem" summary "$tmp/a" $bad >/dev/null 2>&1 || rc=$?
  [ "$rc" -eq 2 ] || { echo "FAIL: summary $bad gave rc $rc, expected 2"; exit 1; }
done
[ "$(md5sum < "$tmp/a/summary.json")" = "$before" ] || { echo "FAIL: a refused window changed summary.json"; exit 1; }
# The resolved scene reruns to the same loads.
"$icedem" run "$tmp/a/resolved.toml" --out "$tmp/b" --backend cpu >/dev/null
cmp "$tmp/a/loads.csv" "$tmp/b/loads.csv" || { echo "FAIL: resolved.toml does not repeat the run"; exit 1; }
# No overwrite without --force.
if "$icedem" run "$scene" --out "$tmp/a" --backend cpu >/dev/null 2>&1; then echo "FAIL: overwrote a run"; exit 1; fi
[ -s "$tmp/a/summary.json" ] || { echo "FAIL: earlier results damaged"; exit 1; }
# A loads.csv without the interval columns (an older icedem's) is refused with exit 2, naming one.
mkdir "$tmp/old" && cp "$tmp/a/resolved.toml" "$tmp/a/.icedem-run" "$tmp/old/"
cut -d, -f1-7 "$tmp/a/loads.csv" >"$tmp/old/loads.csv"
rc=0; msg=$("$icedem" summary "$tmp/old" 2>&1 >/dev/null) || rc=$?
[ "$rc" -eq 2 ] && grep -q "no column 'cylinder_Fx_mean_N'" <<<"$msg" || { echo "FAIL: an old loads.csv: rc $rc, $msg"; exit 1; }
echo "ok: $rows load rows, $snaps snapshots of $particles particles, resolved.toml repeats the run"
