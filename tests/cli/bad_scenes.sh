#!/usr/bin/env bash
# Claim: every malformed scene in tests/data/bad_scenes is refused by `icedem validate` and
# `icedem run` with exit code 2, a message naming the file and the key (the `# expect:` line),
# and no run folder written.
set -u
icedem=$1
dir=$2
tmp=$(mktemp -d)
fail=0
count=0
for f in "$dir"/*.toml; do
  count=$((count + 1))
  expect=$(sed -n 's/^# expect: //p' "$f" | head -1)
  for cmd in validate run; do
    out="$tmp/run-$(basename "$f" .toml)"
    if [ "$cmd" = run ]; then args=(run "$f" --out "$out" --backend cpu); else args=(validate "$f"); fi
    msg=$("$icedem" "${args[@]}" 2>&1 >/dev/null)
    rc=$?
    if [ $rc -ne 2 ]; then echo "FAIL $f ($cmd): exit code $rc, expected 2: $msg"; fail=1; fi
    if ! grep -qF -- "$expect" <<<"$msg"; then echo "FAIL $f ($cmd): message lacks '$expect': $msg"; fail=1; fi
    if ! grep -qF -- "$(basename "$f")" <<<"$msg"; then echo "FAIL $f ($cmd): message does not name the file: $msg"; fail=1; fi
    if [ "$cmd" = run ] && [ -e "$out" ]; then echo "FAIL $f: run folder written despite bad input"; fail=1; fi
  done
  echo "ok   $(basename "$f"): $msg"
done
rm -rf "$tmp"
[ "$count" -ge 15 ] || { echo "FAIL: only $count bad scenes"; fail=1; }
exit $fail
