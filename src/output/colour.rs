//! Colour scales of deposit maps: the viridis colour map (perceptually uniform, readable in
//! grey and by colour-blind readers), by linear interpolation between eleven of its stops,
//! on a linear or a logarithmic scale, and a grey for no deposit.

use crate::scene::ScaleKind;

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

/// The colour of zero (no deposit, unhit triangles): a neutral light grey. Viridis is never
/// grey (its channels always differ by 68 or more), so no deposit never reads as little.
pub const NO_DEPOSIT: [u8; 3] = [192, 192, 192];

/// The percentile of the positive values at which the linear scale saturates. Deposit per
/// triangle is heavy-tailed: one droplet on a small triangle makes a thick film, so a higher
/// percentile is set by a handful of such triangles and darkens the rest of the canopy. At
/// the 95th, one hit triangle in twenty shows in the top colour and the others span the map.
const LINEAR_TOP_PERCENTILE: f64 = 95.0;

/// The log scale's bottom: the 1st percentile of the positive values, so that no colours are
/// spent below the values present, but between these fractions of the maximum: at most three
/// decades, since a deposit a thousandth of the heaviest does nothing and viridis cannot
/// show more decades legibly, and at least one, so that equal values still make a scale and
/// the bar holds a power of ten.
const LOG_BOTTOM: (f64, f64) = (1e-3, 0.1);

/// The colour scale of a deposit map, written into leaves.json.
#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct Scale {
    pub colour_map: &'static str,
    pub quantity: &'static str,
    pub kind: ScaleKind,
    /// The value at the bottom of the colour map; positive values below it clamp to it.
    pub min: f64,
    /// The value at the top of the colour map; values above it clamp to it.
    pub max: f64,
    /// The colour of zero, outside the colour map.
    pub zero_colour_rgb: [u8; 3],
    /// Whether some values lie above `max` (below `min`) and show in its colour.
    pub clipped_above: bool,
    pub clipped_below: bool,
}

impl Scale {
    /// The scale for `values` of `quantity` (see `LINEAR_TOP_PERCENTILE` and `LOG_BOTTOM`).
    pub fn of(values: &[f64], quantity: &'static str, kind: ScaleKind) -> Self {
        let mut positive: Vec<f64> =
            values.iter().copied().filter(|v| *v > 0.0 && v.is_finite()).collect();
        positive.sort_by(f64::total_cmp);
        let percentile = |p: f64| {
            let last = positive.len().saturating_sub(1);
            positive.get((last as f64 * p / 100.0).round() as usize).copied().unwrap_or(1.0)
        };
        let (min, max) = match kind {
            ScaleKind::Linear => (0.0, percentile(LINEAR_TOP_PERCENTILE)),
            ScaleKind::Log => {
                let max = percentile(100.0);
                (percentile(1.0).clamp(LOG_BOTTOM.0 * max, LOG_BOTTOM.1 * max), max)
            }
        };
        let (clipped_below, clipped_above) = match (positive.first(), positive.last()) {
            (Some(lo), Some(hi)) => (*lo < min, *hi > max),
            _ => (false, false),
        };
        Self {
            colour_map: "viridis",
            quantity,
            kind,
            min,
            max,
            zero_colour_rgb: NO_DEPOSIT,
            clipped_above,
            clipped_below,
        }
    }

    pub fn colour(&self, value: f64) -> [u8; 3] {
        if value > 0.0 { viridis(self.fraction(value)) } else { self.zero_colour_rgb }
    }

    /// Where `value` lies along the colour map: 0 at `min`, 1 at `max`.
    fn fraction(&self, value: f64) -> f64 {
        match self.kind {
            ScaleKind::Linear => (value - self.min) / (self.max - self.min),
            ScaleKind::Log => (value / self.min).ln() / (self.max / self.min).ln(),
        }
    }

