//! How accurately a scene's flights are integrated: part of the scene's description, which
//! the flights read.

use crate::physics::Integrator;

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
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, serde::Deserialize, serde::Serialize, schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum Collision {
    /// The centre's path: a ray per step.
    Ray,
    /// The droplet's sphere swept along its path.
    Sphere,
}

impl Accuracy {
    /// The loosest tolerance and longest step a scene may ask for.
    pub const LOOSEST_TOLERANCE_M: f64 = 1e-2;
    pub const TIGHTEST_TOLERANCE_M: f64 = 1e-12;
    pub const LONGEST_STEP_S: f64 = 1.0;
    /// The shortest longest step: shorter ones buy no accuracy the tolerance does not.
    pub const SHORTEST_MAX_STEP_S: f64 = 1e-6;
    /// Steps before a droplet is stopped, unless a scene says otherwise.
    pub const DEFAULT_MAX_STEPS: u32 = 1_000_000;
}
