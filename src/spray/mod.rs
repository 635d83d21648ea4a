//! A run: droplets are born from the nozzles, fly in parallel to their fates, and their
//! volumes are booked. The stepping core does no I/O; progress is reported through a callback.

mod books;
mod flight;

pub use books::{Books, Tally, TriangleDeposit, Volume};
pub use flight::{Accuracy, Collision, fly};

use crate::Vec3;
use crate::geometry::Targets;
use crate::physics::{
    DormandPrince, ExplicitEuler, Exponential, FlightModel, Integrator, Motion, Rk4, Stepper,
};
use crate::scene::Scene;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

/// A droplet as born, in world coordinates, with the liquid volume it stands for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Birth {
    pub nozzle: u32,
    pub time_s: f64,
    pub position: Vec3,
    pub velocity: Vec3,
    pub diameter_m: f64,
    /// The physical volume this simulated droplet represents: its own volume times its
    /// nozzle's statistical weight (flow rate x spray time / simulated volume).
    pub volume: Volume,
}

/// Where a droplet ended. Every droplet has exactly one.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fate {
    Deposited {
        target: u32,
        triangle: u32,
        backface: bool,
    },
    Ground,
    LeftDomain,
    /// Still in the air at the end time (or stopped at the step limit).
    Airborne,
}

/// A droplet's fate with when and where it met it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outcome {
    pub fate: Fate,
    pub time_s: f64,
    pub position: Vec3,
    pub steps: u32,
    pub rejected_steps: u32,
    /// Stopped before the end time: at the step limit, or because the scheme diverged.
    pub stopped: bool,
    /// Stopped because an explicit scheme blew up.
    pub diverged: bool,
}

/// Everything a run produced.
pub struct Run {
    pub births: Vec<Birth>,
    pub outcomes: Vec<Outcome>,
    pub books: Books,
    pub targets: Targets,
}

/// Droplets flown between two progress reports.
const CHUNK: usize = 512;

/// Runs a scene. `progress` is called with the number of droplets finished since its last
/// call. The result depends only on the scene (and its seed), not on the thread count.
pub fn simulate(scene: &Scene, progress: &(dyn Fn(usize) + Sync)) -> Run {
    let targets = Targets::build(&scene.targets, scene.ground_z_m(), scene.domain);
    let births = births(scene);
    let model = FlightModel::new(scene.effects, scene.air, scene.liquid, scene.wind_m_s);
    let outcomes = match &model {
        FlightModel::Ballistic(m) => fly_all_with(m, scene, &targets, &births, progress),
        FlightModel::Drag(m) => fly_all_with(m, scene, &targets, &births, progress),
    };
    // One book per thread, not per rayon task: a book holds every triangle. The books are
    // exact integers, so how the droplets are split does not change the sum.
    let per_book = births.len().div_ceil(rayon::current_num_threads());
    let empty = || Books::new(scene.targets.len(), targets.triangle_count());
    let books = births
        .par_chunks(per_book)
        .zip(outcomes.par_chunks(per_book))
        .map(|(b, o)| {
            let mut book = empty();
            b.iter().zip(o).for_each(|(birth, outcome)| book.record(birth, outcome));
            book
        })
        .reduce(empty, |a, b| a.merge(&b));
    Run { births, outcomes, books, targets }
}

/// Flies one droplet with whichever motion `model` holds.
pub fn fly_one(
    model: &FlightModel,
    targets: &Targets,
    accuracy: &Accuracy,
    birth: &Birth,
    end_time_s: f64,
) -> Outcome {
    match model {
        FlightModel::Ballistic(m) => fly(m, Exponential, targets, accuracy, birth, end_time_s),
        FlightModel::Drag(m) => fly(m, Exponential, targets, accuracy, birth, end_time_s),
    }
}

/// Chooses the stepper once; the flight loop is compiled for each.
fn fly_all_with<M: Motion>(
    motion: &M,
    scene: &Scene,
    targets: &Targets,
    births: &[Birth],
    progress: &(dyn Fn(usize) + Sync),
) -> Vec<Outcome> {
    match scene.accuracy.integrator {
        Integrator::Exponential => fly_all(motion, Exponential, scene, targets, births, progress),
        Integrator::Euler => fly_all(motion, ExplicitEuler, scene, targets, births, progress),
        Integrator::Rk4 => fly_all(motion, Rk4, scene, targets, births, progress),
        Integrator::Dopri5 => fly_all(motion, DormandPrince, scene, targets, births, progress),
    }
}

