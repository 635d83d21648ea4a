//! Per-organ (per-leaf) deposit and coverage, and the canopy's totals.

use crate::scene::Scene;
use crate::spray::{Fate, Run, sphere_volume_m3};
use serde::Serialize;
use std::collections::BTreeMap;

/// A row of leaves.csv: one organ of one plant.
#[derive(Clone, Debug, Serialize)]
pub struct OrganRow {
    pub target: String,
    pub plant: String,
    pub organ: String,
    /// One side.
    pub area_cm2: f64,
    pub volume_ul: f64,
    pub deposit_ul_per_cm2: f64,
    pub film_mean_um: f64,
    pub film_max_um: f64,
    /// Real droplets the deposit stands for (not simulated ones).
    pub droplets: f64,
    pub droplets_per_cm2: f64,
    /// Stained area with random overlap, 1 - exp(-sum of stain areas / area).
    pub coverage_percent: f64,
    pub upper_volume_ul: f64,
    pub lower_volume_ul: f64,
    pub upper_percent: f64,
    pub simulated_droplets: u64,
}

/// The canopy's totals in summary.json.
#[derive(Debug, Serialize)]
pub struct CanopyFigures {
    /// Fractions of the emitted volume.
    pub intercepted_fraction: f64,
    pub ground_fraction: f64,
    pub spread_factor: f64,
    /// Zero-area triangles dropped from the canopies' model files.
    pub degenerate_triangles_dropped: usize,
    /// Per plant, keyed `target/plant`.
    pub plants: BTreeMap<String, PlantFigures>,
}

#[derive(Debug, Serialize)]
pub struct PlantFigures {
    pub area_cm2: f64,
    pub volume_ul: f64,
    pub fraction: f64,
    pub deposit_ul_per_cm2: f64,
}

const UL_PER_M3: f64 = 1e9;
const CM2_PER_M2: f64 = 1e4;

/// Rows for every organ of every canopy target, in the order of the scene.
pub fn organ_rows(scene: &Scene, run: &Run) -> Vec<OrganRow> {
    let targets = &run.targets;
    let organs = targets.organs();
    let mut organ_of = vec![u32::MAX; targets.triangle_count()];
    for (k, o) in organs.iter().enumerate() {
        organ_of[o.organ.triangles.start as usize..o.organ.triangles.end as usize].fill(k as u32);
    }
    // Real droplets and their stain areas, from the droplets themselves.
    let spread = scene.spread_factor;
    let (mut real, mut stain_m2, mut simulated) =
        (vec![0.0; organs.len()], vec![0.0; organs.len()], vec![0u64; organs.len()]);
    for (b, o) in run.births.iter().zip(&run.outcomes) {
        if let Fate::Deposited { triangle, .. } = o.fate {
            let k = organ_of[triangle as usize];
            if k != u32::MAX {
                let n = b.volume.m3() / sphere_volume_m3(b.diameter_m);
                real[k as usize] += n;
                stain_m2[k as usize] +=
                    n * std::f64::consts::FRAC_PI_4 * (spread * b.diameter_m).powi(2);
                simulated[k as usize] += 1;
            }
        }
    }
    organs
        .iter()
        .enumerate()
        .map(|(k, placed)| {
            let (mut area, mut volume, mut upper, mut film_max) = (0.0, 0.0, 0.0, 0.0f64);
            for t in placed.organ.triangles.clone() {
                let d = run.books.triangles[t as usize];
                let a = targets.area_m2(t);
                let v = d.total().volume.m3();
                area += a;
                volume += v;
                film_max = film_max.max(v / a);
                for (side, backface) in [(d.front, false), (d.back, true)] {
                    if targets.is_upper_side(t, backface) {
                        upper += side.volume.m3();
                    }
                }
            }
            OrganRow {
                target: targets.names()[placed.target as usize].clone(),
                plant: placed.organ.plant.clone(),
                organ: placed.organ.name.clone(),
                area_cm2: CM2_PER_M2 * area,
                volume_ul: UL_PER_M3 * volume,
                deposit_ul_per_cm2: UL_PER_M3 * volume / (CM2_PER_M2 * area),
                film_mean_um: 1e6 * volume / area,
                film_max_um: 1e6 * film_max,
                droplets: real[k],
                droplets_per_cm2: real[k] / (CM2_PER_M2 * area),
                coverage_percent: 100.0 * -(-stain_m2[k] / area).exp_m1(),
                upper_volume_ul: UL_PER_M3 * upper,
                lower_volume_ul: UL_PER_M3 * (volume - upper),
                upper_percent: if volume > 0.0 { 100.0 * upper / volume } else { 0.0 },
                simulated_droplets: simulated[k],
            }
        })
        .collect()
}

/// The canopy totals, or `None` for a scene without canopies.
pub fn canopy_figures(scene: &Scene, run: &Run, rows: &[OrganRow]) -> Option<CanopyFigures> {
    if rows.is_empty() {
        return None;
    }
    let emitted = run.books.emitted.volume.m3();
    let mut plants: BTreeMap<String, PlantFigures> = BTreeMap::new();
    for r in rows {
        let p = plants.entry(format!("{}/{}", r.target, r.plant)).or_insert(PlantFigures {
            area_cm2: 0.0,
            volume_ul: 0.0,
            fraction: 0.0,
            deposit_ul_per_cm2: 0.0,
        });
        p.area_cm2 += r.area_cm2;
        p.volume_ul += r.volume_ul;
    }
    for p in plants.values_mut() {
        p.fraction = p.volume_ul / (UL_PER_M3 * emitted);
        p.deposit_ul_per_cm2 = p.volume_ul / p.area_cm2;
    }
    let canopy_targets: Vec<u32> = {
        let mut t: Vec<u32> = run.targets.organs().iter().map(|o| o.target).collect();
        t.dedup();
        t
    };
    let intercepted: f64 =
        canopy_targets.iter().map(|&t| run.books.targets[t as usize].volume.m3()).sum();
    Some(CanopyFigures {
        intercepted_fraction: intercepted / emitted,
        ground_fraction: run.books.ground.volume.m3() / emitted,
        spread_factor: scene.spread_factor,
        degenerate_triangles_dropped: scene
            .targets
            .iter()
            .map(|t| match &t.shape {
                crate::geometry::TargetShape::Canopy(s) => s.degenerate_triangles,
                crate::geometry::TargetShape::Plate { .. } => 0,
            })
            .sum(),
        plants,
    })
}
