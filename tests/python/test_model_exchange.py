"""Model Exchange through fmpy (docs/model.md §9): the importer's own solvers (CVode, Euler)
integrate the FMUs' continuous states and stop at their time and state events. Compared with
co-simulation of the same FMU, which integrates with its internal Dormand-Prince solver.

Inputs are held constant (or changed in steps): fmpy interpolates inputs linearly in Model
Exchange but holds them over a co-simulation step, so only such inputs mean the same in both.
"""

import time

import numpy as np
import pytest
from conftest import (CLOSED_LOOP, CONTROLLER, NOISE_AND_DELAY_OFF, PLANT, S1_TARGETS, SIGNALS, assert_physical,
                      metrics)
from conftest import at_times as at
from fmpy import read_model_description, simulate_fmu

FLOWS = {"mdot[1]": 1e-3, "mdot[2]": -5e-4, "mdot[3]": 0.0}
STATES = ["phi[1]", "phi[2]", "omega[1]", "omega[2]", "p[1]", "p[2]", "p[3]"]


@pytest.mark.parametrize("path", [PLANT, CONTROLLER, CLOSED_LOOP], ids=lambda p: p.stem)
def test_model_exchange_is_declared_beside_co_simulation(path):
    md = read_model_description(str(path))
    assert md.modelExchange is not None and md.coSimulation is not None
    assert md.modelExchange.modelIdentifier == md.coSimulation.modelIdentifier
    states = [sv.name for sv in md.modelVariables if sv.derivative is None and any(
        d.derivative is sv for d in md.modelVariables)]
    derivatives = [u.variable.name for u in md.derivatives]
    if path == CONTROLLER:
        assert states == [] and derivatives == [] and md.numberOfEventIndicators == 0
    else:
        assert sorted(states) == sorted(STATES)
        assert derivatives == [f"der({s})" for s in STATES]
        # End stops (2), slack (3), supply (3), exhaust (3), valve capacity (3).
        assert md.numberOfEventIndicators == 14
    if path == PLANT:
        assert md.modelExchange.providesDirectionalDerivative and md.coSimulation.providesDirectionalDerivative


def plant(fmi_type, stop_time, start_values, **options):
    return simulate_fmu(str(PLANT), fmi_type=fmi_type, stop_time=stop_time, output_interval=1e-3,
                        start_values=start_values, output=STATES + ["dX10", "dX10_meas", "p_meas[1]"], **options)


def test_plant_in_model_exchange_with_cvode_follows_co_simulation_within_1e_6_rad():
    # Noise off; continuous sensors (the sensors do not act on the motion, and so the run has no
    # 10 kHz time events); the same tight tolerance for fmpy's CVode and the internal solver.
    start = dict(FLOWS, **{"plant.noise.enabled": False, "plant.sensor.continuous": True})
    me = plant("ModelExchange", 2.0, start, solver="CVode", relative_tolerance=1e-10)
    cs = plant("CoSimulation", 2.0, dict(start, **{"plant.solver.rtol": 1e-10}))
    worst = max(np.max(np.abs(at(cs["time"], me, n) - cs[n])) for n in ("phi[1]", "phi[2]"))
    print(f"plant ME (CVode, rtol 1e-10) vs CS (rtol 1e-10) over 2 s: max |dphi| = {worst:.3e} rad")
    assert worst <= 1e-6
    # The run reaches the end stop of phi1 and the supply limit of muscle 1: both switches lie in it.
    assert np.max(np.abs(cs["phi[1]"])) > 0.35 or np.max(cs["p[1]"]) > 7.9e5
    # Continuous sensors: the measured outputs are the true ones.
    assert np.array_equal(me["dX10_meas"], me["dX10"]) and np.array_equal(me["p_meas[1]"], me["p[1]"])


def test_plant_input_steps_are_events_in_model_exchange():
    # A flow step at 0.3 s: fmpy gives an input with a repeated time a discontinuity (an event).
    signal = np.array([(0.0, 1e-3, 0.0, 0.0), (0.3, 1e-3, 0.0, 0.0), (0.3, -1e-3, 0.0, 0.0), (0.6, -1e-3, 0.0, 0.0)],
                      dtype=[("time", float), ("mdot[1]", float), ("mdot[2]", float), ("mdot[3]", float)])
    start = {"plant.noise.enabled": False, "plant.sensor.continuous": True}
    me = simulate_fmu(str(PLANT), fmi_type="ModelExchange", solver="CVode", relative_tolerance=1e-10, stop_time=0.6,
                      output_interval=1e-3, start_values=start, input=signal, output=STATES)
    cs = simulate_fmu(str(PLANT), fmi_type="CoSimulation", stop_time=0.6, output_interval=1e-3,
                      start_values=dict(start, **{"plant.solver.rtol": 1e-10}), input=signal, output=STATES)
    worst = max(np.max(np.abs(at(cs["time"], me, n) - cs[n])) for n in ("phi[1]", "phi[2]"))
    print(f"plant with a flow step, ME vs CS: max |dphi| = {worst:.3e} rad")
    assert worst <= 1e-6


