//! Parameter sweeps (`dropcast sweep`): a scene run once per case, each case setting some of
//! its keys, one factor at a time or over the grid of every factor's values. Every case is
//! read and checked before any flies, one at a time, and the memory of the cases that fly at
//! once is estimated; the cases then fly in parallel, each as its own run (its books depend
//! on its scene and seed only), so a sweep gives the same table on any thread count.

use crate::budget::Footprint;
use crate::build;
use crate::report::{DriftCurve, DriftReduction, drift_curve, drift_reduction};
use crate::run::reference_drift;
use crate::scene::{Scene, SceneError, Setting, read_scene_with};
use crate::spray::simulate;
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// One factor: a key and the values it takes.
#[derive(Clone, Debug)]
pub struct Factor {
    pub key: String,
    pub values: Vec<Setting>,
}

/// The factors `--set KEY=V1,V2,...` names, each key once.
pub fn factors(texts: &[String]) -> Result<Vec<Factor>, String> {
    let mut factors: Vec<Factor> = Vec::new();
    for text in texts {
        let values = Setting::values(text).map_err(|e| format!("--set {e}"))?;
        let key = values[0].key.clone();
        if factors.iter().any(|f| f.key == key) {
            return Err(format!("--set names `{key}` twice"));
        }
        factors.push(Factor { key, values });
    }
    Ok(factors)
}

/// One run of a sweep: what it set, and what came out.
#[derive(Clone, Debug)]
pub struct SweepCase {
    pub settings: Vec<Setting>,
    pub figures: CaseFigures,
    /// The field's drift curve, in a field scene.
    pub drift: Option<DriftCurve>,
    /// Its nozzle's drift reduction, when the field has a reference nozzle (flown too).
    pub reduction: Option<DriftReduction>,
}

/// The key outputs of a case, percent of the emitted dose.
#[derive(Clone, Debug, PartialEq)]
pub struct CaseFigures {
    pub deposited_percent: f64,
    pub ground_percent: f64,
    pub left_domain_percent: f64,
    pub airborne_percent: f64,
    pub evaporated_percent: f64,
    pub mean_steps_per_droplet: f64,
}

/// A case that cannot run.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// A case's settings make the scene invalid: the error names the key; change the value
    /// given to `--set`.
    #[error("the case {settings} makes the scene invalid: {source}")]
    Case { settings: String, source: SceneError },
    /// A case asks for fewer droplets than its scene has nozzles.
    #[error("the case {settings}: droplets {source}")]
    Droplets { settings: String, source: crate::scene::SceneChange },
    /// The sweep's watch stopped it: no case is reported.
    #[error(transparent)]
    Stopped(#[from] crate::error::Stopped),
    /// More cases than one sweep runs: sweep fewer values, or split the sweep over several
    /// commands (one per value of a factor, say).
    #[error(
        "the factors make {cases:.3e} cases; a sweep runs at most {MAX_CASES}: give fewer values, or split it into several sweeps"
    )]
    TooManyCases { cases: f64 },
}

/// Cases one sweep runs: each is read twice (checked, then flown) and is a row of the table.
pub const MAX_CASES: usize = 10_000;

/// The cases: each factor's values with the others as the scene has them, or (`grid`) every
/// combination, the first factor varying slowest. Their number is bounded before any is
/// made.
pub fn cases(factors: &[Factor], grid: bool) -> Result<Vec<Vec<Setting>>, SweepError> {
    let counts = factors.iter().map(|f| f.values.len() as f64);
    let n = if grid { counts.product() } else { counts.sum() };
    if n > MAX_CASES as f64 {
        return Err(SweepError::TooManyCases { cases: n });
    }
    if !grid {
        return Ok(factors.iter().flat_map(|f| f.values.iter().map(|v| vec![v.clone()])).collect());
    }
    Ok(factors.iter().fold(vec![Vec::new()], |cases, f| {
        cases
            .iter()
            .flat_map(|c| {
                f.values.iter().map(move |v| c.iter().cloned().chain([v.clone()]).collect())
            })
            .collect()
    }))
}

