"""Shared pytest fixtures for the Python tests of the FMUs in target/fmu/.

The FMU is built by `cargo xtask fmu`; these tests never build it themselves. It is extracted
once per session so that every simulation reuses the same unzipped directory and parsed
model description instead of unpacking the archive again.
"""

from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu

REPO_ROOT = Path(__file__).resolve().parents[2]
FMU_DIR = REPO_ROOT / "target" / "fmu"
PLANT_FMU = FMU_DIR / "PneumaticRobotPlant.fmu"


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
