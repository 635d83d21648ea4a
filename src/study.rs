//! Studies of the simulator itself: what accuracy costs (`dropcast study accuracy`), and
//! the air's effects against their laws (`dropcast study air`: Taylor's dispersion, a
//! droplet's diameter as it evaporates).
//!
//! Every run of a study shares the scene's births (same seed), so the integrator rows differ
//! only by how the flights were integrated; the droplet-count rows vary the seed to measure
//! the statistical error. Errors are against a reference run: the same droplets integrated
//! by Dormand-Prince at a very tight tolerance for the integrators, many more droplets for
//! the count.

use crate::Vec3;
use crate::budget::Footprint;
use crate::build;
use crate::error::Error;
use crate::geometry::{Aabb, World};
use crate::physics::sphere_volume_m3;
use crate::physics::{
    Air, Effects, Evaporation, Integrator, Liquid, Terms, Turbulence, TurbulenceField, WindField,
    wet_bulb_depression_k,
};
use crate::report::{TransverseProfile, organ_volumes_ul};
use crate::scene::{Accuracy, Collision, Scene, SceneChange};
use crate::spray::{Birth, Books, Fate, Volume, fly_one, simulate};
use rayon::prelude::*;
use serde::Serialize;
use std::time::Instant;

/// A row of study_accuracy.csv.
#[derive(Clone, Debug, Serialize)]
pub struct StudyRow {
    pub study: &'static str,
    pub integrator: Integrator,
    /// Tolerance (m) of adaptive schemes, step (s) of fixed-step ones, droplets of counts.
    pub setting: f64,
    pub droplets: usize,
    pub wall_time_s: f64,
    /// Mean and largest distance between where each droplet ended and where it ended in the
    /// reference (same droplet, same fate); counts rows leave them empty.
    pub landing_error_mean_m: Option<f64>,
    pub landing_error_max_m: Option<f64>,
    pub fate_mismatches: usize,
    /// Sum over gutters of |fraction - reference fraction|.
    pub transverse_l1: Option<f64>,
    /// Sum over organs of |volume - reference volume| / reference canopy volume.
    pub leaf_error: Option<f64>,
    /// Ground deposit in a 1 m band across the map at 5 m and 20 m downwind of the first
    /// nozzle, % of the emitted dose per metre, and its standard error (drift scenes).
    pub drift_5m_percent_per_m: Option<f64>,
    pub drift_5m_se: Option<f64>,
    pub drift_20m_percent_per_m: Option<f64>,
    pub drift_20m_se: Option<f64>,
    /// |drift - reference drift| / reference drift, for the droplet-count rows.
    pub drift_5m_error: Option<f64>,
    pub drift_20m_error: Option<f64>,
    /// Mean and standard deviation of how far downwind the droplets that reached the ground
    /// landed, m (the tolerance rows of turbulent scenes).
    pub landing_downwind_mean_m: Option<f64>,
    pub landing_downwind_sd_m: Option<f64>,
    pub steps_per_droplet: f64,
    pub stopped: usize,
    pub diverged: usize,
}

/// Settings of the integrator study: (scheme, tolerance or step).
pub const INTEGRATOR_SETTINGS: [(Integrator, f64); 16] = [
    (Integrator::Exponential, 1e-2),
    (Integrator::Exponential, 1e-3),
    (Integrator::Exponential, 1e-4),
    (Integrator::Exponential, 1e-5),
    (Integrator::Exponential, 1e-6),
    (Integrator::Dopri5, 1e-2),
    (Integrator::Dopri5, 1e-4),
    (Integrator::Dopri5, 1e-6),
    (Integrator::Dopri5, 1e-8),
    (Integrator::Rk4, 1e-3),
    (Integrator::Rk4, 3e-4),
    (Integrator::Rk4, 1e-4),
    (Integrator::Euler, 1e-3),
    (Integrator::Euler, 3e-4),
    (Integrator::Euler, 1e-4),
    (Integrator::Euler, 3e-5),
];

