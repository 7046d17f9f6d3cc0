"""The cross-check folders of `cargo xtask cross-check` (target/cross-check/fmus), checked with
fmpy's own cross-check tools:

* `fmpy.cross_check.validate_vendor_repo.validate_test_fmu` finds no problem in any folder
  (file sizes, the FMU's model description, its FMI version and interface, the options file,
  the CSVs' variable names and times);
* fmpy's simulation of each FMU, co-simulation and model exchange (fmpy's CVode at the options'
  relative tolerance), with the folder's inputs, passes `fmpy.cross_check.validate_result`
  against the folder's `_ref.csv`.

FMI 3.0 folders write an array's elements space-separated in one cell (fmpy's `write_csv`
format), which `fmpy.cross_check.validate_result` cannot read as it stands; the product's
`examples/cross_check_validate.py` (what `cargo xtask cross-check --validate FOLDER RESULT.csv`
runs) reads them into one column per element, and is what these tests check results with:

* fmpy's FMI 3 result as fmpy writes it, and flattened as `phi[1]`, `phi_1`, `phi.1`, passes
  the documented command; the same result perturbed fails it (exit status 1, the signal named);
  an unusable file is refused with its name and line (exit status 2).
"""
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.cross_check import validate_result
from fmpy.cross_check.validate_vendor_repo import validate_test_fmu
from fmpy.util import read_csv, read_ref_opt_file, write_csv

from conftest import REPO_ROOT

sys.path.insert(0, str(REPO_ROOT / "examples"))
import cross_check_validate  # noqa: E402

BASE = REPO_ROOT / "target" / "cross-check" / "fmus"
MODELS = ("PneumaticRobotPlant", "PneumaticRobotController", "PneumaticRobot")
FOLDERS = [
    (version, interface, platform, model)
    for version, platform in (("2.0", "linux64"), ("3.0", "x86_64-linux"))
    for interface in ("cs", "me")
    for model in MODELS
]


def folder(version, interface, platform, model):
    versions = sorted((BASE / version / interface / platform / "PneumaticRobot").glob("*"))
    if not versions:
        pytest.fail(f"no cross-check folders under {BASE}: run `cargo xtask cross-check`", pytrace=False)
    return versions[-1] / model


def simulate(directory, model, interface):
    """fmpy's simulation of a folder's FMU with its inputs and options, recording the
    reference's variables (FMI 3 arrays as fmpy's array fields)."""
    options = read_ref_opt_file(str(directory / f"{model}_ref.opt"))
    reference = read_csv(str(directory / f"{model}_ref.csv"))
    inputs = directory / f"{model}_in.csv"
    # fmpy's read_csv gives an FMI 3 array cell as an array field: the input form fmpy takes.
    return simulate_fmu(
        str(directory / f"{model}.fmu"),
        fmi_type="CoSimulation" if interface == "cs" else "ModelExchange",
        start_time=options["StartTime"],
        stop_time=options["StopTime"],
        output_interval=options["StepSize"],
        relative_tolerance=options["RelTol"],
        input=read_csv(str(inputs)) if inputs.is_file() else None,
        output=list(reference.dtype.names[1:]),
    )


@pytest.mark.parametrize("version, interface, platform, model", FOLDERS)
def test_folder_passes_fmpys_validator_and_fmpys_simulation_matches_the_reference(version, interface, platform,
                                                                                  model):
    directory = folder(version, interface, platform, model)
    assert directory.is_dir(), directory
    assert validate_test_fmu(str(directory)) == []
    for required in (f"{model}.fmu", f"{model}_ref.csv", f"{model}_ref.opt", "ReadMe.md"):
        assert (directory / required).is_file(), required
    # The plant and the controller are run with inputs, the closed loop without.
    assert (directory / f"{model}_in.csv").is_file() == (model != "PneumaticRobot")

    result = simulate(directory, model, interface)
    problem = cross_check_validate.check(directory, result)
    assert problem is None, problem
    reference = cross_check_validate.read_table(directory / f"{model}_ref.csv")
    # Not a vacuous pass: every reference signal is in the result and moves during the run
    # (the reference is not a constant that any result near it would match).
    moving = [n for n in reference.dtype.names[1:] if np.ptp(reference[n]) > 0]
    assert len(moving) >= 3, reference.dtype.names


def test_a_result_off_the_reference_fails_the_same_check():
    """The check has teeth on these signals: the plant's reference with phi[1] scaled by 1.3
    (its peak off by 30 %) and with phi[2] delayed by 50 ms each fail validate_result."""
    directory = folder("2.0", "cs", "linux64", "PneumaticRobotPlant")
    reference = read_csv(str(directory / "PneumaticRobotPlant_ref.csv"))
    options = read_ref_opt_file(str(directory / "PneumaticRobotPlant_ref.opt"))
    assert validate_result(reference.copy(), reference, options["StartTime"], options["StopTime"]) is None
    scaled = reference.copy()
    scaled["phi[1]"] *= 1.3
    assert "phi[1]" in validate_result(scaled, reference, options["StartTime"], options["StopTime"])
    delayed = reference.copy()
    shift = int(round(0.05 / options["StepSize"]))
    delayed["phi[2]"][shift:] = reference["phi[2]"][:-shift]
    assert "phi[2]" in validate_result(delayed, reference, options["StartTime"], options["StopTime"])


FMI3_PLANT = ("3.0", "cs", "x86_64-linux", "PneumaticRobotPlant")


