//! Droplet diameter distributions and the sampler that draws diameters by number.

use super::Guide;
use std::f64::consts::PI;

/// Which measure a distribution describes. Catalogue percentiles (DV10/DV50/DV90) and fits to
/// them describe the volume distribution; droplets are drawn by number, whose density is the
/// volume density divided by d^3 and renormalised.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Measure {
    Number,
    Volume,
}

/// A family of diameter distributions with its parameters, SI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Family {
    /// ln d is normal with median `median_m` and standard deviation `sigma_ln`.
    LogNormal { median_m: f64, sigma_ln: f64 },
    /// Rosin-Rammler (Weibull): F(d) = 1 - exp(-(d / scale)^shape).
    RosinRammler { scale_m: f64, shape: f64 },
    /// f(d) proportional to d^(shape-1) exp(-d / scale).
    Gamma { scale_m: f64, shape: f64 },
    /// F(d) = 1 / (1 + (d / scale)^-shape).
    LogLogistic { scale_m: f64, shape: f64 },
    /// Nukiyama-Tanasawa: f(d) proportional to d^2 exp(-(d / scale)^shape).
    NukiyamaTanasawa { scale_m: f64, shape: f64 },
    /// Mugele-Evans upper-limit log-normal: z = delta ln(a d / (max - d)) is standard
    /// normal, with a = max / median - 1 so that the median is `median_m`.
    UpperLimitLogNormal { median_m: f64, max_m: f64, delta: f64 },
    /// Stacy's generalised gamma: f(d) proportional to d^(p-1) exp(-(d / scale)^q); it holds
    /// gamma (q = 1), Weibull (p = q) and Nukiyama-Tanasawa (p = 3).
    GeneralizedGamma { scale_m: f64, p: f64, q: f64 },
    /// Several log-normal modes, for spectra with a fine mode beside a coarse one.
    LogNormalMixture(Modes),
}

/// Up to [`Modes::MAX`] log-normal modes with weights summing to one.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Modes {
    pub count: usize,
    pub weight: [f64; Modes::MAX],
    pub median_m: [f64; Modes::MAX],
    pub sigma_ln: [f64; Modes::MAX],
}

impl Modes {
    pub const MAX: usize = 5;

    /// (weight, median m, sigma of ln d) of each mode.
    pub fn iter(&self) -> impl Iterator<Item = (f64, f64, f64)> + '_ {
        (0..self.count).map(|k| (self.weight[k], self.median_m[k], self.sigma_ln[k]))
    }
}

impl Family {
    /// Probability density in d, 1/m.
    pub fn density(&self, d: f64) -> f64 {
        self.ln_density(d).exp()
    }

    /// Natural log of the density; -inf outside the support.
    pub fn ln_density(&self, d: f64) -> f64 {
        use statrs::function::gamma::ln_gamma;
        // Stacy's generalised gamma, which three of the families are.
        let stacy = |scale: f64, p: f64, q: f64| {
            let r = d / scale;
            q.ln() - scale.ln() - ln_gamma(p / q) + (p - 1.0) * r.ln() - r.powf(q)
        };
        let log_normal = |median_m: f64, sigma_ln: f64| {
            let z = (d / median_m).ln() / sigma_ln;
            -0.5 * z * z - d.ln() - sigma_ln.ln() - 0.5 * (2.0 * PI).ln()
        };
        match *self {
            Family::LogNormal { median_m, sigma_ln } => log_normal(median_m, sigma_ln),
            Family::LogNormalMixture(modes) => {
                let mut terms = [f64::NEG_INFINITY; Modes::MAX];
                for (t, (w, m, s)) in terms.iter_mut().zip(modes.iter()) {
                    *t = w.ln() + log_normal(m, s);
                }
                let top = terms.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                top + terms.iter().map(|t| (t - top).exp()).sum::<f64>().ln()
            }
            Family::RosinRammler { scale_m, shape } => stacy(scale_m, shape, shape),
            Family::Gamma { scale_m, shape } => stacy(scale_m, shape, 1.0),
            Family::NukiyamaTanasawa { scale_m, shape } => stacy(scale_m, 3.0, shape),
            Family::GeneralizedGamma { scale_m, p, q } => stacy(scale_m, p, q),
            Family::LogLogistic { scale_m, shape } => {
                let r = d / scale_m;
                shape.ln() - scale_m.ln() + (shape - 1.0) * r.ln() - 2.0 * r.powf(shape).ln_1p()
            }
            Family::UpperLimitLogNormal { median_m, max_m, delta } => {
                if d >= max_m {
                    return f64::NEG_INFINITY;
                }
                let a = max_m / median_m - 1.0;
                let z = delta * (a * d / (max_m - d)).ln();
                delta.ln() + max_m.ln()
                    - d.ln()
                    - (max_m - d).ln()
                    - 0.5 * z * z
                    - 0.5 * (2.0 * PI).ln()
            }
        }
    }

