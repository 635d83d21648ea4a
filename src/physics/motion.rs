//! The droplet's equation of motion between collisions and its integrator.
//!
//! m dv/dt = m a + m (v_air - v) / tau(|v_air - v|), with a the constant body acceleration
//! (gravity, less buoyancy if asked) and tau the drag relaxation time. Fine droplets make the
//! system stiff (tau = 0.3 ms at 10 um against flights of minutes), so the integrator relaxes
//! the velocity exactly toward its local terminal state with tau frozen over the step: every
//! step, however long, is a convex blend of the old and the terminal velocity, so it cannot
//! blow up. Freezing tau at the start is first order; freezing it at a predicted midpoint is
//! second order, and their difference is the error estimate that chooses the steps.

use super::{Air, DragLaw, Effects, Liquid, STANDARD_GRAVITY_M_S2};
use crate::Vec3;

/// Position and velocity of a droplet, m and m/s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct State {
    pub position: Vec3,
    pub velocity: Vec3,
}

/// The result of one step: the new state and an estimate of its position error, m.
#[derive(Clone, Copy, Debug)]
pub struct Advance {
    pub state: State,
    pub error_m: f64,
}

/// A droplet's motion between collisions. Implementations are assembled once from the
/// scene's effects; the flight loop is generic over them, so a term that is not part of the
/// model is not evaluated at all.
pub trait Motion: Sync {
    /// What the motion needs to know of one droplet, computed once at its birth.
    type Droplet: Copy + Send + Sync;

    fn droplet(&self, diameter_m: f64) -> Self::Droplet;

    /// Advances `state` by `h` seconds with the motion's own scheme (exact, or the stable
    /// exponential one). Finite for every finite state and every h > 0.
    fn advance(&self, droplet: &Self::Droplet, state: &State, h: f64) -> Advance;

    /// The acceleration dv/dt, for the general-purpose integrators.
    fn acceleration(&self, droplet: &Self::Droplet, state: &State) -> Vec3;
}

/// The air's velocity field. Uniform now; wind profiles and turbulence implement it later.
pub trait Wind: Sync {
    fn velocity_at(&self, position: Vec3) -> Vec3;
}

/// The same wind everywhere, as in the seed's headwind case.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UniformWind(pub Vec3);

impl Wind for UniformWind {
    #[inline]
    fn velocity_at(&self, _position: Vec3) -> Vec3 {
        self.0
    }
}

/// Flight without drag: constant acceleration, integrated exactly.
#[derive(Clone, Copy, Debug)]
pub struct Ballistic {
    pub acceleration: Vec3,
}

impl Motion for Ballistic {
    type Droplet = ();

    fn droplet(&self, _diameter_m: f64) {}

    #[inline]
    fn advance(&self, _: &(), s: &State, h: f64) -> Advance {
        let state = State {
            position: s.position + s.velocity * h + 0.5 * h * h * self.acceleration,
            velocity: s.velocity + self.acceleration * h,
        };
        Advance { state, error_m: 0.0 }
    }

    #[inline]
    fn acceleration(&self, _: &(), _: &State) -> Vec3 {
        self.acceleration
    }
}

/// Flight under drag in a wind field, plus a constant body acceleration (zero without gravity).
#[derive(Clone, Copy, Debug)]
pub struct DragFlight<W> {
    pub acceleration: Vec3,
    pub wind: W,
    pub air: Air,
    pub liquid: Liquid,
}

impl<W: Wind> Motion for DragFlight<W> {
    type Droplet = DragLaw;

    fn droplet(&self, diameter_m: f64) -> DragLaw {
        DragLaw::new(diameter_m, &self.air, &self.liquid)
    }

    #[inline]
    fn advance(&self, drag: &DragLaw, s: &State, h: f64) -> Advance {
        let air0 = self.wind.velocity_at(s.position);
        let tau0 = drag.relaxation_time_s((air0 - s.velocity).length());
        let half = relax(s, air0, self.acceleration, tau0, 0.5 * h);
        let air_mid = self.wind.velocity_at(half.position);
        let tau_mid = drag.relaxation_time_s((air_mid - half.velocity).length());
        let state = relax(s, air_mid, self.acceleration, tau_mid, h);
        let first_order = relax(s, air0, self.acceleration, tau0, h);
        Advance { state, error_m: (state.position - first_order.position).length() }
    }

