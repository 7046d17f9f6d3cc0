//! Exact derivatives of the plant (forward-mode AD through the one generic model code) against
//! central finite differences of the f64 model, the dependency pattern the Model-Exchange
//! plant declares, and the linearisation at a static equilibrium against finite differences
//! and against expectations derived here from the formulas of docs/model.md §3.3 (docs/model.md §3, §9).

// Rows and columns of several matrices (AD, FD, the patterns) run together.
#![allow(clippy::needless_range_loop)]

use num_dual::Dual64;
use pneumatic_robot::physics::kinematics::sensor_length_changes;
use pneumatic_robot::physics::params::ValveModel;
use pneumatic_robot::physics::plant::{
    Plant, PlantTangent, StateVector, DERIVATIVE_DEPENDS_ON_INPUT, DERIVATIVE_DEPENDS_ON_STATE, STATE_DIM,
};
use pneumatic_robot::physics::PlantParameters;
use pneumatic_robot::simulation::linearization::linearize;

/// Scale of each variable: rad, rad/s, 1e5 Pa for the states, 1e-2 kg/s for the flows. The
/// finite-difference step is 1e-6 of it.
const STATE_SCALE: [f64; STATE_DIM] = [1.0, 1.0, 1.0, 1.0, 1e5, 1e5, 1e5];
const FLOW_SCALE: f64 = 1e-2;
const RELATIVE_STEP: f64 = 1e-6;

/// The largest admitted difference, relative to the output's largest sensitivity with each
/// variable taken in its scale (see [`compare`]). Central differences with a step of 1e-6 of
/// the scale have a truncation error of about (1e-6)²·(scaled third derivative)/6, some 1e-12
/// relative here (the sharpest curvature, the friction's tanh with eps = 0.01 rad/s, is
/// saturated at these velocities), and a rounding error of about ε·|f|/h ≈ 1e-16/1e-6 = 1e-10
/// relative to the output's size; 1e-6 leaves a wide margin and still catches any wrong term
/// (a missing chain-rule factor is an O(1) error).
const TOLERANCE: f64 = 1e-6;

/// The 22 outputs compared: derivatives (7), F (3), dl (3), tau (2), tau_f (2), mdot_eff (3),
/// dX10, dX11 (2).
const OUTPUTS: usize = 22;
const OUTPUT_NAMES: [&str; OUTPUTS] = [
    "der(phi1)",
    "der(phi2)",
    "der(omega1)",
    "der(omega2)",
    "der(p1)",
    "der(p2)",
    "der(p3)",
    "F1",
    "F2",
    "F3",
    "dl1",
    "dl2",
    "dl3",
    "tau1",
    "tau2",
    "tau_f1",
    "tau_f2",
    "mdot_eff1",
    "mdot_eff2",
    "mdot_eff3",
    "dX10",
    "dX11",
];
const VARIABLE_NAMES: [&str; 10] = [
    "phi1", "phi2", "omega1", "omega2", "p1", "p2", "p3", "mdot1", "mdot2", "mdot3",
];

/// Everything the f64 model computes that has a tangent, flattened in [`OUTPUT_NAMES`] order.
fn values(plant: &Plant, x: &StateVector, mdot: &[f64; 3]) -> [f64; OUTPUTS] {
    let e = plant.evaluate(x, mdot);
    let o = e.outputs;
    let s = sensor_length_changes(&plant.params.geometry, [x[0], x[1]]);
    let parts: [&[f64]; 7] = [
        &e.derivative,
        &o.force,
        &o.kinematics.contraction,
        &o.muscle_torque,
        &o.friction_torque,
        &o.mdot_effective,
        &s,
    ];
    flatten(parts)
}

fn flatten(parts: [&[f64]; 7]) -> [f64; OUTPUTS] {
    let mut out = [0.0; OUTPUTS];
    for (slot, v) in out.iter_mut().zip(parts.iter().flat_map(|p| p.iter())) {
        *slot = *v;
    }
    out
}

