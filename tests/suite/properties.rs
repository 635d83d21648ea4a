//! Property tests over random scenes: the books balance exactly and results do not depend
//! on the thread count.

use crate::common::on_threads;
use dropcast::scene::read_scene;
use dropcast::spray::simulate;
use proptest::prelude::*;

#[allow(clippy::too_many_arguments)] // One argument per random dimension of the scene.
fn scene_text(
    droplets: usize,
    seed: u64,
    wind: (f64, f64),
    plate_z: f64,
    plate_size: f64,
    nozzle_z: f64,
    tolerance: f64,
    integrator: &str,
) -> String {
    format!(
        r#"seed = {seed}
droplets = {droplets}
spray_time_s = 1.0
end_time_s = 20.0
[air]
wind_m_s = [{}, {}, 0.0]
[physics]
effects = ["gravity", "drag"]
[accuracy]
tolerance_m = {tolerance}
integrator = "{integrator}"
[domain]
min_m = [-4.0, -4.0, 0.0]
max_m = [4.0, 4.0, 2.0]
[ground]
z_m = 0.0
[[nozzles]]
parametric = {{ fan_angle_deg = 110.0, flow_rate_l_min = 1.2, pressure_bar = 3.0, dv10_um = 90.0, dv50_um = 220.0, dv90_um = 400.0 }}
position_m = [0.0, 0.0, {nozzle_z}]
[[targets]]
kind = "plate"
name = "plate"
center_m = [0.0, 0.0, {plate_z}]
size_m = [{plate_size}, {plate_size}]
cell_mm = 40.0
"#,
        wind.0, wind.1
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn books_balance_and_threads_do_not_matter(
        droplets in 20usize..400,
        seed in any::<u64>(),
        wind in (-6.0f64..6.0, -6.0f64..6.0),
        plate_z in 0.05f64..0.8,
        plate_size in 0.2f64..3.0,
        nozzle_z in 0.95f64..1.6,
        tolerance_exp in -7.0f64..-2.0,
        dopri in any::<bool>(),
    ) {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("scene.toml");
        let integrator = if dopri { "dopri5" } else { "exponential" };
        std::fs::write(&path, scene_text(droplets, seed, wind, plate_z, plate_size, nozzle_z, 10f64.powf(tolerance_exp), integrator)).unwrap();
        // Keep every droplet, to check each one's outcome on both thread counts.
        let scene = read_scene(&path).unwrap().keeping_droplets();
        let world = dropcast::build::world(&scene);
        let one = on_threads(1, || simulate(&scene, &world, &()));
        let two = on_threads(2, || simulate(&scene, &world, &()));
        let b = &one;
        prop_assert_eq!(b.emitted.droplets, droplets as u64);
        let fates = b.deposited_total().volume + b.ground.volume + b.left_domain.volume + b.airborne.volume;
        prop_assert_eq!(fates, b.emitted.volume);
        prop_assert_eq!(b.deposited_total().droplets + b.ground.droplets + b.left_domain.droplets + b.airborne.droplets, droplets as u64);
        let kept = one.droplets.as_ref().unwrap();
        prop_assert_eq!(kept.len(), droplets);
        prop_assert!(kept.iter().all(|(_, o)| o.position.is_finite() && o.time_s.is_finite()));
        prop_assert_eq!(&one, &two);
    }
}
