#!/usr/bin/env bash
# Claims: scripts/keel-log-summary.py reads an `icedem calibrate --keel` log cut before its
# specimen's fit: it fits tau = c + sigma tan(phi) to the printed peaks by least squares
# (peaks made on c = 0.5 kPa, phi = 40 deg come back as those), sets a compression's
# sigma_1 beside that line's Mohr-Coulomb prediction (sigma_3 1 kPa: 6.744 kPa, so a
# measured 13.49 kPa is twice it), and takes a complete log's own printed fit and Rowe's
# angle; a missing file exits with status 2.
set -u
script=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cat >"$tmp/cut.txt" <<'LOG'
keel rubble of scene.toml: blocks 0.5 m (D = 0.25 m), each with its own lattice turned at random, porosity 0.45
  test 1 of 3: sigma 1 kPa, peak 1.33910 kPa at 0.5 m of travel (10 s)
  test 2 of 3: sigma 2 kPa, peak 2.17819 kPa at 0.5 m of travel (20 s)
  test 3 of 3: sigma 4 kPa, peak 3.85639 kPa at 0.5 m of travel (30 s)
  compression 1 of 2: consolidated by 0.4 m, sigma_3 1 kPa, peak sigma_1 13.49 kPa at strain 0.09 (40 s)
LOG
cat >"$tmp/whole.txt" <<'LOG'
  test 1 of 3: sigma 1.2 kPa, peak 1.3 kPa at 0.5 m of travel (10 s)
  test 2 of 3: sigma 2.8 kPa, peak 3.1 kPa at 0.5 m of travel (20 s)
  test 3 of 3: sigma 4.4 kPa, peak 4.8 kPa at 0.6 m of travel (30 s)
specimen 1 (seed 2): box 6.00 x 2.92 x 2.90 m, 1916 particles in 244 blocks, porosity 0.451, 0 freeze bonds
   sigma_n kPa   tau_peak kPa   drag off kPa travel at peak m     dilation m    consolidation m  porosity consolidated  settled bonds  plane bonds    plane c kPa  dy/dx at peak     Taylor deg
         1.218          1.364          0.052           0.5821         0.0195             0.6441                  0.295              0            0          0.000         0.1162           45.1
  fit: c = 0.0774 kPa, phi = 47.1 deg
  compression 1 of 2: consolidated by 0.430 m, sigma_3 1.34 kPa, peak sigma_1 15.4 kPa at strain 0.099 (72 s)
  round trip: sigma_3 1.34 kPa: sigma_1 15.4 kPa measured, 9.08 kPa from the shear fit (ratio 1.69); dilatancy D 1.127 at the peak, Rowe's angle 55.1 deg
LOG
out=$(python3 "$script" "$tmp/cut.txt" "$tmp/whole.txt") || { echo "FAIL: exit status $?"; exit 1; }
echo "$out"
fail=0
grep -q "cut.txt seed ?.*fit c 0.50 kPa, phi 40.0 deg (fitted here" <<<"$out" || { echo "FAIL: the cut log's fit"; fail=1; }
grep -q "sigma_3 1.00 -> 13.5 kPa against 6.7 (x2.00)" <<<"$out" || { echo "FAIL: the compression against the fit"; fail=1; }
grep -q "whole.txt seed 2: 3 shear tests, fit c 0.08 kPa, phi 47.1 deg; Taylor 45.1;.*Rowe 55.1" <<<"$out" ||
  { echo "FAIL: the complete log's own fit, Taylor and Rowe"; fail=1; }
grep -q "Rowe's angle over 1 compressions: 55.1" <<<"$out" || { echo "FAIL: the pooled Rowe angle"; fail=1; }
python3 "$script" "$tmp/none.txt" >/dev/null 2>&1
[ $? -eq 2 ] || { echo "FAIL: a missing file should exit 2"; fail=1; }
exit $fail
