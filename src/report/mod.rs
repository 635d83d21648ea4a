//! The figures users read off a run: fates, spectra, the transverse distribution, arrival
//! times and the integrator's work. Pure functions of a scene and its run.

mod leaves;
mod spectrum;
mod transverse;

pub use leaves::{CanopyFigures, OrganRow, PlantFigures, organ_rows};
pub use spectrum::Spectrum;
pub use transverse::{Gutter, TransverseProfile};

use crate::scene::Scene;
use crate::spray::{Fate, Run, Tally, Volume};
use serde::Serialize;
use std::collections::BTreeMap;

/// summary.json. Field names carry their units; README.md documents each.
#[derive(Debug, Serialize)]
pub struct Summary {
    pub scene: String,
    pub seed: u64,
    pub version: &'static str,
    pub droplets_emitted: u64,
    pub volume_emitted_m3: f64,
    pub fates: Fates,
    pub mass_balance_rel_error: f64,
    pub spectra: BTreeMap<String, SpectrumFigures>,
    pub transverse: Option<TransverseFigures>,
    pub arrival: BTreeMap<String, Arrival>,
    /// Canopy totals, for scenes with canopies.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub canopy: Option<CanopyFigures>,
    pub numerics: Numerics,
    pub threads: usize,
    pub wall_time_s: f64,
    pub droplets_per_s: f64,
}

#[derive(Debug, Serialize)]
pub struct Fates {
    pub deposited: Deposited,
    pub ground: FateFigures,
    pub left_domain: FateFigures,
    pub airborne: FateFigures,
}

#[derive(Debug, Serialize)]
pub struct Deposited {
    #[serde(flatten)]
    pub all: FateFigures,
    pub targets: BTreeMap<String, FateFigures>,
}

#[derive(Debug, Serialize)]
pub struct FateFigures {
    pub volume_m3: f64,
    /// Of the emitted volume.
    pub fraction: f64,
    pub droplets: u64,
}

#[derive(Debug, Serialize)]
pub struct SpectrumFigures {
    pub droplets: usize,
    pub dv10_um: f64,
    pub dv50_um: f64,
    pub dv90_um: f64,
    pub relative_span: f64,
    pub percent_volume_below_100um: f64,
}

#[derive(Debug, Serialize)]
pub struct TransverseFigures {
    pub target: String,
    pub gutter_width_m: f64,
    /// Half the width of the central band that holds 99 % of the target's deposit.
    pub half_spread_width_m: f64,
}

/// Flight times (from birth) of the droplets that reached a target.
#[derive(Debug, Serialize)]
pub struct Arrival {
    pub largest_droplet_um: f64,
    pub largest_droplet_flight_s: f64,
    pub smallest_droplet_um: f64,
    pub smallest_droplet_flight_s: f64,
    /// Flight time by which droplets carrying 90 % of the target's deposit had arrived.
    pub flight_s_for_90pct_volume: f64,
}

#[derive(Debug, Serialize)]
pub struct Numerics {
    pub tolerance_m: f64,
    pub max_step_s: f64,
    pub steps: u64,
    pub rejected_steps: u64,
    pub mean_steps_per_droplet: f64,
    pub integrator: crate::physics::Integrator,
    /// Droplets stopped at accuracy.max_steps before the end time (booked as airborne).
    pub droplets_stopped_at_step_limit: u64,
    /// The share of the emitted volume those droplets carry.
    pub fraction_stopped_at_step_limit: f64,
    /// Droplets stopped because an explicit integrator blew up (booked as airborne).
    pub droplets_stopped_diverged: u64,
}

/// What the run cost, measured by the caller.
#[derive(Clone, Copy, Debug)]
pub struct Timing {
    pub wall_time_s: f64,
    pub threads: usize,
}

/// Everything written about a run.
pub struct Report {
    pub summary: Summary,
    pub transverse: Option<TransverseProfile>,
    /// The spectrum at the generation plane, then one per target.
    pub spectra: Vec<(String, Spectrum)>,
    /// One row per organ of every canopy.
    pub organs: Vec<OrganRow>,
}

pub const GENERATION: &str = "generation";

/// Equivalent film thickness (um) and deposit (uL/cm2) of `volume_m3` spread over `area_m2`.
pub fn film(volume_m3: f64, area_m2: f64) -> (f64, f64) {
    let h = volume_m3 / area_m2;
    (1e6 * h, 1e5 * h)
}

