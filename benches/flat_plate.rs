//! Droplets per second on the seed's flat-plate case: `cargo bench --bench flat_plate`.
//! divan prints the throughput (items/s = droplets/s) of whole runs at two droplet counts,
//! on the fitted nozzle (`flat-plate-500mm`) and on the seed's own setup.

use dropcast::scene::read_scene;
use dropcast::spray::simulate;
use std::path::Path;

fn main() {
    divan::main();
}

fn bench_scene(bencher: divan::Bencher, file: &str, droplets: Option<usize>) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes").join(file);
    let mut scene = read_scene(&path).expect("the committed scene is valid");
    if let Some(n) = droplets {
        scene = scene.with_droplets(n).expect("enough droplets for the scene's nozzles");
    }
    // A whole run: the world is built, then the droplets flown.
    bencher
        .counter(divan::counter::ItemsCount::new(scene.droplets()))
        .bench(|| simulate(&scene, &dropcast::build::world(&scene), &()));
}

#[divan::bench(sample_count = 10)]
fn flat_plate_20k(bencher: divan::Bencher) {
    bench_scene(bencher, "flat-plate-500mm.toml", None);
}

#[divan::bench(sample_count = 3)]
fn flat_plate_1m(bencher: divan::Bencher) {
    bench_scene(bencher, "flat-plate-500mm.toml", Some(1_000_000));
}

#[divan::bench(sample_count = 10)]
fn headwind_20k(bencher: divan::Bencher) {
    bench_scene(bencher, "flat-plate-500mm-headwind.toml", None);
}

#[divan::bench(sample_count = 10)]
fn seed_setup_20k(bencher: divan::Bencher) {
    bench_scene(bencher, "seed-setup-500mm.toml", None);
}

#[divan::bench(sample_count = 3)]
fn seed_setup_1m(bencher: divan::Bencher) {
    bench_scene(bencher, "seed-setup-500mm.toml", Some(1_000_000));
}
