#!/usr/bin/env bash
# Claims: a rig of two legs writes jam.csv (one row every jam_interval) and a "jamming" block
# in summary.json; --only-leg keeps one leg (and refuses a name the scene lacks); icedem
# shielding compares a leg in the rig with the same leg alone and adds a "shielding" block,
# which icedem summary keeps when it recomputes the summary (and only with --force).
# --lead L moves the lone leg L s of drive upstream: the same ice meets it L s sooner (once the
# drive is at speed, its first contact, put on the rig's clock, comes within two load samples
# of the unmoved leg's),
# and icedem shielding puts the reference on the rig's clock (--from starts the compared range
# later; past the runs' end it is refused); a lead that puts the leg inside
# the ice, or --lead without --only-leg, is refused.
set -eu
icedem=$1
scene=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$icedem" run "$scene" --backend cpu --out "$tmp/rig" >/dev/null
rows=$(($(wc -l < "$tmp/rig/jam.csv") - 1))
[ "$rows" -ge 16 ] || { echo "FAIL: jam.csv has $rows rows, expected 0.8 s / 0.05 s + 1"; exit 1; }
head -1 "$tmp/rig/jam.csv" | grep -q "^time_s,floes_on_2plus_legs,jam_mass_kg" || { echo "FAIL: jam.csv header"; exit 1; }
grep -q '"jamming"' "$tmp/rig/summary.json" || { echo "FAIL: no jamming block"; exit 1; }
grep -q '"zone_ice_mass_kg"' "$tmp/rig/summary.json" || { echo "FAIL: no zone mass"; exit 1; }
grep -q '"max_Fx_over_front"' "$tmp/rig/summary.json" || { echo "FAIL: no rear/front ratios"; exit 1; }
set +e
"$icedem" run "$scene" --backend cpu --only-leg west --out "$tmp/bad" 2>"$tmp/err"
rc=$?
set -e
[ "$rc" -eq 2 ] && grep -q "no such leg (legs: south, north)" "$tmp/err" || { echo "FAIL: unknown leg: rc $rc"; cat "$tmp/err"; exit 1; }
[ ! -e "$tmp/bad" ] || { echo "FAIL: output written for a refused run"; exit 1; }
"$icedem" run "$scene" --backend cpu --only-leg south --out "$tmp/south" >/dev/null
[ "$(grep -c '^\[\[legs\]\]' "$tmp/south/resolved.toml")" -eq 1 ] || { echo "FAIL: the reference keeps one leg"; exit 1; }
[ ! -e "$tmp/south/jam.csv" ] || { echo "FAIL: one leg, no jamming counts"; exit 1; }
"$icedem" shielding "$tmp/rig" --reference "$tmp/south" --window 0.2 > "$tmp/out.txt"
grep -q '"ratio_mean"' "$tmp/rig/shielding.json" || { echo "FAIL: shielding.json"; exit 1; }
grep -q '"shielding"' "$tmp/rig/summary.json" || { echo "FAIL: summary not updated"; exit 1; }
set +e
"$icedem" summary "$tmp/rig" >/dev/null 2>&1
rc=$?
set -e
[ "$rc" -eq 2 ] || { echo "FAIL: summary must not replace an existing summary.json without --force"; exit 1; }
"$icedem" summary "$tmp/rig" --force >/dev/null
grep -q '"shielding"' "$tmp/rig/summary.json" || { echo "FAIL: a recomputed summary lost the shielding block"; exit 1; }
set +e
"$icedem" run "$scene" --backend cpu --lead 0.1 --out "$tmp/bad" 2>"$tmp/err"
rc=$?
"$icedem" run "$scene" --backend cpu --only-leg south --lead 0.5 --out "$tmp/bad" 2>"$tmp/err2"
rc2=$?
set -e
[ "$rc" -ne 0 ] && grep -q "only-leg" "$tmp/err" || { echo "FAIL: --lead without --only-leg: rc $rc"; cat "$tmp/err"; exit 1; }
[ "$rc2" -eq 2 ] && grep -q "leg 'south' starts inside the ice sheet" "$tmp/err2" ||
  { echo "FAIL: a lead into the ice: rc $rc2"; cat "$tmp/err2"; exit 1; }
[ ! -e "$tmp/bad" ] || { echo "FAIL: output written for a refused run"; exit 1; }
# The lead is exact once the drive is at speed: both runs here ramp it up in 0.05 s.
"$icedem" run "$scene" --backend cpu --only-leg south --set drive.ramp=0.05 --duration 0.5 --out "$tmp/south-r" >/dev/null
"$icedem" run "$scene" --backend cpu --only-leg south --set drive.ramp=0.05 --lead 0.15 --duration 0.35 \
  --out "$tmp/south-led" >/dev/null
grep -q '"lead_s": 0.15' "$tmp/south-led/summary.json" || { echo "FAIL: summary.json lacks lead_s"; exit 1; }
set +e
"$icedem" shielding "$tmp/rig" --reference "$tmp/south-led" --from 0.9 > /dev/null 2>"$tmp/err3"
rc3=$?
set -e
[ "$rc3" -eq 2 ] && grep -q "no time range after --from" "$tmp/err3" || { echo "FAIL: --from past the runs: rc $rc3"; exit 1; }
"$icedem" shielding "$tmp/rig" --reference "$tmp/south-led" --window 0.1 --from 0.3 > /dev/null
grep -q '"from_s": 0.3,' "$tmp/rig/shielding.json" || { echo "FAIL: --from 0.3 not the start of the range"; exit 1; }
"$icedem" shielding "$tmp/rig" --reference "$tmp/south-led" --window 0.2 > "$tmp/out-led.txt"
python3 - "$tmp/south-r/loads.csv" "$tmp/south-led/loads.csv" "$tmp/rig/shielding.json" <<'PY'
import csv, json, sys
def first_contact(path):
    rows = list(csv.DictReader(open(path)))
    dt = float(rows[1]["time_s"]) - float(rows[0]["time_s"])
    return next(float(r["time_s"]) for r in rows if abs(float(r["south_Fx_N"])) > 1.0), dt
t_plain, dt = first_contact(sys.argv[1])
t_led, _ = first_contact(sys.argv[2])
assert abs(t_led + 0.15 - t_plain) <= 2 * dt + 1e-9, (t_plain, t_led)
d = json.load(open(sys.argv[3]))
assert abs(d["from_s"] - 0.15) < 0.02, d["from_s"]
assert d["legs"][0]["alone_lead_s"] == 0.15, d["legs"][0]
assert d["legs"][0]["alone_max_N"] > 0
print(f"lead: first contact {t_plain:.3f} s unmoved, {t_led:.3f} + 0.15 s moved")
PY
"$icedem" shielding "$tmp/rig" --reference "$tmp/south" --window 0.2 > "$tmp/out.txt"
python3 - "$tmp/rig/shielding.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
leg = d["legs"][0]
assert leg["leg"] == "south", leg
assert leg["alone_max_N"] > 0 and leg["rig_max_N"] > 0, "the ice must reach the leg in both runs"
assert 0.2 < leg["ratio_mean"] < 5.0, leg
PY
echo "ok: $rows jam rows; shielding of south: $(grep -o '"ratio_mean": [0-9.e+-]*' "$tmp/rig/shielding.json")"
