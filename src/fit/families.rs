//! Weighted maximum-likelihood fits of diameter families on a truncated range.

use crate::nozzle::{Family, Modes};
use argmin::core::{CostFunction, Error, Executor};
use argmin::solver::neldermead::NelderMead;

/// The families of a few parameters that `dropcast nozzle fit` tries by Nelder-Mead, in the
/// order reports list them.
const PARAMETRIC: [&str; 7] = [
    "log_normal",
    "rosin_rammler",
    "gamma",
    "log_logistic",
    "nukiyama_tanasawa",
    "upper_limit_log_normal",
    "generalized_gamma",
];

/// Mixtures of k = 2 to [`Modes::MAX`] log-normal modes, fitted by EM, listed after them.
const MIXTURES: [&str; Modes::MAX - 1] = [
    "log_normal_mixture_2",
    "log_normal_mixture_3",
    "log_normal_mixture_4",
    "log_normal_mixture_5",
];

/// The volume fractions of DV10, DV50 and DV90.
pub const DV: [f64; 3] = [0.1, 0.5, 0.9];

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

/// One family's fit: its parameters, mean log-likelihood per unit weight, AIC on the
/// effective sample size, and its volume percentiles.
#[derive(Clone, Debug)]
pub struct FamilyFit {
    pub name: &'static str,
    pub family: Family,
    pub mean_log_likelihood: f64,
    pub aic: f64,
    /// DV10, DV50, DV90 on the sample's range, m.
    pub dv_m: [f64; 3],
}

/// Nelder-Mead runs at most per fit.
const RESTARTS: usize = 6;
/// Narrowest mode of a mixture, in ln d: one and a half of the instrument's classes (each
/// 3.4 % wide). Without a floor the likelihood grows without bound as a mode collapses onto
/// one heavy droplet.
const MODE_SIGMA_FLOOR: f64 = 0.05;
/// EM iterations at most per mixture fit, and for each start before the best is chosen.
const EM_ITERATIONS: usize = 2000;
const EM_TRIAL_ITERATIONS: usize = 100;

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
        _ => unreachable!("PARAMETRIC lists every name"),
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
        _ => unreachable!("PARAMETRIC lists every name"),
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

/// Fits every family to the sample by maximum likelihood on its range: those of a few
/// parameters by Nelder-Mead, the mixtures by EM. A fit that does not converge is left out.
pub fn fit_families(sample: &WeightedSample) -> Vec<FamilyFit> {
    let max_d = sample.diameters_m.iter().copied().fold(0.0, f64::max);
    let (mu, sigma) = sample.log_mean_sd();
    let parametric = PARAMETRIC.iter().filter_map(|&name| {
        let (best, _) = minimize(name, sample, max_d, start(name, mu, sigma))?;
        Some((name, family_of(name, &best, max_d), best.len()))
    });
    let mixtures =
        fit_mixtures(sample).into_iter().map(|(k, family)| (MIXTURES[k - 2], family, 3 * k - 1));
    parametric
        .chain(mixtures)
        .filter_map(|(name, family, parameters)| {
            let mean_log_likelihood = truncated_log_likelihood(&family, sample);
            mean_log_likelihood.is_finite().then(|| {
                let dv = volume_percentiles(&family, sample.range_m, &DV);
                FamilyFit {
                    name,
                    family,
                    mean_log_likelihood,
                    aic: 2.0 * parameters as f64
                        - 2.0 * sample.effective_size() * mean_log_likelihood,
                    dv_m: [dv[0], dv[1], dv[2]],
                }
            })
        })
        .collect()
}

/// Weighted mean log-likelihood of the sample under `family` restricted to its range.
fn truncated_log_likelihood(family: &Family, s: &WeightedSample) -> f64 {
    let ll: f64 = s.diameters_m.iter().zip(s.weights).map(|(d, w)| w * family.ln_density(*d)).sum();
    ll - ln_mass(family, s.range_m)
}

/// Normal modes of ln d: the log-normal modes of a mixture while it is fitted.
#[derive(Clone, Debug)]
struct NormalModes {
    weight: Vec<f64>,
    mean: Vec<f64>,
    sd: Vec<f64>,
}

impl NormalModes {
    fn into_family(self) -> Family {
        let mut order: Vec<usize> = (0..self.weight.len()).collect();
        order.sort_by(|&a, &b| self.mean[a].total_cmp(&self.mean[b]));
        let mut modes = Modes {
            count: order.len(),
            weight: [0.0; Modes::MAX],
            median_m: [0.0; Modes::MAX],
            sigma_ln: [0.0; Modes::MAX],
        };
        for (slot, &j) in order.iter().enumerate() {
            modes.weight[slot] = self.weight[j];
            modes.median_m[slot] = self.mean[j].exp();
            modes.sigma_ln[slot] = self.sd[j];
        }
        Family::LogNormalMixture(modes)
    }
}