    /// The value at fraction `t` along the colour map (the inverse of `fraction`).
    pub fn value_at(&self, t: f64) -> f64 {
        match self.kind {
            ScaleKind::Linear => self.min + t * (self.max - self.min),
            ScaleKind::Log => self.min * (self.max / self.min).powf(t),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Where along viridis a colour lies: the fraction of the nearest of 1001 samples.
    fn position(c: [u8; 3]) -> f64 {
        let distance = |t: f64| {
            let v = viridis(t);
            (0..3).map(|k| (v[k] as i32 - c[k] as i32).pow(2)).sum::<i32>()
        };
        (0..=1000).map(|i| i as f64 / 1000.0).min_by_key(|&t| distance(t)).unwrap()
    }

    #[test]
    fn zero_colour_is_no_viridis_colour() {
        for kind in [ScaleKind::Linear, ScaleKind::Log] {
            let scale = Scale::of(&[0.0, 1.0, 2.0], "deposit_ul_per_cm2", kind);
            let zero = scale.colour(0.0);
            assert_eq!(zero, NO_DEPOSIT);
            for i in 0..=1000 {
                let v = viridis(i as f64 / 1000.0);
                let d2: i32 = (0..3).map(|k| (v[k] as i32 - zero[k] as i32).pow(2)).sum();
                assert!(d2 > 100 * 100, "{v:?} is too close to {zero:?}");
            }
        }
    }

    #[test]
    fn log_scale_orders_decades() {
        let values: Vec<f64> = (0..=3000).map(|i| 10f64.powf(i as f64 / 1000.0)).collect();
        let scale = Scale::of(&values, "deposit_ul_per_cm2", ScaleKind::Log);
        assert!((scale.max - 1e3).abs() < 1e-9 && scale.min < scale.max / 100.0);
        let [a, b, c] = [scale.max / 100.0, scale.max / 10.0, scale.max].map(|v| scale.colour(v));
        assert!(a != b && b != c);
        assert!(position(a) < position(b) && position(b) < position(c));
        assert_eq!(c, viridis(1.0));
    }

    #[test]
    fn log_scale_spans_one_to_three_decades() {
        let equal = Scale::of(&[2.0; 10], "q", ScaleKind::Log);
        assert_eq!((equal.min, equal.max), (0.2, 2.0));
        let spread = Scale::of(&[1e-9, 1.0, 1.0, 1.0], "q", ScaleKind::Log);
        assert_eq!(spread.min, 1e-3);
    }

    #[test]
    fn linear_scale_clamps_and_ignores_a_few_extreme_triangles() {
        let mut values: Vec<f64> = (1..=1000).map(f64::from).collect();
        values.extend([1e9; 10]);
        let scale = Scale::of(&values, "deposit_ul_per_cm2", ScaleKind::Linear);
        assert_eq!(scale.min, 0.0);
        assert!((900.0..1000.0).contains(&scale.max), "{}", scale.max);
        assert_eq!(scale.colour(1e9), viridis(1.0));
        assert_eq!(scale.colour(scale.max), viridis(1.0));
        assert_eq!(scale.colour(1e-12), viridis(0.0));
        assert_eq!(scale.colour(-1.0), NO_DEPOSIT);
    }

    #[test]
    fn value_at_inverts_the_colour_map() {
        for kind in [ScaleKind::Linear, ScaleKind::Log] {
            let scale = Scale::of(&[0.01, 0.5, 3.0], "q", kind);
            for t in [0.0, 0.3, 1.0] {
                assert!((scale.fraction(scale.value_at(t)) - t).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn kinds_are_named_in_snake_case() {
        let log: ScaleKind = serde_json::from_str("\"log\"").unwrap();
        assert_eq!(log, ScaleKind::Log);
        let json = serde_json::to_value(Scale::of(&[1.0], "q", ScaleKind::Linear)).unwrap();
        assert_eq!(json["kind"], "linear");
        assert_eq!(json["zero_colour_rgb"], serde_json::json!([192, 192, 192]));
    }
}
