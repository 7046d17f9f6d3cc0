"""The FMI 3.0 FMUs (docs/model.md §10) through fmpy: target/fmu/fmi3/<modelIdentifier>.fmu validate
cleanly, simulate in Co-Simulation (all three) and Model Exchange with CVode (plant, closed loop),
and give bit-identical results to their FMI 2.0 twins for the same inputs and start values.

FMI 3 vectors are arrays: fmpy returns an array variable as one column of shape (n, k) and takes
its start value as a list, where FMI 2 has the scalars phi[1], phi[2], ...
"""

import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from conftest import CLOSED_LOOP, FMU_DIR, PLANT
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

FMU3_DIR = FMU_DIR / "fmi3"
PLANT3 = FMU3_DIR / "PneumaticRobotPlant.fmu"
CONTROLLER3 = FMU3_DIR / "PneumaticRobotController.fmu"
CLOSED_LOOP3 = FMU3_DIR / "PneumaticRobot.fmu"
ALL3 = [PLANT3, CONTROLLER3, CLOSED_LOOP3]

FLOWS = [1e-3, -5e-4, 0.0]


def require(path):
    if not path.is_file():
        pytest.fail(f"{path} not found: build it first with `cargo xtask fmu`", pytrace=False)
    return str(path)


@pytest.mark.parametrize("path", ALL3, ids=lambda p: p.stem)
def test_fmpy_validates_the_fmi3_fmus(path):
    problems = validate_fmu(require(path))
    assert problems == [], problems
    md = read_model_description(str(path))
    assert md.fmiVersion == "3.0"
    assert md.coSimulation is not None and md.modelExchange is not None


@pytest.mark.parametrize("path", ALL3, ids=lambda p: p.stem)
def test_every_fmi3_fmu_simulates_in_co_simulation(path):
    md = read_model_description(require(path))
    outputs = [v.name for v in md.modelVariables if v.causality == "output" and v.type == "Float64"]
    result = simulate_fmu(str(path), fmi_type="CoSimulation", stop_time=0.2, output_interval=1e-3, output=outputs)
    assert len(result) == 201
    for name in outputs:
        assert np.all(np.isfinite(result[name])), name


@pytest.mark.parametrize("path", [PLANT3, CLOSED_LOOP3], ids=lambda p: p.stem)
def test_plant_and_closed_loop_simulate_in_model_exchange_with_cvode(path):
    start = {"mdot": FLOWS} if path == PLANT3 else {}
    result = simulate_fmu(require(path), fmi_type="ModelExchange", solver="CVode", stop_time=0.2,
                          output_interval=1e-3, start_values=start, output=["phi", "p"])
    assert result["phi"].shape[1] == 2 and result["p"].shape[1] == 3
    assert np.all(np.isfinite(result["phi"])) and np.all(np.isfinite(result["p"]))
    assert result["time"][-1] == pytest.approx(0.2)
    # pressures stay within exhaust and supply
    assert result["p"].min() >= 1e5 - 1.0 and result["p"].max() <= 8e5 + 1.0


def test_fmi3_closed_loop_in_co_simulation_equals_fmi2_bit_for_bit():
    # Noise on (the default), 1 s: the same seeds, the same sampled controller, the same steps.
    fmi3 = simulate_fmu(require(CLOSED_LOOP3), fmi_type="CoSimulation", stop_time=1.0, output_interval=1e-3,
                        output=["phi"])
    fmi2 = simulate_fmu(str(CLOSED_LOOP), fmi_type="CoSimulation", stop_time=1.0, output_interval=1e-3,
                        output=["phi[1]", "phi[2]"])
    assert np.array_equal(fmi3["time"], fmi2["time"])
    for j in (1, 2):
        assert np.array_equal(fmi3["phi"][:, j - 1], fmi2[f"phi[{j}]"]), f"phi[{j}] differs"
    assert np.ptp(fmi2["phi[1]"]) > 0.0, "the closed loop moves"


