//! Muscle volume, pressure dynamics and valve limits (SPEC §3.3, paper eqs. 34–35).

use super::params::{Gas, Valve, ValveModel, VolumeCharacteristic};
use super::polynomial::eval_with_derivative;

/// Volume of one muscle and its partial derivatives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VolumeState {
    /// `V`, m³.
    pub volume: f64,
    /// `∂V/∂p`, m³/Pa.
    pub dv_dp: f64,
    /// `∂V/∂dl`, m³/m.
    pub dv_ddl: f64,
}

impl VolumeCharacteristic {
    /// `V(dl, p) = Σ aV_k dl^k (p − p_atm) + Σ bV_l dl^l` with gauge pressure (SPEC §3.3).
    #[inline]
    pub fn evaluate(&self, dl: f64, p: f64, p_atm: f64) -> VolumeState {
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

/// `dp/dt = n / (V + n p ∂V/∂p) · [R T mdot − ∂V/∂dl · d(dl)/dt · p]` (eq. 34 with the SPEC's
/// corrected denominator), absolute `p`.
#[inline]
pub fn pressure_rate(gas: &Gas, vol: &VolumeState, p: f64, mdot: f64, contraction_rate: f64) -> f64 {
    pressure_gain(gas, vol, p) * (gas.r * gas.temperature * mdot - vol.dv_ddl * contraction_rate * p)
}

/// `n / (V + n p ∂V/∂p)`: the factor of eq. 34; `dp/dt` changes by `gain · R T · Δmdot` when
/// only the flow changes.
#[inline]
pub fn pressure_gain(gas: &Gas, vol: &VolumeState, p: f64) -> f64 {
    gas.n / (vol.volume + gas.n * p * vol.dv_dp)
}

/// ISO 6358 mass-flow capacity from `p_up` to `p_down` (SPEC §3.3), kg/s.
pub fn iso6358_capacity(valve: &Valve, gas: &Gas, p_up: f64, p_down: f64) -> f64 {
    if p_up <= 0.0 || p_down >= p_up {
        return 0.0;
    }
    let choked = valve.conductance * valve.rho0 * p_up * (valve.t0 / gas.temperature).sqrt();
    let ratio = p_down / p_up;
    if ratio <= valve.critical_ratio {
        choked
    } else {
        let x = (ratio - valve.critical_ratio) / (1.0 - valve.critical_ratio);
        choked * (1.0 - x * x).max(0.0).sqrt()
    }
}

/// Fraction of the flow that passes at distance `margin` from a pressure limit: 1 beyond the
/// taper band, fading linearly to 0 at the limit.
#[inline]
fn taper_factor(margin: f64, taper: f64) -> f64 {
    if margin <= 0.0 {
        0.0
    } else if margin >= taper {
        1.0
    } else {
        margin / taper
    }
}

/// The mass flow actually entering a muscle at absolute pressure `p` when `commanded` is asked
/// for: limited to `±mdot_max`, no inflow at or above the supply pressure, no outflow at or
/// below the exhaust pressure (both faded in over `taper`), and, for the ISO 6358 model, no
/// more than the valve passes in that direction (SPEC §3.3). A non-finite command gives no flow.
pub fn effective_flow(valve: &Valve, gas: &Gas, p: f64, commanded: f64) -> f64 {
    if !commanded.is_finite() {
        return 0.0;
    }
    let limited = commanded.clamp(-valve.mdot_max, valve.mdot_max);
    if limited > 0.0 {
        let fill = limited * taper_factor(valve.p_max - p, valve.taper);
        match valve.model {
            ValveModel::Ideal => fill,
            ValveModel::Iso6358 => fill.min(iso6358_capacity(valve, gas, valve.p_max, p)),
        }
    } else if limited < 0.0 {
        let vent = limited * taper_factor(p - valve.p_min, valve.taper);
        match valve.model {
            ValveModel::Ideal => vent,
            ValveModel::Iso6358 => vent.max(-iso6358_capacity(valve, gas, p, valve.p_min)),
        }
    } else {
        0.0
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
