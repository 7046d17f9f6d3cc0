//! The equation-error start: the plate's equations of motion (the Lagrange equations of
//! `pneumatic_robot::physics::dynamics`, friction eq. 39) and the pressure dynamics (eqs. 34–35) are linear in the inertias, the
//! gravity moment, the friction coefficients, the force law's coefficients and the volume law's
//! coefficients once angles, rates, accelerations, pressures and pressure rates are known; with
//! Savitzky–Golay estimates of those from the recording, linear least squares gives a start
//! for the output-error refinement. The same smoothed signals decide which groups the
//! recording excites.

use super::recording::{angles_from_lengths, line_of_row, Recording};
use super::smoothing::SavitzkyGolay;
use super::{Group, Parameter};
use nalgebra::{DMatrix, DVector};
use pneumatic_robot::physics::kinematics::Rotation;
use pneumatic_robot::physics::plant::Plant;
use pneumatic_robot::physics::pneumatics::effective_flow;
use pneumatic_robot::physics::polynomial::eval_with_derivative;
use pneumatic_robot::physics::PlantParameters;
use std::collections::BTreeMap;

/// Window of the smoothing filters, s: short against the excitation's periods (0.3 s and
/// more), long against the sensor samples.
pub const SMOOTHING_WINDOW: f64 = 0.03;
/// Polynomial degree of the smoothing filters.
pub const SMOOTHING_DEGREE: usize = 3;

/// What the recording must show for a group (see [`excitation`]).
pub const MIN_ANGLE_SPAN: f64 = 0.02;
/// Speed beyond which a sign change of the rate counts as a reversal, rad/s: ten times the
/// Coulomb law's default smoothing scale eps.
pub const REVERSAL_SPEED: f64 = 0.1;
/// Reversals per axis the friction group needs.
pub const MIN_REVERSALS: usize = 3;
/// Change of each muscle's pressure the volume group needs, Pa.
pub const MIN_PRESSURE_SPAN: f64 = 0.3e5;
/// Share of the samples at which a commanded flow must reach the valve limit for the valve
/// group (within 5 % of the start value's limit).
pub const MIN_SATURATED_SHARE: f64 = 0.001;

/// Why `volume` and `valve` cannot be calibrated from a recording without flows.
pub const NEEDS_FLOWS: &str =
    "needs the commanded flows (columns mdot[1], mdot[2], mdot[3]), and the recording has none";

/// Smoothed signals on the recording's interior samples.
#[derive(Clone, Debug, Default)]
pub struct Smoothed {
    /// Indices into the recording.
    pub index: Vec<usize>,
    pub phi: Vec<[f64; 2]>,
    pub omega: Vec<[f64; 2]>,
    pub alpha: Vec<[f64; 2]>,
    pub p: Vec<[f64; 3]>,
    pub dp: Vec<[f64; 3]>,
    /// The effective flows (valve model of `params` at the measured pressures), smoothed with
    /// the same filter as the pressures so both sides of eq. 34 see the same filtering.
    pub mdot_eff: Vec<[f64; 3]>,
}

