#!/usr/bin/env bash
# Claims: `icedem run --members N` runs N members that differ only by the lattice offset
# (their resolved scenes differ in sheet.offset_along and offset_across alone, both within one
# period of the packing), and the perturbation changes the loads; ensemble.json gives for each
# headline quantity the mean, the sample standard deviation and the 95% interval of the mean
# (t_0.975 with n - 1 degrees of freedom) of the members' own summary values; `icedem summary`
# on the ensemble folder rewrites the same tables; the same seed draws the same offsets;
# --members 1 and a folder icedem did not make are refused; the same command again continues the
# ensemble (finished members stay, a missing one runs, to the same loads); a SIGTERM with members
# still to start stops the ensemble at once (exit 130), the running member checkpointed.
set -u
icedem=$1
scene=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
ens() { "$icedem" run "$scene" --backend cpu --set time.duration=0.8 --set drive.ramp=0 --set render.enabled=false --set output.snapshot_interval=0 "$@"; }

ens --members 3 --parallel 2 --out "$tmp/e" >"$tmp/out.txt" 2>&1 || { cat "$tmp/out.txt"; fail "the ensemble failed"; }
for m in 000 001 002; do
  [ -s "$tmp/e/$m/summary.json" ] || fail "member $m has no summary.json"
done
[ -f "$tmp/e/.icedem-ensemble" ] || fail "no ensemble marker"
changed=$(diff "$tmp/e/000/resolved.toml" "$tmp/e/001/resolved.toml" | grep '^[<>]' | sed 's/^[<>] *//; s/ *=.*//' | sort -u | tr '\n' ' ')
[ "$changed" = "offset_across offset_along " ] || fail "members' scenes differ in more than the lattice offset: $changed"
python3 - "$tmp/e" <<'PY' || exit 1
import json, math, sys
d = sys.argv[1]
e = json.load(open(f"{d}/ensemble.json"))
t975 = {2: 4.303}
members = [json.load(open(f"{d}/{m}/summary.json")) for m in ("000", "001", "002")]
fx = [m["legs"][0]["Fx_N"]["max"] for m in members]
q = e["quantities"]["cylinder_Fx_max_N"]
n = len(fx)
mean = sum(fx) / n
std = math.sqrt(sum((x - mean) ** 2 for x in fx) / (n - 1))
half = t975[n - 1] * std / math.sqrt(n)
assert q["n"] == 3, q
assert abs(q["mean"] - mean) <= 1e-9 * abs(mean), (q["mean"], mean)
assert abs(q["std"] - std) <= 1e-9 * std, (q["std"], std)
assert abs(q["ci95_of_mean"][0] - (mean - half)) <= 1e-9 * abs(mean) and abs(q["ci95_of_mean"][1] - (mean + half)) <= 1e-9 * abs(mean), q
assert std > 0, f"the lattice offsets left the peak loads identical: {fx}"
D = 0.25
for line in open(f"{d}/members.csv").read().split("\n")[1:]:
    if not line: continue
    m, a, c = line.split(",")
    a, c = float(a), float(c)
    assert -D < a <= 0 and abs(c) <= math.sqrt(3) / 2 * D, line
print(f"ok   cylinder Fx max over 3 members: mean {mean:.4g} N, std {std:.3g} N, 95% CI +-{half:.3g} N")
PY
cp "$tmp/e/ensemble.json" "$tmp/first.json"
"$icedem" summary "$tmp/e" >/dev/null 2>&1 || fail "icedem summary of the ensemble failed"
cmp -s "$tmp/first.json" "$tmp/e/ensemble.json" || fail "icedem summary wrote other tables"
echo "ok   icedem summary ENSEMBLE rewrites the same ensemble.json"

# The same seed draws the same offsets (a dry check: the member list is written first).
ens --members 3 --parallel 1 --out "$tmp/f" --duration 0.02 >/dev/null 2>&1 || fail "the second ensemble failed"
cmp -s "$tmp/e/members.csv" "$tmp/f/members.csv" || fail "seed 1 drew other offsets the second time"
ens --members 3 --parallel 1 --out "$tmp/g" --duration 0.02 --seed 7 >/dev/null 2>&1 || fail "seed 7 failed"
cmp -s "$tmp/e/members.csv" "$tmp/g/members.csv" && fail "seed 7 drew the offsets of seed 1"
echo "ok   the seed fixes the offsets"