fn fly_all<M: Motion, S: Stepper>(
    motion: &M,
    stepper: S,
    scene: &Scene,
    targets: &Targets,
    births: &[Birth],
    progress: &(dyn Fn(usize) + Sync),
) -> Vec<Outcome> {
    births
        .par_chunks(CHUNK)
        .flat_map_iter(|chunk| {
            let out: Vec<Outcome> = chunk
                .iter()
                .map(|b| fly(motion, stepper, targets, &scene.accuracy, b, scene.end_time_s))
                .collect();
            progress(chunk.len());
            out
        })
        .collect()
}

/// Droplet counts per nozzle in proportion to flow rate (largest remainders), so that every
/// simulated droplet stands for about the same liquid volume; at least one per nozzle (the
/// scene has at least as many droplets as nozzles), so that every nozzle's flow is emitted.
fn droplets_per_nozzle(scene: &Scene) -> Vec<usize> {
    let total_flow: f64 = scene.nozzles.iter().map(|n| n.flow_rate_m3_s).sum();
    let exact: Vec<f64> = scene
        .nozzles
        .iter()
        .map(|n| scene.droplets as f64 * n.flow_rate_m3_s / total_flow)
        .collect();
    let mut counts: Vec<usize> = exact.iter().map(|e| e.floor() as usize).collect();
    let mut order: Vec<usize> = (0..counts.len()).collect();
    order.sort_by(|&a, &b| (exact[b] - exact[b].floor()).total_cmp(&(exact[a] - exact[a].floor())));
    let short = scene.droplets - counts.iter().sum::<usize>();
    order.iter().take(short).for_each(|&i| counts[i] += 1);
    while let Some(empty) = counts.iter().position(|&c| c == 0) {
        let largest = (0..counts.len()).max_by_key(|&i| counts[i]).expect("a scene has nozzles");
        counts[largest] -= 1;
        counts[empty] = 1;
    }
    counts
}

/// Draws every droplet. Droplet i uses its own random stream (the scene's seed, stream i), so
/// births do not depend on how the work is split.
fn births(scene: &Scene) -> Vec<Birth> {
    let counts = droplets_per_nozzle(scene);
    let starts: Vec<usize> =
        counts.iter().scan(0, |s, &c| Some(std::mem::replace(s, *s + c))).collect();
    let drawn: Vec<(u32, f64, crate::nozzle::LocalBirth)> = (0..scene.droplets)
        .into_par_iter()
        .map(|i| {
            let n = starts.partition_point(|&s| s <= i) - 1;
            let mut rng = ChaCha8Rng::seed_from_u64(scene.seed);
            rng.set_stream(i as u64);
            // Creation times follow the flow: stratified uniform over the spray time.
            let k = (i - starts[n]) as f64;
            let time_s = scene.spray_time_s * (k + rng.random::<f64>()) / counts[n] as f64;
            (n as u32, time_s, scene.nozzles[n].sample(&mut rng))
        })
        .collect();
    let mut simulated_m3 = vec![0.0; counts.len()];
    for (n, _, b) in &drawn {
        simulated_m3[*n as usize] += sphere_volume_m3(b.diameter_m);
    }
    let weight: Vec<f64> = scene
        .nozzles
        .iter()
        .zip(&simulated_m3)
        .map(|(n, v)| n.flow_rate_m3_s * scene.spray_time_s / v)
        .collect();
    drawn
        .into_iter()
        .map(|(n, time_s, b)| Birth {
            nozzle: n,
            time_s,
            position: b.position,
            velocity: b.velocity,
            diameter_m: b.diameter_m,
            volume: Volume::from_m3(weight[n as usize] * sphere_volume_m3(b.diameter_m)),
        })
        .collect()
}

pub fn sphere_volume_m3(diameter_m: f64) -> f64 {
    std::f64::consts::PI / 6.0 * diameter_m.powi(3)
}
