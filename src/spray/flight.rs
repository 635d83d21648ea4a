//! One droplet's flight: adaptive steps of the motion, each step's segment cast against the
//! targets, until the droplet meets its fate.

use super::{Birth, Fate, Outcome};
use crate::geometry::{Crossing, Targets};
use crate::physics::{Integrator, Motion, State, Stepper};

/// How accurately flights are integrated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Accuracy {
    /// Position error allowed per step, m.
    pub tolerance_m: f64,
    /// Longest step, s: bounds the chord a step's segment cuts from the curved path.
    pub max_step_s: f64,
    /// Steps after which a droplet is stopped and booked as airborne (counted as stopped).
    pub max_steps: u32,
    /// The scheme; fixed-step ones (Euler, RK4) take steps of `max_step_s`.
    pub integrator: Integrator,
    pub collision: Collision,
}

/// How a droplet meets surfaces: by its centre's path (a ray per step), or by its sphere
/// swept along it, which touches a surface up to one radius earlier.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Collision {
    Ray,
    Sphere,
}

impl Accuracy {
    /// The loosest tolerance and longest step a scene may ask for.
    pub const LOOSEST_TOLERANCE_M: f64 = 1e-2;
    pub const TIGHTEST_TOLERANCE_M: f64 = 1e-12;
    pub const LONGEST_STEP_S: f64 = 1.0;
}

/// A droplet faster than this has left physics behind: only a diverging scheme gets there.
const DIVERGED_SPEED_M_S: f64 = 1e3;

/// Whether an explicit scheme's velocity has left physics behind (or overflowed).
#[inline]
fn diverged(velocity: crate::Vec3) -> bool {
    let speed = velocity.length();
    !speed.is_finite() || speed > DIVERGED_SPEED_M_S
}

/// Steps shorter than this are accepted whatever their error estimate. The integrator is
/// stable for any step, so this only bounds the work a pathological case can cost.
const SHORTEST_STEP_S: f64 = 1e-9;

/// Flies one droplet from its birth to its fate, or to `end_time_s`.
pub fn fly<M: Motion, S: Stepper>(
    motion: &M,
    stepper: S,
    targets: &Targets,
    accuracy: &Accuracy,
    birth: &Birth,
    end_time_s: f64,
) -> Outcome {
    let droplet = motion.droplet(birth.diameter_m);
    let mut state = State { position: birth.position, velocity: birth.velocity };
    let mut t = birth.time_s;
    let mut h = accuracy.max_step_s;
    let mut work = Work::default();
    loop {
        let remaining = end_time_s - t;
        if remaining <= 0.0 || work.steps >= accuracy.max_steps {
            return work.end(Fate::Airborne, t, state.position, remaining > 0.0, false);
        }
        let step = h.min(remaining);
        let advance = stepper.advance(motion, &droplet, &state, step);
        let growth = if S::ADAPTIVE {
            step_growth(advance.error_m, accuracy.tolerance_m, S::ERROR_ORDER)
        } else {
            1.0
        };
        if growth < 1.0 && step > SHORTEST_STEP_S {
            h = step * growth;
            work.rejected_steps += 1;
            continue;
        }
        if S::CAN_DIVERGE && diverged(advance.state.velocity) {
            // An accepted step blew up (an explicit step beyond the stability limit): stop
            // the droplet where it last was, and report it.
            return work.end(Fate::Airborne, t, state.position, true, true);
        }
        work.steps += 1;
        let (from, to) = (state.position, advance.state.position);
        let crossing = match accuracy.collision {
            Collision::Ray => targets.first_crossing(from, to),
            Collision::Sphere => targets.first_crossing_ball(from, to, 0.5 * birth.diameter_m),
        };
        if let Some(crossing) = crossing {
            let (fate, fraction) = match crossing {
                Crossing::Surface { triangle, fraction, backface } => {
                    let target = targets.target_of(triangle);
                    (Fate::Deposited { target, triangle, backface }, fraction)
                }
                Crossing::Ground { fraction } => (Fate::Ground, fraction),
                Crossing::Exit { fraction } => (Fate::LeftDomain, fraction),
            };
            let (time_s, position) = (t + fraction * step, from + (to - from) * fraction);
            return work.end(fate, time_s, position, false, false);
        }
        state = advance.state;
        t += step;
        h = (step * growth).min(accuracy.max_step_s);
    }
}

/// The steps a flight took, booked into its outcome.
#[derive(Default)]
struct Work {
    steps: u32,
    rejected_steps: u32,
}

impl Work {
    fn end(
        &self,
        fate: Fate,
        time_s: f64,
        position: crate::Vec3,
        stopped: bool,
        diverged: bool,
    ) -> Outcome {
        Outcome {
            fate,
            time_s,
            position,
            steps: self.steps,
            rejected_steps: self.rejected_steps,
            stopped,
            diverged,
        }
    }
}

/// Factor for the next step from this step's error: below 1 rejects the step. The position
/// error of the embedded pair scales as h^3.
#[inline]
fn step_growth(error_m: f64, tolerance_m: f64, order: f64) -> f64 {
    let factor = || 0.9 * (tolerance_m / error_m).powf(1.0 / order);
    if error_m <= tolerance_m {
        if error_m == 0.0 { 4.0 } else { factor().clamp(1.0, 4.0) }
    } else if error_m.is_finite() {
        factor().clamp(0.1, 0.9)
    } else {
        // An explicit scheme overflowed on this step: shrink hard and retry.
        0.1
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Vec3;
    use crate::geometry::{Aabb, Target, TargetShape};
    use crate::physics::Ballistic;
    use crate::spray::Volume;

    #[test]
    fn a_fast_droplet_does_not_tunnel_through_a_thin_plate_on_a_long_step() {
        let plate = Target {
            name: "plate".into(),
            shape: TargetShape::Plate {
                center: Vec3::new(0.0, 0.0, 0.5),
                size_m: [0.2, 0.2],
                cell_m: 0.05,
            },
        };
        let domain = Aabb { min: Vec3::splat(-100.0), max: Vec3::splat(100.0) };
        let targets = Targets::build(&[plate], 0.0, domain);
        let birth = Birth {
            nozzle: 0,
            time_s: 0.0,
            position: Vec3::new(0.01, 0.02, 1.0),
            velocity: Vec3::new(0.0, 0.0, -30.0),
            diameter_m: 2e-3,
            volume: Volume::from_m3(1e-9),
        };
        let accuracy = Accuracy {
            tolerance_m: 1e-2,
            max_step_s: 1.0,
            max_steps: 10,
            integrator: Integrator::Exponential,
            collision: Collision::Ray,
        };
        let motion = Ballistic { acceleration: Vec3::ZERO };
        let o = fly(&motion, crate::physics::Exponential, &targets, &accuracy, &birth, 10.0);
        assert!(matches!(o.fate, Fate::Deposited { target: 0, backface: false, .. }), "{o:?}");
        assert_eq!(o.steps, 1);
        assert!((o.time_s - 0.5 / 30.0).abs() < 1e-12 && (o.position.z - 0.5).abs() < 1e-12);
    }
}
