"""Fingerprints of what the FMUs compute: every output of fixed runs, hashed.

For a change that must not change any number (a refactoring), run this before and after and
compare: each line is one FMU (FMI 2.0 and 3.0), one interface (CS, ME) and the SHA-256 of all
its output columns of a fixed 0.3 s run through fmpy (noise on; the plant driven by fixed
sinusoidal flows, the controller by its default inputs and built-in S1 trajectory).

    cargo xtask fmu && .venv/bin/python examples/fingerprint_outputs.py > before.txt
    ... change the code ...
    cargo xtask fmu && .venv/bin/python examples/fingerprint_outputs.py | diff before.txt -
"""

import hashlib
import sys
from pathlib import Path

import numpy as np
from fmpy import read_model_description, simulate_fmu

FMU_DIR = Path(__file__).resolve().parents[1] / "target" / "fmu"
STOP, INTERVAL = 0.3, 1e-3


def plant_input(fmi3):
    t = np.linspace(0.0, STOP, 301)
    flows = [2e-4 * np.sin(6 * t), -1e-4 + 0 * t, 1.5e-4 * np.cos(4 * t)]
    if fmi3:
        return np.array(list(zip(t, zip(*flows))), dtype=[("time", np.float64), ("mdot", np.float64, (3,))])
    return np.array(list(zip(t, *flows)), dtype=[("time", np.float64)] + [(f"mdot[{i}]", np.float64) for i in (1, 2, 3)])


def fingerprint(path, interface):
    md = read_model_description(str(path))
    fmi3 = md.fmiVersion.startswith("3")
    outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    result = simulate_fmu(str(path), stop_time=STOP, output_interval=INTERVAL, fmi_type=interface,
                          input=plant_input(fmi3) if "Plant" in path.name else None, output=outputs,
                          relative_tolerance=1e-8)
    digest = hashlib.sha256()
    for name in result.dtype.names:
        digest.update(name.encode())
        digest.update(np.ascontiguousarray(result[name]).tobytes())
    return digest.hexdigest()[:16], len(result)


def main():
    for version, folder in [("2.0", FMU_DIR), ("3.0", FMU_DIR / "fmi3")]:
        for model in ["PneumaticRobotPlant", "PneumaticRobotController", "PneumaticRobot"]:
            for interface in ["CoSimulation", "ModelExchange"]:
                digest, rows = fingerprint(folder / f"{model}.fmu", interface)
                print(f"FMI {version} {model:<26} {interface:<14} {rows} rows {digest}")
                sys.stdout.flush()


if __name__ == "__main__":
    main()
