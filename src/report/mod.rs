//! The figures users read off a run: fates, spectra, the transverse distribution, arrival
//! times, per-leaf deposits and the integrator's work. Pure functions of a scene, its world
//! and the run's books; the report holds everything the output writers write.

mod bodies;
mod deposition;
mod drift;
mod droplets;
mod films;
mod ground;
mod impacts;
mod leaves;
mod transverse;
mod wind;

pub use bodies::PoseRow;
pub use deposition::{DepositionReport, DepositionRow, RegionFigures};
pub use drift::{
    AirborneRow, BASIC_DRIFT_FIELD_CROPS, DriftCurve, DriftReduction, DriftRow, Estimate,
    REDUCTION_CLASSES_PERCENT, REDUCTION_RANGE_M, ReductionRow, curve as drift_curve,
    reduction as drift_reduction,
};
pub use droplets::DropletRow;
pub use films::{Film, FilmRow, FilmTables, OrganName, PATCH_M, over_patches};
pub use ground::{GroundCell, GroundDeposit, GroundFigures, GroundRaster};
pub use impacts::{BounceLine, ImpactFigures, RegimeMap, TargetImpacts};
pub use leaves::{
    CanopyFigures, OrganRow, Organs, PlantFigures, RankRow, organ_volumes_ul, organs,
};
pub use transverse::{Gutter, TransverseProfile};
pub use wind::WindRow;

use crate::geometry::World;
use crate::nozzle::Spectrum;
use crate::scene::{GENERATION, Scene};
use crate::spray::{ArrivalBook, Books, SpectrumBook, Tally};
use serde::Serialize;
use std::collections::BTreeMap;

/// summary.json. Field names carry their units; docs/src/outputs.md documents each.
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
    /// The ground's deposit map, for scenes that collect one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ground_map: Option<GroundFigures>,
    /// Each region's deposition over time, when the scene asks for it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub deposition: Option<BTreeMap<String, RegionFigures>>,
    /// A field scene's drift curve, and its nozzle's drift reduction when it has a reference.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub drift: Option<DriftFigures>,
    /// What impacts did per target and what ran off, when the scene judges impacts or its
    /// surfaces hold only so much.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub impacts: Option<ImpactFigures>,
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
    /// Droplets that evaporated to nothing, and the dose they took into the air; only with
    /// evaporation.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub evaporated: Option<FateFigures>,
    /// The liquid as it met each fate, and what evaporated; only with evaporation (without
    /// it, the liquid at a fate is its dose).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub liquid_at_fate: Option<LiquidFigures>,
}

