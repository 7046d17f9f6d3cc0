//! Kinematics of the universal joint, the muscles and the potentiometers (docs/model.md §3.1, eqs. 1, 8–11,
//! 21–26).

use super::params::Geometry;
use super::scalar::Scalar;
use nalgebra::{Matrix3, Vector3};

/// Rotation of system 3 relative to system 1, `R = Rx(phi1)·Ry(phi2)` (eq. 1), by the sines
/// and cosines of the two angles. Products with `R` and its partial derivatives are written
/// out in closed form ([`Self::rotate_with_partials`]) rather than built as matrices: the
/// muscle and sensor kinematics run in every derivative evaluation, and the closed form costs
/// a fifth of the matrix products. Generic over the [`Scalar`] (`f64` unless said otherwise).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Rotation<T: Scalar = f64> {
    /// `sin phi_j` and `cos phi_j`.
    pub sin: [T; 2],
    pub cos: [T; 2],
}

/// `sin x` and `cos x`: for |x| ≤ π/4 the minimax polynomials of fdlibm's kernels
/// (`__kernel_sin`, `__kernel_cos`, Sun Microsystems 1993, freely distributable; error below one
/// ulp there, the cosine in its compensated form `w + ((1 − w) − x²/2 + x⁴ C(x²))`, `w = 1 − x²/2`),
/// libm beyond. The joint angles stay within the end stops (0.35 rad) and the trajectories are
/// reduced to this interval first ([`sin_cos_reduced`]); this costs a third of a Taylor
/// polynomial to rounding and a sixth of libm's `sincos`, in every derivative evaluation.
#[inline(always)]
#[allow(clippy::excessive_precision)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    if x.abs() > std::f64::consts::FRAC_PI_4 || x.is_nan() {
        return x.sin_cos();
    }
    // The published decimal digits of fdlibm's coefficients (they round to its bit patterns).
    const S1: f64 = -1.666_666_666_666_663_243_48e-1;
    const S2: f64 = 8.333_333_333_322_489_461_24e-3;
    const S3: f64 = -1.984_126_982_985_794_931_34e-4;
    const S4: f64 = 2.755_731_370_707_006_767_89e-6;
    const S5: f64 = -2.505_076_025_340_686_341_95e-8;
    const S6: f64 = 1.589_690_995_211_550_102_21e-10;
    const C1: f64 = 4.166_666_666_666_660_190_37e-2;
    const C2: f64 = -1.388_888_888_887_410_957_49e-3;
    const C3: f64 = 2.480_158_728_947_672_941_78e-5;
    const C4: f64 = -2.755_731_435_139_066_330_35e-7;
    const C5: f64 = 2.087_572_321_298_174_827_90e-9;
    const C6: f64 = -1.135_964_755_778_819_482_65e-11;
    let z = x * x;
    let sin = x + z * x * (S1 + z * (S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)))));
    let r = z * z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6)))));
    let half = 0.5 * z;
    let w = 1.0 - half;
    let cos = w + (((1.0 - w) - half) + r);
    (sin, cos)
}

