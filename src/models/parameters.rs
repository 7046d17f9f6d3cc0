//! Tables that map FMU parameters onto the fields of the physics' parameter structs. One table
//! serves both directions: declaring the variables (name, unit, start = the struct's default,
//! description) and reading the values back into the struct, so a parameter is listed once.

use crate::declaration::variables::{DeclarationBuilder, ValueReference, Values};
use crate::physics::params::{PlantParameters, ValveModel};

/// How a parameter reaches its field.
pub enum Access<P> {
    Real(fn(&mut P) -> &mut f64),
    /// An Integer code; `range` is its admissible interval (declared as min/max, so the FMI
    /// layer refuses other values when they are set).
    Integer {
        get: fn(&P) -> i32,
        set: fn(&mut P, i32),
        range: (i32, i32),
    },
    Boolean(fn(&mut P) -> &mut bool),
}

/// One parameter: its name after the prefix, unit, description and field.
pub struct ParamSpec<P> {
    pub name: &'static str,
    pub unit: &'static str,
    pub description: &'static str,
    pub tunable: bool,
    pub access: Access<P>,
}

/// The declared parameters of one table, with their value references.
pub struct DeclaredParameters<P: 'static> {
    specs: Vec<&'static ParamSpec<P>>,
    refs: Vec<ValueReference>,
}

impl<P: Clone + 'static> DeclaredParameters<P> {
    /// Declares every parameter of `specs` (a table, or a selection from one) as
    /// `prefix + name`, with the field's value in `defaults` as start value. Fields of `P`
    /// without a declared parameter keep their value in the struct the values are read into.
    pub fn declare(
        b: &mut DeclarationBuilder,
        prefix: &str,
        specs: impl IntoIterator<Item = &'static ParamSpec<P>>,
        defaults: &P,
    ) -> Self {
        let specs: Vec<&'static ParamSpec<P>> = specs.into_iter().collect();
        let mut scratch = defaults.clone();
        let refs = specs
            .iter()
            .map(|s| {
                let name = format!("{prefix}{}", s.name);
                match &s.access {
                    Access::Real(field) => {
                        b.real_parameter(&name, *field(&mut scratch), s.unit, s.description, s.tunable)
                    }
                    Access::Integer { get, .. } => b.integer_parameter(&name, get(&scratch), s.description, s.tunable),
                    Access::Boolean(field) => {
                        b.boolean_parameter(&name, *field(&mut scratch), s.description, s.tunable)
                    }
                }
            })
            .collect();
        Self { specs, refs }
    }

    /// Writes the current values into `target`.
    pub fn read_into(&self, values: &Values, target: &mut P) {
        for (s, &vr) in self.specs.iter().zip(&self.refs) {
            match &s.access {
                Access::Real(field) => *field(target) = values.real(vr),
                Access::Integer { set, .. } => set(target, values.integer(vr)),
                Access::Boolean(field) => *field(target) = values.boolean(vr),
            }
        }
    }

    /// Declares the admissible range of the Integer codes as min/max.
    pub fn declare_ranges(&self, b: &mut DeclarationBuilder) {
        for (s, &vr) in self.specs.iter().zip(&self.refs) {
            if let Access::Integer { range: (lo, hi), .. } = s.access {
                if (lo, hi) != (i32::MIN, i32::MAX) {
                    b.range(vr, Some(lo as f64), Some(hi as f64));
                }
            }
        }
    }

    /// Value reference of the parameter named `name` (without prefix).
    pub fn vr(&self, name: &str) -> Option<ValueReference> {
        self.specs.iter().position(|s| s.name == name).map(|k| self.refs[k])
    }
}

macro_rules! real {
    ($name:expr, $unit:expr, $desc:expr, |$p:ident| $field:expr) => {
        ParamSpec {
            name: $name,
            unit: $unit,
            description: $desc,
            tunable: false,
            access: Access::Real(|$p| &mut $field),
        }
    };
    ($name:expr, $unit:expr, $desc:expr, tunable, |$p:ident| $field:expr) => {
        ParamSpec {
            name: $name,
            unit: $unit,
            description: $desc,
            tunable: true,
            access: Access::Real(|$p| &mut $field),
        }
    };
}
pub(crate) use real;