fn tangent_values(t: &PlantTangent) -> [f64; OUTPUTS] {
    flatten([
        &t.derivative,
        &t.force,
        &t.contraction,
        &t.muscle_torque,
        &t.friction_torque,
        &t.mdot_effective,
        &t.sensor_change,
    ])
}

fn scale(j: usize) -> f64 {
    if j < STATE_DIM {
        STATE_SCALE[j]
    } else {
        FLOW_SCALE
    }
}

fn perturbed(x: &StateVector, mdot: &[f64; 3], j: usize, h: f64) -> (StateVector, [f64; 3]) {
    let (mut x, mut m) = (*x, *mdot);
    if j < STATE_DIM {
        x[j] += h;
    } else {
        m[j - STATE_DIM] += h;
    }
    (x, m)
}

/// Central finite differences of all outputs along variable `j` (0..7 states, 7..10 flows).
fn finite_difference(plant: &Plant, x: &StateVector, mdot: &[f64; 3], j: usize) -> [f64; OUTPUTS] {
    let h = RELATIVE_STEP * scale(j);
    let (xp, mp) = perturbed(x, mdot, j, h);
    let (xm, mm) = perturbed(x, mdot, j, -h);
    let (fp, fm) = (values(plant, &xp, &mp), values(plant, &xm, &mm));
    std::array::from_fn(|i| (fp[i] - fm[i]) / (2.0 * h))
}

/// An operating point of the tests.
struct Point {
    name: &'static str,
    iso6358: bool,
    x: StateVector,
    mdot: [f64; 3],
    /// Entries `(output, variable)` that are zero here although structurally present, with why.
    expected_zero: &'static [(usize, usize)],
}

/// Off-equilibrium points: every state and flow away from zero, the kinks (slack, taper ends,
/// valve switches, end stops) at least 1000 steps away.
fn points() -> Vec<Point> {
    vec![
        Point {
            name: "moving, mid pressures",
            iso6358: false,
            x: [0.21, -0.13, 1.3, -0.7, 4.2e5, 5.5e5, 4.6e5],
            mdot: [3e-3, -2e-3, 4.5e-3],
            expected_zero: &[],
        },
        Point {
            // Muscle 2 stretched beyond its nominal length: in tension at 1.6 bar.
            name: "large angles, fast, wide pressures",
            iso6358: false,
            x: [-0.3, 0.28, -2.0, 1.5, 6.8e5, 1.6e5, 6.0e5],
            mdot: [-5e-3, 1e-3, -3e-3],
            expected_zero: &[],
        },
        Point {
            // p1 2000 Pa below the 8 bar supply, inside the 5000 Pa taper band, filling.
            name: "near the supply limit (taper band)",
            iso6358: false,
            x: [0.05, 0.17, 0.4, -1.1, 8e5 - 2000.0, 4.5e5, 5.5e5],
            mdot: [4e-3, -1.5e-3, 2e-3],
            expected_zero: &[],
        },
        Point {
            // Muscle 3 at 1.5 bar absolute and contracted: F3 < 0 (asserted), tension 0, so
            // p3 does not act on the plate.
            name: "slack muscle 3",
            iso6358: false,
            x: [0.12, 0.2, -0.9, 0.6, 5.5e5, 4.0e5, 1.5e5],
            mdot: [-2.5e-3, 3.5e-3, 1e-3],
            expected_zero: &[(2, 6), (3, 6), (13, 6), (14, 6)],
        },
        Point {
            // ISO 6358: muscle 1 fills from the supply subsonically (ratio 0.875) with the
            // command binding; muscle 2 vents subsonically (ratio 0.4) and muscle 3 choked
            // (ratio 1/6) with the valve capacity binding (asserted), so der(p2), der(p3) and
            // their mdot_eff do not depend on their commands.
            name: "ISO 6358 valve",
            iso6358: true,
            x: [-0.28, 0.27, 0.8, 1.9, 7.0e5, 2.5e5, 6.0e5],
            mdot: [5e-3, -5e-3, -1.25e-2],
            expected_zero: &[(5, 8), (18, 8), (6, 9), (19, 9)],
        },
        Point {
            // phi1 beyond the 0.35 rad end stop: the spring–damper acts.
            name: "in the end stop",
            iso6358: false,
            x: [0.37, -0.05, 0.5, -0.3, 4.0e5, 5.0e5, 5.5e5],
            mdot: [1e-3, 2e-3, -1e-3],
            expected_zero: &[],
        },
    ]
}

