#!/usr/bin/env python3
"""The keel round trip read through the shear box's stress path (docs/calibration.md).

A direct shear box forces failure on its horizontal plane, which is not the plane of the
greatest stress obliquity. For a rubble that fails in plane strain with friction angle phi and
dilation angle psi, Davis (1968) gives what the box measures on that plane:

    tan(phi_ds) = sin(phi) cos(psi) / (1 - sin(phi) sin(psi))

So the box's phi_ds and its measured dilation (psi = atan(dilation / travel) at the peak,
the mean over a specimen's tests) give the plane-strain phi, and with it the major stress of
the plane-strain compression, sigma_1 = sigma_3 K_p + 2 c sqrt(K_p), K_p = tan^2(45 + phi/2),
beside the measured peak and the shear fit's own prediction (phi_ds taken for phi).

Where the files hold the rates at the peaks (dilation_rate_at_peak, dilatancy_at_peak), the
same peaks are also read through stress-dilatancy: Taylor's energy correction for the shear
tests, tan(phi) = tau / sigma - dy/dx, and Rowe's relation for the compressions,
sigma_1 / sigma_3 = tan^2(45 + phi_f / 2) D; the two angles over the specimens, with their
95% intervals, at the lower and the upper stress.

    scripts/keel-stress-path.py FILE.json...   (icedem calibrate --keel ... --round-trip --json)
"""
import json
import math
import os
import statistics
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from keel_stats import mean_interval, passive  # noqa: E402


def plane_strain_phi(phi_ds, psi):
    """Davis's relation solved for phi (deg); None where no phi below 90 deg gives phi_ds."""
    t = math.tan(math.radians(phi_ds))
    s = t / (math.cos(math.radians(psi)) + t * math.sin(math.radians(psi)))
    return math.degrees(math.asin(s)) if 0 < s < 1 else None


def rows(v):  # a table stored as columns or as a list of rows
    return [dict(zip(v, r)) for r in zip(*v.values())] if isinstance(v, dict) else v


def fail(message):
    """Bad input: the message on stderr, exit status 2."""
    print(f"keel-stress-path: {message}", file=sys.stderr)
    sys.exit(2)


def main(paths):
    if not paths:
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    by_fit, by_davis = [], []
    taylor, rowe = {"lower": [], "upper": []}, {"lower": [], "upper": []}
    for path in paths:
        try:
            doc = json.load(open(path))
        except (OSError, ValueError) as e:
            fail(f"{path}: {e}")
        try:
            specimens = [(s, rows(s["points"]), rows(s["plane_strain_compression"])) for s in doc["specimens"]]
        except (KeyError, TypeError) as e:
            fail(f"{path}: no shear points and round trip of a specimen ({e}); "
                 "give files of icedem calibrate --keel --round-trip --json")
        for s, points, compressions in specimens:
            psi = statistics.mean(math.degrees(math.atan2(p["dilation_m"], p["travel_at_peak_m"])) for p in points)
            c, phi_ds = s["cohesion_pa"], s["friction_angle_deg"]
            phi = plane_strain_phi(phi_ds, psi)
            cells = []
            for x in compressions:
                s3, s1 = x["confining_stress_pa"], x["peak_axial_stress_pa"]
                fit = s3 * passive(phi_ds) + 2 * c * math.sqrt(passive(phi_ds))
                by_fit.append(s1 / fit)
                cell = f"sigma_3 {s3 / 1e3:.2f} kPa: measured {s1 / 1e3:.1f}, shear fit {fit / 1e3:.1f} (x{s1 / fit:.2f})"
                if phi is not None:
                    davis = s3 * passive(phi) + 2 * c * math.sqrt(passive(phi))
                    by_davis.append(s1 / davis)
                    cell += f", Davis {davis / 1e3:.1f} (x{s1 / davis:.2f})"
                cells.append(cell)
            phi_text = f"{phi:.1f}" if phi is not None else "none below 90"
            print(f"{path} seed {s['seed']}: c {c / 1e3:.2f} kPa, phi_ds {phi_ds:.1f} deg, psi {psi:.1f} deg"
                  f" -> plane-strain phi {phi_text} deg")
            for cell in cells:
                print("  " + cell)
            if all(p.get("taylor_friction_angle_deg") is not None for p in points) and all(
                    x.get("rowe_friction_angle_deg") is not None for x in compressions) and compressions:
                # The lower and the upper half of each test's stresses (by sigma_n, by sigma_3).
                by_sigma = sorted(points, key=lambda p: p["normal_stress_pa"])
                by_s3 = sorted(compressions, key=lambda x: x["confining_stress_pa"])
                for i, p in enumerate(by_sigma):
                    taylor["lower" if i < len(by_sigma) / 2 else "upper"].append(p["taylor_friction_angle_deg"])
                for i, x in enumerate(by_s3):
                    rowe["lower" if i < len(by_s3) / 2 else "upper"].append(x["rowe_friction_angle_deg"])
                t = ", ".join(f"{p['taylor_friction_angle_deg']:.1f} (dy/dx {p['dilation_rate_at_peak']:.3f})"
                              f" at {p['normal_stress_pa'] / 1e3:.2f}" for p in by_sigma)
                r = ", ".join(f"{x['rowe_friction_angle_deg']:.1f} (D {x['dilatancy_at_peak']:.3f})"
                              f" at sigma_3 {x['confining_stress_pa'] / 1e3:.2f}" for x in by_s3)
                print(f"  stress-dilatancy: shear tests' Taylor angles {t} kPa; compressions' Rowe angles {r} kPa")
    for name, r in (("shear fit", by_fit), ("Davis", by_davis)):
        if r:
            print(f"measured / {name}: median {statistics.median(r):.2f}, {min(r):.2f}-{max(r):.2f} over {len(r)} peaks")
    for half in ("lower", "upper"):
        if taylor[half] and rowe[half]:
            (tm, th), (rm, rh) = mean_interval(taylor[half]), mean_interval(rowe[half])
            print(f"stress-dilatancy, {half} stresses: Taylor {tm:.1f} +- {th:.1f} deg over {len(taylor[half])} shear"
                  f" tests, Rowe {rm:.1f} +- {rh:.1f} deg over {len(rowe[half])} compressions")
    every_t, every_r = taylor["lower"] + taylor["upper"], rowe["lower"] + rowe["upper"]
    if every_t and every_r:
        (tm, th), (rm, rh) = mean_interval(every_t), mean_interval(every_r)
        print(f"stress-dilatancy, all: Taylor {tm:.1f} +- {th:.1f} deg over {len(every_t)}, Rowe {rm:.1f} +- {rh:.1f}"
              f" deg over {len(every_r)}")


if __name__ == "__main__":
    main(sys.argv[1:])