/// Tolerance of the reference integration, m.
pub const REFERENCE_TOLERANCE_M: f64 = 1e-10;

fn with(
    scene: &Scene,
    integrator: Integrator,
    setting: f64,
    droplets: usize,
    seed: u64,
) -> Result<Scene, SceneChange> {
    let mut accuracy = Accuracy { integrator, ..*scene.accuracy() };
    match integrator {
        Integrator::Exponential | Integrator::Dopri5 => accuracy.tolerance_m = setting,
        Integrator::Euler | Integrator::Rk4 => accuracy.max_step_s = setting,
    }
    scene.clone().with_droplets(droplets)?.with_seed(seed).with_accuracy(accuracy)
}

fn timed(scene: &Scene, world: &World) -> (Books, f64) {
    let start = Instant::now();
    let books = simulate(scene, world, &());
    (books, start.elapsed().as_secs_f64())
}

/// Gutter fractions of the transverse distribution, if the scene collects one.
fn transverse(scene: &Scene, books: &Books) -> Option<Vec<f64>> {
    let t = books.transverse.as_ref()?;
    Some(TransverseProfile::of(t, scene).gutters.iter().map(|g| g.fraction).collect())
}

fn leaves(world: &World, books: &Books) -> Option<Vec<f64>> {
    let volumes = organ_volumes_ul(world, books);
    (!volumes.is_empty()).then_some(volumes)
}

fn l1(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).sum()
}

fn relative_l1(a: &[f64], reference: &[f64]) -> f64 {
    l1(a, reference) / reference.iter().sum::<f64>().max(f64::MIN_POSITIVE)
}

/// The distances downwind at which drift is read, m.
pub const DRIFT_DISTANCES_M: [f64; 2] = [5.0, 20.0];

/// The first nozzle's place and the wind's direction over the ground, if the scene has a
/// ground map and a wind.
fn downwind(scene: &Scene) -> Option<(Vec3, Vec3)> {
    scene.ground_map.as_ref()?;
    let toward = match scene.wind {
        WindField::LogProfile(w) => w.layer().toward,
        WindField::Uniform(w) => Vec3::new(w.0.x, w.0.y, 0.0).try_normalize()?,
    };
    Some((scene.nozzle_at_start(0).0, toward))
}

/// Ground deposit (% of the emitted dose per metre) in 1 m bands across the map at each of
/// [`DRIFT_DISTANCES_M`] downwind (the cells whose centres lie within half a metre before
/// it, or up to it), with its standard error from the cells' squared volumes.
fn drift(scene: &Scene, books: &Books) -> Option<[(f64, f64); 2]> {
    let (origin, toward) = downwind(scene)?;
    let ground = books.ground_map.as_ref()?;
    let emitted = books.emitted.volume.m3();
    let m = &ground.map;
    Some(DRIFT_DISTANCES_M.map(|distance| {
        let (mut volume, mut squares) = (0.0, 0.0);
        for (i, (cell, square)) in ground.cells.iter().zip(&ground.squares).enumerate() {
            let (ix, iy) = (i % m.cells[0], i / m.cells[0]);
            let centre = Vec3::new(
                m.min_m[0] + (ix as f64 + 0.5) * m.cell_m,
                m.min_m[1] + (iy as f64 + 0.5) * m.cell_m,
                origin.z,
            );
            let along = (centre - origin).dot(toward) - distance;
            if (-0.5..0.5).contains(&along) {
                volume += cell.volume.m3();
                squares += square.si();
            }
        }
        (100.0 * volume / emitted, 100.0 * squares.sqrt() / emitted)
    }))
}

/// Mean and standard deviation of how far downwind the kept droplets that reached the
/// ground landed.
fn landing_downwind(scene: &Scene, books: &Books) -> Option<(f64, f64)> {
    let (origin, toward) = downwind(scene)?;
    let landed: Vec<f64> = books
        .droplets
        .as_ref()?
        .iter()
        .filter(|(_, o)| o.fate == Fate::Ground)
        .map(|(_, o)| (o.position - origin).dot(toward))
        .collect();
    if landed.len() < 2 {
        return None;
    }
    let n = landed.len() as f64;
    let mean = landed.iter().sum::<f64>() / n;
    let variance = landed.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / (n - 1.0);
    Some((mean, variance.sqrt()))
}

