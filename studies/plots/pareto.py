#!/usr/bin/python3
"""Run time against error, from a resolution study written by cisim (schema "cisim-study/1").

Every run of the study is one insertion at one resolution (elements, push increment, tolerances).
The reference is the finest run that did not fail, knob by knob: the most elements, then the
smallest increment, then the tightest tolerance that such a run met. Each run's errors are measured against it:

  peak_insertion   |P - P_ref| / P_ref, the peak insertion force
  peak_wall        the same for the peak wall force (the sum of the wall's normal forces)
  curve            RMS over depth of F(d) - F_ref(d), divided by the RMS of F_ref: the insertion
                   force against tool depth, linearly interpolated on the reference's depths
  peak_membrane    the same for the peak membrane force (the sum of its normal forces), where the
                   reference's is above 0: reported, not in the worst (the built-in insertion
                   touches the membrane in a few increments, with hundredths of a mN; SOFA's
                   scene has none)
  angular_deg      |theta - theta_ref|, the final angular depth (deg)
  worst            the largest of the three relative errors: the one the front is drawn for

A run that ends otherwise than the reference (another outcome) has no errors; it is marked.
The reference's own error is estimated by the runs one refinement step coarser in one knob only.

Writes <out>/pareto.csv (every run), <out>/pareto.png (time against worst error, the Pareto front
marked) and prints a Markdown table of the front and of the reference's neighbours.

Usage: /usr/bin/python3 studies/plots/pareto.py pareto.h5 -o results/pareto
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

SCHEMA = "cisim-study/1"
KNOBS = ("implant.elements", "cochlea.segments_around", "cochlea.segments_per_turn",
         "cochlea.membrane_segments_across", "insertion.step_mm",
         "solver.residual_tolerance", "contact.tolerance", "contact.margin_mm", "solver.time_step_s")
# The finest value of each knob: the most elements and wall segments, the widest search margin, the
# smallest everything else.
FINEST = {"implant.elements": max, "cochlea.segments_around": max, "cochlea.segments_per_turn": max,
          "cochlea.membrane_segments_across": max, "contact.margin_mm": max}  # a wider search misses no contact a step closes


def read_runs(path):
    """The study's runs: parameters, outcome, summary scalars and force-depth traces."""
    with h5py.File(path, "r") as f:
        schema = f.attrs.get("schema", "")
        schema = schema.decode() if isinstance(schema, bytes) else schema
        if schema != SCHEMA:
            sys.exit(f"{path}: not a cisim study file (schema {SCHEMA})")
        names = f["/runs/summary/status"].attrs["names"]
        names = (names.decode() if isinstance(names, bytes) else names).split(",")
        params = {k: f[f"/runs/params/{k}"][()] for k in f["/runs/params"].keys()}
        s = f["/runs/summary"]
        offsets = f["/runs/traces/offsets"][()]
        depth = f["/runs/traces/depth_mm"][()]
        force = f["/runs/traces/insertion_force_mN"][()]
        runs = []
        for i in range(len(s["run_id"])):
            a, b = offsets[i], offsets[i + 1]
            runs.append({
                "run_id": int(s["run_id"][i]),
                "params": {k: float(v[i]) for k, v in params.items()},
                "status": names[int(s["status"][i])],
                "reason": s["reason"][i].decode() if isinstance(s["reason"][i], bytes) else s["reason"][i],
                "time_s": float(s["wall_time_s"][i]),
                "peak_insertion_mN": float(s["peak_insertion_force_mN"][i]),
                "peak_wall_mN": float(s["peak_wall_force_mN"][i]),
                "peak_membrane_mN": float(s["peak_membrane_force_mN"][i]),
                "angular_deg": float(s["angular_depth_deg"][i]),
                "depth_mm": float(s["depth_mm"][i]),
                "increments": int(s["increments"][i]),
                "trace_depth": depth[a:b],
                "trace_force": force[a:b],
            })
        return runs, sorted(params.keys())


def reference_of(runs, varied):
    """The finest run that did not fail, knob by knob in KNOBS' order: the most elements among such
    runs, then among those the smallest increment, then the tightest tolerance (a tolerance below
    the model's rounding floor fails its runs, and is no reference; at 200 elements 1e-8 does)."""
    ran = [r for r in runs if r["status"] != "failed"]
    if not ran:
        sys.exit("the study has no run that did not fail")
    order = [k for k in KNOBS if k in varied] + [k for k in varied if k not in KNOBS]
    for k in order:
        best = FINEST.get(k, min)(r["params"][k] for r in ran)
        ran = [r for r in ran if r["params"][k] == best]
    return ran[0]


