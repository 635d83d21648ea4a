//! Nozzle models fitted from droplet measurements (`dropcast nozzle fit`).
//!
//! Each measuring point becomes a supporting point of the generic nozzle model: its diameter
//! distribution is the best of several families fitted by weighted maximum likelihood, its
//! speed and flight angle are normals whose mean and spread are tabulated over diameter
//! classes, and the droplet flux across the fan becomes the model's footprint profile.

mod error;
mod families;
mod plain_csv;
mod plane;
mod sheet;
mod visisize;

pub use error::MeasurementError;
pub use families::{DV, FamilyFit, WeightedSample, fit_families, volume_percentiles};
pub use plain_csv::read_plain_csv;
pub use plane::{COUNTED, PlanePoint, measuring_plane, within_tolerance, worst_dv_difference};
pub use sheet::{ReproducedPlane, SheetCalibration, SheetSettings};
pub use visisize::{InstrumentReport, Layout, read_visisize_dir};

use crate::nozzle::Spectrum;
use crate::nozzle::{Measure, NozzleModel};
use crate::scene::{
    AngleFile, DiameterFile, FootprintFile, Header, NozzleFile, PointFile, SpeedFile,
};
use rayon::prelude::*;
use std::path::PathBuf;

/// One droplet as an instrument saw it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeasuredDroplet {
    pub diameter_m: f64,
    pub speed_m_s: f64,
    /// Flight angle from the downward vertical, rad, positive away from the fan centre.
    pub angle_rad: f64,
    /// Number weight: droplets per unit volume this one stands for (1 / probe volume).
    pub weight: f64,
}

/// All droplets of one measuring point.
#[derive(Clone, Debug)]
pub struct MeasuredPoint {
    pub source: PathBuf,
    /// (x, y) in the measuring plane, nozzle frame, m.
    pub position_m: [f64; 2],
    pub droplets: Vec<MeasuredDroplet>,
    /// Sampling duration in any fixed unit (video frames), to turn counts into flux.
    pub duration: f64,
    /// The instrument's own figures, where its report was read.
    pub report: Option<InstrumentReport>,
}

/// Settings of a fit that the measurements do not carry.
#[derive(Clone, Debug)]
pub struct FitSettings {
    pub name: String,
    pub provenance: String,
    pub pressure_bar: f64,
    pub flow_rate_l_min: f64,
    /// Depth of the measuring plane below the orifice: the model's generation plane, m.
    pub generation_depth_m: f64,
    /// Half-width of the fan in that plane; by default one point spacing beyond the
    /// outermost point.
    pub y_max_m: Option<f64>,
    /// Spread across the fan at the centre (not measured by a traverse along the fan), m.
    pub sigma_x0_m: f64,
    /// Diameters covered by the instrument, m.
    pub range_m: [f64; 2],
    /// How close a family's DV10/DV50/DV90 must come to the sample's, relative, for the
    /// family to be chosen by its AIC (see [`choose_family`]).
    pub dv_tolerance: f64,
}

/// Where a nozzle's measurements are (`dropcast nozzle fit`'s flags).
#[derive(Clone, Debug)]
pub enum Measurements {
    /// A folder of VisiSize particle files, placed along the fan by `layout`.
    VisiSize { dir: PathBuf, layout: VisiSizeLayout },
    /// A plain CSV `x_mm,y_mm,diameter_um,speed_m_s,angle_deg[,weight]`.
    Csv(PathBuf),
}

/// How VisiSize files are placed: by a name pattern with `{pos}` in units of `unit_mm`, or
/// by a manifest; `angle_sign` makes the instrument's angle positive away from the centre.
#[derive(Clone, Debug)]
pub enum VisiSizeLayout {
    Pattern { pattern: String, unit_mm: f64, angle_sign: f64 },
    Manifest { path: PathBuf, angle_sign: f64 },
}