/// Liquid volumes at the fates, m3, and as fractions of the emitted volume.
#[derive(Debug, Serialize)]
pub struct LiquidFigures {
    pub deposited_m3: f64,
    pub targets_m3: BTreeMap<String, f64>,
    pub ground_m3: f64,
    pub left_domain_m3: f64,
    pub airborne_m3: f64,
    pub evaporated_m3: f64,
    pub evaporated_fraction: f64,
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

/// A field's drift, as summary.json gives it.
#[derive(Debug, Serialize)]
pub struct DriftFigures {
    pub method: crate::scene::FieldMethod,
    pub collector_width_m: f64,
    pub collectors: Vec<DriftRow>,
    /// The curve integrated over `REDUCTION_RANGE_M`, percent of dose times m, with its SE.
    pub summed_1_to_20m: Option<Estimate>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reduction: Option<DriftReduction>,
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
    /// The organs grouped by rank (ranks.csv).
    pub ranks: Vec<RankRow>,
    /// Per-triangle film of each target, in the scene's order; empty when neither film
    /// files nor a canopy's views need them.
    pub films: Vec<Film>,
    /// How the top view of a canopy's deposit maps values to colours.
    pub top_view_scale: crate::scene::ScaleKind,
    /// The outputs the scene asked for beyond the usual.
    pub optional_outputs: crate::scene::OptionalOutputs,
    /// Every droplet's birth and fate, when the scene asks for droplets.csv.
    pub droplets: Option<Vec<DropletRow>>,
    /// The ground's deposit, when the scene collects it.
    pub ground: Option<GroundDeposit>,
    /// The moving bodies' pose tracks (bodies.csv); empty when nothing moves.
    pub bodies: Vec<PoseRow>,
    /// The wind's profile (wind.csv, wind.svg), when it is not uniform.
    pub wind: Option<(crate::physics::LogProfileWind, Vec<WindRow>)>,
    /// A field scene's drift (drift.csv, drift.svg, airborne.csv).
    pub drift: Option<DriftCurve>,
    /// Deposition over time per region (deposition.csv, deposition.svg).
    pub deposition: Option<Vec<DepositionRow>>,
    /// The reference nozzle's drift, when the field has one.
    pub reference_drift: Option<DriftCurve>,
    /// The impact regimes and a run's impacts in them (impacts.svg), when judged.
    pub regimes: Option<RegimeMap>,
}

/// Below this many simulated droplets an organ's deposit is warned of as noisy: with n
/// droplets of similar doses its relative error is about 1 / sqrt(n).
const FEW_DROPLETS: u64 = 10;

impl Report {
    /// What a user should know of a finished run of a scene that stops droplets after
    /// `max_steps`: droplets stopped early, organs reached by too few droplets.
    pub fn warnings(&self, max_steps: u32) -> Vec<String> {
        let mut warnings = Vec::new();
        let n = &self.summary.numerics;
        if n.droplets_stopped_at_step_limit > 0 {
            warnings.push(format!(
                "{} droplets ({:.3} % of the emitted volume) were still flying after accuracy.max_steps = {max_steps} steps: they were stopped and booked as airborne where they were; raise max_steps or lower end_time_s",
                n.droplets_stopped_at_step_limit,
                100.0 * n.fraction_stopped_at_step_limit,
            ));
        }
        let reached = self.organs.iter().filter(|o| o.simulated_droplets > 0);
        let few = reached.clone().filter(|o| o.simulated_droplets < FEW_DROPLETS).count();
        if few > 0 {
            warnings.push(format!(
                "{few} of the {} organs reached rest on fewer than {FEW_DROPLETS} simulated droplets: their volume_ul_se in leaves.csv is a third of their volume or more; run more droplets for them",
                reached.count()
            ));
        }
        warnings
    }

    /// Adds the drift of the same field sprayed with its reference nozzle, and the drift
    /// reduction of the scene's nozzle against it.
    pub fn compare_with_reference(&mut self, reference: DriftCurve) {
        if let (Some(curve), Some(figures)) = (&self.drift, &mut self.summary.drift) {
            figures.reduction = Some(drift::reduction(curve, &reference));
        }
        self.reference_drift = Some(reference);
    }

