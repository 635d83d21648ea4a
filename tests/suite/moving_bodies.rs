//! A moving target is met where it is at each step's time: a plate carried along a track
//! under a fixed nozzle gives what the same plate at rest gives under a nozzle moving the
//! other way, in air moving with it (Galilean relativity, which drag respects).

use dropcast::Vec3;
use dropcast::geometry::{Aabb, Placement, Target, TargetShape, Track, World};
use dropcast::physics::{Air, Effects, Integrator, Liquid, Terms};
use dropcast::scene::{Accuracy, Collision};
use dropcast::spray::{Birth, Fate, Volume, fly_one};
use parry3d_f64::math::Pose;

/// A plate at rest, or carried along `track` (m/s) for a minute.
fn world(track: Option<Vec3>) -> World {
    let placement = track.map_or(Placement::Fixed, |_| Placement::Carried { body: 0 });
    let plate = Target {
        name: "plate".into(),
        shape: TargetShape::Plate {
            center: Vec3::new(0.0, 0.0, 0.3),
            size_m: [0.6, 0.6],
            cell_m: 0.1,
        },
        placement,
    };
    let far = 1e4;
    let domain = Aabb { min: Vec3::splat(-far), max: Vec3::splat(far) };
    let bodies = track
        .map(|v| {
            let poses = vec![Pose::IDENTITY, Pose::from_translation(v * 60.0)];
            ("belt".to_string(), Track::new(60.0, poses))
        })
        .into_iter()
        .collect();
    World::with_bodies(&[plate], bodies, 0.0, domain)
}

#[test]
fn a_travelling_plate_under_a_fixed_nozzle_equals_a_plate_at_rest_under_a_moving_one() {
    let track = Vec3::new(0.8, -0.3, 0.0);
    let moving = world(Some(track));
    let at_rest = world(None);
    let effects = Effects { gravity: true, drag: true, buoyancy: false, ..Effects::default() };
    let terms = Terms::of(effects, Air::default(), Liquid::default());
    let accuracy = Accuracy {
        tolerance_m: 1e-6,
        max_step_s: 0.01,
        max_steps: 1_000_000,
        integrator: Integrator::Exponential,
        collision: Collision::Ray,
    };
    let (mut deposited, mut ground) = (0, 0);
    for i in 0..400u32 {
        let k = i as f64;
        // A fan of droplets from 0.8 m, born over half a second, 40 to 520 um.
        let angle = (k * 0.618_034).fract() * 1.6 - 0.8;
        let birth = Birth {
            index: i,
            nozzle: 0,
            time_s: 0.5 * (k * 0.414_214).fract(),
            position: Vec3::new(0.0, 0.0, 0.8),
            velocity: Vec3::new(0.5 * angle, 12.0 * angle.sin(), -12.0 * angle.cos()),
            diameter_m: 40e-6 + 480e-6 * (k * 0.732_051).fract(),
            nonvolatile_kg: 0.0,
            volume: Volume::from_m3(1e-12),
        };
        // In the plate's frame the nozzle moves by -track, and so does the air.
        let relative = Birth {
            position: birth.position - track * birth.time_s,
            velocity: birth.velocity - track,
            ..birth
        };
        let a = fly_one(&terms, Vec3::ZERO, &moving, &accuracy, (&birth, 7), 60.0);
        let b = fly_one(&terms, -track, &at_rest, &accuracy, (&relative, 7), 60.0);
        assert_eq!(a.fate, b.fate, "droplet {i}");
        assert!((a.time_s - b.time_s).abs() < 1e-9, "droplet {i}: {a:?} vs {b:?}");
        let back = b.position + track * b.time_s;
        assert!((a.position - back).length() < 1e-9, "droplet {i}: {a:?} vs {b:?}");
        match a.fate {
            Fate::Deposited { .. } => deposited += 1,
            Fate::Ground => ground += 1,
            other => panic!("droplet {i}: {other:?}"),
        }
    }
    // Both fates are exercised: the plate meets some droplets and lets others pass.
    assert!(deposited > 100 && ground > 50, "{deposited} deposited, {ground} on the ground");
}
