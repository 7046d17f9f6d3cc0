"""Closed-loop and controller FMUs through fmpy: the reference scenarios of the specification
(section 5) with their accuracy targets, robustness to model errors, and co-simulation of the
plant and controller FMUs against the closed-loop FMU.

Every metric is computed from the FMUs' outputs sampled every 1 ms on [0.5 s, end].
"""

from ctypes import byref
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy import calloc, free, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions,
                       fmi2CallbackLoggerTYPE, fmi2Error)
from fmpy.logging import addLoggerProxy
from fmpy.validation import validate_fmu

FMU_DIR = Path(__file__).resolve().parents[2] / "target" / "fmu"
CLOSED_LOOP = FMU_DIR / "PneumaticRobot.fmu"
CONTROLLER = FMU_DIR / "PneumaticRobotController.fmu"
PLANT = FMU_DIR / "PneumaticRobotPlant.fmu"

NOISE_AND_DELAY_OFF = {"plant.noise.enabled": False, "plant.sensor.delay": 0.0}
S2 = {"ctrl.traj.mode": 3}
S3 = {"plant.init.equilibrium": False, "ctrl.traj.amplitude[1]": 0.0, "ctrl.traj.amplitude[2]": 0.0}

SIGNALS = (
    ["phi[1]", "phi[2]", "phi_des[1]", "phi_des[2]", "tau_f[1]", "tau_f[2]", "tau_f_est[1]", "tau_f_est[2]"]
    + [f"{name}[{i}]" for name in ("F", "F_des", "p") for i in (1, 2, 3)]
)


def run_closed_loop(stop_time, start_values=None):
    return simulate_fmu(str(CLOSED_LOOP), stop_time=stop_time, output_interval=1e-3,
                        start_values=start_values or {}, output=SIGNALS)


def rms(parts):
    return float(np.sqrt(np.mean(np.concatenate(parts) ** 2)))


def metrics(result, t_from=0.5):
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


@pytest.mark.parametrize("path", [CLOSED_LOOP, CONTROLLER, PLANT], ids=lambda p: p.stem)
def test_every_fmu_validates(path):
    assert validate_fmu(str(path)) == []


# SPEC §5 targets of S1: (angle RMS rad, force RMS N, friction ratio).
S1_TARGETS = {"noise off": (NOISE_AND_DELAY_OFF, 1.5e-4, 0.01, 0.03), "noise on": ({}, 2e-4, 0.25, 0.10)}


@pytest.mark.parametrize("case", S1_TARGETS, ids=str)
def test_s1_meets_the_targets(case):
    start_values, angle_target, force_target, friction_target = S1_TARGETS[case]
    result = run_closed_loop(5.0, start_values)
    angle, force, friction = metrics(result)
    print(f"S1 {case}: angle {angle:.3e} rad, force {force:.3e} N, friction {100 * friction:.2f} %")
    assert angle <= angle_target
    assert force <= force_target
    assert friction <= friction_target
    assert_physical(result, slack_free_after=0.0)


def test_s1_reference_is_the_specified_sine():
    result = run_closed_loop(1.0)
    t = result["time"]
    assert np.max(np.abs(result["phi_des[1]"] - 0.2 * np.sin(2 * np.pi * t))) < 1e-12
    assert np.max(np.abs(result["phi_des[2]"] - 0.15 * np.cos(2 * np.pi * t))) < 1e-12


def test_s2_waypoints_are_reached_and_tracked():
    result = run_closed_loop(4.5, S2)
    angle, force, _ = metrics(result)
    print(f"S2: angle {angle:.3e} rad, force {force:.3e} N")
    assert angle <= 2e-4
    assert force <= 0.25
    assert_physical(result, slack_free_after=0.0)
    # In the middle of each hold the plate sits at the waypoint (to the noise level).
    for t_hold, (a, b) in [(1.25, (0.15, -0.1)), (2.25, (-0.1, 0.12)), (3.25, (0.05, 0.05)), (4.25, (0.0, 0.0))]:
        k = int(round(t_hold / 1e-3))
        assert abs(result["phi[1]"][k] - a) < 1e-3 and abs(result["phi[2]"][k] - b) < 1e-3, t_hold


def test_s3_start_up_from_empty_muscles_settles_without_slack():
    result = run_closed_loop(2.0, S3)
    assert_physical(result, slack_free_after=0.1)
    late = result["time"] >= 1.0
    assert np.max(np.abs(result["phi[1]"][late])) < 1e-3 and np.max(np.abs(result["phi[2]"][late])) < 1e-3
    # The pressures build up from 1 bar to the 50 N operating point (about 4.45 bar at phi = 0).
    assert result["p[1]"][0] == pytest.approx(1e5)
    assert np.mean(result["p[1]"][late]) == pytest.approx(4.45e5, rel=0.05)