/// Angles of every row (inverse potentiometer kinematics), then Savitzky–Golay values and
/// derivatives.
pub fn smooth(rec: &Recording, params: &PlantParameters) -> Result<Smoothed, String> {
    let step = rec.step();
    let sg = SavitzkyGolay::with_window(SMOOTHING_WINDOW, SMOOTHING_DEGREE, step);
    let mut phi_raw = Vec::with_capacity(rec.len());
    let mut guess = [0.0, 0.0];
    for (k, dx) in rec.dx.iter().enumerate() {
        let phi = angles_from_lengths(&params.geometry, *dx, guess).ok_or_else(|| {
            format!(
                "line {}: no pose of the plate gives the potentiometer lengths dX10 = {} m, dX11 = {} m (are they in metres, from the length at phi = 0? Declare other units with --column NAME=dX10_meas:mm)",
                line_of_row(k),
                dx[0],
                dx[1]
            )
        })?;
        phi_raw.push(phi);
        guess = phi;
    }
    let column = |f: &dyn Fn(usize) -> f64| (0..rec.len()).map(f).collect::<Vec<f64>>();
    let phi_cols = [column(&|k| phi_raw[k][0]), column(&|k| phi_raw[k][1])];
    let p_cols = [
        column(&|k| rec.p[k][0]),
        column(&|k| rec.p[k][1]),
        column(&|k| rec.p[k][2]),
    ];
    let flow = |k: usize, i: usize| {
        rec.mdot
            .get(k)
            .map_or(0.0, |m| effective_flow(&params.valve, &params.gas, rec.p[k][i], m[i]))
    };
    let flow_cols = [
        column(&|k| flow(k, 0)),
        column(&|k| flow(k, 1)),
        column(&|k| flow(k, 2)),
    ];
    // Rows whose smoothing window sees a flow of half the valve's limit or more: the pressure
    // jumps there (a saturating pulse) are not what a local cubic represents, and the
    // filtered equations would not hold; the output-error fit uses them all.
    let reach = 2 * sg.half_width;
    let mut near_jump = vec![false; rec.len()];
    for (k, m) in rec.mdot.iter().enumerate() {
        if m.iter().any(|v| v.abs() >= 0.5 * params.valve.mdot_max) {
            for flag in &mut near_jump[k.saturating_sub(reach)..(k + reach + 1).min(rec.len())] {
                *flag = true;
            }
        }
    }
    let mut s = Smoothed::default();
    for k in sg.interior(rec.len()) {
        if near_jump[k] && k != sg.half_width {
            continue;
        }
        s.index.push(k);
        s.phi.push([sg.apply(&phi_cols[0], k, 0), sg.apply(&phi_cols[1], k, 0)]);
        s.omega
            .push([sg.apply(&phi_cols[0], k, 1), sg.apply(&phi_cols[1], k, 1)]);
        s.alpha
            .push([sg.apply(&phi_cols[0], k, 2), sg.apply(&phi_cols[1], k, 2)]);
        s.p.push(std::array::from_fn(|i| sg.apply(&p_cols[i], k, 0)));
        s.dp.push(std::array::from_fn(|i| sg.apply(&p_cols[i], k, 1)));
        s.mdot_eff.push(std::array::from_fn(|i| sg.apply(&flow_cols[i], k, 0)));
    }
    Ok(s)
}

/// `Err(message(channel, span))` for the first channel of `rows` whose span (largest minus
/// smallest value) is below `min`; a NaN span fails too.
fn spans_at_least<const N: usize>(
    rows: &[[f64; N]],
    min: f64,
    message: impl Fn(usize, f64) -> String,
) -> Result<(), String> {
    for channel in 0..N {
        let (lo, hi) = rows.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), row| {
            (lo.min(row[channel]), hi.max(row[channel]))
        });
        let span = hi - lo;
        if span.is_nan() || span < min {
            return Err(message(channel, span));
        }
    }
    Ok(())
}

