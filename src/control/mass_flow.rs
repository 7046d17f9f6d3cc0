//! Mass-flow law (paper eq. 36 in the gauge form of docs/model.md §4 step 7): the flow that makes the
//! muscle force follow `F' = v_F` according to the force and pressure models.

use crate::physics::params::{ForceCharacteristic, Gas, VolumeCharacteristic};

/// `mdot = (v_F − f1'(dl) dl' (p − p_atm) + f2'(dl) dl' + f1 k_p p) / (f1 k_u)` with
/// `k_u = n R T / (V + n p ∂V/∂p)` and `k_p = n ∂V/∂dl dl' / (V + n p ∂V/∂p)`; not saturated.
#[inline(always)]
pub fn mass_flow(
    force: &ForceCharacteristic,
    volume: &VolumeCharacteristic,
    gas: &Gas,
    dl: f64,
    dl_rate: f64,
    p: f64,
    v_f: f64,
) -> f64 {
    let (f1, df1) = force.f1(dl);
    let (_, df2) = force.f2(dl);
    let vol = volume.evaluate(dl, p, force.p_atm);
    let denominator = vol.volume + gas.n * p * vol.dv_dp;
    let k_u = gas.n * gas.r * gas.temperature / denominator;
    let k_p = gas.n * vol.dv_ddl * dl_rate / denominator;
    (v_f - df1 * dl_rate * (p - force.p_atm) + df2 * dl_rate + f1 * k_p * p) / (f1 * k_u)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::pneumatics::pressure_rate;

    #[test]
    fn the_flow_makes_the_force_rate_equal_v_f() {
        // Apply the flow to the pressure model and differentiate F(dl(t), p(t)) numerically.
        let (force, volume, gas) = (
            ForceCharacteristic::default(),
            VolumeCharacteristic::default(),
            Gas::default(),
        );
        for &(dl, dl_rate, p, v_f) in &[
            (0.0175, 0.0, 4e5, 300.0),
            (0.03, -0.02, 5.5e5, -800.0),
            (0.01, 0.05, 2e5, 50.0),
        ] {
            let mdot = mass_flow(&force, &volume, &gas, dl, dl_rate, p, v_f);
            let h = 1e-7;
            let state_at = |t: f64| {
                // One explicit midpoint step of the pressure ODE is exact to O(h²), enough here.
                let vol0 = volume.evaluate(dl, p, force.p_atm);
                let pmid = p + 0.5 * t * pressure_rate(&gas, &vol0, p, mdot, dl_rate);
                let volm = volume.evaluate(dl + 0.5 * t * dl_rate, pmid, force.p_atm);
                let p_t = p + t * pressure_rate(&gas, &volm, pmid, mdot, dl_rate);
                force.force(dl + t * dl_rate, p_t)
            };
            let rate = (state_at(h) - state_at(-h)) / (2.0 * h);
            assert!((rate - v_f).abs() < 1e-4 * v_f.abs().max(1.0), "{rate} vs {v_f}");
        }
    }
}
