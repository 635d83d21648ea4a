//! Weighted maximum-likelihood fits of diameter families on a truncated range.

use crate::nozzle::{Family, Modes};
use argmin::core::{CostFunction, Error, Executor};
use argmin::solver::neldermead::NelderMead;

/// The families `dropcast nozzle fit` tries, in the order reports list them.
pub const FAMILIES: [&str; 9] = [
    "log_normal",
    "rosin_rammler",
    "gamma",
    "log_logistic",
    "nukiyama_tanasawa",
    "upper_limit_log_normal",
    "generalized_gamma",
    "log_normal_mixture_2",
    "log_normal_mixture_3",
];

/// A weighted sample of diameters (m) on the range [lo, hi] that the instrument covers.
pub struct WeightedSample<'a> {
    pub diameters_m: &'a [f64],
    /// Normalised to sum to one.
    pub weights: &'a [f64],
    pub range_m: [f64; 2],
}

impl WeightedSample<'_> {
    /// Kish's effective sample size of the weights.
    pub fn effective_size(&self) -> f64 {
        1.0 / self.weights.iter().map(|w| w * w).sum::<f64>()
    }

    fn log_mean_sd(&self) -> (f64, f64) {
        let mu: f64 = self.diameters_m.iter().zip(self.weights).map(|(d, w)| w * d.ln()).sum();
        let var: f64 =
            self.diameters_m.iter().zip(self.weights).map(|(d, w)| w * (d.ln() - mu).powi(2)).sum();
        (mu, var.sqrt().max(1e-3))
    }
}

/// One family's fit: its parameters, mean log-likelihood per unit weight, and AIC on the
/// effective sample size.
#[derive(Clone, Debug)]
pub struct FamilyFit {
    pub name: &'static str,
    pub family: Family,
    pub mean_log_likelihood: f64,
    pub aic: f64,
}

/// Nelder-Mead runs at most per fit.
const RESTARTS: usize = 6;
/// Narrowest mode of a mixture, in ln d: one and a half of the instrument's classes (each
/// 3.4 % wide). Without a floor the likelihood grows without bound as a mode collapses onto
/// one heavy droplet.
const MODE_SIGMA_FLOOR: f64 = 0.05;
/// EM iterations at most per mixture fit.
const EM_ITERATIONS: usize = 2000;

/// Points of the integration grid for the truncation constant.
const GRID: usize = 240;

/// ln of the integral of the density over the range (trapezoid in ln d).
fn ln_mass(family: &Family, [lo, hi]: [f64; 2]) -> f64 {
    let (a, b) = (lo.ln(), hi.ln());
    let step = (b - a) / (GRID - 1) as f64;
    let mut sum = 0.0;
    for i in 0..GRID {
        let d = (a + step * i as f64).exp();
        let w = if i == 0 || i == GRID - 1 { 0.5 } else { 1.0 };
        sum += w * family.density(d) * d;
    }
    (sum * step).ln()
}

/// The family named `name` from unconstrained parameters (logs of positive values).
fn family_of(name: &str, p: &[f64], max_d: f64) -> Family {
    let e = |i: usize| p[i].exp();
    match name {
        "log_normal" => Family::LogNormal { median_m: e(0), sigma_ln: e(1) },
        "rosin_rammler" => Family::RosinRammler { scale_m: e(0), shape: e(1) },
        "gamma" => Family::Gamma { scale_m: e(0), shape: e(1) },
        "log_logistic" => Family::LogLogistic { scale_m: e(0), shape: e(1) },
        "nukiyama_tanasawa" => Family::NukiyamaTanasawa { scale_m: e(0), shape: e(1) },
        // The upper limit lies beyond the largest droplet: max = max_d (1 + e^p2).
        "upper_limit_log_normal" => {
            let max_m = max_d * (1.0 + e(2));
            Family::UpperLimitLogNormal { median_m: e(0).min(0.99 * max_m), max_m, delta: e(1) }
        }
        "generalized_gamma" => Family::GeneralizedGamma { scale_m: e(0), p: e(1), q: e(2) },
        "log_normal_mixture_2" | "log_normal_mixture_3" => mixture_of(p),
        _ => unreachable!("FAMILIES lists every name"),
    }
}

