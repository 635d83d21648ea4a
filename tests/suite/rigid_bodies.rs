//! Bodies that carry nozzles and targets: relative motion, no tunnelling through moving
//! targets, exact books and thread-independent results with moving bodies, and rapier's
//! suspension at rest and in free swing.

use crate::common::{manifest, on_threads, write};
use dropcast::bodies::roll_pitch_yaw;
use dropcast::report::{Timing, report};
use dropcast::scene::{Scene, read_scene};
use dropcast::spray::{Books, simulate};
use std::collections::BTreeMap;
use std::path::Path;

fn scene(dir: &Path, text: &str) -> Scene {
    read_scene(&write(dir, "scene.toml", text)).unwrap()
}

fn run(scene: &Scene) -> Books {
    simulate(scene, &dropcast::build::world(scene), &())
}

fn balance(b: &Books) {
    let fates =
        b.deposited_total().volume + b.ground.volume + b.left_domain.volume + b.airborne.volume;
    assert_eq!(fates, b.emitted.volume, "the books balance exactly");
    let counts = b.deposited_total().droplets
        + b.ground.droplets
        + b.left_domain.droplets
        + b.airborne.droplets;
    assert_eq!(counts, b.emitted.droplets);
}

/// Liquid volume and simulated droplets per organ, keyed by plant and organ.
fn organs(scene: &Scene, books: &Books) -> BTreeMap<String, (f64, u64)> {
    let world = dropcast::build::world(scene);
    let r = report(scene, &world, books, Timing { wall_time_s: 1.0, threads: 1 });
    r.organs
        .iter()
        .map(|o| (format!("{}/{}", o.plant, o.organ), (o.volume_ul, o.simulated_droplets)))
        .collect()
}

/// Two potted beet plants and one 110-03 nozzle 0.5 m above them; `motion` says which moves.
fn beet_scene(nozzle_body: &str, plants_body: &str, wind_x: f64, bodies: &str) -> String {
    let m = manifest();
    format!(
        r#"seed = 5
droplets = 40000
spray_time_s = 1.4
end_time_s = 60.0
[air]
wind_m_s = [{wind_x}, 0.0, 0.0]
[physics]
effects = ["gravity", "drag"]
[domain]
min_m = [-30.0, -3.0, 0.0]
max_m = [30.0, 3.0, 1.0]
[ground]
z_m = 0.0
{bodies}
[[nozzles]]
file = "{nozzle}"
position_m = [0.0, 0.0, 0.0]
{nozzle_body}
[[targets]]
kind = "canopy"
name = "beet"
{plants_body}
[[targets.rows]]
model = "{beet}"
origin_m = [0.0, 0.0, 0.0]
rows = 1
row_spacing_m = 0.5
plants_per_row = 2
plant_spacing_m = 0.3
random_yaw = true
seed = 3
"#,
        nozzle = m.join("assets/nozzles/11003-3bar-fitted.toml").display(),
        beet = m.join("assets/plants/sugar-beet-bbch16.obj").display(),
    )
}

