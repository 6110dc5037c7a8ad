#!/usr/bin/env bash
# Claims: every malformed scene in tests/data/bad_scenes is refused by `icedem validate` and
# `icedem run` with exit code 2, a message naming the file and the key (the `# expect:` line),
# and no run folder written; so is every bad command line below (paths that are no scene
# file, NaN by --set, --set extends, bad numbers, wrong indices, an unwritable --out). A leg
# the ice can never reach is run, and warned of in log.txt and summary.json; a leg on the
# path of a turned drift is accepted.
set -u
icedem=$1
dir=$2
scene=$3  # a small valid scene for the command-line cases
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
count=0
for f in "$dir"/*.toml; do
  count=$((count + 1))
  expect=$(sed -n 's/^# expect: //p' "$f" | head -1)
  for cmd in validate run; do
    out="$tmp/run-$(basename "$f" .toml)"
    if [ "$cmd" = run ]; then args=(run "$f" --out "$out" --backend cpu); else args=(validate "$f"); fi
    msg=$(timeout 60 "$icedem" "${args[@]}" 2>&1 >/dev/null)
    rc=$?
    if [ $rc -ne 2 ]; then echo "FAIL $f ($cmd): exit code $rc, expected 2: $msg"; fail=1; fi
    if ! grep -qF -- "$expect" <<<"$msg"; then echo "FAIL $f ($cmd): message lacks '$expect': $msg"; fail=1; fi
    if ! grep -qF -- "$(basename "$f")" <<<"$msg"; then echo "FAIL $f ($cmd): message does not name the file: $msg"; fail=1; fi
    if [ "$cmd" = run ] && [ -e "$out" ]; then echo "FAIL $f: run folder written despite bad input"; fail=1; fi
  done
  echo "ok   $(basename "$f"): $msg"
done
# Command lines: EXPECTED-MESSAGE | ARGUMENTS (@S the valid scene, @T a scratch folder).
mkdir -p "$tmp/t" && : >"$tmp/t/empty.toml" && mkfifo "$tmp/t/fifo.toml" && echo x >"$tmp/t/afile"
while IFS='|' read -r expect args; do
  [ -z "$expect" ] && continue
  count=$((count + 1))
  args=${args//@S/$scene}
  args=${args//@T/$tmp/t}
  # shellcheck disable=SC2086
  msg=$(timeout 60 "$icedem" $args 2>&1 >/dev/null </dev/null)
  rc=$?
  expect=${expect% }
  if [ $rc -ne 2 ]; then echo "FAIL icedem $args: exit code $rc, expected 2: $msg"; fail=1; fi
  if ! grep -qF -- "$expect" <<<"$msg"; then echo "FAIL icedem $args: message lacks '$expect': $msg"; fail=1; fi
  [ -e "$tmp/t/out" ] && { echo "FAIL icedem $args: wrote a run folder"; fail=1; rm -rf "$tmp/t/out"; }
  echo "ok   icedem $args: $msg"
done <<'CASES'
not a regular file |validate /dev/null
not a regular file |validate /dev/zero
not a regular file |run @T/fifo.toml --out @T/out
is a folder |validate @T
the scene file is empty |run @T/empty.toml --out @T/out
water.current |run @S --set water.current=[nan,0] --out @T/out --backend cpu
numerics.gravity |validate @S --set numerics.gravity=[0,0,inf]
'extends' cannot be set |run @S --set extends=other.toml --out @T/out
must be finite |run @S --duration nan --out @T/out
must be > 0 |run @S --duration -1 --out @T/out
is not a number |run @S --duration abc --out @T/out
must be > 0 |bench --steps 0
0, its only entry |validate @S --set legs.3.diameter=2
unknown command 'frobnicate' |frobnicate
afile/out: Not a directory |run @S --out @T/afile/out --backend cpu --set render.enabled=false
is not a run folder |run --resume @T/nothing-here
--lead needs --only-leg |run @S --lead 2 --out @T/out
CASES
# A leg the ice cannot reach within the run: it runs, and the log and summary say so.
"$icedem" run "$scene" --backend cpu --out "$tmp/far" --duration 0.02 --set legs.0.x=90 --set render.enabled=false \
  --set output.snapshot_interval=0 >/dev/null 2>&1 || { echo "FAIL: the far-leg run failed"; fail=1; }
grep -q "warning: leg 'cylinder' starts at x = .*no load will act on it" "$tmp/far/log.txt" 2>/dev/null &&
  grep -q '"warnings"' "$tmp/far/summary.json" 2>/dev/null || { echo "FAIL: an unreachable leg is not warned of"; fail=1; }
# The ice's path turns with the drift: the tiny sheet (4 m x 3 m from its corner (0, -1.5))
# drifting at 30 degrees meets a leg 4.55 m along that drift and 1.5 m across it, at
# (3.190, 2.074), which a path along +x (y -1.5 .. 1.5) would refuse
# (bad_scenes/leg_outside_turned_path.toml is the converse).
"$icedem" validate "$scene" --set drive.direction_deg=30 --set legs.0.x=3.190 --set legs.0.y=2.074 >/dev/null 2>&1 ||
  { echo "FAIL: a leg on the path of a drift at 30 degrees is refused"; fail=1; }
# A drift that a timeline event turns onto the leg: the leg stands in the path of one of the
# scene's drift directions, so the scene is accepted (the tiny leg at (4.6, 0) lies outside
# the path at 90 degrees and inside it at 0).
cat >"$tmp/turning.toml" <<EOT
extends = "$(realpath "$scene")"
[drive]
direction_deg = 90.0
[sheet]
orientation_deg = 0.0
[[timeline]]
time = 0.2
drive_direction_deg = 0.0
EOT
"$icedem" validate "$tmp/turning.toml" >/dev/null 2>&1 ||
  { echo "FAIL: a leg that a timeline's turn of the drift reaches is refused"; fail=1; }
"$icedem" validate "$scene" --set drive.direction_deg=90 --set sheet.orientation_deg=0 >/dev/null 2>&1 &&
  { echo "FAIL: the same leg without the turn is accepted"; fail=1; }
[ "$count" -ge 40 ] || { echo "FAIL: only $count bad inputs"; fail=1; }
echo "bad inputs refused: $count (fail=$fail)"
exit $fail