/// Whether the recording excites `group`: `Err` with the reason when it does not.
pub fn excitation(group: Group, rec: &Recording, s: &Smoothed, start: &PlantParameters) -> Result<(), String> {
    if matches!(group, Group::Volume | Group::Valve) && !rec.has_flows() {
        return Err(NEEDS_FLOWS.into());
    }
    let axis = ["axis 1 (phi1)", "axis 2 (phi2)"];
    let angles_move = || {
        spans_at_least(&s.phi, MIN_ANGLE_SPAN, |j, span| {
            format!(
                "the recording moves {} over only {:.4} rad (at least {MIN_ANGLE_SPAN} rad needed)",
                axis[j],
                span.max(0.0)
            )
        })
    };
    let pressures_change = || {
        spans_at_least(&rec.p, MIN_PRESSURE_SPAN, |i, span| {
            format!(
                "the pressure of muscle {} stays within {:.3} bar (at least {} bar of change needed)",
                i + 1,
                span / 1e5,
                MIN_PRESSURE_SPAN / 1e5
            )
        })
    };
    match group {
        Group::Inertia => angles_move(),
        Group::Muscle => {
            angles_move()?;
            pressures_change()
        }
        Group::Friction => {
            for j in 0..2 {
                let mut last_sign = 0.0;
                let mut reversals = 0;
                for w in &s.omega {
                    if w[j].abs() > REVERSAL_SPEED {
                        let sign = w[j].signum();
                        if last_sign != 0.0 && sign != last_sign {
                            reversals += 1;
                        }
                        last_sign = sign;
                    }
                }
                if reversals < MIN_REVERSALS {
                    return Err(if reversals == 0 {
                        format!(
                            "the recording never reverses {} (at more than {REVERSAL_SPEED} rad/s either way)",
                            axis[j]
                        )
                    } else {
                        format!(
                            "the recording reverses {} only {reversals} time(s) (at more than {REVERSAL_SPEED} rad/s either way; {MIN_REVERSALS} needed)",
                            axis[j]
                        )
                    });
                }
            }
            Ok(())
        }
        Group::Volume => pressures_change(),
        Group::Valve => {
            let limit = start.valve.mdot_max;
            let saturated = rec
                .mdot
                .iter()
                .filter(|m| m.iter().any(|v| v.abs() >= 0.95 * limit))
                .count();
            let share = saturated as f64 / rec.len() as f64;
            if share < MIN_SATURATED_SHARE {
                let largest = rec.mdot.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
                return Err(format!(
                    "the recording never saturates the valve: the largest commanded flow is {largest:.3e} kg/s, and {:.2} % of the samples are within 5 % of the limit {limit:.3e} kg/s ({} % needed)",
                    100.0 * share,
                    100.0 * MIN_SATURATED_SHARE
                ));
            }
            Ok(())
        }
    }
}

/// The equation-error estimates of the parameters of `groups` that it can give (the valve's
/// limit has no linear equation: it keeps its start value), with `start` for everything else.
/// Estimates that come out non-physical (not positive, or more than a factor 3 from the start)
/// are dropped with a note, and the start value is kept.
pub fn estimate(
    s: &Smoothed,
    start: &PlantParameters,
    fitted: &[Parameter],
) -> (BTreeMap<&'static str, f64>, Vec<String>) {
    let mut out = BTreeMap::new();
    let mut notes = Vec::new();
    let mechanical: Vec<Parameter> = fitted
        .iter()
        .copied()
        .filter(|p| matches!(p.group(), Group::Inertia | Group::Friction | Group::Muscle))
        .collect();
    if !mechanical.is_empty() {
        match mechanics(s, start, &mechanical) {
            Ok(v) => {
                for (p, value) in mechanical.iter().zip(v) {
                    out.insert(p.name(), value);
                }
            }
            Err(e) => notes.push(format!(
                "equation error (mechanics): {e}; starting from the start values"
            )),
        }
    }
    let volume: Vec<Parameter> = fitted.iter().copied().filter(|p| p.group() == Group::Volume).collect();
    if !volume.is_empty() {
        match pressure_dynamics(s, start, &volume) {
            Ok(v) => {
                for (p, value) in volume.iter().zip(v) {
                    out.insert(p.name(), value);
                }
            }
            Err(e) => notes.push(format!("equation error (volume): {e}; starting from the start values")),
        }
    }
    out.retain(|name, value| {
        let p = fitted.iter().find(|p| p.name() == *name).copied();
        let Some(p) = p else { return false };
        let s0 = p.get(start);
        // bV1 is a slope and may have either sign; the others are positive quantities.
        let sane = value.is_finite()
            && (p == Parameter::VolumeB1 || *value > 0.0)
            && (s0 == 0.0 || (*value / s0 > 1.0 / 3.0 && *value / s0 < 3.0));
        if !sane {
            notes.push(format!(
                "equation error gave {name} = {value:.4e}, not a plausible value (start {s0:.4e}); the refinement starts from the start value"
            ));
        }
        sane
    });
    (out, notes)
}

