#!/usr/bin/env bash
# Claims:
# - a CPU run interrupted by SIGINT writes a checkpoint, exits 130, and `--resume` finishes it
#   with loads.csv, jam-free summary.json (less the fields of the command itself: wall_s,
#   particle_steps_per_s, resumed_from_s, its list builds and their time), ice.pvd and every .vtp byte-identical to an
#   uninterrupted run; the summary names the scene file, not resolved.toml;
# - a checkpoint interval does not move snapshots (the .pvd and .vtp files are the same with
#   and without one);
# - `--resume` of a finished run is refused and changes nothing; `--resume --duration` shorter
#   than the run is refused; a longer one continues from the final state to the same loads as
#   a straight run of that length, and resolved.toml then says the new duration;
# - while a run is continued, the earlier summary.json is gone (it would describe other data);
# - `bench --run` times the checkpoint's state; a corrupted checkpoint is refused (exit 2).
set -eu
icedem=$1
scene=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
# summary.json less what belongs to one command (its wall time and rate, its list builds and their time, where it resumed).
strip() { python3 -c 'import json,sys; j=json.load(open(sys.argv[1]))
for k in ("wall_s","particle_steps_per_s","resumed_from_s","list_builds_this_command","list_build_s","list_build_share_of_wall"): j.pop(k,None)
print(json.dumps(j,indent=1,sort_keys=True))' "$1"; }
same_run() {  # same_run A B: the results of two run folders agree byte for byte
  cmp "$1/loads.csv" "$2/loads.csv" || fail "loads.csv of $1 and $2 differ"
  cmp "$1/vtk/ice.pvd" "$2/vtk/ice.pvd" || fail "ice.pvd of $1 and $2 differ"
  for f in "$1"/vtk/*.vtp; do cmp "$f" "$2/vtk/$(basename "$f")" || fail "$(basename "$f") of $1 and $2 differ"; done
  [ "$(ls "$1/vtk" | wc -l)" -eq "$(ls "$2/vtk" | wc -l)" ] || fail "$1 and $2 hold different snapshots"
  diff <(strip "$1/summary.json") <(strip "$2/summary.json") || fail "summary.json of $1 and $2 differ"
}
common=(--backend cpu --set render.enabled=false)
"$icedem" run "$scene" --out "$tmp/straight" "${common[@]}" --set time.duration=0.6 >/dev/null
"$icedem" run "$scene" --out "$tmp/cut" "${common[@]}" --set time.duration=0.6 --set output.checkpoint_interval=0 \
  --set output.progress_interval=0.05 >"$tmp/cut.out" &
pid=$!
for _ in $(seq 300); do grep -q "t = 0\.[2-4]" "$tmp/cut.out" 2>/dev/null && break; sleep 0.05; done
kill -INT $pid
set +e
wait $pid
rc=$?
set -e
[ $rc -eq 130 ] || fail "interrupted run exited $rc, expected 130"
grep -q "interrupted at t = " "$tmp/cut/log.txt" || fail "log.txt does not say where the run was interrupted"
"$icedem" run --resume "$tmp/cut" --backend cpu >/dev/null
same_run "$tmp/straight" "$tmp/cut"
grep -q '"resumed_from_s": 0\.[1-9]' "$tmp/cut/summary.json" || fail "resumed summary lacks resumed_from_s"
grep -q "\"scene\": \"$(cd "$(dirname "$scene")" && pwd)/$(basename "$scene")\"" "$tmp/cut/summary.json" ||
  fail "resumed summary does not name the scene file: $(grep '"scene"' "$tmp/cut/summary.json")"

# A checkpoint interval leaves the snapshots where they were.
"$icedem" run "$scene" --out "$tmp/ck" "${common[@]}" --set time.duration=0.6 --set output.checkpoint_interval=0.07 >/dev/null
cmp "$tmp/straight/vtk/ice.pvd" "$tmp/ck/vtk/ice.pvd" || fail "a checkpoint interval moved the snapshots"
for f in "$tmp/straight"/vtk/*.vtp; do cmp "$f" "$tmp/ck/vtk/$(basename "$f")" || fail "checkpoints changed $(basename "$f")"; done

# A finished run: --resume alone is refused and leaves every file as it was.
before=$(cd "$tmp/straight" && find . -type f | sort | xargs md5sum)
set +e
msg=$("$icedem" run --resume "$tmp/straight" --backend cpu 2>&1)
rc=$?
msg2=$("$icedem" run --resume "$tmp/straight" --duration 0.3 --backend cpu 2>&1)
rc2=$?
set -e
[ $rc -eq 2 ] && grep -q "finished" <<<"$msg" && grep -q -- "--duration" <<<"$msg" ||
  fail "resume of a finished run gave $rc: $msg"
[ $rc2 -eq 2 ] && grep -q "already at t = " <<<"$msg2" || fail "resume --duration shorter than the run gave $rc2: $msg2"
[ "$(cd "$tmp/straight" && find . -type f | sort | xargs md5sum)" = "$before" ] || fail "a refused resume changed files"

# Extending it: the summary is gone while the run goes on, then back; the result equals a
# straight 0.9 s run, and resolved.toml says 0.9.
"$icedem" run "$scene" --out "$tmp/long" "${common[@]}" --set time.duration=0.9 >/dev/null
"$icedem" run --resume "$tmp/straight" --duration 0.9 --backend cpu >"$tmp/ext.out" &
pid=$!
# Watched while the run lasts (not at a progress line: a fast run may end between the two).
gone=0
while kill -0 $pid 2>/dev/null; do
  [ -e "$tmp/straight/summary.json" ] || { gone=1; break; }
  sleep 0.01
done
wait $pid
[ $gone -eq 1 ] || fail "the earlier summary.json stayed while the run was continued"
same_run "$tmp/long" "$tmp/straight"
dur=$(python3 -c 'import tomllib,sys; print(tomllib.load(open(sys.argv[1],"rb"))["time"]["duration"])' "$tmp/straight/resolved.toml")
[ "$dur" = "0.9" ] || fail "resolved.toml says duration $dur after --resume --duration 0.9"

row=$("$icedem" bench --run "$tmp/cut" -n 500 --steps 5 --warmup 0 --no-phases --backend cpu | grep " at ")
grep -Eq " at 0\.(6|59)" <<<"$row" || fail "bench --run row: $row"
printf 'XXXX' | dd of="$tmp/cut/checkpoint.bin" bs=1 seek=200 conv=notrunc 2>/dev/null
set +e
"$icedem" run --resume "$tmp/cut" --duration 1 --backend cpu >"$tmp/corrupt.out" 2>&1
rc=$?
set -e
[ $rc -eq 2 ] && grep -q "checksum" "$tmp/corrupt.out" || fail "corrupt checkpoint accepted ($rc): $(cat "$tmp/corrupt.out")"
echo "ok: interrupted and resumed run byte-identical (loads, summary, .pvd, .vtp); finished run refused, extended to a straight run's loads; corrupt checkpoint refused"
