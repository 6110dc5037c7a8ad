#!/usr/bin/env bash
# Claims: `icedem sweep --members N` (a design study) runs an ensemble for every case and
# writes study.csv and study.json, whose mean, std and 95% interval of each case equal those
# recomputed here from the members' own summary.json (t_0.975 with n - 1 degrees of
# freedom), with each case's ISO 19906 crushing reference beside them (it grows with the
# varied thickness), and draws the load charts; --collect rewrites the same table; a varied
# key that enters the bond calibration is said so in study.json (and only then, or that the
# factors are linked); --link moves keys along a varied key; a study cannot be emitted as a
# Slurm array (exit 2, nothing written).
set -u
icedem=$1
scene=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
common=(--backend cpu --duration 0.5 --set drive.ramp=0 --set render.enabled=false --set output.snapshot_interval=0 --set output.checkpoint_interval=0)

"$icedem" sweep "$scene" --vary sheet.thickness=0.4,0.5 --members 2 "${common[@]}" --out "$tmp/s" >"$tmp/out.txt" 2>&1 ||
  { cat "$tmp/out.txt"; fail "the study failed"; }
for c in 000 001; do
  [ -f "$tmp/s/$c/.icedem-ensemble" ] || fail "case $c is not an ensemble folder"
  for m in 000 001; do [ -s "$tmp/s/$c/$m/summary.json" ] || fail "case $c member $m has no summary.json"; done
done
python3 - "$tmp/s" <<'PY' || exit 1
import csv, json, math, sys
d = sys.argv[1]
rows = list(csv.DictReader(open(f"{d}/study.csv")))
assert [r["sheet.thickness"] for r in rows] == ["0.4", "0.5"], rows
s = json.load(open(f"{d}/study.json"))
assert "calibration_note" in s, "sheet.thickness enters the calibration, study.json does not say so"
t975 = 12.706  # n = 2
iso = []
for r, c in zip(rows, ("000", "001")):
    assert r["status"] == "ok" and r["members"] == "2", r
    m = [json.load(open(f"{d}/{c}/{k}/summary.json")) for k in ("000", "001")]
    for name, get in (("cylinder_Fx_max_N", lambda j: j["legs"][0]["Fx_N"]["max"]),
                      ("cylinder_Fx_p99_N", lambda j: j["legs"][0]["Fx_N"]["p99"]),
                      ("base_shear_mean_N", lambda j: j["base_shear_N"]["mean"])):
        v = [get(j) for j in m]
        mean = sum(v) / 2
        std = math.sqrt(sum((x - mean) ** 2 for x in v))
        half = t975 * std / math.sqrt(2)
        tol = 1e-8 * max(1.0, abs(mean))
        assert abs(float(r[name + "_mean"]) - mean) <= tol, (name, r[name + "_mean"], mean)
        assert abs(float(r[name + "_std"]) - std) <= tol * 10, (name, r[name + "_std"], std)
        assert abs(float(r[name + "_ci95_lo"]) - (mean - half)) <= tol * 10, (name, r[name + "_ci95_lo"], mean - half)
    assert float(r["cylinder_Fx_max_N_mean"]) > 0, "no load in the study's runs"
    iso.append(float(r["cylinder_iso_crushing_sub_arctic_CR_2.4MPa_N"]))
assert iso[1] > iso[0] > 0, f"ISO crushing does not follow the thickness: {iso}"
print(f"ok   2 cases x 2 members: means, std and intervals as the members' summaries; ISO sub-arctic crushing {iso[0]/1e3:.0f} -> {iso[1]/1e3:.0f} kN")
PY
if command -v gnuplot >/dev/null; then
  for f in study-cylinder_Fx.png study-base_shear.png study-overturning.png; do
    [ -s "$tmp/s/$f" ] || fail "no chart $f"
    [ "$(head -c 4 "$tmp/s/$f" | od -An -c | tr -d ' ')" = "211PNG" ] || fail "$f is not a PNG"
  done