/// `sin x` and `cos x` for any argument (the trajectories' `2π f t`): reduced by the nearest
/// multiple `k π/2` (Cody–Waite, π/2 in two parts, exact to rounding for |x| < 1e5) to
/// |r| ≤ π/4, where [`sin_cos`]'s polynomial applies, then rotated by the quadrant `k mod 4`.
/// Beyond 1e5 rad, libm. A third of libm's instructions.
#[inline(always)]
#[allow(clippy::excessive_precision)]
pub fn sin_cos_reduced(x: f64) -> (f64, f64) {
    // π/2 = PIO2_HI + PIO2_LO with PIO2_HI's last 20 mantissa bits zero (fdlibm's pio2_1,
    // pio2_1t), so k·PIO2_HI is exact for |k| < 2^20.
    const PIO2_HI: f64 = 1.570_796_326_734_125_614_17;
    const PIO2_LO: f64 = 6.077_100_506_506_192_249_32e-11;
    if x.abs() >= 1e5 || x.is_nan() {
        return x.sin_cos();
    }
    // Round to nearest by the 1.5·2^52 trick (exact for |x·2/π| < 2^51; `f64::round` is a libm
    // call without SSE4.1). Ties may round either way: both quadrants are then valid.
    const ROUNDER: f64 = 6_755_399_441_055_744.0;
    let k = (x * std::f64::consts::FRAC_2_PI + ROUNDER) - ROUNDER;
    let r = (x - k * PIO2_HI) - k * PIO2_LO;
    let (s, c) = sin_cos(r);
    match (k as i64).rem_euclid(4) {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

impl<T: Scalar> Rotation<T> {
    #[inline]
    pub fn new(phi: [T; 2]) -> Self {
        let (s1, c1) = phi[0].sin_cos();
        let (s2, c2) = phi[1].sin_cos();
        Self {
            sin: [s1, s2],
            cos: [c1, c2],
        }
    }

    /// `R v`, `∂R/∂phi1 v` and `∂R/∂phi2 v` for a vector `v` fixed in system 3. With
    /// `Ry(phi2) v = (u, v_y, w)`, `u = c2 v_x + s2 v_z`, `w = −s2 v_x + c2 v_z`:
    /// `R v = (u, c1 v_y − s1 w, s1 v_y + c1 w)`; `∂/∂phi1` rotates the last two components
    /// by a quarter turn, `(0, −s1 v_y − c1 w, c1 v_y − s1 w)`; `∂/∂phi2` replaces
    /// `(u, w)` by `(w, −u)`: `(w, s1 u, −c1 u)`.
    #[inline]
    pub fn rotate_with_partials(&self, v: &Vector3<f64>) -> (Vector3<T>, Vector3<T>, Vector3<T>) {
        let ([s1, s2], [c1, c2]) = (self.sin, self.cos);
        let (vx, vy, vz) = (v.x, v.y, v.z);
        let u = c2 * vx + s2 * vz;
        let w = c2 * vz - s2 * vx;
        let rotated = Vector3::new(u, c1 * vy - s1 * w, s1 * vy + c1 * w);
        let d1 = Vector3::new(T::zero(), -(s1 * vy) - c1 * w, c1 * vy - s1 * w);
        let d2 = Vector3::new(w, s1 * u, -(c1 * u));
        (rotated, d1, d2)
    }

    /// `R v` alone.
    #[inline]
    pub fn rotate(&self, v: &Vector3<f64>) -> Vector3<T> {
        let ([s1, s2], [c1, c2]) = (self.sin, self.cos);
        let u = c2 * v.x + s2 * v.z;
        let w = c2 * v.z - s2 * v.x;
        Vector3::new(u, c1 * v.y - s1 * w, s1 * v.y + c1 * w)
    }
}

impl Rotation<f64> {
    /// The rotation at `phi`, from this one at `base` when the two are close: by the addition
    /// theorems with the sine and cosine of the small differences `δ_j = phi_j − base_j`
    /// (Taylor polynomials to δ⁷, truncation below 3e-21 for |δ| ≤ 0.01 rad), which costs a
    /// fifth of [`sin_cos`]. The stages of one integration step and the Newton iterates of one
    /// sample lie within 1e-3 rad of each other. Farther away, [`Rotation::new`].
    #[inline(always)]
    pub fn near(&self, base: [f64; 2], phi: [f64; 2]) -> Self {
        self.try_near(base, phi).unwrap_or_else(|| Self::new(phi))
    }

    /// [`Self::near`] where it applies (within 0.01 rad of `base` in both angles), else `None`:
    /// for a caller that then moves its base to `phi`.
    #[inline(always)]
    pub fn try_near(&self, base: [f64; 2], phi: [f64; 2]) -> Option<Self> {
        let delta = [phi[0] - base[0], phi[1] - base[1]];
        if !(delta[0].abs() <= 0.01 && delta[1].abs() <= 0.01) {
            return None;
        }
        let mut sin = [0.0; 2];
        let mut cos = [0.0; 2];
        for j in 0..2 {
            let (d, z) = (delta[j], delta[j] * delta[j]);
            let sin_d = d * (1.0 + z * (-1.0 / 6.0 + z * (1.0 / 120.0 + z * (-1.0 / 5040.0))));
            let cos_d = 1.0 + z * (-0.5 + z * (1.0 / 24.0 + z * (-1.0 / 720.0)));
            sin[j] = self.sin[j] * cos_d + self.cos[j] * sin_d;
            cos[j] = self.cos[j] * cos_d - self.sin[j] * sin_d;
        }
        Some(Self { sin, cos })
    }

    /// The matrix `R` (for tests and one-off use; the model code uses the closed forms).
    pub fn matrix(&self) -> Matrix3<f64> {
        Matrix3::from_columns(&[Vector3::x(), Vector3::y(), Vector3::z()].map(|e| self.rotate(&e)))
    }

    /// `∂R/∂phi1` and `∂R/∂phi2` as matrices (for tests).
    pub fn partial_matrices(&self) -> (Matrix3<f64>, Matrix3<f64>) {
        let columns = [Vector3::x(), Vector3::y(), Vector3::z()].map(|e| self.rotate_with_partials(&e));
        (
            Matrix3::from_columns(&columns.map(|c| c.1)),
            Matrix3::from_columns(&columns.map(|c| c.2)),
        )
    }
}

/// Muscle vectors, lengths and their derivatives at one pose.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MuscleKinematics<T = f64> {
    /// Base-to-top distance `l_i = |s_i|` including the connector, m (eq. 11).
    pub length: [T; 3],
    /// `∂l_i/∂phi_j`, m/rad: row i, column j.
    pub dlength_dphi: [[T; 2]; 3],
    /// Contraction `dl_i = L0 − (l_i − l_c)`, m.
    pub contraction: [T; 3],
}

impl<T: Scalar> MuscleKinematics<T> {
    /// Contraction rate `d(dl_i)/dt = −(∂l_i/∂phi)·omega`.
    pub fn contraction_rate(&self, omega: [T; 2]) -> [T; 3] {
        std::array::from_fn(|i| -(self.dlength_dphi[i][0] * omega[0] + self.dlength_dphi[i][1] * omega[1]))
    }

    /// Generalised muscle torques by virtual work, `tau_j = −Σ_i F_i ∂l_i/∂phi_j` (docs/model.md §3.4).
    /// `forces` are the forces acting on the plate (already clipped at zero for slack muscles).
    pub fn torques(&self, forces: [T; 3]) -> [T; 2] {
        // Written out: the f64 `Iterator::sum` it replaces starts at −0.0, and −0.0 + a = a.
        let d = &self.dlength_dphi;
        std::array::from_fn(|j| -(forces[0] * d[0][j] + forces[1] * d[1][j] + forces[2] * d[2][j]))
    }
}

/// `|v|` as nalgebra's `norm()` computes it for `f64` (`√(0 + v·v)`, and `0 + x = x` for the
/// non-negative `x = v·v`), for any [`Scalar`].
#[inline]
fn norm<T: Scalar>(v: &Vector3<T>) -> T {
    v.dot(v).sqrt()
}

/// A parameter vector in the scalar type of the evaluation.
#[inline]
fn lift<T: Scalar>(v: &Vector3<f64>) -> Vector3<T> {
    v.map(T::from)
}

/// Attachment points of muscle i: base `a_i` in system 1 and top `d_i` in system 3.
pub fn attachment_points(g: &Geometry, i: usize) -> (Vector3<f64>, Vector3<f64>) {
    let (s, c) = g.gamma[i].sin_cos();
    let base = Vector3::new(g.r_base * c, g.r_base * s, 0.0);
    let top = Vector3::new(g.r_top * c, g.r_top * s, g.z_top);
    (base, top)
}

/// Joint centre `o = (0, 0, h)` in system 1.
pub fn joint_centre(g: &Geometry) -> Vector3<f64> {
    Vector3::new(0.0, 0.0, g.joint_height())
}

/// The muscle attachment points and lengths of a geometry, precomputed once (the angles
/// `gamma_i` cost a sine and cosine each, and the muscle kinematics run in every derivative
/// evaluation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Attachments {
    pub joint_centre: Vector3<f64>,
    /// `o − a_i`: from the base point of muscle i to the joint centre.
    pub base_to_centre: [Vector3<f64>; 3],
    pub base: [Vector3<f64>; 3],
    pub top: [Vector3<f64>; 3],
    pub nominal_length: f64,
    pub connector_length: f64,
}

