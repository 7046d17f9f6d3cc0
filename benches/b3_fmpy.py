"""Benchmark B3: the closed-loop FMU (scenario S1, 10 s, ctrl.Ts = 1e-4 s) through fmpy's
simulate_fmu with a 1 ms output interval (all outputs recorded): wall time, median of 5 runs.

The share spent inside the FMU is the native time of the same calls (benchmark B1 makes
exactly fmi2DoStep + fmi2GetReal of all outputs every 1 ms) divided by this wall time; pass
B1's real-time factor as the argument to have it printed.
Run: .venv/bin/python benches/b3_fmpy.py [B1 real-time factor]   (or `cargo xtask bench`).
"""
import statistics
import sys
import time
from pathlib import Path

import fmpy
from fmpy import read_model_description, simulate_fmu

FMU = Path(__file__).resolve().parents[1] / "target" / "fmu" / "PneumaticRobot.fmu"


def main():
    unzipdir = fmpy.extract(str(FMU))
    md = read_model_description(unzipdir)
    walls = []
    for _ in range(5):
        start = time.perf_counter()
        simulate_fmu(unzipdir, model_description=md, fmi_type="CoSimulation", stop_time=10.0, output_interval=1e-3)
        walls.append(time.perf_counter() - start)
    wall = statistics.median(walls)
    line = f"| B3 closed loop S1 through fmpy simulate_fmu, 10 s, 1 ms output | wall {wall:.2f} s ({10.0 / wall:.0f}x real time)"
    if len(sys.argv) > 1:
        inside = 10.0 / float(sys.argv[1])
        line += f", {100 * inside / wall:.0f} % of it inside the FMU ({inside:.3f} s native)"
    print(line + " |")


if __name__ == "__main__":
    main()