def test_s1_is_robust_to_ten_percent_model_errors():
    wrong_model = {"ctrl.model.I1": 1.1 * 5.6304e-4, "ctrl.model.I2": 1.1 * 5.6304e-4}
    for name, value in [("a0", 8.8348e-4), ("a1", -7.2522e-3), ("a2", -1.9101e-1), ("a3", 2.4065e0),
                        ("b0", 3.2773e1), ("b1", 1.8073e4), ("b2", -6.1778e5), ("b3", 6.6146e6)]:
        wrong_model[f"ctrl.model.muscle.{name}"] = 1.1 * value
    result = run_closed_loop(5.0, wrong_model)
    angle, force, friction = metrics(result)
    print(f"S1 with 10 % inertia and force-coefficient errors: angle {angle:.3e} rad, force {force:.3e} N, "
          f"friction {100 * friction:.1f} %")
    assert angle <= 1e-3
    assert_physical(result, slack_free_after=0.0)


class Slave:
    """An FMU instance driven step by step by the test's own master loop."""

    def __init__(self, path, name, start_values, log=None):
        """`log`: a list that receives (status, category, message) of every message the FMU logs,
        formatted by fmpy's logger proxy as an importer does (loggingOn = true); None: fmpy's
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
            addLoggerProxy(byref(self.callbacks))  # formats the message like a C importer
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


MEASURED = ["dX10_meas", "dX11_meas", "p_meas[1]", "p_meas[2]", "p_meas[3]"]
FLOWS = ["mdot[1]", "mdot[2]", "mdot[3]"]


def co_simulate(stop_time, plant_start_values):
    """Plant and controller FMUs coupled by a Gauss-Seidel master at the controller's sample
    period: measurements at t_k -> controller step -> its flows -> plant step."""
    ts = 1e-4
    plant = Slave(PLANT, "plant", plant_start_values)
    plant.fmu.exitInitializationMode()
    controller = Slave(CONTROLLER, "controller", {})
    controller.set(MEASURED, plant.get(MEASURED))
    controller.fmu.exitInitializationMode()
    times, phis = [], []
    steps = int(round(stop_time / ts))
    for k in range(steps):
        t = k * ts
        controller.set(MEASURED, plant.get(MEASURED))
        controller.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=ts)
        plant.set(FLOWS, controller.get(FLOWS))
        plant.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=ts)
        if (k + 1) % 10 == 0:
            times.append((k + 1) * ts)
            phis.append(plant.get(["phi[1]", "phi[2]"]))
    for s in (plant, controller):
        s.fmu.terminate()
        s.fmu.freeInstance()
    return np.array(times), np.array(phis)


@pytest.mark.parametrize("start_values", [NOISE_AND_DELAY_OFF, {"plant.noise.seed": 7}], ids=["noise off", "noise on"])
def test_plant_and_controller_fmus_reproduce_the_closed_loop(start_values):
    stop = 1.0
    times, phis = co_simulate(stop, start_values)
    closed = simulate_fmu(str(CLOSED_LOOP), stop_time=stop, output_interval=1e-3, start_values=start_values,
                          output=["phi[1]", "phi[2]"])
    reference = np.column_stack([closed["phi[1]"][1:], closed["phi[2]"][1:]])
    assert np.allclose(closed["time"][1:], times)
    difference = np.max(np.abs(phis - reference))
    print(f"co-simulation vs closed-loop FMU ({start_values}): max |phi difference| = {difference:.3e} rad")
    # Same arithmetic up to the rounding of the master's times: 1e-15 rad measured.
    assert difference <= 1e-12


def test_controller_refuses_steps_that_are_not_multiples_of_its_sample_period():
    log = []
    controller = Slave(CONTROLLER, "controller", {}, log=log)
    controller.fmu.exitInitializationMode()
    with pytest.raises(FMICallException) as refused:
        controller.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=1.5e-4)
    # exactly this call, with fmi2Error, and the message says why
    assert refused.value.function == "fmi2DoStep"
    assert refused.value.status == fmi2Error
    errors = [message for status, category, message in log if status == fmi2Error]
    assert errors == ["fmi2DoStep: the communication step 0.00015 s is not a whole multiple of ctrl.Ts = 0.0001 s "
                      "(the controller runs one sample per ctrl.Ts on the held inputs)"], log
    assert all(category == "logStatusError" for status, category, _ in log if status == fmi2Error)
    controller.fmu.freeInstance()