msg=$(ens --members 1 --out "$tmp/h" 2>&1); rc=$?
[ $rc -eq 2 ] || fail "--members 1: exit $rc ($msg)"
mkdir "$tmp/mine" && echo keep >"$tmp/mine/notes.txt"
msg=$(ens --members 2 --out "$tmp/mine" --force 2>&1); rc=$?
[ $rc -eq 2 ] && grep -q "not made by icedem" <<<"$msg" || fail "a folder icedem did not make was not refused: exit $rc, $msg"
[ "$(cat "$tmp/mine/notes.txt")" = keep ] || fail "the user's file was touched"
msg=$(ens --members 2 --out "$tmp/e" 2>&1); rc=$?
[ $rc -eq 2 ] && grep -q -- "--force" <<<"$msg" || fail "an ensemble of other members was not refused without --force: exit $rc"
echo "ok   refusals: --members 1, a foreign folder (even with --force), another ensemble's folder without --force"

# The same command again continues the ensemble: finished members are not run again, a member
# whose folder was lost runs again, and the tables come out as before.
touch -d '2000-01-01' "$tmp/e/000/summary.json" "$tmp/e/001/summary.json"
rm -r "$tmp/e/002"
ens --members 3 --parallel 2 --out "$tmp/e" >"$tmp/cont.txt" 2>&1 || { cat "$tmp/cont.txt"; fail "continuing failed"; }
grep -q "member 000 already done" "$tmp/cont.txt" || fail "member 000 was not kept: $(cat "$tmp/cont.txt")"
[ "$(date -r "$tmp/e/000/summary.json" +%Y)" = 2000 ] || fail "member 000 ran again"
[ -s "$tmp/e/002/summary.json" ] || fail "the lost member 002 did not run again"
python3 -c "import json,sys; a=json.load(open(sys.argv[1]))['quantities']['cylinder_Fx_max_N']; b=json.load(open(sys.argv[2]))['quantities']['cylinder_Fx_max_N']; assert a['members']==b['members'], (a['members'], b['members'])" "$tmp/first.json" "$tmp/e/ensemble.json" || fail "the continued ensemble's member values differ"
echo "ok   the same command continues the ensemble (finished members kept, a lost one rerun to the same loads)"

# A scheduler's SIGTERM while members are still to start: the running member writes its
# checkpoint, no other member starts, and the ensemble exits 130 at once (it used to wait
# forever, spinning, for the members it would no longer launch).
# (exec: $! is icedem itself, not a subshell running it)
(exec "$icedem" run "$scene" --backend cpu --set time.duration=60 --set drive.ramp=0 --set render.enabled=false \
  --set output.snapshot_interval=0 --members 3 --parallel 1 --out "$tmp/t") >"$tmp/term.txt" 2>&1 &
pid=$!
for _ in $(seq 1 600); do grep -q "t = " "$tmp/t/member-000.txt" 2>/dev/null && break; sleep 0.1; done
grep -q "t = " "$tmp/t/member-000.txt" || { kill -9 $pid; fail "member 000 showed no progress within 60 s"; }
kill -TERM $pid
for _ in $(seq 1 300); do kill -0 $pid 2>/dev/null || break; sleep 0.1; done
if kill -0 $pid 2>/dev/null; then
  kill -9 $pid
  fail "the ensemble did not exit within 30 s of SIGTERM: $(tail -3 "$tmp/term.txt")"
fi
wait $pid
rc=$?
[ $rc -eq 130 ] || fail "SIGTERM: exit $rc, expected 130 ($(tail -3 "$tmp/term.txt"))"
grep -q "ensemble interrupted" "$tmp/term.txt" || fail "the stop was not reported: $(tail -3 "$tmp/term.txt")"
[ ! -e "$tmp/t/001" ] || fail "member 001 started after the stop"
[ -s "$tmp/t/000/checkpoint.bin" ] || fail "the stopped member 000 wrote no checkpoint"
echo "ok   SIGTERM with members still to start: member 000 checkpointed, none started after it, exit 130"
echo PASS