/// Starting point from the weighted log-moments.
fn start(name: &str, mu: f64, sigma: f64) -> Vec<f64> {
    match name {
        "log_normal" => vec![mu, sigma.ln()],
        "rosin_rammler" => vec![mu + 0.3 * sigma, (1.28 / sigma).ln()],
        "gamma" => vec![mu - (1.0 / sigma.powi(2)).ln(), (1.0 / sigma.powi(2)).ln()],
        "log_logistic" => vec![mu, (1.8 / sigma).ln()],
        "nukiyama_tanasawa" => vec![mu - 0.5, (1.0 / sigma).ln()],
        "upper_limit_log_normal" => vec![mu, (1.0 / sigma).ln(), 0.5f64.ln()],
        "generalized_gamma" => vec![mu, (1.28 / sigma).ln(), (1.28 / sigma).ln()],
        _ => unreachable!("FAMILIES lists every name"),
    }
}

struct NegLogLikelihood<'a> {
    name: &'static str,
    sample: &'a WeightedSample<'a>,
    max_d: f64,
}

impl CostFunction for NegLogLikelihood<'_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, p: &Vec<f64>) -> Result<f64, Error> {
        if p.iter().any(|v| !v.is_finite() || v.abs() > 60.0) {
            return Ok(f64::MAX);
        }
        let family = family_of(self.name, p, self.max_d);
        let s = self.sample;
        let ll: f64 =
            s.diameters_m.iter().zip(s.weights).map(|(d, w)| w * family.ln_density(*d)).sum();
        let value = -(ll - ln_mass(&family, s.range_m));
        Ok(if value.is_finite() { value } else { f64::MAX })
    }
}

/// Fits one family by Nelder-Mead on the truncated weighted log-likelihood.
pub fn fit_family(name: &'static str, sample: &WeightedSample) -> Option<FamilyFit> {
    let max_d = sample.diameters_m.iter().copied().fold(0.0, f64::max);
    let x0 = match name {
        "log_normal_mixture_2" => em_mixture(sample, 2),
        "log_normal_mixture_3" => em_mixture(sample, 3),
        _ => {
            let (mu, sigma) = sample.log_mean_sd();
            start(name, mu, sigma)
        }
    };
    let (best, _) = minimize(name, sample, max_d, x0)?;
    let (family, parameters) = (family_of(name, &best, max_d), best.len());
    let mean_log_likelihood = truncated_log_likelihood(&family, sample);
    if !mean_log_likelihood.is_finite() {
        return None;
    }
    Some(FamilyFit {
        name,
        family,
        mean_log_likelihood,
        aic: 2.0 * parameters as f64 - 2.0 * sample.effective_size() * mean_log_likelihood,
    })
}

/// Weighted mean log-likelihood of the sample under `family` restricted to its range.
fn truncated_log_likelihood(family: &Family, s: &WeightedSample) -> f64 {
    let ll: f64 = s.diameters_m.iter().zip(s.weights).map(|(d, w)| w * family.ln_density(*d)).sum();
    ll - ln_mass(family, s.range_m)
}

