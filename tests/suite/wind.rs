//! Wind profiles: a fine droplet carried by the log law lands where the integral of the
//! profile puts it; scenes read the profile, take a canopy's height from its targets, and
//! give the same books on any thread count.

use crate::common::{manifest, on_threads, write};
use dropcast::Vec3;
use dropcast::geometry::{Aabb, World};
use dropcast::physics::{
    Air, Effects, Integrator, Liquid, SurfaceLayer, Terms, VON_KARMAN, WindField,
};
use dropcast::scene::read_scene;
use dropcast::scene::{Accuracy, Collision};
use dropcast::spray::{Birth, Fate, Volume, fly_one, simulate};

fn layer() -> SurfaceLayer {
    SurfaceLayer {
        toward: Vec3::X,
        reference_speed_m_s: 3.0,
        reference_height_m: 2.0,
        roughness_length_m: 0.02,
        displacement_height_m: 0.0,
        inverse_obukhov_length_per_m: 0.0,
        canopy_height_m: 0.0,
        canopy_attenuation: 0.0,
        ground_z_m: 0.0,
    }
}

#[test]
fn a_fine_droplet_drifts_by_the_profile_integrated_over_its_fall() {
    let far = 1e4;
    let world = World::build(&[], 0.0, Aabb { min: Vec3::splat(-far), max: Vec3::splat(far) });
    let terms = Terms::of(
        Effects { gravity: true, drag: true, buoyancy: false, ..Effects::default() },
        Air::default(),
        Liquid::default(),
    );
    let accuracy = Accuracy {
        tolerance_m: 1e-6,
        max_step_s: 1.0,
        max_steps: 10_000_000,
        integrator: Integrator::Exponential,
        collision: Collision::Ray,
    };
    let wind = layer().wind();
    let height = 1.0;
    // 30 um: it settles at about 27 mm/s and follows the air within milliseconds.
    let birth = |velocity: Vec3| Birth {
        index: 0,
        nozzle: 0,
        time_s: 0.0,
        position: Vec3::new(0.0, 0.0, height),
        velocity,
        diameter_m: 30e-6,
        nonvolatile_kg: 0.0,
        volume: Volume::from_m3(1e-12),
    };
    // Its settling speed, from the fall in still air.
    let still = fly_one(&terms, Vec3::ZERO, &world, &accuracy, (&birth(Vec3::ZERO), 0), 1e4);
    assert_eq!(still.fate, Fate::Ground);
    let settling_m_s = height / still.time_s;
    let start = WindField::LogProfile(wind).velocity_at(Vec3::new(0.0, 0.0, height));
    let blown = fly_one(
        &terms,
        WindField::LogProfile(wind),
        &world,
        &accuracy,
        (&birth(start - Vec3::Z * settling_m_s), 0),
        1e4,
    );
    assert_eq!(blown.fate, Fate::Ground);
    // x = (1/v_s) integral of u dz from z0 to H = u*/(kappa v_s) [H (ln(H/z0) - 1) + z0].
    let (u_star, z0) = (layer().friction_velocity_m_s(), 0.02);
    let expected =
        u_star / (VON_KARMAN * settling_m_s) * (height * ((height / z0).ln() - 1.0) + z0);
    let rel = blown.position.x / expected - 1.0;
    // The droplet lags the air by its relaxation time (3 ms of a 37 s fall, 1e-4); the
    // steps follow the profile to the tolerance.
    assert!(rel.abs() < 1e-3, "landed at {} m, expected {expected} m", blown.position.x);
    assert!(blown.position.y.abs() < 1e-9);
}

fn wheat_log_wind() -> dropcast::scene::Scene {
    read_scene(&manifest().join("scenes/wheat-log-wind.toml")).unwrap().with_droplets(4000).unwrap()
}

#[test]
fn a_canopys_height_comes_from_its_targets_and_threads_do_not_matter() {
    let scene = wheat_log_wind();
    let WindField::LogProfile(w) = scene.wind() else { panic!("a log profile") };
    // The wheat's top, as `dropcast check` reports the canopy: 0.195 m.
    let top = scene.targets()[0].shape.canopy().unwrap().bounds().max.z;
    assert!((w.layer().canopy_height_m - top).abs() < 1e-12 && (top - 0.195).abs() < 1e-3);
    let world = dropcast::build::world(&scene);
    let one = on_threads(1, || simulate(&scene, &world, &()));
    let two = on_threads(2, || simulate(&scene, &world, &()));
    assert_eq!(one, two);
    let b = &one;
    let fates =
        b.deposited_total().volume + b.ground.volume + b.left_domain.volume + b.airborne.volume;
    assert_eq!(fates, b.emitted.volume);
}

#[test]
fn errors_in_the_wind_point_at_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let base = "seed = 1\ndroplets = 10\nspray_time_s = 1.0\nend_time_s = 10.0\n[physics]\neffects = [\"gravity\", \"drag\"]\n[domain]\nmin_m = [-1.0, -1.0, 0.0]\nmax_m = [1.0, 1.0, 2.0]\n[[nozzles]]\nparametric = { fan_angle_deg = 110.0, flow_rate_l_min = 1.2, pressure_bar = 3.0, dv10_um = 90.0, dv50_um = 220.0, dv90_um = 400.0 }\nposition_m = [0.0, 0.0, 1.0]\n";
    let log = "[air.wind]\nprofile = \"log\"\nspeed_m_s = 3.0\nreference_height_m = 2.0\nroughness_length_m = 0.02\n";
    let cases = [
        (format!("{base}{log}"), "air.wind.profile", "add [ground]"),
        (
            format!("{base}[ground]\nz_m = 0.0\n{log}displacement_height_m = 2.5\n"),
            "air.wind.reference_height_m",
            "must lie above",
        ),
        (
            format!("{base}[ground]\nz_m = 0.0\n{log}canopy_attenuation = 2.0\n"),
            "air.wind.canopy_attenuation",
            "canopy target",
        ),
        (
            format!("{base}[ground]\nz_m = 0.0\n{log}obukhov_length_m = 0.5\n"),
            "air.wind.obukhov_length_m",
            "below 1 m",
        ),
        (
            format!("{base}[ground]\nz_m = 0.0\n[air]\nwind_m_s = [1.0, 0.0, 0.0]\n{log}"),
            "air.wind_m_s",
            "either",
        ),
    ];
    for (text, key, problem) in cases {
        let path = write(dir.path(), "wind.toml", &text);
        let err = read_scene(&path).unwrap_err().to_string();
        assert!(err.contains(key) && err.contains(problem), "expected `{key}` {problem}: {err}");
    }
}
