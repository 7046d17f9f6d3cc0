"""Black-box tests of the PneumaticRobotPlant FMU (FMI 2.0 Co-Simulation) through fmpy.

Every expectation below comes from the model's physics or its documented parameters, never
from numbers the FMU produced itself.
"""

import math

import fmpy.validation
import numpy as np
import pytest

# --- Physics constants: docs/model.md §3.3 defaults --------------------------------------------------
N_POLY = 1.26  # plant.gas.n, polytropic exponent
R_AIR = 287.0  # plant.gas.R, J/(kg K)
T_AIR = 294.0  # plant.gas.T, K
P_ATM = 1e5  # plant.p_atm, Pa
P_MIN = 1e5  # no outflow at or below it, Pa
P_MAX = 8e5  # plant.p_max: no inflow at or above it, Pa
MDOT_MAX = 0.0147  # plant.valve.mdot_max, kg/s
AV0 = 2e-12  # plant.volume.aV0, m3/Pa (aV1..aV3 = 0)
BV = (2.457e-5, 9.112e-4, -5.951e-3, 2.507e-3)  # plant.volume.bV0..bV3
DL_AT_REST = 0.0175  # contraction of every muscle at phi = 0, m
F_MEAN_DEFAULT = 50.0  # plant.init.F_mean, N
P_EQ_APPROX = 4.45e5  # equilibrium pressure at phi = 0 with F_mean = 50 N ("about"), Pa
SIGMA_P = 500.0  # plant.noise.sigma_p, Pa
SIGMA_X = 1e-5  # plant.noise.sigma_X, m
SENSOR_TS = 1e-4  # plant.sensor.Ts = plant.sensor.delay, s
PHI_STOP = 0.35  # end-stop angle, rad
# ---------------------------------------------------------------------------------------------

NOISE_OFF = {"plant.noise.enabled": False}
# Inertias so large that the plate does not move within the test horizon; I3 keeps the
# inertia tensor physical (triangle inequality I1 + I2 >= I3).
JOINT_LOCKED = {"plant.I1": 1e3, "plant.I2": 1e3, "plant.I3": 2e3}
PRESSURES = ["p[1]", "p[2]", "p[3]"]
FORCES = ["F[1]", "F[2]", "F[3]"]


def muscle_volume(p, dl=DL_AT_REST):
    """V(dl, p) = aV0 (p - p_atm) + bV0 + bV1 dl + bV2 dl^2 + bV3 dl^3."""
    return AV0 * (p - P_ATM) + BV[0] + BV[1] * dl + BV[2] * dl**2 + BV[3] * dl**3


def dp_dt_fixed_length(p, mdot):
    """Pressure law of a muscle whose length does not change: n R T mdot / (V + n p dV/dp)."""
    return N_POLY * R_AIR * T_AIR * mdot / (muscle_volume(p) + N_POLY * p * AV0)


def integrate_pressure(p0, mdot, duration, steps=5000):
    """Classical RK4 of dp_dt_fixed_length from p0 over `duration` seconds."""
    h = duration / steps
    p = np.float64(p0)
    for _ in range(steps):
        k1 = dp_dt_fixed_length(p, mdot)
        k2 = dp_dt_fixed_length(p + 0.5 * h * k1, mdot)
        k3 = dp_dt_fixed_length(p + 0.5 * h * k2, mdot)
        k4 = dp_dt_fixed_length(p + h * k3, mdot)
        p = p + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return float(p)


def mean_force(row):
    return sum(float(row[f]) for f in FORCES) / 3.0


def test_fmu_validates_without_problems(plant_fmu):
    assert fmpy.validation.validate_fmu(str(plant_fmu)) == []


def test_equilibrium_start_stays_at_rest(simulate_plant):
    r = simulate_plant(5.0, 1e-3, NOISE_OFF, output=["phi[1]", "phi[2]", "omega[1]", "omega[2]"] + PRESSURES + FORCES)
    assert r["time"][0] == 0.0 and r["time"][-1] == pytest.approx(5.0)
    assert max(np.abs(r["phi[1]"]).max(), np.abs(r["phi[2]"]).max()) < 1e-6
    assert max(np.abs(r["omega[1]"]).max(), np.abs(r["omega[2]"]).max()) < 1e-5
    for p in PRESSURES:
        assert np.abs(r[p] - r[p][0]).max() < 1.0, p
        assert r[p][0] == pytest.approx(P_EQ_APPROX, rel=5e-3), p
    assert abs(mean_force(r[0]) - F_MEAN_DEFAULT) < 1e-6