/// Weighted EM for a mixture of `k` log-normal modes (normal modes of ln d), as the start
/// of the Nelder-Mead fit: EM maximises the untruncated likelihood, which leans on the
/// edges of the instrument's range, so the truncated one is then maximised from there.
fn em_mixture(s: &WeightedSample, k: usize) -> Vec<f64> {
    let x: Vec<f64> = s.diameters_m.iter().map(|d| d.ln()).collect();
    let (mu, sigma) = s.log_mean_sd();
    // Start at the weighted quantiles (2j + 1) / 2k of ln d.
    let mut order: Vec<usize> = (0..x.len()).collect();
    order.sort_by(|&a, &b| x[a].total_cmp(&x[b]));
    let quantile = |p: f64| {
        let mut acc = 0.0;
        order
            .iter()
            .find(|&&i| {
                acc += s.weights[i];
                acc >= p
            })
            .map_or(mu, |&i| x[i])
    };
    let mut weight = vec![1.0 / k as f64; k];
    let mut mean: Vec<f64> =
        (0..k).map(|j| quantile((2 * j + 1) as f64 / (2 * k) as f64)).collect();
    let mut sd = vec![sigma / (k as f64).sqrt(); k];
    let floor = 2.0 * MODE_SIGMA_FLOOR;
    let mut resp = vec![0.0; k];
    let mut previous = f64::NEG_INFINITY;
    for _ in 0..EM_ITERATIONS {
        let (mut sw, mut swx, mut swxx) = (vec![0.0; k], vec![0.0; k], vec![0.0; k]);
        let mut ll = 0.0;
        for (xi, wi) in x.iter().zip(s.weights) {
            let mut total = 0.0;
            for j in 0..k {
                let z = (xi - mean[j]) / sd[j];
                resp[j] = weight[j] * (-0.5 * z * z).exp() / sd[j];
                total += resp[j];
            }
            ll += wi * total.ln();
            for j in 0..k {
                let r = wi * resp[j] / total;
                sw[j] += r;
                swx[j] += r * xi;
                swxx[j] += r * xi * xi;
            }
        }
        for j in 0..k {
            weight[j] = sw[j].max(1e-12);
            mean[j] = swx[j] / sw[j].max(1e-300);
            sd[j] = (swxx[j] / sw[j].max(1e-300) - mean[j] * mean[j]).max(floor * floor).sqrt();
        }
        if ll - previous < 1e-12 {
            break;
        }
        previous = ll;
    }
    let mut p: Vec<f64> = (0..k).flat_map(|j| [mean[j], (sd[j] - MODE_SIGMA_FLOOR).ln()]).collect();
    p.extend((1..k).map(|j| (weight[j] / weight[0]).ln()));
    p
}

/// A mixture from unconstrained parameters: (ln median, ln(sigma - floor)) per mode, then
/// the log weight of each mode after the first relative to the first; modes sorted by
/// median.
fn mixture_of(p: &[f64]) -> Family {
    let k = (p.len() + 1) / 3;
    let relative: Vec<f64> =
        (0..k).map(|j| if j == 0 { 1.0 } else { p[2 * k + j - 1].exp() }).collect();
    let total: f64 = relative.iter().sum();
    let mut idx: Vec<usize> = (0..k).collect();
    idx.sort_by(|&a, &b| p[2 * a].total_cmp(&p[2 * b]));
    let mut modes = Modes {
        count: k,
        weight: [0.0; Modes::MAX],
        median_m: [0.0; Modes::MAX],
        sigma_ln: [0.0; Modes::MAX],
    };
    for (slot, &j) in idx.iter().enumerate() {
        modes.weight[slot] = relative[j] / total;
        modes.median_m[slot] = p[2 * j].exp();
        modes.sigma_ln[slot] = MODE_SIGMA_FLOOR + p[2 * j + 1].exp();
    }
    Family::LogNormalMixture(modes)
}

/// Nelder-Mead from `x0`. It stalls on ridges of the likelihood, so it is restarted from
/// its best point with a fresh simplex until a restart gains nothing.
fn minimize(
    name: &'static str,
    sample: &WeightedSample,
    max_d: f64,
    x0: Vec<f64>,
) -> Option<(Vec<f64>, f64)> {
    let (mut best, mut cost) = (x0, f64::MAX);
    for _ in 0..RESTARTS {
        let mut simplex = vec![best.clone()];
        for i in 0..best.len() {
            let mut x = best.clone();
            x[i] += 0.3;
            simplex.push(x);
        }
        let problem = NegLogLikelihood { name, sample, max_d };
        let solver = NelderMead::new(simplex).with_sd_tolerance(1e-12).ok()?;
        let result = Executor::new(problem, solver).configure(|s| s.max_iters(4000)).run().ok()?;
        let gain = cost - result.state.best_cost;
        best = result.state.best_param?;
        cost = result.state.best_cost;
        if gain < 1e-9 {
            break;
        }
    }
    Some((best, cost))
}

