//! Hard cases stay numerically stable and physically right.

use dropcast::Vec3;
use dropcast::geometry::{
    Aabb, Canopy, Crossing, ModelOrgan, Placement, PlantModel, Target, TargetShape, World,
};
use dropcast::physics::{Air, Effects, Liquid, STANDARD_GRAVITY_M_S2, Terms};
use dropcast::scene::Accuracy;
use dropcast::spray::{Birth, Fate, Outcome, Volume};
use std::sync::Arc;

const LOOSEST: Accuracy = Accuracy {
    tolerance_m: Accuracy::LOOSEST_TOLERANCE_M,
    max_step_s: Accuracy::LONGEST_STEP_S,
    max_steps: 10_000_000,
    integrator: dropcast::physics::Integrator::Exponential,
    collision: dropcast::scene::Collision::Ray,
};

/// Flies a droplet under drag (and gravity if asked) in a uniform wind at the loosest accuracy.
fn fly_one(gravity: bool, wind: Vec3, world: &World, birth: &Birth, end_time_s: f64) -> Outcome {
    let effects = Effects { gravity, drag: true, buoyancy: false, ..Effects::default() };
    let terms = Terms::of(effects, Air::default(), Liquid::default());
    dropcast::spray::fly_one(&terms, wind, world, &LOOSEST, (birth, 0), end_time_s)
}

fn open_air(ground: f64) -> World {
    let far = 1e7;
    World::build(&[], ground, Aabb { min: Vec3::new(-far, -far, -far), max: Vec3::splat(far) })
}

fn birth(position: Vec3, velocity: Vec3, diameter_m: f64) -> Birth {
    Birth {
        index: 0,
        nozzle: 0,
        time_s: 0.0,
        position,
        velocity,
        diameter_m,
        nonvolatile_kg: 0.0,
        volume: Volume::from_m3(1e-12),
    }
}

fn finite(o: &Outcome) -> bool {
    o.position.is_finite() && o.time_s.is_finite()
}

#[test]
fn zero_relative_velocity_is_regular() {
    // At rest in still air without gravity: Re = 0 for the whole flight; nothing moves.
    let at_rest = fly_one(
        false,
        Vec3::ZERO,
        &open_air(f64::NEG_INFINITY),
        &birth(Vec3::Z, Vec3::ZERO, 50e-6),
        100.0,
    );
    assert!(finite(&at_rest) && at_rest.fate == Fate::Airborne);
    assert_eq!(at_rest.position, Vec3::Z);
    // Carried by the wind at exactly its speed: the droplet moves with it, drag stays zero.
    let wind = Vec3::new(3.0, -1.0, 0.0);
    let carried =
        fly_one(false, wind, &open_air(f64::NEG_INFINITY), &birth(Vec3::Z, wind, 50e-6), 10.0);
    assert!((carried.position - (Vec3::Z + wind * 10.0)).length() < 1e-9, "{carried:?}");
}

#[test]
fn a_thirty_metre_per_second_wind_carries_droplets_without_blow_up() {
    for d in [1e-6, 20e-6, 200e-6, 3e-3] {
        let o = fly_one(
            true,
            Vec3::new(30.0, 0.0, 0.0),
            &open_air(0.0),
            &birth(Vec3::Z, Vec3::ZERO, d),
            1e6,
        );
        assert!(finite(&o) && o.fate == Fate::Ground, "{d}: {o:?}");
        // Drift lags the wind by at most its speed times the Stokes relaxation time.
        let stokes_lag = 30.0 * 998.0 * d * d / (18.0 * 1.818e-5);
        let lag = 30.0 * o.time_s - o.position.x;
        assert!(
            lag >= 0.0 && lag <= stokes_lag * (1.0 + 1e-6) + 1e-9,
            "{d}: lag {lag} vs {stokes_lag}"
        );
    }
}