/// Least squares with column scaling (the regressors span many orders of magnitude), by SVD.
fn least_squares(rows: &[Vec<f64>], y: &[f64]) -> Result<Vec<f64>, String> {
    least_squares_with_errors(rows, y, 1.0).map(|(x, _)| x)
}

/// [`least_squares`] with the standard errors of the unknowns, for residuals correlated over
/// `correlated_rows` neighbouring rows.
fn least_squares_with_errors(
    rows: &[Vec<f64>],
    y: &[f64],
    correlated_rows: f64,
) -> Result<(Vec<f64>, Vec<f64>), String> {
    let m = rows.len();
    let n = rows.first().map_or(0, Vec::len);
    if m < 10 * n.max(1) {
        return Err(format!("only {m} usable samples for {n} unknowns"));
    }
    let mut a = DMatrix::from_fn(m, n, |r, c| rows[r][c]);
    let scale: Vec<f64> = (0..n)
        .map(|c| {
            let rms = (a.column(c).norm_squared() / m as f64).sqrt();
            if rms > 0.0 {
                rms
            } else {
                1.0
            }
        })
        .collect();
    for (c, s) in scale.iter().enumerate() {
        a.column_mut(c).scale_mut(1.0 / s);
    }
    let b = DVector::from_column_slice(y);
    let svd = a.clone().svd(true, true);
    let (largest, smallest) = (svd.singular_values.max(), svd.singular_values.min());
    if smallest.is_nan() || smallest <= 1e-8 * largest {
        return Err(format!(
            "the regressors are (nearly) collinear: singular-value ratio {:.1e}",
            smallest / largest
        ));
    }
    let x = svd.solve(&b, 1e-12 * largest).map_err(|e| e.to_string())?;
    // Standard errors: s² (AᵀA)⁻¹ = s² V Σ⁻² Vᵀ in the scaled coordinates, s² the residual
    // variance; the smoothing filter makes neighbouring rows' residuals correlated, so the
    // rows count as `rows / correlated_rows` independent ones.
    let residual = (&a * &x - &b).norm_squared();
    let s2 = residual / (m - n).max(1) as f64 * correlated_rows.max(1.0);
    let v_t = svd.v_t.as_ref().ok_or("no SVD")?;
    let errors = (0..n)
        .map(|c| {
            let variance: f64 = (0..n).map(|r| (v_t[(r, c)] / svd.singular_values[r]).powi(2)).sum();
            (s2 * variance).sqrt() / scale[c]
        })
        .collect();
    Ok(((0..n).map(|c| x[c] / scale[c]).collect(), errors))
}

/// The volume law from the pressure equation alone (see `pressure_dynamics`): the values and
/// their standard errors. The smoothed flows average every flow sample of the window, so the
/// estimate does not rest on any one row's sample standing for its whole row.
pub fn volume_from_pressure_equation(
    s: &Smoothed,
    start: &PlantParameters,
    unknowns: &[Parameter],
    window_rows: usize,
) -> Result<(Vec<f64>, Vec<f64>), String> {
    pressure_dynamics_with_errors(s, start, unknowns, window_rows as f64)
}

