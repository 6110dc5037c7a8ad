#!/usr/bin/env bash
# Claims: the CPU-sized ridge scene (scenes/ridge-small.toml) loads its cylinder more than the
# same level ice (the scene with ridge.enabled = false): once the keel has arrived (1-2 s) the
# mean Fx is at least 20% higher; its summary describes the ridge (keel porosity within 2% of
# the key) and gives the ISO 19906 ridge action (keel passive failure plus the consolidated
# layer's crushing) beside the leg's level-ice references; `calibrate --keel` refuses a scene
# without a ridge, never replaces a file it did not write, and refuses a box of other than three
# block counts in [2, 64], and `--curve` writes only a new file, with --keel; `--normal-stresses`
# sets the shear tests' stresses (at least two, positive, apart), and a specimen that carries
# no shear is refused; `--peak-rate-window` scales the windows of the peaks' rates (refused
# outside [0.01, 100]), whose values the JSON keeps beside each peak's rate; `--bedding-deg`
# turns the specimen's layers (refused outside [0, 90]) and the JSON records the angle (0 when
# not given). With
# ridge.freeze = "settled" the keel freezes where it settled before
# the run (the summary counts the freeze bonds, and the run's bonds are the scene's plus those),
# and a run stopped at a checkpoint and resumed ends in the same state, bit for bit, as one
# that ran through; a freeze key of another value is refused, naming it. `calibrate --keel
# --solve-share` refuses a keel frozen as built, and raises the share where the cohesion falls
# short of the target, recording each trial.
set -u
icedem=$1
scene=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
common=(--backend cpu --duration 2.0 --set render.enabled=false --set output.snapshot_interval=0 --set output.checkpoint_interval=0)
"$icedem" run "$scene" "${common[@]}" --out "$tmp/ridge" >"$tmp/r.txt" 2>&1 || { cat "$tmp/r.txt"; fail "the ridge run failed"; }
"$icedem" run "$scene" "${common[@]}" --set ridge.enabled=false --out "$tmp/level" >"$tmp/l.txt" 2>&1 ||
  { cat "$tmp/l.txt"; fail "the level-ice run failed"; }
grep -q "^ridge: keel " "$tmp/ridge/log.txt" || fail "log.txt does not describe the ridge"
python3 - "$tmp" <<'PY' || exit 1
import csv, json, sys
d = sys.argv[1]
def window_mean(run):
    rows = [r for r in csv.DictReader(open(f"{d}/{run}/loads.csv")) if 1.0 <= float(r["time_s"]) < 2.0]
    return sum(float(r["cylinder_Fx_mean_N"]) for r in rows) / len(rows)
ridge, level = window_mean("ridge"), window_mean("level")
assert ridge > 1.2 * level, f"mean Fx over 1-2 s: ridge {ridge/1e3:.1f} kN, level ice {level/1e3:.1f} kN"
s = json.load(open(f"{d}/ridge/summary.json"))
r = s["ridge"]
assert abs(r["keel_porosity"] / r["keel_porosity_asked"] - 1) < 0.02, r
assert r["keel_blocks"] > 50 and r["consolidated_particles_added"] > 0, r
iso = s["legs"][0]["iso19906"]["ridge"]
assert iso["keel_N"] > 0 and iso["total_sub_arctic_CR_2.4MPa_N"] > iso["keel_N"], iso
lv = json.load(open(f"{d}/level/summary.json"))
assert "ridge" not in lv and "ridge" not in lv["legs"][0]["iso19906"], "the level-ice run reports a ridge"
print(f"ok   mean Fx over 1-2 s: ridge {ridge/1e3:.0f} kN against level ice {level/1e3:.0f} kN; keel porosity {r['keel_porosity']:.3f}; ISO keel {iso['keel_N']/1e3:.1f} kN")
PY
# calibrate --keel: a scene without a ridge is refused (exit 2, naming the table), and an
# existing file that icedem did not write is never replaced.
"$icedem" calibrate "$scene" --keel --set ridge.enabled=false >"$tmp/k.txt" 2>&1
rc=$?
[ $rc -eq 2 ] || { cat "$tmp/k.txt"; fail "calibrate --keel without a ridge: exit $rc, not 2"; }
grep -q "\[ridge\]" "$tmp/k.txt" || { cat "$tmp/k.txt"; fail "the refusal does not name the [ridge] table"; }
echo "mine" >"$tmp/mine.json"
"$icedem" calibrate "$scene" --keel --json "$tmp/mine.json" --force >"$tmp/k2.txt" 2>&1
rc=$?
[ $rc -eq 2 ] && [ "$(cat "$tmp/mine.json")" = mine ] || { cat "$tmp/k2.txt"; fail "calibrate --keel replaced a file it did not write (exit $rc)"; }
echo "ok   calibrate --keel refuses a scene without a ridge and a file it did not write"
# --box takes three block counts, each in [2, 64]; anything else is refused before any work.
for bad in 4x4 4x4x1 4x65x4; do
  "$icedem" calibrate "$scene" --keel --box "$bad" >"$tmp/k3.txt" 2>&1
  rc=$?
  [ $rc -ne 0 ] && grep -q -- "--box" "$tmp/k3.txt" || { cat "$tmp/k3.txt"; fail "calibrate --keel --box $bad: exit $rc without naming --box"; }
