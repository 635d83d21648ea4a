//! The generic nozzle model of seed 000: droplets born in a generation plane below the
//! nozzle, with diameter, speed and flight angle drawn from supporting points.

mod calibration;
mod diameter;
mod near_field;
mod nearest;
mod parametric;
mod spectrum;

pub use calibration::{
    Calibrated, ClassSpeed, Crossing, JET_REACH_M, MeasuringAir, calibrate, class_speeds,
    crossings, induced_jet, point_reach_m,
};
pub use diameter::{DiameterSampler, Family, FamilyKind, Measure, Modes};
pub use near_field::{Breakup, BreakupSource, NearField, SheetBirth};
pub use parametric::Parametric;
pub use spectrum::Spectrum;

use crate::Vec3;
use parry3d_f64::glamx::DMat3;
use rand::{Rng, RngExt};
use rand_distr::StandardNormal;
use std::sync::OnceLock;

/// The median distance between neighbouring supporting points along the fan, m (`ys` their
/// positions in order); none for a single point.
pub fn median_spacing_m(ys: &[f64]) -> Option<f64> {
    let mut gaps: Vec<f64> =
        ys.windows(2).map(|w| (w[1] - w[0]).abs()).filter(|g| *g > 0.0).collect();
    gaps.sort_by(f64::total_cmp);
    gaps.get(gaps.len() / 2).copied()
}

/// Mean and standard deviation of a normal quantity as a function of droplet diameter,
/// tabulated at increasing diameters and interpolated linearly (held constant beyond).
#[derive(Clone, Debug, PartialEq)]
pub struct DiameterTable {
    /// (diameter m, mean, sd) of each row side by side, so that a draw reads a row from one
    /// cache line instead of one in each of three arrays.
    rows: Vec<[f64; 3]>,
}

impl DiameterTable {
    /// Rows must be non-empty, of equal length, with strictly increasing diameters and sd >= 0
    /// (the scene reader checks this and names the key).
    pub fn new(diameters_m: Vec<f64>, mean: Vec<f64>, sd: Vec<f64>) -> Self {
        debug_assert!(!diameters_m.is_empty() && diameters_m.len() == mean.len());
        debug_assert!(diameters_m.len() == sd.len());
        let rows = diameters_m.iter().zip(&mean).zip(&sd).map(|((&d, &m), &s)| [d, m, s]).collect();
        Self { rows }
    }

    /// (diameter m, mean, sd) of each row.
    pub fn rows(&self) -> &[[f64; 3]] {
        &self.rows
    }

    /// A value drawn for diameter `d` at standard normal deviate `z`.
    #[inline]
    pub fn at(&self, d: f64, z: f64) -> f64 {
        let rows = &self.rows;
        let i = rows.partition_point(|r| r[0] <= d);
        let [mean, sd] = if i == 0 {
            [rows[0][1], rows[0][2]]
        } else if i == rows.len() {
            [rows[i - 1][1], rows[i - 1][2]]
        } else {
            let ([d0, m0, s0], [d1, m1, s1]) = (rows[i - 1], rows[i]);
            let t = (d - d0) / (d1 - d0);
            [m0 + t * (m1 - m0), s0 + t * (s1 - s0)]
        };
        mean + sd * z
    }
}

/// A measuring point of the generation plane with its droplet statistics.
#[derive(Clone, Debug)]
pub struct SupportingPoint {
    /// (x, y) in the generation plane, nozzle frame, m.
    pub position_m: [f64; 2],
    pub diameter: DiameterSampler,
    /// Speed, m/s.
    pub speed: DiameterTable,
    /// Flight angle from the downward vertical, rad, positive away from the fan centre, in
    /// the vertical plane through the orifice and the droplet's position.
    pub angle: DiameterTable,
}

/// A nozzle's supporting points, and what finds the two nearest a place.
#[derive(Clone, Debug)]
pub struct SupportingPoints {
    points: Vec<SupportingPoint>,
    nearest: nearest::NearestTwo,
}

