#!/usr/bin/env python3
"""Compares two cisim HDF5 files dataset by dataset, bit for bit (floats by their bits, so NaNs
and signed zeros count), and their attributes; wall times are left out, as they differ between
any two runs. Exits 1 when anything else differs.

    /usr/bin/python3 studies/plots/h5_compare.py before.h5 after.h5
    /usr/bin/python3 studies/plots/h5_compare.py --common-runs a.h5 b.h5   # two study files, partial or not:
        each run both hold, by run_id: its summary, its parameters and its traces
"""
import argparse
import sys

import h5py
import numpy as np

# What differs between two runs of the same study by design: the clock and the build.
VOLATILE_ROOT = {"started_utc", "finished_utc", "git_commit", "cisim_build", "cpu"}


def datasets(f):
    out = []
    f.visit(lambda n: out.append(n) if isinstance(f[n], h5py.Dataset) else None)
    return out


def same_values(x, y):
    if x.shape != y.shape or x.dtype != y.dtype:
        return False
    if x.dtype.kind == "f":
        return np.array_equal(x.view(np.uint8), y.view(np.uint8))
    return np.array_equal(x, y)


def common_runs(a, b):
    """The runs both study files hold, compared by run_id; returns the number that differ."""
    ia, ib = a["runs/summary/run_id"][:], b["runs/summary/run_id"][:]
    row_a = {int(r): i for i, r in enumerate(ia)}
    row_b = {int(r): i for i, r in enumerate(ib)}
    common = sorted(set(row_a) & set(row_b))
    oa, ob = a["runs/traces/offsets"][:], b["runs/traces/offsets"][:]
    groups = {"runs/summary": [k for k in a["runs/summary"] if "wall_time" not in k],
              "runs/params": list(a["runs/params"]) if "runs/params" in a else [],
              "runs/traces": [k for k in a["runs/traces"] if k != "offsets"]}
    data = {(g, k, f): f[f"{g}/{k}"][:] for g, ks in groups.items() for k in ks for f in (a, b)}
    differ = 0
    for r in common:
        i, j = row_a[r], row_b[r]
        for g, ks in groups.items():
            for k in ks:
                x, y = data[(g, k, a)], data[(g, k, b)]
                same = (same_values(x[oa[i]:oa[i + 1]], y[ob[j]:ob[j + 1]]) if g == "runs/traces"
                        else same_values(x[i:i + 1], y[j:j + 1]))
                if not same:
                    differ += 1
                    print(f"run {r}: {g}/{k} differs")
    print(f"{len(common)} runs in both files (of {len(ia)} and {len(ib)}); each run's summary, parameters and traces "
          f"compared bit for bit (wall times left out): {differ} differ")
    return differ


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("a")
    ap.add_argument("b")
    ap.add_argument("--common-runs", action="store_true", help="compare the runs both study files hold, by run_id")
    args = ap.parse_args()
    a, b = h5py.File(args.a, "r"), h5py.File(args.b, "r")
    if args.common_runs:
        sys.exit(1 if common_runs(a, b) else 0)
    na, nb = datasets(a), datasets(b)
    only = sorted(set(na) ^ set(nb))
    differing, attributes, compared = [], [], 0
    for n in sorted(set(na) & set(nb)):
        for k in set(a[n].attrs) | set(b[n].attrs):
            if str(a[n].attrs.get(k)) != str(b[n].attrs.get(k)):
                attributes.append(f"{n}@{k}")
        if "wall_time" in n:
            continue
        compared += 1
        if not same_values(a[n][()], b[n][()]):
            differing.append(n)
    root = sorted(k for k in set(a.attrs) | set(b.attrs)
                  if k not in VOLATILE_ROOT and str(a.attrs.get(k)) != str(b.attrs.get(k)))
    print(f"{compared} datasets compared bit for bit (wall times left out)")
    print(f"in one file only: {only or 'none'}")
    print(f"datasets that differ: {differing or 'none'}")
    print(f"dataset attributes that differ: {attributes or 'none'}")
    print(f"root attributes that differ (clock and build left out): {root or 'none'}")
    sys.exit(1 if only or differing or attributes or root else 0)


if __name__ == "__main__":
    main()