done
echo "ok   calibrate --keel refuses a box of other than three block counts in [2, 64]"
# --curve writes a new file only (an existing one, whoever wrote it, is refused and kept), and
# only with --keel.
echo "mine" >"$tmp/curve.csv"
"$icedem" calibrate "$scene" --keel --curve "$tmp/curve.csv" >"$tmp/k4.txt" 2>&1
rc=$?
[ $rc -eq 2 ] && [ "$(cat "$tmp/curve.csv")" = mine ] && grep -q -- "--curve" "$tmp/k4.txt" ||
  { cat "$tmp/k4.txt"; fail "calibrate --keel --curve on an existing file: exit $rc, or the file changed"; }
"$icedem" calibrate "$scene" --curve "$tmp/new.csv" >"$tmp/k5.txt" 2>&1
rc=$?
[ $rc -ne 0 ] && [ ! -e "$tmp/new.csv" ] && grep -q -- "--keel" "$tmp/k5.txt" ||
  { cat "$tmp/k5.txt"; fail "calibrate --curve without --keel: exit $rc"; }
echo "ok   calibrate --curve refuses an existing file and needs --keel"
# --normal-stresses (kPa): at least two, positive and apart, with --keel; the shear tests then
# bear those stresses (the servo holds each within a fifth of its value at the peak), and a
# specimen too small to carry any shear is refused, not fitted into a NaN cohesion.
for bad in 3 3,3 3,-1; do
  "$icedem" calibrate "$scene" --keel --normal-stresses "$bad" >"$tmp/n1.txt" 2>&1
  rc=$?
  [ $rc -eq 2 ] && grep -q -- "--normal-stresses" "$tmp/n1.txt" ||
    { cat "$tmp/n1.txt"; fail "calibrate --keel --normal-stresses $bad: exit $rc without naming the option"; }
done
"$icedem" calibrate "$scene" --normal-stresses 1,2 >"$tmp/n2.txt" 2>&1
rc=$?
[ $rc -ne 0 ] && grep -q -- "--keel" "$tmp/n2.txt" || { cat "$tmp/n2.txt"; fail "--normal-stresses without --keel: exit $rc"; }
# --peak-rate-window: a factor in [0.01, 100] on the windows of the peaks' rates, named when refused;
# the run below takes 2 and its JSON holds the windows it used (0.1 m of travel, 2% of strain).
for bad in 0 -1 abc; do
  "$icedem" calibrate "$scene" --keel --peak-rate-window "$bad" >"$tmp/w1.txt" 2>&1
  rc=$?
  [ $rc -ne 0 ] && grep -q -- "--peak-rate-window" "$tmp/w1.txt" ||
    { cat "$tmp/w1.txt"; fail "calibrate --keel --peak-rate-window $bad: exit $rc without naming the option"; }