impl FromIterator<SupportingPoint> for SupportingPoints {
    fn from_iter<I: IntoIterator<Item = SupportingPoint>>(points: I) -> Self {
        let points: Vec<SupportingPoint> = points.into_iter().collect();
        let nearest = nearest::NearestTwo::new(points.iter().map(|p| p.position_m).collect());
        Self { points, nearest }
    }
}

impl std::ops::Deref for SupportingPoints {
    type Target = [SupportingPoint];

    fn deref(&self) -> &[SupportingPoint] {
        &self.points
    }
}

/// Where in the generation plane droplets are born: along the fan within |y| <= y_max, and
/// across it a normal of sigma_x0 sqrt(1 - y^2/y_max^2) (the elliptic footprint, seed Eq. 2).
#[derive(Clone, Debug, PartialEq)]
pub struct Footprint {
    pub along: AlongFan,
    pub y_max_m: f64,
    pub sigma_x0_m: f64,
}

/// How droplets (by number) spread along the fan.
#[derive(Clone, Debug, PartialEq)]
pub enum AlongFan {
    /// The seed's model: a normal of standard deviation `sigma_m`, truncated at y_max.
    TruncatedNormal { sigma_m: f64 },
    /// A measured profile of droplet flux across the fan.
    Profile(FluxProfile),
}

/// A piecewise-linear density through measured points, falling linearly to zero at
/// +-y_max beyond the outermost ones.
#[derive(Clone, Debug, PartialEq)]
pub struct FluxProfile {
    y_m: Vec<f64>,
    density: Vec<f64>,
    cdf: Vec<f64>,
    guide: Guide,
}

/// Where to search a CDF tabulated on a grid for the point of a probability: `starts[k]`
/// counts the grid points with cdf <= k / N, so the search for u looks only between
/// `starts[k]` and `starts[k + 1]` (k = floor(u N)) and finds what a search of the whole
/// grid finds.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Guide {
    starts: Vec<u32>,
}

impl Guide {
    pub(crate) fn new(cdf: &[f64], n: usize) -> Self {
        let starts =
            (0..=n).map(|k| cdf.partition_point(|&c| c <= k as f64 / n as f64) as u32).collect();
        Self { starts }
    }

    /// The number of grid points with cdf <= u, for u in [0, 1), on a grid whose points
    /// hold their cdf where `cdf` finds it.
    #[inline]
    pub(crate) fn count_at_most<T>(&self, grid: &[T], cdf: impl Fn(&T) -> f64, u: f64) -> usize {
        let n = self.starts.len() - 1;
        let k = ((u * n as f64) as usize).min(n - 1);
        let (lo, hi) = (self.starts[k] as usize, self.starts[k + 1] as usize);
        lo + grid[lo..hi].partition_point(|p| cdf(p) <= u)
    }
}

impl FluxProfile {
    /// `y_m` strictly increasing inside (-y_max, y_max), `flux` >= 0 and not all zero (the
    /// nozzle file reader checks both and names the key).
    pub fn new(y_m: &[f64], flux: &[f64], y_max_m: f64) -> Self {
        let mut y = vec![-y_max_m];
        y.extend_from_slice(y_m);
        y.push(y_max_m);
        let mut density = vec![0.0];
        density.extend_from_slice(flux);
        density.push(0.0);
        let mut cdf = vec![0.0];
        for i in 1..y.len() {
            cdf.push(cdf[i - 1] + 0.5 * (density[i] + density[i - 1]) * (y[i] - y[i - 1]));
        }
        let total = cdf[cdf.len() - 1];
        cdf.iter_mut().for_each(|c| *c /= total);
        density.iter_mut().for_each(|f| *f /= total);
        let guide = Guide::new(&cdf, 64);
        Self { y_m: y, density, cdf, guide }
    }