impl Attachments {
    pub fn new(g: &Geometry) -> Self {
        let points: [(Vector3<f64>, Vector3<f64>); 3] = std::array::from_fn(|i| attachment_points(g, i));
        let centre = joint_centre(g);
        Self {
            joint_centre: centre,
            base_to_centre: points.map(|p| centre - p.0),
            base: points.map(|p| p.0),
            top: points.map(|p| p.1),
            nominal_length: g.nominal_length,
            connector_length: g.connector_length,
        }
    }

    /// Muscle lengths, contractions and the analytic `∂l/∂phi` at the pose of `rot`
    /// (eqs. 8–11).
    // Always inlined: out of line, its result travelled through memory in every evaluation.
    #[inline(always)]
    pub fn muscles<T: Scalar>(&self, rot: &Rotation<T>) -> MuscleKinematics<T> {
        let zero = T::zero();
        let mut k = MuscleKinematics {
            length: [zero; 3],
            dlength_dphi: [[zero; 2]; 3],
            contraction: [zero; 3],
        };
        let ([s1, s2], [c1, c2]) = (rot.sin, rot.cos);
        for i in 0..3 {
            // R d = (u, y, z) with u = c2 d_x + s2 d_z, w = c2 d_z − s2 d_x, y = c1 d_y − s1 w,
            // z = s1 d_y + c1 w (see `Rotation::rotate_with_partials`); ∂(R d)/∂phi1 = (0, −z, y)
            // and ∂(R d)/∂phi2 = (w, s1 u, −c1 u). Written out in scalars: a third fewer
            // operations than through the vectors, in every derivative evaluation.
            let d = &self.top[i];
            let a = &self.base_to_centre[i];
            let u = c2 * d.x + s2 * d.z;
            let w = c2 * d.z - s2 * d.x;
            let y = c1 * d.y - s1 * w;
            let z = s1 * d.y + c1 * w;
            let (sx, sy, sz) = (u + a.x, y + a.y, z + a.z);
            let l = (sx * sx + sy * sy + sz * sz).sqrt();
            k.length[i] = l;
            // ∂l/∂phi_j = s·(∂R/∂phi_j d) / l
            let inverse = T::one() / l;
            k.dlength_dphi[i] = [
                (sz * y - sy * z) * inverse,
                (sx * w + u * (s1 * sy - c1 * sz)) * inverse,
            ];
            k.contraction[i] = T::from(self.nominal_length) - (l - self.connector_length);
        }
        k
    }
}