struct Reference<'w> {
    books: Books,
    world: &'w World,
    transverse: Option<Vec<f64>>,
    leaves: Option<Vec<f64>>,
    drift: Option<[(f64, f64); 2]>,
}

impl<'w> Reference<'w> {
    fn new(scene: &Scene, world: &'w World, books: Books) -> Self {
        Self {
            transverse: transverse(scene, &books),
            leaves: leaves(world, &books),
            drift: drift(scene, &books),
            books,
            world,
        }
    }
}

fn row(
    study: &'static str,
    scene: &Scene,
    setting: f64,
    books: &Books,
    time: f64,
    reference: &Reference,
) -> StudyRow {
    let (mut sum, mut max, mut same, mut mismatches) = (0.0, 0.0f64, 0usize, 0usize);
    // Landing errors need every droplet, which the integrator and collision studies keep.
    let landing = books.droplets.as_ref().zip(reference.books.droplets.as_ref());
    if let Some((droplets, reference)) = landing {
        for ((_, o), (_, r)) in droplets.iter().zip(reference) {
            if std::mem::discriminant(&o.fate) == std::mem::discriminant(&r.fate)
                && !o.stopped
                && !r.stopped
            {
                let e = (o.position - r.position).length();
                sum += e;
                max = max.max(e);
                same += 1;
            } else {
                mismatches += 1;
            }
        }
    }
    let droplets = books.emitted.droplets as usize;
    let drift = drift(scene, books);
    let at = |k: usize| drift.map(|d| d[k]);
    let drift_error =
        |k: usize| drift.zip(reference.drift).map(|(d, r)| (d[k].0 - r[k].0).abs() / r[k].0);
    let downwind = landing_downwind(scene, books);
    StudyRow {
        study,
        integrator: scene.accuracy.integrator,
        setting,
        droplets,
        wall_time_s: time,
        landing_error_mean_m: (landing.is_some() && same > 0).then(|| sum / same as f64),
        landing_error_max_m: (landing.is_some() && same > 0).then_some(max),
        fate_mismatches: mismatches,
        transverse_l1: transverse(scene, books)
            .zip(reference.transverse.as_ref())
            .map(|(a, b)| l1(&a, b)),
        leaf_error: leaves(reference.world, books)
            .zip(reference.leaves.as_ref())
            .map(|(a, b)| relative_l1(&a, b)),
        drift_5m_percent_per_m: at(0).map(|d| d.0),
        drift_5m_se: at(0).map(|d| d.1),
        drift_20m_percent_per_m: at(1).map(|d| d.0),
        drift_20m_se: at(1).map(|d| d.1),
        drift_5m_error: drift_error(0),
        drift_20m_error: drift_error(1),
        landing_downwind_mean_m: downwind.map(|l| l.0),
        landing_downwind_sd_m: downwind.map(|l| l.1),
        steps_per_droplet: books.work.steps as f64 / droplets as f64,
        stopped: (books.work.stopped.droplets + books.work.diverged) as usize,
        diverged: books.work.diverged as usize,
    }
}

/// A row as the study tells it while it runs: the setting, its time and its errors.
impl std::fmt::Display for StudyRow {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let or_dash = |e: Option<f64>, shown: fn(f64) -> String| e.map_or("-".into(), shown);
        write!(
            f,
            "{:<10} {:<11?} {:>9.1e}  {:>8.3} s  landing error {:>9}  transverse L1 {:>8}  leaves {:>8}  drift 5 m {:>9}  20 m {:>9}  stopped {}",
            self.study,
            self.integrator,
            self.setting,
            self.wall_time_s,
            or_dash(self.landing_error_mean_m, |e| format!("{e:.2e}")),
            or_dash(self.transverse_l1, |e| format!("{e:.4}")),
            or_dash(self.leaf_error, |e| format!("{e:.4}")),
            or_dash(self.drift_5m_percent_per_m, |e| format!("{e:.4}")),
            or_dash(self.drift_20m_percent_per_m, |e| format!("{e:.4}")),
            self.stopped
        )
    }
}

