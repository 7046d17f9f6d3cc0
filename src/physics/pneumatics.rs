//! Muscle volume, pressure dynamics and valve limits (docs/model.md §3.3, paper eqs. 34–35).

use super::params::{Gas, Valve, ValveModel, VolumeCharacteristic};
use super::polynomial::eval_with_derivative;
use super::scalar::Scalar;

/// Volume of one muscle and its partial derivatives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VolumeState<T = f64> {
    /// `V`, m³.
    pub volume: T,
    /// `∂V/∂p`, m³/Pa.
    pub dv_dp: T,
    /// `∂V/∂dl`, m³/m.
    pub dv_ddl: T,
}

impl VolumeCharacteristic {
    /// `V(dl, p) = Σ aV_k dl^k (p − p_atm) + Σ bV_l dl^l` with gauge pressure (docs/model.md §3.3).
    #[inline]
    pub fn evaluate<T: Scalar>(&self, dl: T, p: T, p_atm: f64) -> VolumeState<T> {
        let gauge = p - p_atm;
        let (av, dav) = eval_with_derivative(&self.a_v, dl);
        let (bv, dbv) = eval_with_derivative(&self.b_v, dl);
        VolumeState {
            volume: av * gauge + bv,
            dv_dp: av,
            dv_ddl: dav * gauge + dbv,
        }
    }
}

/// `dp/dt = n / (V + n p ∂V/∂p) · [R T mdot − ∂V/∂dl · d(dl)/dt · p]` (eq. 34 with the corrected
/// denominator of docs/model.md §3.3), absolute `p`.
#[inline]
pub fn pressure_rate<T: Scalar>(gas: &Gas, vol: &VolumeState<T>, p: T, mdot: T, contraction_rate: T) -> T {
    pressure_gain(gas, vol, p) * (mdot * (gas.r * gas.temperature) - vol.dv_ddl * contraction_rate * p)
}

/// `n / (V + n p ∂V/∂p)`: the factor of eq. 34; `dp/dt` changes by `gain · R T · Δmdot` when
/// only the flow changes.
#[inline]
pub fn pressure_gain<T: Scalar>(gas: &Gas, vol: &VolumeState<T>, p: T) -> T {
    T::from(gas.n) / (vol.volume + p * gas.n * vol.dv_dp)
}

/// ISO 6358 mass-flow capacity from `p_up` to `p_down` (docs/model.md §3.3), kg/s.
/// Generic over the [`Scalar`]: at the choked/subsonic switch the derivative is the choked
/// branch's (the f64 code's `ratio <= b_cr`).
pub fn iso6358_capacity<T: Scalar>(valve: &Valve, gas: &Gas, p_up: T, p_down: T) -> T {
    if p_up.re() <= 0.0 || p_down.re() >= p_up.re() {
        return T::zero();
    }
    let choked = p_up * (valve.conductance * valve.rho0) * (valve.t0 / gas.temperature).sqrt();
    let ratio = p_down / p_up;
    if ratio.re() <= valve.critical_ratio {
        choked
    } else {
        let x = (ratio - valve.critical_ratio) / (1.0 - valve.critical_ratio);
        choked * (T::one() - x * x).max(T::zero()).sqrt()
    }
}

/// Fraction of the flow that passes at distance `margin` from a pressure limit: 1 beyond the
/// taper band, fading linearly to 0 at the limit.
#[inline]
fn taper_factor<T: Scalar>(margin: T, taper: f64) -> T {
    if margin.re() <= 0.0 {
        T::zero()
    } else if margin.re() >= taper {
        T::one()
    } else {
        margin / taper
    }
}

