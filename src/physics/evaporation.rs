//! Evaporation: the d^2 law with ventilation. A droplet's squared diameter falls at
//! d(d^2)/dt = -lambda dT_wb (1 + 0.276 Re^0.5) (MODEL.md; Williamson and Threadgill 1974,
//! Ranz and Marshall's ventilation), lambda = 80 um^2/(s K), dT_wb the wet-bulb depression
//! of the air, Re the droplet's at its slip speed. What does not evaporate (the liquid's
//! non-volatile fraction, at the liquid's density) stays as a residue the droplet never
//! shrinks below; a droplet without one evaporates to nothing.

use super::{Air, Droplet, Leeway, Stepped, Term};
use crate::Vec3;

/// lambda of the d^2 law, m2/(s K): a still droplet lives d0^2 / (lambda dT_wb).
pub const EVAPORATION_RATE_M2_PER_S_K: f64 = 80e-12;

/// A droplet without residue counts as evaporated below this diameter, m.
const VANISHED_DIAMETER_M: f64 = 0.1e-6;
const VANISHED_D2: f64 = VANISHED_DIAMETER_M * VANISHED_DIAMETER_M;

/// No step may take more than this fraction of d^2: the ventilation and the drag law,
/// both held over a step, follow the diameter.
const LARGEST_D2_FRACTION_PER_STEP: f64 = 0.1;

/// The psychrometer coefficient of a ventilated (Assmann) psychrometer, 1/K, and the
/// standard pressure it multiplies, Pa.
const PSYCHROMETER_PER_K: f64 = 6.62e-4;
const STANDARD_PRESSURE_PA: f64 = 101_325.0;

/// Saturation vapour pressure over water, Pa, at `t_c` degrees Celsius (Buck 1981).
fn saturation_vapour_pressure_pa(t_c: f64) -> f64 {
    611.21 * ((18.678 - t_c / 234.5) * (t_c / (257.14 + t_c))).exp()
}

/// The wet-bulb depression T - T_wb, K, of air at `temperature_c` and
/// `relative_humidity_percent`: the root of the psychrometric equation
/// e_s(T_wb) - A p (T - T_wb) = e, which is increasing in T_wb, found by bisection.
pub fn wet_bulb_depression_k(temperature_c: f64, relative_humidity_percent: f64) -> f64 {
    let vapour = 0.01 * relative_humidity_percent * saturation_vapour_pressure_pa(temperature_c);
    let excess = |t_wb: f64| {
        saturation_vapour_pressure_pa(t_wb)
            - PSYCHROMETER_PER_K * STANDARD_PRESSURE_PA * (temperature_c - t_wb)
            - vapour
    };
    let (mut lo, mut hi) = (temperature_c - 60.0, temperature_c);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if excess(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    temperature_c - 0.5 * (lo + hi)
}

/// The evaporation term: it changes the droplet's diameter after every step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Evaporation {
    /// lambda dT_wb, m2/s: how fast d^2 falls in still air.
    still_rate_m2_s: f64,
    /// rho_air / mu_air, s/m2: Re per diameter and slip speed.
    reynolds_per_m2_s: f64,
    /// 6 / (pi rho_liquid), m3/kg: a residue's d^3 per kilogram of non-volatile matter.
    residue_d3_per_kg: f64,
}

impl Evaporation {
    pub fn new(air: &Air, liquid_density_kg_m3: f64, wet_bulb_depression_k: f64) -> Self {
        Self {
            still_rate_m2_s: EVAPORATION_RATE_M2_PER_S_K * wet_bulb_depression_k,
            reynolds_per_m2_s: air.density_kg_m3 / air.viscosity_pa_s,
            residue_d3_per_kg: 6.0 / (std::f64::consts::PI * liquid_density_kg_m3),
        }
    }

    /// d(d^2)/dt, m2/s, of a droplet of `diameter_m` slipping through the air at `slip_m_s`.
    #[inline]
    fn rate_m2_s(&self, diameter_m: f64, slip_m_s: f64) -> f64 {
        let re = self.reynolds_per_m2_s * diameter_m * slip_m_s;
        self.still_rate_m2_s * (1.0 + 0.276 * re.sqrt())
    }

    /// The residue's diameter cubed, m3.
    #[inline]
    fn residue_d3(&self, droplet: &Droplet) -> f64 {
        self.residue_d3_per_kg * droplet.nonvolatile_kg
    }

    /// The diameter a droplet ends at: its residue's, or zero.
    fn residue_diameter_m(&self, droplet: &Droplet) -> f64 {
        let d = self.residue_d3(droplet).cbrt();
        if d < VANISHED_DIAMETER_M { 0.0 } else { d }
    }

    #[inline]
    fn at_residue(&self, droplet: &Droplet) -> bool {
        let d = droplet.diameter_m;
        d * d * d <= self.residue_d3(droplet) * (1.0 + 1e-9)
    }
}

impl Term for Evaporation {
    const CHANGES: bool = true;
    type Frozen = ();

    #[inline]
    fn freeze(&self, _: &Droplet) {}

    /// The drag law held at the step's start diameter moves the droplet off its path by
    /// about s k h^2 / (2 d^2) (s the slip, k the rate of d^2): within the tolerance, with
    /// no step taking more than a tenth of d^2, and a droplet that evaporates to nothing
    /// ending its last step where it vanishes.
    #[inline]
    fn longest_step_s(&self, _: &(), droplet: &Droplet, air: Vec3, leeway: Leeway) -> f64 {
        let tolerance_m = leeway.tolerance_m;
        if self.at_residue(droplet) {
            return f64::INFINITY;
        }
        let d2 = droplet.diameter_m * droplet.diameter_m;
        let slip = (air - droplet.state.velocity).length();
        let rate = self.rate_m2_s(droplet.diameter_m, slip);
        let drift = (2.0 * tolerance_m * d2 / (rate * slip)).sqrt();
        let bound = drift.min(LARGEST_D2_FRACTION_PER_STEP * d2 / rate);
        if self.residue_d3(droplet) < VANISHED_D2 * VANISHED_DIAMETER_M {
            bound.min((d2 - VANISHED_D2) / rate)
        } else {
            bound
        }
    }

    #[inline]
    fn change(&self, _: &(), droplet: &mut Droplet, step: &Stepped) {
        if self.at_residue(droplet) {
            return;
        }
        let d = droplet.diameter_m;
        let slip = (step.air_m_s - droplet.state.velocity).length();
        let d2 = d * d - self.rate_m2_s(d, slip) * step.step_s;
        let residue_d3 = self.residue_d3(droplet);
        droplet.diameter_m = if d2 > VANISHED_D2 * (1.0 + 1e-6) && d2 * d2.sqrt() > residue_d3 {
            d2.sqrt()
        } else {
            self.residue_diameter_m(droplet)
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_wet_bulb_depression_is_the_psychrometric_one() {
        // Psychrometric tables at 1013 hPa: 20 C and 50 % give a wet bulb of 13.7-13.9 C.
        let d = wet_bulb_depression_k(20.0, 50.0);
        assert!((6.1..6.3).contains(&d), "{d}");
        assert!(wet_bulb_depression_k(20.0, 100.0).abs() < 1e-9);
        assert!(wet_bulb_depression_k(30.0, 30.0) > wet_bulb_depression_k(20.0, 50.0));
        // Buck's e_s: 2339 Pa at 20 C.
        assert!((saturation_vapour_pressure_pa(20.0) - 2339.0).abs() < 3.0);
    }
}
