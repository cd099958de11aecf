#!/usr/bin/python3
"""Run time against error for a whole study: the same study at several resolutions, each file
against a reference file (schema "cisim-study/1"; the same design, seed and runs, only the
resolution differs, so that run i of every file is the same insertion).

For each file:
  time_s            the sum of its runs' own wall times (one thread each), and runs per second
                    of one thread (runs / time_s)
  outcome_runs      the fraction of runs whose outcome differs from the reference's run
  outcome_cells     the largest difference, over cells and outcomes, of the outcome rates
                    (/aggregate/outcome_rate/<status>): how far a cell's fractions are off
  cell_<scalar>     the cell statistics' error: over the cells, the largest and the median of
                    |mean - mean_ref| / mean_ref for the peak insertion and the peak wall force
                    (/aggregate/<scalar>/mean), and |mean - mean_ref| for the depth (mm) and the
                    angular depth (deg). A cell is compared where both files have a finished run
                    (and, for the forces, where the reference's mean is above 0: an unplaceable
                    tool carries none).
  cells_agreeing    the fraction of cells whose outcome rates are all the reference's, and
  cell_<force>_agreeing_max  the largest force error over those cells alone
  worst             the largest of outcome_runs, the two force cells' largest errors: the one the
                    front is drawn for

Writes <out>/slice.csv (a row a file), <out>/slice_runs.csv (every run of every file beside the
reference's), <out>/slice.png (time against worst, the front marked) and prints a Markdown table.

Usage: /usr/bin/python3 studies/plots/slice_error.py ref.h5 a.h5 b.h5 ... -o results/pareto_slice
        [--label ref=accurate --label a.h5=fast ...]
Needs Debian's python3-matplotlib, python3-h5py and python3-numpy.
"""
import argparse
import csv
import os
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from pareto import pareto_front  # noqa: E402  (this folder's pareto.py: the points no other beats)

SCHEMA = "cisim-study/1"
FORCES = ("peak_insertion_force_mN", "peak_wall_force_mN")
LENGTHS = ("depth_mm", "angular_depth_deg")


def text(v):
    return v.decode() if isinstance(v, bytes) else str(v)


def read_study(path):
    """The file's runs (status, wall time, the summary scalars) and its cells' statistics."""
    with h5py.File(path, "r") as f:
        if text(f.attrs.get("schema", "")) != SCHEMA:
            sys.exit(f"{path}: not a cisim study file (schema {SCHEMA})")
        s = f["/runs/summary"]
        names = text(s["status"].attrs["names"]).split(",")
        runs = {
            "run_id": s["run_id"][()],
            "cell": s["cell"][()],
            "status": np.array([names[int(x)] for x in s["status"][()]]),
            "time_s": s["wall_time_s"][()],
        }
        for k in FORCES + LENGTHS:
            runs[k] = s[k][()]
        a = f["/aggregate"]
        cells = {"runs": a["runs"][()]}
        for k in FORCES + LENGTHS:
            cells[k] = a[k]["mean"][()]
        cells["rates"] = {n: a["outcome_rate"][n][()] for n in a["outcome_rate"].keys()}
        params = {k: f[f"/aggregate/cell/{k}"][()] for k in f["/aggregate/cell"].keys()}
    order = np.argsort(runs["run_id"])
    runs = {k: v[order] for k, v in runs.items()}
    return runs, cells, params


