//! The library's seams hold extensions of their own (ARCHITECTURE.md, "Seams"): a force
//! term defined here, outside the library, flies through the same loop as a scene's terms.

use dropcast::Vec3;
use dropcast::geometry::{Aabb, World};
use dropcast::physics::{
    Air, BodyForce, Drag, Droplet, Integrator, Liquid, STANDARD_GRAVITY_M_S2, State, SuSp, Term,
};
use dropcast::scene::{Accuracy, Collision};
use dropcast::spray::{Birth, Fate, Volume, fly_one_with};

/// A constant body force per unit mass, as an electrostatic field would exert on a droplet
/// of fixed charge: one explicit acceleration, nothing frozen.
#[derive(Clone, Copy)]
struct ConstantForce {
    acceleration_m_s2: Vec3,
}

impl Term for ConstantForce {
    type Frozen = ();

    fn freeze(&self, _: &Droplet) {}

    fn su_sp(&self, _: &(), _: &State, _: Vec3, _: Vec3) -> SuSp {
        SuSp::explicit(self.acceleration_m_s2)
    }
}

fn flown<F: Term>(terms: F, diameter_m: f64, height_m: f64) -> dropcast::spray::Outcome {
    let domain = Aabb { min: Vec3::new(-1e3, -1e3, 0.0), max: Vec3::new(1e3, 1e3, 1e3) };
    let world = World::build(&[], 0.0, domain);
    let birth = Birth {
        index: 0,
        nozzle: 0,
        time_s: 0.0,
        position: Vec3::new(0.0, 0.0, height_m),
        velocity: Vec3::ZERO,
        diameter_m,
        nonvolatile_kg: 0.0,
        volume: Volume::default(),
    };
    let accuracy = Accuracy {
        tolerance_m: 1e-6,
        max_step_s: 1e-3,
        max_steps: 1_000_000,
        integrator: Integrator::Exponential,
        collision: Collision::Ray,
    };
    fly_one_with(terms, Vec3::ZERO, &world, &accuracy, (&birth, 0), 100.0)
}

#[test]
fn a_force_of_ones_own_lifts_a_ballistic_droplet() {
    // Without drag the flight is ballistic and the exponential step exact: under gravity
    // less an upward half of it a droplet falls 1 m in sqrt(2 h / (g / 2)). The contact is
    // placed along the last step's chord, which puts the landing time off by up to a
    // fraction of that step (1 ms): held to 1e-4.
    let lift =
        ConstantForce { acceleration_m_s2: Vec3::new(0.0, 0.0, 0.5 * STANDARD_GRAVITY_M_S2) };
    let out = flown((((), BodyForce::GRAVITY), lift), 1e-4, 1.0);
    let expected = (2.0 / (0.5 * STANDARD_GRAVITY_M_S2)).sqrt();
    assert_eq!(out.fate, Fate::Ground);
    assert!((out.time_s / expected - 1.0).abs() < 1e-4, "{} s, expected {expected} s", out.time_s);
    // The whole of gravity lifted: the droplet floats until the end of the flight.
    let float = ConstantForce { acceleration_m_s2: Vec3::new(0.0, 0.0, STANDARD_GRAVITY_M_S2) };
    assert_eq!(flown((((), BodyForce::GRAVITY), float), 1e-4, 1.0).fate, Fate::Airborne);
}

#[test]
fn a_force_of_ones_own_drives_a_droplet_against_drag() {
    // A sideways force a on a falling 20 um droplet (Re well below 1, so Stokes' drag holds
    // to about 0.5 %): with its relaxation time tau it drifts at a tau and falls at g tau.
    let (air, liquid) = (Air::default(), Liquid::default());
    let d = 20e-6;
    let push = ConstantForce { acceleration_m_s2: Vec3::new(1.0, 0.0, 0.0) };
    let terms = ((((), BodyForce::GRAVITY), Drag { air, liquid }), push);
    let out = flown(terms, d, 0.05);
    assert_eq!(out.fate, Fate::Ground);
    // Relaxed within a few tau (a few ms), it lands a / g of the height downwind.
    let expected_m = 0.05 / STANDARD_GRAVITY_M_S2;
    let drift_m = out.position.x;
    assert!((drift_m / expected_m - 1.0).abs() < 0.02, "drift {drift_m} m, Stokes {expected_m} m");
}