    /// The position at probability `u`, inverting the piecewise-quadratic CDF exactly.
    fn quantile(&self, u: f64) -> f64 {
        let i = self.guide.count_at_most(&self.cdf, |&c| c, u).clamp(1, self.cdf.len() - 1);
        let (y0, h) = (self.y_m[i - 1], self.y_m[i] - self.y_m[i - 1]);
        let (f0, slope) = (self.density[i - 1], (self.density[i] - self.density[i - 1]) / h);
        let m = u - self.cdf[i - 1];
        let t = if slope.abs() * h < 1e-9 * f0.max(1e-300) {
            m / f0
        } else {
            (-f0 + (f0 * f0 + 2.0 * slope * m).max(0.0).sqrt()) / slope
        };
        y0 + t.clamp(0.0, h)
    }
}

/// A nozzle's spray as measured (or assumed) at its generation plane, in the nozzle frame:
/// the fan spreads along Y, is thin along X, and sprays along -Z.
#[derive(Clone, Debug)]
pub struct NozzleModel {
    pub name: String,
    /// Where the model's values come from (measurement, fit, catalogue).
    pub provenance: String,
    pub flow_rate_m3_s: f64,
    pub pressure_pa: f64,
    /// Distance of the generation plane below the orifice, m: where the model's supporting
    /// points were measured (or assumed).
    pub generation_depth_m: f64,
    pub footprint: Footprint,
    pub points: SupportingPoints,
    /// Where its droplets are born: in the generation plane, or on the sheet above it.
    pub origin: Origin,
    /// The quantiles drawn by volume, made from `points` when a run first draws so
    /// ([`NozzleModel::volume_quantiles`]). A model does not change once built: nozzles share
    /// it behind an `Arc`.
    pub(crate) by_volume: OnceLock<VolumeQuantiles>,
}

/// Where a model's droplets are born.
#[derive(Clone, Debug)]
pub enum Origin {
    /// In the generation plane, with the points' speeds and angles.
    Plane,
    /// Where the sheet breaks up, with speeds and rays calibrated to the points.
    Sheet(NearField),
}

/// A droplet as born, in the nozzle frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LocalBirth {
    pub position: Vec3,
    pub velocity: Vec3,
    pub diameter_m: f64,
}

impl NozzleModel {
    /// The largest diameter any supporting point draws (a blend of two points' draws lies
    /// between them), m.
    pub fn largest_diameter_m(&self) -> f64 {
        self.points.iter().map(|p| p.diameter.largest_m()).fold(0.0, f64::max)
    }

    /// Draws one droplet. The two nearest supporting points are blended with inverse-distance
    /// weights. Both points are read at the same random quantile (and the same normal
    /// deviates for speed and angle): blending two independent draws would narrow the
    /// spectrum, even between two identical points.
    pub fn sample<R: Rng>(&self, rng: &mut R) -> LocalBirth {
        self.sample_by(rng, Draw::ByNumber).0
    }

    /// Draws one droplet as `draw` says, with its importance: how many droplets drawn by
    /// number it stands for, per droplet (1 by number).
    pub fn sample_by<R: Rng>(&self, rng: &mut R, draw: Draw) -> (LocalBirth, f64) {
        let (x, y, u, importance) = self.draw_place(rng, draw);
        let (z_speed, z_angle): (f64, f64) =
            (rng.sample(StandardNormal), rng.sample(StandardNormal));
        let [(i1, w1), (i2, w2)] = self.nearest_two(x, y);
        let (p1, p2) = (&self.points[i1], &self.points[i2]);
        let blend = |a: f64, b: f64| w1 * a + w2 * b;
        let d = blend(p1.diameter.quantile(u), p2.diameter.quantile(u));
        let r = x.hypot(y);
        let outward = if r > 0.0 { Vec3::new(x / r, y / r, 0.0) } else { Vec3::Y };
        let ray = |angle: f64| outward * angle.sin() - Vec3::Z * angle.cos();
        let birth = match &self.origin {
            Origin::Plane => {
                let speed = blend(p1.speed.at(d, z_speed), p2.speed.at(d, z_speed)).max(0.0);
                let angle = blend(p1.angle.at(d, z_angle), p2.angle.at(d, z_angle));
                LocalBirth {
                    position: Vec3::new(x, y, -self.generation_depth_m),
                    velocity: ray(angle) * speed,
                    diameter_m: d,
                }
            }
            Origin::Sheet(near) => {
                let (b1, b2) = (&near.births[i1], &near.births[i2]);
                let speed = blend(b1.speed.at(d, z_speed), b2.speed.at(d, z_speed)).max(0.0);
                let offset = blend(b1.ray_offset.at(d, 0.0), b2.ray_offset.at(d, 0.0));
                let direction = ray((r / self.generation_depth_m).atan() + offset);
                LocalBirth {
                    position: direction * near.breakup.distance_m,
                    velocity: direction * speed,
                    diameter_m: d,
                }
            }
        };
        (birth, importance)
    }