/// Diameters (m) at volume fractions `p` of a volume density restricted to the range.
pub fn volume_percentiles(family: &Family, [lo, hi]: [f64; 2], p: &[f64]) -> Vec<f64> {
    let n = 4000;
    let (a, b) = (lo.ln(), hi.ln());
    let step = (b - a) / (n - 1) as f64;
    let ln_d: Vec<f64> = (0..n).map(|i| a + step * i as f64).collect();
    let dens: Vec<f64> = ln_d.iter().map(|l| family.density(l.exp()) * l.exp()).collect();
    let mut cdf = vec![0.0; n];
    for i in 1..n {
        cdf[i] = cdf[i - 1] + 0.5 * (dens[i] + dens[i - 1]) * step;
    }
    let total = cdf[n - 1];
    p.iter()
        .map(|&q| {
            let target = q * total;
            let i = cdf.partition_point(|&c| c < target).clamp(1, n - 1);
            let t = (target - cdf[i - 1]) / (cdf[i] - cdf[i - 1]).max(f64::MIN_POSITIVE);
            (ln_d[i - 1] + t * step).exp()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    /// A sample of a known volume distribution, a regular grid of its volume quantiles with
    /// equal weights (so the sample is the distribution, tail included), fitted back.
    fn round_trip(truth: Family) -> Vec<FamilyFit> {
        let range = [30e-6, 800e-6];
        let n = 3000;
        let fractions: Vec<f64> = (0..n).map(|i| (i as f64 + 0.5) / n as f64).collect();
        let d = volume_percentiles(&truth, range, &fractions);
        let w = vec![1.0 / n as f64; n];
        let sample = WeightedSample { diameters_m: &d, weights: &w, range_m: range };
        FAMILIES.iter().filter_map(|name| fit_family(name, &sample)).collect()
    }

    #[test]
    fn a_rosin_rammler_sample_is_recovered_and_preferred() {
        let truth = Family::RosinRammler { scale_m: 220e-6, shape: 2.2 };
        let fits = round_trip(truth);
        let best = fits.iter().min_by(|a, b| a.aic.total_cmp(&b.aic)).unwrap();
        let rr = fits.iter().find(|f| f.name == "rosin_rammler").unwrap();
        match rr.family {
            // Parameters within 3 %.
            Family::RosinRammler { scale_m, shape } => {
                assert!(
                    (scale_m / 220e-6 - 1.0).abs() < 0.03 && (shape / 2.2 - 1.0).abs() < 0.03,
                    "{rr:?}"
                );
            }
            ref f => panic!("{f:?}"),
        }
        // Rosin-Rammler or the generalised gamma that contains it (p = q).
        assert!(["rosin_rammler", "generalized_gamma"].contains(&best.name), "{best:?}");
        let want = volume_percentiles(&truth, [30e-6, 800e-6], &[0.1, 0.5, 0.9]);
        let got = volume_percentiles(&best.family, [30e-6, 800e-6], &[0.1, 0.5, 0.9]);
        for (g, w) in got.iter().zip(&want) {
            assert!((g / w - 1.0).abs() < 0.01, "{got:?} vs {want:?}");
        }
    }

    #[test]
    fn a_log_normal_sample_is_recovered() {
        let fits = round_trip(Family::LogNormal { median_m: 180e-6, sigma_ln: 0.5 });
        let ln = fits.iter().find(|f| f.name == "log_normal").unwrap();
        match ln.family {
            Family::LogNormal { median_m, sigma_ln } => {
                assert!(
                    (median_m / 180e-6 - 1.0).abs() < 0.03 && (sigma_ln / 0.5 - 1.0).abs() < 0.05,
                    "{ln:?}"
                );
            }
            ref f => panic!("{f:?}"),
        }
        let best = fits.iter().min_by(|a, b| a.aic.total_cmp(&b.aic)).unwrap();
        // Whichever family wins, it must describe the same spectrum: its volume percentiles
        // within 1 % of the truth's.
        let range = [30e-6, 800e-6];
        let truth = Family::LogNormal { median_m: 180e-6, sigma_ln: 0.5 };
        let want = volume_percentiles(&truth, range, &[0.1, 0.5, 0.9]);
        let got = volume_percentiles(&best.family, range, &[0.1, 0.5, 0.9]);
        for (g, w) in got.iter().zip(&want) {
            assert!((g / w - 1.0).abs() < 0.01, "{best:?}: {got:?} vs {want:?}");
        }
    }
}
