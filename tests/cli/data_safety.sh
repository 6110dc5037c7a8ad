#!/usr/bin/env bash
# Claims: icedem writes or replaces only folders it made. `--force` refuses a folder without
# its .icedem-run marker (the user's files stay), a plain file (even an empty one), '.', a
# folder above the current one, '/' and the home folder; without --force an earlier run is
# refused; with --force a run folder of icedem's is replaced, and a file the user added to it
# stays (the log names it). A scene name that would leave the output root is refused.
set -u
icedem=$1
scene=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
run() { "$icedem" run "$scene" --backend cpu --duration 0.05 --set render.enabled=false --set output.snapshot_interval=0 "$@"; }
expect_refused() {  # expect_refused WHAT MESSAGE-PART ARGS...: exit 2 with the message
  local what=$1 part=$2; shift 2
  local msg rc
  msg=$(run "$@" 2>&1 >/dev/null); rc=$?
  [ $rc -eq 2 ] || fail "$what: exit $rc, expected 2 ($msg)"
  grep -qF -- "$part" <<<"$msg" || fail "$what: message lacks '$part': $msg"
  echo "ok   $what: $msg"
}
cd "$tmp"
mkdir -p sandbox/thesis && echo "chapter" >sandbox/thesis/chapter1.tex && echo "1,2" >sandbox/measurements.csv
expect_refused "--force on a folder icedem did not make" "not made by icedem" --out sandbox --force
[ -s sandbox/thesis/chapter1.tex ] && [ -s sandbox/measurements.csv ] || fail "the user's files were touched"
echo "data" >plain.txt; : >empty.txt
expect_refused "--out on a file" "is a file" --out plain.txt --force
expect_refused "--out on an empty file" "is a file" --out empty.txt --force
[ -f empty.txt ] && [ "$(cat plain.txt)" = data ] || fail "a file given as --out was changed"
mkdir -p work/sub && echo keep >work/notes.txt
(cd work/sub && expect_refused "--out . with --force" "current folder" --out . --force)
(cd work/sub && expect_refused "--out .. with --force" "current folder" --out .. --force)
[ -s work/notes.txt ] || fail "the working folder was touched"
expect_refused "--out / with --force" "root of the file system" --out / --force
mkdir -p home && HOME="$tmp/home" expect_refused "--out \$HOME with --force" "home folder" --out "$tmp/home" --force
# An icedem run folder: refused without --force, replaced with it; a file the user put in it stays.
run --out r >/dev/null || fail "first run"
[ -f r/.icedem-run ] || fail "the run folder has no marker"
expect_refused "an earlier run without --force" "use --force" --out r
echo "mine" >r/my-notes.txt; mkdir r/vtk 2>/dev/null; echo "mine too" >r/vtk/my-view.pvsm
run --out r --force >/dev/null || fail "--force on icedem's own run folder"
[ "$(cat r/my-notes.txt)" = mine ] && [ "$(cat r/vtk/my-view.pvsm)" = "mine too" ] || fail "--force removed the user's files"
grep -q "kept what icedem did not write.*my-notes.txt" r/log.txt || fail "the log does not name the kept files"
[ -s r/summary.json ] || fail "the forced run left no summary"
# Names that would leave out/: refused before anything is written.
for name in "../../victim" "" "/abs/path" "a/b"; do
  mkdir -p victim out/keep && echo v >victim/v.txt && echo k >out/keep/k.txt
  msg=$("$icedem" run "$scene" --backend cpu --set "scene.name=\"$name\"" --force 2>&1 >/dev/null); rc=$?
  [ $rc -eq 2 ] && grep -q "scene.name" <<<"$msg" || fail "scene.name = '$name': exit $rc: $msg"
  [ -s victim/v.txt ] && [ -s out/keep/k.txt ] || fail "scene.name = '$name' deleted files"
  echo "ok   scene.name = '$name': $msg"
done
echo "ok: --force replaces only icedem's run folders and only icedem's files in them"