/// The settings of `dropcast study accuracy`; each field is a flag of it
/// (`collision_droplets` is `--collision-droplets`).
#[derive(Clone, Debug)]
pub struct AccuracyStudy {
    /// Droplets of the integrator study (every setting flies the same ones).
    pub droplets: usize,
    /// Flight time of the integrator study.
    pub end_time_s: f64,
    /// Droplets of the ray-against-sphere comparison.
    pub collision_droplets: usize,
    /// Droplet counts of the statistical study, each at `repeats` seeds against
    /// `reference_droplets`.
    pub counts: Vec<usize>,
    pub repeats: usize,
    pub reference_droplets: usize,
    /// Droplets of each tolerance run of a turbulent scene (which replaces the integrator
    /// and collision studies).
    pub stochastic_droplets: usize,
}

impl AccuracyStudy {
    /// The memory the study of `scene` needs, refusing a setting the scene cannot run.
    pub fn footprint(&self, scene: &Scene) -> Result<Footprint, Error> {
        if self.repeats == 0 {
            return Err(Error::Input("--repeats must be at least 1".into()));
        }
        let flags = [
            ("--droplets", self.droplets),
            ("--collision-droplets", self.collision_droplets),
            ("--reference-droplets", self.reference_droplets),
            ("--stochastic-droplets", self.stochastic_droplets),
        ];
        for (flag, n) in flags.into_iter().chain(self.counts.iter().map(|&n| ("--counts", n))) {
            scene.clone().with_droplets(n).map_err(|e| Error::Input(format!("{flag} {e}")))?;
        }
        if !(self.end_time_s.is_finite() && self.end_time_s > 0.0) {
            return Err(Error::Input("--end-time-s must be a finite number > 0".into()));
        }
        // The statistical study holds its reference beside each run it compares; the
        // integrator and collision studies keep every droplet to compare landings.
        let threads = rayon::current_num_threads();
        let largest = (self.counts.iter().copied())
            .chain([self.droplets, self.collision_droplets, self.stochastic_droplets])
            .max()
            .unwrap_or(1);
        let with = |n: usize| {
            let s = scene.clone().with_droplets(n).expect("checked above");
            Footprint::of_run(&s.keeping_droplets(), threads)
        };
        Ok(Footprint::together([with(self.reference_droplets), with(largest)]))
    }

    /// Runs the study of `scene`, telling `show` of every row as it is done: its rows and
    /// the count laws fitted to them.
    pub fn run(
        &self,
        scene: &Scene,
        show: &dyn Fn(&StudyRow),
    ) -> Result<(Vec<StudyRow>, Vec<CountLaw>), Error> {
        let refused = |e: SceneChange| Error::Input(e.to_string());
        let mut rows = if scene.turbulence().is_some() {
            tolerances(scene, self.stochastic_droplets, show).map_err(refused)?
        } else {
            let mut rows =
                integrators(scene, self.droplets, self.end_time_s, show).map_err(refused)?;
            rows.extend(collisions(scene, self.collision_droplets, show).map_err(refused)?);
            rows
        };
        let counts =
            droplet_counts(scene, &self.counts, self.repeats, self.reference_droplets, show)
                .map_err(refused)?;
        let laws: Vec<_> = [
            count_law(&counts, "transverse_l1", |r| r.transverse_l1),
            count_law(&counts, "leaf_error", |r| r.leaf_error),
            count_law(&counts, "drift_5m_error", |r| r.drift_5m_error),
            count_law(&counts, "drift_20m_error", |r| r.drift_20m_error),
        ]
        .into_iter()
        .flatten()
        .collect();
        rows.extend(counts);
        Ok((rows, laws))
    }
}