/// Muscle lengths, contractions and the analytic `∂l/∂phi` at pose `phi` (eqs. 8–11); for
/// repeated use, keep an [`Attachments`].
pub fn muscles<T: Scalar>(g: &Geometry, rot: &Rotation<T>) -> MuscleKinematics<T> {
    Attachments::new(g).muscles(rot)
}

/// Potentiometer lengths `X_j = |o + R t_j − b_j|` (eqs. 21–26) and their Jacobian
/// `∂X_j/∂phi_k` (row j, column k).
#[inline(always)]
pub fn sensor_lengths_with_jacobian<T: Scalar>(g: &Geometry, rot: &Rotation<T>) -> ([T; 2], [[T; 2]; 2]) {
    let o = lift(&joint_centre(g));
    let mut x = [T::zero(); 2];
    let mut jac = [[T::zero(); 2]; 2];
    for j in 0..2 {
        let (rt, d1, d2) = rot.rotate_with_partials(&Vector3::from(g.sensor_top[j]));
        let v = o + rt - lift(&Vector3::from(g.sensor_base[j]));
        let len = norm(&v);
        x[j] = len;
        let inverse = T::one() / len;
        jac[j] = [v.dot(&d1) * inverse, v.dot(&d2) * inverse];
    }
    (x, jac)
}

/// Potentiometer lengths `X_j` alone (no Jacobian), for sampling the sensors.
#[inline(always)]
pub fn sensor_lengths<T: Scalar>(g: &Geometry, rot: &Rotation<T>) -> [T; 2] {
    let o = lift(&joint_centre(g));
    std::array::from_fn(|j| {
        norm(&(o + rot.rotate(&Vector3::from(g.sensor_top[j])) - lift(&Vector3::from(g.sensor_base[j]))))
    })
}

/// Potentiometer lengths at `phi = 0`: the zero of the reported length changes `dX`.
pub fn sensor_zero_lengths(g: &Geometry) -> [f64; 2] {
    sensor_lengths(g, &Rotation::new([0.0, 0.0]))
}

