#!/usr/bin/env python3
"""PNG plots of a silo_discrete run: python3 plot_silo.py DIR (Debian's matplotlib, numpy).

Writes into DIR: discharge.png (V/V0 and the outflow rate against t), free_surfaces.png,
grains_*.png (the grains coloured by their initial height band, one per snapshot),
fields_tT.png (velocity arrows over the solid fraction, pressure of the 7 d squares),
fields_tT_tree.png (the speed and the pressure on the leaves of the field tree,
fields_tT.h5, with the leaves' edges; Debian's h5py) and profiles_tT.png (S1, S2, H1).
"""
import csv
import glob
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import PatchCollection, PolyCollection  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402


def table(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    out = {}
    for key in rows[0].keys():
        try:
            out[key] = np.array([float(r[key]) for r in rows])
        except ValueError:
            out[key] = np.array([r[key] for r in rows])
    return out


def silo_frame(a, W, H):
    """The silo's box, to scale."""
    a.set_xlim(0, W)
    a.set_ylim(0, H + 2)
    a.set_aspect("equal")


def plot_tree(path, tag, W, H, phi_bulk):
    """The speed and p / (phi rho g H) on the field tree's leaf cells, edges drawn."""
    import h5py

    with h5py.File(path, "r") as f:
        cells = f["xdmf/points"][:][f["xdmf/quads"][:]]
        speed = np.hypot(f["xdmf/u"][:], f["xdmf/v"][:])
        p = f["xdmf/p"][:] / (phi_bulk * H)
    fig, ax = plt.subplots(1, 2, figsize=(11, 5))
    for a, value, title, label in (
        (ax[0], speed, f"speed on the field tree, t = {tag}", "|u| / sqrt(g d)"),
        (ax[1], p, f"pressure on the field tree, t = {tag}", "p / (phi rho g H)"),
    ):
        pc = PolyCollection(cells, array=value, cmap="viridis", edgecolors="k", linewidths=0.1)
        a.add_collection(pc)
        fig.colorbar(pc, ax=a, label=label)
        a.set_title(title)
        silo_frame(a, W, H)
    fig.tight_layout()
    fig.savefig(path[:-3] + "_tree.png", dpi=120)
    plt.close(fig)


def main(d):
    s = json.load(open(os.path.join(d, "summary.json")))
    par = s["parameters"]
    W, H = par["W"], par["H"]
    title = f"W = {W:g} d, H = {H:g} d, L = {par['L']:g} d"

    q = table(os.path.join(d, "discharge.csv"))
    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    ax[0].plot(q["t"], q["V_over_V0"], "k-")
    if s["T0"] is not None:
        ax[0].axvline(s["T0"], color="r", ls="--", label=f"T0 = {s['T0']:.1f}")
        ax[0].legend()
    ax[0].set_xlabel("t / sqrt(d/g)")
    ax[0].set_ylabel("V / V0")
    ax[0].set_title(title)
    ax[1].plot(q["t"], q["rate"], "b-", lw=0.8, label="bulk area")
    ax[1].plot(q["t"], q["rate_grain_area"], "g-", lw=0.8, label="grain area")
    if s["qbar"] is not None:
        ax[1].axhline(s["qbar"], color="b", ls="--", label=f"Qbar = {s['qbar']:.2f}")
    ax[1].set_xlabel("t / sqrt(d/g)")
    ax[1].set_ylabel("outflow rate / (sqrt(g) d^1.5)")
    ax[1].legend()
    fig.tight_layout()
    fig.savefig(os.path.join(d, "discharge.png"), dpi=120)
    plt.close(fig)

    fs = table(os.path.join(d, "free_surfaces.csv"))
    fig, ax = plt.subplots(figsize=(6, 5))
    for t in np.unique(fs["t"]):
        m = fs["t"] == t
        lab = f"t/T0 = {fs['t_over_T0'][m][0]:.2f}" if np.isfinite(fs["t_over_T0"][m][0]) else f"t = {t:.1f}"
        ax.plot(fs["x"][m], fs["h"][m], lw=1, label=lab)
    silo_frame(ax, W, H)
    ax.set_xlabel("x / d")
    ax.set_ylabel("y / d")
    ax.legend(fontsize=7)
    ax.set_title("free surfaces, " + title)
    fig.tight_layout()
    fig.savefig(os.path.join(d, "free_surfaces.png"), dpi=120)
    plt.close(fig)

    colours = plt.get_cmap("tab10")
    for path in sorted(glob.glob(os.path.join(d, "grains_*.csv"))):
        g = table(path)
        fig, ax = plt.subplots(figsize=(6, 6 * (H + 4) / W))
        circles = [Circle((x, y), r) for x, y, r in zip(g["x"], g["y"], g["r"])]
        pc = PatchCollection(circles, facecolor=[colours(int(k) % 2 * 3) for k in g["stripe"]], edgecolor="none")
        ax.add_collection(pc)
        ax.plot([0, (W - par["L"]) / 2], [0, 0], "k-", [(W + par["L"]) / 2, W], [0, 0], "k-")
        ax.plot([0, 0], [0, H + 2], "k-", [W, W], [0, H + 2], "k-")
        ax.set_xlim(-1, W + 1)
        ax.set_ylim(-3, H + 2)
        ax.set_aspect("equal")
        ax.axis("off")
        snap = [x for x in s["snapshots"] if x["file"] == os.path.basename(path)]
        if snap:
            ax.set_title(f"t = {snap[0]['t']:.1f} sqrt(d/g)")
        fig.tight_layout()
        fig.savefig(path[:-4] + ".png", dpi=120)
        plt.close(fig)

    for path in sorted(glob.glob(os.path.join(d, "fields_t*.csv"))):
        tag = os.path.basename(path)[len("fields_t") : -4]
        f = table(path)
        p7 = table(os.path.join(d, f"pressure7_t{tag}.csv"))
        fig, ax = plt.subplots(1, 2, figsize=(11, 5))
        xs, ys = np.unique(f["x"]), np.unique(f["y"])
        phi = f["phi"].reshape(len(ys), len(xs))
        ax[0].pcolormesh(xs, ys, phi, cmap="Greys", vmin=0, vmax=1, shading="nearest")
        ax[0].quiver(f["x"], f["y"], f["u"], f["v"], color="r", scale=None)
        ax[0].set_title(f"solid fraction and velocity, t = {tag}")
        x7, y7 = np.unique(p7["x"]), np.unique(p7["y"])
        im = ax[1].pcolormesh(x7, y7, p7["p_over_rho_g_H"].reshape(len(y7), len(x7)), cmap="viridis", shading="nearest")
        fig.colorbar(im, ax=ax[1], label="p / (phi rho g H)")
        ax[1].set_title(f"pressure, squares of 7 d, t = {tag}")
        for a in ax:
            silo_frame(a, W, H)
        fig.tight_layout()
        fig.savefig(path[:-4] + ".png", dpi=120)
        plt.close(fig)

        tree_path = os.path.join(d, f"fields_t{tag}.h5")
        if os.path.exists(tree_path):
            plot_tree(tree_path, tag, W, H, s["packing_fraction"])

        prof_path = os.path.join(d, f"profiles_t{tag}.csv")
        if os.path.exists(prof_path):
            pr = table(prof_path)
            fig, ax = plt.subplots(1, 3, figsize=(13, 4))
            for k, line in enumerate(["S1", "S2", "H1"]):
                m = pr["line"] == line
                if not m.any():
                    continue
                ax[k].plot(pr["s"][m], pr["u_norm"][m], label="U / max|U|")
                ax[k].plot(pr["s"][m], pr["v_norm"][m], label="V / max|V|")
                ax[k].plot(pr["s"][m], pr["p_over_rho_g_H"][m], label="p / (phi rho g H)")
                ax[k].set_title(f"{line}, t = {tag}")
                ax[k].set_xlabel("y / d" if line == "H1" else "x / d")
                ax[k].legend(fontsize=7)
            fig.tight_layout()
            fig.savefig(prof_path[:-4] + ".png", dpi=120)
            plt.close(fig)


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: plot_silo.py DIR")
    main(sys.argv[1])