/// Every integrator at several settings on `droplets` droplets of the scene, flown for at
/// most `end_time_s` (fine droplets take minutes; the fixed-step schemes would take hours).
pub fn integrators(
    scene: &Scene,
    droplets: usize,
    end_time_s: f64,
    report: &dyn Fn(&StudyRow),
) -> Result<Vec<StudyRow>, SceneChange> {
    let world = build::world(scene);
    let end_time_s = end_time_s.min(scene.end_time_s).max(scene.spray_time_s);
    let unbounded = Accuracy { max_steps: u32::MAX, ..*scene.accuracy() };
    let base =
        scene.clone().keeping_droplets().with_end_time_s(end_time_s)?.with_accuracy(unbounded)?;
    let reference_scene =
        with(&base, Integrator::Dopri5, REFERENCE_TOLERANCE_M, droplets, scene.seed)?;
    let (reference_books, reference_time) = timed(&reference_scene, &world);
    let reference = Reference::new(&reference_scene, &world, reference_books);
    let mut rows = vec![row(
        "reference",
        &reference_scene,
        REFERENCE_TOLERANCE_M,
        &reference.books,
        reference_time,
        &reference,
    )];
    report(&rows[0]);
    for &(integrator, setting) in &INTEGRATOR_SETTINGS {
        let s = with(&base, integrator, setting, droplets, scene.seed)?;
        let (books, time) = timed(&s, &world);
        rows.push(row("integrator", &s, setting, &books, time, &reference));
        report(rows.last().expect("just pushed"));
    }
    Ok(rows)
}

/// Tolerances of the stochastic study, loosest first; the last is its reference.
pub const STOCHASTIC_TOLERANCES_M: [f64; 5] = [1e-2, 3e-3, 1e-3, 3e-4, 1e-4];

/// For scenes whose flights are random (turbulence): the same droplets and seed at each of
/// [`STOCHASTIC_TOLERANCES_M`]. A droplet's path depends on its steps, so landings are
/// compared as statistics (where the ground droplets land downwind, the drift at 5 m and
/// 20 m, each with its standard error), not droplet by droplet.
pub fn tolerances(
    scene: &Scene,
    droplets: usize,
    report: &dyn Fn(&StudyRow),
) -> Result<Vec<StudyRow>, SceneChange> {
    let world = build::world(scene);
    let base = scene.clone().keeping_droplets();
    let tightest = STOCHASTIC_TOLERANCES_M[STOCHASTIC_TOLERANCES_M.len() - 1];
    let reference_scene = with(&base, Integrator::Exponential, tightest, droplets, scene.seed)?;
    let (reference_books, reference_time) = timed(&reference_scene, &world);
    let reference = Reference::new(&reference_scene, &world, reference_books);
    let mut rows = Vec::new();
    for &tolerance in &STOCHASTIC_TOLERANCES_M[..STOCHASTIC_TOLERANCES_M.len() - 1] {
        let s = with(&base, Integrator::Exponential, tolerance, droplets, scene.seed)?;
        let (books, time) = timed(&s, &world);
        rows.push(statistics(row("tolerance", &s, tolerance, &books, time, &reference)));
        report(&rows[rows.len() - 1]);
    }
    let books = &reference.books;
    let last = row("tolerance", &reference_scene, tightest, books, reference_time, &reference);
    rows.push(statistics(last));
    report(&rows[rows.len() - 1]);
    Ok(rows)
}

/// A row without its pathwise errors, which against a random reference mean nothing.
fn statistics(r: StudyRow) -> StudyRow {
    StudyRow { landing_error_mean_m: None, landing_error_max_m: None, fate_mismatches: 0, ..r }
}

