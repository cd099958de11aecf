#!/usr/bin/python3
"""Draws a cochlea exported by `cisim geometry ... -o cochlea.obj` as a PNG: a shaded 3D view, the
view down the modiolar axis and the view from the side, wall in grey, basilar membrane in red.

Usage: /usr/bin/python3 studies/plots/plot_cochlea.py cochlea.obj -o results/cochlea.png
Needs Debian's python3-matplotlib and python3-numpy (run it with /usr/bin/python3).
"""
import argparse
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # noqa: E402


def read_obj(path):
    """Returns {object name: (vertices (n, 3), triangles (m, 3))}; indices are global in OBJ."""
    vertices, groups, name = [], {}, "mesh"
    with open(path) as f:
        for line in f:
            parts = line.split()
            if not parts:
                continue
            if parts[0] == "v":
                vertices.append([float(x) for x in parts[1:4]])
            elif parts[0] in ("o", "g") and len(parts) > 1:
                name = parts[1]
            elif parts[0] == "f":
                idx = [int(p.split("/")[0]) - 1 for p in parts[1:]]
                for k in range(1, len(idx) - 1):  # fan, in case of polygons
                    groups.setdefault(name, []).append([idx[0], idx[k], idx[k + 1]])
    v = np.asarray(vertices)
    return {n: (v, np.asarray(t)) for n, t in groups.items()}


def shaded(v, t, rgb, light):
    """Face colours: the base colour lit by |n . light| (two-sided: the mesh is open)."""
    n = np.cross(v[t[:, 1]] - v[t[:, 0]], v[t[:, 2]] - v[t[:, 0]])
    n /= np.linalg.norm(n, axis=1, keepdims=True) + 1e-300
    k = 0.35 + 0.65 * np.abs(n @ light)
    return np.clip(np.outer(k, rgb), 0, 1)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("mesh", help="OBJ file written by `cisim geometry`")
    ap.add_argument("-o", "--output", default="cochlea.png", help="PNG file to write")
    ap.add_argument("--title", default="cisim built-in cochlea (scala tympani and basilar membrane)")
    args = ap.parse_args()
    try:
        groups = read_obj(args.mesh)
    except OSError as e:
        sys.exit(f"{args.mesh}: {e.strerror}")
    if not groups:
        sys.exit(f"{args.mesh}: no triangles")
    colours = {"wall": (0.80, 0.80, 0.78), "membrane": (0.85, 0.15, 0.12)}
    light = np.array([0.3, -0.5, 0.8])
    light /= np.linalg.norm(light)

    fig = plt.figure(figsize=(16, 5.4), dpi=130)
    grid = fig.add_gridspec(1, 3, width_ratios=[1.15, 1, 1], wspace=0.35)
    ax3 = fig.add_subplot(grid[0], projection="3d")
    ax_top = fig.add_subplot(grid[1])
    ax_side = fig.add_subplot(grid[2])
    lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
    for name, (v, t) in groups.items():
        rgb = np.array(colours.get(name, (0.3, 0.5, 0.8)))
        alpha = 0.35 if name == "wall" else 1.0
        used = v[np.unique(t)]
        lo, hi = np.minimum(lo, used.min(0)), np.maximum(hi, used.max(0))
        poly = Poly3DCollection(v[t], facecolors=shaded(v, t, rgb, light), edgecolors="none", alpha=alpha)
        ax3.add_collection3d(poly)
        for ax, (i, j) in ((ax_top, (0, 1)), (ax_side, (0, 2))):
            ax.tripcolor(v[:, i], v[:, j], t, facecolors=np.full(len(t), 1.0 if name == "wall" else 0.0),
                         cmap="Greys" if name == "wall" else "Reds_r", alpha=0.25 if name == "wall" else 0.9,
                         edgecolors="face", linewidth=0.0, vmin=0, vmax=1.5 if name == "wall" else 1)
    span = (hi - lo).max() / 2
    mid = (hi + lo) / 2
    ax3.set_xlim(mid[0] - span, mid[0] + span)
    ax3.set_ylim(mid[1] - span, mid[1] + span)
    ax3.set_zlim(mid[2] - span, mid[2] + span)
    ax3.view_init(elev=35, azim=-60)
    ax3.set_xlabel("x (mm)")
    ax3.set_ylabel("y (mm)")
    ax3.set_zlabel("z (mm)")
    ax3.set_title("3D view")
    ax_top.set_title("down the modiolar axis (x-y)")
    ax_top.set_xlabel("x (mm)")
    ax_top.set_ylabel("y (mm)")
    ax_top.plot([0], [0], "k+", ms=10)
    ax_top.annotate("modiolus", (0, 0), textcoords="offset points", xytext=(6, -12), fontsize=8)
    ax_side.set_title("from the side (x-z)")
    ax_side.set_xlabel("x (mm)")
    ax_side.set_ylabel("z (mm)")
    for ax in (ax_top, ax_side):
        ax.set_aspect("equal")
        ax.grid(alpha=0.3)
    fig.suptitle(args.title + "; z is the modiolar axis")
    fig.savefig(args.output, bbox_inches="tight")
    print(f"wrote {args.output}")


if __name__ == "__main__":
    main()
