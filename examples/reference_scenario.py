"""Main job: simulate the reference scenario with the FMUs in target/fmu and write results/.

Plant FMU: start at the equilibrium (50 N mean force), then a sequence of mass-flow pulses
into the muscles tilts the plate about both axes; results are written as CSV and a PNG plot.
"""
from pathlib import Path

import numpy as np
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from fmpy import simulate_fmu

ROOT = Path(__file__).resolve().parents[1]
FMU = ROOT / "target" / "fmu" / "PneumaticRobotPlant.fmu"
OUT = ROOT / "results"


def flow_pulses():
    """Piecewise-constant mass flows (kg/s): fill muscle 1, then 3, then vent both."""
    rows = [
        (0.0, 0.0, 0.0, 0.0),
        (0.2, 0.002, 0.0, 0.0),
        (0.4, 0.0, 0.0, 0.0),
        (0.8, 0.0, 0.0, 0.002),
        (1.0, 0.0, 0.0, 0.0),
        (1.4, -0.002, 0.0, -0.002),
        (1.6, 0.0, 0.0, 0.0),
        (2.0, 0.0, 0.0, 0.0),
    ]
    dtype = [("time", np.float64), ("mdot[1]", np.float64), ("mdot[2]", np.float64), ("mdot[3]", np.float64)]
    # fmpy interpolates inputs linearly between rows; duplicate times make steps.
    steps = []
    for k, row in enumerate(rows):
        if k > 0:
            steps.append((row[0],) + rows[k - 1][1:])
        steps.append(row)
    return np.array(steps, dtype=dtype)


def main():
    OUT.mkdir(exist_ok=True)
    outputs = ["phi[1]", "phi[2]", "p[1]", "p[2]", "p[3]", "F[1]", "F[2]", "F[3]", "mdot_eff[1]", "mdot_eff[3]"]
    result = simulate_fmu(FMU, stop_time=2.0, output_interval=1e-3, input=flow_pulses(), output=outputs,
                          start_values={"plant.noise.enabled": False})
    csv = OUT / "plant_flow_pulses.csv"
    np.savetxt(csv, np.column_stack([result[n] for n in result.dtype.names]), delimiter=",",
               header=",".join(result.dtype.names), comments="")
    t = result["time"]
    fig, axes = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    axes[0].plot(t, np.degrees(result["phi[1]"]), label="phi1")
    axes[0].plot(t, np.degrees(result["phi[2]"]), label="phi2")
    axes[0].set_ylabel("angle / deg")
    for i in (1, 2, 3):
        axes[1].plot(t, result[f"p[{i}]"] / 1e5, label=f"p{i}")
        axes[2].plot(t, result[f"F[{i}]"], label=f"F{i}")
    axes[1].set_ylabel("pressure / bar (abs)")
    axes[2].set_ylabel("muscle force / N")
    axes[2].set_xlabel("time / s")
    for ax in axes:
        ax.grid(True)
        ax.legend(loc="upper right")
    fig.suptitle("PneumaticRobotPlant: mass-flow pulses from the 50 N equilibrium")
    fig.tight_layout()
    png = OUT / "plant_flow_pulses.png"
    fig.savefig(png, dpi=120)
    print(f"wrote {csv} and {png}")


if __name__ == "__main__":
    main()
