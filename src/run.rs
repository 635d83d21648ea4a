//! A run of a scene, as `dropcast run` makes it: the scene flown and reported, and, for a
//! drift trial that names a reference nozzle, the same field sprayed with that nozzle for
//! the drift reduction.

use crate::geometry::Track;
use crate::report::{DriftCurve, Report, Timing, drift_curve, report};
use crate::scene::Scene;
use crate::spray::{simulate_weighed, world_and_weights};
use std::time::Instant;

/// Flies `scene`, whose bodies' `tracks` are recorded (`scene.motion().tracks`), and
/// reports it, with the drift reduction against its reference nozzle where it has one.
/// `progress` is told of every block of droplets flown, the reference's too. The report's
/// timing is the scene's own flight, world built and droplets weighed included.
///
/// ```
/// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/flat-plate-500mm.toml");
/// let scene = dropcast::scene::read_scene(std::path::Path::new(path))?.with_droplets(2000)?;
/// let tracks = scene.motion().tracks(scene.end_time_s());
/// let report = dropcast::run::run(&scene, tracks, &|_| {});
/// // Every droplet of the plate's fan lands on the plate.
/// let deposited = report.summary.fates.deposited.all.fraction;
/// assert!(deposited > 0.99, "{deposited}");
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn run(
    scene: &Scene,
    tracks: Vec<(String, Track)>,
    progress: &(dyn Fn(usize) + Sync),
) -> Report {
    let start = Instant::now();
    let (world, simulated) = world_and_weights(scene, tracks);
    let books = simulate_weighed(scene, &world, &simulated, progress);
    let timing = Timing {
        wall_time_s: start.elapsed().as_secs_f64(),
        threads: rayon::current_num_threads(),
    };
    let mut report = report(scene, &world, &books, timing);
    // The reference flies in a world of its own: this one's goes first.
    drop((world, books));
    if let Some(curve) = reference_drift(scene, progress) {
        report.compare_with_reference(curve);
    }
    report
}

/// The drift curve of `scene`'s field sprayed with its reference nozzle, flown as
/// [`run`] flies a scene; `None` without one.
pub fn reference_drift(scene: &Scene, progress: &(dyn Fn(usize) + Sync)) -> Option<DriftCurve> {
    let reference = scene.with_reference_nozzle()?;
    let tracks = reference.motion().tracks(reference.end_time_s());
    let (world, simulated) = world_and_weights(&reference, tracks);
    let books = simulate_weighed(&reference, &world, &simulated, progress);
    drift_curve(&reference, &books)
}
