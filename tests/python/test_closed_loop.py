"""Closed-loop and controller FMUs through fmpy: the reference scenarios of the specification
(section 5) with their accuracy targets, robustness to model errors, and co-simulation of the
plant and controller FMUs against the closed-loop FMU.

Every metric is computed from the FMUs' outputs sampled every 1 ms on [0.5 s, end].
"""

import numpy as np
import pytest
from conftest import (CLOSED_LOOP, CONTROLLER, FLOWS, MEASURED, NOISE_AND_DELAY_OFF, PLANT, S1_TARGETS, Slave,
                      assert_physical, metrics, run_closed_loop)
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu

S2 = {"ctrl.traj.mode": 3}
S3 = {"plant.init.equilibrium": False, "ctrl.traj.amplitude[1]": 0.0, "ctrl.traj.amplitude[2]": 0.0}


@pytest.mark.parametrize("path", [CLOSED_LOOP, CONTROLLER, PLANT], ids=lambda p: p.stem)
def test_every_fmu_validates(path):
    assert validate_fmu(str(path)) == []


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


@pytest.mark.parametrize("law, full_dynamics", [(1, False), (2, True)],
                         ids=["sliding mode", "backstepping with the full model"])
def test_other_control_laws_meet_the_s1_noisy_angle_target_through_the_fmu(law, full_dynamics):
    """docs/model.md §4.1 through the closed-loop FMU's parameters: noisy S1 (the defaults) with ctrl.law and
    ctrl.model.full_dynamics set, against docs/model.md §5's angle target and the pressure range."""
    result = run_closed_loop(5.0, {"ctrl.law": law, "ctrl.model.full_dynamics": full_dynamics})
    angle, force, friction = metrics(result)
    print(f"S1, ctrl.law = {law}, full dynamics {full_dynamics}: angle {angle:.3e} rad, force {force:.3e} N, "
          f"friction {100 * friction:.2f} %")
    assert angle <= 2e-4
    assert_physical(result, slack_free_after=0.0)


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
    # The closed loop with the plant FMU's integrator (its default is one fixed step per
    # sample, whose own bound, 1e-7 rad, is tested natively): the same arithmetic.
    adaptive = dict(start_values, **{"plant.solver.fixed_step": False})
    closed = simulate_fmu(str(CLOSED_LOOP), stop_time=stop, output_interval=1e-3, start_values=adaptive,
                          output=["phi[1]", "phi[2]"])
    reference = np.column_stack([closed["phi[1]"][1:], closed["phi[2]"][1:]])
    assert np.allclose(closed["time"][1:], times)
    difference = np.max(np.abs(phis - reference))
    print(f"co-simulation vs closed-loop FMU ({start_values}): max |phi difference| = {difference:.3e} rad")
    # Same arithmetic up to the rounding of the master's times: 1e-15 rad measured.
    assert difference <= 1e-12
    # With its default fixed step, the closed loop stays within the fixed step's bound.
    default = simulate_fmu(str(CLOSED_LOOP), stop_time=stop, output_interval=1e-3, start_values=start_values,
                           output=["phi[1]", "phi[2]"])
    fixed = np.column_stack([default["phi[1]"][1:], default["phi[2]"][1:]])
    assert np.max(np.abs(fixed - reference)) <= 1e-7