    /// The same model with its droplets born at `origin`.
    pub fn born_at(&self, origin: Origin) -> Self {
        Self { origin, by_volume: OnceLock::new(), ..self.clone() }
    }

    /// Where droplets are born, in words.
    pub fn birth_place(&self) -> &'static str {
        match &self.origin {
            Origin::Plane => "generation plane",
            Origin::Sheet(_) => "sheet's breakup",
        }
    }

    /// How far below the orifice droplets are born at most, m: the generation plane, or the
    /// breakup distance.
    pub fn birth_depth_m(&self) -> f64 {
        match &self.origin {
            Origin::Plane => self.generation_depth_m,
            Origin::Sheet(near) => near.breakup.distance_m,
        }
    }

    /// The diameter [`NozzleModel::sample`] draws from the same stream, without the rest of
    /// the droplet: what the statistical weights need.
    pub fn sample_diameter<R: Rng>(&self, rng: &mut R, draw: Draw) -> (f64, f64) {
        let (x, y, u, importance) = self.draw_place(rng, draw);
        let [(i1, w1), (i2, w2)] = self.nearest_two(x, y);
        let (p1, p2) = (&self.points[i1], &self.points[i2]);
        (w1 * p1.diameter.quantile(u) + w2 * p2.diameter.quantile(u), importance)
    }

    /// The model's quantiles drawn by volume: made once, on first use, for every nozzle of
    /// the model and both passes over a run's droplets (weighing them, then their births).
    pub fn volume_quantiles(&self) -> &VolumeQuantiles {
        self.by_volume.get_or_init(|| VolumeQuantiles::new(self))
    }

    /// Where in the generation plane, and at which diameter quantile (with its importance),
    /// a droplet is born.
    fn draw_place<R: Rng>(&self, rng: &mut R, draw: Draw) -> (f64, f64, f64, f64) {
        let f = &self.footprint;
        let y = match &f.along {
            AlongFan::TruncatedNormal { sigma_m } => loop {
                let y: f64 = sigma_m * rng.sample::<f64, _>(StandardNormal);
                if y.abs() <= f.y_max_m {
                    break y;
                }
            },
            AlongFan::Profile(profile) => profile.quantile(rng.random()),
        };
        let sigma_x = f.sigma_x0_m * (1.0 - (y / f.y_max_m).powi(2)).max(0.0).sqrt();
        let x = sigma_x * rng.sample::<f64, _>(StandardNormal);
        let (u, importance) = match draw {
            Draw::ByNumber => (rng.random(), 1.0),
            Draw::ByVolume(quantiles) => quantiles.draw(rng.random()),
        };
        (x, y, u, importance)
    }

    /// The two supporting points nearest to (x, y) with their normalised inverse-distance
    /// weights; one point twice with weights summing to one when the model has one point.
    /// Points are ranked by squared distance, and only the two nearest pay for a root.
    fn nearest_two(&self, x: f64, y: f64) -> [(usize, f64); 2] {
        let [(i1, s1), (i2, s2)] = self.points.nearest.find(x, y);
        // Positions within a fan: no squares near overflow, so no need for hypot.
        let (l1, l2) = (s1.sqrt(), s2.sqrt());
        if l2.is_infinite() || l1 == 0.0 {
            return [(i1, 1.0), (i2, 0.0)];
        }
        let (w1, w2) = (1.0 / l1, 1.0 / l2);
        [(i1, w1 / (w1 + w2)), (i2, w2 / (w1 + w2))]
    }
}