/// The Lagrange equations per axis (as in `pneumatic_robot::physics::dynamics`), with
/// `Q = tau_muscle − b omega − tau_R tanh(omega/eps) + m g d_c (s1 c2, c1 s2)`:
/// axis 1: `I1 (c2² α1 − 2 s2 c2 ω1 ω2) + I3 (s2² α1 + 2 s2 c2 ω1 ω2) = Q1`, and
/// axis 2: `I2 α2 + (I1 − I3) s2 c2 ω1² = Q2`; each unknown's coefficient goes into the
/// regressor, everything known to the right-hand side.
fn mechanics(s: &Smoothed, start: &PlantParameters, unknowns: &[Parameter]) -> Result<Vec<f64>, String> {
    let plant = Plant::new(start.clone());
    let (body, friction, force) = (&start.body, &start.friction, &start.force);
    let i3 = body.inertia[2];
    let mut rows = Vec::new();
    let mut y = Vec::new();
    for k in 0..s.phi.len() {
        let (phi, w, a, p) = (s.phi[k], s.omega[k], s.alpha[k], s.p[k]);
        if phi.iter().any(|v| v.abs() >= start.stop.phi_stop) {
            continue;
        }
        let rot = Rotation::new(phi);
        let kin = plant.kinematics_at(&rot);
        let forces: [f64; 3] = std::array::from_fn(|i| force.force(kin.contraction[i], p[i]));
        // A slack muscle's tension is not linear in the coefficients: skip the sample.
        if forces.iter().any(|f| *f < 1.0) {
            continue;
        }
        let tau = kin.torques(forces);
        let lever = |i: usize| {
            let mut e = [0.0; 3];
            e[i] = 1.0;
            kin.torques(e)
        };
        let levers = [lever(0), lever(1), lever(2)];
        let (s1, c1) = phi[0].sin_cos();
        let (s2, c2) = phi[1].sin_cos();
        for j in 0..2 {
            let mut row = Vec::with_capacity(unknowns.len());
            // Left side minus right side = 0, as a sum of (coefficient · parameter) + known.
            let g1 = c2 * c2 * a[0] - 2.0 * s2 * c2 * w[0] * w[1];
            let g3 = s2 * s2 * a[0] + 2.0 * s2 * c2 * w[0] * w[1];
            let coupling = s2 * c2 * w[0] * w[0];
            let gravity = body.g * if j == 0 { s1 * c2 } else { c1 * s2 };
            let pressure_term: f64 = (0..3).map(|i| levers[i][j] * (p[i] - force.p_atm)).sum();
            // ∂tau_j/∂b1 = Σ_i lever_ij · (−dl_i).
            let stiffness_term: f64 = (0..3).map(|i| -levers[i][j] * kin.contraction[i]).sum();
            let coefficient = |q: Parameter| -> f64 {
                match (q, j) {
                    (Parameter::I1, 0) => g1,
                    (Parameter::I1, _) => coupling,
                    (Parameter::I2, 0) => 0.0,
                    (Parameter::I2, _) => a[1],
                    (Parameter::GravityMoment, _) => -gravity,
                    (Parameter::Viscous, _) => w[j],
                    (Parameter::Coulomb, _) => (w[j] / friction.eps).tanh(),
                    (Parameter::ForceA0, _) => -pressure_term,
                    (Parameter::ForceB1, _) => -stiffness_term,
                    _ => 0.0,
                }
            };
            // The equation's residual at the start values (zero for an exact model and exact
            // signals); the unknowns' start contributions come out of it, so the rows say
            // `Σ coefficient · unknown = −known`.
            let i3_term = if j == 0 { i3 * g3 } else { -i3 * coupling };
            let at_start = body.inertia[0] * coefficient(Parameter::I1)
                + body.inertia[1] * coefficient(Parameter::I2)
                + (body.mass * body.com_height) * coefficient(Parameter::GravityMoment)
                + friction.viscous * coefficient(Parameter::Viscous)
                + friction.coulomb * coefficient(Parameter::Coulomb)
                + i3_term
                - tau[j];
            let mut known = at_start;
            for q in unknowns {
                let c = coefficient(*q);
                row.push(c);
                known -= q.get(start) * c;
            }
            rows.push(row);
            y.push(-known);
        }
    }
    least_squares(&rows, &y)
}