impl Measurements {
    /// The measured points, the instrument's diameter range (m), and where they were read.
    pub fn read(&self) -> Result<(Vec<MeasuredPoint>, [f64; 2], String), crate::error::Error> {
        use crate::error::Error::Input;
        let refused = |e: MeasurementError| Input(e.to_string());
        match self {
            Measurements::VisiSize { dir, layout } => {
                let sign = |s: f64| match s {
                    1.0 | -1.0 => Ok(s),
                    _ => Err(Input("--angle-sign must be 1 or -1".into())),
                };
                let (VisiSizeLayout::Pattern { angle_sign, .. }
                | VisiSizeLayout::Manifest { angle_sign, .. }) = layout;
                let angle_sign = sign(*angle_sign)?;
                let layout = match layout {
                    VisiSizeLayout::Pattern { pattern, unit_mm, .. } => {
                        if !(unit_mm.is_finite() && *unit_mm > 0.0) {
                            return Err(Input("--pos-unit-mm must be a finite number > 0".into()));
                        }
                        Layout::from_pattern(pattern, 1e-3 * unit_mm, angle_sign)
                            .map_err(|e| Input(format!("--pattern {e}")))?
                    }
                    VisiSizeLayout::Manifest { path, .. } => {
                        Layout::from_manifest(path, angle_sign).map_err(refused)?
                    }
                };
                let (points, range) = read_visisize_dir(dir, &layout).map_err(refused)?;
                Ok((points, range, dir.display().to_string()))
            }
            Measurements::Csv(csv) => {
                let (points, range) = read_plain_csv(csv).map_err(refused)?;
                Ok((points, range, csv.display().to_string()))
            }
        }
    }

    /// The files read, which an output must not replace.
    pub fn inputs(&self) -> Vec<PathBuf> {
        match self {
            Measurements::VisiSize { dir, layout: VisiSizeLayout::Manifest { path, .. } } => {
                vec![dir.clone(), path.clone()]
            }
            Measurements::VisiSize { dir, .. } => vec![dir.clone()],
            Measurements::Csv(csv) => vec![csv.clone()],
        }
    }
}

/// A fitted supporting point with what the report shows about it.
#[derive(Clone, Debug)]
pub struct PointFit {
    pub source: PathBuf,
    pub position_m: [f64; 2],
    pub droplets: usize,
    /// The spectrum as the instrument counts it, droplets in its probe volume: checked
    /// against the instrument's own percentiles.
    pub counted: SpectrumFit,
    /// The spectrum of the droplets crossing the plane, each counted droplet weighted by its
    /// speed normal to the plane: faster (larger) droplets cross more often. The model
    /// emits droplets through its generation plane, so this is the spectrum it keeps.
    pub crossing: SpectrumFit,
    /// DV10, DV50, DV90 of the instrument's report, m.
    pub instrument_dv_m: Option<[f64; 3]>,
    /// Droplet number flux and liquid volume flux through the plane, relative units.
    pub number_flux: f64,
    pub volume_flux: f64,
    pub speed: SpeedFile,
    pub angle: AngleFile,
}

/// A volume-weighted sample of one point fitted by every family.
#[derive(Clone, Debug)]
pub struct SpectrumFit {
    pub best: FamilyFit,
    pub candidates: Vec<FamilyFit>,
    pub measured: Spectrum,
    /// DV10, DV50, DV90 (m) of the weighted sample, computed as the instrument computes
    /// them where its size classes are known.
    pub sample_dv_m: [f64; 3],
    /// Their standard errors as a sample of this size has them, m: the spread of the same
    /// percentiles over [`RESAMPLES`] bootstrap resamples of the point's droplets.
    pub sample_dv_se_m: [f64; 3],
}

/// Bootstrap resamples behind a sample's standard errors: enough for them to within 5 %.
pub const RESAMPLES: usize = 400;

