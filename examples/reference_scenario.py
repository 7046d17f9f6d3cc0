"""Main job: closed-loop reference scenarios S1 and S2 with target/fmu/PneumaticRobot.fmu.

Runs the closed-loop FMU (plant + flatness-based controller + Kalman friction observer)
for two scenarios and writes the results into results/ below the repository root:

* S1: the FMU defaults - sine reference phi1_d = 0.2 sin(2 pi t), phi2_d = 0.15 cos(2 pi t),
  sensor noise and delay on, 5 s.
* S2: waypoint moves (ctrl.traj.mode = 3) - hold (0, 0) until 0.5 s, then 0.5 s moves, each
  followed by a 0.5 s hold, through (0.15, -0.1), (-0.1, 0.12), (0.05, 0.05), (0, 0); 4.5 s.

For each scenario it writes results/<scenario>.csv (time and all outputs, header row) and
three figures in the style of the paper's figures 11-16:
results/<scenario>_angles.png, results/<scenario>_forces.png, results/<scenario>_friction.png.
Error, force and friction panels are scaled to t >= 0.5 s (the start-up interval is
shaded grey and its transient may be clipped). It prints a short error summary per scenario
evaluated on t in [0.5 s, end].

With `--laws` it runs S1 instead with each control law at its default gains (ctrl.law = 0
flatness, 1 sliding mode, 2 backstepping) and writes results/s1_laws.png: the three laws side
by side, tracking error per axis above and the valve commands mdot below, with each law's
summary in its panel title (the README's docs/images/s1_laws.png).

Run from the repository root (`cargo xtask demo` does this with the repo's venv):

    python examples/reference_scenario.py
    python examples/reference_scenario.py --laws
"""
import argparse
from pathlib import Path
from typing import NamedTuple

import numpy as np
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from fmpy import simulate_fmu  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
FMU = ROOT / "target" / "fmu" / "PneumaticRobot.fmu"
OUT = ROOT / "results"
OUTPUT_INTERVAL = 1e-3
EVAL_START = 0.5  # s, start of the window used for the summary statistics
# (actual, desired/reference) colour pairs: the reference is drawn dashed in a darker
# shade on top of the wider actual curve so both stay visible when tracking is tight.
COLORS = (("tab:blue", "navy"), ("tab:orange", "saddlebrown"), ("tab:green", "darkgreen"))

AXES = (1, 2)
MUSCLES = (1, 2, 3)
OUTPUTS = (
    [f"phi[{j}]" for j in AXES]
    + [f"phi_des[{j}]" for j in AXES]
    + [f"omega[{j}]" for j in AXES]
    + [f"F[{i}]" for i in MUSCLES]
    + [f"F_des[{i}]" for i in MUSCLES]
    + [f"F_est[{i}]" for i in MUSCLES]
    + [f"p[{i}]" for i in MUSCLES]
    + [f"p_meas[{i}]" for i in MUSCLES]
    + [f"mdot[{i}]" for i in MUSCLES]
    + [f"tau_f[{j}]" for j in AXES]
    + [f"tau_f_est[{j}]" for j in AXES]
    + [f"phi_est[{j}]" for j in AXES]
)


class Scenario(NamedTuple):
    name: str
    title: str
    stop_time: float
    start_values: dict


SCENARIOS = (
    Scenario("s1", "S1: sine reference (defaults, noise and delay on)", 5.0, {}),
    Scenario("s2", "S2: waypoint moves (ctrl.traj.mode = 3)", 4.5, {"ctrl.traj.mode": 3}),
)


def simulate(scenario):
    """Run the closed-loop FMU for one scenario and return the structured result array."""
    return simulate_fmu(
        str(FMU),
        stop_time=scenario.stop_time,
        output_interval=OUTPUT_INTERVAL,
        start_values=scenario.start_values,
        output=OUTPUTS,
    )


def write_csv(result, path):
    """Write all columns of the result (time first) as CSV with a header row."""
    names = ["time"] + [n for n in OUTPUTS if n in result.dtype.names]
    data = np.column_stack([result[n] for n in names])
    np.savetxt(path, data, delimiter=",", header=",".join(names), comments="", fmt="%.10g")


def rms(x):
    return float(np.sqrt(np.mean(np.square(x))))


def eval_window(result):
    """The part of the result with t >= EVAL_START (1 ms samples)."""
    return result[result["time"] >= EVAL_START - 1e-9]


def pooled_error(result, actual, desired, indices):
    """Error samples actual[k] - desired[k] concatenated over all indices k."""
    return np.concatenate([result[f"{actual}[{k}]"] - result[f"{desired}[{k}]"] for k in indices])