/// The physical parameters of docs/model.md §3.1–§3.4. The plant declares them all as `plant.*`; the
/// controller's own model declares those it uses as `ctrl.model.*` (see
/// [`controller_model_parameters`]).
pub static PHYSICAL_PARAMETERS: &[ParamSpec<PlantParameters>] = &[
    real!("r_b", "m", "Radius of the muscle attachment circle on the base plate", |p| p.geometry.r_base),
    real!("r_t", "m", "Radius of the muscle attachment circle on the top plate", |p| p.geometry.r_top),
    real!("z_t", "m", "Height of the top muscle joints above the joint centre, in the plate frame (0: in the joint plane)", |p| p.geometry.z_top),
    real!("L0", "m", "Nominal (uncontracted) muscle length", |p| p.geometry.nominal_length),
    real!("l_c", "m", "Length of the chain/connector in series with each muscle", |p| p.geometry.connector_length),
    real!("kappa0", "", "Relative pre-contraction of every muscle at phi = 0 (sets the joint height h)", |p| p.geometry.pre_contraction),
    real!("gamma[1]", "rad", "Angular position of muscle 1 on the attachment circles", |p| p.geometry.gamma[0]),
    real!("gamma[2]", "rad", "Angular position of muscle 2 on the attachment circles", |p| p.geometry.gamma[1]),
    real!("gamma[3]", "rad", "Angular position of muscle 3 on the attachment circles", |p| p.geometry.gamma[2]),
    real!("X10.base[1]", "m", "Potentiometer X10 base point, x in the base frame", |p| p.geometry.sensor_base[0][0]),
    real!("X10.base[2]", "m", "Potentiometer X10 base point, y in the base frame", |p| p.geometry.sensor_base[0][1]),
    real!("X10.base[3]", "m", "Potentiometer X10 base point, z in the base frame", |p| p.geometry.sensor_base[0][2]),
    real!("X10.top[1]", "m", "Potentiometer X10 top point, x in the plate frame", |p| p.geometry.sensor_top[0][0]),
    real!("X10.top[2]", "m", "Potentiometer X10 top point, y in the plate frame", |p| p.geometry.sensor_top[0][1]),
    real!("X10.top[3]", "m", "Potentiometer X10 top point, z in the plate frame", |p| p.geometry.sensor_top[0][2]),
    real!("X11.base[1]", "m", "Potentiometer X11 base point, x in the base frame", |p| p.geometry.sensor_base[1][0]),
    real!("X11.base[2]", "m", "Potentiometer X11 base point, y in the base frame", |p| p.geometry.sensor_base[1][1]),
    real!("X11.base[3]", "m", "Potentiometer X11 base point, z in the base frame", |p| p.geometry.sensor_base[1][2]),
    real!("X11.top[1]", "m", "Potentiometer X11 top point, x in the plate frame", |p| p.geometry.sensor_top[1][0]),
    real!("X11.top[2]", "m", "Potentiometer X11 top point, y in the plate frame", |p| p.geometry.sensor_top[1][1]),
    real!("X11.top[3]", "m", "Potentiometer X11 top point, z in the plate frame", |p| p.geometry.sensor_top[1][2]),
    real!("muscle.a0", "m2", "Force law F = f1(dl)(p - p_atm) - f2(dl): coefficient a0 of f1 = a0 + a1 dl + a2 dl^2 + a3 dl^3 (effective area at dl = 0)", |p| p.force.a[0]),
    real!("muscle.a1", "m", "Force law: coefficient a1 of f1(dl)", |p| p.force.a[1]),
    real!("muscle.a2", "", "Force law: coefficient a2 of f1(dl)", |p| p.force.a[2]),
    real!("muscle.a3", "1/m", "Force law: coefficient a3 of f1(dl)", |p| p.force.a[3]),
    real!("muscle.b0", "N", "Force law: coefficient b0 of f2 = b0 + b1 dl + b2 dl^2 + b3 dl^3 (elastic force at dl = 0)", |p| p.force.b[0]),
    real!("muscle.b1", "N/m", "Force law: coefficient b1 of f2(dl)", |p| p.force.b[1]),
    real!("muscle.b2", "N/m2", "Force law: coefficient b2 of f2(dl)", |p| p.force.b[2]),
    real!("muscle.b3", "N/m3", "Force law: coefficient b3 of f2(dl)", |p| p.force.b[3]),
    real!("p_atm", "Pa", "Atmospheric pressure, the zero of gauge pressure in the force and volume laws", |p| p.force.p_atm),
    real!("volume.aV0", "m3/Pa", "Volume law V = (aV0 + aV1 dl + ...)(p - p_atm) + (bV0 + bV1 dl + ...): coefficient aV0 (compliance)", |p| p.volume.a_v[0]),
    real!("volume.aV1", "m2/Pa", "Volume law: coefficient aV1", |p| p.volume.a_v[1]),
    real!("volume.aV2", "m/Pa", "Volume law: coefficient aV2", |p| p.volume.a_v[2]),
    real!("volume.aV3", "1/Pa", "Volume law: coefficient aV3", |p| p.volume.a_v[3]),
    real!("volume.bV0", "m3", "Volume law: coefficient bV0 (volume at dl = 0, zero gauge pressure)", |p| p.volume.b_v[0]),
    real!("volume.bV1", "m2", "Volume law: coefficient bV1", |p| p.volume.b_v[1]),
    real!("volume.bV2", "m", "Volume law: coefficient bV2", |p| p.volume.b_v[2]),
    real!("volume.bV3", "", "Volume law: coefficient bV3", |p| p.volume.b_v[3]),
    real!("gas.R", "J/(kg.K)", "Specific gas constant of air", |p| p.gas.r),
    real!("gas.n", "", "Polytropic exponent of the air in the muscles", |p| p.gas.n),
    real!("gas.T", "K", "Air temperature", |p| p.gas.temperature),
    ParamSpec {
        name: "valve.model",
        unit: "",
        description: "Valve model: 0 = ideal flow limits, 1 = ISO 6358 flow capacity in addition",
        tunable: false,
        access: Access::Integer {
            get: |p| p.valve.model as i32,
            set: |p, v| p.valve.model = if v == 1 { ValveModel::Iso6358 } else { ValveModel::Ideal },
            range: (0, 1),
        },
    },
    real!("valve.mdot_max", "kg/s", "Largest mass flow the valve passes in either direction", |p| p.valve.mdot_max),
    real!("p_max", "Pa", "Supply pressure (absolute): no inflow at or above it", |p| p.valve.p_max),
    real!("p_min", "Pa", "Exhaust pressure (absolute): no outflow at or below it", |p| p.valve.p_min),
    real!("valve.dp_taper", "Pa", "Band below p_max (above p_min) over which inflow (outflow) fades linearly to zero; a regularisation of the hard limit, 0 = hard switch", |p| p.valve.taper),
    real!("valve.C", "m3/(s.Pa)", "ISO 6358 sonic conductance", |p| p.valve.conductance),
    real!("valve.b_cr", "", "ISO 6358 critical pressure ratio", |p| p.valve.critical_ratio),
    real!("valve.rho0", "kg/m3", "ISO 6358 reference air density", |p| p.valve.rho0),
    real!("valve.T0", "K", "ISO 6358 reference temperature", |p| p.valve.t0),
    real!("m", "kg", "Mass of the top plate", |p| p.body.mass),
    real!("d_c", "m", "Height of the plate's centre of mass above the joint centre", |p| p.body.com_height),
    real!("I1", "kg.m2", "Plate inertia about its x axis through the joint centre", |p| p.body.inertia[0]),
    real!("I2", "kg.m2", "Plate inertia about its y axis through the joint centre", |p| p.body.inertia[1]),
    real!("I3", "kg.m2", "Plate inertia about its z axis through the joint centre", |p| p.body.inertia[2]),
    real!("g", "m/s2", "Gravitational acceleration (acting along -z of the base)", tunable, |p| p.body.g),
    real!("friction.b", "N.m.s/rad", "Viscous friction coefficient per joint axis (eq. 39)", tunable, |p| p.friction.viscous),
    real!("friction.tau_R", "N.m", "Coulomb friction torque per joint axis (eq. 39)", tunable, |p| p.friction.coulomb),
    real!("friction.eps", "rad/s", "Velocity scale of the smoothed Coulomb friction tanh(omega/eps)", tunable, |p| p.friction.eps),
    real!("stop.phi", "rad", "End-stop angle: beyond |phi| > phi_stop a spring-damper acts", |p| p.stop.phi_stop),
    real!("stop.k", "N.m/rad", "End-stop stiffness on the excess angle", |p| p.stop.stiffness),
    real!("stop.d", "N.m.s/rad", "End-stop damping while in contact", |p| p.stop.damping),
];