fn plant_for(point: &Point) -> Plant {
    let mut params = PlantParameters::default();
    if point.iso6358 {
        params.valve.model = ValveModel::Iso6358;
    }
    Plant::new(params)
}

/// The largest difference `|AD − FD|·s_j / max_k |AD_ik|·s_k` over one point: each column in
/// its variable's scale, relative to the output's largest scaled sensitivity.
struct Worst {
    error: f64,
    at: String,
}

fn compare(point: &Point, ad: &[[f64; 10]; OUTPUTS], fd: &[[f64; 10]; OUTPUTS], worst: &mut Worst) {
    for i in 0..OUTPUTS {
        let row_scale = (0..10).map(|j| (ad[i][j] * scale(j)).abs()).fold(0.0, f64::max);
        if row_scale == 0.0 {
            // A constant output here (e.g. der(phi) along p): the differences must vanish too.
            assert!(
                fd[i].iter().all(|v| *v == 0.0),
                "{}: {} {:?}",
                point.name,
                OUTPUT_NAMES[i],
                fd[i]
            );
            continue;
        }
        for j in 0..10 {
            let error = (ad[i][j] - fd[i][j]).abs() * scale(j) / row_scale;
            if error > worst.error {
                worst.error = error;
                worst.at = format!(
                    "{}: d{}/d{} AD {:e} FD {:e}",
                    point.name, OUTPUT_NAMES[i], VARIABLE_NAMES[j], ad[i][j], fd[i][j]
                );
            }
            assert!(
                error <= TOLERANCE,
                "{}: d{}/d{}: AD {:e} vs FD {:e} (relative {error:e})",
                point.name,
                OUTPUT_NAMES[i],
                VARIABLE_NAMES[j],
                ad[i][j],
                fd[i][j]
            );
        }
    }
}

#[test]
fn ad_matches_central_finite_differences_at_off_equilibrium_points() {
    let mut worst = Worst {
        error: 0.0,
        at: String::new(),
    };
    for point in points() {
        let plant = plant_for(&point);
        let (x, mdot) = (point.x, point.mdot);
        // The premises of the points hold.
        let out = plant.outputs(&x, &mdot);
        if point.name.starts_with("slack") {
            assert!(out.force[2] < -5.0, "muscle 3 not slack: {:?}", out.force);
        } else {
            assert!(out.force.iter().all(|f| *f > 5.0), "{}: {:?}", point.name, out.force);
        }
        if point.iso6358 {
            let eff = out.mdot_effective;
            assert_eq!(eff[0], mdot[0]);
            assert!(
                eff[1] > mdot[1] + 1e-4 && eff[2] > mdot[2] + 1e-4,
                "capacity not binding: {eff:?}"
            );
        }

        // Every output's tangent along each variable, from directional derivatives.
        let mut ad = [[0.0; 10]; OUTPUTS];
        let mut fd = [[0.0; 10]; OUTPUTS];
        for j in 0..10 {
            let (mut dx, mut dm) = ([0.0; STATE_DIM], [0.0; 3]);
            if j < STATE_DIM {
                dx[j] = 1.0;
            } else {
                dm[j - STATE_DIM] = 1.0;
            }
            let t = tangent_values(&plant.directional_derivative(&x, &mdot, &dx, &dm));
            let f = finite_difference(&plant, &x, &mdot, j);
            for i in 0..OUTPUTS {
                ad[i][j] = t[i];
                fd[i][j] = f[i];
            }
        }
        compare(&point, &ad, &fd, &mut worst);

        // The Jacobians are the same directional derivatives.
        let (a, b) = plant.jacobians(&x, &mdot);
        for i in 0..STATE_DIM {
            for j in 0..STATE_DIM {
                assert_eq!(a[i][j], ad[i][j], "{}: A[{i}][{j}]", point.name);
            }
            for k in 0..3 {
                assert_eq!(b[i][k], ad[i][STATE_DIM + k], "{}: B[{i}][{k}]", point.name);
            }
        }

        // A tangent along a combination is the combination of the tangents (linearity).
        let dx = [0.3, -0.2, 0.5, 0.1, 2e4, -1e4, 3e4];
        let dm = [1e-3, -2e-3, 5e-4];
        let t = tangent_values(&plant.directional_derivative(&x, &mdot, &dx, &dm));
        for i in 0..OUTPUTS {
            let combined: f64 = (0..10)
                .map(|j| ad[i][j] * if j < STATE_DIM { dx[j] } else { dm[j - STATE_DIM] })
                .sum();
            let size = (0..10).map(|j| (ad[i][j] * scale(j)).abs()).fold(1e-300, f64::max);
            assert!(
                (t[i] - combined).abs() <= 1e-12 * size,
                "{}: {}",
                point.name,
                OUTPUT_NAMES[i]
            );
        }
    }
    println!(
        "largest AD-vs-FD difference (relative to the output's largest scaled sensitivity): {:.3e} at {}",
        worst.error, worst.at
    );
    assert!(worst.error <= TOLERANCE);
}

