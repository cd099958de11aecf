#!/usr/bin/python3
"""The stability stress map of a random-design study (issue 18, results/stability.md).

Reads a study file (`cisim sweep`, e.g. studies/scenes/stress_builtin_study.toml) and writes:
  - <out>.png: one panel per varied key, the run's value of that key (x) against its insertion
    angle (y), coloured by outcome; failed runs are red crosses, runs with a non-finite output ringed;
  - <out>.md: the outcome counts and the failure rate, the NaN and inf counts of every trace column
    and summary value, the failures with their typed reasons, the worst force balance, and the
    runs' times.

Usage: /usr/bin/python3 studies/plots/stability_map.py study.h5 -o results/stability/builtin
Needs Debian's python3-h5py, python3-numpy and python3-matplotlib.
"""
import argparse
import math

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

NAMES = ["complete", "blocked", "buckled_outside", "fold_over", "membrane_rupture", "failed"]
COLOURS = ["tab:green", "tab:orange", "tab:purple", "tab:brown", "tab:blue", "red"]
# Summary values that are NaN by design where a scene has no membrane (README, "Study output").
MEMBRANE_SUMMARY = {"peak_membrane_force_mN", "peak_membrane_contact_force_mN", "max_membrane_deflection_um",
                    "max_membrane_stress_kPa", "membrane_beyond_linear_increments"}


def text(v):
    return v.decode() if isinstance(v, bytes) else v


