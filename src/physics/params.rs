//! Physical parameters of the plant with the defaults of docs/model.md §3.

use serde::{Deserialize, Serialize};

/// Geometry of base, top plate, muscles and potentiometers (docs/model.md §3.1).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Geometry {
    /// Radius of the muscle attachment circle on the base plate, m.
    pub r_base: f64,
    /// Radius of the muscle attachment circle on the top plate, m.
    pub r_top: f64,
    /// Height of the top attachment points above the joint centre, in system 3, m.
    pub z_top: f64,
    /// Nominal (uncontracted) muscle length `L0`, m.
    pub nominal_length: f64,
    /// Length of the chain/connector in series with each muscle, m.
    pub connector_length: f64,
    /// Relative pre-contraction of every muscle at `phi = 0`.
    pub pre_contraction: f64,
    /// Angular position of muscle i on both circles, rad.
    pub gamma: [f64; 3],
    /// Potentiometer base points `b_j` in system 1 (X10, X11), m.
    pub sensor_base: [[f64; 3]; 2],
    /// Potentiometer top points `t_j` in system 3 (X10, X11), m.
    pub sensor_top: [[f64; 3]; 2],
}

impl Geometry {
    /// Height of the joint centre above the base, `h = L0 (1 − kappa0) + l_c` (docs/model.md §3.1).
    pub fn joint_height(&self) -> f64 {
        self.nominal_length * (1.0 - self.pre_contraction) + self.connector_length
    }
}

impl Default for Geometry {
    fn default() -> Self {
        let deg = std::f64::consts::PI / 180.0;
        Self {
            r_base: 0.05,
            r_top: 0.05,
            z_top: 0.0,
            nominal_length: 0.25,
            connector_length: 0.04,
            pre_contraction: 0.07,
            gamma: [90.0 * deg, 210.0 * deg, 330.0 * deg],
            sensor_base: [[0.0, -0.035, 0.0], [0.035, 0.0, 0.0]],
            sensor_top: [[0.0, -0.035, 0.0], [0.035, 0.0, 0.0]],
        }
    }
}

/// Static force characteristic `F = f1(dl)(p − p_atm) − f2(dl)` (docs/model.md §3.2, eqs. 3–6).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ForceCharacteristic {
    /// `a_m` of `f1(dl) = Σ a_m dl^m`, unit m^(2−m).
    pub a: [f64; 4],
    /// `b_n` of `f2(dl) = Σ b_n dl^n`, unit N/m^n.
    pub b: [f64; 4],
    /// Atmospheric pressure, the zero of gauge pressure, Pa.
    pub p_atm: f64,
}

impl Default for ForceCharacteristic {
    fn default() -> Self {
        Self {
            // Cubic least-squares fit to the measured DMSP-10-250 map (docs/model.md §3.2).
            a: [8.8348e-4, -7.2522e-3, -1.9101e-1, 2.4065e0],
            b: [3.2773e1, 1.8073e4, -6.1778e5, 6.6146e6],
            p_atm: 1.0e5,
        }
    }
}

/// Volume characteristic `V = Σ aV_k dl^k (p − p_atm) + Σ bV_l dl^l` (docs/model.md §3.3, eq. 35).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct VolumeCharacteristic {
    /// Pressure compliance coefficients, unit m^(3−k)/Pa.
    pub a_v: [f64; 4],
    /// Zero-gauge volume coefficients, unit m^(3−l).
    pub b_v: [f64; 4],
}

impl Default for VolumeCharacteristic {
    fn default() -> Self {
        Self {
            a_v: [2e-12, 0.0, 0.0, 0.0],
            b_v: [2.457e-5, 9.112e-4, -5.951e-3, 2.507e-3],
        }
    }
}

/// Air as a polytropic ideal gas (docs/model.md §3.3).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Gas {
    /// Specific gas constant `R_L`, J/(kg K).
    pub r: f64,
    /// Polytropic exponent `n`.
    pub n: f64,
    /// Temperature `T`, K.
    pub temperature: f64,
}

impl Default for Gas {
    fn default() -> Self {
        Self {
            r: 287.0,
            n: 1.26,
            temperature: 294.0,
        }
    }
}

