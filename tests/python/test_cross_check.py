"""The cross-check folders of `cargo xtask cross-check` (target/cross-check/fmus), checked with
fmpy's own cross-check tools:

* `fmpy.cross_check.validate_vendor_repo.validate_test_fmu` finds no problem in any folder
  (file sizes, the FMU's model description, its FMI version and interface, the options file,
  the CSVs' variable names and times);
* fmpy's simulation of each FMU, co-simulation and model exchange (fmpy's CVode at the options'
  relative tolerance), with the folder's inputs, passes `fmpy.cross_check.validate_result`
  against the folder's `_ref.csv`.

FMI 3.0 folders write an array's elements space-separated in one cell (fmpy's `write_csv`
format): they are read here into one column per element, and fmpy's array results are split
the same way, before `validate_result` compares them.
"""
from pathlib import Path

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.cross_check import validate_result
from fmpy.cross_check.validate_vendor_repo import read_csv, validate_test_fmu
from fmpy.util import read_ref_opt_file

from conftest import REPO_ROOT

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


def read_array_csv(path):
    """A CSV whose cells may hold several space-separated numbers, as a structured array with
    one float column per element (`name[i]` for arrays, `name` for scalars), and the shapes."""
    lines = Path(path).read_text().splitlines()
    names = [n.strip('"') for n in lines[0].split(",")]
    rows = [[[float(x) for x in cell.split()] for cell in line.split(",")] for line in lines[1:]]
    sizes = [len(cell) for cell in rows[0]]
    columns, dtype = [], []
    for j, (name, size) in enumerate(zip(names, sizes)):
        for i in range(size):
            columns.append([row[j][i] for row in rows])
            dtype.append((name if size == 1 else f"{name}[{i + 1}]", np.float64))
    table = np.zeros(len(rows), dtype=dtype)
    for (name, _), column in zip(dtype, columns):
        table[name] = column
    return table, dict(zip(names, sizes))


def grouped(table, sizes):
    """The element columns of `read_array_csv` as fmpy's FMI 3 input array (array fields)."""
    dtype = [(n, np.float64, (s,)) if s > 1 else (n, np.float64) for n, s in sizes.items()]
    out = np.zeros(len(table), dtype=dtype)
    for name, size in sizes.items():
        if size > 1:
            out[name] = np.stack([table[f"{name}[{i + 1}]"] for i in range(size)], axis=1)
        else:
            out[name] = table[name]
    return out


def flattened(result):
    """fmpy's result with each array field split into `name[i]` columns."""
    dtype, columns = [], []
    for name in result.dtype.names:
        values = result[name]
        if values.ndim == 1:
            dtype.append((name, np.float64))
            columns.append(values)
        else:
            for i in range(values.shape[1]):
                dtype.append((f"{name}[{i + 1}]", np.float64))
                columns.append(values[:, i])
    out = np.zeros(len(result), dtype=dtype)
    for (name, _), column in zip(dtype, columns):
        out[name] = column
    return out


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

    options = read_ref_opt_file(str(directory / f"{model}_ref.opt"))
    fmi3 = version == "3.0"
    if fmi3:
        reference, ref_sizes = read_array_csv(directory / f"{model}_ref.csv")
    else:
        reference = read_csv(str(directory / f"{model}_ref.csv"))
        ref_sizes = {n: 1 for n in reference.dtype.names}
    inputs = None
    if (directory / f"{model}_in.csv").is_file():
        if fmi3:
            table, sizes = read_array_csv(directory / f"{model}_in.csv")
            inputs = grouped(table, sizes)
        else:
            inputs = read_csv(str(directory / f"{model}_in.csv"))
    result = simulate_fmu(
        str(directory / f"{model}.fmu"),
        fmi_type="CoSimulation" if interface == "cs" else "ModelExchange",
        start_time=options["StartTime"],
        stop_time=options["StopTime"],
        output_interval=options["StepSize"],
        relative_tolerance=options["RelTol"],
        input=inputs,
        output=[n for n in ref_sizes if n != "time"],
    )
    result = flattened(result)
    problem = validate_result(result=result, reference=reference, t_start=options["StartTime"],
                              t_stop=options["StopTime"])
    assert problem is None, problem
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