def test_explicit_euler_converges_at_first_order():
    start = dict(FLOWS, **{"plant.noise.enabled": False, "plant.sensor.continuous": True})
    reference = plant("CoSimulation", 0.2, dict(start, **{"plant.solver.rtol": 1e-10}))
    errors = []
    for h in (4e-4, 1e-4):
        me = simulate_fmu(str(PLANT), fmi_type="ModelExchange", solver="Euler", step_size=h, output_interval=h,
                          stop_time=0.2, start_values=start, output=["phi[1]"])
        errors.append(np.max(np.abs(np.interp(reference["time"], me["time"], me["phi[1]"]) - reference["phi[1]"])))
    print(f"explicit Euler: max |dphi1| = {errors[0]:.3e} rad (h = 4e-4 s), {errors[1]:.3e} rad (h = 1e-4 s)")
    assert errors[1] < 1e-3
    assert 3.0 < errors[0] / errors[1] < 5.5, "first order: a quarter of the step, a quarter of the error"


def test_sampled_sensors_are_time_events_on_the_sample_grid():
    # Sampled, noisy, delayed sensors: p_meas changes only at k * Ts (the events fmpy stops at).
    me = simulate_fmu(str(PLANT), fmi_type="ModelExchange", solver="CVode", stop_time=0.01, output_interval=1e-3,
                      start_values=FLOWS, output=["p[1]", "p_meas[1]"])
    t, p_meas = me["time"], me["p_meas[1]"]
    changes = t[1:][np.diff(p_meas) != 0]
    assert len(changes) >= 90, f"only {len(changes)} changes of p_meas in 10 ms at Ts = 1e-4 s"
    assert np.allclose(changes / 1e-4, np.round(changes / 1e-4), atol=1e-6)


def closed_loop(fmi_type, stop_time, start_values, **options):
    return simulate_fmu(str(CLOSED_LOOP), fmi_type=fmi_type, stop_time=stop_time, output_interval=1e-3,
                        start_values=start_values, output=SIGNALS, **options)


def test_closed_loop_in_model_exchange_matches_co_simulation_without_noise_and_delay():
    # The controller samples at the same instants k * ctrl.Ts in both; in between, CVode and the
    # internal adaptive solver (the fixed step per sample switched off) integrate the same
    # derivatives.
    start = dict(NOISE_AND_DELAY_OFF)
    me = closed_loop("ModelExchange", 0.5, start, solver="CVode", relative_tolerance=1e-10)
    cs = closed_loop("CoSimulation", 0.5, dict(start, **{"plant.solver.rtol": 1e-10, "plant.solver.fixed_step": False}))
    worst = max(np.max(np.abs(at(cs["time"], me, n) - cs[n])) for n in ("phi[1]", "phi[2]"))
    print(f"closed loop ME vs CS (noise and delay off, 0.5 s): max |dphi| = {worst:.3e} rad")
    assert worst <= 1e-6


def test_closed_loop_in_model_exchange_meets_the_noisy_s1_targets():
    start_values, angle_target, force_target, friction_target = S1_TARGETS["noise on"]
    began = time.perf_counter()
    me = closed_loop("ModelExchange", 5.0, start_values, solver="CVode")
    elapsed = time.perf_counter() - began
    # Rows at the 1 ms output grid only (fmpy also records every event).
    grid = np.round(np.arange(0.0, 5.0 + 1e-9, 1e-3), 6)
    sampled = {name: at(grid, me, name) for name in ["time"] + SIGNALS}
    angle, force, friction = metrics(sampled)
    print(f"closed loop ME (CVode) S1 noisy: angle {angle:.3e} rad, force {force:.3e} N, "
          f"friction {100 * friction:.2f} %; {elapsed:.1f} s wall time for 5 s (50,000 time events)")
    assert angle <= angle_target and force <= force_target and friction <= friction_target
    assert_physical(sampled, slack_free_after=0.0)


def test_the_documented_timing_ratios_come_from_the_measured_table():
    """README's Model Exchange ratios and docs/performance.md's are those of the table that
    `cargo xtask bench --model-exchange` measured and wrote (wall times are never typed)."""
    import re
    from conftest import REPO_ROOT, documented_table_cell, first_number

    def wall(row):
        return float(first_number(documented_table_cell("docs/performance.md", row, 1)))

    plant_ratio = wall("plant, sampled sensors, Model Exchange") / wall(
        "plant, `plant.sensor.continuous = true`, Model Exchange")
    loop_ratio = wall("closed loop S1 with noise, Model Exchange (sensors and controller sample together)") / wall(
        "closed loop S1 with noise, Co-Simulation (1 ms communication step)")
    for document, pattern in [("README.md", r"take (\d+) times as long with them as without.*?Co-Simulation is (\d+) "
                                            r"times faster"),
                              ("docs/performance.md", r"make the plant (\d+) times slower.*?Co-Simulation is (\d+) "
                                                      r"times faster")]:
        text = " ".join((REPO_ROOT / document).read_text(encoding="utf-8").split())
        found = re.search(pattern, text)
        assert found, f"{document} states no Model Exchange ratios: run `cargo xtask bench --model-exchange`"
        # The table's times are rounded to 2-3 digits: the ratio recomputed from them agrees to that.
        for written, ratio in zip(map(int, found.groups()), (plant_ratio, loop_ratio)):
            assert abs(written - ratio) <= max(1.0, 0.06 * ratio), (document, written, ratio)