fn normal_cdf(z: f64) -> f64 {
    0.5 * statrs::function::erf::erfc(-z / std::f64::consts::SQRT_2)
}

fn normal_pdf(z: f64) -> f64 {
    (-0.5 * z * z).exp() / (2.0 * std::f64::consts::PI).sqrt()
}

/// EM for a mixture of normal modes of x = ln d truncated to [a, b] (McLachlan and Jones,
/// 1988). The droplets the instrument could not see, outside its range, are the missing
/// data: each E-step adds their expected share to every mode from the moments of its tails,
/// so each iteration raises the truncated likelihood itself. Returns the mean weighted log
/// likelihood of x (up to the Jacobian, the same for every mixture).
fn em_truncated(
    x: &[f64],
    w: &[f64],
    [a, b]: [f64; 2],
    mut m: NormalModes,
    iterations: usize,
) -> (NormalModes, f64) {
    let seen: f64 = w.iter().sum();
    let mut resp = vec![0.0; m.weight.len()];
    let (mut ll, mut previous) = (f64::NEG_INFINITY, f64::NEG_INFINITY);
    for _ in 0..iterations {
        // Per mode: weight, weighted sum of x and of x^2, over the droplets seen.
        let mut stats = vec![[0.0; 3]; m.weight.len()];
        let mut sum_ll = 0.0;
        for (xi, wi) in x.iter().zip(w) {
            let modes = m.weight.iter().zip(&m.mean).zip(&m.sd);
            for (r, ((weight, mean), sd)) in resp.iter_mut().zip(modes) {
                let z = (xi - mean) / sd;
                *r = weight * (-0.5 * z * z).exp() / sd;
            }
            let total: f64 = resp.iter().sum();
            sum_ll += wi * total.ln();
            for (st, r) in stats.iter_mut().zip(&resp) {
                let r = wi * r / total;
                st[0] += r;
                st[1] += r * xi;
                st[2] += r * xi * xi;
            }
        }
        // Each mode's mass inside the range, and the moments of x over its tails outside.
        let tails: Vec<[f64; 3]> = m
            .mean
            .iter()
            .zip(&m.sd)
            .map(|(&mu, &s)| {
                let (alpha, beta) = ((a - mu) / s, (b - mu) / s);
                let p_in = normal_cdf(beta) - normal_cdf(alpha);
                let ez_in = normal_pdf(alpha) - normal_pdf(beta);
                let ezz_in = p_in + alpha * normal_pdf(alpha) - beta * normal_pdf(beta);
                let ex_in = mu * p_in + s * ez_in;
                let exx_in = mu * mu * p_in + 2.0 * mu * s * ez_in + s * s * ezz_in;
                [p_in, mu - ex_in, mu * mu + s * s - exx_in]
            })
            .collect();
        let inside: f64 = m.weight.iter().zip(&tails).map(|(wj, t)| wj * t[0]).sum();
        ll = (sum_ll - inside.ln() * seen) / seen - 0.5 * (2.0 * std::f64::consts::PI).ln();
        // The whole population the seen droplets were drawn from, unseen ones included.
        let population = seen / inside;
        for j in 0..m.weight.len() {
            let ([n, sx, sxx], [p_in, ex_out, exx_out]) = (stats[j], tails[j]);
            let unseen = population * m.weight[j];
            let n = n + unseen * (1.0 - p_in);
            m.weight[j] = (n / population).max(1e-12);
            m.mean[j] = (sx + unseen * ex_out) / n.max(1e-300);
            let var = (sxx + unseen * exx_out) / n.max(1e-300) - m.mean[j] * m.mean[j];
            m.sd[j] = var.max(MODE_SIGMA_FLOOR * MODE_SIGMA_FLOOR).sqrt();
        }
        let norm: f64 = m.weight.iter().sum();
        m.weight.iter_mut().for_each(|v| *v /= norm);
        if (ll - previous).abs() < 1e-10 {
            break;
        }
        previous = ll;
    }
    (m, ll)
}

