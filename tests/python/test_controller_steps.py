"""The controller FMU takes any communication step (FMI 2.0 and 3.0 Co-Simulation).

A step from t to t + h runs every sample of the grid k*ctrl.Ts that falls in [t, t + h) (a grid point
within rounding of t + h belongs to the next step), on the inputs held from the step's start; a step
with no sample in it changes nothing but the time (and phi_des, the trajectory at the output time).

The expectation of every test is the controller stepped exactly one ctrl.Ts at a time from t = k*Ts,
fed, at each sample, the input that the irregular master held over the step containing that sample:
the samples depend on the grid and the inputs only, never on how a master cuts its steps, so the
flows agree bit for bit. phi_des is checked against the S1 sine itself.
"""

import math

import fmpy
import numpy as np
import pytest
from conftest import FMU_DIR
from fmpy import read_model_description
from fmpy import calloc, free
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions,
                       fmi2CallbackLoggerTYPE)
from fmpy.fmi3 import FMU3Slave

TS = 1e-4  # ctrl.Ts default
FMUS = {"FMI 2.0": FMU_DIR / "PneumaticRobotController.fmu", "FMI 3.0": FMU_DIR / "fmi3" / "PneumaticRobotController.fmu"}
FLOWS = ["mdot[1]", "mdot[2]", "mdot[3]"]
OUTPUTS = FLOWS + ["F_des[1]", "F_des[2]", "F_des[3]", "phi_est[1]", "phi_est[2]", "tau_f_est[1]", "tau_f_est[2]"]
# Measurements near the equilibrium of the default plant (4.45 bar, the potentiometers at phi = 0).
P_REST = 4.45e5


def element(name):
    """FMI 2 scalar name -> (FMI 3 array name, 0-based index); scalars map to index None."""
    if name.endswith("]"):
        base, index = name[:-1].split("[")
        return base, int(index) - 1
    return name, None


