//! The measuring plane as a calibrated model reproduces it: births on the sheet drawn and
//! flown to the plane, and what crosses it near each supporting point against the point.

use crate::nozzle::Spectrum;
use crate::nozzle::{
    ClassSpeed, Draw, MeasuringAir, NozzleModel, VolumeQuantiles, class_speeds, crossings,
    point_reach_m,
};
use crate::physics::FanJet;

/// What crosses the measuring plane near one supporting point.
#[derive(Clone, Debug)]
pub struct PlanePoint {
    pub position_m: [f64; 2],
    /// Droplets drawn by volume that crossed within half a point spacing.
    pub droplets: usize,
    /// DV10, DV50, DV90 of what crossed there, m.
    pub dv_m: [f64; 3],
    /// The same of the point's own distribution, m.
    pub model_dv_m: [f64; 3],
    pub classes: Vec<ClassSpeed>,
}

/// Flies `droplets` births of `model` to its measuring plane twice: drawn by volume, for the
/// spectra (the coarse droplets that set DV90 are drawn as often as their volume says), and
/// by number, for the speeds of every class.
pub fn measuring_plane(
    model: &NozzleModel,
    jet: Option<&FanJet>,
    measuring: &MeasuringAir,
    droplets: usize,
    seed: u64,
) -> Vec<PlanePoint> {
    let quantiles = VolumeQuantiles::new(model);
    let crossed = crossings(model, jet, measuring, (droplets, seed), Draw::ByVolume(&quantiles));
    let speeds = class_speeds(model, jet, measuring, droplets, seed + 1);
    let percentiles = |s: &Spectrum| [0.1, 0.5, 0.9].map(|q| s.dv(q));
    let reach = point_reach_m(model);
    (model.points.iter().zip(speeds))
        .map(|(p, classes)| {
            let near: Vec<(f64, f64)> = crossed
                .iter()
                .filter(|c| (c.y_m - p.position_m[1]).abs() <= reach)
                .map(|c| (c.diameter_m, c.importance * c.diameter_m.powi(3)))
                .collect();
            let own = (0..4000).map(|k| p.diameter.quantile((k as f64 + 0.5) / 4000.0));
            PlanePoint {
                position_m: p.position_m,
                droplets: near.len(),
                dv_m: if near.is_empty() { [0.0; 3] } else { percentiles(&Spectrum::new(near)) },
                model_dv_m: percentiles(&Spectrum::by_diameter(own)),
                classes,
            }
        })
        .collect()
}

/// Classes with fewer reproduced droplets are listed but not counted: their mean is noise.
pub const COUNTED: usize = 200;

/// Whether a class's reproduced speed is within the calibration's tolerance: 5 %, 10 % below
/// 100 um.
pub fn within_tolerance(diameter_m: f64, measured: f64, reproduced: f64) -> bool {
    let tolerance = if diameter_m < 100e-6 { 0.10 } else { 0.05 };
    (reproduced / measured - 1.0).abs() <= tolerance
}

/// The largest relative difference of a point's DV10, DV50, DV90 from the in-plane births'.
pub fn worst_dv_difference(p: &PlanePoint, in_plane: &PlanePoint) -> f64 {
    (0..3).map(|k| (p.dv_m[k] / in_plane.dv_m[k] - 1.0).abs()).fold(0.0, f64::max)
}
