//! Parameter sweeps (`dropcast sweep`): a scene run once per case, each case setting some of
//! its keys, one factor at a time or over the grid of every factor's values. Every case is
//! read and checked before any flies; the cases then fly in parallel, each as its own run
//! (its books depend on its scene and seed only), so a sweep gives the same table on any
//! thread count.

use crate::report::{DriftCurve, DriftReduction, drift_curve, drift_reduction};
use crate::scene::{Scene, SceneError, Setting, read_scene_with};
use crate::spray::simulate;
use rayon::prelude::*;
use std::path::Path;

/// One factor: a key and the values it takes.
#[derive(Clone, Debug)]
pub struct Factor {
    pub key: String,
    pub values: Vec<Setting>,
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
}

/// The cases: each factor's values with the others as the scene has them, or (`grid`) every
/// combination, the first factor varying slowest.
pub fn cases(factors: &[Factor], grid: bool) -> Vec<Vec<Setting>> {
    if !grid {
        return factors.iter().flat_map(|f| f.values.iter().map(|v| vec![v.clone()])).collect();
    }
    factors.iter().fold(vec![Vec::new()], |cases, f| {
        cases
            .iter()
            .flat_map(|c| {
                f.values.iter().map(move |v| c.iter().cloned().chain([v.clone()]).collect())
            })
            .collect()
    })
}

fn label(settings: &[Setting]) -> String {
    settings.iter().map(Setting::to_string).collect::<Vec<_>>().join(" ")
}

/// Reads every case's scene (with `droplets` droplets if given), checking them all before
/// anything flies.
pub fn scenes(
    path: &Path,
    cases: &[Vec<Setting>],
    droplets: Option<usize>,
) -> Result<Vec<Scene>, SweepError> {
    cases
        .iter()
        .map(|settings| {
            let scene = read_scene_with(path, settings)
                .map_err(|source| SweepError::Case { settings: label(settings), source })?;
            match droplets {
                Some(n) => scene
                    .with_droplets(n)
                    .map_err(|source| SweepError::Droplets { settings: label(settings), source }),
                None => Ok(scene),
            }
        })
        .collect()
}

/// Flies every case, in parallel, with its reference nozzle too when its field has one;
/// `progress` hears of every droplet that lands.
pub fn run(
    scenes: &[Scene],
    cases: &[Vec<Setting>],
    progress: &(dyn Fn(usize) + Sync),
) -> Vec<SweepCase> {
    scenes
        .par_iter()
        .zip(cases)
        .map(|(scene, settings)| {
            let world = scene.world();
            let books = simulate(scene, &world, progress);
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
            let drift = drift_curve(scene, &books);
            let reduction = scene.with_reference_nozzle().and_then(|reference| {
                let world = reference.world();
                let books = simulate(&reference, &world, progress);
                let reference = drift_curve(&reference, &books)?;
                Some(drift_reduction(drift.as_ref()?, &reference))
            });
            SweepCase { settings: settings.clone(), figures, drift, reduction }
        })
        .collect()
}