/// The mass flow actually entering a muscle at absolute pressure `p` when `commanded` is asked
/// for: limited to `±mdot_max`, no inflow at or above the supply pressure, no outflow at or
/// below the exhaust pressure (both faded in over `taper`), and, for the ISO 6358 model, no
/// more than the valve passes in that direction (docs/model.md §3.3). A non-finite command gives no flow.
///
/// Generic over the [`Scalar`]; at the kinks (the `±mdot_max` clamp, the ends of the taper
/// bands, the valve capacity taking over) the derivative is that of the branch the f64 code
/// takes. A zero command is no kink away from the limits: the fill and vent branches meet
/// there with the same slope, and a dual takes the branch its derivative part points to
/// (the one-sided derivative in that direction); the f64 value is the `0` of either.
// Always inlined: called out of line, the valve parameters were copied to the stack before
// each of the three calls per derivative evaluation.
#[inline(always)]
pub fn effective_flow<T: Scalar>(valve: &Valve, gas: &Gas, p: T, commanded: T) -> T {
    if !commanded.re().is_finite() {
        return T::zero();
    }
    let limited = commanded.clamp(-valve.mdot_max, valve.mdot_max);
    let (value, direction) = (limited.re(), limited.tangent());
    if value > 0.0 || (value == 0.0 && direction > 0.0) {
        let fill = limited * taper_factor(T::from(valve.p_max) - p, valve.taper);
        match valve.model {
            ValveModel::Ideal => fill,
            ValveModel::Iso6358 => fill.min(iso6358_capacity(valve, gas, T::from(valve.p_max), p)),
        }
    } else if value < 0.0 || (value == 0.0 && direction < 0.0) {
        let vent = limited * taper_factor(p - valve.p_min, valve.taper);
        match valve.model {
            ValveModel::Ideal => vent,
            ValveModel::Iso6358 => vent.max(-iso6358_capacity(valve, gas, p, T::from(valve.p_min))),
        }
    } else {
        T::zero()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_volume_spans_25_to_56_cubic_centimetres() {
        let v = VolumeCharacteristic::default();
        let at = |dl: f64| v.evaluate(dl, 1e5, 1e5).volume;
        assert!((at(0.0) - 24.57e-6).abs() < 1e-9);
        let vmax = (0..=100).map(|k| at(0.0525 * k as f64 / 100.0)).fold(0.0, f64::max);
        assert!(vmax > 50e-6 && vmax < 60e-6, "{vmax}");
    }

    #[test]
    fn volume_partials_match_finite_differences() {
        let v = VolumeCharacteristic {
            a_v: [2e-12, 1e-11, -3e-10, 1e-9],
            ..Default::default()
        };
        let (dl, p, p_atm) = (0.02, 4e5, 1e5);
        let s = v.evaluate(dl, p, p_atm);
        let h = 1e-7;
        let fd_dl = (v.evaluate(dl + h, p, p_atm).volume - v.evaluate(dl - h, p, p_atm).volume) / (2.0 * h);
        let fd_p = (v.evaluate(dl, p + 1.0, p_atm).volume - v.evaluate(dl, p - 1.0, p_atm).volume) / 2.0;
        assert!((s.dv_ddl - fd_dl).abs() < 1e-9 * fd_dl.abs().max(1e-6));
        assert!((s.dv_dp - fd_p).abs() < 1e-6 * fd_p.abs());
    }

    #[test]
    fn ideal_valve_limits() {
        let valve = Valve::default();
        let gas = Gas::default();
        assert_eq!(effective_flow(&valve, &gas, 3e5, 1.0), valve.mdot_max);
        assert_eq!(effective_flow(&valve, &gas, 3e5, -1.0), -valve.mdot_max);
        assert_eq!(effective_flow(&valve, &gas, 8e5, 0.001), 0.0);
        assert_eq!(effective_flow(&valve, &gas, 1e5, -0.001), 0.0);
        assert_eq!(effective_flow(&valve, &gas, 3e5, f64::NAN), 0.0);
        assert_eq!(effective_flow(&valve, &gas, 3e5, 0.001), 0.001);
        // Inside the taper band the flow fades linearly to the limit.
        let half = effective_flow(&valve, &gas, valve.p_max - 0.5 * valve.taper, 0.002);
        assert!((half - 0.001).abs() < 1e-15);
        let hard = Valve {
            taper: 0.0,
            ..Valve::default()
        };
        assert_eq!(effective_flow(&hard, &gas, 8e5 - 1e-6, 0.001), 0.001);
        assert_eq!(effective_flow(&hard, &gas, 8e5, 0.001), 0.0);
    }

    #[test]
    fn iso6358_choked_flow_from_supply_equals_mdot_max() {
        let valve = Valve {
            model: ValveModel::Iso6358,
            ..Default::default()
        };
        let gas = Gas::default();
        let choked = iso6358_capacity(&valve, &gas, 8e5, 1e5);
        assert!((choked - valve.mdot_max).abs() < 0.01 * valve.mdot_max, "{choked}");
        // Subsonic: half-way between the critical ratio and 1 gives sqrt(1 − 0.25) of choked.
        let p_down = 8e5 * (0.3 + 0.5 * 0.7);
        let sub = iso6358_capacity(&valve, &gas, 8e5, p_down);
        assert!((sub / choked - 0.75f64.sqrt()).abs() < 1e-12);
        assert_eq!(iso6358_capacity(&valve, &gas, 8e5, 8e5), 0.0);
        // Venting a muscle at 2 bar is subsonic-limited to well below mdot_max.
        let vent = effective_flow(&valve, &gas, 2e5, -1.0);
        assert!(vent < 0.0 && -vent < 0.5 * valve.mdot_max, "{vent}");
    }
}
