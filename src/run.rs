//! A run of a scene, as `dropcast run` makes it: the scene flown and reported, and, for a
//! drift trial that names a reference nozzle, the same field sprayed with that nozzle for
//! the drift reduction.

use crate::budget::Footprint;
use crate::error::{Error, Stopped};
use crate::geometry::Track;
use crate::report::{DriftCurve, Report, Timing, drift_curve, report};
use crate::scene::{
    Scene, SceneChange, Setting, motion_warnings, nozzle_leaving_domain, read_scene_with, survey,
};
use crate::spray::{Watch, simulate_weighed, world_and_weights};
use std::path::Path;
use std::time::Instant;

/// What a run changes of its scene file: `--set KEY=VALUE` settings, `--droplets`, `--seed`.
/// summary.json records them as `run_settings`.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct RunSettings {
    /// `KEY=VALUE`, the value in TOML (`impacts.model=stays`).
    #[serde(rename = "set")]
    pub settings: Vec<String>,
    pub droplets: Option<usize>,
    pub seed: Option<u64>,
}

/// The scene at `path` with `run`'s settings applied, each checked as the file's own key
/// would be.
pub fn load(path: &Path, run: &RunSettings) -> Result<Scene, Error> {
    let set = (run.settings.iter().map(|text| Setting::one(text)))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| Error::Input(format!("--set {e}")))?;
    let scene = read_scene_with(path, &set).map_err(|e| Error::Input(e.to_string()))?;
    run.counted(scene).map_err(|e| Error::Input(format!("--droplets {e}")))
}

impl RunSettings {
    /// `scene` with the run's droplet count and seed, where it gives them.
    pub fn counted(&self, scene: Scene) -> Result<Scene, SceneChange> {
        let scene = match self.droplets {
            Some(n) => scene.with_droplets(n)?,
            None => scene,
        };
        Ok(match self.seed {
            Some(s) => scene.with_seed(s),
            None => scene,
        })
    }
}

/// A run ready to fly: its scene and its bodies' tracks.
pub struct Prepared {
    pub scene: Scene,
    pub tracks: Vec<(String, Track)>,
}

/// The scene at `path` with `run`'s settings, refused beyond the memory `limit` (bytes) or
/// when its bodies carry a nozzle out of the domain, its bodies moved; `warn` is told what a
/// user should know before it flies.
pub fn prepare(
    path: &Path,
    run: &RunSettings,
    limit: Option<u64>,
    warn: &dyn Fn(&str),
) -> Result<Prepared, Error> {
    ready(load(path, run)?, path, limit, warn)
}

/// As [`prepare`], for a scene already read (from `path`, which messages name: a file, or
/// `<scene text>` in the folder of a text's files).
pub fn ready(
    scene: Scene,
    path: &Path,
    limit: Option<u64>,
    warn: &dyn Fn(&str),
) -> Result<Prepared, Error> {
    Footprint::of_run(&scene, rayon::current_num_threads()).fits(path, limit)?;
    for w in survey(&scene).warnings {
        warn(&w);
    }
    // The bodies move before anything is written: a nozzle carried out of the domain is
    // refused first.
    let tracks = scene.motion().tracks(scene.end_time_s());
    if let Some(e) = nozzle_leaving_domain(&scene, &tracks) {
        return Err(Error::Input(format!("{}: {e}", path.display())));
    }
    for w in motion_warnings(&scene, &tracks) {
        warn(&w);
    }
    Ok(Prepared { scene, tracks })
}

/// Flies `scene`, whose bodies' `tracks` are recorded (`scene.motion().tracks`), and
/// reports it, with the drift reduction against its reference nozzle where it has one.
/// `watch` is told of every block of droplets flown, the reference's too, and may stop the
/// run. The report's timing is the scene's own flight, world built and droplets weighed
/// included.
///
/// ```
/// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/flat-plate-500mm.toml");
/// let scene = dropcast::scene::read_scene(std::path::Path::new(path))?.with_droplets(2000)?;
/// let tracks = scene.motion().tracks(scene.end_time_s());
/// let report = dropcast::run::run(&scene, tracks, &())?;
/// // Every droplet of the plate's fan lands on the plate.
/// let deposited = report.summary.fates.deposited.all.fraction;
/// assert!(deposited > 0.99, "{deposited}");
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn run(
    scene: &Scene,
    tracks: Vec<(String, Track)>,
    watch: &dyn Watch,
) -> Result<Report, Stopped> {
    let start = Instant::now();
    let (world, simulated) = world_and_weights(scene, tracks, watch);
    if watch.stopped() {
        return Err(Stopped);
    }
    let books = simulate_weighed(scene, &world, &simulated, watch);
    if watch.stopped() {
        return Err(Stopped);
    }
    let timing = Timing {
        wall_time_s: start.elapsed().as_secs_f64(),
        threads: rayon::current_num_threads(),
    };
    let mut report = report(scene, &world, &books, timing);
    // The reference flies in a world of its own: this one's goes first.
    drop((world, books));
    if let Some(curve) = reference_drift(scene, watch)? {
        report.compare_with_reference(curve);
    }
    Ok(report)
}

/// The drift curve of `scene`'s field sprayed with its reference nozzle, flown as
/// [`run`] flies a scene; `None` without one.
pub fn reference_drift(scene: &Scene, watch: &dyn Watch) -> Result<Option<DriftCurve>, Stopped> {
    let Some(reference) = scene.with_reference_nozzle() else { return Ok(None) };
    let tracks = reference.motion().tracks(reference.end_time_s());
    let (world, simulated) = world_and_weights(&reference, tracks, watch);
    if watch.stopped() {
        return Err(Stopped);
    }
    let books = simulate_weighed(&reference, &world, &simulated, watch);
    match watch.stopped() {
        true => Err(Stopped),
        false => Ok(drift_curve(&reference, &books)),
    }
}