/// Casts of the droplet's sphere against rays on the same `droplets` droplets: the time of
/// each, and how far the ray's deposits are from the sphere's (the `setting` is 1 for
/// spheres, 0 for rays).
pub fn collisions(
    scene: &Scene,
    droplets: usize,
    report: &dyn Fn(&StudyRow),
) -> Result<Vec<StudyRow>, SceneChange> {
    let world = build::world(scene);
    let cast = |collision| Accuracy { collision, ..*scene.accuracy() };
    let sphere = scene.clone().keeping_droplets().with_droplets(droplets)?;
    let sphere = sphere.with_accuracy(cast(Collision::Sphere))?;
    let (sphere_books, sphere_time) = timed(&sphere, &world);
    let reference = Reference::new(&sphere, &world, sphere_books);
    let ray = sphere.clone().with_accuracy(cast(Collision::Ray))?;
    let (ray_books, ray_time) = timed(&ray, &world);
    let rows = vec![
        row("collision", &sphere, 1.0, &reference.books, sphere_time, &reference),
        row("collision", &ray, 0.0, &ray_books, ray_time, &reference),
    ];
    rows.iter().for_each(report);
    Ok(rows)
}

/// The statistical error of the transverse distribution and of per-leaf deposits against
/// `reference_droplets` droplets, for each count, averaged over `repeats` seeds.
pub fn droplet_counts(
    scene: &Scene,
    counts: &[usize],
    repeats: usize,
    reference_droplets: usize,
    report: &dyn Fn(&StudyRow),
) -> Result<Vec<StudyRow>, SceneChange> {
    let integrator = scene.accuracy.integrator;
    let setting = scene.accuracy.tolerance_m;
    let world = build::world(scene);
    let reference_seed = scene.seed.wrapping_add(1_000_000);
    let reference_scene = with(scene, integrator, setting, reference_droplets, reference_seed)?;
    let (reference_books, _) = timed(&reference_scene, &world);
    let reference = Reference::new(&reference_scene, &world, reference_books);
    let mut rows = Vec::new();
    for &n in counts {
        let runs = (0..repeats as u64)
            .map(|k| {
                let s = with(scene, integrator, setting, n, scene.seed.wrapping_add(k))?;
                let (books, time) = timed(&s, &world);
                Ok(row("droplets", &s, n as f64, &books, time, &reference))
            })
            .collect::<Result<Vec<StudyRow>, SceneChange>>()?;
        let mean = |f: &dyn Fn(&StudyRow) -> Option<f64>| {
            let v: Vec<f64> = runs.iter().filter_map(f).collect();
            (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
        };
        let mut r = runs[0].clone();
        r.wall_time_s = runs.iter().map(|r| r.wall_time_s).sum::<f64>() / repeats as f64;
        r.transverse_l1 = mean(&|r| r.transverse_l1);
        r.leaf_error = mean(&|r| r.leaf_error);
        r.drift_5m_error = mean(&|r| r.drift_5m_error);
        r.drift_20m_error = mean(&|r| r.drift_20m_error);
        report(&r);
        rows.push(r);
    }
    Ok(rows)
}

/// Least-squares slope and intercept of ln(error) against ln(N), and the droplets needed
/// for each wanted error on that line.
#[derive(Debug, Serialize)]
pub struct CountLaw {
    pub metric: &'static str,
    pub slope: f64,
    pub error_at_10000: f64,
    pub droplets_for_10_percent: f64,
    pub droplets_for_5_percent: f64,
    pub droplets_for_2_percent: f64,
}

pub fn count_law(
    rows: &[StudyRow],
    metric: &'static str,
    pick: fn(&StudyRow) -> Option<f64>,
) -> Option<CountLaw> {
    let points: Vec<(f64, f64)> = rows
        .iter()
        .filter_map(|r| pick(r).filter(|e| *e > 0.0).map(|e| ((r.droplets as f64).ln(), e.ln())))
        .collect();
    if points.len() < 2 {
        return None;
    }
    let n = points.len() as f64;
    let (mx, my) =
        (points.iter().map(|p| p.0).sum::<f64>() / n, points.iter().map(|p| p.1).sum::<f64>() / n);
    let slope = points.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum::<f64>()
        / points.iter().map(|p| (p.0 - mx).powi(2)).sum::<f64>();
    let intercept = my - slope * mx;
    let needed = |e: f64| ((e.ln() - intercept) / slope).exp();
    Some(CountLaw {
        metric,
        slope,
        error_at_10000: (intercept + slope * 10000f64.ln()).exp(),
        droplets_for_10_percent: needed(0.10),
        droplets_for_5_percent: needed(0.05),
        droplets_for_2_percent: needed(0.02),
    })
}

/// A row of taylor.csv: tracers' displacement variance at a time in homogeneous turbulence.
#[derive(Clone, Debug, Serialize)]
pub struct TaylorRow {
    pub time_s: f64,
    /// Per component, pooled over the three.
    pub variance_m2: f64,
    /// Its standard error, sqrt(2 / (3 n)) of it for Gaussian displacements.
    pub variance_se_m2: f64,
    /// Taylor's law for an exponential autocorrelation, 2 sigma^2 T [t - T (1 - e^-t/T)].
    pub taylor_m2: f64,
}

/// A row as the study tells it while it runs: the variance against Taylor's law.
impl std::fmt::Display for TaylorRow {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "t {:>8.4} s  variance {:.4e} m2 (+- {:.1e})  Taylor {:.4e} m2  ({:+.1} %)",
            self.time_s,
            self.variance_m2,
            self.variance_se_m2,
            self.taylor_m2,
            100.0 * (self.variance_m2 / self.taylor_m2 - 1.0)
        )
    }
}