/// How a nozzle's droplet diameters are drawn: by number, as the spray makes them, or by
/// volume (`[accuracy] sampling`).
#[derive(
    Clone,
    Copy,
    Debug,
    Default,
    PartialEq,
    Eq,
    serde::Deserialize,
    serde::Serialize,
    schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum Sampling {
    /// As the spray makes them: most droplets are fine.
    #[default]
    Number,
    /// In proportion to their volume, each weighted back: the coarse droplets that carry
    /// the dose are drawn as often as their volume says.
    Volume,
}

/// How one droplet's diameter quantile is drawn.
#[derive(Clone, Copy, Debug)]
pub enum Draw<'a> {
    /// Uniform: every droplet stands for as many real ones per unit of its volume.
    ByNumber,
    ByVolume(&'a VolumeQuantiles),
}

/// Diameter quantiles drawn in proportion to the volume a droplet at each quantile carries
/// in the nozzle's mean spectrum (its supporting points' quantiles averaged), so that the
/// coarse droplets that carry the dose are drawn as often as their volume says, not their
/// number. The density r(u) is uniform within cells that narrow toward u = 1, where the
/// coarse tail is, and exact: a droplet drawn at u stands for 1 / r(u) droplets drawn by
/// number, which keeps every number and volume statistic unbiased.
#[derive(Clone, Debug)]
pub struct VolumeQuantiles {
    edges: Vec<f64>,
    cdf: Vec<f64>,
    guide: Guide,
}

/// Cells of [`VolumeQuantiles`]: 1 - u shrinks as the cube of the cell's distance to u = 1.
const VOLUME_CELLS: usize = 4096;

impl VolumeQuantiles {
    pub fn new(model: &NozzleModel) -> Self {
        let cell = |j: usize| 1.0 - (1.0 - j as f64 / VOLUME_CELLS as f64).powi(3);
        let edges: Vec<f64> = (0..=VOLUME_CELLS).map(cell).collect();
        let points = model.points.len() as f64;
        let mean_d =
            |u: f64| model.points.iter().map(|p| p.diameter.quantile(u)).sum::<f64>() / points;
        let mut cdf = vec![0.0; VOLUME_CELLS + 1];
        for j in 0..VOLUME_CELLS {
            let (e0, e1) = (edges[j], edges[j + 1]);
            cdf[j + 1] = cdf[j] + (e1 - e0) * mean_d(0.5 * (e0 + e1)).powi(3);
        }
        let total = cdf[VOLUME_CELLS];
        cdf.iter_mut().for_each(|c| *c /= total);
        // Exactly 1, so that every w < 1 falls in a cell.
        cdf[VOLUME_CELLS] = 1.0;
        let guide = Guide::new(&cdf, VOLUME_CELLS);
        Self { edges, cdf, guide }
    }

    /// The quantile for a uniform `w` in [0, 1), and its importance 1 / r(u).
    #[inline]
    pub fn draw(&self, w: f64) -> (f64, f64) {
        // The cell with cdf[j] <= w < cdf[j + 1]: never an empty one.
        let j = (self.guide.count_at_most(&self.cdf, |&c| c, w) - 1).min(VOLUME_CELLS - 1);
        let (c0, c1, e0, e1) = (self.cdf[j], self.cdf[j + 1], self.edges[j], self.edges[j + 1]);
        let u = (e0 + (w - c0) / (c1 - c0) * (e1 - e0)).min(1.0 - f64::EPSILON / 2.0);
        (u, (e1 - e0) / (c1 - c0))
    }
}