    pub fn drift_reduction(&self) -> Option<&DriftReduction> {
        self.summary.drift.as_ref()?.reduction.as_ref()
    }
}

/// Equivalent film thickness (um) and deposit (uL/cm2) of `volume_m3` spread over `area_m2`.
pub fn film(volume_m3: f64, area_m2: f64) -> (f64, f64) {
    let h = volume_m3 / area_m2;
    (1e6 * h, 1e5 * h)
}

pub fn report(scene: &Scene, world: &World, books: &Books, timing: Timing) -> Report {
    let emitted = books.emitted.volume.m3();
    let figures = |t: &Tally| FateFigures {
        volume_m3: t.volume.m3(),
        fraction: if emitted > 0.0 { t.volume.m3() / emitted } else { 0.0 },
        droplets: t.droplets,
    };
    let names = world.names();
    let fates = Fates {
        deposited: Deposited {
            all: figures(&books.deposited_total()),
            targets: names.iter().cloned().zip(books.targets.iter().map(figures)).collect(),
        },
        ground: figures(&books.ground),
        left_domain: figures(&books.left_domain),
        airborne: figures(&books.airborne),
        evaporated: scene.evaporation().map(|_| figures(&books.evaporated)),
        liquid_at_fate: scene.evaporation().map(|_| {
            let l = &books.liquid;
            LiquidFigures {
                deposited_m3: l.targets.iter().fold(0.0, |a, v| a + v.m3()),
                targets_m3: names.iter().cloned().zip(l.targets.iter().map(|v| v.m3())).collect(),
                ground_m3: l.ground.m3(),
                left_domain_m3: l.left_domain.m3(),
                airborne_m3: l.airborne.m3(),
                evaporated_m3: l.vapour.m3(),
                evaporated_fraction: if emitted > 0.0 { l.vapour.m3() / emitted } else { 0.0 },
            }
        }),
    };

    let mut spectra = vec![(GENERATION.to_string(), books.generation.spectrum())];
    spectra.extend(names.iter().cloned().zip(books.deposited.iter().map(SpectrumBook::spectrum)));
    let arrival = names
        .iter()
        .zip(&books.arrival)
        .filter_map(|(name, a)| Some((name.clone(), arrival_of(a)?)))
        .collect();

    let transverse = books.transverse.as_ref().map(|t| TransverseProfile::of(t, scene));
    let ground = (books.ground_map.as_ref())
        .map(|g| GroundDeposit::of(g, scene.ground_z_m(), &scene.map_reference));
    let leaves::Organs { rows: organs, ranks, plants } = leaves::organs(world, books);
    let canopy = leaves::canopy_figures(scene, world, books, plants, organs.len());
    let drift = drift::curve(scene, books);
    let deposition = deposition::deposition(scene, world, books);
    let work = &books.work;
    let droplets = books.emitted.droplets;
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
        canopy,
        ground_map: ground.as_ref().map(|g| g.figures.clone()),
        deposition: deposition.as_ref().map(|d| d.regions.clone()),
        drift: drift.as_ref().map(|d| DriftFigures {
            method: d.method,
            collector_width_m: d.collector_width_m,
            collectors: d.rows.clone(),
            summed_1_to_20m: d.summed,
            reduction: None,
        }),
        impacts: impacts::figures(scene, world, books),
        numerics: Numerics {
            tolerance_m: scene.accuracy.tolerance_m,
            max_step_s: scene.accuracy.max_step_s,
            steps: work.steps,
            rejected_steps: work.rejected_steps,
            mean_steps_per_droplet: work.steps as f64 / droplets as f64,
            integrator: scene.accuracy.integrator,
            droplets_stopped_at_step_limit: work.stopped.droplets,
            fraction_stopped_at_step_limit: if emitted > 0.0 {
                work.stopped.volume.m3() / emitted
            } else {
                0.0
            },
            droplets_stopped_diverged: work.diverged,
        },
        threads: timing.threads,
        wall_time_s: timing.wall_time_s,
        droplets_per_s: droplets as f64 / timing.wall_time_s,
    };
    Report {
        summary,
        transverse,
        spectra,
        ranks,
        organs,
        films: films::films(world, books, scene.write_films),
        top_view_scale: scene.top_view_scale,
        optional_outputs: scene.optional_outputs,
        droplets: books.droplets.as_ref().map(|d| droplets::rows(world, d)),
        ground,
        bodies: bodies::rows(world),
        wind: wind::profile(scene),
        drift,
        deposition: deposition.map(|d| d.rows),
        reference_drift: None,
        regimes: impacts::regime_map(scene, world, books),
    }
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

/// Arrival figures of a target's deposits, `None` when none arrived.
fn arrival_of(a: &ArrivalBook) -> Option<Arrival> {
    let (largest, smallest) = (a.largest?, a.smallest?);
    Some(Arrival {
        largest_droplet_um: 1e6 * largest.diameter_m(),
        largest_droplet_flight_s: largest.flight_s(),
        smallest_droplet_um: 1e6 * smallest.diameter_m(),
        smallest_droplet_flight_s: smallest.flight_s(),
        flight_s_for_90pct_volume: 10f64.powf(a.flight_log10_s.quantile(0.9)),
    })
}