#[test]
fn dual_evaluation_has_the_f64_values_as_real_parts() {
    // The same generic function: the dual numbers' real parts are the f64 results.
    for point in points() {
        let plant = plant_for(&point);
        let f = plant.evaluate(&point.x, &point.mdot);
        let xd = point.x.map(Dual64::from);
        let md = point.mdot.map(Dual64::from);
        let d = plant.evaluate(&xd, &md);
        for i in 0..STATE_DIM {
            let (a, b) = (f.derivative[i], d.derivative[i].re);
            assert!(
                (a - b).abs() <= 1e-14 * a.abs().max(1e-300),
                "{}: {i}: {a:e} vs {b:e}",
                point.name
            );
        }
        assert_eq!(f.outputs.force, d.outputs.force.map(|v| v.re));
        assert_eq!(f.outputs.kinematics.length, d.outputs.kinematics.length.map(|v| v.re));
    }
}

#[test]
fn jacobian_sparsity_is_the_declared_dependency_pattern() {
    for point in points() {
        let plant = plant_for(&point);
        let (a, b) = plant.jacobians(&point.x, &point.mdot);
        for i in 0..STATE_DIM {
            for j in 0..STATE_DIM + 3 {
                let (value, declared) = if j < STATE_DIM {
                    (a[i][j], DERIVATIVE_DEPENDS_ON_STATE[i][j])
                } else {
                    (b[i][j - STATE_DIM], DERIVATIVE_DEPENDS_ON_INPUT[i][j - STATE_DIM])
                };
                let name = format!("{}: d{}/d{}", point.name, OUTPUT_NAMES[i], VARIABLE_NAMES[j]);
                if !declared {
                    assert_eq!(value, 0.0, "{name} is not declared but is {value:e}");
                } else if point.expected_zero.contains(&(i, j)) {
                    assert_eq!(value, 0.0, "{name} should vanish at this point");
                } else {
                    assert!(value != 0.0 && value.is_finite(), "{name} is declared but {value:e}");
                }
            }
        }
    }
    // The pattern in words (docs/model.md §9's exact dependencies).
    for j in 0..STATE_DIM {
        assert_eq!(DERIVATIVE_DEPENDS_ON_STATE[0][j], j == 2);
        assert_eq!(DERIVATIVE_DEPENDS_ON_STATE[1][j], j == 3);
        assert!(DERIVATIVE_DEPENDS_ON_STATE[2][j] && DERIVATIVE_DEPENDS_ON_STATE[3][j]);
        for i in 0..3 {
            assert_eq!(DERIVATIVE_DEPENDS_ON_STATE[4 + i][j], j < 4 || j == 4 + i);
        }
    }
    for (i, row) in DERIVATIVE_DEPENDS_ON_INPUT.iter().enumerate() {
        for (k, &d) in row.iter().enumerate() {
            assert_eq!(d, i == 4 + k);
        }
    }
}