done
# --bedding-deg: the specimen's layers turned across the shear plane, in [0, 90] degrees, named
# when refused; a box turned by 90 shears and its JSON records the angle.
for bad in -1 91 abc; do
  "$icedem" calibrate "$scene" --keel --bedding-deg "$bad" >"$tmp/b1.txt" 2>&1
  rc=$?
  [ $rc -ne 0 ] && grep -q -- "--bedding-deg" "$tmp/b1.txt" ||
    { cat "$tmp/b1.txt"; fail "calibrate --keel --bedding-deg $bad: exit $rc without naming the option"; }
done
"$icedem" calibrate "$scene" --keel --box 4x2x3 --set ridge.porosity=0.45 --normal-stresses 1.5,3 \
  --bedding-deg 90 --json "$tmp/bedding.json" >"$tmp/b2.txt" 2>&1
rc=$?
[ $rc -le 1 ] || { cat "$tmp/b2.txt"; fail "calibrate --keel --bedding-deg 90: exit $rc"; }
python3 - "$tmp/bedding.json" <<'PY' || exit 1
import json, sys
d = json.load(open(sys.argv[1]))
assert d["bedding_deg"] == 90, d["bedding_deg"]
pts = d["specimens"][0]["points"]
assert len(pts) == 2 and all(p["peak_shear_pa"] > 0 for p in pts), pts
print("ok   --bedding-deg 90: two peaks", [round(p["peak_shear_pa"]) for p in pts], "Pa, the angle in the JSON")
PY
"$icedem" calibrate "$scene" --keel --box 4x2x3 --set ridge.porosity=0.45 --normal-stresses 1.5,3 \
  --peak-rate-window 2 --json "$tmp/normal.json" >"$tmp/n3.txt" 2>&1
rc=$?
[ $rc -le 1 ] || { cat "$tmp/n3.txt"; fail "calibrate --keel --normal-stresses 1.5,3: exit $rc"; }
python3 - "$tmp/normal.json" <<'PY' || exit 1
import json, sys
d = json.load(open(sys.argv[1]))
assert d["normal_stresses_asked_pa"] == [1500.0, 3000.0], d["normal_stresses_asked_pa"]
pts = d["specimens"][0]["points"]
assert len(pts) == 2, pts
for asked, p in zip((1500.0, 3000.0), pts):
    assert abs(p["normal_stress_pa"] - asked) < 0.2 * asked, (asked, p["normal_stress_pa"])
print("ok   --normal-stresses: tests at", [round(p["normal_stress_pa"]) for p in pts], "Pa for 1500 and 3000 asked")
w = d["peak_rate_windows"]
assert abs(w["shear_travel_m"] - 0.1) < 1e-12 and abs(w["compression_strain"] - 0.02) < 1e-12, w
assert d["bedding_deg"] == 0, d["bedding_deg"]
# Each peak has its dilation rate (a number, or null where too few readings lay around it)
# and Taylor's angle with it.
for p in pts:
    assert "dilation_rate_at_peak" in p and "taylor_friction_angle_deg" in p, p
    assert (p["dilation_rate_at_peak"] is None) == (p["taylor_friction_angle_deg"] is None), p
print("ok   --peak-rate-window 2: windows", w, "; rates at the peaks", [p["dilation_rate_at_peak"] for p in pts])
PY
"$icedem" calibrate "$scene" --keel --box 4x2x2 --set ridge.porosity=0.6 --normal-stresses 1.5,3 \
  --json "$tmp/empty.json" >"$tmp/n4.txt" 2>&1
rc=$?
[ $rc -eq 2 ] && [ ! -e "$tmp/empty.json" ] && grep -q "no shear peak" "$tmp/n4.txt" ||
  { cat "$tmp/n4.txt"; fail "a specimen that carries no shear: exit $rc (not 2), or a calibration written"; }