def compare(ref, other, path):
    """The errors of one file against the reference."""
    (rr, rc, rp), (orr, oc, op) = ref, other
    # The design's own parameters must be the same; a single-valued one (a resolution set for the
    # whole study, implant.elements = [100]) may differ: that is what is compared.
    design = [k for k in rp if len(np.unique(rp[k])) > 1]
    if not np.array_equal(rr["run_id"], orr["run_id"]) or any(
            k not in op or not np.array_equal(rp[k], op[k]) for k in design):
        sys.exit(f"{path}: not the reference's runs and cells (another design, or a partial study)")
    e = {"time_s": float(orr["time_s"].sum()), "runs": len(orr["run_id"])}
    e["runs_per_s"] = e["runs"] / e["time_s"]
    e["outcome_runs"] = float(np.mean(orr["status"] != rr["status"]))
    e["outcome_cells"] = max(float(np.max(np.abs(oc["rates"][n] - rc["rates"][n]))) for n in rc["rates"])
    both = (rc["runs"] > 0) & (oc["runs"] > 0)
    agree = both & np.all([oc["rates"][n] == rc["rates"][n] for n in rc["rates"]], axis=0)
    e["cells_agreeing"] = float(np.mean(agree))
    for k in FORCES:  # cells that carried a force (an unplaceable tool's peak is 0)
        m = both & np.isfinite(rc[k]) & np.isfinite(oc[k]) & (rc[k] > 0)
        rel = np.abs(oc[k][m] - rc[k][m]) / rc[k][m]
        e[f"{k}_max"], e[f"{k}_median"] = float(np.max(rel)), float(np.median(rel))
        ma = m & agree  # the cells whose outcome rates are the reference's: the forces' own error
        e[f"{k}_agreeing_max"] = float(np.max(np.abs(oc[k][ma] - rc[k][ma]) / rc[k][ma])) if ma.any() else float("nan")
    for k in LENGTHS:
        d = np.abs(oc[k][both] - rc[k][both])
        e[f"{k}_max"], e[f"{k}_median"] = float(np.max(d)), float(np.median(d))
    e["worst"] = max(e["outcome_runs"], *(e[f"{k}_max"] for k in FORCES))
    return e


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("reference")
    ap.add_argument("others", nargs="+")
    ap.add_argument("-o", "--out", required=True, help="output folder (slice.csv, slice_runs.csv, slice.png)")
    ap.add_argument("--label", action="append", default=[], help="FILE=NAME: the name a file is shown by")
    args = ap.parse_args()
    labels = dict(x.split("=", 1) for x in args.label)
    name = {p: labels.get(p, labels.get(os.path.basename(p), os.path.splitext(os.path.basename(p))[0]))
            for p in [args.reference] + args.others}
    ref = read_study(args.reference)
    others = [(p, read_study(p)) for p in args.others]
    results = [(p, compare(ref, o, p)) for p, o in others]
    os.makedirs(args.out, exist_ok=True)

    cols = ["time_s", "runs_per_s", "outcome_runs", "outcome_cells", "cells_agreeing"] + [
        f"{k}_{m}" for k in FORCES + LENGTHS for m in ("max", "median")] + [
        f"{k}_agreeing_max" for k in FORCES] + ["worst"]
    with open(os.path.join(args.out, "slice.csv"), "w", newline="") as out:
        w = csv.writer(out)
        w.writerow(["file", "name"] + cols)
        ref_time = float(ref[0]["time_s"].sum())
        w.writerow([os.path.basename(args.reference), name[args.reference], f"{ref_time:.3f}",
                    f"{len(ref[0]['run_id']) / ref_time:.4g}"] + ["0"] * (len(cols) - 2))
        for p, e in results:
            w.writerow([os.path.basename(p), name[p]] + [f"{e[c]:.6g}" for c in cols])
    with open(os.path.join(args.out, "slice_runs.csv"), "w", newline="") as out:
        w = csv.writer(out)
        w.writerow(["file", "run_id", "cell", "status", "ref_status", "time_s", "ref_time_s"] +
                   [x for k in FORCES + LENGTHS for x in (k, f"ref_{k}")])
        rr = ref[0]
        for p, (orr, _, _) in others:
            for i in range(len(rr["run_id"])):
                w.writerow([name[p], int(orr["run_id"][i]), int(orr["cell"][i]), orr["status"][i], rr["status"][i],
                            f"{orr['time_s'][i]:.4f}", f"{rr['time_s'][i]:.4f}"] +
                           [f"{v:.6g}" for k in FORCES + LENGTHS for v in (orr[k][i], rr[k][i])])

    points = [(e["time_s"], max(e["worst"], 1e-6)) for _, e in results]
    front = pareto_front(points)
    fig, ax = plt.subplots(figsize=(7.0, 4.6))
    ax.scatter([p[0] for p in points], [p[1] for p in points], s=22, color="tab:blue", label="a resolution")
    ax.plot([points[i][0] for i in front], [points[i][1] for i in front], "-o", color="tab:red", ms=5,
            label="Pareto front")
    for (p, _), pt in zip(results, points):
        ax.annotate(name[p], pt, fontsize=7, xytext=(5, 4), textcoords="offset points")
    ax.axvline(ref_time, color="0.6", lw=0.8, ls="--")
    ax.text(ref_time, min(p[1] for p in points), f" reference: {name[args.reference]}", fontsize=7, color="0.4")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(f"the study's run time (s, the sum of its {len(ref[0]['run_id'])} runs, one thread each)")
    ax.set_ylabel("worst error: outcomes, cell mean peak forces")
    ax.set_title("A slice of the built-in study: run time against error", fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(args.out, "slice.png"), dpi=130)

    print(f"reference: {name[args.reference]} ({os.path.basename(args.reference)}): {len(ref[0]['run_id'])} runs, "
          f"{ref_time:.1f} s, {len(ref[0]['run_id']) / ref_time:.3f} runs/s\n")
    print("| resolution | time (s) | runs/s | runs with another outcome | largest outcome-rate difference | "
          "cells agreeing | cell mean peak push: max, median, max where agreeing | "
          "cell mean peak wall: max, median, max where agreeing | cell mean depth (mm): max | "
          "cell mean angular depth (deg): max |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for p, e in results:
        print(f"| {name[p]} | {e['time_s']:.1f} | {e['runs_per_s']:.3f} | {100 * e['outcome_runs']:.1f} % | "
              f"{e['outcome_cells']:.3f} | {100 * e['cells_agreeing']:.0f} % | "
              f"{100 * e['peak_insertion_force_mN_max']:.2f} %, {100 * e['peak_insertion_force_mN_median']:.2f} %, "
              f"{100 * e['peak_insertion_force_mN_agreeing_max']:.2f} % | "
              f"{100 * e['peak_wall_force_mN_max']:.2f} %, {100 * e['peak_wall_force_mN_median']:.2f} %, "
              f"{100 * e['peak_wall_force_mN_agreeing_max']:.2f} % | {e['depth_mm_max']:.3f} | "
              f"{e['angular_depth_deg_max']:.2f} |")


if __name__ == "__main__":
    main()