/// The fitted model as a nozzle file, with the per-point details.
pub struct NozzleFit {
    pub file: NozzleFile,
    pub points: Vec<PointFit>,
    /// The seed's sigma_Y0: the standard deviation of the flux profile along the fan, m.
    pub sigma_y0_m: f64,
    pub y_max_m: f64,
    /// All measurements pooled, each droplet weighted by the volume it carries through the
    /// plane.
    pub pooled: Spectrum,
    /// The tolerance the families were chosen with.
    pub dv_tolerance: f64,
}

/// Diameter classes for the speed and angle tables, and the fewest droplets per class.
const SPEED_CLASSES: usize = 10;
const MIN_PER_CLASS: usize = 12;

/// Fits every point (in parallel) and assembles the nozzle model. Points must be sorted
/// along the fan and hold droplets (the readers guarantee both).
pub fn fit_nozzle(points: &[MeasuredPoint], settings: &FitSettings) -> NozzleFit {
    let fits: Vec<PointFit> = points.par_iter().map(|p| fit_point(p, settings)).collect();
    let ys: Vec<f64> = fits.iter().map(|f| f.position_m[1]).collect();
    let spacing = crate::nozzle::median_spacing_m(&ys).unwrap_or(0.0);
    let outermost = ys.iter().fold(0.0f64, |m, y| m.max(y.abs()));
    let y_max_m = settings.y_max_m.unwrap_or(outermost + spacing);
    let total_flux: f64 = fits.iter().map(|f| f.number_flux).sum();
    let sigma_y0_m = (fits.iter().map(|f| f.number_flux * f.position_m[1].powi(2)).sum::<f64>()
        / total_flux)
        .sqrt();

    let mm = |m: f64| 1e3 * m;
    let file = NozzleFile {
        nozzle: Header {
            name: settings.name.clone(),
            provenance: settings.provenance.clone(),
            pressure_bar: settings.pressure_bar,
            flow_rate_l_min: settings.flow_rate_l_min,
            generation_plane_below_nozzle_m: settings.generation_depth_m,
            diameter_range_um: settings.range_m.map(|d| 1e6 * d),
        },
        footprint: FootprintFile {
            y_max_mm: mm(y_max_m),
            sigma_x0_mm: mm(settings.sigma_x0_m),
            sigma_y0_mm: None,
            profile_y_mm: Some(ys.iter().map(|y| mm(*y)).collect()),
            profile_flux: Some(fits.iter().map(|f| f.number_flux / total_flux).collect()),
        },
        near_field: None,
        points: fits
            .iter()
            .map(|f| PointFile {
                position_mm: f.position_m.map(mm),
                diameter: DiameterFile::new(f.crossing.best.family, Measure::Volume),
                speed: f.speed.clone(),
                angle: f.angle.clone(),
                birth: None,
            })
            .collect(),
    };
    let pooled = pooled_spectrum(points);
    NozzleFit {
        file,
        points: fits,
        sigma_y0_m,
        y_max_m,
        pooled,
        dv_tolerance: settings.dv_tolerance,
    }
}

/// Every droplet of every point weighted by the liquid volume it carries through the plane
/// per unit time.
fn pooled_spectrum(points: &[MeasuredPoint]) -> Spectrum {
    let pairs = points
        .iter()
        .flat_map(|p| {
            p.droplets
                .iter()
                .map(|d| (d.diameter_m, crossing_weight(d) * d.diameter_m.powi(3) / p.duration))
        })
        .collect();
    Spectrum::new(pairs)
}

/// A counted droplet's weight in the flux through the plane: its number weight times its
/// speed normal to the plane.
fn crossing_weight(d: &MeasuredDroplet) -> f64 {
    d.weight * d.speed_m_s * d.angle_rad.cos()
}

/// The spectrum of `droplets` drawn from a nozzle model at its generation plane, the way a
/// run draws them (stream i of `seed` for droplet i).
pub fn sample_model_spectrum(model: &NozzleModel, droplets: usize, seed: u64) -> Spectrum {
    use rand::SeedableRng;
    let pairs = (0..droplets)
        .into_par_iter()
        .map(|i| {
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            rng.set_stream(i as u64);
            let d = model.sample(&mut rng).diameter_m;
            (d, d.powi(3))
        })
        .collect();
    Spectrum::new(pairs)
}

