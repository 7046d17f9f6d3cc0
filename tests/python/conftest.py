"""Shared pytest fixtures for the Python tests of the FMUs in target/fmu/.

The FMU is built by `cargo xtask fmu`; these tests never build it themselves. It is extracted
once per session so that every simulation reuses the same unzipped directory and parsed
model description instead of unpacking the archive again.
"""

from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy import calloc, free, read_model_description, simulate_fmu
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions,
                       fmi2CallbackLoggerTYPE)

REPO_ROOT = Path(__file__).resolve().parents[2]
FMU_DIR = REPO_ROOT / "target" / "fmu"
PLANT_FMU = FMU_DIR / "PneumaticRobotPlant.fmu"
CLOSED_LOOP = FMU_DIR / "PneumaticRobot.fmu"
CONTROLLER = FMU_DIR / "PneumaticRobotController.fmu"
PLANT = PLANT_FMU


@pytest.fixture(scope="session")
def plant_fmu() -> Path:
    """Path of the plant FMU archive; fails (does not skip) when it has not been built."""
    if not PLANT_FMU.is_file():
        pytest.fail(
            f"plant FMU not found at {PLANT_FMU}: build it first with `cargo xtask fmu`",
            pytrace=False,
        )
    return PLANT_FMU


@pytest.fixture(scope="session")
def plant_unzipdir(plant_fmu, tmp_path_factory) -> Path:
    """The plant FMU extracted once per session into a pytest-managed temporary directory."""
    target = tmp_path_factory.mktemp("PneumaticRobotPlant")
    return Path(fmpy.extract(str(plant_fmu), unzipdir=str(target)))


@pytest.fixture(scope="session")
def plant_model_description(plant_unzipdir):
    return read_model_description(str(plant_unzipdir))


def constant_mdot_input(stop_time, mdot):
    """Two-row fmpy input signal holding the muscle mass flows `mdot` (kg/s) from 0 to stop_time."""
    dtype = [("time", np.float64), ("mdot[1]", np.float64), ("mdot[2]", np.float64), ("mdot[3]", np.float64)]
    return np.array([(0.0, *mdot), (stop_time, *mdot)], dtype=dtype)


@pytest.fixture(scope="session")
def simulate_plant(plant_unzipdir, plant_model_description):
    """Return run(stop_time, output_interval, start_values=None, mdot=None, output=None).

    `mdot` is None (inputs at their start value 0) or a constant (mdot1, mdot2, mdot3) in kg/s.
    The result is fmpy's structured array; its first row is t = 0.
    """

    def run(stop_time, output_interval, start_values=None, mdot=None, output=None):
        return simulate_fmu(
            str(plant_unzipdir),
            model_description=plant_model_description,
            start_time=0.0,
            stop_time=stop_time,
            output_interval=output_interval,
            start_values=dict(start_values or {}),
            input=None if mdot is None else constant_mdot_input(stop_time, mdot),
            output=output,
            fmi_type="CoSimulation",
        )

    return run


# ---- Shared by the closed-loop tests (test_closed_loop.py) and the SSP tests (test_ssp.py) ----

NOISE_AND_DELAY_OFF = {"plant.noise.enabled": False, "plant.sensor.delay": 0.0}

# docs/model.md §5 targets of S1: (start values, angle RMS rad, force RMS N, friction ratio).
S1_TARGETS = {"noise off": (NOISE_AND_DELAY_OFF, 1.5e-4, 0.01, 0.03), "noise on": ({}, 2e-4, 0.25, 0.10)}

# Every signal the S1 metrics and the physical checks need.
SIGNALS = (
    ["phi[1]", "phi[2]", "phi_des[1]", "phi_des[2]", "tau_f[1]", "tau_f[2]", "tau_f_est[1]", "tau_f_est[2]"]
    + [f"{name}[{i}]" for name in ("F", "F_des", "p") for i in (1, 2, 3)]
)

# The closed loop between the plant and controller FMUs: sensor signals one way, flows the other.
MEASURED = ["dX10_meas", "dX11_meas", "p_meas[1]", "p_meas[2]", "p_meas[3]"]
FLOWS = ["mdot[1]", "mdot[2]", "mdot[3]"]


def run_closed_loop(stop_time, start_values=None):
    return simulate_fmu(str(CLOSED_LOOP), stop_time=stop_time, output_interval=1e-3,
                        start_values=start_values or {}, output=SIGNALS)


def rms(parts):
    return float(np.sqrt(np.mean(np.concatenate(parts) ** 2)))


def metrics(result, t_from=0.5):
    """S1 metrics of docs/model.md §5 (angle error RMS rad, force error RMS N, friction ratio) on [t_from, end] of
    `result`: anything indexable by "time" and the names in SIGNALS (fmpy's array or a dict of arrays)."""
    m = result["time"] >= t_from - 1e-9
    angle = rms([(result[f"phi[{j}]"] - result[f"phi_des[{j}]"])[m] for j in (1, 2)])
    force = rms([(result[f"F[{i}]"] - result[f"F_des[{i}]"])[m] for i in (1, 2, 3)])
    friction = rms([(result[f"tau_f_est[{j}]"] - result[f"tau_f[{j}]"])[m] for j in (1, 2)]) / rms(
        [result[f"tau_f[{j}]"][m] for j in (1, 2)])
    return angle, force, friction