/// docs/model.md §3.3 written out: `n R T / (V + n p ∂V/∂p)` with `V = aV0 (p − p_atm) + Σ bV_l dl^l`
/// (the default `aV` has only `aV0`), `∂V/∂p = aV0`.
fn gas_law_gain(p: f64, dl: f64) -> f64 {
    let (n, r, t, p_atm) = (1.26, 287.0, 294.0, 1.0e5);
    let av0 = 2e-12;
    let bv = [2.457e-5, 9.112e-4, -5.951e-3, 2.507e-3];
    let v = av0 * (p - p_atm) + bv.iter().enumerate().map(|(l, b)| b * dl.powi(l as i32)).sum::<f64>();
    n * r * t / (v + n * p * av0)
}

/// Contractions at pose `phi` from docs/model.md §3.1 written out: `R = Rx(phi1) Ry(phi2)`, base and top
/// points at radius 0.05 m and angles 90°, 210°, 330°, joint centre at h = 0.2725 m, chain
/// 0.04 m, L0 = 0.25 m.
fn spec_contractions(phi: [f64; 2]) -> [f64; 3] {
    let (s1, c1) = phi[0].sin_cos();
    let (s2, c2) = phi[1].sin_cos();
    let r = [[c2, 0.0, s2], [s1 * s2, c1, -s1 * c2], [-c1 * s2, s1, c1 * c2]];
    std::array::from_fn(|i| {
        let g = (90.0 + 120.0 * i as f64).to_radians();
        let d = [0.05 * g.cos(), 0.05 * g.sin(), 0.0];
        let a = d;
        let s: [f64; 3] =
            std::array::from_fn(|k| (0..3).map(|m| r[k][m] * d[m]).sum::<f64>() + [0.0, 0.0, 0.2725][k] - a[k]);
        let l = (s[0] * s[0] + s[1] * s[1] + s[2] * s[2]).sqrt();
        0.25 - (l - 0.04)
    })
}

