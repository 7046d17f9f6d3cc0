"""Plots of a plant calibration: the recording against the simulation at the start values and
at the calibrated values, and the residuals of the calibrated simulation.

Usage: python examples/plot_calibration.py <dir written by `cargo xtask calibrate`>
Reads traces.csv, writes traces.png (whole run), traces_zoom.png (its first second, where the
start values' simulation has not yet drifted far) and residuals.png (calibrated minus recorded).
"""
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

SIGNALS = [("dX10", 1e3, "mm"), ("dX11", 1e3, "mm"), ("p1", 1e-5, "bar"), ("p2", 1e-5, "bar"), ("p3", 1e-5, "bar")]


def traces(data, out, file_name, window=None):
    t = data["time"]
    if window is not None:
        keep = (t >= t[0] + window[0]) & (t <= t[0] + window[1])
        data, t = data[keep], t[keep]
    fig, axes = plt.subplots(len(SIGNALS), 1, figsize=(10, 11), sharex=True)
    for ax, (name, scale, unit) in zip(axes, SIGNALS):
        ax.plot(t, scale * data[f"{name}_recorded"], ".", ms=1, color="0.6", label="recorded")
        ax.plot(t, scale * data[f"{name}_start"], "-", lw=0.8, color="tab:red", label="simulated, start values")
        ax.plot(t, scale * data[f"{name}_calibrated"], "-", lw=0.8, color="tab:blue", label="simulated, calibrated")
        ax.set_ylabel(f"{name} / {unit}")
        ax.grid(True)
    axes[0].legend(fontsize=8, loc="upper right")
    axes[-1].set_xlabel("time / s")
    span = "whole run" if window is None else f"from {window[0]:g} s to {window[1]:g} s"
    fig.suptitle(f"Recording against the simulated plant ({span})")
    fig.tight_layout()
    fig.savefig(out / file_name, dpi=110)
    plt.close(fig)


def main(out: Path):
    data = np.genfromtxt(out / "traces.csv", delimiter=",", names=True)
    t = data["time"]
    traces(data, out, "traces.png")
    traces(data, out, "traces_zoom.png", window=(0.0, 1.0))

    fig, axes = plt.subplots(len(SIGNALS), 1, figsize=(10, 11), sharex=True)
    for ax, (name, scale, unit) in zip(axes, SIGNALS):
        residual = scale * (data[f"{name}_calibrated"] - data[f"{name}_recorded"])
        ax.plot(t, residual, ".", ms=1, color="tab:blue")
        ax.set_ylabel(f"{name} / {unit}")
        # Pressures that drove the plate were not simulated: no residual (NaN in traces.csv).
        title = "the input of the simulation" if np.isnan(residual).all() else f"RMS {np.sqrt(np.mean(residual ** 2)):.3g} {unit}"
        ax.set_title(title, fontsize=8, loc="right")
        ax.grid(True)
    axes[-1].set_xlabel("time / s")
    fig.suptitle("Residuals of the calibrated simulation (simulated minus recorded)")
    fig.tight_layout()
    fig.savefig(out / "residuals.png", dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    main(Path(sys.argv[1]))
