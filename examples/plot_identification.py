"""Plots of an identified muscle force law, like the paper's figs. 3 and 4.

Usage: python examples/plot_identification.py <dir written by `cargo xtask identify`>
Reads fit_points.csv and fit_surface.csv, writes force_vs_contraction.png and force_surface.png.
"""
import json
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np


def load(path):
    return np.genfromtxt(path, delimiter=",", names=True)


def fitted_force(coefficients, dl, p_gauge):
    """The identified law F = f1(dl) p_gauge - f2(dl) from start_values.json's coefficients."""
    f1 = sum(coefficients[f"plant.muscle.a{k}"] * dl**k for k in range(4))
    f2 = sum(coefficients[f"plant.muscle.b{k}"] * dl**k for k in range(4))
    return f1 * p_gauge - f2


def force_vs_contraction(points, coefficients, out):
    """Fig. 3: force against contraction for each pressure level, measured and fitted."""
    fig, ax = plt.subplots(figsize=(8, 5.5))
    levels = np.unique(np.round(points["pressure_gauge_pa"], -2))
    dl_max = points["contraction_m"].max()
    colours = plt.cm.viridis(np.linspace(0, 0.9, len(levels)))
    many = len(points) > 500
    for level, colour in zip(levels, colours):
        sel = np.abs(points["pressure_gauge_pa"] - level) < 50
        ax.plot(1e3 * points["contraction_m"][sel], points["force_measured_n"][sel], ".", color=colour,
                ms=2 if many else 7, alpha=0.25 if many else 1.0)
        grid = np.linspace(0, dl_max, 200)
        force = fitted_force(coefficients, grid, level)
        keep = force > 0
        ax.plot(1e3 * grid[keep], force[keep], "-", color=colour, label=f"{level / 1e5:.2f} bar")
    ax.set_xlabel("contraction dl / mm")
    ax.set_ylabel("force / N")
    ax.set_title("Muscle force against contraction: measured (points) and identified (lines)")
    ax.grid(True)
    ax.legend(title="gauge pressure", fontsize=8, ncol=2)
    fig.tight_layout()
    fig.savefig(out / "force_vs_contraction.png", dpi=120)


def force_surface(surface, points, out):
    """Fig. 4: the identified force surface over contraction and pressure."""
    dl = np.unique(surface["contraction_m"])
    p = np.unique(surface["pressure_gauge_pa"])
    f = surface["force_fitted_n"].reshape(len(dl), len(p))
    fig = plt.figure(figsize=(8, 6))
    ax = fig.add_subplot(projection="3d")
    D, P = np.meshgrid(1e3 * dl, p / 1e5, indexing="ij")
    ax.plot_surface(D, P, np.where(f > 0, f, np.nan), cmap="viridis", alpha=0.8)
    if len(points) <= 500:
        ax.scatter(1e3 * points["contraction_m"], points["pressure_gauge_pa"] / 1e5, points["force_measured_n"],
                   color="k", s=8, label="measured")
        ax.legend()
    ax.set_xlabel("contraction / mm")
    ax.set_ylabel("gauge pressure / bar")
    ax.set_zlabel("force / N")
    ax.set_title("Identified force characteristic F(dl, p)")
    fig.tight_layout()
    fig.savefig(out / "force_surface.png", dpi=120)


def main():
    out = Path(sys.argv[1])
    points = load(out / "fit_points.csv")
    surface = load(out / "fit_surface.csv")
    coefficients = json.loads((out / "start_values.json").read_text())
    force_vs_contraction(points, coefficients, out)
    force_surface(surface, points, out)
    print(f"wrote {out / 'force_vs_contraction.png'} and {out / 'force_surface.png'}")


if __name__ == "__main__":
    main()