pub fn report(scene: &Scene, run: &Run, timing: Timing) -> Report {
    let books = &run.books;
    let emitted = books.emitted.volume.m3();
    let figures = |t: &Tally| FateFigures {
        volume_m3: t.volume.m3(),
        fraction: if emitted > 0.0 { t.volume.m3() / emitted } else { 0.0 },
        droplets: t.droplets,
    };
    let names = run.targets.names();
    let fates = Fates {
        deposited: Deposited {
            all: figures(&books.deposited()),
            targets: names.iter().cloned().zip(books.targets.iter().map(figures)).collect(),
        },
        ground: figures(&books.ground),
        left_domain: figures(&books.left_domain),
        airborne: figures(&books.airborne),
    };

    let mut spectra = vec![(
        GENERATION.to_string(),
        Spectrum::new(run.births.iter().map(|b| (b.diameter_m, b.volume.m3())).collect()),
    )];
    // Each target's deposits as (diameter, volume, flight time), gathered in one pass.
    let mut hits: Vec<Vec<(f64, f64, f64)>> = vec![Vec::new(); names.len()];
    for (b, o) in run.births.iter().zip(&run.outcomes) {
        if let Fate::Deposited { target, .. } = o.fate {
            hits[target as usize].push((b.diameter_m, b.volume.m3(), o.time_s - b.time_s));
        }
    }
    let mut arrival = BTreeMap::new();
    for (name, hits) in names.iter().zip(&hits) {
        if let Some(a) = arrival_of(hits) {
            arrival.insert(name.clone(), a);
        }
        spectra.push((name.clone(), Spectrum::new(hits.iter().map(|h| (h.0, h.1)).collect())));
    }

    let transverse = scene.transverse.as_ref().map(|t| TransverseProfile::collect(scene, run, t));
    let at_step_limit =
        run.births.iter().zip(&run.outcomes).filter(|(_, o)| o.stopped && !o.diverged);
    let (stopped_droplets, stopped_volume) =
        at_step_limit.fold((0u64, Volume::default()), |(n, v), (b, _)| (n + 1, v + b.volume));
    let steps: u64 = run.outcomes.iter().map(|o| o.steps as u64).sum();
    let droplets = run.births.len() as u64;
    let organs = leaves::organ_rows(scene, run);
    let summary = Summary {
        scene: scene.name.clone(),
        seed: scene.seed,
        version: env!("CARGO_PKG_VERSION"),
        droplets_emitted: books.emitted.droplets,
        volume_emitted_m3: emitted,
        fates,
        mass_balance_rel_error: books.mass_balance_rel_error(),
        spectra: spectra
            .iter()
            .filter(|(_, s)| !s.is_empty())
            .map(|(n, s)| (n.clone(), spectrum_figures(s)))
            .collect(),
        transverse: transverse.as_ref().map(|p| p.figures()),
        arrival,
        canopy: leaves::canopy_figures(scene, run, &organs),
        numerics: Numerics {
            tolerance_m: scene.accuracy.tolerance_m,
            max_step_s: scene.accuracy.max_step_s,
            steps,
            rejected_steps: run.outcomes.iter().map(|o| o.rejected_steps as u64).sum(),
            mean_steps_per_droplet: steps as f64 / droplets as f64,
            integrator: scene.accuracy.integrator,
            droplets_stopped_at_step_limit: stopped_droplets,
            fraction_stopped_at_step_limit: if emitted > 0.0 {
                stopped_volume.m3() / emitted
            } else {
                0.0
            },
            droplets_stopped_diverged: run.outcomes.iter().filter(|o| o.diverged).count() as u64,
        },
        threads: timing.threads,
        wall_time_s: timing.wall_time_s,
        droplets_per_s: droplets as f64 / timing.wall_time_s,
    };
    Report { summary, transverse, spectra, organs }
}

fn spectrum_figures(s: &Spectrum) -> SpectrumFigures {
    let [dv10, dv50, dv90] = [0.1, 0.5, 0.9].map(|p| 1e6 * s.dv(p));
    SpectrumFigures {
        droplets: s.len(),
        dv10_um: dv10,
        dv50_um: dv50,
        dv90_um: dv90,
        relative_span: (dv90 - dv10) / dv50,
        percent_volume_below_100um: s.percent_volume_below(100e-6),
    }
}

/// Arrival figures from (diameter, volume, flight time) of a target's deposits.
fn arrival_of(hits: &[(f64, f64, f64)]) -> Option<Arrival> {
    let by_size = |a: &&(f64, f64, f64), b: &&(f64, f64, f64)| a.0.total_cmp(&b.0);
    let largest = hits.iter().max_by(by_size)?;
    let smallest = hits.iter().min_by(by_size)?;
    let mut by_time: Vec<(f64, f64)> = hits.iter().map(|h| (h.2, h.1)).collect();
    by_time.sort_by(|a, b| a.0.total_cmp(&b.0));
    let total: f64 = by_time.iter().map(|x| x.1).sum();
    let mut acc = 0.0;
    let t90 = by_time
        .iter()
        .find(|x| {
            acc += x.1;
            acc >= 0.9 * total
        })
        .map_or(f64::NAN, |x| x.0);
    Some(Arrival {
        largest_droplet_um: 1e6 * largest.0,
        largest_droplet_flight_s: largest.2,
        smallest_droplet_um: 1e6 * smallest.0,
        smallest_droplet_flight_s: smallest.2,
        flight_s_for_90pct_volume: t90,
    })
}
