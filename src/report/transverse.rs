//! The transverse distribution: deposit on a plate collected in gutters across the fan.

use super::TransverseFigures;
use crate::scene::{Scene, Transverse};
use crate::spray::{Fate, Run};

/// One gutter of the patternator; a row of transverse.csv.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Gutter {
    pub gutter_center_m: f64,
    pub volume_m3: f64,
    pub deposit_ul_per_cm2: f64,
    /// Of the target's deposit.
    pub fraction: f64,
}

/// Gutters along Y over the whole plate, edges at multiples of the gutter width from the
/// plate's centre line (so a nozzle above the centre sits on a gutter edge).
#[derive(Clone, Debug)]
pub struct TransverseProfile {
    pub target: String,
    pub gutter_width_m: f64,
    pub gutters: Vec<Gutter>,
    /// Volume-weighted quantiles of the deposit's distance from the centre line, m.
    band_99_m: (f64, f64),
}

impl TransverseProfile {
    pub fn collect(scene: &Scene, run: &Run, t: &Transverse) -> Self {
        let target = &scene.targets[t.target];
        let (center, size_m) = (t.center, t.size_m);
        let w = t.gutter_width_m;
        let (y_lo, y_hi) = (center.y - 0.5 * size_m[1], center.y + 0.5 * size_m[1]);
        let first = ((y_lo - center.y) / w).floor() as i64;
        let last = ((y_hi - center.y) / w).ceil() as i64;
        let mut volumes = vec![0.0; (last - first) as usize];
        let mut deposits: Vec<(f64, f64)> = Vec::new();
        for (b, o) in run.births.iter().zip(&run.outcomes) {
            if matches!(o.fate, Fate::Deposited { target, .. } if target as usize == t.target) {
                let y = o.position.y - center.y;
                let i = (((y / w).floor() as i64 - first).max(0) as usize).min(volumes.len() - 1);
                volumes[i] += b.volume.m3();
                deposits.push((y, b.volume.m3()));
            }
        }
        let total: f64 = volumes.iter().sum();
        let gutters = volumes
            .iter()
            .enumerate()
            .map(|(i, &v)| {
                let lo = center.y + (first + i as i64) as f64 * w;
                let width = (lo + w).min(y_hi) - lo.max(y_lo);
                Gutter {
                    gutter_center_m: lo + 0.5 * w,
                    volume_m3: v,
                    deposit_ul_per_cm2: super::film(v, width * size_m[0]).1,
                    fraction: if total > 0.0 { v / total } else { 0.0 },
                }
            })
            .collect();
        deposits.sort_by(|a, b| a.0.total_cmp(&b.0));
        let quantile = |p: f64| {
            let mut acc = 0.0;
            deposits
                .iter()
                .find(|d| {
                    acc += d.1;
                    acc >= p * total
                })
                .map_or(f64::NAN, |d| d.0)
        };
        Self {
            target: target.name.clone(),
            gutter_width_m: w,
            gutters,
            band_99_m: (quantile(0.005), quantile(0.995)),
        }
    }

    pub fn figures(&self) -> TransverseFigures {
        TransverseFigures {
            target: self.target.clone(),
            gutter_width_m: self.gutter_width_m,
            half_spread_width_m: 0.5 * (self.band_99_m.1 - self.band_99_m.0),
        }
    }
}