echo "ok   calibrate --keel refuses a specimen that carries no shear (no calibration written)"
# ridge.freeze = "settled": the ice floats alone for freeze_time, then the keel freezes; the
# checkpoint carries the freeze bonds, so a resumed run continues the same run.
frozen=(--backend cpu --set render.enabled=false --set output.snapshot_interval=0 --set ridge.freeze=settled
  --set ridge.freeze_bond_strength=0.05 --set ridge.freeze_time=0.3 --set output.checkpoint_interval=0.1)
"$icedem" run "$scene" "${frozen[@]}" --duration 0.2 --out "$tmp/fz" >"$tmp/f1.txt" 2>&1 || { cat "$tmp/f1.txt"; fail "the settled-freeze run failed"; }
"$icedem" run --resume "$tmp/fz" --duration 0.3 --backend cpu >"$tmp/f2.txt" 2>&1 || { cat "$tmp/f2.txt"; fail "resuming the settled-freeze run failed"; }
"$icedem" run "$scene" "${frozen[@]}" --duration 0.3 --out "$tmp/fz-through" >"$tmp/f3.txt" 2>&1 || { cat "$tmp/f3.txt"; fail "the uninterrupted settled-freeze run failed"; }
grep -q "froze where it lay" "$tmp/fz-through/log.txt" || fail "log.txt does not say the keel froze where it settled"
cmp -s "$tmp/fz/checkpoint.bin" "$tmp/fz-through/checkpoint.bin" || fail "the resumed settled-freeze run ends elsewhere than the uninterrupted one"
python3 - "$tmp" <<'PY' || exit 1
import json, sys
d = sys.argv[1]
built = json.load(open(f"{d}/ridge/summary.json"))
s = json.load(open(f"{d}/fz/summary.json"))
r = s["ridge"]
assert r["freeze"] == "settled" and r["settled_freeze_bonds"] > 100, r
assert r["freeze_bonds"] == r["settled_freeze_bonds"], r
assert s["bonds"] == built["bonds"] + r["settled_freeze_bonds"], (s["bonds"], built["bonds"], r)
print(f"ok   the keel froze where it settled: {r['settled_freeze_bonds']} freeze bonds; the resumed run ends as the uninterrupted one")
PY
"$icedem" validate "$scene" --set ridge.freeze=later >"$tmp/f4.txt" 2>&1
rc=$?
[ $rc -ne 0 ] && grep -q "ridge.freeze" "$tmp/f4.txt" || { cat "$tmp/f4.txt"; fail "ridge.freeze = later: exit $rc without naming the key"; }
echo "ok   ridge.freeze of another value is refused, naming the key"
# --solve-share: only where the keel freezes where it settled; a trial short of the target
# raises the share (a 4 x 2 x 3 box, two trials, a target far above both).
"$icedem" calibrate "$scene" --keel --solve-share --set ridge.keel_cohesion=5000 >"$tmp/s1.txt" 2>&1
rc=$?
[ $rc -eq 2 ] && grep -q "ridge.freeze" "$tmp/s1.txt" || { cat "$tmp/s1.txt"; fail "--solve-share as built: exit $rc without naming ridge.freeze"; }
"$icedem" calibrate "$scene" --keel --solve-share --max-trials 2 --box 4x2x3 --set ridge.porosity=0.45 \
  --set ridge.freeze=settled --set ridge.freeze_bond_strength=0.02 --set ridge.keel_cohesion=200000 \
  --json "$tmp/share.json" >"$tmp/s2.txt" 2>&1
rc=$?
[ $rc -eq 1 ] || { cat "$tmp/s2.txt"; fail "--solve-share short of its target: exit $rc, not 1"; }
python3 - "$tmp/share.json" <<'PY' || exit 1
import json, sys
t = json.load(open(sys.argv[1]))["freeze_share_trials"]
assert len(t) == 2 and t[0]["freeze_bond_strength"] == 0.02, t
assert t[1]["freeze_bond_strength"] > t[0]["freeze_bond_strength"] and t[0]["cohesion_pa"] < 200000, t
print(f"ok   --solve-share: c {t[0]['cohesion_pa']/1e3:.1f} kPa at share 0.02 short of 200 kPa, next share {t[1]['freeze_bond_strength']:.3g}")
PY