/// A nozzle placed in the world.
#[derive(Clone, Debug)]
pub struct Nozzle {
    pub name: String,
    /// Shared by every nozzle of the same file: a fitted model's tables are megabytes.
    pub model: std::sync::Arc<NozzleModel>,
    /// Orifice position, m.
    pub position: Vec3,
    /// Rotation from the nozzle frame into the world frame.
    pub orientation: DMat3,
    pub flow_rate_m3_s: f64,
}

impl Nozzle {
    /// Rotation that first tilts the spray about the fan's long axis (Y) by `tilt`, then turns
    /// the fan about the vertical by `yaw` (both rad).
    pub fn orientation(yaw: f64, tilt: f64) -> DMat3 {
        DMat3::from_rotation_z(yaw) * DMat3::from_rotation_y(tilt)
    }

    /// The lowest point of the nozzle's births straight below the orifice in the world, m:
    /// the centre of its generation plane, or of its sheet's breakup.
    pub fn birth_centre(&self) -> Vec3 {
        self.position + self.orientation * Vec3::new(0.0, 0.0, -self.model.birth_depth_m())
    }

    /// Draws one droplet in world coordinates.
    /// The diameter [`Nozzle::sample_by`] draws from the same stream, with its importance.
    pub fn sample_diameter<R: Rng>(&self, rng: &mut R, draw: Draw) -> (f64, f64) {
        self.model.sample_diameter(rng, draw)
    }

    /// Draws one droplet in world coordinates, with its importance.
    pub fn sample_by<R: Rng>(&self, rng: &mut R, draw: Draw) -> (LocalBirth, f64) {
        let (local, importance) = self.model.sample_by(rng, draw);
        let birth = LocalBirth {
            position: self.position + self.orientation * local.position,
            velocity: self.orientation * local.velocity,
            diameter_m: local.diameter_m,
        };
        (birth, importance)
    }
}

#[cfg(test)]
mod tests {
    use super::Spectrum;
    use super::*;
    use rand::SeedableRng;

    fn point(y: f64, dv50: f64) -> SupportingPoint {
        let fam = Family::LogNormal { median_m: dv50, sigma_ln: 0.5 };
        let flat = |v: f64| DiameterTable::new(vec![1e-4], vec![v], vec![0.0]);
        SupportingPoint {
            position_m: [0.0, y],
            diameter: DiameterSampler::new(fam, Measure::Volume, 10e-6, 1e-3).unwrap(),
            speed: flat(10.0),
            angle: flat(0.0),
        }
    }

    fn model(points: Vec<SupportingPoint>) -> NozzleModel {
        NozzleModel {
            name: "test".into(),
            provenance: "test".into(),
            flow_rate_m3_s: 2e-5,
            pressure_pa: 3e5,
            generation_depth_m: 0.1,
            footprint: Footprint {
                along: AlongFan::TruncatedNormal { sigma_m: 0.07 },
                y_max_m: 0.14,
                sigma_x0_m: 0.005,
            },
            points: points.into_iter().collect(),
            origin: Origin::Plane,
            by_volume: OnceLock::new(),
        }
    }

    #[test]
    fn births_stay_in_the_footprint_and_the_plane() {
        let m = model(vec![point(-0.1, 200e-6), point(0.1, 200e-6)]);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for _ in 0..10_000 {
            let b = m.sample(&mut rng);
            assert!(b.position.y.abs() <= 0.14 && b.position.z == -0.1);
            assert!((b.velocity.length() - 10.0).abs() < 1e-9 && b.velocity.z < 0.0);
        }
    }

    #[test]
    fn blending_identical_points_keeps_their_spectrum() {
        let m = model(vec![point(-0.05, 200e-6), point(0.05, 200e-6), point(0.0, 200e-6)]);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let dv50 =
            Spectrum::by_diameter((0..100_000).map(|_| m.sample(&mut rng).diameter_m)).dv(0.5);
        assert!((dv50 / 200e-6 - 1.0).abs() < 0.03, "{dv50}");
    }

