"""Monte Carlo robustness study of the closed-loop FMU target/fmu/PneumaticRobot.fmu on Dask.

Scenario S1 (the FMU defaults: phi1_d = 0.2 sin(2 pi t), phi2_d = 0.15 cos(2 pi t), sensor
noise and delay on, Kalman friction observer on) is simulated N times with perturbed *plant*
parameters while the controller keeps its nominal model (`ctrl.model.*`), so the spread of the
results shows how robust the controller is to model errors. Each run draws, from one seeded
numpy Generator, four independent scale factors ~ Normal(1, sigma), clipped to stay positive:

* inertia:  plant.I1, plant.I2, plant.I3
* muscle a: plant.muscle.a0 .. a3   (f1, the effective-area polynomial of the force law)
* muscle b: plant.muscle.b0 .. b3   (f2, the elastic polynomial of the force law)
* friction: plant.friction.b, plant.friction.tau_R

and its own sensor-noise seed (plant.noise.seed, distinct across runs). The nominal values are
the start values in the FMU's modelDescription.xml. `--law` selects the control law of every
run (ctrl.law: 0 flatness, the paper's and the default; 1 sliding mode; 2 backstepping) and
`--full-dynamics` sets ctrl.model.full_dynamics (the pose-dependent mass matrix, Coriolis and
gravity terms in the angle law and the Kalman filter); both are written to the CSV's columns.

The runs go to a Dask cluster: a LocalCluster (--workers processes, one thread each) or an
existing one (--scheduler tcp://host:port). The FMU archive is sent to the cluster once; a
worker plugin extracts it once per worker into the worker's scratch directory and parses its
model description, and every task on that worker reuses both. The workers need neither a
shared file system nor this repository.

For every run it evaluates t >= 0.5 s of the 1 ms output samples: angle error RMS (both axes
pooled, rad), max |angle error| (rad), force error RMS (three muscles pooled, N), the friction
estimate error RMS(tau_f_est - tau_f) / RMS(tau_f), and the min/max absolute pressure (bar).
It writes <out>/monte_carlo.csv (one row per run: draws, noise seed, statistics, status) and
<out>/monte_carlo.png (histograms of the angle and force error RMS with the S1 targets
2e-4 rad and 0.25 N), and prints the mean, median and 95th percentile of the angle error RMS.
A run whose simulation fails is kept as a row with status "failed: ..." and NaN statistics.

Run from the repository root with the test venv (see tests/python/requirements.txt):

    python examples/monte_carlo.py                       # 64 runs, 2 local workers, 5 % sigma
    python examples/monte_carlo.py --runs 256 --workers 8 --sigma 0.1
    python examples/monte_carlo.py --law 1 --full-dynamics   # sliding mode, full model
    python examples/monte_carlo.py --scheduler tcp://10.0.0.5:8786 --runs 1000
"""
import argparse
import csv
import hashlib
import math
import shutil
import sys
import tempfile
from contextlib import contextmanager
from pathlib import Path

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402
import fmpy  # noqa: E402
from distributed import Client, LocalCluster, WorkerPlugin, get_worker  # noqa: E402
from distributed.diagnostics.progressbar import progress  # noqa: E402
from fmpy import read_model_description, simulate_fmu  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_FMU = ROOT / "target" / "fmu" / "PneumaticRobot.fmu"
DEFAULT_OUT = ROOT / "results" / "monte_carlo"
CSV_NAME = "monte_carlo.csv"
PNG_NAME = "monte_carlo.png"

OUTPUT_INTERVAL = 1e-3  # s
EVAL_START = 0.5  # s, start of the window of the statistics
TARGET_ANGLE_RMS = 2e-4  # rad, S1 target (noise and delay on)
TARGET_FORCE_RMS = 0.25  # N, S1 target (noise and delay on)
MIN_SCALE = 0.05  # scale factors are clipped to [MIN_SCALE, inf) so parameters stay positive
MAX_SEED = 2**31 - 1  # plant.noise.seed is an FMI Integer (int32)