fn fit_point(p: &MeasuredPoint, settings: &FitSettings) -> PointFit {
    let flux = |volume: fn(f64) -> f64| {
        p.droplets.iter().map(|d| crossing_weight(d) * volume(d.diameter_m)).sum::<f64>()
            / p.duration
    };
    let (number_flux, volume_flux) = (flux(|_| 1.0), flux(|d| d.powi(3)));
    let (speed, angle) = speed_and_angle_tables(&p.droplets);
    PointFit {
        source: p.source.clone(),
        position_m: p.position_m,
        droplets: p.droplets.len(),
        counted: fit_spectrum(p, |d| d.weight, settings),
        crossing: fit_spectrum(p, crossing_weight, settings),
        instrument_dv_m: p.report.as_ref().map(|r| r.dv_m),
        number_flux,
        volume_flux,
        speed,
        angle,
    }
}

/// Fits the volume distribution of a point's droplets weighted by `number_weight` times
/// their volume (the instrument's percentiles describe volume), over the fitted range.
fn fit_spectrum(
    point: &MeasuredPoint,
    number_weight: fn(&MeasuredDroplet) -> f64,
    settings: &FitSettings,
) -> SpectrumFit {
    let range_m = settings.range_m;
    let inside: Vec<&MeasuredDroplet> = point
        .droplets
        .iter()
        .filter(|d| (range_m[0]..=range_m[1]).contains(&d.diameter_m))
        .collect();
    let diameters: Vec<f64> = inside.iter().map(|d| d.diameter_m).collect();
    let volume: Vec<f64> = inside.iter().map(|d| number_weight(d) * d.diameter_m.powi(3)).collect();
    let total: f64 = volume.iter().sum();
    let weights: Vec<f64> = volume.iter().map(|v| v / total).collect();
    let sample = WeightedSample { diameters_m: &diameters, weights: &weights, range_m };
    let candidates = fit_families(&sample);
    let measured = Spectrum::new(diameters.iter().copied().zip(weights.iter().copied()).collect());
    let percentiles = |diameters: &[f64], weights: &[f64]| match &point.report {
        Some(report) => binned_volume_percentiles(diameters, weights, &report.classes),
        None => {
            let sample =
                Spectrum::new(diameters.iter().copied().zip(weights.iter().copied()).collect());
            DV.map(|p| sample.dv(p))
        }
    };
    let sample_dv_m = percentiles(&diameters, &weights);
    let sample_dv_se_m = bootstrap_se(&diameters, &volume, percentiles);
    let best = choose_family(&candidates, sample_dv_m, settings.dv_tolerance)
        .expect("the log-normal fit always converges on a non-empty sample")
        .clone();
    SpectrumFit { best, candidates, measured, sample_dv_m, sample_dv_se_m }
}