fn label(settings: &[Setting]) -> String {
    settings.iter().map(Setting::to_string).collect::<Vec<_>>().join(" ")
}

/// One case's scene read (with `droplets` droplets if given) and checked.
/// What every case of a sweep overrides of its scene: `--droplets`, `--seed`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Overrides {
    pub droplets: Option<usize>,
    pub seed: Option<u64>,
}

fn scene(path: &Path, settings: &[Setting], every: Overrides) -> Result<Scene, SweepError> {
    let scene = read_scene_with(path, settings)
        .map_err(|source| SweepError::Case { settings: label(settings), source })?;
    let scene = match every.seed {
        Some(seed) => scene.with_seed(seed),
        None => scene,
    };
    match every.droplets {
        Some(n) => scene
            .with_droplets(n)
            .map_err(|source| SweepError::Droplets { settings: label(settings), source }),
        None => Ok(scene),
    }
}

/// What checking every case found: the files the sweep reads, its droplets, and the memory
/// it will hold at most.
pub struct Checked {
    pub inputs: Vec<PathBuf>,
    /// Droplets flown over all cases, their reference nozzles' included.
    pub droplets: usize,
    pub footprint: Footprint,
}

/// Reads and checks every case before anything flies, holding one case's scene at a time:
/// a sweep's memory is that of the cases flying at once, not of all its cases.
pub fn check(
    path: &Path,
    cases: &[Vec<Setting>],
    every: Overrides,
    threads: usize,
) -> Result<Checked, SweepError> {
    let mut checked = Checked { inputs: Vec::new(), droplets: 0, footprint: Footprint::NONE };
    for settings in cases {
        let scene = scene(path, settings, every)?;
        let runs = 1 + scene.has_reference_nozzle() as usize;
        checked.droplets += runs * scene.droplets();
        // A case holds its world and books while its reference nozzle flies.
        let footprint = Footprint::together(vec![Footprint::of_run(&scene, threads); runs]);
        if footprint.total_bytes() > checked.footprint.total_bytes() {
            checked.footprint = footprint;
        }
        for input in scene.inputs() {
            if !checked.inputs.contains(input) {
                checked.inputs.push(input.clone());
            }
        }
    }
    // As many cases fly at once as there are threads.
    let at_once = threads.clamp(1, cases.len().max(1));
    checked.footprint = Footprint::together(vec![checked.footprint; at_once]);
    Ok(checked)
}

/// Flies every case, in parallel, with its reference nozzle too when its field has one;
/// each case's scene is read again when it flies, as [`check`] read it. `watch` hears of
/// every droplet that lands, and may stop the sweep.
pub fn run(
    path: &Path,
    cases: &[Vec<Setting>],
    every: Overrides,
    watch: &dyn crate::spray::Watch,
) -> Result<Vec<SweepCase>, SweepError> {
    cases
        .par_iter()
        .map(|settings| {
            let scene = scene(path, settings, every)?;
            let world = build::world(&scene);
            let books = simulate(&scene, &world, watch);
            if watch.stopped() {
                return Err(crate::error::Stopped.into());
            }
            let emitted = books.emitted.volume;
            let percent = |v: crate::spray::Volume| 100.0 * v.ratio(emitted);
            let figures = CaseFigures {
                deposited_percent: percent(books.deposited_total().volume),
                ground_percent: percent(books.ground.volume),
                left_domain_percent: percent(books.left_domain.volume),
                airborne_percent: percent(books.airborne.volume),
                evaporated_percent: percent(books.evaporated.volume),
                mean_steps_per_droplet: books.work.steps as f64 / books.emitted.droplets as f64,
            };
            let drift = drift_curve(&scene, &books);
            let reduction = reference_drift(&scene, watch)?
                .and_then(|reference| Some(drift_reduction(drift.as_ref()?, &reference)));
            Ok(SweepCase { settings: settings.clone(), figures, drift, reduction })
        })
        .collect()
}