    #[test]
    fn drawing_by_volume_with_its_importance_keeps_number_and_volume_statistics() {
        // A spectrum twice as coarse on one side of the fan.
        let m = model(vec![point(-0.1, 150e-6), point(0.1, 300e-6)]);
        let quantiles = VolumeQuantiles::new(&m);
        let n = 200_000;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut draw = |by| -> Vec<(f64, f64, f64)> {
            (0..n)
                .map(|_| {
                    let (b, importance) = m.sample_by(&mut rng, by);
                    (b.diameter_m, b.position.y, importance)
                })
                .collect()
        };
        let (number, volume) = (draw(Draw::ByNumber), draw(Draw::ByVolume(&quantiles)));
        let v = |d: f64| d * d * d;
        // Per real droplet: its mean volume; per volume: the share on the coarse side, and
        // the volume median diameter.
        let figures = |drawn: &[(f64, f64, f64)]| {
            let count: f64 = drawn.iter().map(|x| x.2).sum();
            let total: f64 = drawn.iter().map(|x| v(x.0) * x.2).sum();
            let coarse: f64 = drawn.iter().filter(|x| x.1 > 0.0).map(|x| v(x.0) * x.2).sum();
            let mut sorted = drawn.to_vec();
            sorted.sort_by(|a, b| a.0.total_cmp(&b.0));
            let mut below = 0.0;
            let dv50 = sorted.iter().find(|x| {
                below += v(x.0) * x.2;
                below >= 0.5 * total
            });
            [total / count, coarse / total, dv50.unwrap().0]
        };
        let (a, b) = (figures(&number), figures(&volume));
        // Sampling errors at 200 000 droplets: about 1 % for the mean volume, which the few
        // coarse droplets drawn by number make noisy, and well under 1 % for the rest.
        assert!((b[0] / a[0] - 1.0).abs() < 0.03, "mean volume {a:?} {b:?}");
        assert!((b[1] - a[1]).abs() < 0.01, "coarse side's share {a:?} {b:?}");
        assert!((b[2] / a[2] - 1.0).abs() < 0.01, "DV50 {a:?} {b:?}");
        // Drawn by volume, half the droplets are coarser than the volume median.
        let above = volume.iter().filter(|x| x.0 > a[2]).count() as f64 / n as f64;
        let above_by_number = number.iter().filter(|x| x.0 > a[2]).count() as f64 / n as f64;
        assert!(above > 0.35 && above_by_number < 0.1, "{above} {above_by_number}");
    }

    #[test]
    fn a_flux_profile_is_drawn_in_proportion() {
        // Flux 1 at y = 0, 3 at y = 0.1; zero at +-0.2.
        let p = FluxProfile::new(&[0.0, 0.1], &[1.0, 3.0], 0.2);
        let n = 100_000;
        let ys: Vec<f64> = (0..n).map(|i| p.quantile((i as f64 + 0.5) / n as f64)).collect();
        let between = ys.iter().filter(|y| (0.0..0.1).contains(*y)).count() as f64 / n as f64;
        // Areas: [-0.2, 0]: 0.1, [0, 0.1]: 0.2, [0.1, 0.2]: 0.15, total 0.45.
        assert!((between - 0.2 / 0.45).abs() < 1e-3, "{between}");
        assert!(ys.iter().all(|y| y.abs() <= 0.2));
    }

    #[test]
    fn orientation_tilts_then_yaws() {
        let r = Nozzle::orientation(std::f64::consts::FRAC_PI_2, 0.0);
        assert!((r * Vec3::Y - Vec3::new(-1.0, 0.0, 0.0)).length() < 1e-12);
        assert!((r * -Vec3::Z - -Vec3::Z).length() < 1e-12);
    }
}