/// The standard errors of `percentiles` of droplets with `diameters` and `volumes`, by
/// resampling the droplets with replacement (seeded: a fit is reproducible).
fn bootstrap_se(
    diameters: &[f64],
    volumes: &[f64],
    percentiles: impl Fn(&[f64], &[f64]) -> [f64; 3],
) -> [f64; 3] {
    use rand::{RngExt, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(diameters.len() as u64);
    let n = diameters.len();
    let draws: Vec<[f64; 3]> = (0..RESAMPLES)
        .map(|_| {
            let picked: Vec<usize> = (0..n).map(|_| rng.random_range(0..n)).collect();
            let total: f64 = picked.iter().map(|&i| volumes[i]).sum();
            let d: Vec<f64> = picked.iter().map(|&i| diameters[i]).collect();
            let w: Vec<f64> = picked.iter().map(|&i| volumes[i] / total).collect();
            percentiles(&d, &w)
        })
        .collect();
    std::array::from_fn(|k| {
        let mean = draws.iter().map(|p| p[k]).sum::<f64>() / RESAMPLES as f64;
        (draws.iter().map(|p| (p[k] - mean).powi(2)).sum::<f64>() / (RESAMPLES - 1) as f64).sqrt()
    })
}

/// The criterion that picks a point's family: of the candidates whose DV10, DV50 and DV90
/// all lie within `tolerance` (relative) of the sample's, the one with the lowest AIC; when
/// none does, the one whose worst percentile is closest. AIC alone prefers a smooth fit
/// whose coarse tail may miss DV90 by more than the instrument's class width; the
/// percentiles alone would prefer the many-mode mixtures that follow every fluctuation.
pub fn choose_family(
    candidates: &[FamilyFit],
    sample_dv_m: [f64; 3],
    tolerance: f64,
) -> Option<&FamilyFit> {
    let distance = |c: &FamilyFit| largest_relative_difference(c.dv_m, sample_dv_m);
    candidates
        .iter()
        .filter(|c| distance(c) <= tolerance)
        .min_by(|a, b| a.aic.total_cmp(&b.aic))
        .or_else(|| candidates.iter().min_by(|a, b| distance(a).total_cmp(&distance(b))))
}

fn largest_relative_difference(a: [f64; 3], b: [f64; 3]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x / y - 1.0).abs()).fold(0.0, f64::max)
}

/// Volume percentiles DV10, DV50, DV90 the way a VisiSize report computes them: the
/// volume summed per size class and the cumulative volume interpolated linearly within a
/// class. Where the coarse tail holds a few droplets, this differs from interpolating
/// between droplets by up to a class width (3.4 %); on the shared data it reproduces every
/// report's percentiles within 0.15 %. Droplets beyond the classes count in the outermost
/// ones.
fn binned_volume_percentiles(
    diameters: &[f64],
    weights: &[f64],
    classes: &[(f64, f64, f64)],
) -> [f64; 3] {
    let mut volume = vec![0.0; classes.len()];
    for (d, w) in diameters.iter().zip(weights) {
        let k = classes.partition_point(|c| c.1 <= *d).min(classes.len() - 1);
        volume[k] += w;
    }
    let total: f64 = volume.iter().sum();
    DV.map(|p| {
        let target = p * total;
        let mut below = 0.0;
        for (c, v) in classes.iter().zip(&volume) {
            if below + v >= target && *v > 0.0 {
                return c.0 + (target - below) / v * (c.1 - c.0);
            }
            below += v;
        }
        classes[classes.len() - 1].1
    })
}

/// Mean and standard deviation of speed and angle of the droplets crossing the plane, in
/// diameter classes of equal droplet count (at least MIN_PER_CLASS each), placed at each
/// class's mean diameter.
fn speed_and_angle_tables(droplets: &[MeasuredDroplet]) -> (SpeedFile, AngleFile) {
    let mut sorted = droplets.to_vec();
    sorted.sort_by(|a, b| a.diameter_m.total_cmp(&b.diameter_m));
    let classes = (sorted.len() / MIN_PER_CLASS).clamp(1, SPEED_CLASSES);
    let (mut speed, mut angle) = (
        SpeedFile { diameter_um: vec![], mean_m_s: vec![], sd_m_s: vec![] },
        AngleFile { diameter_um: vec![], mean_deg: vec![], sd_deg: vec![] },
    );
    for k in 0..classes {
        let class = &sorted[k * sorted.len() / classes..(k + 1) * sorted.len() / classes];
        let w: f64 = class.iter().map(crossing_weight).sum();
        let mean = |f: &dyn Fn(&MeasuredDroplet) -> f64| {
            class.iter().map(|d| crossing_weight(d) * f(d)).sum::<f64>() / w
        };
        let d_um = 1e6 * mean(&|d| d.diameter_m);
        if speed.diameter_um.last().is_some_and(|&last| d_um <= last) {
            continue;
        }
        let (v, a) = (mean(&|d| d.speed_m_s), mean(&|d| d.angle_rad.to_degrees()));
        let sd_v = mean(&|d| (d.speed_m_s - v).powi(2)).sqrt();
        let sd_a = mean(&|d| (d.angle_rad.to_degrees() - a).powi(2)).sqrt();
        speed.diameter_um.push(d_um);
        speed.mean_m_s.push(v);
        speed.sd_m_s.push(sd_v);
        angle.diameter_um.push(d_um);
        angle.mean_deg.push(a);
        angle.sd_deg.push(sd_a);
    }
    (speed, angle)
}