@pytest.fixture(scope="module")
def fmi3_plant_result():
    """(folder, fmpy's result of the FMI 3 plant folder's run: arrays as array fields)."""
    directory = folder(*FMI3_PLANT)
    return directory, simulate(directory, FMI3_PLANT[3], FMI3_PLANT[1])


def write_flattened(path, result, element_name):
    """`result` as a CSV with one column per array element, named by `element_name(name, i)`."""
    table = cross_check_validate.flattened(result)
    names = [re.sub(r"^(.+)\[(\d+)\]$", lambda m: element_name(m[1], int(m[2])), n) for n in table.dtype.names]
    rows = [",".join(repr(float(x)) for x in row) for row in table.tolist()]
    Path(path).write_text("\n".join([",".join(names)] + rows) + "\n")


def validate_command(*args):
    """`cargo xtask cross-check --validate ARGS`, as the docs give it."""
    return subprocess.run([os.environ.get("CARGO", "cargo"), "xtask", "cross-check", "--validate", *map(str, args)],
                          cwd=REPO_ROOT, capture_output=True, text=True)


def test_fmi3_result_as_fmpy_writes_it_passes_the_documented_command(fmi3_plant_result, tmp_path):
    directory, result = fmi3_plant_result
    csv = tmp_path / "fmpy_result.csv"
    write_csv(str(csv), result)
    # fmpy writes the arrays as one cell each, which its own validator cannot read.
    assert csv.read_text().splitlines()[0].startswith('"time","phi","omega","p"'), csv.read_text()[:80]
    with pytest.raises(ValueError, match="too deep"):
        validate_result(read_csv(str(csv)), read_csv(str(directory / "PneumaticRobotPlant_ref.csv")), 0.0, 1.0)
    done = validate_command(directory, csv)
    assert done.returncode == 0, done.stderr
    # Every number of a reference row but the time is one signal checked.
    first_row = (directory / "PneumaticRobotPlant_ref.csv").read_text().splitlines()[1]
    signals = len(first_row.replace(",", " ").split()) - 1
    assert "PASS" in done.stdout and f"all {signals} signals" in done.stdout, done.stdout


@pytest.mark.parametrize("style, element_name", [
    ("brackets", lambda name, i: f"{name}[{i}]"),
    ("underscore", lambda name, i: f"{name}_{i}"),
    ("dot", lambda name, i: f"{name}.{i}"),
])
def test_flattened_fmi3_result_passes_and_a_perturbed_one_fails(fmi3_plant_result, tmp_path, style, element_name):
    directory, result = fmi3_plant_result
    good = tmp_path / f"{style}.csv"
    write_flattened(good, result, element_name)
    assert element_name("phi", 2) in good.read_text().splitlines()[0]
    assert cross_check_validate.check(directory, good) is None
    # The same result with phi1 30 % too large, and with p[3] raised by 20 % of its range
    # over the run (the band is 10 % of the range), fails, naming the signal.
    scaled = result.copy()
    scaled["phi"][:, 0] *= 1.3
    bad = tmp_path / f"{style}_scaled.csv"
    write_flattened(bad, scaled, element_name)
    assert 'variable "phi[1]"' in cross_check_validate.check(directory, bad)
    raised = result.copy()
    raised["p"][:, 2] += 0.2 * np.ptp(result["p"][:, 2])
    bad = tmp_path / f"{style}_raised.csv"
    write_flattened(bad, raised, element_name)
    assert 'variable "p[3]"' in cross_check_validate.check(directory, bad)


def test_a_wrong_result_fails_the_documented_command(fmi3_plant_result, tmp_path):
    directory, result = fmi3_plant_result
    scaled = result.copy()
    scaled["phi"][:, 1] *= 1.3
    csv = tmp_path / "phi2_scaled.csv"
    write_flattened(csv, scaled, lambda name, i: f"{name}_{i}")
    done = validate_command(directory, csv)
    assert done.returncode != 0
    assert "FAIL" in done.stderr and 'variable "phi[2]"' in done.stderr, done.stderr
    # A result without one of the reference's signals fails, naming it.
    missing = tmp_path / "no_omega.csv"
    write_csv(str(missing), result[["time", "phi", "p", "dX10", "dX11"]])
    assert 'Variable "omega[1]" is missing' in cross_check_validate.check(directory, missing)


def test_unusable_arguments_and_files_are_refused_by_name(fmi3_plant_result, tmp_path):
    directory, result = fmi3_plant_result
    csv = tmp_path / "broken.csv"
    write_csv(str(csv), result)
    lines = csv.read_text().splitlines()
    lines[4] = lines[4].replace(",", ",abc ", 1)
    csv.write_text("\n".join(lines) + "\n")
    script = [sys.executable, str(REPO_ROOT / "examples" / "cross_check_validate.py")]
    done = subprocess.run(script + [str(directory), str(csv)], capture_output=True, text=True)
    assert done.returncode == 2
    assert "broken.csv: line 5, column phi" in done.stderr, done.stderr
    done = validate_command(tmp_path / "no_such_folder", csv)
    assert done.returncode != 0
    assert "--validate FOLDER" in done.stderr and "no_such_folder" in done.stderr, done.stderr
    done = validate_command(directory, tmp_path / "missing.csv")
    assert done.returncode != 0
    assert "--validate RESULT.csv" in done.stderr and "missing.csv" in done.stderr, done.stderr