def errors(run, ref):
    """The run's errors against the reference, or None where its outcome differs."""
    if run["status"] != ref["status"]:
        return None
    e = {
        "peak_insertion": abs(run["peak_insertion_mN"] - ref["peak_insertion_mN"]) / ref["peak_insertion_mN"],
        "peak_wall": abs(run["peak_wall_mN"] - ref["peak_wall_mN"]) / ref["peak_wall_mN"],
        "angular_deg": abs(run["angular_deg"] - ref["angular_deg"]),
        "peak_membrane": (abs(run["peak_membrane_mN"] - ref["peak_membrane_mN"]) / ref["peak_membrane_mN"]
                          if np.isfinite(ref["peak_membrane_mN"]) and ref["peak_membrane_mN"] > 0 else float("nan")),
    }
    d_ref, f_ref = ref["trace_depth"], ref["trace_force"]
    upto = min(run["depth_mm"], ref["depth_mm"])
    mask = d_ref <= upto + 1e-12
    f_run = np.interp(d_ref[mask], np.concatenate(([0.0], run["trace_depth"])),
                      np.concatenate(([0.0], run["trace_force"])))
    rms_ref = float(np.sqrt(np.mean(f_ref[mask] ** 2)))
    e["curve"] = float(np.sqrt(np.mean((f_run - f_ref[mask]) ** 2))) / rms_ref
    e["worst"] = max(e["peak_insertion"], e["peak_wall"], e["curve"])
    return e


def pareto_front(points):
    """Indices of the points no other point beats in both time and error."""
    order = sorted(range(len(points)), key=lambda i: (points[i][0], points[i][1]))
    front, best = [], float("inf")
    for i in order:
        if points[i][1] < best:
            front.append(i)
            best = points[i][1]
    return front


