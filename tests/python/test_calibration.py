"""`cargo xtask calibrate` on a recording it did not make: fmpy runs the plant FMU with the
parameters moved from their defaults and flows designed here, writes its result CSV, and the
calibration has to find the moved parameters from it (the truth is what this test set).

The calibration runs as the user runs it, `cargo xtask calibrate` (the xtask that runs the
tests is already built; its heavy crates are optimised in the dev profile too).
"""

import json
import os
import re
import subprocess

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.util import write_csv

from conftest import REPO_ROOT

# The plant FMU's defaults (README's parameter table): plate inertias, mass and centre of
# mass, friction, zero-gauge volume, the valve's limit.
DEFAULTS = {"plant.I1": 5.6326e-4, "plant.I2": 5.6326e-4, "plant.d_c": 0.01, "plant.friction.b": 0.1,
            "plant.friction.tau_R": 0.0015, "plant.volume.bV0": 2.457e-5}
MOVED = {"plant.I1": 1.25, "plant.I2": 0.8, "plant.d_c": 1.3, "plant.friction.b": 0.75,
         "plant.friction.tau_R": 1.3, "plant.volume.bV0": 1.15}
# The tolerances (the plate's mass is not calibrated, so d_c carries m*d_c's 5 %).
TOLERANCE = {"plant.I1": 0.02, "plant.I2": 0.02, "plant.d_c": 0.05, "plant.friction.b": 0.05,
             "plant.friction.tau_R": 0.10, "plant.volume.bV0": 0.02}
MDOT_MAX = 0.0147
STEP = 1e-3
DURATION = 20.0
OUTPUTS = ["dX10_meas", "dX11_meas", "p_meas[1]", "p_meas[2]", "p_meas[3]", "mdot[1]", "mdot[2]", "mdot[3]",
           "phi[1]", "phi[2]"]