#[test]
fn ten_minutes_of_flight_for_a_fine_droplet_settle_at_its_terminal_speed() {
    let d = 3e-6;
    let o = fly_one(
        true,
        Vec3::ZERO,
        &open_air(0.0),
        &birth(Vec3::Z, Vec3::new(0.0, 0.0, -5.0), d),
        600.0,
    );
    assert_eq!(o.fate, Fate::Airborne);
    let drag = dropcast::physics::DragLaw::new(d, &Air::default(), &Liquid::default());
    let vt = dropcast::physics::terminal_velocity(&drag, STANDARD_GRAVITY_M_S2);
    // The 5 m/s start relaxes within 30 us, adding at most 5 m/s times the Stokes time.
    let fallen = 1.0 - o.position.z;
    let head_start = fallen - 600.0 * vt;
    let stokes = 998.0 * d * d / (18.0 * 1.818e-5);
    assert!(
        head_start > 0.0 && head_start <= 5.0 * stokes + 1e-7,
        "fell {fallen} m, terminal {vt} m/s"
    );
    assert!(o.steps < 2_000, "{} steps", o.steps);
}

fn plate(center: Vec3, size: f64, cell: f64) -> Target {
    Target {
        name: "plate".into(),
        shape: TargetShape::Plate { center, size_m: [size, size], cell_m: cell },
        placement: Placement::Fixed,
    }
}

#[test]
fn grazing_rays_hit_where_they_cross_and_coplanar_ones_stay_finite() {
    let domain = Aabb { min: Vec3::splat(-10.0), max: Vec3::splat(10.0) };
    let t = World::build(&[plate(Vec3::ZERO, 1.0, 0.01)], f64::NEG_INFINITY, domain);
    // Falling 1e-6 over 1 m of travel: crosses z = 0 at x = 0.
    let c = t.first_crossing(Vec3::new(-0.4, 0.1, 0.4e-6), Vec3::new(0.6, 0.1, -0.6e-6), 0.0, 1.0);
    match c {
        Some(Crossing::Surface(c)) => {
            assert!((c.fraction - 0.4).abs() < 1e-9, "{}", c.fraction)
        }
        other => panic!("{other:?}"),
    }
    // In the plate's plane: a miss, not a NaN.
    let coplanar = t.first_crossing(Vec3::new(-0.4, 0.1, 0.0), Vec3::new(0.6, 0.1, 0.0), 0.0, 1.0);
    assert_eq!(coplanar, None);
}