# (commanded flows, filled muscle, expected sign of phi1 / phi2; 0 means "stays ~0 by symmetry")
TILT_CASES = {
    "muscle1_tilts_phi1_negative": ((0.002, 0.0, 0.0), 1, -1, 0),
    "muscle3_tilts_phi2_positive": ((0.0, 0.0, 0.002), 3, None, +1),
    "muscle2_tilts_phi2_negative": ((0.0, 0.002, 0.0), 2, None, -1),
    "muscles2and3_tilt_phi1_positive": ((0.0, 0.002, 0.002), 2, +1, 0),
}


@pytest.mark.parametrize("case", TILT_CASES.values(), ids=TILT_CASES.keys())
def test_filling_a_muscle_tilts_the_plate_towards_it(simulate_plant, case):
    mdot, filled, sign1, sign2 = case
    r = simulate_plant(0.2, 1e-3, NOISE_OFF, mdot=mdot, output=["phi[1]", "phi[2]"] + PRESSURES)
    end = r[-1]
    assert end["time"] == pytest.approx(0.2)
    for name, sign in (("phi[1]", sign1), ("phi[2]", sign2)):
        if sign == 0:
            assert abs(end[name]) < 1e-6, f"{name} should stay ~0 by symmetry, got {end[name]}"
        elif sign is not None:
            assert sign * end[name] > 1e-3, f"{name} = {end[name]} has the wrong sign (expected {sign:+d})"
    assert end[f"p[{filled}]"] > r[0][f"p[{filled}]"]


def test_pressure_follows_gas_law_with_locked_joint(simulate_plant):
    mdot, duration = 0.001, 0.05
    r = simulate_plant(duration, 1e-3, {**NOISE_OFF, **JOINT_LOCKED}, mdot=(mdot, 0.0, 0.0), output=["p[1]", "dl[1]"])
    # the lock must hold well enough that V(dl) stays at V(0.0175) to << 1e-4 relative
    assert np.abs(r["dl[1]"] - DL_AT_REST).max() < 1e-6
    p0 = float(r["p[1]"][0])
    expected = integrate_pressure(p0, mdot, duration)
    assert r["time"][-1] == pytest.approx(duration)
    assert abs(r["p[1]"][-1] / expected - 1.0) < 1e-4
    slope = (r["p[1]"][1] - r["p[1]"][0]) / (r["time"][1] - r["time"][0])
    assert slope == pytest.approx(dp_dt_fixed_length(p0, mdot), rel=5e-3)


def test_equilibrium_pressures_scale_with_mean_force(simulate_plant):
    out = PRESSURES + FORCES
    r50 = simulate_plant(1e-3, 1e-3, NOISE_OFF, output=out)
    r80 = simulate_plant(1e-3, 1e-3, {**NOISE_OFF, "plant.init.F_mean": 80.0}, output=out)
    for p in PRESSURES:
        assert r80[p][0] > r50[p][0], p
    assert abs(mean_force(r80[0]) - 80.0) < 1e-6


@pytest.mark.parametrize("p_start", [(2e5, 2e5, 2e5), (2e5, 3e5, 4e5)], ids=["equal", "distinct"])
def test_non_equilibrium_start_uses_p_start(simulate_plant, p_start):
    start = {**NOISE_OFF, "plant.init.equilibrium": False}
    start.update({f"plant.p_start[{i}]": v for i, v in enumerate(p_start, start=1)})
    r = simulate_plant(1e-3, 1e-3, start, output=PRESSURES)
    assert [float(r[p][0]) for p in PRESSURES] == list(p_start)


NOISE_CHANNELS = [("p_meas[1]", "p[1]", SIGMA_P), ("p_meas[2]", "p[2]", SIGMA_P), ("p_meas[3]", "p[3]", SIGMA_P),
                  ("dX10_meas", "dX10", SIGMA_X), ("dX11_meas", "dX11", SIGMA_X)]
NOISE_OUTPUTS = [name for pair in NOISE_CHANNELS for name in pair[:2]]


def test_sensor_noise_statistics_and_seed(simulate_plant):
    r = simulate_plant(0.5, 1e-4, output=NOISE_OUTPUTS)  # defaults: noise on, seed 1
    for meas, true, sigma in NOISE_CHANNELS:
        err = r[meas] - r[true]
        assert np.std(err) == pytest.approx(sigma, rel=0.10), meas
        # zero-mean white noise: |mean| well within 5 standard errors
        assert abs(np.mean(err)) < 5.0 * sigma / math.sqrt(len(err)), meas
    again = simulate_plant(0.5, 1e-4, output=NOISE_OUTPUTS)
    assert np.array_equal(r["p_meas[1]"], again["p_meas[1]"])
    other = simulate_plant(0.5, 1e-4, {"plant.noise.seed": 2}, output=NOISE_OUTPUTS)
    assert not np.array_equal(r["p_meas[1]"], other["p_meas[1]"])


