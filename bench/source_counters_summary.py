#!/usr/bin/env python3
"""Sums an ncu source page (`ncu --import R --page source --csv --print-source cuda,sass`)
by CUDA file and line: each line's warp-stall samples (all samples) and instructions
executed, the files' shares of the samples, and the lines with the most samples.

    bench/source_counters_summary.py SOURCE_CSV [TOP]
"""
import csv
import sys


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    top = int(sys.argv[2]) if len(sys.argv) > 2 else 40
    path, header, rows, by_file = None, None, [], {}
    with open(sys.argv[1], newline="") as f:
        for r in csv.reader(f):
            if not r:
                continue
            if r[0] == "File Path":
                path = r[1]
                continue
            if r[0] == "Line No":
                header = r
                continue
            if r[0] == "Function Name" or header is None or r[0] == "":
                continue  # the SASS rows (no line number) are summed in their line's row
            d = dict(zip(header, r))
            samples = int(d.get("Warp Stall Sampling (All Samples)") or 0)
            executed = int(d.get("Instructions Executed") or 0)
            rows.append((samples, executed, path, r[0], r[1].strip()))
            by_file[path] = by_file.get(path, 0) + samples
    total = sum(by_file.values())
    if total == 0:
        sys.exit(f"{sys.argv[1]}: no warp-stall samples on any source line")
    print(f"{total} warp-stall samples")
    for p, s in sorted(by_file.items(), key=lambda kv: -kv[1]):
        print(f"{s:7d} {s / total:6.1%}  {p}")
    print(f"\nthe {top} lines with the most samples (samples, share, instructions executed, file:line, source):")
    for s, e, p, line, src in sorted(rows, key=lambda t: -t[0])[:top]:
        print(f"{s:6d} {s / total:5.1%} {e:8d}  {p.split('/')[-1]}:{line}  {src[:100]}")


if __name__ == "__main__":
    main()
