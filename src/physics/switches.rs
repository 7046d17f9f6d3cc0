//! The non-smooth switches of the plant (docs/model.md §3) as event indicators for a Model Exchange
//! solver (docs/model.md §9): functions of the state and the commanded flows that change sign exactly
//! where the equations switch branch, so the importer's solver stops there instead of
//! stepping across a kink.

use super::params::{PlantParameters, ValveModel};
use super::pneumatics::iso6358_capacity;

/// Number of event indicators: end stops (2), slack muscles (3), supply limits (3), exhaust
/// limits (3), ISO 6358 capacity limits (3).
pub const SWITCH_COUNT: usize = 14;

/// Negative strictly inside the band `(0, taper)` of a pressure margin and positive outside:
/// the two kinks of the linear fade (`taper_factor` in `pneumatics`) at margin 0 and at
/// `taper` are its two zeros.
#[inline]
fn taper_band(margin: f64, taper: f64) -> f64 {
    (margin - 0.5 * taper).abs() - 0.5 * taper
}

/// The switching functions at state `x = [phi, omega, p]` with commanded flows `mdot` and the
/// characteristic forces `force` (computed there). Units: rad for the end stops, N for the
/// slack muscles, Pa for the pressure limits, kg/s for the valve capacity.
pub fn switching_functions(
    params: &PlantParameters,
    x: &[f64; 7],
    mdot: &[f64; 3],
    force: &[f64; 3],
) -> [f64; SWITCH_COUNT] {
    let valve = &params.valve;
    let mut z = [0.0; SWITCH_COUNT];
    for j in 0..2 {
        // The end-stop torque acts for |phi_j| > phi_stop.
        z[j] = params.stop.phi_stop - x[j].abs();
    }
    for i in 0..3 {
        let p = x[4 + i];
        // The plate feels max(F, 0): a muscle goes slack where F crosses 0.
        z[2 + i] = force[i];
        // The inflow fades over [p_max - taper, p_max], the outflow over [p_min, p_min + taper].
        z[5 + i] = taper_band(valve.p_max - p, valve.taper);
        z[8 + i] = taper_band(p - valve.p_min, valve.taper);
        // ISO 6358: the flow is the smaller of the commanded (tapered) flow and the valve's
        // capacity in that direction; the switch is where they are equal.
        z[11 + i] = match valve.model {
            ValveModel::Ideal => 1.0,
            ValveModel::Iso6358 => {
                let limited = if mdot[i].is_finite() {
                    mdot[i].clamp(-valve.mdot_max, valve.mdot_max)
                } else {
                    0.0
                };
                if limited > 0.0 {
                    iso6358_capacity(valve, &params.gas, valve.p_max, p) - limited
                } else if limited < 0.0 {
                    iso6358_capacity(valve, &params.gas, p, valve.p_min) + limited
                } else {
                    1.0
                }
            }
        };
    }
    z
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_taper_band_is_negative_exactly_between_its_kinks() {
        let taper = 5e3;
        for (margin, inside) in [
            (-1.0, false),
            (1.0, true),
            (2.5e3, true),
            (4999.0, true),
            (5001.0, false),
        ] {
            assert_eq!(taper_band(margin, taper) < 0.0, inside, "margin {margin}");
        }
        assert_eq!(taper_band(0.0, taper), 0.0);
        assert_eq!(taper_band(taper, taper), 0.0);
    }

    #[test]
    fn each_indicator_changes_sign_where_its_switch_is() {
        let params = PlantParameters::default();
        let stop = params.stop.phi_stop;
        let base = [0.0, 0.0, 0.0, 0.0, 3e5, 3e5, 3e5];
        let z = |x: [f64; 7], force: [f64; 3]| switching_functions(&params, &x, &[0.0; 3], &force);
        let inside = z(base, [10.0; 3]);
        assert!(inside.iter().all(|&v| v > 0.0), "{inside:?}");
        let mut beyond = base;
        beyond[1] = -(stop + 1e-3);
        assert!(z(beyond, [10.0; 3])[1] < 0.0);
        assert!(z(base, [10.0, -1.0, 10.0])[3] < 0.0);
        let mut near_supply = base;
        near_supply[6] = params.valve.p_max - 0.5 * params.valve.taper;
        assert!(z(near_supply, [10.0; 3])[7] < 0.0);
        let mut near_exhaust = base;
        near_exhaust[4] = params.valve.p_min + 1.0;
        assert!(z(near_exhaust, [10.0; 3])[8] < 0.0);
    }
}