/// How the valve limits the commanded mass flow (docs/model.md §3.3).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum ValveModel {
    /// `|mdot| ≤ mdot_max`, no inflow at or above `p_max`, no outflow at or below `p_min`.
    Ideal = 0,
    /// ISO 6358 flow capacity in addition to the ideal limits.
    Iso6358 = 1,
}

/// Valve and supply (docs/model.md §3.3).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Valve {
    pub model: ValveModel,
    /// Largest mass flow the valve passes, kg/s.
    pub mdot_max: f64,
    /// Supply pressure (absolute), Pa.
    pub p_max: f64,
    /// Exhaust pressure (absolute), Pa.
    pub p_min: f64,
    /// Width of the pressure band below `p_max` (above `p_min`) over which the inflow (outflow)
    /// fades linearly to zero, Pa. A regularisation: with a hard switch the pressure chatters
    /// about the limit and the error control needs ever smaller steps; 0 gives the hard switch.
    pub taper: f64,
    /// ISO 6358 sonic conductance `C`, m³/(s Pa).
    pub conductance: f64,
    /// ISO 6358 critical pressure ratio `b`.
    pub critical_ratio: f64,
    /// ISO 6358 reference density `rho0`, kg/m³.
    pub rho0: f64,
    /// ISO 6358 reference temperature `T0`, K.
    pub t0: f64,
}

impl Default for Valve {
    fn default() -> Self {
        Self {
            model: ValveModel::Ideal,
            mdot_max: 0.0147,
            p_max: 8e5,
            p_min: 1e5,
            taper: 5e3,
            conductance: 1.55e-8,
            critical_ratio: 0.3,
            rho0: 1.185,
            t0: 293.15,
        }
    }
}

/// Rigid top plate on the universal joint (docs/model.md §3.4).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Body {
    /// Mass, kg.
    pub mass: f64,
    /// Height of the centre of mass above the joint centre on the plate axis, m.
    pub com_height: f64,
    /// Principal inertias about the joint centre in system 3, kg m².
    pub inertia: [f64; 3],
    /// Gravitational acceleration, m/s².
    pub g: f64,
}

impl Default for Body {
    fn default() -> Self {
        // Aluminium equilateral triangular prism, side a = 0.15 m, thickness t = 0.02 m:
        // I1 = I2 = m a²/24 + m t²/12 + m d_c², I3 = m a²/12 (docs/model.md §3.4).
        let (m, a, t, d_c) = (0.526, 0.15, 0.02, 0.01);
        let i12 = m * a * a / 24.0 + m * t * t / 12.0 + m * d_c * d_c;
        Self {
            mass: m,
            com_height: d_c,
            inertia: [i12, i12, m * a * a / 12.0],
            g: 9.81,
        }
    }
}

/// Friction per axis `tau_f = b omega + tau_R tanh(omega/eps)` (eq. 39).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Friction {
    /// Viscous coefficient, N m s/rad.
    pub viscous: f64,
    /// Coulomb level, N m.
    pub coulomb: f64,
    /// Velocity scale of the Coulomb smoothing, rad/s.
    pub eps: f64,
}

impl Default for Friction {
    fn default() -> Self {
        Self {
            viscous: 0.1,
            coulomb: 0.0015,
            eps: 0.01,
        }
    }
}

/// End stops: spring–damper on the excess beyond `phi_stop` (docs/model.md §3.4).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EndStop {
    pub phi_stop: f64,
    /// N m/rad.
    pub stiffness: f64,
    /// N m s/rad.
    pub damping: f64,
}

impl Default for EndStop {
    fn default() -> Self {
        Self {
            phi_stop: 0.35,
            stiffness: 1000.0,
            damping: 1.0,
        }
    }
}

/// Every physical parameter of the plant.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PlantParameters {
    pub geometry: Geometry,
    pub force: ForceCharacteristic,
    pub volume: VolumeCharacteristic,
    pub gas: Gas,
    pub valve: Valve,
    pub body: Body,
    pub friction: Friction,
    pub stop: EndStop,
}

