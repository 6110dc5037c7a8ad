#!/usr/bin/env bash
# Claims: the quickstart's VTK snapshots are binary (appended, zlib) and at most 40 bytes a
# particle each; the .pvd lists each snapshot at its own time with the legs beside it; the
# files are read back by VTK's own reader (python3-vtk9) when it is installed, and always by
# icedem's reader (`icedem render` turns every snapshot into a frame).
set -eu
icedem=$1
scene=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
"$icedem" run "$scene" --out "$tmp/q" --backend cpu --duration 1.0 --set render.enabled=false >/dev/null
particles=$(sed -n 's/.*"particles": \([0-9]*\).*/\1/p' "$tmp/q/summary.json")
worst=0
for f in "$tmp/q/vtk"/ice_*.vtp; do
  grep -aq 'compressor="vtkZLibDataCompressor"' "$f" || fail "$(basename "$f") is not zlib-compressed"
  grep -aq 'format="ascii"' "$f" && fail "$(basename "$f") holds ASCII arrays"
  b=$(( $(stat -c %s "$f") / particles ))
  [ "$b" -gt "$worst" ] && worst=$b
  [ "$b" -le 40 ] || fail "$(basename "$f"): $b bytes a particle, more than 40"
done
snaps=$(ls "$tmp/q/vtk"/ice_*.vtp | wc -l)
[ "$snaps" -eq 5 ] || fail "$snaps snapshots, expected 5"
reader="icedem's reader only (python3-vtk9 is not installed)"
if /usr/bin/python3 -c "import vtk" 2>/dev/null; then
  /usr/bin/python3 - "$tmp/q/vtk/ice.pvd" "$particles" <<'PY' || fail "VTK's reader disagrees"
import sys, os, xml.etree.ElementTree as ET, vtk
pvd, n = sys.argv[1], int(sys.argv[2])
entries = ET.parse(pvd).getroot().find("Collection").findall("DataSet")
for e in entries:
    r = vtk.vtkXMLPolyDataReader()
    r.SetFileName(os.path.join(os.path.dirname(pvd), e.get("file")))
    r.Update()
    o = r.GetOutput()
    if e.get("part") == "1":
        assert o.GetNumberOfPolys() > 0, "legs.vtp has no triangles"
        continue
    assert o.GetNumberOfPoints() == n, (e.get("file"), o.GetNumberOfPoints(), n)
    t = o.GetFieldData().GetArray("TIME").GetValue(0)
    assert abs(t - float(e.get("timestep"))) <= 1e-15 * max(1.0, t), (t, e.get("timestep"))
    for name in ("velocity", "damage", "floe", "intact_bonds"):
        assert o.GetPointData().GetArray(name) is not None, name
    lo, hi = o.GetCellData().GetArray("bond_state").GetRange()
    assert lo >= 0 and hi <= 2 and o.GetNumberOfLines() == o.GetCellData().GetArray("bond_state").GetNumberOfTuples(), (lo, hi)
print("VTK read", len(entries), "datasets")
PY
  reader="VTK's vtkXMLPolyDataReader and icedem's reader"
fi
"$icedem" render "$tmp/q" --format png --width 64 --height 36 >/dev/null || fail "icedem render could not read the snapshots"
frames=$(ls "$tmp/q"/render_*_frames/*.png | wc -l)
[ "$frames" -eq "$snaps" ] || fail "icedem render made $frames frames of $snaps snapshots"
echo "ok: $snaps binary snapshots, at most $worst bytes a particle, read by $reader"
