//! What each of the air's effects costs when a scene names it: `cargo bench --bench
//! effects`. divan prints droplets/s of whole runs of `scenes/drift-nozzle.toml` (one
//! nozzle in a turbulent surface layer at 20 C and 50 %) with the effects it lists edited:
//! gravity and drag alone, then with evaporation, turbulence, or both, and all four with
//! the air the fan entrains.

use dropcast::scene::read_scene;
use dropcast::spray::simulate;
use std::path::Path;

fn main() {
    divan::main();
}

const EFFECTS: [&str; 5] = [
    "gravity, drag",
    "gravity, drag, evaporation",
    "gravity, drag, turbulence",
    "gravity, drag, turbulence, evaporation",
    "gravity, drag, turbulence, evaporation, entrained_air",
];

#[divan::bench(args = EFFECTS, sample_count = 5)]
fn drift_nozzle_5k(bencher: divan::Bencher, effects: &str) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("scenes/drift-nozzle.toml"))
        .expect("the committed scene")
        .replace("\"../assets/", &format!("\"{}/assets/", root.display()));
    let listed: Vec<String> = effects.split(", ").map(|e| format!("\"{e}\"")).collect();
    let text = text.replace(
        "effects = [\"gravity\", \"drag\", \"turbulence\", \"evaporation\"]",
        &format!("effects = [{}]", listed.join(", ")),
    );
    let dir = tempfile::tempdir().expect("a scratch folder");
    let path = dir.path().join("drift.toml");
    std::fs::write(&path, text).expect("a scratch scene");
    let scene = read_scene(&path).expect("a valid scene").with_droplets(5000).expect("droplets");
    let world = dropcast::build::world(&scene);
    bencher
        .counter(divan::counter::ItemsCount::new(scene.droplets()))
        .bench(|| simulate(&scene, &world, &()));
}