def test_fmi3_plant_in_model_exchange_equals_fmi2_with_cvode():
    start3 = {"mdot": FLOWS, "plant.noise.enabled": False}
    start2 = {"mdot[1]": FLOWS[0], "mdot[2]": FLOWS[1], "mdot[3]": FLOWS[2], "plant.noise.enabled": False}
    fmi3 = simulate_fmu(require(PLANT3), fmi_type="ModelExchange", solver="CVode", stop_time=0.5,
                        output_interval=1e-3, start_values=start3, output=["phi", "p"])
    fmi2 = simulate_fmu(str(PLANT), fmi_type="ModelExchange", solver="CVode", stop_time=0.5,
                        output_interval=1e-3, start_values=start2, output=["phi[1]", "phi[2]", "p[1]", "p[2]", "p[3]"])
    assert np.array_equal(fmi3["time"], fmi2["time"])
    for j in (1, 2):
        assert np.array_equal(fmi3["phi"][:, j - 1], fmi2[f"phi[{j}]"]), f"phi[{j}] differs"
    for i in (1, 2, 3):
        assert np.array_equal(fmi3["p"][:, i - 1], fmi2[f"p[{i}]"]), f"p[{i}] differs"
    assert np.ptp(fmi2["phi[1]"]) > 0.0


def fmi_sim():
    """rust-fmi's fmi-sim: on PATH or in cargo's bin folder. Missing, the test skips, unless
    REQUIRE_FMI_SIM=1 (set by .ci/run, which installs it): then it fails."""
    found = shutil.which("fmi-sim") or shutil.which("fmi-sim", path=str(Path.home() / ".cargo" / "bin"))
    if found is None:
        message = "rust-fmi's fmi-sim is not installed (cargo install --locked fmi-sim)"
        if os.environ.get("REQUIRE_FMI_SIM") == "1":
            pytest.fail(message + "; REQUIRE_FMI_SIM=1", pytrace=False)
        pytest.skip(message)
    return found


def run_fmi_sim(path, out):
    run = subprocess.run([fmi_sim(), "--model", str(path), "--output-file", str(out), "co-simulation"],
                         capture_output=True, text=True, timeout=300)
    return run.returncode, run.stdout + run.stderr


@pytest.mark.parametrize("path", [PLANT, FMU_DIR / "PneumaticRobotController.fmu", CLOSED_LOOP], ids=lambda p: p.stem)
def test_rust_fmi_sim_simulates_the_fmi2_fmus_as_fmpy_does(path, tmp_path):
    out = tmp_path / "out.csv"
    code, log = run_fmi_sim(require(path), out)
    assert code == 0, log
    ours = np.genfromtxt(out, delimiter=",", names=True, deletechars="")
    assert len(ours) > 1000 and all(np.isfinite(ours[n]).all() for n in ours.dtype.names)
    if path == CLOSED_LOOP:
        # The same default experiment (5 s, 1 ms steps) as fmpy: the same closed loop.
        reference = simulate_fmu(str(path), stop_time=5.0, output_interval=1e-3, output=["phi[1]", "phi[2]"])
        n = min(len(ours), len(reference))
        assert np.allclose(ours["time"][:n], reference["time"][:n], rtol=0, atol=1e-9)
        for name in ("phi[1]", "phi[2]"):
            assert np.max(np.abs(ours[name][:n] - reference[name][:n])) <= 1e-9, name


# rust-fmi 0.7 (fmi-schema 0.8) reads the FMI 3 descriptions only up to the units: its reader
# spelled the base-unit attributes `k` and `a` (fixed here by leaving out the kelvin base units),
# refuses `unit`, `displayUnit` and `nominal` on a variable (it knows units through declaredType
# only), and reads every variable as one value (fmi3GetFloat64 with nValues = 1 for the array
# `phi`), so no FMU with array variables runs in it. Strict: when rust-fmi can, this fails and
# the mark must go.
@pytest.mark.xfail(strict=True, reason="rust-fmi 0.7 reads no FMI 3 array variable (nor unit on a variable)")
@pytest.mark.parametrize("path", ALL3, ids=lambda p: p.stem)
def test_rust_fmi_sim_simulates_the_fmi3_fmus(path, tmp_path):
    out = tmp_path / "out.csv"
    code, log = run_fmi_sim(require(path), out)
    assert code == 0, log
    text = out.read_text()
    assert len(text.splitlines()) > 2 and "nan" not in text.lower()