def summarize(result):
    """Summary statistics on t in [EVAL_START, end]."""
    win = eval_window(result)
    tau_true = np.concatenate([win[f"tau_f[{j}]"] for j in AXES])
    tau_err = pooled_error(win, "tau_f_est", "tau_f", AXES)
    pressures = np.concatenate([win[f"p[{i}]"] for i in MUSCLES]) / 1e5
    return {
        "angle_rms": rms(pooled_error(win, "phi", "phi_des", AXES)),
        "force_rms": rms(pooled_error(win, "F", "F_des", MUSCLES)),
        "friction_rel": 100.0 * rms(tau_err) / rms(tau_true),
        "p_min": float(pressures.min()),
        "p_max": float(pressures.max()),
    }


def print_summary(scenario, stats):
    print(f"{scenario.title}, t in [{EVAL_START} s, {scenario.stop_time} s]:")
    print(f"  angle error RMS (both axes)       {stats['angle_rms']:.3e} rad"
          f" ({1e3 * stats['angle_rms']:.3f} mrad)")
    print(f"  force error RMS (3 muscles)       {stats['force_rms']:.3f} N")
    print(f"  friction estimate error RMS       {stats['friction_rel']:.1f} % of RMS true friction")
    print(f"  pressure range p[1..3]            {stats['p_min']:.3f} .. {stats['p_max']:.3f}"
          " bar (abs)")


def shade_startup(ax):
    """Grey out the start-up interval that the summary statistics leave out."""
    ax.axvspan(0.0, EVAL_START, color="0.9", zorder=0,
               label=f"start-up t < {EVAL_START} s (not in summary, may be clipped)")


def zoom_to_window(ax, t, series, margin=0.15):
    """Scale the y axis to the data on t >= EVAL_START so the start-up transient does not
    squash the rest of the plot (the transient is then clipped at the axis limits)."""
    mask = t >= EVAL_START - 1e-9
    lo = min(float(np.min(s[mask])) for s in series)
    hi = max(float(np.max(s[mask])) for s in series)
    pad = margin * (hi - lo) or 1e-12
    ax.set_ylim(lo - pad, hi + pad)


def finish(fig, axes, title, path):
    """Common styling: grid, legends, x label on the bottom axis, title; save and close."""
    for ax in axes:
        ax.grid(True, alpha=0.5)
        ax.legend(loc="upper right", fontsize="small", ncol=2)
    axes[-1].set_xlabel("time t / s")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def two_panel_figure():
    """Figure with a tall upper panel (signals) and a lower panel (errors)."""
    fig, axes = plt.subplots(2, 1, figsize=(9, 7), sharex=True,
                             gridspec_kw={"height_ratios": [3, 2]})
    return fig, axes


def plot_tracking(result, scenario, path, title, curves, ylabels, zoom_top):
    """Tracking figure: per index, the actual and the desired signal (top, the desired one
    dashed) and the error between them (bottom). `curves`, one per index: the actual, desired
    and error series, their labels, the (actual, desired) colours and the line styles of the
    three. The start-up interval is shaded and the y axis zoomed to the evaluation window on
    the error panel, and on the signal panel too if `zoom_top`."""
    t = result["time"]
    fig, (top, bottom) = two_panel_figure()
    for (actual, desired, error), (l_act, l_des, l_err), (c_act, c_des), (s_act, s_des, s_err) in curves:
        top.plot(t, actual, color=c_act, label=l_act, **s_act)
        top.plot(t, desired, color=c_des, ls="--", label=l_des, **s_des)
        bottom.plot(t, error, color=c_act, label=l_err, **s_err)
    signals = [series for c in curves for series in c[0][:2]]
    errors = [c[0][2] for c in curves]
    for ax, series in ((top, signals), (bottom, errors))[0 if zoom_top else 1:]:
        shade_startup(ax)
        zoom_to_window(ax, t, series)
    top.set_ylabel(ylabels[0])
    bottom.set_ylabel(ylabels[1])
    finish(fig, (top, bottom), f"{scenario.title}: {title}", path)


def plot_angles(result, scenario, path):
    """Angle tracking (deg) and tracking error (mrad), cf. the paper's angle figures."""
    curves = []
    for j, colors in zip(AXES, COLORS):
        phi, phi_des = result[f"phi[{j}]"], result[f"phi_des[{j}]"]
        labels = (f"$\\varphi_{j}$", f"$\\varphi_{{{j},d}}$", f"$\\varphi_{j} - \\varphi_{{{j},d}}$")
        styles = ({"lw": 2.2, "alpha": 0.8}, {"lw": 1.0}, {"lw": 0.8})
        curves.append(((np.degrees(phi), np.degrees(phi_des), 1e3 * (phi - phi_des)), labels, colors, styles))
    plot_tracking(result, scenario, path, "angle tracking", curves, ("angle / deg", "tracking error / mrad"),
                  zoom_top=False)


def plot_forces(result, scenario, path):
    """Muscle force tracking (N) and force error (N)."""
    styles = ({"lw": 1.2, "alpha": 0.7}, {"lw": 0.8}, {"lw": 0.6, "alpha": 0.8})
    curves = [((result[f"F[{i}]"], result[f"F_des[{i}]"], result[f"F[{i}]"] - result[f"F_des[{i}]"]),
               (f"$F_{i}$", f"$F_{{{i},d}}$", f"$F_{i} - F_{{{i},d}}$"), colors, styles)
              for i, colors in zip(MUSCLES, COLORS)]
    plot_tracking(result, scenario, path, "muscle force tracking", curves, ("muscle force / N", "force error / N"),
                  zoom_top=True)


