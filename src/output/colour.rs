//! The viridis colour map (perceptually uniform, readable in grey and by colour-blind
//! readers), by linear interpolation between eleven of its stops.

const STOPS: [[u8; 3]; 11] = [
    [68, 1, 84],
    [72, 36, 117],
    [65, 68, 135],
    [53, 95, 141],
    [42, 120, 142],
    [33, 145, 140],
    [34, 168, 132],
    [68, 191, 112],
    [122, 209, 81],
    [189, 223, 38],
    [253, 231, 37],
];

/// The colour of `t` in [0, 1] (clamped).
pub fn viridis(t: f64) -> [u8; 3] {
    let x = t.clamp(0.0, 1.0) * (STOPS.len() - 1) as f64;
    let i = (x.floor() as usize).min(STOPS.len() - 2);
    let f = x - i as f64;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    [0, 1, 2].map(|k| (a[k] as f64 + f * (b[k] as f64 - a[k] as f64)).round() as u8)
}

/// The colour scale of a deposit map: from zero to the 99th percentile of the values (so
/// a few heavily hit triangles do not wash out the rest).
#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct Scale {
    pub colour_map: &'static str,
    pub quantity: &'static str,
    pub min: f64,
    pub max: f64,
}

impl Scale {
    pub fn of(values: &[f64], quantity: &'static str) -> Self {
        let mut sorted: Vec<f64> = values.iter().copied().filter(|v| *v > 0.0).collect();
        sorted.sort_by(f64::total_cmp);
        let max = sorted
            .get((sorted.len() * 99 / 100).min(sorted.len().saturating_sub(1)))
            .copied()
            .unwrap_or(1.0);
        Self { colour_map: "viridis", quantity, min: 0.0, max }
    }

    pub fn colour(&self, value: f64) -> [u8; 3] {
        viridis((value - self.min) / (self.max - self.min))
    }
}