def label(run, varied):
    short = {"implant.elements": "el", "cochlea.segments_around": "around", "cochlea.segments_per_turn": "rings",
             "cochlea.membrane_segments_across": "across", "insertion.step_mm": "step_mm", "solver.residual_tolerance": "tol",
             "contact.tolerance": "ctol", "contact.margin_mm": "margin_mm", "solver.time_step_s": "dt_s",
             "contact.friction": "mu"}
    return ", ".join(f"{short.get(k, k)} {run['params'][k]:g}" for k in varied)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("study")
    ap.add_argument("-o", "--out", required=True, help="output folder (pareto.csv, pareto.png)")
    args = ap.parse_args()
    runs, varied = read_runs(args.study)
    varied = [k for k in varied if len({r["params"][k] for r in runs}) > 1]
    ref = reference_of(runs, varied)
    os.makedirs(args.out, exist_ok=True)
    rows = []
    for r in runs:
        e = errors(r, ref) if r is not ref else {"peak_insertion": 0.0, "peak_wall": 0.0, "curve": 0.0,
                                                  "angular_deg": 0.0, "peak_membrane": 0.0, "worst": 0.0}
        rows.append((r, e))
    with open(os.path.join(args.out, "pareto.csv"), "w", newline="") as out:
        w = csv.writer(out)
        w.writerow(["run_id"] + varied + ["status", "time_s", "increments", "peak_insertion_mN", "peak_wall_mN",
                                          "peak_membrane_mN", "angular_deg", "err_peak_insertion", "err_peak_wall",
                                          "err_curve", "err_angular_deg", "err_peak_membrane", "err_worst"])
        for r, e in rows:
            errs = ([e[k] for k in ("peak_insertion", "peak_wall", "curve", "angular_deg", "peak_membrane", "worst")]
                    if e else [""] * 6)
            w.writerow([r["run_id"]] + [r["params"][k] for k in varied] +
                       [r["status"], f"{r['time_s']:.4f}", r["increments"], f"{r['peak_insertion_mN']:.6g}",
                        f"{r['peak_wall_mN']:.6g}", f"{r['peak_membrane_mN']:.6g}", f"{r['angular_deg']:.6g}"] +
                       [f"{x:.4g}" if x != "" else "" for x in errs])

    agree = [(r, e) for r, e in rows if e is not None and r is not ref]
    points = [(r["time_s"], max(e["worst"], 1e-12)) for r, e in agree]
    front = pareto_front(points)
    fig, ax = plt.subplots(figsize=(7.5, 5))
    ax.scatter([p[0] for p in points], [p[1] for p in points], s=18, color="tab:blue", label="a run (same outcome)")
    fx = [points[i][0] for i in front]
    fy = [points[i][1] for i in front]
    ax.plot(fx, fy, "-o", color="tab:red", ms=5, label="Pareto front")
    for n, i in enumerate(front):  # labels alternate above and below the front, so that neighbours stay legible
        ax.annotate(label(agree[i][0], varied), points[i], fontsize=6, xytext=(5, 6 if n % 2 == 0 else -10),
                    textcoords="offset points")
    other = [r for r, e in rows if e is None]
    if other:
        ax.scatter([r["time_s"] for r in other], [1.0] * len(other), marker="x", color="k",
                   label=f"another outcome than the reference ({len(other)}), drawn at 1")
    ax.axhline(0.01, color="0.6", lw=0.8, ls="--")
    ax.text(min(p[0] for p in points), 0.0105, "1 %", fontsize=7, color="0.4")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("run time (s, one thread)")
    ax.set_ylabel("worst relative error: peak insertion, peak wall, force-depth RMS")
    ax.set_title(f"Run time against error, {len(runs)} runs; reference: {label(ref, varied)} "
                 f"({ref['time_s']:.1f} s)", fontsize=8)
    ax.legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    fig.savefig(os.path.join(args.out, "pareto.png"), dpi=130)

    print(f"reference: {label(ref, varied)}: {ref['status']}, {ref['time_s']:.2f} s, peak insertion "
          f"{ref['peak_insertion_mN']:.3f} mN, peak wall {ref['peak_wall_mN']:.3f} mN, "
          f"peak membrane {ref['peak_membrane_mN']:.4g} mN, "
          f"{ref['angular_deg']:.2f} deg, {ref['increments']} increments\n")
    head = ("| " + " | ".join(varied) +
            " | time (s) | peak insertion | peak wall | curve RMS | angular depth (deg) | peak membrane |")
    sep = "|" + "---|" * (len(varied) + 6)

    def table(items):
        print(head)
        print(sep)
        for r, e in items:
            cells = [f"{r['params'][k]:g}" for k in varied]
            if e is None:
                print("| " + " | ".join(cells) + f" | {r['time_s']:.3f} | {r['status']}: other outcome | | | | |")
            else:
                print("| " + " | ".join(cells) + f" | {r['time_s']:.3f} | {100 * e['peak_insertion']:.3f} % | "
                      f"{100 * e['peak_wall']:.3f} % | {100 * e['curve']:.3f} % | {e['angular_deg']:.3f} | "
                      + (f"{100 * e['peak_membrane']:.2f} % |" if np.isfinite(e["peak_membrane"]) else "none |"))
        print()

    print("The Pareto front (time against the worst relative error):\n")
    table([agree[i] for i in front])
    # The reference's neighbours: one knob one step coarser. Their errors bound the reference's own.
    print("The reference's own error, estimated by its neighbours one step coarser in one knob:\n")
    neighbours = []
    for k in varied:
        # Finest first; the neighbour is the value one step coarser than the reference's.
        values = sorted({r["params"][k] for r in runs}, reverse=(FINEST.get(k, min) is max))
        at = values.index(ref["params"][k])
        if at + 1 >= len(values):
            continue
        for r, e in rows:
            if r["params"][k] == values[at + 1] and all(r["params"][j] == ref["params"][j] for j in varied if j != k):
                neighbours.append((r, e))
    table(neighbours)
    # Issue 17's rule for the defaults: the cheapest run within 1 % on the peaks and 2 % on the curve.
    ok = [(r, e) for r, e in agree if e["peak_insertion"] <= 0.01 and e["peak_wall"] <= 0.01 and e["curve"] <= 0.02]
    if ok:
        r, e = min(ok, key=lambda x: x[0]["time_s"])
        print(f"cheapest within 1 % on the peaks and 2 % on the curve: {label(r, varied)}, {r['time_s']:.3f} s "
              f"(peak insertion {100 * e['peak_insertion']:.3f} %, peak wall {100 * e['peak_wall']:.3f} %, "
              f"curve {100 * e['curve']:.3f} %)")
    else:
        print("no run is within 1 % on the peaks and 2 % on the curve")
    if other:
        print(f"\n{len(other)} runs end otherwise than the reference ({ref['status']}):")
        for r in other:
            print(f"  {label(r, varied)}: {r['status']} ({r['reason']})")


if __name__ == "__main__":
    main()