AXES = (1, 2)
MUSCLES = (1, 2, 3)
SIGNALS = (
    [f"{name}[{j}]" for name in ("phi", "phi_des", "tau_f", "tau_f_est") for j in AXES]
    + [f"{name}[{i}]" for name in ("F", "F_des", "p") for i in MUSCLES]
)
SEED_VARIABLE = "plant.noise.seed"
LAW_VARIABLE = "ctrl.law"
FULL_DYNAMICS_VARIABLE = "ctrl.model.full_dynamics"
LAWS = {0: "flatness", 1: "sliding mode", 2: "backstepping"}
# scale factor -> the plant parameters it multiplies
PERTURBED = {
    "scale_inertia": ("plant.I1", "plant.I2", "plant.I3"),
    "scale_muscle_a": tuple(f"plant.muscle.a{k}" for k in range(4)),
    "scale_muscle_b": tuple(f"plant.muscle.b{k}" for k in range(4)),
    "scale_friction": ("plant.friction.b", "plant.friction.tau_R"),
}
STATS = ("angle_err_rms_rad", "angle_err_max_rad", "force_err_rms_N", "friction_ratio",
         "p_min_bar", "p_max_bar")
COLUMNS = ("run", "law", "full_dynamics", "noise_seed", *PERTURBED, *STATS, "status")


# --- parameters ------------------------------------------------------------------------------

def nominal_parameters(fmu_path):
    """Start values of the perturbed plant parameters, read from the FMU's model description."""
    wanted = {name for names in PERTURBED.values() for name in names}
    found = {v.name: float(v.start) for v in read_model_description(str(fmu_path)).modelVariables
             if v.name in wanted}
    missing = sorted(wanted - set(found))
    if missing:
        raise SystemExit(f"{fmu_path} has no start value for {', '.join(missing)}")
    return found


def draw_runs(runs, sigma, seed, law=0, full_dynamics=False):
    """One dict per run: run index, control law, a distinct noise seed and the scale factors
    of PERTURBED. The draws depend on `seed` alone, so studies of different laws with the same
    seed see the same plants and noise."""
    rng = np.random.default_rng(seed)
    scales = np.clip(1.0 + sigma * rng.standard_normal((runs, len(PERTURBED))), MIN_SCALE, None)
    noise_seeds = rng.choice(MAX_SEED, size=runs, replace=False) + 1  # distinct, in [1, MAX_SEED]
    return [{"run": k, "law": int(law), "full_dynamics": int(bool(full_dynamics)),
             "noise_seed": int(noise_seeds[k]),
             **{name: float(s) for name, s in zip(PERTURBED, scales[k])}}
            for k in range(runs)]


def start_values(draw, nominal):
    """FMU start values of one run: the scaled plant parameters, the run's noise seed and its
    control law (ctrl.law and ctrl.model.full_dynamics only where they differ from the FMU's
    defaults, so the study also runs on an FMU that predates them)."""
    values = {SEED_VARIABLE: draw["noise_seed"]}
    if draw.get("law", 0) != 0:
        values[LAW_VARIABLE] = draw["law"]
    if draw.get("full_dynamics", False):
        values[FULL_DYNAMICS_VARIABLE] = True
    for scale, names in PERTURBED.items():
        values.update({name: nominal[name] * draw[scale] for name in names})
    return values


# --- per-run statistics ----------------------------------------------------------------------

def rms(x):
    return float(np.sqrt(np.mean(np.square(x))))


def pooled(result, name, indices):
    return np.concatenate([result[f"{name}[{k}]"] for k in indices])


def run_statistics(result, t_from=EVAL_START):
    """The statistics STATS of one simulation result on t >= t_from."""
    win = result[result["time"] >= t_from - 1e-9]
    angle_err = pooled(win, "phi", AXES) - pooled(win, "phi_des", AXES)
    force_err = pooled(win, "F", MUSCLES) - pooled(win, "F_des", MUSCLES)
    tau_f = pooled(win, "tau_f", AXES)
    pressure_bar = pooled(win, "p", MUSCLES) / 1e5
    return {
        "angle_err_rms_rad": rms(angle_err),
        "angle_err_max_rad": float(np.max(np.abs(angle_err))),
        "force_err_rms_N": rms(force_err),
        "friction_ratio": rms(pooled(win, "tau_f_est", AXES) - tau_f) / rms(tau_f),
        "p_min_bar": float(pressure_bar.min()),
        "p_max_bar": float(pressure_bar.max()),
    }


# --- what runs on the workers ----------------------------------------------------------------

