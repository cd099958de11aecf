#!/usr/bin/python3
"""The path noise of an insertion: runs repeated at one resolution, their tools tilted by a tiny
random angle (a study's [repetitions] tool_tilt_sd_deg), grouped by their parameter values.

A stick-slip push is path dependent: where the array sticks and where it slips moves with any
change of the path, and the peaks move with it. Repetitions at a tilt far below any measure's
error (0.01 deg: 4 um over 25 mm) show how far. Per group of equal parameters it prints, as a
Markdown table: the runs and their outcomes, the mean run time, and for the peak insertion force,
the peak wall force and the final angular depth the mean, the standard deviation (also relative)
and the range; and the curve's spread, the RMS over depth of each run's force-depth curve against
the group's mean curve, relative to the mean curve's RMS (the mean of the runs').

Usage: /usr/bin/python3 studies/plots/path_noise.py noise.h5 [--csv out.csv]
Needs Debian's python3-h5py and python3-numpy.
"""
import argparse
import csv
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from pareto import read_runs  # noqa: E402

MEASURES = (("peak_insertion_mN", "peak push (mN)"), ("peak_wall_mN", "peak wall (mN)"),
            ("angular_deg", "angular depth (deg)"))


def curve_spread(group):
    """Mean over the runs of RMS(F_run - F_mean) / RMS(F_mean), on the depths all runs reached."""
    upto = min(r["depth_mm"] for r in group)
    grid = np.arange(0.0, upto + 1e-9, 0.05)
    curves = [np.interp(grid, np.concatenate(([0.0], r["trace_depth"])), np.concatenate(([0.0], r["trace_force"])))
              for r in group]
    mean = np.mean(curves, axis=0)
    rms_mean = float(np.sqrt(np.mean(mean ** 2)))
    return float(np.mean([np.sqrt(np.mean((c - mean) ** 2)) for c in curves])) / rms_mean


def summarise(runs, varied):
    groups = {}
    for r in runs:
        groups.setdefault(tuple(r["params"][k] for k in varied), []).append(r)
    rows = []
    for key in sorted(groups):
        group = groups[key]
        row = {k: v for k, v in zip(varied, key)}
        row["runs"] = len(group)
        row["outcomes"] = ", ".join(f"{n} {s}" for s, n in sorted(
            {s: sum(r["status"] == s for r in group) for s in {r["status"] for r in group}}.items()))
        row["mean_time_s"] = float(np.mean([r["time_s"] for r in group]))
        for m, _ in MEASURES:
            v = np.array([r[m] for r in group])
            row[m + "_mean"] = float(v.mean())
            row[m + "_sd"] = float(v.std(ddof=1)) if len(v) > 1 else float("nan")
            row[m + "_min"], row[m + "_max"] = float(v.min()), float(v.max())
        row["curve_spread"] = curve_spread(group) if len(group) > 1 else float("nan")
        rows.append(row)
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("study")
    ap.add_argument("--csv", help="also write every group's numbers to this CSV")
    args = ap.parse_args()
    runs, varied = read_runs(args.study)
    varied = [k for k in varied if len({r["params"][k] for r in runs}) > 1]
    rows = summarise(runs, varied)
    head = varied + ["runs", "outcomes", "mean time (s)"] + [name for _, name in MEASURES] + ["curve spread"]
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for row in rows:
        cells = [f"{row[k]:g}" for k in varied] + [str(row["runs"]), row["outcomes"], f"{row['mean_time_s']:.2f}"]
        for m, _ in MEASURES:
            mean, sd = row[m + "_mean"], row[m + "_sd"]
            cells.append(f"{mean:.2f} +- {sd:.2f} ({100 * sd / abs(mean):.2f} %), {row[m + '_min']:.2f}-{row[m + '_max']:.2f}")
        cells.append(f"{100 * row['curve_spread']:.2f} %")
        print("| " + " | ".join(cells) + " |")
    if args.csv:
        with open(args.csv, "w", newline="") as out:
            w = csv.DictWriter(out, fieldnames=list(rows[0].keys()))
            w.writeheader()
            w.writerows(rows)


if __name__ == "__main__":
    main()