/// Eq. 34 rearranged: `dp/dt (V + n p ∂V/∂p) + n p ∂V/∂dl · d(dl)/dt = n R T mdot_eff` with
/// `V = aV(dl)(p − p_atm) + bV(dl)` (eq. 35) is linear in the coefficients `bV_l`.
fn pressure_dynamics(s: &Smoothed, start: &PlantParameters, unknowns: &[Parameter]) -> Result<Vec<f64>, String> {
    pressure_dynamics_with_errors(s, start, unknowns, 1.0).map(|(x, _)| x)
}

fn pressure_dynamics_with_errors(
    s: &Smoothed,
    start: &PlantParameters,
    unknowns: &[Parameter],
    correlated_rows: f64,
) -> Result<(Vec<f64>, Vec<f64>), String> {
    let plant = Plant::new(start.clone());
    let (gas, vol, p_atm) = (&start.gas, &start.volume, start.force.p_atm);
    let rt = gas.r * gas.temperature;
    let mut rows = Vec::new();
    let mut y = Vec::new();
    let powers = |q: Parameter| match q {
        Parameter::VolumeB0 => 0,
        _ => 1,
    };
    for k in 0..s.phi.len() {
        let kin = plant.kinematics_at(&Rotation::new(s.phi[k]));
        let rate = kin.contraction_rate(s.omega[k]);
        for (i, &ddl) in rate.iter().enumerate() {
            let (p, dp, dl) = (s.p[k][i], s.dp[k][i], kin.contraction[i]);
            // Near the valve's pressure limits the flow fades over the taper band; the
            // smoothed flow there is least certain.
            if p > start.valve.p_max - 2.0 * start.valve.taper || p < start.valve.p_min + 2.0 * start.valve.taper {
                continue;
            }
            let (av, dav) = eval_with_derivative(&vol.a_v, dl);
            let (bv, dbv) = eval_with_derivative(&vol.b_v, dl);
            let lhs_start = dp * (av * (p - p_atm) + bv + gas.n * p * av) + gas.n * p * ddl * (dav * (p - p_atm) + dbv);
            let mut known = lhs_start - gas.n * rt * s.mdot_eff[k][i];
            let mut row = Vec::new();
            for q in unknowns {
                let l = powers(*q);
                let c = dp * dl.powi(l)
                    + if l == 0 {
                        0.0
                    } else {
                        gas.n * p * ddl * l as f64 * dl.powi(l - 1)
                    };
                row.push(c);
                known -= q.get(start) * c;
            }
            rows.push(row);
            y.push(-known);
        }
    }
    least_squares_with_errors(&rows, &y, correlated_rows)
}

/// Per axis: the RMS inertial torque `I_j α_j` of the recording (at the start inertias), and
/// the RMS torque that the pressure sensors' noise `sigma_p` stands for (`σ_p` times the
/// pressure's lever `∂τ_j/∂p_i`, summed over the muscles in quadrature), over the smoothed
/// samples.
pub fn inertial_and_pressure_noise_torques(
    s: &Smoothed,
    start: &PlantParameters,
    sigma_p: f64,
) -> ([f64; 2], [f64; 2]) {
    let plant = Plant::new(start.clone());
    let mut inertial = [0.0; 2];
    let mut noise = [0.0; 2];
    for k in 0..s.phi.len() {
        let kin = plant.kinematics_at(&Rotation::new(s.phi[k]));
        for j in 0..2 {
            inertial[j] += (start.body.inertia[j] * s.alpha[k][j]).powi(2);
            for i in 0..3 {
                let mut area = [0.0; 3];
                area[i] = pneumatic_robot::physics::polynomial::eval(&start.force.a, kin.contraction[i]);
                noise[j] += (kin.torques(area)[j] * sigma_p).powi(2);
            }
        }
    }
    let n = s.phi.len().max(1) as f64;
    (inertial.map(|v| (v / n).sqrt()), noise.map(|v| (v / n).sqrt()))
}