class ExtractedFMU(WorkerPlugin):
    """Worker plugin: extracts the FMU archive (sent as bytes) once per worker and keeps the
    unzipped directory and its parsed model description for the tasks on that worker."""

    def __init__(self, fmu_bytes):
        self.fmu_bytes = fmu_bytes
        self.unzipdir = None
        self.model_description = None

    def setup(self, worker):
        self.unzipdir = tempfile.mkdtemp(prefix="fmu-", dir=worker.local_directory)
        archive = Path(self.unzipdir) / "model.fmu"
        archive.write_bytes(self.fmu_bytes)
        fmpy.extract(str(archive), unzipdir=self.unzipdir)
        archive.unlink()
        self.model_description = read_model_description(self.unzipdir)

    def teardown(self, worker):
        if self.unzipdir:
            shutil.rmtree(self.unzipdir, ignore_errors=True)


def simulate_run(draw, plugin_name, nominal, stop_time):
    """Task: one closed-loop simulation of `draw`; returns the draw with its statistics."""
    fmu = get_worker().plugins[plugin_name]
    row = dict(draw, **{name: math.nan for name in STATS}, status="ok")
    try:
        result = simulate_fmu(fmu.unzipdir, model_description=fmu.model_description,
                              stop_time=stop_time, output_interval=OUTPUT_INTERVAL,
                              start_values=start_values(draw, nominal), output=SIGNALS)
        row.update(run_statistics(result))
    except Exception as error:  # a failing run is a result of the study, not a crash of it
        row["status"] = f"failed: {type(error).__name__}: {error}".replace("\n", " ")
    return row


# --- the cluster -----------------------------------------------------------------------------

@contextmanager
def dask_client(scheduler, workers):
    """A Client of the cluster at `scheduler`, or of a new LocalCluster of `workers` processes."""
    if scheduler:
        with Client(scheduler) as client:
            yield client
    else:
        with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                          dashboard_address=None) as cluster, Client(cluster) as client:
            yield client


def run_on_cluster(client, fmu_path, draws, nominal, stop_time):
    """Simulate all draws on the cluster with a progress bar; rows are returned in run order."""
    if __name__ != "__main__":
        # Imported (e.g. by the tests): the workers must be able to import this module too.
        client.upload_file(__file__)
    fmu_bytes = Path(fmu_path).read_bytes()
    plugin_name = f"extracted-fmu-{hashlib.sha256(fmu_bytes).hexdigest()[:16]}"
    client.register_plugin(ExtractedFMU(fmu_bytes), name=plugin_name)
    try:
        futures = client.map(simulate_run, draws, plugin_name=plugin_name, nominal=nominal,
                             stop_time=stop_time, pure=False)
        progress(futures)
        if not sys.stdout.isatty():
            print()  # the bar only clears its line on a terminal
        rows = client.gather(futures)
    finally:
        client.unregister_worker_plugin(plugin_name)
    return sorted(rows, key=lambda row: row["run"])


# --- output ----------------------------------------------------------------------------------

def write_csv(rows, path):
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=COLUMNS)
        writer.writeheader()
        for row in rows:
            writer.writerow({k: f"{v:.10g}" if isinstance(v, float) else v for k, v in row.items()})


def plot_histograms(rows, sigma, stop_time, path):
    """Histograms of the angle and force error RMS with the S1 targets marked."""
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    panels = (("angle_err_rms_rad", 1e3, "angle error RMS / mrad", TARGET_ANGLE_RMS, "rad"),
              ("force_err_rms_N", 1.0, "force error RMS / N", TARGET_FORCE_RMS, "N"))
    for ax, (key, factor, label, target, unit) in zip(axes, panels):
        values = np.array([row[key] for row in rows], dtype=float)
        values = values[np.isfinite(values)]
        ax.hist(factor * values, bins="auto", color="tab:blue", alpha=0.8, edgecolor="white")
        ax.axvline(factor * target, color="tab:red", ls="--", lw=1.5,
                   label=f"S1 target {target:g} {unit}")
        if values.size:
            ax.axvline(factor * np.median(values), color="navy", lw=1.2,
                       label=f"median {np.median(values):.3g} {unit}")
        ax.set_xlabel(label)
        ax.set_ylabel("runs")
        ax.yaxis.set_major_locator(MaxNLocator(integer=True))
        ax.grid(True, alpha=0.4)
        ax.legend(fontsize="small")
    failed = sum(row["status"] != "ok" for row in rows)
    law = rows[0].get("law", 0) if rows else 0
    model = ", full model" if rows and rows[0].get("full_dynamics") else ""
    fig.suptitle(f"S1 Monte Carlo, {LAWS.get(law, law)}{model}: {len(rows)} runs ({failed} failed), plant parameters "
                 f"scaled by N(1, {sigma:g}), stop time {stop_time:g} s, t >= {EVAL_START} s")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def print_summary(rows):
    angle = np.array([row["angle_err_rms_rad"] for row in rows], dtype=float)
    force = np.array([row["force_err_rms_N"] for row in rows], dtype=float)
    ok = np.isfinite(angle)
    if not ok.any():
        print(f"all {len(rows)} runs failed, e.g. {rows[0]['status']}")
        return
    angle, force = angle[ok], force[ok]
    print(f"angle error RMS over {ok.sum()} of {len(rows)} runs: mean {angle.mean():.3e} rad, "
          f"median {np.median(angle):.3e} rad, 95th percentile {np.percentile(angle, 95):.3e} rad, "
          f"max {angle.max():.3e} rad; {np.sum(angle <= TARGET_ANGLE_RMS)} within the S1 target "
          f"{TARGET_ANGLE_RMS:g} rad")
    print(f"force error RMS: mean {force.mean():.3f} N, median {np.median(force):.3f} N, "
          f"max {force.max():.3f} N; {np.sum(force <= TARGET_FORCE_RMS)} within the S1 target "
          f"{TARGET_FORCE_RMS:g} N")