#[test]
fn a_nozzle_moving_over_plants_equals_plants_moving_under_the_nozzle() {
    let dir = tempfile::tempdir().unwrap();
    // The carriage starts 0.4 m before the first plant and travels +X at 1 m/s in still air.
    let carriage = r#"
[[bodies]]
name = "carriage"
kind = "kinematic"
position_m = [-0.4, 0.0, 0.5]
velocity_m_s = [1.0, 0.0, 0.0]
"#;
    let moving_nozzle = scene(dir.path(), &beet_scene(r#"body = "carriage""#, "", 0.0, carriage));
    // The same seen from the nozzle: the plants (and the air with them) travel -X at 1 m/s.
    let belt = r#"
[[bodies]]
name = "nozzle_mount"
kind = "fixed"
position_m = [-0.4, 0.0, 0.5]
[[bodies]]
name = "belt"
kind = "kinematic"
velocity_m_s = [-1.0, 0.0, 0.0]
"#;
    let moving_plants =
        scene(dir.path(), &beet_scene(r#"body = "nozzle_mount""#, r#"body = "belt""#, -1.0, belt));
    let (a, b) = (run(&moving_nozzle), run(&moving_plants));
    balance(&a);
    balance(&b);
    let (a, b) = (organs(&moving_nozzle, &a), organs(&moving_plants, &b));
    assert_eq!(a.len(), b.len());
    let mut compared = 0;
    for (organ, &(va, na)) in &a {
        let (vb, nb) = b[organ];
        let n = na.max(nb);
        if n < 20 {
            continue;
        }
        // Three standard errors of a sum of about n droplets; the runs draw the same droplets
        // (same seed, same births in the nozzle's frame), so they agree far closer than that.
        let allowed = 3.0 * va.max(vb) / (n as f64).sqrt();
        assert!((va - vb).abs() <= allowed, "{organ}: {va} uL ({na}) vs {vb} uL ({nb})");
        compared += 1;
    }
    assert!(compared >= 12, "only {compared} organs were hit enough to compare");
}

/// A thin vertical plate (a plate on a body rolled 90 degrees) crossing a fan at 5 m/s, or a
/// plate spinning at 60 rpm under it, run with the given accuracy.
fn crossing_plate(dir: &Path, body: &str, tolerance_m: f64, max_step_s: f64) -> Books {
    let text = format!(
        r#"seed = 2
droplets = 20000
spray_time_s = 0.2
end_time_s = 0.3
[physics]
effects = ["gravity", "drag"]
[accuracy]
tolerance_m = {tolerance_m}
max_step_s = {max_step_s}
[domain]
min_m = [-3.0, -3.0, 0.0]
max_m = [3.0, 3.0, 1.0]
[ground]
z_m = 0.0
{body}
[[nozzles]]
parametric = {{ fan_angle_deg = 110.0, flow_rate_l_min = 1.2, pressure_bar = 3.0, dv10_um = 90.0, dv50_um = 220.0, dv90_um = 400.0 }}
position_m = [0.0, 0.0, 0.8]
[[targets]]
kind = "plate"
name = "plate"
body = "carrier"
center_m = [0.0, 0.0, 0.0]
size_m = [0.6, 0.4]
cell_mm = 20.0
"#
    );
    let s = scene(dir, &text);
    let books = run(&s);
    balance(&books);
    books
}

#[test]
fn a_thin_plate_crossing_a_fast_fan_or_spinning_under_it_is_not_tunnelled() {
    let dir = tempfile::tempdir().unwrap();
    // Upright in the XZ plane, its centre 0.4 m high, crossing the fan's sheet along Y at
    // 5 m/s from 0.5 m to the side: it sweeps through droplets falling at up to ~15 m/s.
    let crossing = r#"
[[bodies]]
name = "carrier"
kind = "kinematic"
position_m = [0.0, -0.5, 0.4]
rotation_deg = [90.0, 0.0, 0.0]
velocity_m_s = [0.0, 5.0, 0.0]
"#;
    // Flat, 0.4 m high, centred 0.2 m off the axis it spins about at 60 rpm.
    let spinning = r#"
[[bodies]]
name = "carrier"
kind = "kinematic"
position_m = [0.2, 0.0, 0.4]
spin_rpm = 60.0
"#;
    for body in [crossing, spinning] {
        // Steps as long as the tolerance allows, and steps of at most 0.5 ms (2.5 mm of the
        // plate's travel): a segment that slipped through the moving plate would put
        // droplets on the ground instead.
        let coarse = crossing_plate(dir.path(), body, 1e-5, 0.05);
        let fine = crossing_plate(dir.path(), body, 1e-5, 5e-4);
        let (c, f) = (coarse.targets[0].droplets, fine.targets[0].droplets);
        assert!(f > 200, "the plate must meet the fan: {f} droplets");
        // The paths agree to the tolerance; a tunnelling plate would lose a share of the
        // order of its speed times the step over the span the droplets cross it in.
        let rel = (c as f64 - f as f64).abs() / f as f64;
        assert!(rel < 0.005, "{c} droplets on the plate with long steps, {f} with short ones");
    }
}

/// A boom hung on a pendulum suspension behind a tractor, as boom-sway.toml has it.
/// The tractor drives at `tractor_velocity_x` m/s; the run lasts `end_time_s`.
fn boom(
    dir: &Path,
    (tractor_velocity_x, end_time_s): (f64, f64),
    boom_roll_deg: f64,
    bump_m: f64,
    damping: f64,
) -> String {
    let text = format!(
        r#"seed = 3
droplets = 2400
spray_time_s = 2.0
end_time_s = {end_time_s}
[physics]
effects = ["gravity", "drag"]
[domain]
min_m = [-6.0, -8.0, 0.0]
max_m = [16.0, 8.0, 3.0]
[ground]
z_m = 0.0
[terrain]
center_m = [5.0, 0.0]
size_m = [20.0, 3.0]
cell_mm = 20.0
[[terrain.bumps]]
center_m = [3.0, 0.9]
size_m = [0.5, 0.5]
height_m = {bump_m}
[[bodies]]
name = "tractor"
kind = "kinematic"
velocity_m_s = [{tractor_velocity_x}, 0.0, 0.0]
ride = {{ wheelbase_m = 2.5, track_m = 1.8 }}
[[bodies]]
name = "boom"
kind = "dynamic"
position_m = [-2.0, 0.0, 0.5]
rotation_deg = [{boom_roll_deg}, 0.0, 0.0]
mass_kg = 200.0
boxes = [{{ size_m = [0.2, 12.0, 0.2] }}]
hinge = {{ parent = "tractor", anchor_m = [-2.0, 0.0, 1.3], axis = [1.0, 0.0, 0.0], stiffness_n_m_per_rad = 4000.0, damping_n_m_s_per_rad = {damping} }}
[[nozzles]]
body = "boom"
parametric = {{ fan_angle_deg = 110.0, flow_rate_l_min = 1.2, pressure_bar = 3.0, dv10_um = 90.0, dv50_um = 220.0, dv90_um = 400.0 }}
position_m = [0.0, -5.75, 0.0]
[[nozzles]]
body = "boom"
parametric = {{ fan_angle_deg = 110.0, flow_rate_l_min = 1.2, pressure_bar = 3.0, dv10_um = 90.0, dv50_um = 220.0, dv90_um = 400.0 }}
position_m = [0.0, 5.75, 0.0]
"#
    );
    write(dir, "boom.toml", &text).display().to_string()
}

fn boom_track(path: &str) -> Vec<(f64, [f64; 3], [f64; 3])> {
    let scene = read_scene(Path::new(path)).unwrap();
    let world = dropcast::build::world(&scene);
    let (_, track) = world.bodies().iter().find(|(n, _)| n == "boom").unwrap();
    track.samples().map(|(t, p)| (t, p.translation.to_array(), roll_pitch_yaw(p))).collect()
}

#[test]
fn a_boom_at_rest_on_its_suspension_stays_at_rest() {
    let dir = tempfile::tempdir().unwrap();
    // Standing, and driving over flat ground (the bump is flattened).
    for velocity in [0.0, 2.0] {
        let track = boom_track(&boom(dir.path(), (velocity, 6.0), 0.0, 0.0, 1500.0));
        for (t, p, rpy) in &track {
            let drift = [p[0] - (-2.0 + velocity * t), p[1], p[2] - 0.5];
            assert!(drift.iter().all(|d| d.abs() < 1e-6), "t = {t} s: moved by {drift:?} m");
            assert!(rpy.iter().all(|a| a.abs() < 1e-6), "t = {t} s: turned by {rpy:?} rad");
        }
    }
}

#[test]
fn a_swinging_boom_has_the_period_of_its_pendulum_and_spring() {
    let dir = tempfile::tempdir().unwrap();
    // Released 2 degrees off its rest angle, undamped, the tractor standing.
    let track = boom_track(&boom(dir.path(), (0.0, 20.0), 2.0, 0.0, 0.0));
    let roll: Vec<(f64, f64)> = track.iter().map(|(t, _, rpy)| (*t, rpy[0])).collect();
    // Upward zero crossings, interpolated between samples.
    let crossings: Vec<f64> = roll
        .windows(2)
        .filter(|w| w[0].1 < 0.0 && w[1].1 >= 0.0)
        .map(|w| w[0].0 + (w[1].0 - w[0].0) * w[0].1 / (w[0].1 - w[1].1))
        .collect();
    assert!(crossings.len() >= 2, "{crossings:?}");
    let period = (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64;
    // A box of 200 kg, 12 m x 0.2 m across the roll axis, hung 0.8 m below the hinge.
    let (m, d, g) = (200.0, 0.8, dropcast::physics::STANDARD_GRAVITY_M_S2);
    let inertia = m * (12.0f64.powi(2) + 0.2f64.powi(2)) / 12.0 + m * d * d;
    let expected = std::f64::consts::TAU * (inertia / (4000.0 + m * g * d)).sqrt();
    // Rapier's joint is soft and its step 1 ms: 1 % of the period.
    assert!((period / expected - 1.0).abs() < 0.01, "period {period} s, expected {expected} s");
    let amplitude = roll.iter().map(|r| r.1.abs()).fold(0.0, f64::max);
    assert!((amplitude.to_degrees() - 2.0).abs() < 0.05, "swing of {} deg", amplitude.to_degrees());
}

#[test]
fn with_moving_and_dynamic_bodies_the_books_balance_and_threads_do_not_matter() {
    let dir = tempfile::tempdir().unwrap();
    let path = boom(dir.path(), (2.0, 6.0), 0.0, 0.1, 1500.0);
    let sway = read_scene(Path::new(&path)).unwrap().keeping_droplets();
    let turntable = read_scene(&manifest().join("scenes/turntable.toml"))
        .unwrap()
        .with_droplets(3000)
        .unwrap()
        .keeping_droplets();
    for s in [sway, turntable] {
        let one = on_threads(1, || run(&s));
        let two = on_threads(2, || run(&s));
        balance(&one);
        assert_eq!(one, two, "scene {}", s.name());
    }
}

#[test]
fn a_roll_that_takes_a_generation_plane_under_the_ground_is_warned_of() {
    let dir = tempfile::tempdir().unwrap();
    let nozzle = manifest().join("assets/nozzles/11003-3bar-fitted.toml");
    let text = std::fs::read_to_string(manifest().join("scenes/boom-roll.toml"))
        .unwrap()
        .replace("../assets/nozzles/11003-3bar-fitted.toml", &nozzle.display().to_string());
    let warnings = |text: &str| {
        let s = scene(dir.path(), text);
        dropcast::scene::motion_warnings(&s, dropcast::build::world(&s).bodies())
    };
    // The sheet breaks up 31 mm below the orifices: at 1.5 degrees the outer births stay
    // 0.32 m above the ground; at 5.3 degrees the outer nozzles' arms (5.75 m) dip 0.53 m
    // and take theirs below it.
    assert!(warnings(&text).is_empty(), "{:?}", warnings(&text));
    let steep = warnings(&text.replace("amplitude_deg = 1.5", "amplitude_deg = 5.3"));
    assert!(steep.iter().any(|w| w.contains("nozzle `n01`") && w.contains("below the ground")));
    assert!(steep.iter().any(|w| w.contains("nozzle `n24`")), "{steep:?}");
}
