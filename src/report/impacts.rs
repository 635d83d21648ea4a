//! What impacts did: per target, what stayed, bounced off, shattered off and ran off; and
//! the map of the regimes with a run's impacts on it.

use crate::geometry::World;
use crate::scene::Scene;
use crate::spray::{Books, ImpactSample, Volume, impact_model};
use serde::Serialize;
use std::collections::BTreeMap;

/// summary.json's `impacts`: fractions of the emitted dose.
#[derive(Debug, Serialize)]
pub struct ImpactFigures {
    /// Whether impacts were judged (adhere, bounce, shatter), or everything stayed.
    pub judged: bool,
    /// The splashes' daughters: new droplets, and the dose they took from their parents.
    pub daughters: u64,
    pub daughters_fraction: f64,
    /// What dripped off the surfaces to the ground.
    pub runoff_to_ground_fraction: f64,
    pub targets: BTreeMap<String, TargetImpacts>,
}

#[derive(Debug, Serialize)]
pub struct TargetImpacts {
    /// What stayed where it hit: droplets that adhered, and what shattered droplets kept.
    pub retained_fraction: f64,
    pub bounced_fraction: f64,
    pub bounced_droplets: u64,
    /// What shattered droplets' daughters carried off.
    pub shattered_fraction: f64,
    pub shattered_droplets: u64,
    /// What ran off it, and what dripped onto it from above.
    pub runoff_fraction: f64,
    pub runon_fraction: f64,
    /// What it holds at the end: retained, less runoff, plus runon.
    pub held_fraction: f64,
}

/// The regimes in the plane of the Weber number (x) and the Ohnesorge number (y), and the
/// impacts of a run's first droplets in it.
#[derive(Debug)]
pub struct RegimeMap {
    pub samples: Vec<ImpactSample>,
    /// Mundo et al.'s splashing threshold, as (We, Oh) points.
    pub splash: Vec<(f64, f64)>,
    /// For each distinct contact angle of the scene's surfaces, where droplets bounce.
    pub bounce: Vec<BounceLine>,
}

/// The smallest We at which droplets bounce at one contact angle, as (We, Oh) points.
#[derive(Debug)]
pub struct BounceLine {
    pub contact_angle_deg: f64,
    /// The patterns of the surfaces with that angle.
    pub surfaces: String,
    pub points: Vec<(f64, f64)>,
}

pub fn figures(scene: &Scene, world: &World, books: &Books) -> Option<ImpactFigures> {
    let judged = books.impacts.as_ref();
    if judged.is_none() && books.runoff.is_none() {
        return None;
    }
    let emitted = books.emitted.volume.m3();
    let share = |v: Volume| if emitted > 0.0 { v.m3() / emitted } else { 0.0 };
    let nothing = Volume::default();
    let targets = world
        .names()
        .iter()
        .enumerate()
        .map(|(t, name)| {
            let r = judged.map(|b| b.targets[t]).unwrap_or_default();
            let (off, on) = books
                .runoff
                .as_ref()
                .map_or((nothing, nothing), |b| (b.off_targets[t], b.on_targets[t]));
            let retained = books.targets[t].volume;
            let held = (retained + on).saturating_sub(off);
            let figures = TargetImpacts {
                retained_fraction: share(retained),
                bounced_fraction: share(r.bounced.volume),
                bounced_droplets: r.bounced.droplets,
                shattered_fraction: share(r.shattered.volume),
                shattered_droplets: r.shatters,
                runoff_fraction: share(off),
                runon_fraction: share(on),
                held_fraction: share(held),
            };
            (name.clone(), figures)
        })
        .collect();
    Some(ImpactFigures {
        judged: scene.impacts().judged(),
        daughters: books.daughters.droplets,
        daughters_fraction: share(books.daughters.volume),
        runoff_to_ground_fraction: books.runoff.as_ref().map_or(0.0, |b| share(b.ground)),
        targets,
    })
}

/// Ohnesorge numbers the map's lines span: water droplets of 5 um to 5 mm lie within.
const OH_RANGE: (f64, f64) = (1e-3, 1.0);

/// The regimes of the impact model `scene` asks for in `world`, with the run's impacts.
pub fn regime_map(scene: &Scene, world: &World, books: &Books) -> Option<RegimeMap> {
    let samples = books.impacts.as_ref()?.samples.clone();
    let ohs: Vec<f64> =
        (0..=60).map(|i| OH_RANGE.0 * (OH_RANGE.1 / OH_RANGE.0).powf(i as f64 / 60.0)).collect();
    let lines = impact_model(scene, world).regime_lines(&ohs)?;
    let patterns = |surfaces: &[usize]| {
        let names: Vec<&str> =
            surfaces.iter().map(|&i| scene.impacts().surfaces[i].pattern.as_str()).collect();
        names.join(", ")
    };
    let bounce = (lines.bounce.into_iter())
        .map(|c| BounceLine {
            contact_angle_deg: c.contact_angle_deg,
            surfaces: patterns(&c.surfaces),
            points: c.points,
        })
        .collect();
    Some(RegimeMap { samples, splash: lines.splash, bounce })
}
