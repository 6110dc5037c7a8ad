#!/usr/bin/env bash
# Claims:
# - a run's progress lines carry the wall time and the list builds so far, and summary.json
#   the builds per simulated second;
# - scripts/rate-plot.sh turns them into rate.csv and rate.png: one row per progress interval
#   after the first, rates positive, and builds per simulated second whose sum over the
#   intervals' lengths is the builds counted between the first and last progress lines;
# - it refuses to replace its own outputs without --force (exit 2, files untouched), names
#   the missing file of a folder that is not a run, writes nothing into a folder without
#   icedem's run marker, and leaves no temporary file behind.
set -eu
icedem=$1
scene=$2
plot=$3
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
"$icedem" run "$scene" --out "$tmp/r" --backend cpu --set render.enabled=false --set time.duration=0.6 \
  --set output.progress_interval=0.05 >/dev/null
lines=$(grep -c "^t = .* wall [0-9.]* s  list builds [0-9]*$" "$tmp/r/log.txt" || true)
[ "$lines" -ge 3 ] || fail "only $lines progress lines with wall time and list builds"
grep -q '"list_builds_per_simulated_s"' "$tmp/r/summary.json" || fail "summary.json lacks list_builds_per_simulated_s"
"$plot" "$tmp/r" >/dev/null || fail "rate-plot.sh failed"
[ -s "$tmp/r/rate.png" ] || fail "no rate.png"
rows=$(($(wc -l <"$tmp/r/rate.csv") - 1))
[ "$rows" -eq $((lines - 1)) ] || fail "rate.csv has $rows rows for $lines progress lines"
python3 - "$tmp/r/rate.csv" "$tmp/r/log.txt" <<'PY' || fail "rate.csv does not match the log"
import csv, re, sys
rows = list(csv.DictReader(open(sys.argv[1])))
prog = [l for l in open(sys.argv[2]) if l.startswith("t = ") and " list builds " in l]
t = [float(l.split()[2]) for l in prog]
b = [int(re.search(r"list builds (\d+)", l).group(1)) for l in prog]
assert all(float(r["particle_steps_per_s"]) > 0 for r in rows), "a non-positive rate"
total = sum(float(r["list_builds_per_simulated_s"]) * (t[k + 1] - t[k]) for k, r in enumerate(rows))
assert abs(total - (b[-1] - b[0])) < 1e-3 * max(1, b[-1] - b[0]) + 0.05 * len(rows), (total, b[-1] - b[0])
PY
before=$(md5sum "$tmp/r/rate.csv" "$tmp/r/rate.png")
set +e
msg=$("$plot" "$tmp/r" 2>&1)
rc=$?
set -e
[ $rc -eq 2 ] && grep -q "exists; --force replaces it" <<<"$msg" || fail "a second plot gave $rc: $msg"
[ "$(md5sum "$tmp/r/rate.csv" "$tmp/r/rate.png")" = "$before" ] || fail "a refused plot changed its files"
"$plot" "$tmp/r" --force >/dev/null || fail "--force did not replace the plot"
mkdir "$tmp/empty"
set +e
msg=$("$plot" "$tmp/empty" 2>&1)
rc=$?
set -e
[ $rc -eq 2 ] && grep -q "log.txt: no such file" <<<"$msg" || fail "a folder without a run gave $rc: $msg"
cp "$tmp/r/log.txt" "$tmp/r/summary.json" "$tmp/empty/"
set +e
msg=$("$plot" "$tmp/empty" 2>&1)
rc=$?
set -e
[ $rc -eq 2 ] && grep -q ".icedem-run: no such file" <<<"$msg" && [ ! -e "$tmp/empty/rate.csv" ] ||
  fail "a folder icedem did not make gave $rc: $msg"
ls -A "$tmp/r" | grep -q "^\.rate\.csv\." && fail "a temporary file stayed in the run folder"
echo "PASS: rate-plot of $lines progress lines, $rows intervals"