impl PlantParameters {
    /// Rejects values for which the model has no physical meaning; the message names the
    /// offending parameter by its field path.
    pub fn validate(&self) -> Result<(), String> {
        fn finite(name: &str, v: f64) -> Result<(), String> {
            if v.is_finite() {
                Ok(())
            } else {
                Err(format!("{name} = {v} is not finite"))
            }
        }
        // The range is checked before finiteness, so that NaN is refused with the range the
        // parameter allows ("r_t = NaN must be positive"), not only as "not finite".
        fn positive(name: &str, v: f64) -> Result<(), String> {
            if v > 0.0 {
                finite(name, v)
            } else {
                Err(format!("{name} = {v} must be positive"))
            }
        }
        fn non_negative(name: &str, v: f64) -> Result<(), String> {
            if v >= 0.0 {
                finite(name, v)
            } else {
                Err(format!("{name} = {v} must not be negative"))
            }
        }
        let g = &self.geometry;
        positive("r_b", g.r_base)?;
        positive("r_t", g.r_top)?;
        finite("z_t", g.z_top)?;
        positive("L0", g.nominal_length)?;
        non_negative("l_c", g.connector_length)?;
        finite("kappa0", g.pre_contraction)?;
        if !(0.0..1.0).contains(&g.pre_contraction) {
            return Err(format!("kappa0 = {} must lie in [0, 1)", g.pre_contraction));
        }
        for v in g
            .gamma
            .iter()
            .chain(g.sensor_base.iter().flatten())
            .chain(g.sensor_top.iter().flatten())
        {
            finite("geometry", *v)?;
        }
        for v in self
            .force
            .a
            .iter()
            .chain(&self.force.b)
            .chain(&self.volume.a_v)
            .chain(&self.volume.b_v)
        {
            finite("muscle coefficient", *v)?;
        }
        positive("p_atm", self.force.p_atm)?;
        positive("gas.R", self.gas.r)?;
        positive("gas.n", self.gas.n)?;
        positive("gas.T", self.gas.temperature)?;
        let v = &self.valve;
        non_negative("valve.mdot_max", v.mdot_max)?;
        positive("p_min", v.p_min)?;
        positive("p_max", v.p_max)?;
        if v.p_max <= v.p_min {
            return Err(format!("p_max = {} must exceed p_min = {}", v.p_max, v.p_min));
        }
        non_negative("valve.dp_taper", v.taper)?;
        if v.taper > 0.5 * (v.p_max - v.p_min) {
            return Err(format!(
                "valve.dp_taper = {} must not exceed half the range p_max - p_min",
                v.taper
            ));
        }
        non_negative("valve.C", v.conductance)?;
        finite("valve.b_cr", v.critical_ratio)?;
        if !(0.0..1.0).contains(&v.critical_ratio) {
            return Err(format!("valve.b_cr = {} must lie in [0, 1)", v.critical_ratio));
        }
        positive("valve.rho0", v.rho0)?;
        positive("valve.T0", v.t0)?;
        positive("m", self.body.mass)?;
        finite("d_c", self.body.com_height)?;
        for (k, i) in self.body.inertia.iter().enumerate() {
            positive(&format!("I{}", k + 1), *i)?;
        }
        non_negative("g", self.body.g)?;
        non_negative("friction.b", self.friction.viscous)?;
        non_negative("friction.tau_R", self.friction.coulomb)?;
        positive("friction.eps", self.friction.eps)?;
        positive("stop.phi", self.stop.phi_stop)?;
        non_negative("stop.k", self.stop.stiffness)?;
        non_negative("stop.d", self.stop.damping)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derived_defaults_match_spec() {
        let p = PlantParameters::default();
        assert!((p.geometry.joint_height() - 0.2725).abs() < 1e-12);
        assert!((p.body.inertia[0] - 5.63e-4).abs() < 0.005e-4);
        assert!((p.body.inertia[2] - 9.86e-4).abs() < 0.005e-4);
        assert!(p.validate().is_ok());
    }

    #[test]
    fn validation_names_the_bad_parameter() {
        let mut p = PlantParameters::default();
        p.body.inertia[1] = 0.0;
        assert!(p.validate().unwrap_err().contains("I2"));
        let mut p = PlantParameters::default();
        p.gas.temperature = f64::NAN;
        // NaN is refused with the range the parameter allows.
        assert_eq!(p.validate().unwrap_err(), "gas.T = NaN must be positive");
        p.gas.temperature = f64::INFINITY;
        assert_eq!(p.validate().unwrap_err(), "gas.T = inf is not finite");
    }
}