def plot_friction(result, scenario, path):
    """True friction torque against the Kalman-filter estimate, one subplot per axis."""
    t = result["time"]
    fig, axes = plt.subplots(len(AXES), 1, figsize=(9, 7), sharex=True)
    for ax, j in zip(axes, AXES):
        true, est = result[f"tau_f[{j}]"], result[f"tau_f_est[{j}]"]
        ax.plot(t, est, color="tab:red", lw=0.8, alpha=0.7,
                label=f"$\\hat\\tau_{{f,{j}}}$ (Kalman estimate)")
        ax.plot(t, true, color="black", lw=1.0, label=f"$\\tau_{{f,{j}}}$ (true, plant)")
        shade_startup(ax)
        zoom_to_window(ax, t, (true, est))
        ax.set_ylabel(f"friction torque axis {j} / N m")
    finish(fig, axes, f"{scenario.title}: friction torque estimation", path)


def run_scenario(scenario):
    """Simulate, write CSV and PNGs, print the summary; return the written paths."""
    result = simulate(scenario)
    paths = [OUT / f"{scenario.name}.csv"]
    write_csv(result, paths[0])
    plots = (("angles", plot_angles), ("forces", plot_forces), ("friction", plot_friction))
    for kind, plot in plots:
        path = OUT / f"{scenario.name}_{kind}.png"
        plot(result, scenario, path)
        paths.append(path)
    print_summary(scenario, summarize(result))
    return paths


LAWS = ((0, "flatness (paper)"), (1, "sliding mode"), (2, "backstepping"))


def plot_laws(results, path):
    """S1 with each law: tracking error (mrad, top) and mdot (g/s, bottom), one column per
    law, shared axes so the columns compare directly."""
    fig, axes = plt.subplots(2, len(results), figsize=(5 * len(results), 6.5), sharex=True,
                             sharey="row", squeeze=False)
    for col, ((law, name), result) in enumerate(results):
        t = result["time"]
        stats = summarize(result)
        top, bottom = axes[0][col], axes[1][col]
        for j, (c_act, _) in zip(AXES, COLORS):
            err = 1e3 * (result[f"phi[{j}]"] - result[f"phi_des[{j}]"])
            top.plot(t, err, color=c_act, lw=0.7, label=f"$\\varphi_{j} - \\varphi_{{{j},d}}$")
        for i, (c_act, _) in zip(MUSCLES, COLORS):
            bottom.plot(t, 1e3 * result[f"mdot[{i}]"], color=c_act, lw=0.5, alpha=0.8,
                        label=f"$\\dot m_{i}$")
        top.set_title(f"ctrl.law = {law}: {name}\n"
                      f"angle RMS {stats['angle_rms']:.2e} rad, force RMS {stats['force_rms']:.3f} N",
                      fontsize="medium")
        for ax in (top, bottom):
            shade_startup(ax)
            ax.grid(True, alpha=0.5)
            ax.legend(loc="upper right", fontsize="x-small", ncol=2)
        bottom.set_xlabel("time t / s")
    zoom_to_window(axes[0][0], results[0][1]["time"],
                   [1e3 * (r[f"phi[{j}]"] - r[f"phi_des[{j}]"]) for _, r in results for j in AXES])
    zoom_to_window(axes[1][0], results[0][1]["time"],
                   [1e3 * r[f"mdot[{i}]"] for _, r in results for i in MUSCLES])
    axes[0][0].set_ylabel("tracking error / mrad")
    axes[1][0].set_ylabel("mass flow / (g/s)")
    fig.suptitle("S1 (defaults, noise and delay on): the three control laws at their default gains")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def compare_laws():
    """S1 with every law; writes results/s1_laws.png and prints each law's summary."""
    s1 = SCENARIOS[0]
    results = []
    for law, name in LAWS:
        scenario = Scenario(s1.name, f"{s1.title}, {name}", s1.stop_time,
                            dict(s1.start_values, **{"ctrl.law": law}))
        result = simulate(scenario)
        print_summary(scenario, summarize(result))
        results.append(((law, name), result))
    path = OUT / "s1_laws.png"
    plot_laws(results, path)
    print(f"wrote {path.relative_to(ROOT)}")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--laws", action="store_true",
                        help="S1 with each control law side by side (results/s1_laws.png)")
    args = parser.parse_args()
    OUT.mkdir(exist_ok=True)
    if args.laws:
        compare_laws()
        return
    written = [path for scenario in SCENARIOS for path in run_scenario(scenario)]
    names = ", ".join(p.name for p in written)
    print(f"wrote {len(written)} files to {OUT.relative_to(ROOT)}/: {names}")


if __name__ == "__main__":
    main()