    /// Fits the family to volume percentiles DV10, DV50, DV90 (m) by least squares in the
    /// coordinates where the family's CDF is a straight line.
    pub fn fit_volume_percentiles(kind: FamilyKind, dv: [f64; 3]) -> Self {
        const P: [f64; 3] = [0.1, 0.5, 0.9];
        let x = dv.map(f64::ln);
        let y = match kind {
            FamilyKind::LogNormal => P.map(standard_normal_quantile),
            FamilyKind::RosinRammler => P.map(|p| (-(1.0 - p).ln()).ln()),
        };
        let (xm, ym) = (mean(&x), mean(&y));
        let sxy: f64 = x.iter().zip(&y).map(|(a, b)| (a - xm) * (b - ym)).sum();
        let sxx: f64 = x.iter().map(|a| (a - xm) * (a - xm)).sum();
        let slope = sxy / sxx;
        let ln_scale = xm - ym / slope;
        match kind {
            FamilyKind::LogNormal => {
                Family::LogNormal { median_m: ln_scale.exp(), sigma_ln: 1.0 / slope }
            }
            FamilyKind::RosinRammler => {
                Family::RosinRammler { scale_m: ln_scale.exp(), shape: slope }
            }
        }
    }
}

/// The family names a parametric nozzle can be fitted with.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, serde::Deserialize, serde::Serialize, schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum FamilyKind {
    /// Log-normal, fitted to DV10, DV50 and DV90.
    LogNormal,
    /// Rosin-Rammler, fitted to DV10, DV50 and DV90.
    RosinRammler,
}

fn mean(v: &[f64; 3]) -> f64 {
    v.iter().sum::<f64>() / 3.0
}

fn standard_normal_quantile(p: f64) -> f64 {
    let dist = statrs::distribution::Normal::standard();
    statrs::distribution::ContinuousCDF::inverse_cdf(&dist, p)
}

/// Draws diameters by number from a distribution restricted to [d_min, d_max].
///
/// The number CDF is tabulated once on a logarithmic grid and inverted by interpolation, so
/// every family and measure costs the same per draw, and a volume distribution whose number
/// density diverges at d -> 0 (Rosin-Rammler with shape < 3) is well defined on its range.
#[derive(Clone, Debug)]
pub struct DiameterSampler {
    /// (cdf, ln d) of each grid point side by side, so that a draw finds both of its grid
    /// points in one or two cache lines: a fitted nozzle's supporting points' tables
    /// together outgrow the cache, and a draw was a cache miss for each array it read.
    knots: Vec<[f64; 2]>,
    /// So that a draw searches a grid point or two instead of the whole grid.
    guide: Guide,
    held_fraction: f64,
}

const GRID: usize = 2048;
const GUIDE: usize = GRID;

impl DiameterSampler {
    /// A range must hold at least this share of its distribution (by the distribution's own
    /// measure): droplets drawn from less would not be the spectrum the percentiles describe.
    pub const MIN_HELD_FRACTION: f64 = 0.5;

    /// `None` when the distribution carries no probability on [d_min, d_max].
    pub fn new(family: Family, measure: Measure, d_min: f64, d_max: f64) -> Option<Self> {
        let (a, b) = (d_min.ln(), d_max.ln());
        let ln_d: Vec<f64> =
            (0..GRID).map(|i| a + (b - a) * i as f64 / (GRID - 1) as f64).collect();
        // The distribution's own density per unit ln d (volume or number).
        let own: Vec<f64> = ln_d.iter().map(|&l| family.density(l.exp()) * l.exp()).collect();
        // The number density per unit ln d, which droplets are drawn from.
        let by_number: Vec<f64> = match measure {
            Measure::Number => own.clone(),
            Measure::Volume => own
                .iter()
                .zip(&ln_d)
                .map(|(p, l)| {
                    let d = l.exp();
                    p / (d * d * d)
                })
                .collect(),
        };
        let integral = |dens: &[f64]| {
            let mut cdf = vec![0.0; GRID];
            for i in 1..GRID {
                cdf[i] = cdf[i - 1] + 0.5 * (dens[i] + dens[i - 1]) * (ln_d[i] - ln_d[i - 1]);
            }
            cdf
        };
        let mut cdf = integral(&by_number);
        let total = cdf[GRID - 1];
        if !(total.is_finite() && total > 0.0) {
            return None;
        }
        cdf.iter_mut().for_each(|c| *c /= total);
        let held_fraction = integral(&own)[GRID - 1].min(1.0);
        let guide = Guide::new(&cdf, GUIDE);
        let knots = cdf.iter().zip(&ln_d).map(|(&c, &l)| [c, l]).collect();
        Some(Self { knots, guide, held_fraction })
    }

