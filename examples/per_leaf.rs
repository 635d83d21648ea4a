//! Runs a scene through the library and prints its per-leaf table to standard output, the
//! same bytes as the `leaves.csv` that `dropcast run` writes for it:
//!
//! ```sh
//! cargo run --release --example per_leaf -- scenes/wheat-canopy.toml 20000
//! ```

use std::error::Error;
use std::io::Write;
use std::path::Path;

fn main() -> Result<(), Box<dyn Error>> {
    let usage = "usage: per_leaf SCENE DROPLETS";
    let mut args = std::env::args().skip(1);
    let (path, droplets) = (args.next().ok_or(usage)?, args.next().ok_or(usage)?);
    let scene = dropcast::scene::read_scene(Path::new(&path))?.with_droplets(droplets.parse()?)?;
    let tracks = scene.motion().tracks(scene.end_time_s());
    let report = dropcast::run::run(&scene, tracks, &())?;
    let tables = dropcast::output::tables(&report);
    let leaves = tables.iter().find(|t| t.name == "leaves").ok_or("the scene has no canopy")?;
    std::io::stdout().lock().write_all(&leaves.csv())?;
    Ok(())
}
