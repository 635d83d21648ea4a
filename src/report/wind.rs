//! wind.csv: the mean wind the droplets flew through, height by height, for scenes whose
//! wind is not uniform.

use crate::physics::{LogProfileWind, WindField};
use crate::scene::Scene;
use serde::Serialize;

/// A row of wind.csv.
#[derive(Clone, Debug, Serialize)]
pub struct WindRow {
    pub height_m: f64,
    pub speed_m_s: f64,
}

/// Heights of the profile: this many steps from the ground to the domain's top.
const STEPS: usize = 400;

/// The log profile from the ground to the domain's top; `None` for a uniform wind.
pub fn profile(scene: &Scene) -> Option<(LogProfileWind, Vec<WindRow>)> {
    let WindField::LogProfile(w) = scene.wind() else { return None };
    let top_m = scene.domain().max.z - w.layer().ground_z_m;
    let rows = (0..=STEPS)
        .map(|k| {
            let height_m = top_m * k as f64 / STEPS as f64;
            WindRow { height_m, speed_m_s: w.speed_at_height(height_m) }
        })
        .collect();
    Some((w, rows))
}