/// Standard deviation and Lagrangian time scale of the air study's homogeneous turbulence.
pub const TAYLOR_SIGMA_M_S: f64 = 0.5;
pub const TAYLOR_TIME_SCALE_S: f64 = 0.2;

/// Tolerance of the air study's flights, m.
const AIR_STUDY_TOLERANCE_M: f64 = 1e-3;

fn open_air() -> (World, Accuracy) {
    let far = 1e5;
    let world = World::build(&[], -far, Aabb { min: Vec3::splat(-far), max: Vec3::splat(far) });
    let accuracy = Accuracy {
        tolerance_m: AIR_STUDY_TOLERANCE_M,
        max_step_s: 1.0,
        max_steps: u32::MAX,
        integrator: Integrator::Exponential,
        collision: Collision::Ray,
    };
    (world, accuracy)
}

fn at_rest(index: u32, height_m: f64, diameter_m: f64, nonvolatile_kg: f64) -> Birth {
    Birth {
        index,
        nozzle: 0,
        time_s: 0.0,
        position: Vec3::new(0.0, 0.0, height_m),
        velocity: Vec3::ZERO,
        diameter_m,
        nonvolatile_kg,
        volume: Volume::from_m3(sphere_volume_m3(diameter_m)),
    }
}

/// `tracers` 1 um droplets without gravity, flown through homogeneous turbulence to times
/// from 0.01 T to 50 T: their spread against Taylor's law.
pub fn taylor(tracers: usize) -> Vec<TaylorRow> {
    let (sigma, t_l) = (TAYLOR_SIGMA_M_S, TAYLOR_TIME_SCALE_S);
    let field =
        TurbulenceField::Homogeneous { sigma_m_s: Vec3::splat(sigma), lagrangian_time_s: t_l };
    let (air, liquid) = (Air::default(), Liquid::default());
    let terms = Terms {
        turbulence: Some(Turbulence::new(field, air, liquid, 0.0)),
        ..Terms::of(Effects { drag: true, ..Effects::default() }, air, liquid)
    };
    let (world, accuracy) = open_air();
    (0..=14)
        .map(|k| {
            let time_s = t_l * 0.01 * 5000f64.powf(k as f64 / 14.0);
            let sum: f64 = (0..tracers as u32)
                .into_par_iter()
                .map(|i| {
                    let b = at_rest(i, 0.0, 1e-6, 0.0);
                    let o = fly_one(&terms, Vec3::ZERO, &world, &accuracy, (&b, 1), time_s);
                    o.position.length_squared()
                })
                .sum();
            let variance_m2 = sum / (3.0 * tracers as f64);
            TaylorRow {
                time_s,
                variance_m2,
                variance_se_m2: variance_m2 * (2.0 / (3.0 * tracers as f64)).sqrt(),
                taylor_m2: 2.0
                    * sigma
                    * sigma
                    * t_l
                    * (time_s - t_l * (1.0 - (-time_s / t_l).exp())),
            }
        })
        .collect()
}