def test_measured_pressure_is_delayed_by_one_sample(simulate_plant):
    r = simulate_plant(0.05, SENSOR_TS, NOISE_OFF, mdot=(0.002, 0.0, 0.0), output=["p[1]", "p_meas[1]"])
    p, p_meas = r["p[1]"], r["p_meas[1]"]
    assert np.allclose(np.diff(r["time"]), SENSOR_TS)
    # the signal moves by far more than the tolerance per sample, so a missing delay would show
    assert (np.diff(p) / p[:-1]).min() > 1e-4
    np.testing.assert_allclose(p_meas[1:], p[:-1], rtol=1e-6, atol=0)


def test_result_independent_of_communication_step(simulate_plant):
    phi_end = {}
    for h in (1e-5, 1e-3, 0.1):
        r = simulate_plant(0.1, h, NOISE_OFF, mdot=(0.001, 0.0, 0.0), output=["phi[1]"])
        assert r["time"][-1] == pytest.approx(0.1)
        phi_end[h] = float(r["phi[1]"][-1])
    values = list(phi_end.values())
    assert max(values) - min(values) < 1e-7, phi_end


def test_valve_limits_commanded_flow(simulate_plant):
    r = simulate_plant(1e-3, 1e-4, {**NOISE_OFF, **JOINT_LOCKED}, mdot=(1.0, 0.0, 0.0), output=["p[1]", "mdot_eff[1]"])
    assert np.all(r["mdot_eff[1]"] == MDOT_MAX), r["mdot_eff[1]"]
    i = int(np.argmin(np.abs(r["time"] - 5e-4)))
    assert r["time"][i] == pytest.approx(5e-4)
    p0 = float(r["p[1]"][0])
    expected_rise = integrate_pressure(p0, MDOT_MAX, 5e-4, steps=500) - p0
    assert (r["p[1]"][i] - p0) == pytest.approx(expected_rise, rel=0.02)


@pytest.mark.parametrize("mdot", [(1.0, 1.0, 1.0), (-1.0, -1.0, -1.0)], ids=["all_fill", "all_drain"])
def test_pressures_stay_within_supply_and_exhaust(simulate_plant, mdot):
    # All three muscles saturate together: by symmetry phi stays 0, every length is fixed, and
    # only the valve flow changes the pressure, which must stop at p_max / p_min.
    r = simulate_plant(0.2, 1e-3, NOISE_OFF, mdot=mdot, output=PRESSURES + ["dl[1]", "dl[2]", "dl[3]"])
    for i in (1, 2, 3):
        assert np.abs(r[f"dl[{i}]"] - DL_AT_REST).max() < 1e-6
    for p in PRESSURES:
        lo, hi = float(r[p].min()), float(r[p].max())
        assert lo >= P_MIN - 1.0, f"{p} fell to {lo:.3f} Pa, {P_MIN - lo:.3f} Pa below p_min"
        assert hi <= P_MAX + 1.0, f"{p} rose to {hi:.3f} Pa, {hi - P_MAX:.3f} Pa above p_max"
    bound = P_MAX if mdot[0] > 0 else P_MIN
    for p in PRESSURES:  # 0.2 s at the valve limit is far longer than needed to saturate
        assert float(r[p][-1]) == pytest.approx(bound, abs=1.0), p


@pytest.mark.parametrize("mdot", [(1.0, -1.0, -1.0), (-1.0, 1.0, 1.0), (-1.0, 1.0, -1.0)],
                         ids=["pull_1", "pull_2_3", "pull_2"])
def test_end_stops_keep_angles_bounded(simulate_plant, mdot):
    r = simulate_plant(0.5, 1e-3, NOISE_OFF, mdot=mdot, output=["phi[1]", "phi[2]"])
    phi_max = max(np.abs(r["phi[1]"]).max(), np.abs(r["phi[2]"]).max())
    # full pressure difference drives the plate into a stop ...
    assert phi_max > PHI_STOP - 0.05
    # ... whose spring (plant.stop.k = 1000 N m/rad) holds at most 3 x ~620 N x 0.05 m ~ 93 N m
    # of muscle torque, i.e. less than 0.1 rad of penetration
    assert phi_max < PHI_STOP + 0.1
