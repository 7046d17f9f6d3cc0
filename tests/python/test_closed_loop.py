"""Closed-loop and controller FMUs through fmpy: the reference scenarios of the specification
(section 5) with their accuracy targets, robustness to model errors, and co-simulation of the
plant and controller FMUs against the closed-loop FMU.

Every metric is computed from the FMUs' outputs sampled every 1 ms on [0.5 s, end].
"""

import numpy as np
import pytest
import re

from conftest import (CLOSED_LOOP, CONTROLLER, FLOWS, MEASURED, NOISE_AND_DELAY_OFF, PLANT, REPO_ROOT, S1_TARGETS,
                      Slave, assert_documented, assert_physical, assert_rounds_to, metrics, run_closed_loop)
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu

S2 = {"ctrl.traj.mode": 3}

# The README's table of the reference scenarios: its row for each case these tests measure.
README_ROW = {"noise off": "S1, noise and delay off", "noise on": "S1, noise and delay on (defaults)",
              "S2": "S2 waypoints",
              "model errors": "S1 with +10 % inertia and force-coefficient errors in `ctrl.model.*`"}


def assert_readme_row(case, angle, force, friction=None):
    """The README's figures of `case` are what this run measures (angle rad, force N, friction %)."""
    assert_documented("README.md", README_ROW[case], 1, angle)
    assert_documented("README.md", README_ROW[case], 2, force)
    if friction is not None:
        assert_documented("README.md", README_ROW[case], 3, 100 * friction)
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
    assert_readme_row(case, angle, force, friction)
    # docs/model.md §5 puts the same figures beside the targets.
    column = {"noise off": 2, "noise on": 4}[case]
    for row, value in [("angle error RMS, both axes", angle), ("muscle force error RMS (`F − F_des`)", force),
                       ("friction estimate error RMS / RMS true friction", 100 * friction)]:
        assert_documented("docs/model.md", row, column, value)
    if case == "noise on":
        # "Pressures stay within [1, 8] bar (S1: 3.3–5.3 bar)".
        pressures = np.concatenate([result[f"p[{i}]"] for i in (1, 2, 3)]) / 1e5
        low, high = re.search(r"\(S1: (\d\.\d)–(\d\.\d) bar\)", (REPO_ROOT / "README.md").read_text()).groups()
        assert_rounds_to(low, pressures.min(), "README.md, S1 pressure range")
        assert_rounds_to(high, pressures.max(), "README.md, S1 pressure range")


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
    assert_readme_row("S2", angle, force)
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
    assert_readme_row("model errors", angle, force, friction)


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


def closed_loop_angles(stop, start_values):
    result = simulate_fmu(str(CLOSED_LOOP), stop_time=stop, output_interval=1e-3, start_values=start_values,
                          output=["phi[1]", "phi[2]"])
    return result["time"][1:], np.column_stack([result["phi[1]"][1:], result["phi[2]"][1:]])


def test_plant_and_controller_fmus_reproduce_the_closed_loop():
    stop = 1.0
    with_defaults, with_adaptive = 0.0, 0.0
    for start_values in (NOISE_AND_DELAY_OFF, {"plant.noise.seed": 7}):
        times, phis = co_simulate(stop, start_values)
        # The closed loop with the plant FMU's integrator (adaptive Dormand-Prince): the same
        # arithmetic up to the rounding of the master's times.
        closed_times, adaptive = closed_loop_angles(stop, dict(start_values, **{"plant.solver.fixed_step": False}))
        assert np.allclose(closed_times, times)
        difference = np.max(np.abs(phis - adaptive))
        assert difference <= 1e-12
        # With its default one fixed Ralston step per sample: within the fixed step's own
        # bound (1e-7 rad, tested natively).
        _, fixed = closed_loop_angles(stop, start_values)
        default_difference = np.max(np.abs(phis - fixed))
        assert default_difference <= 1e-7
        print(f"co-simulation vs closed-loop FMU ({start_values}): max |phi difference| {default_difference:.3e} rad "
              f"with the defaults, {difference:.3e} rad with plant.solver.fixed_step = false")
        with_defaults, with_adaptive = max(with_defaults, default_difference), max(with_adaptive, difference)
    # The README and guide 2 state both figures.
    for document in ("README.md", "docs/guides.md"):
        text = " ".join((REPO_ROOT / document).read_text(encoding="utf-8").split())
        found = re.search(r"closed-loop FMU to (\S+) rad with its defaults.*? and to below (\S+) rad with "
                          r"`plant\.solver\.fixed_step = false`", text)
        assert found, f"{document} states no coupling figures"
        assert_rounds_to(found.group(1), with_defaults, f"{document}, plant + controller vs closed loop")
        assert with_adaptive < float(found.group(2)), (document, with_adaptive)
