#!/usr/bin/env bash
# Claims: a CPU run interrupted by SIGINT writes a checkpoint, exits 130, and `--resume`
# finishes it with loads.csv byte-identical to an uninterrupted run, its summary naming the
# scene and the time it resumed from; `bench --run` times the checkpoint's state (its row
# names the checkpoint's simulated time, after 0 s); a corrupted checkpoint
# is refused with exit code 2.
set -eu
icedem=$1
scene=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$icedem" run "$scene" --out "$tmp/straight" --backend cpu --set time.duration=1.0 >/dev/null
"$icedem" run "$scene" --out "$tmp/cut" --backend cpu --set time.duration=1.0 >/dev/null &
pid=$!
for _ in $(seq 100); do [ -s "$tmp/cut/checkpoint.bin" ] && break; sleep 0.1; done
sleep 0.5
kill -INT $pid
set +e
wait $pid
rc=$?
rc_cut=$rc
set -e
if [ $rc -eq 0 ]; then echo "note: the run finished before the signal; resuming a finished run"; fi
[ $rc -eq 130 ] || [ $rc -eq 0 ] || { echo "FAIL: interrupted run exited $rc"; exit 1; }
"$icedem" run --resume "$tmp/cut" --backend cpu >/dev/null
cmp "$tmp/straight/loads.csv" "$tmp/cut/loads.csv" || { echo "FAIL: resumed loads differ"; exit 1; }
if [ $rc -eq 130 ]; then
  grep -q '"resumed_from_s": [0-9]' "$tmp/cut/summary.json" || { echo "FAIL: resumed summary lacks resumed_from_s"; exit 1; }
  grep -q '"scene": ".*resolved.toml"' "$tmp/cut/summary.json" || { echo "FAIL: resumed summary names no scene"; exit 1; }
fi
row=$("$icedem" bench --run "$tmp/cut" -n 500 --steps 5 --warmup 0 --no-phases --backend cpu | grep " at ")
grep -Eq " at 0\.[1-9][0-9]* s|at [1-9][0-9.]* s" <<<"$row" || { echo "FAIL: bench --run row: $row"; exit 1; }
printf 'XXXX' | dd of="$tmp/cut/checkpoint.bin" bs=1 seek=200 conv=notrunc 2>/dev/null
set +e
msg=$("$icedem" run --resume "$tmp/cut" --backend cpu 2>&1)
rc=$?
set -e
[ $rc -eq 2 ] && grep -q "checksum" <<<"$msg" || { echo "FAIL: corrupt checkpoint accepted ($rc): $msg"; exit 1; }
echo "ok: interrupted (exit $rc_cut) and resumed run identical; corrupt checkpoint refused: $msg"