    #[inline]
    fn acceleration(&self, drag: &DragLaw, s: &State) -> Vec3 {
        let relative = self.wind.velocity_at(s.position) - s.velocity;
        self.acceleration + relative / drag.relaxation_time_s(relative.length())
    }
}

/// Exact solution of dv/dt = a + (air - v)/tau over h with air, a and tau frozen.
#[inline]
fn relax(s: &State, air: Vec3, acceleration: Vec3, tau: f64, h: f64) -> State {
    let z = h / tau;
    let one_minus_decay = -(-z).exp_m1();
    let terminal = air + acceleration * tau;
    State {
        velocity: s.velocity + (terminal - s.velocity) * one_minus_decay,
        position: s.position
            + s.velocity * (tau * one_minus_decay)
            + terminal * (tau * z_minus_one_minus_decay(z, one_minus_decay)),
    }
}

/// z - (1 - e^-z), by its series where the difference would cancel.
#[inline]
fn z_minus_one_minus_decay(z: f64, one_minus_decay: f64) -> f64 {
    if z < 1e-2 {
        z * z * (0.5 - z * (1.0 / 6.0 - z * (1.0 / 24.0 - z / 120.0)))
    } else {
        z - one_minus_decay
    }
}

/// The motion a scene's effects call for, chosen once before the flight loop.
#[derive(Clone, Copy, Debug)]
pub enum FlightModel {
    Ballistic(Ballistic),
    Drag(DragFlight<UniformWind>),
}

impl FlightModel {
    pub fn new(effects: Effects, air: Air, liquid: Liquid, wind: Vec3) -> Self {
        let mut acceleration = Vec3::ZERO;
        if effects.gravity {
            let buoyancy =
                if effects.buoyancy { air.density_kg_m3 / liquid.density_kg_m3 } else { 0.0 };
            acceleration.z = -STANDARD_GRAVITY_M_S2 * (1.0 - buoyancy);
        }
        if effects.drag {
            FlightModel::Drag(DragFlight { acceleration, wind: UniformWind(wind), air, liquid })
        } else {
            FlightModel::Ballistic(Ballistic { acceleration })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn still_air() -> DragFlight<UniformWind> {
        DragFlight {
            acceleration: Vec3::new(0.0, 0.0, -STANDARD_GRAVITY_M_S2),
            wind: UniformWind(Vec3::ZERO),
            air: Air::default(),
            liquid: Liquid::default(),
        }
    }

    #[test]
    fn huge_steps_settle_on_the_terminal_state_without_blowing_up() {
        let m = still_air();
        let vt = |d| super::super::terminal_velocity(&d, STANDARD_GRAVITY_M_S2);
        for diameter in [1e-6, 10e-6, 2e-3] {
            let drag = m.droplet(diameter);
            let mut s = State { position: Vec3::ZERO, velocity: Vec3::new(20.0, 0.0, -20.0) };
            for _ in 0..60 {
                let a = m.advance(&drag, &s, 100.0);
                assert!(a.state.position.is_finite() && a.error_m.is_finite());
                s = a.state;
            }
            assert!(s.velocity.x.abs() < 1e-9, "{diameter}: {s:?}");
            assert!((s.velocity.z + vt(drag)).abs() < 1e-9 * vt(drag), "{diameter}: {s:?}");
        }
    }

    #[test]
    fn position_error_estimate_shrinks_with_the_cube_of_the_step() {
        let m = still_air();
        let drag = m.droplet(300e-6);
        let s = State { position: Vec3::ZERO, velocity: Vec3::new(0.0, 10.0, -10.0) };
        let e1 = m.advance(&drag, &s, 1e-3).error_m;
        let e2 = m.advance(&drag, &s, 5e-4).error_m;
        let order = (e1 / e2).log2();
        // Velocity errors of the first-order step are O(h^2); position integrates them.
        assert!((2.8..3.2).contains(&order), "observed order {order}");
    }

    #[test]
    fn ballistic_is_exact() {
        let m = Ballistic { acceleration: Vec3::new(0.0, 0.0, -10.0) };
        let s = State { position: Vec3::ZERO, velocity: Vec3::new(1.0, 0.0, 0.0) };
        let a = m.advance(&(), &s, 2.0);
        assert_eq!(a.state.position, Vec3::new(2.0, 0.0, -20.0));
        assert_eq!(a.state.velocity, Vec3::new(1.0, 0.0, -20.0));
    }
}
