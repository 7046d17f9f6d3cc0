"""What a new user meets with fmpy's defaults (docs/model.md §7): a refused call explains itself even
with debug logging off, and the controller's default experiment runs one sample per step.

fmpy's default logger prints every message the FMU sends as "[STATUS] text"; with
`debug_logging=False` (the default) fmpy instantiates with `loggingOn = fmi2False`.
"""

from pathlib import Path

import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException

FMU_DIR = Path(__file__).resolve().parents[2] / "target" / "fmu"
CLOSED_LOOP = FMU_DIR / "PneumaticRobot.fmu"
CONTROLLER = FMU_DIR / "PneumaticRobotController.fmu"


def test_a_refused_parameter_is_named_with_debug_logging_off(capsys):
    # A zero inertia makes the plate's mass matrix singular: the closed loop must refuse to
    # initialise, and the printed reason must name the parameter, not just the status.
    with pytest.raises(FMICallException) as refused:
        simulate_fmu(str(CLOSED_LOOP), stop_time=0.01, start_values={"plant.I1": 0.0})
    assert "fmi2EnterInitializationMode" in str(refused.value)
    assert refused.value.status == 3  # fmi2Error
    printed = capsys.readouterr().out
    error_lines = [line for line in printed.splitlines() if line.startswith("[ERROR]")]
    print("\n".join(error_lines))
    assert any("plant.I1 = 0" in line for line in error_lines), printed
    # Only the error: warnings and events stay off with loggingOn = fmi2False.
    assert not [line for line in printed.splitlines() if line.startswith(("[OK]", "[WARNING]"))], printed


def test_controller_default_step_is_its_sample_period():
    md = read_model_description(str(CONTROLLER))
    ts = next(v for v in md.modelVariables if v.name == "ctrl.Ts")
    assert float(md.defaultExperiment.stepSize) == float(ts.start) == 1e-4
    # A master that takes the defaults steps once per sample: one output row per 1e-4 s.
    result = simulate_fmu(str(CONTROLLER), stop_time=2e-3, output=["mdot[1]"])
    steps = result["time"][1:] - result["time"][:-1]
    assert len(result) == 21
    assert max(abs(steps - 1e-4)) < 1e-12