# --- command line ----------------------------------------------------------------------------

def parse_args(argv):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument("--runs", type=int, default=64, help="number of simulations")
    parser.add_argument("--workers", type=int, default=2,
                        help="worker processes of the LocalCluster (ignored with --scheduler)")
    parser.add_argument("--sigma", type=float, default=0.05,
                        help="relative standard deviation of the scale factors")
    parser.add_argument("--stop-time", type=float, default=5.0, help="simulated time / s")
    parser.add_argument("--seed", type=int, default=0, help="seed of the parameter draws")
    parser.add_argument("--law", type=int, choices=sorted(LAWS), default=0,
                        help="control law ctrl.law: 0 flatness (the paper), 1 sliding mode, "
                             "2 backstepping")
    parser.add_argument("--full-dynamics", action="store_true",
                        help="set ctrl.model.full_dynamics (pose-dependent mass matrix, Coriolis "
                             "and gravity in the angle law and the Kalman filter)")
    parser.add_argument("--scheduler", default=None,
                        help="address of an existing Dask scheduler, e.g. tcp://host:8786")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT,
                        help=f"output directory for {CSV_NAME} and {PNG_NAME}")
    parser.add_argument("--fmu", type=Path, default=DEFAULT_FMU, help="closed-loop FMU")
    args = parser.parse_args(argv)
    if args.runs < 1 or args.workers < 1:
        parser.error("--runs and --workers must be at least 1")
    if args.sigma < 0:
        parser.error("--sigma must not be negative")
    if args.stop_time <= EVAL_START:
        parser.error(f"--stop-time must exceed the start of the evaluation window, {EVAL_START} s")
    if not args.fmu.is_file():
        parser.error(f"FMU not found: {args.fmu} (build it with `cargo xtask fmu`)")
    return args


def main(argv=None):
    """Run the study; returns one dict per run (the rows of the CSV, in run order)."""
    args = parse_args(argv)
    nominal = nominal_parameters(args.fmu)
    draws = draw_runs(args.runs, args.sigma, args.seed, args.law, args.full_dynamics)
    with dask_client(args.scheduler, args.workers) as client:
        print(f"{args.runs} runs of {args.fmu.name} with {LAWS[args.law]}"
              f"{' and the full model' if args.full_dynamics else ''} "
              f"({args.stop_time:g} s, sigma {args.sigma:g}, "
              f"seed {args.seed}) on {client.scheduler.address}, "
              f"{len(client.scheduler_info()['workers'])} workers")
        rows = run_on_cluster(client, args.fmu, draws, nominal, args.stop_time)
    args.out.mkdir(parents=True, exist_ok=True)
    csv_path, png_path = args.out / CSV_NAME, args.out / PNG_NAME
    write_csv(rows, csv_path)
    plot_histograms(rows, args.sigma, args.stop_time, png_path)
    print_summary(rows)
    failed = sum(row["status"] != "ok" for row in rows)
    print(f"Wrote {len(rows)} runs ({failed} failed) to {csv_path} and the histograms to {png_path}")
    return rows


if __name__ == "__main__":
    main()