/// A row of evaporation.csv: one droplet's diameter and height over its flight.
#[derive(Clone, Debug, Serialize)]
pub struct EvaporationRow {
    pub start_diameter_um: f64,
    pub nonvolatile_fraction: f64,
    pub time_s: f64,
    pub diameter_um: f64,
    pub height_m: f64,
    pub fate: &'static str,
}

/// The air of the evaporation figure: 20 C, 50 % relative humidity.
pub const EVAPORATION_AIR: (f64, f64) = (20.0, 50.0);

/// The first seconds of each flight, sampled 200 times (residues take minutes to land).
pub const EVAPORATION_SHOWN_S: f64 = 12.0;

/// Droplets of 30 to 150 um released at rest 1 m above the ground in still air at 20 C and
/// 50 %, water and a tank mix with 1 % non-volatile: their diameter over the first
/// seconds, and where they end.
pub fn evaporation_paths() -> Vec<EvaporationRow> {
    let (air, water) = (Air::default(), Liquid::default());
    let (t, rh) = EVAPORATION_AIR;
    let evaporation = Evaporation::new(&air, water.density_kg_m3, wet_bulb_depression_k(t, rh));
    let terms = Terms {
        evaporation: Some(evaporation),
        ..Terms::of(Effects { gravity: true, drag: true, ..Effects::default() }, air, water)
    };
    let far = 1e5;
    let world =
        World::build(&[], 0.0, Aabb { min: Vec3::new(-far, -far, -1.0), max: Vec3::splat(far) });
    let (_, accuracy) = open_air();
    let height = 1.0;
    let mut rows = Vec::new();
    for fraction in [0.0, 0.01] {
        for d_um in [30.0, 50.0, 70.0, 100.0, 150.0] {
            let d0 = d_um * 1e-6;
            let nonvolatile_kg = fraction * water.density_kg_m3 * sphere_volume_m3(d0);
            let b = at_rest(0, height, d0, nonvolatile_kg);
            let end = fly_one(&terms, Vec3::ZERO, &world, &accuracy, (&b, 1), 1e4);
            let sampled = end.time_s.min(EVAPORATION_SHOWN_S);
            for k in 0..=201 {
                let time_s = if k == 201 { end.time_s } else { sampled * k as f64 / 200.0 };
                let o = fly_one(&terms, Vec3::ZERO, &world, &accuracy, (&b, 1), time_s);
                rows.push(EvaporationRow {
                    start_diameter_um: d_um,
                    nonvolatile_fraction: fraction,
                    time_s,
                    diameter_um: 1e6 * o.diameter_m,
                    height_m: o.position.z,
                    fate: match o.fate {
                        Fate::Ground => "ground",
                        Fate::Evaporated => "evaporated",
                        _ => "airborne",
                    },
                });
            }
        }
    }
    rows
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_integrator_study_measures_landing_errors_without_wind() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/flat-plate-500mm.toml");
        let scene = crate::scene::read_scene(std::path::Path::new(path)).unwrap();
        let rows = integrators(&scene, 20, 0.5, &|_| {}).unwrap();
        let exponential: Vec<&StudyRow> =
            rows.iter().filter(|r| r.integrator == Integrator::Exponential).collect();
        assert!(!exponential.is_empty());
        for r in exponential {
            let mean = r.landing_error_mean_m.expect("a landing error without wind");
            assert!(mean.is_finite() && mean < 1e-2, "{}: {mean}", r.setting);
        }
    }
}