else
  echo "skip the charts: gnuplot is not installed"
fi
cp "$tmp/s/study.csv" "$tmp/first.csv"
"$icedem" sweep "$scene" --vary sheet.thickness=0.4,0.5 --members 2 "${common[@]}" --out "$tmp/s" --collect >/dev/null 2>&1 ||
  fail "--collect of the study failed"
cmp "$tmp/first.csv" "$tmp/s/study.csv" || fail "--collect wrote another study.csv"

"$icedem" sweep "$scene" --vary drive.speed=0.8,1.0 --members 2 "${common[@]}" --out "$tmp/v" >/dev/null 2>&1 ||
  fail "the drive-speed study failed"
python3 -c "import json,sys; sys.exit('calibration_note' in json.load(open(sys.argv[1])))" "$tmp/v/study.json" ||
  fail "drive.speed does not enter the calibration, yet study.json says it does"

# --link: keys that move with a varied key (its calibrated factors, a current matching the
# drift) add columns, not cases; a count that does not match is refused before anything runs.
"$icedem" sweep "$scene" --vary sheet.thickness=0.4,0.5 --link ice.tensile_factor=1.0,1.1 --link ice.shear_factor=0.5,0.6 \
  --link ice.compressive_factor=1.0,1.2 --link 'water.current=[0.8,0],[1.0,0]' --members 2 "${common[@]}" --out "$tmp/l" \
  >"$tmp/link.txt" 2>&1 || { cat "$tmp/link.txt"; fail "the linked study failed"; }
[ ! -e "$tmp/l/002" ] || fail "linked keys multiplied the cases (a case 002)"
python3 - "$tmp/l" <<'PY' || exit 1
import csv, json, sys, tomllib
d = sys.argv[1]
rows = list(csv.DictReader(open(f"{d}/study.csv")))
assert len(rows) == 2, f"{len(rows)} cases, not 2"
want = [("0.4", "1.0", "[0.8,0]"), ("0.5", "1.1", "[1.0,0]")]
for r, c, (h, t, cur) in zip(rows, ("000", "001"), want):
    assert (r["sheet.thickness"], r["ice.tensile_factor"], r["water.current"]) == (h, t, cur), r
    for m in ("000", "001"):
        res = tomllib.load(open(f"{d}/{c}/{m}/resolved.toml", "rb"))
        got = (res["sheet"]["thickness"], res["ice"]["tensile_factor"], res["water"]["current"][:2])
        assert got == (float(h), float(t), json.loads(cur)), (c, m, got)
s = json.load(open(f"{d}/study.json"))
assert s["linked_keys"] == ["ice.tensile_factor", "ice.shear_factor", "ice.compressive_factor", "water.current"], s.get("linked_keys")
assert "linked" in s["calibration_note"], "linked factors, yet the note says the scene's factors were kept"
print("ok   --link: 2 cases, not 32; each member runs its case's thickness, factors and current")
PY
set +e
msg=$("$icedem" sweep "$scene" --vary drive.speed=0.8,1.0 --link 'water.current=[1,0]' --members 2 "${common[@]}" --out "$tmp/bad" 2>&1)
rc=$?
set -e
[ $rc -eq 2 ] || fail "a --link of 1 value to a --vary of 2 gave exit $rc: $msg"
[[ $msg == *"water.current"*"drive.speed"* ]] || fail "the refusal names neither key: $msg"
[ ! -e "$tmp/bad" ] || fail "a refused study left $tmp/bad"

set +e
msg=$("$icedem" sweep "$scene" --vary drive.speed=0.8,1.0 --members 2 "${common[@]}" --out "$tmp/slurm" --emit-slurm 2>&1)
rc=$?
set -e
[ $rc -eq 2 ] || fail "--emit-slurm with --members gave exit $rc: $msg"
[ ! -e "$tmp/slurm" ] || fail "a refused study left $tmp/slurm"
echo "ok   --collect rewrites the same table; calibration note only for a calibrated key; --emit-slurm refused"