/// Physical parameters only the plant uses. The controller's model (docs/model.md §2: `ctrl.model.*`)
/// leaves them out, so that no declared parameter is without effect; the controller runs with
/// the defaults of these fields, which it never reads.
pub const PLANT_ONLY_PARAMETERS: &[&str] = &[
    // The controller saturates its command at valve.mdot_max (docs/model.md §4 step 7); what the valve
    // then passes — the supply and exhaust limits, their taper and the ISO 6358 capacity
    // (docs/model.md §3.3) — is the plant's, and shows in the plant's output mdot_eff.
    "valve.model",
    "p_max",
    "p_min",
    "valve.dp_taper",
    "valve.C",
    "valve.b_cr",
    "valve.rho0",
    "valve.T0",
    // The Kalman filter estimates the friction torque as a random walk (docs/model.md §4 step 2, paper
    // eqs. 40–42) instead of using a friction law.
    "friction.b",
    "friction.tau_R",
    "friction.eps",
    // The controller's inverse kinematics stops at stop.phi (docs/model.md §4 step 1); the contact
    // spring and damper beyond it are plant physics the controller never models.
    "stop.k",
    "stop.d",
];

/// The physical parameters the controller's model uses: geometry (inverse kinematics,
/// allocation, contractions), force and volume laws, gas, p_atm and valve.mdot_max (mass-flow
/// law and saturation), I1, I2 (J), I3 (with I1 the mass matrix and Coriolis terms of
/// `ctrl.model.full_dynamics`, docs/model.md §4.1), m, d_c, g (gravity torque) and stop.phi (IK range
/// check).
pub fn controller_model_parameters() -> impl Iterator<Item = &'static ParamSpec<PlantParameters>> {
    PHYSICAL_PARAMETERS
        .iter()
        .filter(|s| !PLANT_ONLY_PARAMETERS.contains(&s.name))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_plant_only_name_is_a_physical_parameter() {
        for name in PLANT_ONLY_PARAMETERS {
            assert!(PHYSICAL_PARAMETERS.iter().any(|s| s.name == *name), "{name}");
        }
        assert_eq!(
            controller_model_parameters().count(),
            PHYSICAL_PARAMETERS.len() - PLANT_ONLY_PARAMETERS.len()
        );
    }
}