/// Sensor length changes `dX_j = X_j(phi) − X_j(0)`, as the potentiometers report them.
pub fn sensor_length_changes<T: Scalar>(g: &Geometry, phi: [T; 2]) -> [T; 2] {
    let x = sensor_lengths(g, &Rotation::new(phi));
    let x0 = sensor_zero_lengths(g);
    [x[0] - x0[0], x[1] - x0[1]]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::params::PlantParameters;

    fn rx(a: f64) -> Matrix3<f64> {
        let (s, c) = a.sin_cos();
        Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
    }
    fn ry(b: f64) -> Matrix3<f64> {
        let (s, c) = b.sin_cos();
        Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
    }

    #[test]
    fn rotation_is_rx_times_ry_and_derivatives_match_finite_differences() {
        let phi = [0.23, -0.17];
        let rot = Rotation::new(phi);
        assert!((rot.matrix() - rx(phi[0]) * ry(phi[1])).norm() < 1e-15);
        let (dr_dphi1, dr_dphi2) = rot.partial_matrices();
        let h = 1e-6;
        let d1 = (rx(phi[0] + h) * ry(phi[1]) - rx(phi[0] - h) * ry(phi[1])) / (2.0 * h);
        let d2 = (rx(phi[0]) * ry(phi[1] + h) - rx(phi[0]) * ry(phi[1] - h)) / (2.0 * h);
        assert!((dr_dphi1 - d1).norm() < 1e-9);
        assert!((dr_dphi2 - d2).norm() < 1e-9);
    }

    #[test]
    fn reduced_sin_cos_agrees_with_libm_over_many_periods() {
        let mut worst: f64 = 0.0;
        for k in 0..200_000 {
            let x = -300.0 + k as f64 * 3e-3 + 1.1e-6;
            let (s, c) = sin_cos_reduced(x);
            let (s0, c0) = x.sin_cos();
            worst = worst.max((s - s0).abs()).max((c - c0).abs());
        }
        // The reduction's rounding grows with |x| (ulp of 300 is 6e-14).
        assert!(worst <= 1e-15, "{worst}");
        assert_eq!(sin_cos_reduced(1e6), 1e6f64.sin_cos());
    }

    #[test]
    fn nearby_rotation_agrees_with_a_new_one() {
        let mut worst: f64 = 0.0;
        for k in 0..2000 {
            let base = [-0.3 + k as f64 * 3e-4, 0.25 - k as f64 * 2.5e-4];
            let phi = [
                base[0] + 0.01 * ((k as f64) * 0.7).sin(),
                base[1] - 0.01 * ((k as f64) * 1.3).cos(),
            ];
            let near = Rotation::new(base).near(base, phi);
            let direct = Rotation::new(phi);
            for j in 0..2 {
                worst = worst
                    .max((near.sin[j] - direct.sin[j]).abs())
                    .max((near.cos[j] - direct.cos[j]).abs());
            }
        }
        assert!(worst <= 4.0 * f64::EPSILON, "{worst:e}");
        // Far away it is a new rotation.
        let far = Rotation::new([0.0, 0.0]).near([0.0, 0.0], [0.2, -0.1]);
        assert_eq!(far.sin, Rotation::new([0.2, -0.1]).sin);
    }

    #[test]
    fn polynomial_sin_cos_agrees_with_libm() {
        let mut worst: f64 = 0.0;
        for k in -20000..=20000 {
            let x = k as f64 * std::f64::consts::FRAC_PI_4 / 20000.0 + 1e-9;
            let (s, c) = sin_cos(x);
            worst = worst.max((s - x.sin()).abs()).max((c - x.cos()).abs());
        }
        assert!(worst <= 2.3e-16, "{worst}");
        assert_eq!(sin_cos(2.0), 2.0f64.sin_cos());
    }

    #[test]
    fn zero_pose_has_pre_contraction() {
        let g = PlantParameters::default().geometry;
        let k = muscles(&g, &Rotation::new([0.0, 0.0]));
        for i in 0..3 {
            assert!((k.length[i] - 0.2725).abs() < 1e-12);
            assert!((k.contraction[i] - 0.25 * 0.07).abs() < 1e-12);
        }
    }

    #[test]
    fn analytic_length_derivative_equals_finite_differences() {
        let g = PlantParameters::default().geometry;
        let h = 1e-6;
        for &phi in &[[0.0, 0.0], [0.3, -0.2], [-0.25, 0.28], [0.1, 0.05]] {
            let k = muscles(&g, &Rotation::new(phi));
            for j in 0..2 {
                let mut plus = phi;
                let mut minus = phi;
                plus[j] += h;
                minus[j] -= h;
                let kp = muscles(&g, &Rotation::new(plus));
                let km = muscles(&g, &Rotation::new(minus));
                for i in 0..3 {
                    let fd = (kp.length[i] - km.length[i]) / (2.0 * h);
                    assert!(
                        (k.dlength_dphi[i][j] - fd).abs() < 1e-9,
                        "muscle {i} axis {j} at {phi:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn virtual_work_torque_equals_moment_projected_on_joint_axes() {
        // The force on the plate acts at R d_i along −s_i/|s_i|; its moment about the joint centre
        // is r × F with r = R d_i. The phi1 axis is x1 and the phi2 axis is y2 = Rx(phi1) e_y.
        let g = PlantParameters::default().geometry;
        let forces = [120.0, 80.0, 45.0];
        for &phi in &[[0.0, 0.0], [0.3, -0.2], [-0.12, 0.33]] {
            let rot = Rotation::new(phi);
            let k = muscles(&g, &rot);
            let tau = k.torques(forces);
            let o = joint_centre(&g);
            let mut moment = Vector3::zeros();
            for (i, force) in forces.iter().enumerate() {
                let (a, d) = attachment_points(&g, i);
                let r = rot.matrix() * d;
                let s = o + r - a;
                let f = -force * s / s.norm();
                moment += r.cross(&f);
            }
            let axis1 = Vector3::x();
            let axis2 = rx(phi[0]) * Vector3::y();
            assert!((tau[0] - moment.dot(&axis1)).abs() < 1e-11, "{phi:?}");
            assert!((tau[1] - moment.dot(&axis2)).abs() < 1e-11, "{phi:?}");
        }
    }

    #[test]
    fn equal_forces_at_zero_pose_give_zero_torque() {
        let g = PlantParameters::default().geometry;
        let k = muscles(&g, &Rotation::new([0.0, 0.0]));
        let tau = k.torques([100.0; 3]);
        assert!(tau[0].abs() < 1e-12 && tau[1].abs() < 1e-12, "{tau:?}");
    }

    #[test]
    fn sensor_change_at_quarter_radian_is_minus_8_66_mm() {
        let g = PlantParameters::default().geometry;
        let dx = sensor_length_changes(&g, [0.25, 0.0]);
        // Independent: |(0, 0.035(1 − cos φ), h − 0.035 sin φ)| − h.
        let h = 0.2725_f64;
        let expected = (0.035f64 * (1.0 - 0.25f64.cos())).hypot(h - 0.035 * 0.25f64.sin()) - h;
        assert!((dx[0] - expected).abs() < 1e-15);
        assert!((dx[0] + 8.66e-3).abs() < 0.01e-3, "{}", dx[0]);
        let dx2 = sensor_length_changes(&g, [0.0, 0.25]);
        assert!((dx2[1] + 8.66e-3).abs() < 0.01e-3, "{}", dx2[1]);
    }

    #[test]
    fn sensor_jacobian_matches_finite_differences_and_is_well_conditioned() {
        let g = PlantParameters::default().geometry;
        let h = 1e-6;
        let mut worst_condition: f64 = 0.0;
        for a in -6..=6 {
            for b in -6..=6 {
                let phi = [a as f64 * 0.05, b as f64 * 0.05];
                let (_, jac) = sensor_lengths_with_jacobian(&g, &Rotation::new(phi));
                for k in 0..2 {
                    let mut p = phi;
                    let mut m = phi;
                    p[k] += h;
                    m[k] -= h;
                    let xp = sensor_length_changes(&g, p);
                    let xm = sensor_length_changes(&g, m);
                    for j in 0..2 {
                        assert!((jac[j][k] - (xp[j] - xm[j]) / (2.0 * h)).abs() < 1e-9);
                    }
                }
                let m = nalgebra::Matrix2::new(jac[0][0], jac[0][1], jac[1][0], jac[1][1]);
                let sv = m.singular_values();
                worst_condition = worst_condition.max(sv.max() / sv.min());
            }
        }
        assert!(worst_condition <= 1.12, "condition number {worst_condition}");
    }
}
