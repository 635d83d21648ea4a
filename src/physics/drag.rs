//! Drag: the Holterman correlation for a sphere, in a form that is regular at Re = 0, and
//! the force term that relaxes a droplet toward the air's velocity.

use super::{Air, Droplet, Liquid, State, SuSp, Term};
use crate::Vec3;

/// Drag in still or moving air: the implicit term sp = 1/tau(|u_air - v|).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Drag {
    pub air: Air,
    pub liquid: Liquid,
}

impl Term for Drag {
    const IMPLICIT: bool = true;
    type Frozen = DragLaw;

    #[inline]
    fn freeze(&self, droplet: &Droplet) -> DragLaw {
        DragLaw::new(droplet.diameter_m, &self.air, &self.liquid)
    }

    #[inline]
    fn su_sp(&self, law: &DragLaw, state: &State, air_m_s: Vec3, _: Vec3) -> SuSp {
        SuSp::implicit(law.relaxation_rate_per_s((air_m_s - state.velocity).length()))
    }
}

/// Drag of a droplet of one diameter in one air, reduced to the two constants the flight loop
/// needs: the Stokes relaxation time and the Reynolds number per unit relative speed.
///
/// The correlation C_D = [(24/Re)^0.52 + 0.553]^1.923 is used through C_D Re / 24 =
/// (1 + 0.553 (Re/24)^0.52)^1.923. The two agree to within 0.05 % for 1e-3 < Re < 1e4 (the
/// printed exponents multiply to 0.99996 instead of 1), but only the second tends exactly to
/// Stokes' law and never divides by a vanishing Re.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DragLaw {
    stokes_relaxation_s: f64,
    /// Its inverse, so that the flight's rate needs no division.
    stokes_rate_per_s: f64,
    reynolds_per_m_s: f64,
}

impl DragLaw {
    /// Drag on a droplet of `diameter_m`, Reynolds number based on the diameter (the seed's
    /// Eq. 4 prints the radius, a typo: see MODEL.md).
    pub fn new(diameter_m: f64, air: &Air, liquid: &Liquid) -> Self {
        let stokes_relaxation_s =
            liquid.density_kg_m3 * diameter_m * diameter_m / (18.0 * air.viscosity_pa_s);
        Self {
            stokes_relaxation_s,
            stokes_rate_per_s: 1.0 / stokes_relaxation_s,
            reynolds_per_m_s: air.density_kg_m3 * diameter_m / air.viscosity_pa_s,
        }
    }

    /// Reynolds number at a relative speed.
    #[inline]
    pub fn reynolds(&self, relative_speed_m_s: f64) -> f64 {
        self.reynolds_per_m_s * relative_speed_m_s
    }

    /// Velocity relaxation time tau at a relative speed: m dv/dt = m (v_air - v) / tau.
    /// Finite and positive for every finite speed, including zero.
    #[inline]
    pub fn relaxation_time_s(&self, relative_speed_m_s: f64) -> f64 {
        self.stokes_relaxation_s / self.stokes_factor(relative_speed_m_s)
    }

    /// 1 / tau at a relative speed, 1/s: the drag term's implicit rate.
    #[inline]
    pub fn relaxation_rate_per_s(&self, relative_speed_m_s: f64) -> f64 {
        self.stokes_rate_per_s * self.stokes_factor(relative_speed_m_s)
    }

    /// C_D Re / 24: how much faster than Stokes' law the droplet relaxes.
    #[inline]
    fn stokes_factor(&self, relative_speed_m_s: f64) -> f64 {
        let re = self.reynolds(relative_speed_m_s);
        (1.0 + 0.553 * (re / 24.0).powf(0.52)).powf(1.923)
    }
}

/// Terminal fall speed in still air under an acceleration `gravity_m_s2`: the root of
/// v = g tau(v). The right-hand side falls with v, so the root is unique and bisection
/// between 0 and the Stokes speed finds it to round-off.
pub fn terminal_velocity(drag: &DragLaw, gravity_m_s2: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, gravity_m_s2 * drag.relaxation_time_s(0.0));
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid < gravity_m_s2 * drag.relaxation_time_s(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= f64::EPSILON * hi {
            break;
        }
    }
    0.5 * (lo + hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relaxation_time_is_stokes_at_rest_and_shorter_when_moving() {
        let drag = DragLaw::new(100e-6, &Air::default(), &Liquid::default());
        let stokes = 998.0 * 1e-8 / (18.0 * 1.818e-5);
        assert!((drag.relaxation_time_s(0.0) - stokes).abs() < 1e-15);
        assert!(drag.relaxation_time_s(10.0) < 0.5 * stokes);
    }

    #[test]
    fn regular_form_matches_the_printed_correlation() {
        for re in [1e-2f64, 0.1, 1.0, 10.0, 100.0, 1000.0, 5000.0] {
            let printed = ((24.0 / re).powf(0.52) + 0.553).powf(1.923) * re / 24.0;
            let regular = (1.0 + 0.553 * (re / 24.0f64).powf(0.52)).powf(1.923);
            assert!((printed / regular - 1.0).abs() < 5e-4, "Re {re}: {printed} vs {regular}");
        }
    }
}
