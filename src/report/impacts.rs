//! What impacts did: per target, what stayed, bounced off, shattered off and ran off; and
//! the map of the regimes with a run's impacts on it.

use crate::geometry::World;
use crate::physics::{ImpactGroups, SPLASH_K};
use crate::scene::Scene;
use crate::spray::{Books, ImpactSample, Volume};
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
        judged: scene.impacts().judged,
        daughters: books.daughters.droplets,
        daughters_fraction: share(books.daughters.volume),
        runoff_to_ground_fraction: books.runoff.as_ref().map_or(0.0, |b| share(b.ground)),
        targets,
    })
}

/// Ohnesorge numbers the map's lines span: water droplets of 5 um to 5 mm lie within.
const OH_RANGE: (f64, f64) = (1e-3, 1.0);

pub fn regime_map(scene: &Scene, books: &Books) -> Option<RegimeMap> {
    let samples = books.impacts.as_ref()?.samples.clone();
    let ohs: Vec<f64> =
        (0..=60).map(|i| OH_RANGE.0 * (OH_RANGE.1 / OH_RANGE.0).powf(i as f64 / 60.0)).collect();
    // K = Oh Re^1.25 with Re = We^0.5 / Oh: We = (K Oh^0.25)^1.6.
    let splash = ohs.iter().map(|&oh| ((SPLASH_K * oh.powf(0.25)).powf(1.6), oh)).collect();
    let sigma = scene.liquid.surface_tension_n_m;
    let mut angles: Vec<(f64, String)> = Vec::new();
    for s in &scene.impacts().surfaces {
        let theta = s.wetting.contact_angle_rad(sigma).to_degrees();
        match angles.iter_mut().find(|(a, _)| (*a - theta).abs() < 0.05) {
            Some((_, names)) => names.push_str(&format!(", {}", s.pattern)),
            None => angles.push((theta, s.pattern.clone())),
        }
    }
    let bounce = angles
        .into_iter()
        .map(|(theta, surfaces)| BounceLine {
            contact_angle_deg: theta,
            surfaces,
            points: ohs.iter().filter_map(|&oh| Some((bounce_weber(oh, theta)?, oh))).collect(),
        })
        .collect();
    Some(RegimeMap { samples, splash, bounce })
}

/// The smallest Weber number at which a droplet of Ohnesorge number `oh` bounces at
/// contact angle `theta_deg`, between 0.1 and the splashing threshold; `None` when none.
fn bounce_weber(oh: f64, theta_deg: f64) -> Option<f64> {
    let theta = theta_deg.to_radians();
    let energy = |we: f64| {
        let groups = ImpactGroups { weber: we, reynolds: we.sqrt() / oh, ohnesorge: oh };
        groups.rebound_energy(theta)
    };
    let top = (SPLASH_K * oh.powf(0.25)).powf(1.6);
    let steps = 400;
    let at = |i: usize| 0.1 * (top / 0.1).powf(i as f64 / steps as f64);
    let first = (0..=steps).find(|&i| energy(at(i)) > 0.0)?;
    if first == 0 {
        return Some(at(0));
    }
    // Bisect between the last We that stays and the first that bounces.
    let (mut lo, mut hi) = (at(first - 1), at(first));
    for _ in 0..40 {
        let mid = (lo * hi).sqrt();
        if energy(mid) > 0.0 { hi = mid } else { lo = mid }
    }
    Some(hi)
}
