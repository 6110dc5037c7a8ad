#!/usr/bin/env bash
# Claims: the CPU-sized pack-ice scene (scenes/pack-small.toml) builds its floe field as asked
# (summary.json's ice_field: concentration within 2% of 0.7, the asked mean floe area
# pi d^2 / 4 beside the one made; the mean floe area itself is held to 5% on a field large
# enough to count it, tests/unit/test_floe_field.cpp), the drifting floes load the
# cylinder, and a two-member
# ensemble draws each member's floes from its own seed (members.csv's floe_seed, the
# members' resolved scenes differing in the seed and the lattice offset only, their particle
# counts differing).
set -u
icedem=$1
scene=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
common=(--backend cpu --set render.enabled=false --set output.snapshot_interval=0)

"$icedem" run "$scene" "${common[@]}" --duration 1.0 --out "$tmp/r" >"$tmp/out.txt" 2>&1 || { cat "$tmp/out.txt"; fail "the run failed"; }
grep -q "^broken ice: " "$tmp/r/log.txt" || fail "log.txt does not describe the floe field"
python3 - "$tmp/r/summary.json" <<'PY' || exit 1
import json, math, sys
s = json.load(open(sys.argv[1]))
f = s["ice_field"]
assert abs(f["concentration"] / 0.7 - 1) < 0.02, f
asked = math.pi * 2.0 ** 2 / 4
assert f["mean_floe_area_asked_m2"] == asked, f
assert f["mean_floe_area_m2"] > 0, f
assert f["floes_at_start"] >= 10, f
fx = s["legs"][0]["Fx_N"]["max"]
assert fx > 1e3, f"the floes did not load the cylinder in 1 s: max Fx {fx} N"
print(f"ok   {f['floes_at_start']} floes, concentration {f['concentration']:.3f}, mean area {f['mean_floe_area_m2']:.2f} m^2 (asked {asked:.2f}); cylinder max Fx {fx/1e3:.1f} kN")
PY

"$icedem" run "$scene" "${common[@]}" --duration 0.05 --members 2 --parallel 2 --out "$tmp/e" >"$tmp/ens.txt" 2>&1 || { cat "$tmp/ens.txt"; fail "the ensemble failed"; }
head -1 "$tmp/e/members.csv" | grep -q ",floe_seed$" || fail "members.csv has no floe_seed column: $(head -1 "$tmp/e/members.csv")"
changed=$(diff "$tmp/e/000/resolved.toml" "$tmp/e/001/resolved.toml" | grep '^[<>]' | sed 's/^[<>] *//; s/ *=.*//' | sort -u | tr '\n' ' ')
[ "$changed" = "offset_across offset_along seed " ] || fail "members' scenes differ in more than offset and floe seed: $changed"
n0=$(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['particles'])" "$tmp/e/000/summary.json")
n1=$(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['particles'])" "$tmp/e/001/summary.json")
[ "$n0" != "$n1" ] || fail "both members have $n0 particles: the floes were not drawn anew"
grep -q "floe_seed\|sheet.floes.seed" "$tmp/e/ensemble.json" || fail "ensemble.json's perturbation does not name the floe seed"
echo "ok   two members with floe seeds $(cut -d, -f4 "$tmp/e/members.csv" | tail -2 | tr '\n' ' '): $n0 and $n1 particles"