impl PointFit {
    /// Largest relative difference of the fit's DV10/DV50/DV90 from the instrument's.
    pub fn worst_dv_error(&self) -> Option<f64> {
        Some(largest_relative_difference(self.counted.best.dv_m, self.instrument_dv_m?))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nozzle::Family;

    #[test]
    fn bootstrap_errors_shrink_as_the_root_of_the_sample() {
        // Droplets spread evenly over 100-300 um: the standard error of a percentile goes
        // as 1/sqrt(n), so four times the droplets halve it; 400 resamples leave each
        // error about 4 % uncertain, hence the band of 20 %.
        let sample = |n: usize| -> Vec<f64> {
            (0..n).map(|i| 100e-6 + 200e-6 * (i as f64 + 0.5) / n as f64).collect()
        };
        let se = |d: &[f64]| {
            let v: Vec<f64> = d.iter().map(|d| d.powi(3)).collect();
            bootstrap_se(d, &v, |d, w| {
                let s = Spectrum::new(d.iter().copied().zip(w.iter().copied()).collect());
                DV.map(|p| s.dv(p))
            })
        };
        let (small, large) = (se(&sample(300)), se(&sample(1200)));
        for k in 0..3 {
            let ratio = small[k] / large[k];
            assert!((1.6..2.4).contains(&ratio), "DV{}: {ratio}", [10, 50, 90][k]);
        }
    }

    #[test]
    fn binned_percentiles_interpolate_within_a_class() {
        // Classes [10, 20), [20, 30), [30, 40) um holding 20 %, 60 % and 20 % of the volume:
        // DV10 halfway through the first, DV50 two thirds through the second, DV90 halfway
        // through the last, wherever the droplets sit inside their classes.
        let classes = [(10e-6, 20e-6, 1.0), (20e-6, 30e-6, 1.0), (30e-6, 40e-6, 1.0)];
        let (d, w) = ([11e-6, 29e-6, 21e-6, 39e-6], [0.2, 0.3, 0.3, 0.2]);
        let dv = binned_volume_percentiles(&d, &w, &classes);
        let want = [15e-6, 20e-6 + 10e-6 * (0.3 / 0.6), 35e-6];
        for (g, w) in dv.iter().zip(want) {
            assert!((g - w).abs() < 1e-12, "{dv:?} vs {want:?}");
        }
    }

    #[test]
    fn the_criterion_takes_the_lowest_aic_among_the_close_and_else_the_closest() {
        let fit = |name, aic, dv50_um: f64| FamilyFit {
            name,
            family: Family::LogNormal { median_m: 1e-4, sigma_ln: 0.5 },
            mean_log_likelihood: 0.0,
            aic,
            dv_m: [100e-6, 1e-6 * dv50_um, 300e-6],
        };
        let sample = [100e-6, 200e-6, 300e-6];
        let candidates = [fit("a", -10.0, 210.0), fit("b", -5.0, 203.0), fit("c", -1.0, 201.0)];
        // a is 5 % off: b and c are within 2 %, and b has the lower AIC.
        assert_eq!(choose_family(&candidates, sample, 0.02).unwrap().name, "b");
        // None within 0.1 %: the closest, c.
        assert_eq!(choose_family(&candidates, sample, 0.001).unwrap().name, "c");
        // Everything within 10 %: AIC alone.
        assert_eq!(choose_family(&candidates, sample, 0.1).unwrap().name, "a");
    }
}