def excitation_flows():
    """Sines of 0.3 to 3.3 Hz per muscle with their own phases, the flow amplitude growing with the
    frequency (about 0.5 bar per component in a 30 cm3 muscle), a 0.1 Hz sine of 1 bar common to
    the three (soft muscles at low pressure let gravity and Coulomb friction show), and every 0.8 s
    a one-step pulse of twice the valve's limit into or out of one muscle, undone 50 ms later."""
    t = np.arange(0.0, DURATION + STEP / 2, STEP)
    rng = np.random.default_rng(7)
    capacity = 30e-6 / (1.26 * 287.0 * 294.0)
    w = 2 * np.pi * 0.1
    mdot = np.repeat((-1e5 * w * capacity * np.cos(w * t))[:, None], 3, axis=1)
    for f in (0.3, 0.9, 1.9, 3.3):
        amplitude = 0.5e5 * 2 * np.pi * f * capacity
        mdot += amplitude * np.sin(2 * np.pi * f * t[:, None] + rng.uniform(0, 2 * np.pi, 3))
    period, back = round(0.8 / STEP), round(0.05 / STEP)
    for n, k in enumerate(range(period, len(t) - back, period)):
        sign = 1.0 if (n // 3) % 2 == 0 else -1.0
        mdot[k, n % 3] = sign * 2 * MDOT_MAX
        mdot[k + back, n % 3] = -sign * 2 * MDOT_MAX
    signal = np.zeros(len(t), dtype=[("time", np.float64)] + [(f"mdot[{i}]", np.float64) for i in (1, 2, 3)])
    signal["time"] = t
    for i in range(3):
        signal[f"mdot[{i + 1}]"] = mdot[:, i]
    return signal


def calibrate(*args):
    return subprocess.run(["cargo", "xtask", "calibrate", *args],
                          cwd=REPO_ROOT, capture_output=True, text=True, timeout=900,
                          env={**os.environ, "CARGO_TERM_COLOR": "never"})


def calibrate_and_compare(path, out, truth, *options, plots=False):
    """`cargo xtask calibrate` on the recording at `path` into `out`, which has to succeed and find
    every parameter of `truth` within its TOLERANCE: its stdout and the start values it wrote."""
    run = calibrate(str(path), "--out", str(out), *options, *([] if plots else ["--no-plots"]))
    assert run.returncode == 0, run.stderr[-3000:]
    values = json.loads((out / "start_values.json").read_text())
    for name, expected in truth.items():
        error = values[name] / expected - 1.0
        assert abs(error) <= TOLERANCE[name], f"{name}: {values[name]:.5e} against {expected:.5e} ({100 * error:+.2f} %)"
    return run.stdout, values


def files_the_guide_lists():
    """The files of the output table in docs/calibration.md (`name` in its first column)."""
    guide = (REPO_ROOT / "docs" / "calibration.md").read_text()
    table = guide[guide.index("| file | content |"):].split("\n\n")[0]
    names = []
    for row in table.splitlines()[2:]:
        names += re.findall(r"`([^`]+\.(?:json|csv|png|md))`", row.split("|")[1])
    return names


@pytest.fixture(scope="module")
def recording(plant_unzipdir, plant_model_description, tmp_path_factory):
    truth = {name: DEFAULTS[name] * factor for name, factor in MOVED.items()}
    result = simulate_fmu(str(plant_unzipdir), model_description=plant_model_description, stop_time=DURATION,
                          step_size=STEP, output_interval=STEP, start_values=truth, input=excitation_flows(),
                          output=OUTPUTS, fmi_type="CoSimulation")
    path = tmp_path_factory.mktemp("calibration") / "recording.csv"
    write_csv(str(path), result)
    return path, truth, result


def test_the_calibration_finds_the_moved_parameters_of_an_fmpy_recording(recording, tmp_path):
    path, truth, result = recording
    # The plant stayed inside its end stops and the valve saturated (the pulses).
    assert np.abs(result["phi[1]"]).max() < 0.3 and np.abs(result["phi[2]"]).max() < 0.3
    out = tmp_path / "out"
    stdout, values = calibrate_and_compare(path, out, truth, plots=True)
    assert "groups fitted: inertia, friction, volume, valve" in stdout, stdout
    assert "the whole plant driven by the recorded flows" in stdout, stdout
    # The valve's limit was not moved; the pulses show it.
    assert abs(values["plant.valve.mdot_max"] / MDOT_MAX - 1.0) < 0.01, values["plant.valve.mdot_max"]
    # The controller's model gets what it has (inertia, centre of mass, volume), not friction.
    assert values["ctrl.model.I1"] == values["plant.I1"] and "ctrl.model.friction.b" not in values
    # The re-simulated potentiometer lengths are within 1.2 times the sensor noise (1e-5 m, the
    # plant FMU's default plant.noise.sigma_X).
    traces = np.genfromtxt(out / "traces.csv", delimiter=",", names=True)
    for sensor in ("dX10", "dX11"):
        residual = traces[f"{sensor}_calibrated"] - traces[f"{sensor}_recorded"]
        assert np.sqrt(np.mean(residual ** 2)) <= 1.2e-5, sensor
    # Every file the guide lists is there, and the zoom is not the whole run again.
    listed = files_the_guide_lists()
    assert {"start_values.json", "traces.png", "traces_zoom.png", "residuals.png"} <= set(listed), listed
    for name in listed:
        assert (out / name).is_file(), f"{name} listed in docs/calibration.md but not written"
    import matplotlib.image
    whole, zoom = (matplotlib.image.imread(out / name) for name in ("traces.png", "traces_zoom.png"))
    assert whole.shape != zoom.shape or np.abs(whole - zoom).max() > 0.1


def lab_log(result, path, length_unit_factor=1e3):
    """The recording as a lab logs it: its own names, time in ms, lengths in mm (times
    `length_unit_factor`), pressures in bar."""
    names = {"time": ("t", 1e3), "dX10_meas": ("pot_x", length_unit_factor), "dX11_meas": ("pot_y", length_unit_factor),
             "p_meas[1]": ("P1", 1e-5), "p_meas[2]": ("P2", 1e-5), "p_meas[3]": ("P3", 1e-5),
             "mdot[1]": ("Q1", 1.0), "mdot[2]": ("Q2", 1.0), "mdot[3]": ("Q3", 1.0)}
    columns = [(log, result[name] * factor) for name, (log, factor) in names.items()]
    np.savetxt(path, np.column_stack([c for _, c in columns]), delimiter=",", header=",".join(n for n, _ in columns),
               comments="", fmt="%.10g")


LAB_MAPPING = ["--time", "t:ms", "--column", "dX10_meas=pot_x:mm", "--column", "dX11_meas=pot_y:mm",
               "--column", "p_meas[1]=P1:bar", "--column", "p_meas[2]=P2:bar", "--column", "p_meas[3]=P3:bar",
               "--column", "mdot[1]=Q1", "--column", "mdot[2]=Q2", "--column", "mdot[3]=Q3"]


def test_a_log_with_its_own_names_in_bar_mm_and_ms_calibrates_as_the_recording(recording, tmp_path):
    _, truth, result = recording
    path = tmp_path / "lab.csv"
    lab_log(result, path)
    stdout, _ = calibrate_and_compare(path, tmp_path / "out", truth, *LAB_MAPPING)
    # The report echoes the mapping and the ranges it read.
    assert 'dX10_meas <- column "pot_x" in mm' in stdout and 'p_meas[1] <- column "P1" in bar' in stdout, stdout
    assert 'time <- column "t" in ms: 0.000000e0 .. 2.000000e4, read as 0.000000e0 .. 2.000000e1 s' in stdout, stdout


def test_a_length_in_the_wrong_unit_ends_in_an_error_without_start_values(recording, tmp_path):
    # Millimetres declared as centimetres: ten times the lengths.
    _, _, result = recording
    path = tmp_path / "lab.csv"
    lab_log(result, path)
    wrong = [a.replace(":mm", ":cm") for a in LAB_MAPPING]
    out = tmp_path / "out"
    run = calibrate(str(path), "--out", str(out), "--no-plots", *wrong)
    assert run.returncode != 0
    assert not (out / "start_values.json").exists()
    assert "units" in run.stderr and ("no pose" in run.stderr or "poor fit" in run.stderr), run.stderr[-3000:]


def test_lengths_off_by_a_factor_end_in_the_poor_fit_error_unless_accepted(recording, tmp_path):
    # The lengths logged at twice their size (a wrong lever or unit that still gives poses the
    # plate can reach): the fit cannot reproduce them.
    _, _, result = recording
    path = tmp_path / "lab.csv"
    lab_log(result, path, length_unit_factor=2e3)
    out = tmp_path / "out"
    run = calibrate(str(path), "--out", str(out), "--no-plots", "--fit", "inertia,friction", *LAB_MAPPING)
    assert run.returncode != 0
    assert not (out / "start_values.json").exists()
    assert re.search(r"dX1[01]_meas: the calibrated residual is [0-9.]+ times the noise level", run.stderr), run.stderr[-3000:]
    for cause in ("sampled slower", "wrong units", "gauge", "delay", "dynamics the model does not have"):
        assert cause in run.stderr, cause
    assert (out / "report.md").is_file() and "POOR FIT" in (out / "report.md").read_text()
    accepted = calibrate(str(path), "--out", str(out), "--no-plots", "--fit", "inertia,friction", "--accept-poor-fit",
                         *LAB_MAPPING)
    assert accepted.returncode == 0, accepted.stderr[-3000:]
    values = json.loads((out / "start_values.json").read_text())
    assert "dX10_meas" in values["calibration.poor_fit"]
    assert "--accept-poor-fit: start_values.json written all the same" in (out / "report.md").read_text()


def test_a_recording_without_flows_calibrates_the_mechanics_from_the_pressures(recording, tmp_path):
    path, truth, result = recording
    names = [n for n in result.dtype.names if not n.startswith("mdot")]
    no_flows = tmp_path / "no_flows.csv"
    write_csv(str(no_flows), result[names])
    # The inertias and the viscous friction; the small torques (m*d_c, tau_R) are fitted but not
    # written, the volume law needs the flows.
    mechanics = {name: truth[name] for name in ("plant.I1", "plant.I2", "plant.friction.b")}
    stdout, values = calibrate_and_compare(no_flows, tmp_path / "out", mechanics)
    assert "groups fitted: inertia, friction\n" in stdout, stdout
    assert "group volume left at its start values: needs the commanded flows" in stdout, stdout
    assert "the plate driven by the recorded pressures, because the recording has no flow columns" in stdout, stdout
    assert "not written: m*d_c" in stdout and "not written: friction.tau_R" in stdout, stdout
    for absent in ("plant.volume.bV0", "plant.d_c", "plant.friction.tau_R"):
        assert absent not in values, absent


def test_an_experiment_or_study_with_a_recording_is_an_error(tmp_path):
    for task in ("--experiment", "--study"):
        run = calibrate("my_run.csv", task, "--out", str(tmp_path / "out"))
        assert run.returncode != 0 and f"{task} takes no recording" in run.stderr and "my_run.csv" in run.stderr, run.stderr
        assert not (tmp_path / "out").exists()


def test_a_group_the_recording_cannot_determine_is_refused_with_the_reason(tmp_path):
    # The plant at rest with its inputs at 0: nothing moves, nothing reverses.
    result = simulate_fmu(str(REPO_ROOT / "target" / "fmu" / "PneumaticRobotPlant.fmu"), stop_time=3.0,
                          output_interval=STEP, output=OUTPUTS)
    path = tmp_path / "at_rest.csv"
    write_csv(str(path), result)
    run = calibrate(str(path), "--fit", "friction", "--out", str(tmp_path / "out"), "--no-plots")
    assert run.returncode != 0
    assert "friction: the recording never reverses axis 1" in run.stderr, run.stderr[-2000:]


MULTISINE = {"ctrl.traj.mode": 2, "ctrl.traj.ms1.A[1]": 0.1, "ctrl.traj.ms1.A[2]": 0.06, "ctrl.traj.ms1.A[3]": 0.03,
             "ctrl.traj.ms1.f[1]": 0.4, "ctrl.traj.ms1.f[2]": 1.1, "ctrl.traj.ms1.f[3]": 2.3,
             "ctrl.traj.ms2.A[1]": 0.08, "ctrl.traj.ms2.A[2]": 0.05, "ctrl.traj.ms2.A[3]": 0.03,
             "ctrl.traj.ms2.f[1]": 0.5, "ctrl.traj.ms2.f[2]": 1.3, "ctrl.traj.ms2.f[3]": 2.9}


def closed_loop_recording(tmp_path, output_interval):
    """10 s of the closed-loop FMU with the plant moved by MOVED, following MULTISINE, recorded by
    fmpy every `output_interval` s (the controller commands every 0.1 ms): the CSV and the truth."""
    truth = {name: DEFAULTS[name] * factor for name, factor in MOVED.items()}
    result = simulate_fmu(str(REPO_ROOT / "target" / "fmu" / "PneumaticRobot.fmu"), stop_time=10.0, step_size=1e-4,
                          output_interval=output_interval, start_values={**MULTISINE, **truth}, output=OUTPUTS)
    path = tmp_path / "closed_loop.csv"
    write_csv(str(path), result)
    return path, truth


def test_a_recording_of_the_closed_loop_fmu_calibrates_too(tmp_path):
    """The closed-loop FMU following the excitation of `cargo xtask calibrate --experiment` (its
    multi-sine, set here by name), recorded by fmpy at every controller sample: the flows are the
    controller's commands, computed from the noisy measurements."""
    path, truth = closed_loop_recording(tmp_path, 1e-4)
    stdout, _ = calibrate_and_compare(path, tmp_path / "out", truth)
    # The controller keeps the flows well inside the valve's limit: no valve group.
    assert "group valve left at its start values" in stdout, stdout


def test_the_closed_loop_fmu_recorded_at_1_ms_is_refused_with_the_reason(tmp_path):
    """fmpy's usual 1 ms output interval while the controller commands every 0.1 ms: each row holds
    one of ten flow samples. The calibration detects it and, the closed loop moving the plate too
    gently for the pressure-driven mechanics, refuses every group with its reason: no start values."""
    path, _ = closed_loop_recording(tmp_path, 1e-3)
    out = tmp_path / "out"
    run = calibrate(str(path), "--out", str(out), "--no-plots")
    assert run.returncode != 0
    assert not (out / "start_values.json").exists()
    for needle in ("the flows are sampled slower than they change", "inertia: driven by the measured pressures",
                   "volume: with the flows sampled slower", "valve: the recording never saturates the valve"):
        assert needle in run.stderr, (needle, run.stderr[-3000:])