#[test]
fn linearization_at_static_equilibrium() {
    let params = PlantParameters::default();
    let plant = Plant::new(params.clone());
    for phi in [[0.0, 0.0], [0.2, -0.1], [-0.25, 0.15]] {
        let lin = linearize(&params, phi, 50.0).unwrap();
        let (x0, u0) = (lin.x0, lin.u0);
        assert_eq!([x0[0], x0[1], x0[2], x0[3]], [phi[0], phi[1], 0.0, 0.0]);
        assert_eq!(u0, [0.0; 3]);

        // A fixed point.
        let f = plant.derivatives(&x0, &u0);
        for (k, v) in f.iter().enumerate() {
            let tolerance = if k < 4 { 1e-9 } else { 1e-6 };
            assert!(v.abs() < tolerance, "{phi:?}: f[{k}] = {v:e}");
        }

        // A and B against central differences of Plant::derivatives (B at mdot = 0: both
        // sides have the slope 1 of the valve inside its limits).
        let mut worst: f64 = 0.0;
        for j in 0..STATE_DIM + 3 {
            let h = RELATIVE_STEP * scale(j);
            let (xp, mp) = perturbed(&x0, &u0, j, h);
            let (xm, mm) = perturbed(&x0, &u0, j, -h);
            let (fp, fm) = (plant.derivatives(&xp, &mp), plant.derivatives(&xm, &mm));
            for i in 0..STATE_DIM {
                let fd = (fp[i] - fm[i]) / (2.0 * h);
                let ad = if j < STATE_DIM {
                    lin.a[i][j]
                } else {
                    lin.b[i][j - STATE_DIM]
                };
                let row_scale = (0..STATE_DIM)
                    .map(|k| (lin.a[i][k] * scale(k)).abs())
                    .chain((0..3).map(|k| (lin.b[i][k] * FLOW_SCALE).abs()))
                    .fold(0.0, f64::max);
                if row_scale == 0.0 {
                    assert_eq!(fd, 0.0);
                    continue;
                }
                let error = (ad - fd).abs() * scale(j) / row_scale;
                worst = worst.max(error);
                assert!(error <= TOLERANCE, "{phi:?}: [{i}][{j}] AD {ad:e} FD {fd:e}");
            }
        }
        println!("linearisation at {phi:?}: largest A, B difference to FD {worst:.3e}");

        // No flow and the joint at rest: the pressures do not act on the pressure rates, the
        // pressure block of A is zero (with the joint locked, pure integrators).
        for i in 4..STATE_DIM {
            for j in 4..STATE_DIM {
                assert_eq!(lin.a[i][j], 0.0, "{phi:?}: dp{}/dp{}", i - 3, j - 3);
            }
        }
        // B[p_i][mdot_i] = n R T / (V_i + n p_i ∂V/∂p), from the formulas of docs/model.md §3.3.
        let dl = spec_contractions(phi);
        for i in 0..3 {
            let expected = gas_law_gain(x0[4 + i], dl[i]);
            let got = lin.b[4 + i][i];
            assert!(
                (got - expected).abs() <= 1e-9 * expected,
                "{phi:?}: B[p{}][mdot{}] {got:e} vs {expected:e}",
                i + 1,
                i + 1
            );
            for k in 0..3 {
                if k != i {
                    assert_eq!(lin.b[4 + i][k], 0.0);
                }
            }
        }
        if phi == [0.0, 0.0] {
            for v in dl {
                assert!((v - 0.0175).abs() < 1e-12, "{dl:?}");
            }
        }
        // C selects phi and p, D = 0.
        for (row, state) in [0, 1, 4, 5, 6].into_iter().enumerate() {
            for j in 0..STATE_DIM {
                assert_eq!(lin.c[row][j], if j == state { 1.0 } else { 0.0 });
            }
            assert_eq!(lin.d[row], [0.0; 3]);
        }

        // Eigenvalues: the kernel of A at rest is {omega = 0, torques balanced}: 5 − 2 = 3
        // zero eigenvalues (pressure changes that keep the plate balanced); the other four are
        // the two axes' damped pneumatic-spring modes, stable.
        let scale_max = lin.eigenvalues.iter().map(|l| l.norm()).fold(0.0, f64::max);
        let zeros = lin.eigenvalues.iter().filter(|l| l.norm() < 1e-9 * scale_max).count();
        assert_eq!(zeros, 3, "{phi:?}: {:?}", lin.eigenvalues);
        for l in lin.eigenvalues.iter().filter(|l| l.norm() >= 1e-9 * scale_max) {
            assert!(l.re < 0.0, "{phi:?}: unstable {l}");
        }
        println!("eigenvalues at {phi:?}: {:?}", lin.eigenvalues);
    }
}

#[test]
fn derivatives_stay_finite_far_from_the_operating_range() {
    // Fast motion (omega/eps = 2000, where a sinh/cosh tanh overflows), the end stops, a hard
    // valve limit and empty muscles.
    let plant = Plant::new(PlantParameters::default());
    for (x, mdot) in [
        ([0.1, -0.1, 20.0, -15.0, 5e5, 5e5, 5e5], [1e-3, -1e-3, 0.0]),
        ([0.5, -0.5, 0.0, 0.0, 8e5, 1e5, 1e5], [0.02, -0.02, f64::NAN]),
    ] {
        let (a, b) = plant.jacobians(&x, &mdot);
        assert!(
            a.iter().flatten().chain(b.iter().flatten()).all(|v| v.is_finite()),
            "{a:?} {b:?}"
        );
    }
}
