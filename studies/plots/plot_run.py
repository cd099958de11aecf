#!/usr/bin/python3
"""Draws the final configuration of one insertion (`cisim run scene.toml -o run.h5 --frames`, or
`cisim run ... --png run.png`, which does both) as a PNG. It shows three views: in 3D, down the
modiolar axis, and from the side. The walls are translucent grey, the basilar membrane is red, the
array's centreline is blue, and the contacts of the last increment are dots coloured by their
normal force (mN), with the tool's axis dashed. The title gives the outcome, the depth and the
forces.

Usage: /usr/bin/python3 studies/plots/plot_run.py run.h5 -o run.png
Needs Debian's python3-matplotlib, python3-h5py and python3-numpy (run it with /usr/bin/python3).
"""
import argparse
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # noqa: E402


def attr(f, name, default=""):
    v = f.attrs.get(name, default)
    return v.decode() if isinstance(v, bytes) else str(v)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("run", help="the run's HDF5 file, written with --frames")
    ap.add_argument("-o", "--output", required=True, help="the PNG to write")
    args = ap.parse_args()
    with h5py.File(args.run, "r") as f:
        if "/frames/wall/vertices_mm" not in f:
            sys.exit(f"{args.run}: no /frames (run cisim run with --frames, or --png)")
        wall_v = f["/frames/wall/vertices_mm"][()]
        wall_t = f["/frames/wall/triangles"][()]
        has_membrane = "/frames/membrane/positions_mm" in f
        if has_membrane:
            mem_t = f["/frames/membrane/triangles"][()]
            vertices = int(f["/frames/membrane/positions_mm"].shape[0] // max(1, f["/frames/time_s"].shape[0]))
            mem_v = f["/frames/membrane/positions_mm"][-vertices:]
        centre = f["/centreline/position"][()]
        points = f["/contact/final_position"][()] if "/contact/final_position" in f else np.zeros((0, 3))
        normal = f["/contact/final_normal_force"][()] if "/contact/final_normal_force" in f else np.zeros(0)
        status = attr(f, "status")
        depth = f["/insertion/depth"][-1] if "/insertion/depth" in f else float("nan")
        angular = f["/insertion/angular_depth"][-1] if "/insertion/angular_depth" in f else float("nan")
        push = f["/insertion/insertion_force"][()] if "/insertion/insertion_force" in f else np.zeros(1)
        wall_n = f["/insertion/wall_normal_force"][()] if "/insertion/wall_normal_force" in f else np.zeros(1)
        axis = f["/insertion/axis"][()] if "/insertion/axis" in f else None
    force_mN = normal  # mN, as every force the files hold
    fig = plt.figure(figsize=(15, 5.2))
    views = [fig.add_subplot(1, 3, 1, projection="3d"), fig.add_subplot(1, 3, 2), fig.add_subplot(1, 3, 3)]
    ax3 = views[0]
    ax3.add_collection3d(Poly3DCollection(wall_v[wall_t], facecolor=(0.6, 0.6, 0.6, 0.08), edgecolor="none"))
    if has_membrane:
        ax3.add_collection3d(Poly3DCollection(mem_v[mem_t], facecolor=(0.85, 0.2, 0.2, 0.35), edgecolor="none"))
    ax3.plot(centre[:, 0], centre[:, 1], centre[:, 2], color="tab:blue", lw=2.5)
    lo, hi = wall_v.min(axis=0), wall_v.max(axis=0)
    mid, half = (lo + hi) / 2, (hi - lo).max() / 2
    for set_lim, m in zip((ax3.set_xlim, ax3.set_ylim, ax3.set_zlim), mid):
        set_lim(m - half, m + half)
    ax3.set_xlabel("x (mm)")
    ax3.set_ylabel("y (mm)")
    ax3.set_zlabel("z (mm)")
    scatter = None
    vmax = max(1e-6, float(force_mN.max())) if force_mN.size else 1.0
    for ax, (i, j), name in zip(views[1:], ((0, 1), (0, 2)), ("down the modiolar axis (x-y)", "from the side (x-z)")):
        ax.scatter(wall_v[:, i], wall_v[:, j], s=0.3, color=(0.6, 0.6, 0.6), alpha=0.25, rasterized=True)
        if has_membrane:
            ax.scatter(mem_v[:, i], mem_v[:, j], s=0.5, color=(0.85, 0.2, 0.2), alpha=0.4, rasterized=True)
        ax.plot(centre[:, i], centre[:, j], color="tab:blue", lw=2.5, label="array")
        if axis is not None:
            tip = centre[-1] if np.isnan(depth) else centre[0]
            line = np.array([tip - 6 * axis, tip + 2 * axis])
            ax.plot(line[:, i], line[:, j], "k--", lw=0.8, label="tool axis")
        if points.size:
            scatter = ax.scatter(points[:, i], points[:, j], c=force_mN, cmap="plasma", vmin=0, vmax=vmax, s=22,
                                 edgecolor="k", linewidth=0.3, zorder=5, label="contacts")
        ax.set_aspect("equal")
        ax.set_title(name, fontsize=9)
        ax.set_xlabel("xyz"[i] + " (mm)")
        ax.set_ylabel("xyz"[j] + " (mm)")
    views[1].legend(fontsize=7, loc="lower left")
    if scatter is not None:
        fig.colorbar(scatter, ax=views[1:], shrink=0.8, label="contact normal force (mN)")
    fig.suptitle(f"{status[:110]}\n"
                 f"depth {depth:.2f} mm, {angular:.0f} deg; peak push {push.max():.1f} mN, peak wall "
                 f"{wall_n.max():.1f} mN; {len(force_mN)} contacts at the end", fontsize=9)
    fig.savefig(args.output, dpi=110)
    print(f"wrote {args.output}")


if __name__ == "__main__":
    main()