#[test]
fn a_droplet_starting_inside_a_closed_surface_lands_on_its_inside() {
    // A closed box of two plates and four walls, as one canopy surface.
    let mut organs = Vec::new();
    let q = |a: Vec3, b: Vec3, c: Vec3, d: Vec3| (vec![a, b, c, d], vec![[0u32, 1, 2], [0, 2, 3]]);
    let (lo, hi) = (Vec3::splat(-0.1), Vec3::splat(0.1));
    let corners = |x: f64, y: f64, z: f64| {
        Vec3::new(
            if x > 0.0 { hi.x } else { lo.x },
            if y > 0.0 { hi.y } else { lo.y },
            if z > 0.0 { hi.z } else { lo.z },
        )
    };
    for (name, (v, f)) in [
        (
            "top",
            q(
                corners(-1., -1., 1.),
                corners(1., -1., 1.),
                corners(1., 1., 1.),
                corners(-1., 1., 1.),
            ),
        ),
        (
            "bottom",
            q(
                corners(-1., -1., -1.),
                corners(-1., 1., -1.),
                corners(1., 1., -1.),
                corners(1., -1., -1.),
            ),
        ),
    ] {
        let vertices = v.iter().map(|&p| p + Vec3::Z).collect();
        organs.push(ModelOrgan { name: name.into(), vertices, triangles: f });
    }
    let domain = Aabb { min: Vec3::splat(-10.0), max: Vec3::splat(10.0) };
    let canopy = Canopy::single("box", PlantModel::new("box", organs));
    let target = Target {
        name: "box".into(),
        shape: TargetShape::Canopy(Arc::new(canopy)),
        placement: Placement::Fixed,
    };
    let t = World::build(&[target], 0.0, domain);
    let o =
        fly_one(true, Vec3::ZERO, &t, &birth(Vec3::new(0.0, 0.0, 1.0), Vec3::ZERO, 100e-6), 100.0);
    match o.fate {
        // Falls onto the bottom, hit from above: the bottom's normal points down (outward).
        Fate::Deposited { backface, .. } => {
            assert!(backface && (o.position.z - 0.9).abs() < 1e-9, "{o:?}")
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn sliver_triangles_neither_leak_nor_break_the_film() {
    // Two triangles sharing a long edge with a sliver of width 1e-9 m between them.
    let v = vec![
        Vec3::new(0.0, 0.0, 0.0),
        Vec3::new(1.0, 0.0, 0.0),
        Vec3::new(0.5, 1e-9, 0.0),
        Vec3::new(0.5, -0.5, 0.0),
        Vec3::new(0.5, 0.5, 0.0),
    ];
    let f = vec![[0u32, 3, 1], [0, 1, 2], [0, 2, 4], [2, 1, 4]];
    let organ = ModelOrgan { name: "sliver".into(), vertices: v, triangles: f };
    let s = Canopy::single("p", PlantModel::new("sliver", vec![organ]));
    let domain = Aabb { min: Vec3::splat(-10.0), max: Vec3::splat(10.0) };
    let t = World::build(
        &[Target {
            name: "s".into(),
            shape: TargetShape::Canopy(Arc::new(s)),
            placement: Placement::Fixed,
        }],
        f64::NEG_INFINITY,
        domain,
    );
    for k in 0..1000 {
        let x = 0.001 + 0.998 * k as f64 / 1000.0;
        for y in [0.0, 0.5e-9, 1e-9, -1e-12] {
            let hit = t.first_crossing(Vec3::new(x, y, 1.0), Vec3::new(x, y, -1.0), 0.0, 1.0);
            assert!(matches!(hit, Some(Crossing::Surface(_))), "leak at ({x}, {y})");
        }
    }
    assert!((0..4).all(|i| t.area_m2(i) > 0.0 && t.area_m2(i).is_finite()));
}

#[test]
fn a_canopy_ten_kilometres_from_the_origin_keeps_millimetre_accuracy() {
    let flight = |origin: Vec3| {
        let domain =
            Aabb { min: origin - Vec3::new(5.0, 5.0, 0.0), max: origin + Vec3::new(5.0, 5.0, 3.0) };
        let t =
            World::build(&[plate(origin + Vec3::new(0.0, 0.0, 0.3), 6.0, 0.05)], origin.z, domain);
        let start = origin + Vec3::new(0.01, -0.02, 1.0);
        let o = fly_one(
            true,
            Vec3::new(1.5, 0.5, 0.0),
            &t,
            &birth(start, Vec3::new(0.0, 3.0, -8.0), 150e-6),
            100.0,
        );
        assert!(matches!(o.fate, Fate::Deposited { .. }), "{o:?}");
        o.position - origin
    };
    let near = flight(Vec3::ZERO);
    let far = flight(Vec3::new(10_000.0, -10_000.0, 0.0));
    assert!((near - far).length() < 1e-3, "{near:?} vs {far:?}");
}

#[test]
fn one_droplet_is_flown_with_the_integrator_it_is_given() {
    // A 20 um droplet relaxes in 1.2 ms: explicit Euler at 10 ms steps blows up, the
    // exponential scheme does not.
    let terms = Terms::of(
        Effects { gravity: true, drag: true, buoyancy: false, ..Effects::default() },
        Air::default(),
        Liquid::default(),
    );
    let b = birth(Vec3::Z, Vec3::new(0.0, 0.0, -5.0), 20e-6);
    let with = |integrator| {
        let accuracy = Accuracy { integrator, max_step_s: 0.01, ..LOOSEST };
        dropcast::spray::fly_one(&terms, Vec3::ZERO, &open_air(0.0), &accuracy, (&b, 0), 100.0)
    };
    let euler = with(dropcast::physics::Integrator::Euler);
    assert!(euler.diverged && euler.fate == Fate::Airborne, "{euler:?}");
    let exponential = with(dropcast::physics::Integrator::Exponential);
    assert!(!exponential.diverged && exponential.fate == Fate::Ground, "{exponential:?}");
}