/// Fits mixtures of 2 to [`Modes::MAX`] log-normal modes by adding one mode at a time
/// (Verbeek, Vlassis and Krose, 2003): each k-mode fit starts from the best (k-1)-mode one
/// with a new mode placed at one of several quantiles of the sample, and from modes at
/// evenly spread quantiles; the start of highest likelihood after EM wins. EM alone gets
/// stuck with all modes on the bulk and none on a sparse coarse tail.
fn fit_mixtures(s: &WeightedSample) -> Vec<(usize, Family)> {
    let x: Vec<f64> = s.diameters_m.iter().map(|d| d.ln()).collect();
    let range = [s.range_m[0].ln(), s.range_m[1].ln()];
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
            .map_or(x[order[order.len() - 1]], |&i| x[i])
    };
    let (mu, sigma) = s.log_mean_sd();
    let one = NormalModes { weight: vec![1.0], mean: vec![mu], sd: vec![sigma] };
    let (mut best, _) = em_truncated(&x, s.weights, range, one, EM_ITERATIONS);
    let mut fits = Vec::new();
    for k in 2..=Modes::MAX {
        let narrow = (sigma / k as f64).max(MODE_SIGMA_FLOOR);
        let spread = NormalModes {
            weight: vec![1.0 / k as f64; k],
            mean: (0..k).map(|j| quantile((2 * j + 1) as f64 / (2 * k) as f64)).collect(),
            sd: vec![narrow; k],
        };
        let grown = NEW_MODE_AT.iter().map(|&p| {
            let mut m = best.clone();
            m.weight.iter_mut().for_each(|v| *v *= 1.0 - 1.0 / k as f64);
            m.weight.push(1.0 / k as f64);
            m.mean.push(quantile(p));
            m.sd.push(narrow);
            m
        });
        // A start whose modes all leave the range has no finite likelihood; if every start
        // does, no mixture of more modes is tried.
        let Some((promising, _)) = std::iter::once(spread)
            .chain(grown)
            .map(|start| em_truncated(&x, s.weights, range, start, EM_TRIAL_ITERATIONS))
            .filter(|(_, ll)| ll.is_finite())
            .max_by(|a, b| a.1.total_cmp(&b.1))
        else {
            break;
        };
        best = em_truncated(&x, s.weights, range, promising, EM_ITERATIONS).0;
        fits.push((k, best.clone().into_family()));
    }
    fits
}

/// Quantiles of the sample where a new mode may start.
const NEW_MODE_AT: [f64; 8] = [0.03, 0.1, 0.25, 0.5, 0.75, 0.9, 0.95, 0.98];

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
        round_trip_on(truth, [30e-6, 800e-6])
    }

    fn round_trip_on(truth: Family, range: [f64; 2]) -> Vec<FamilyFit> {
        let n = 3000;
        let fractions: Vec<f64> = (0..n).map(|i| (i as f64 + 0.5) / n as f64).collect();
        let d = volume_percentiles(&truth, range, &fractions);
        let w = vec![1.0 / n as f64; n];
        let sample = WeightedSample { diameters_m: &d, weights: &w, range_m: range };
        fit_families(&sample)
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
        let want = volume_percentiles(&truth, [30e-6, 800e-6], &DV);
        let got = volume_percentiles(&best.family, [30e-6, 800e-6], &DV);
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
        let want = volume_percentiles(&truth, range, &DV);
        let got = volume_percentiles(&best.family, range, &DV);
        for (g, w) in got.iter().zip(&want) {
            assert!((g / w - 1.0).abs() < 0.01, "{best:?}: {got:?} vs {want:?}");
        }
    }

    #[test]
    fn a_two_mode_mixture_cut_by_the_range_is_recovered() {
        // A fine mode whose lower third lies below the instrument's range, and a coarse one.
        let modes = Modes {
            count: 2,
            weight: [0.3, 0.7, 0.0, 0.0, 0.0],
            median_m: [70e-6, 260e-6, 0.0, 0.0, 0.0],
            sigma_ln: [0.3, 0.2, 0.0, 0.0, 0.0],
        };
        let fits = round_trip_on(Family::LogNormalMixture(modes), [60e-6, 800e-6]);
        let two = fits.iter().find(|f| f.name == "log_normal_mixture_2").unwrap();
        let Family::LogNormalMixture(got) = two.family else { panic!("{two:?}") };
        // Medians and widths within 3 %, weights within 0.02: the truncated EM restores the
        // part of the fine mode the range cuts off, where plain EM would shrink it.
        for k in 0..2 {
            assert!((got.median_m[k] / modes.median_m[k] - 1.0).abs() < 0.03, "{got:?}");
            assert!((got.sigma_ln[k] / modes.sigma_ln[k] - 1.0).abs() < 0.03, "{got:?}");
            assert!((got.weight[k] - modes.weight[k]).abs() < 0.02, "{got:?}");
        }
    }
}