def assert_physical(result, slack_free_after):
    pressures = np.concatenate([result[f"p[{i}]"] for i in (1, 2, 3)])
    assert pressures.min() >= 1e5 - 1.0 and pressures.max() <= 8e5 + 1.0, (pressures.min(), pressures.max())
    late = result["time"] >= slack_free_after - 1e-9
    forces = np.concatenate([result[f"F[{i}]"][late] for i in (1, 2, 3)])
    assert forces.min() > 0.0, f"a muscle went slack after {slack_free_after} s: min F = {forces.min()} N"


class Slave:
    """An FMU instance driven step by step by the test's own master loop."""

    def __init__(self, path, name, start_values, log=None):
        """`log`: a list that receives (status, category, message) of every message the FMU logs
        (loggingOn = true), as the FMU sends it (a printf format, `%` doubled); None: fmpy's
        default logger, loggingOn = false."""
        self.md = read_model_description(str(path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.types = {v.name: v.type for v in self.md.modelVariables}
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=fmpy.extract(str(path)),
                             modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        if log is None:
            self.fmu.instantiate()
        else:
            def record(_environment, _instance_name, status, category, message):
                log.append((status, category.decode(), message.decode()))
            # kept on self: the FMU calls back into these ctypes objects until freeInstance
            self.callbacks = fmi2CallbackFunctions()
            self.callbacks.logger = fmi2CallbackLoggerTYPE(record)
            self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
            self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
            # No fmpy.logging.addLoggerProxy here: its native proxy keeps the Python logger in a
            # process-wide variable, shared with fmpy's default callbacks, so this test's logger
            # would be called (after it is freed: a crash) by every later simulate_fmu.
            self.fmu.instantiate(callbacks=self.callbacks, loggingOn=True)
        self.fmu.setupExperiment(startTime=0.0)
        for key, value in start_values.items():
            setter = {"Real": self.fmu.setReal, "Integer": self.fmu.setInteger, "Boolean": self.fmu.setBoolean}
            setter[self.types[key]]([self.vr[key]], [value])
        self.fmu.enterInitializationMode()

    def get(self, names):
        return self.fmu.getReal([self.vr[n] for n in names])

    def set(self, names, values):
        self.fmu.setReal([self.vr[n] for n in names], list(values))


# ---- Figures of the documentation, checked against what a test measures ----
#
# A figure typed into README.md or docs/ drifts when the code changes; each one a test measures
# is read back from the document and must be what the measurement rounds to, at the precision
# the document prints (docs/tools.md: "figures in the docs").

def documented_table_cell(document, first_cell, column):
    """The text of `column` (0 = the first cell) in the row of the Markdown table in `document`
    (a path below the repository root) whose first cell is `first_cell`."""
    text = (REPO_ROOT / document).read_text(encoding="utf-8")
    for line in text.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if line.lstrip().startswith("|") and cells[0] == first_cell:
            return cells[column]
    raise AssertionError(f"{document} has no table row '{first_cell}'")


def first_number(text):
    """The first decimal number in `text` ('1.01e-4 rad (≤ 1.5e-4)' -> '1.01e-4'), as written."""
    import re
    found = re.search(r"[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?", text)
    assert found, f"no number in '{text}'"
    return found.group(0)


def assert_rounds_to(written, measured, where):
    """`measured` is what the figure `written` ('7.24e-5', '2.1', '0.104') rounds to at the
    precision it is printed with: within half a unit of its last digit."""
    mantissa, _, exponent = written.lower().partition("e")
    decimals = len(mantissa.partition(".")[2])
    half_unit = 0.5 * 10.0 ** (int(exponent or 0) - decimals)
    assert abs(measured - float(written)) <= half_unit * (1 + 1e-9), (
        f"{where} says {written}, the test measures {measured:.4g}: regenerate the figure")


def assert_documented(document, first_cell, column, measured):
    """The table figure at (`first_cell`, `column`) of `document` is what `measured` rounds to."""
    written = first_number(documented_table_cell(document, first_cell, column))
    assert_rounds_to(written, measured, f"{document}, row '{first_cell}', column {column}")


def at_times(times, result, name):
    """`result[name]` at `times`; at an event time (several rows) the value after the event."""
    t = result["time"]
    k = np.searchsorted(t, times - 1e-12, side="left")
    while True:
        later = (k + 1 < len(t)) & (np.abs(t[np.minimum(k + 1, len(t) - 1)] - times) <= 1e-12)
        if not later.any():
            break
        k = np.where(later, k + 1, k)
    assert np.allclose(t[k], times, atol=1e-9), "the result has no row at the requested times"
    return result[name][k]