class Controller:
    """One controller instance, FMI 2 or 3 Co-Simulation, addressed by FMI 2 scalar names; every message
    it logs is kept in `log` as (status, message)."""

    def __init__(self, version):
        path = FMUS[version]
        if not path.is_file():
            pytest.fail(f"{path} not found: build it first with `cargo xtask fmu`", pytrace=False)
        self.version = version
        self.md = read_model_description(str(path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        # FMI 3 arrays: the number of elements of each variable
        self.size = {v.name: math.prod(int(d.start) for d in v.dimensions) if v.dimensions else 1
                     for v in self.md.modelVariables}
        self.log = []
        unzipped = fmpy.extract(str(path))
        identifier = self.md.coSimulation.modelIdentifier
        if version == "FMI 2.0":
            def record(_environment, _instance, status, _category, message):
                self.log.append((status, message.decode()))
            self.callbacks = fmi2CallbackFunctions()
            self.callbacks.logger = fmi2CallbackLoggerTYPE(record)
            self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
            self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
            self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=unzipped, modelIdentifier=identifier,
                                 instanceName="controller")
            self.fmu.instantiate(callbacks=self.callbacks, loggingOn=True)
            self.fmu.setupExperiment(startTime=0.0)
            self.fmu.enterInitializationMode()
        else:
            def record(_environment, status, _category, message):
                self.log.append((status, message.decode()))
            self.fmu = FMU3Slave(guid=self.md.guid, unzipDirectory=unzipped, modelIdentifier=identifier,
                                 instanceName="controller")
            self.fmu.instantiate(loggingOn=True, logMessage=record)
            self.fmu.enterInitializationMode(startTime=0.0)
        self.set_measurements(0.0)
        self.fmu.exitInitializationMode()

    def get(self, names):
        if self.version == "FMI 2.0":
            return list(self.fmu.getReal([self.vr[n] for n in names]))
        out = []
        for name in names:
            base, index = element(name)
            values = self.fmu.getFloat64([self.vr[base]], nValues=self.size[base])
            out.append(values[0 if index is None else index])
        return out

    def set_measurements(self, pressure_offset):
        """Measured pressures P_REST + offset (Pa) on all three muscles, the potentiometers at phi = 0."""
        p = [P_REST + pressure_offset, P_REST - 0.5 * pressure_offset, P_REST + 0.25 * pressure_offset]
        if self.version == "FMI 2.0":
            self.fmu.setReal([self.vr[f"p_meas[{i + 1}]"] for i in range(3)], p)
        else:
            self.fmu.setFloat64([self.vr["p_meas"]], p)

    def step(self, t, h):
        self.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)

    def errors(self):
        return [m for s, m in self.log if s >= 3]  # Error (FMI 2 fmi2Error = 3, FMI 3 fmi3Error = 3)

    def free(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


def samples_in(t, h):
    """Indices k of the grid points k*TS in [t, t + h) by the FMU's rule: a point within a millionth of
    TS (plus rounding) of t counts as at t, one that close to t + h as at t + h (the next step's)."""
    def first_at_or_after(x):
        return max(0, math.ceil((x - (1e-6 * TS + 8 * np.finfo(float).eps * abs(x))) / TS))
    return range(first_at_or_after(t), first_at_or_after(t + h))


def irregular_run(version, steps, offset_of_step):
    """Steps the controller by `steps` (communication step sizes, the time accumulated by t += h as a
    master does), with the pressure offset `offset_of_step(j)` set before step j. Returns the end
    time, the outputs after the last step, phi_des there, the held offset of every sample that ran,
    and the controller's error messages."""
    c = Controller(version)
    t, held = 0.0, {}
    for j, h in enumerate(steps):
        offset = offset_of_step(j)
        c.set_measurements(offset)
        for k in samples_in(t, h):
            held[k] = offset
        c.step(t, h)
        t += h
    out, phi_des, errors = c.get(OUTPUTS), c.get(["phi_des[1]", "phi_des[2]"]), c.errors()
    c.free()
    return t, out, phi_des, held, errors


def reference_run(version, held):
    """The controller stepped one TS at a time from k*TS, with sample k fed the offset held[k]."""
    c = Controller(version)
    for k in range(len(held)):
        c.set_measurements(held[k])
        c.step(k * TS, TS)
    out = c.get(OUTPUTS)
    c.free()
    return out


def accumulated_steps(h, stop):
    """A fixed-step master's steps: h while t + h does not pass stop (t summed step by step), then
    the remainder stop - t if it is positive."""
    steps, t = [], 0.0
    while t + h <= stop:
        steps.append(h)
        t += h
    if stop - t > 0:
        steps.append(stop - t)
    return steps


def varying(j):
    return 2000.0 * math.sin(0.7 * j)


CASES = {
    "0.3 Ts": ([0.3 * TS] * 170, varying),
    "1.7 Ts": ([1.7 * TS] * 40, varying),
    "4.55e-5 s (a master's own period)": ([4.55e-5] * 150, varying),
    "1e-14 s": ([1e-14] * 5 + [TS - 5e-14] + [1e-14] * 3, varying),
}


@pytest.mark.parametrize("version", FMUS)
@pytest.mark.parametrize("case", CASES)
def test_any_step_runs_the_samples_of_the_grid_on_the_held_inputs(version, case):
    steps, offsets = CASES[case]
    t_end, out, phi_des, held, errors = irregular_run(version, steps, offsets)
    assert errors == []
    assert sorted(held) == list(range(len(held))), "every sample once, in order"
    assert len(held) == len(samples_in(0.0, t_end))
    assert reference_run(version, held) == out
    # phi_des is the S1 sine at the output time, whatever the samples.
    assert phi_des == pytest.approx([0.2 * math.sin(2 * math.pi * t_end), 0.15 * math.cos(2 * math.pi * t_end)],
                                    abs=1e-12)


@pytest.mark.parametrize("version", FMUS)
def test_a_step_with_no_sample_changes_nothing_but_the_time(version):
    c = Controller(version)
    initial = c.get(OUTPUTS)
    c.set_measurements(1000.0)
    # 1e-14 s from a grid point ends at the same instant (within the grid's rounding tolerance): the
    # sample there belongs to the step that leaves the instant.
    c.step(0.0, 1e-14)
    assert c.get(OUTPUTS) == initial
    c.step(1e-14, 0.5 * TS - 1e-14)  # runs the sample at t = 0 on the offset 1000 Pa
    first = c.get(OUTPUTS)
    assert first != initial
    c.set_measurements(-3000.0)  # held by steps with no sample: never seen by a sample
    t = 0.5 * TS
    for _ in range(3):
        c.step(t, 1e-14)
        t += 1e-14
        assert c.get(OUTPUTS) == first
    c.step(t, TS - t)  # ends at the next grid point: its sample belongs to the next step
    assert c.get(OUTPUTS) == first
    c.set_measurements(1000.0)
    c.step(TS, 0.5 * TS)  # the sample at TS, on 1000 Pa again: as a sample at TS after one at 0 would be
    reference = reference_run(version, {0: 1000.0, 1: 1000.0})
    assert c.get(OUTPUTS) == reference
    assert c.errors() == []
    c.free()


@pytest.mark.parametrize("version", FMUS)
def test_a_master_that_sums_its_steps_ends_with_the_remainder_step(version):
    # A step summed many times falls short of the stop time or passes it by rounding: the master's
    # last step is whatever is left (OMSimulator ended a run with a step of 3.9e-14 s so).
    for h, stop in [(TS, 0.5), (5e-4, 1.0), (4.55e-5, 0.05)]:
        steps = accumulated_steps(h, stop)
        if h == TS:
            assert 1e-14 < steps[-1] < 1e-13, "the remainder OMSimulator's run ended with"
        t_end, out, _, held, errors = irregular_run(version, steps, lambda j: 0.0)
        assert errors == [], (h, stop, errors)
        assert abs(t_end - stop) < 1e-12
        # every sample of [0, stop) ran once: stop / TS of them
        assert len(held) == round(stop / TS), (h, stop, len(held))
        assert reference_run(version, held) == out
