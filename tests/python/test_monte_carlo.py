"""examples/monte_carlo.py end to end: a short Monte Carlo study on a 2-worker LocalCluster.

16 closed-loop runs of 1 s (statistics on [0.5 s, 1 s]) with the plant parameters perturbed
by 5 % relative sigma; the controller must stay within 1e-3 rad angle error RMS on every run.
"""

import csv
import importlib.util
import math
import sys
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = REPO_ROOT / "examples" / "monte_carlo.py"
CLOSED_LOOP = REPO_ROOT / "target" / "fmu" / "PneumaticRobot.fmu"
RUNS = 16


def load_example():
    """Import examples/monte_carlo.py as the module `monte_carlo` (examples/ is no package)."""
    spec = importlib.util.spec_from_file_location("monte_carlo", EXAMPLE)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    """Run the example once for all tests here; returns (returned rows, CSV rows, out dir)."""
    if not CLOSED_LOOP.is_file():
        pytest.fail(f"closed-loop FMU not found at {CLOSED_LOOP}: build it first with "
                    "`cargo xtask fmu`", pytrace=False)
    out = tmp_path_factory.mktemp("monte_carlo")
    rows = load_example().main(["--runs", str(RUNS), "--workers", "2", "--stop-time", "1.0",
                                "--sigma", "0.05", "--seed", "7", "--out", str(out),
                                "--fmu", str(CLOSED_LOOP)])
    with open(out / "monte_carlo.csv", newline="") as f:
        table = list(csv.DictReader(f))
    return rows, table, out


def test_one_row_per_run_in_run_order(study):
    rows, table, _ = study
    assert len(rows) == RUNS
    assert len(table) == RUNS
    assert [int(r["run"]) for r in table] == list(range(RUNS))


def test_every_run_succeeded_with_finite_values(study):
    _, table, _ = study
    for r in table:
        assert r["status"] == "ok", r
        values = {k: float(v) for k, v in r.items() if k != "status"}
        assert all(math.isfinite(v) for v in values.values()), r


def test_noise_seeds_are_distinct(study):
    _, table, _ = study
    assert len({int(r["noise_seed"]) for r in table}) == RUNS


def test_parameters_were_perturbed_and_stay_positive(study):
    _, table, _ = study
    for key in ("scale_inertia", "scale_muscle_a", "scale_muscle_b", "scale_friction"):
        scales = [float(r[key]) for r in table]
        assert min(scales) > 0.0
        assert len(set(scales)) == RUNS, key  # independent draws, not one shared factor


def test_angle_error_stays_small_at_5_percent_sigma(study):
    _, table, _ = study
    worst = max(float(r["angle_err_rms_rad"]) for r in table)
    assert worst < 1e-3, f"worst angle error RMS {worst:.3e} rad"
    for r in table:
        assert 1.0 <= float(r["p_min_bar"]) <= float(r["p_max_bar"]) <= 8.0, r


def test_histogram_png_is_written(study):
    _, _, out = study
    png = out / "monte_carlo.png"
    assert png.is_file() and png.stat().st_size > 1000
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
