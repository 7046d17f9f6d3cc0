"""Maps of the feasible workspace, like the paper's fig. 10.

Usage: python examples/plot_workspace.py <dir written by `cargo xtask workspace`>
Reads every workspace_<F>N.csv there and writes workspace_<F>N.png beside it.
"""
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np


def plot(csv):
    data = np.genfromtxt(csv, delimiter=",", names=True, dtype=None, encoding="utf-8")
    phi1, phi2 = np.degrees(data["phi1_rad"]), np.degrees(data["phi2_rad"])
    reasons = sorted(set(data["reason"]))
    fig, ax = plt.subplots(figsize=(7, 6))
    colours = {"reachable": "tab:green"}
    palette = iter(["tab:red", "tab:orange", "tab:purple", "tab:brown", "tab:pink", "tab:gray", "tab:olive", "tab:cyan"])
    for reason in reasons:
        sel = data["reason"] == reason
        colour = colours.get(reason) or next(palette)
        ax.scatter(phi1[sel], phi2[sel], s=6, marker="s", color=colour, label=f"{reason} ({sel.sum()})")
    mean = csv.stem.split("_")[1]
    ax.set_xlabel("phi1 / deg")
    ax.set_ylabel("phi2 / deg")
    ax.set_title(f"Static workspace at a mean muscle force of {mean}")
    ax.set_aspect("equal")
    ax.legend(fontsize=8, loc="upper right")
    ax.grid(True)
    fig.tight_layout()
    png = csv.with_suffix(".png")
    fig.savefig(png, dpi=120)
    return png


def main():
    out = Path(sys.argv[1])
    written = [plot(csv) for csv in sorted(out.glob("workspace_*N.csv"))]
    print("wrote " + ", ".join(str(p) for p in written))


if __name__ == "__main__":
    main()