    /// The largest diameter drawn, m.
    pub fn largest_m(&self) -> f64 {
        self.knots[GRID - 1][1].exp()
    }

    /// The share of the distribution (by its own measure) inside the range drawn from.
    pub fn held_fraction(&self) -> f64 {
        self.held_fraction
    }

    /// The diameter (m) at number quantile `u` in [0, 1).
    #[inline]
    pub fn quantile(&self, u: f64) -> f64 {
        let i = self.guide.count_at_most(&self.knots, |k| k[0], u).clamp(1, GRID - 1);
        let ([c0, l0], [c1, l1]) = (self.knots[i - 1], self.knots[i]);
        let t = if c1 > c0 { (u - c0) / (c1 - c0) } else { 0.0 };
        (l0 + t * (l1 - l0)).exp()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nozzle::Spectrum;

    #[test]
    fn the_guided_search_finds_what_a_search_of_the_whole_grid_finds() {
        let family = Family::fit_volume_percentiles(FamilyKind::RosinRammler, [1e-4, 2e-4, 3.5e-4]);
        let s = DiameterSampler::new(family, Measure::Volume, 10e-6, 1e-3).unwrap();
        let whole = |u: f64| {
            let i = s.knots.partition_point(|k| k[0] <= u).clamp(1, GRID - 1);
            let ([c0, l0], [c1, l1]) = (s.knots[i - 1], s.knots[i]);
            let t = if c1 > c0 { (u - c0) / (c1 - c0) } else { 0.0 };
            (l0 + t * (l1 - l0)).exp()
        };
        let edges = (0..=GUIDE).map(|k| k as f64 / GUIDE as f64).filter(|&u| u < 1.0);
        let inner = (0..100_000).map(|i| (i as f64 + 0.37) / 100_000.0);
        for u in edges.chain(inner).chain(s.knots.iter().map(|k| k[0]).filter(|&c| c < 1.0)) {
            assert_eq!(s.quantile(u).to_bits(), whole(u).to_bits(), "u = {u}");
        }
    }

    fn sampled_dv(family: Family, measure: Measure) -> [f64; 3] {
        let s = DiameterSampler::new(family, measure, 5e-6, 2e-3).unwrap();
        let n = 200_000;
        let spectrum =
            Spectrum::by_diameter((0..n).map(|i| s.quantile((i as f64 + 0.5) / n as f64)));
        [0.1, 0.5, 0.9].map(|p| spectrum.dv(p))
    }

    #[test]
    fn drawing_by_number_from_a_volume_fit_keeps_its_volume_percentiles() {
        let dv = [100e-6, 220e-6, 400e-6];
        for kind in [FamilyKind::LogNormal, FamilyKind::RosinRammler] {
            let fam = Family::fit_volume_percentiles(kind, dv);
            let got = sampled_dv(fam, Measure::Volume);
            // A two-parameter family cannot pass through three arbitrary percentiles: the
            // least-squares fit of these misses each by up to about 6 %, hence 8 %.
            for (g, w) in got.iter().zip(dv) {
                assert!((g / w - 1.0).abs() < 0.08, "{kind:?}: {got:?} vs {dv:?}");
            }
        }
    }

    #[test]
    fn volume_fit_drawn_as_number_would_be_far_too_coarse() {
        // The trap MODEL.md warns about: reading a volume fit as a number distribution.
        let fam = Family::LogNormal { median_m: 250e-6, sigma_ln: 0.55 };
        let wrong = sampled_dv(fam, Measure::Number)[1];
        let right = sampled_dv(fam, Measure::Volume)[1];
        assert!((right / 250e-6 - 1.0).abs() < 0.01, "{right}");
        assert!(wrong > 1.5 * right, "{wrong} vs {right}");
    }

    #[test]
    fn lognormal_fit_recovers_exact_percentiles() {
        let z = standard_normal_quantile(0.9);
        let (m, s) = (200e-6f64, 0.6f64);
        let dv = [m * (-s * z).exp(), m, m * (s * z).exp()];
        match Family::fit_volume_percentiles(FamilyKind::LogNormal, dv) {
            Family::LogNormal { median_m, sigma_ln } => {
                assert!((median_m / m - 1.0).abs() < 1e-9 && (sigma_ln / s - 1.0).abs() < 1e-9);
            }
            other => panic!("{other:?}"),
        }
    }
}
