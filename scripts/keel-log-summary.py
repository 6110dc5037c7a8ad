#!/usr/bin/env python3
"""The keel shear box's and compressions' results read from `icedem calibrate --keel` logs.

A calibration's JSON is written only when every specimen has finished; a run stopped early
(a time limit) leaves its log. This reads what the logs hold, complete or cut: each
specimen's shear tests (sigma_n, tau_peak and, where the specimen's table was printed,
Taylor's angle), its shear fit tau = c + sigma tan(phi) (the log's own, or a least-squares
fit of the printed peaks where the log stops before it), and each compression it reached
(sigma_3, the peak sigma_1) beside the shear fit's Mohr-Coulomb prediction,
sigma_1 = sigma_3 K_p + 2 c sqrt(K_p), K_p = tan^2(45 + phi / 2), and Rowe's angle where the
round trip's line was printed. Then, over every log given: the specimens' c and phi, Taylor's
and Rowe's angles (mean and 95% interval of the mean, Student's t) and the measured over
predicted sigma_1 (median and range).

    scripts/keel-log-summary.py LOG.txt...
"""
import math
import os
import re
import statistics
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from keel_stats import mean_interval, passive  # noqa: E402

NUM = r"(-?[\d.]+(?:e[-+]?\d+)?)"
TEST = re.compile(r"^  test (\d+) of \d+: sigma " + NUM + r" kPa, peak " + NUM + " kPa")
SPECIMEN = re.compile(r"^specimen \d+ \(seed (\d+)\)")
TABLE_ROW = re.compile(r"^\s+" + r"\s+".join([NUM] * 12) + r"\s*$")
FIT = re.compile(r"^  fit: c = " + NUM + r" kPa, phi = " + NUM + " deg")
COMPRESSION = re.compile(r"^  compression \d+ of \d+: consolidated by [\d.]+ m, sigma_3 " + NUM +
                         r" kPa, peak sigma_1 " + NUM + " kPa")
ROUND_TRIP = re.compile(r"^  round trip: sigma_3 " + NUM + r" kPa: .*Rowe's angle " + NUM + " deg")


def line_fit(points):
    """Least squares tau = c + sigma tan(phi): (c, phi in deg)."""
    n = len(points)
    sx, sy = sum(p[0] for p in points), sum(p[1] for p in points)
    sxx, sxy = sum(p[0] ** 2 for p in points), sum(p[0] * p[1] for p in points)
    slope = (n * sxy - sx * sy) / (n * sxx - sx * sx)
    return (sy - slope * sx) / n, math.degrees(math.atan(slope))


def read(path):
    """The log's specimens, in order: each a dict of its tests, taylor, fit, compressions, rowe."""
    specimens, current = [], None

    def fresh():
        return {"seed": None, "tests": [], "taylor": [], "fit": None, "compressions": [], "rowe": []}

    current = fresh()
    try:
        lines = open(path).read().splitlines()
    except OSError as e:
        print(f"keel-log-summary: {path}: {e}", file=sys.stderr)
        sys.exit(2)
    for line in lines:
        if m := TEST.match(line):
            if m.group(1) == "1" and (current["tests"] and (current["fit"] or current["seed"])):
                specimens.append(current)
                current = fresh()
            current["tests"].append((float(m.group(2)), float(m.group(3))))
        elif m := SPECIMEN.match(line):
            current["seed"] = int(m.group(1))
        elif m := TABLE_ROW.match(line):
            current["taylor"].append(float(m.group(12)))
        elif m := FIT.match(line):
            current["fit"] = (float(m.group(1)), float(m.group(2)))
        elif m := COMPRESSION.match(line):
            current["compressions"].append((float(m.group(1)), float(m.group(2))))
        elif m := ROUND_TRIP.match(line):
            current["rowe"].append(float(m.group(2)))
    if current["tests"]:
        specimens.append(current)
    return specimens


def main(paths):
    if not paths:
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    cs, phis, taylor, rowe, ratios = [], [], [], [], []
    for path in paths:
        for s in read(path):
            if len(s["tests"]) < 2:
                print(f"{path} seed {s['seed']}: {len(s['tests'])} shear test, no fit")
                continue
            fit = s["fit"] or line_fit(s["tests"])
            c, phi = fit
            cs.append(c)
            phis.append(phi)
            taylor += s["taylor"]
            rowe += s["rowe"]
            cells = []
            for s3, s1 in s["compressions"]:
                k = passive(phi)
                predicted = s3 * k + 2 * c * math.sqrt(k)
                ratios.append(s1 / predicted)
                cells.append(f"sigma_3 {s3:.2f} -> {s1:.1f} kPa against {predicted:.1f} (x{s1 / predicted:.2f})")
            seed = s["seed"] if s["seed"] is not None else "? (the log stops before its specimen's line)"
            print(f"{path} seed {seed}: {len(s['tests'])} shear tests, fit c {c:.2f} kPa, phi {phi:.1f} deg"
                  f"{'' if s['fit'] else ' (fitted here: the log stops before its fit)'}; Taylor "
                  f"{', '.join(f'{t:.1f}' for t in s['taylor']) or 'not printed'}; compressions: "
                  f"{'; '.join(cells) or 'none'}; Rowe {', '.join(f'{r:.1f}' for r in s['rowe']) or 'not printed'}")
    if cs:
        (cm, ch), (pm, ph) = mean_interval(cs), mean_interval(phis)
        print(f"shear fits over {len(cs)} specimens: c {cm:.2f} +- {ch:.2f} kPa, phi {pm:.1f} +- {ph:.1f} deg")
    if taylor:
        m, h = mean_interval(taylor)
        print(f"Taylor's angle over {len(taylor)} shear tests: {m:.1f} +- {h:.1f} deg")
    if rowe:
        m, h = mean_interval(rowe)
        print(f"Rowe's angle over {len(rowe)} compressions: {m:.1f} +- {h:.1f} deg")
    if ratios:
        print(f"measured / shear fit: median {statistics.median(ratios):.2f}, {min(ratios):.2f}-{max(ratios):.2f}"
              f" over {len(ratios)} compressions")


if __name__ == "__main__":
    main(sys.argv[1:])
