//! Droplets per second on the seed's flat-plate scene: `cargo bench --bench flat_plate`.
//! divan prints the throughput (items/s = droplets/s) of whole runs at two droplet counts.

use dropcast::scene::{Scene, read_scene};
use dropcast::spray::simulate;
use std::path::Path;

fn main() {
    divan::main();
}

fn scene(droplets: usize) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/flat-plate-500mm.toml");
    let mut scene = read_scene(&path).expect("the committed scene is valid");
    scene.droplets = droplets;
    scene
}

#[divan::bench(sample_count = 10)]
fn flat_plate_20k(bencher: divan::Bencher) {
    let scene = scene(20_000);
    bencher
        .counter(divan::counter::ItemsCount::new(scene.droplets))
        .bench(|| simulate(&scene, &|_| ()));
}

#[divan::bench(sample_count = 3)]
fn flat_plate_1m(bencher: divan::Bencher) {
    let scene = scene(1_000_000);
    bencher
        .counter(divan::counter::ItemsCount::new(scene.droplets))
        .bench(|| simulate(&scene, &|_| ()));
}

#[divan::bench(sample_count = 10)]
fn headwind_20k(bencher: divan::Bencher) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/flat-plate-500mm-headwind.toml");
    let scene = read_scene(&path).expect("the committed scene is valid");
    bencher
        .counter(divan::counter::ItemsCount::new(scene.droplets))
        .bench(|| simulate(&scene, &|_| ()));
}
