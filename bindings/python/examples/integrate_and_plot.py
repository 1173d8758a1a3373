#!/usr/bin/env python3
"""Integrates a laser log with selfloc and shows the map with the trajectory (matplotlib).

    PYTHONPATH=build/python python3 bindings/python/examples/integrate_and_plot.py data/office.log out.png
"""
import sys

import matplotlib

matplotlib.use("Agg")  # no display needed; the picture goes to a file
import matplotlib.pyplot as plt
import numpy as np

import selfloc


def main():
    log = sys.argv[1] if len(sys.argv) > 1 else "data/office.log"
    png = sys.argv[2] if len(sys.argv) > 2 else "selfloc_map.png"
    out = selfloc.integrate(log)
    grid, (ox, oy), res = out["grid"], out["grid_origin"], out["grid_resolution"]
    picture = np.where(grid == 100, 0.0, np.where(grid == 0, 1.0, 0.7))
    h, w = grid.shape
    plt.figure(figsize=(8, 8 * h / max(w, 1)))
    plt.imshow(picture, cmap="gray", origin="lower", extent=(ox, ox + w * res, oy, oy + h * res))
    t = out["trajectory"]
    plt.plot(t[:, 0], t[:, 1], "-", color="tab:red", linewidth=1)
    r = out["report"]
    plt.title("%s: %d scans, %.1f scans/s%s" % (log, r["scans"], r["scans_per_s"],
              ", ATE %.3f m" % r["ate_rmse_m"] if "ate_rmse_m" in r else ""))
    plt.xlabel("x (m)")
    plt.ylabel("y (m)")
    plt.savefig(png, dpi=120, bbox_inches="tight")
    print("wrote", png)


if __name__ == "__main__":
    main()