def non_finite_by_run(values, offsets):
    """Per run: (NaN count, inf count) of a trace column (rows offsets[i]..offsets[i+1]-1)."""
    nan = np.isnan(values)
    inf = np.isinf(values)
    if values.ndim > 1:
        nan, inf = nan.any(axis=1), inf.any(axis=1)
    n = len(offsets) - 1
    return (np.array([nan[offsets[i]:offsets[i + 1]].sum() for i in range(n)]),
            np.array([inf[offsets[i]:offsets[i + 1]].sum() for i in range(n)]))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("study")
    ap.add_argument("-o", "--out", required=True, help="output path without extension (.png and .md are added)")
    args = ap.parse_args()
    f = h5py.File(args.study, "r")
    s, p, t = f["runs/summary"], f["runs/params"], f["runs/traces"]
    status = s["status"][()]
    runs = len(status)
    names = text(s["status"].attrs["names"]).split(",") if "names" in s["status"].attrs else NAMES
    if names != NAMES:
        raise SystemExit(f"{args.study}: outcome names {names}, this script knows {NAMES}")
    if runs == 0:
        raise SystemExit(f"{args.study}: no run has finished yet ({text(f.attrs['status'])})")
    reason = [text(r) for r in s["reason"][()]]
    kinds = text(s["failure_kind"].attrs["names"]).split(",")
    kind = s["failure_kind"][()]
    offsets = t["offsets"][()]
    has_membrane = "membrane.youngs_modulus_MPa" in p or np.isfinite(s["peak_membrane_force_mN"][()]).any()

    # NaN and inf in every output a run has: its summary values and its trace rows.
    bad_run = np.zeros(runs, dtype=bool)
    rows = []
    for name in sorted(s.keys()):
        d = s[name]
        if d.dtype.kind != "f" or d.shape != (runs,):
            continue
        v = d[()]
        nan, inf = np.isnan(v), np.isinf(v)
        expected_nan = name in MEMBRANE_SUMMARY and not has_membrane
        if not expected_nan:
            bad_run |= nan | inf
        rows.append((f"summary/{name}", int(nan.sum()), int(inf.sum()), "NaN by design (no membrane)" if expected_nan else ""))
    for name in sorted(t.keys()):
        if name == "offsets":
            continue
        v = t[name][()]
        if v.dtype.kind != "f":
            continue
        nan, inf = non_finite_by_run(v, offsets)
        bad_run |= (nan > 0) | (inf > 0)
        rows.append((f"traces/{name}", int(nan.sum()), int(inf.sum()), ""))

    balance = t["force_balance"][()]
    worst_balance = np.array([np.nanmax(np.abs(balance[offsets[i]:offsets[i + 1]])) if offsets[i + 1] > offsets[i]
                              else 0.0 for i in range(runs)])
    wall = s["wall_time_s"][()]
    keys = sorted(p.keys())

    # The map: each varied key against the angle, coloured by outcome.
    others = [k for k in keys if k != "insertion.angle_deg"]
    cols = 4
    nrows = max(1, math.ceil(len(others) / cols))
    fig, axes = plt.subplots(nrows, cols, figsize=(4.2 * cols, 3.6 * nrows), squeeze=False)
    angle = p["insertion.angle_deg"][()] if "insertion.angle_deg" in p else s["tool_angle_deg"][()]
    for ax, key in zip(axes.flat, others):
        x = p[key][()]
        for code, (name, colour) in enumerate(zip(NAMES, COLOURS)):
            m = status == code
            if m.any():
                ax.scatter(x[m], angle[m], s=28 if code != 5 else 60, c=colour, marker="o" if code != 5 else "x",
                           label=f"{name} ({int(m.sum())})")
        if bad_run.any():
            ax.scatter(x[bad_run], angle[bad_run], s=120, facecolors="none", edgecolors="black", label="non-finite output")
        units = text(p[key].attrs.get("units", ""))
        positive = np.all(x > 0)
        if positive and x.max() / x.min() > 30:
            ax.set_xscale("log")
        ax.set_xlabel(f"{key} ({units})" if units and units != "1" else key, fontsize=8)
        ax.set_ylabel("insertion angle (deg)", fontsize=8)
        ax.tick_params(labelsize=7)
    for ax in list(axes.flat)[len(others):]:
        ax.axis("off")
    handles, labels = axes.flat[0].get_legend_handles_labels()
    failed = int((status == 5).sum())
    fig.legend(handles, labels, loc="lower center", ncol=len(labels), fontsize=8, frameon=False)
    fig.suptitle(f"{text(f.attrs['title'])}\n{runs} runs ({text(f.attrs['status'])}): failed {failed} "
                 f"({100.0 * failed / max(runs, 1):.1f} %), runs with a NaN or inf output {int(bad_run.sum())}", fontsize=9)
    fig.tight_layout(rect=(0, 0.05, 1, 0.93))
    fig.savefig(args.out + ".png", dpi=110)

    with open(args.out + ".md", "w") as md:
        md.write(f"Study `{args.study}`: {text(f.attrs['title'])}, {text(f.attrs['status'])}, {runs} runs, "
                 f"engine `{text(f.attrs.get('git_commit', '?'))}`, build `{text(f.attrs.get('cisim_build', '?'))}`.\n\n")
        md.write("| outcome | runs | share |\n|---|---|---|\n")
        for code, name in enumerate(NAMES):
            n = int((status == code).sum())
            md.write(f"| {name} | {n} | {100.0 * n / max(runs, 1):.1f} % |\n")
        md.write(f"\nRuns with a NaN or inf in any output (summary or trace): **{int(bad_run.sum())}**.\n\n")
        md.write("| output | NaN | inf | note |\n|---|---|---|---|\n")
        for name, nan, inf, note in rows:
            md.write(f"| `{name}` | {nan} | {inf} | {note} |\n")
        md.write("\nFailure kinds of the solve (whatever the outcome; a blocked run's solve may have failed after its tip stopped):\n\n")
        md.write("| kind | runs |\n|---|---|\n")
        for code, name in enumerate(kinds):
            n = int((kind == code).sum())
            if n:
                md.write(f"| {name} | {n} |\n")
        if failed:
            md.write("\nThe failed runs:\n\n| run | " + " | ".join(keys) + " | kind | reason |\n|---|" + "---|" * (len(keys) + 2) + "\n")
            for i in np.flatnonzero(status == 5):
                vals = " | ".join(f"{p[k][i]:.4g}" for k in keys)
                md.write(f"| {int(s['run_id'][i])} | {vals} | {kinds[kind[i]]} | {reason[i]} |\n")
        i_worst = int(np.argmax(worst_balance))
        md.write(f"\nWorst force balance over every accepted increment: {worst_balance[i_worst]:.3e} "
                 f"(run {int(s['run_id'][i_worst])}; the guard fails a run beyond max(1e-3, 100 x its tolerance)).\n\n")
        md.write(f"Run times: median {np.median(wall):.1f} s, p95 {np.percentile(wall, 95):.1f} s, "
                 f"max {wall.max():.1f} s, total {wall.sum():.0f} s.\n")


if __name__ == "__main__":
    main()
