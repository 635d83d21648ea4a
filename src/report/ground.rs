//! The ground's deposit map (ground.csv, the ground's top view, its whole cells as a raster
//! for ground.asc and ground.vti) and its coefficients of variation, the boom-quality
//! measures: across the travel (along Y) and along it (along X).

use super::film;
use crate::Vec3;
use crate::scene::MapReference;
use crate::spray::GroundBook;
use serde::Serialize;

/// A row of ground.csv: one cell.
#[derive(Clone, Debug, Serialize)]
pub struct GroundCell {
    pub x_center_m: f64,
    pub y_center_m: f64,
    pub area_m2: f64,
    pub volume_m3: f64,
    pub deposit_ul_per_cm2: f64,
    /// The deposit's sampling error (one standard error) from the simulated droplets
    /// that make it up.
    pub deposit_se_ul_per_cm2: f64,
    pub droplets: u64,
}

/// The ground's figures in summary.json.
#[derive(Clone, Debug, Serialize)]
pub struct GroundFigures {
    pub cell_m: f64,
    pub cv_min_m: [f64; 2],
    pub cv_max_m: [f64; 2],
    /// Over the cells whose centres lie in the rectangle.
    pub mean_deposit_ul_per_cm2: f64,
    /// Of the deposit across the travel: the rectangle's cells averaged along X, one value
    /// per row along Y. Empty when nothing landed there.
    pub transverse_cv_percent: Option<f64>,
    /// Of the deposit along the travel: averaged across Y, one value per column along X.
    pub longitudinal_cv_percent: Option<f64>,
    /// The lowest and highest cell deposit in the rectangle, as multiples of its mean: the
    /// local dose range (each cell's own statistical noise included).
    pub local_dose_range: Option<[f64; 2]>,
    /// The CVs the droplets' sampling noise alone would give the same rows and columns:
    /// a CV near its noise says nothing about the spray.
    pub transverse_cv_noise_percent: Option<f64>,
    pub longitudinal_cv_noise_percent: Option<f64>,
    /// The median cell's standard error over its deposit, in the rectangle.
    pub median_cell_se_percent: Option<f64>,
}

/// The map, with each cell's corners for the top view.
#[derive(Clone, Debug)]
pub struct GroundDeposit {
    pub figures: GroundFigures,
    pub cells: Vec<GroundCell>,
    /// Two triangles per cell, in the order of `cells`.
    pub triangles: Vec<[Vec3; 3]>,
    /// The whole cells, when there is one.
    pub raster: Option<GroundRaster>,
}

/// The map's whole cells as a raster of square cells (ground.asc, ground.vti): a last column
/// or row that the domain cuts is left out, as a raster's cells are all one size.
#[derive(Clone, Debug)]
pub struct GroundRaster {
    /// Whole cells along X and along Y.
    pub cells: [usize; 2],
    /// Cells per row of [`GroundDeposit::cells`], the cut one included.
    pub row_cells: usize,
    pub cell_m: f64,
    /// The lower corner of the first cell: in the scene, the ground's height with it.
    pub min_m: [f64; 3],
    /// The same corner in map coordinates (easting, northing), m.
    pub map_min_m: [f64; 2],
    pub crs_wkt: Option<String>,
}

impl GroundRaster {
    /// The index in [`GroundDeposit::cells`] of the raster's cell `i` along X, `j` along Y.
    pub fn cell(&self, i: usize, j: usize) -> usize {
        j * self.row_cells + i
    }
}

/// A cell is whole when the domain leaves it its size, to a billionth (a domain of a whole
/// number of cells sums their widths with rounding).
const WHOLE: f64 = 1.0 - 1e-9;

impl GroundDeposit {
    pub fn of(book: &GroundBook, ground_z_m: f64, reference: &MapReference) -> Self {
        let m = &book.map;
        let [nx, ny] = m.cells;
        let edge = |axis: usize, i: usize| (m.min_m[axis] + i as f64 * m.cell_m).min(m.max_m[axis]);
        let whole = |axis: usize| {
            let n = m.cells[axis];
            n - usize::from(edge(axis, n) - edge(axis, n - 1) < WHOLE * m.cell_m)
        };
        let raster = (whole(0) > 0 && whole(1) > 0).then(|| GroundRaster {
            cells: [whole(0), whole(1)],
            row_cells: nx,
            cell_m: m.cell_m,
            min_m: [m.min_m[0], m.min_m[1], ground_z_m],
            map_min_m: [0, 1].map(|axis| reference.origin_m[axis] + m.min_m[axis]),
            crs_wkt: reference.crs_wkt.clone(),
        });
        let (mut cells, mut triangles) = (Vec::with_capacity(nx * ny), Vec::new());
        for j in 0..ny {
            for i in 0..nx {
                let (x0, x1, y0, y1) = (edge(0, i), edge(0, i + 1), edge(1, j), edge(1, j + 1));
                let t = book.cells[j * nx + i];
                let area_m2 = (x1 - x0) * (y1 - y0);
                // A sum of volumes arriving at random varies by the sum of their squares.
                let se_m3 = book.squares[j * nx + i].si().sqrt();
                cells.push(GroundCell {
                    x_center_m: 0.5 * (x0 + x1),
                    y_center_m: 0.5 * (y0 + y1),
                    area_m2,
                    volume_m3: t.volume.m3(),
                    deposit_ul_per_cm2: film(t.volume.m3(), area_m2).1,
                    deposit_se_ul_per_cm2: film(se_m3, area_m2).1,
                    droplets: t.droplets,
                });
                let corner = |x, y| Vec3::new(x, y, ground_z_m);
                triangles.push([corner(x0, y0), corner(x1, y0), corner(x1, y1)]);
                triangles.push([corner(x0, y0), corner(x1, y1), corner(x0, y1)]);
            }
        }
        // The rectangle's cells, by column (along X) and by row (along Y).
        let inside = |c: &GroundCell| {
            (m.cv_min_m[0]..=m.cv_max_m[0]).contains(&c.x_center_m)
                && (m.cv_min_m[1]..=m.cv_max_m[1]).contains(&c.y_center_m)
        };
        let (mut by_row, mut by_column) = (vec![Vec::new(); ny], vec![Vec::new(); nx]);
        for (k, c) in cells.iter().enumerate().filter(|(_, c)| inside(c)) {
            by_row[k / nx].push(c);
            by_column[k % nx].push(c);
        }
        let means = |groups: &[Vec<&GroundCell>]| -> Vec<f64> {
            groups.iter().filter(|g| !g.is_empty()).map(|g| mean(&deposits(g))).collect()
        };
        let all: Vec<f64> = by_row.iter().flat_map(|g| deposits(g)).collect();
        let m_all = mean(&all);
        let local_dose_range = (m_all > 0.0).then(|| {
            let (lo, hi) =
                all.iter().fold((f64::INFINITY, 0.0f64), |(l, h), &v| (l.min(v), h.max(v)));
            [lo / m_all, hi / m_all]
        });
        let figures = GroundFigures {
            cell_m: m.cell_m,
            cv_min_m: m.cv_min_m,
            cv_max_m: m.cv_max_m,
            mean_deposit_ul_per_cm2: m_all,
            transverse_cv_percent: cv_percent(&means(&by_row)),
            longitudinal_cv_percent: cv_percent(&means(&by_column)),
            local_dose_range,
            transverse_cv_noise_percent: noise_cv_percent(&by_row, m_all),
            longitudinal_cv_noise_percent: noise_cv_percent(&by_column, m_all),
            median_cell_se_percent: median_relative_se_percent(by_row.iter().flatten().copied()),
        };
        Self { figures, cells, triangles, raster }
    }
}

fn deposits(group: &[&GroundCell]) -> Vec<f64> {
    group.iter().map(|c| c.deposit_ul_per_cm2).collect()
}

/// The CV of group means that noise alone gives: the root mean variance of a group's mean
/// (its cells' variances over its cell count squared) over the overall mean.
fn noise_cv_percent(groups: &[Vec<&GroundCell>], overall_mean: f64) -> Option<f64> {
    let filled: Vec<&Vec<&GroundCell>> = groups.iter().filter(|g| !g.is_empty()).collect();
    if overall_mean <= 0.0 || filled.is_empty() {
        return None;
    }
    let variance = filled
        .iter()
        .map(|g| {
            let sum: f64 = g.iter().map(|c| c.deposit_se_ul_per_cm2.powi(2)).sum();
            sum / (g.len() * g.len()) as f64
        })
        .sum::<f64>()
        / filled.len() as f64;
    Some(100.0 * variance.sqrt() / overall_mean)
}

/// The median of the cells' standard errors over their deposits, among cells with deposit.
fn median_relative_se_percent<'a>(cells: impl Iterator<Item = &'a GroundCell>) -> Option<f64> {
    let mut relative: Vec<f64> = cells
        .filter(|c| c.deposit_ul_per_cm2 > 0.0)
        .map(|c| c.deposit_se_ul_per_cm2 / c.deposit_ul_per_cm2)
        .collect();
    if relative.is_empty() {
        return None;
    }
    relative.sort_by(f64::total_cmp);
    Some(100.0 * relative[relative.len() / 2])
}

fn mean(v: &[f64]) -> f64 {
    if v.is_empty() { 0.0 } else { v.iter().sum::<f64>() / v.len() as f64 }
}

/// The coefficient of variation, population form: 100 sd / mean; `None` without deposit.
pub fn cv_percent(values: &[f64]) -> Option<f64> {
    // Deposits are never negative: a mean of zero is an empty or untouched rectangle.
    let m = mean(values);
    if m <= 0.0 {
        return None;
    }
    let variance = values.iter().map(|v| (v - m).powi(2)).sum::<f64>() / values.len() as f64;
    Some(100.0 * variance.sqrt() / m)
}

#[cfg(test)]
mod tests {
    use super::{GroundDeposit, cv_percent};
    use crate::scene::{GroundMap, MapReference};
    use crate::spray::GroundBook;

    /// The raster of a map of `cell_m` cells over [lo, hi] on both axes.
    fn raster_of(lo: f64, hi: f64, cell_m: f64) -> Option<super::GroundRaster> {
        let n = (((hi - lo) / cell_m).ceil() as usize).max(1);
        let map = GroundMap {
            min_m: [lo; 2],
            max_m: [hi; 2],
            cell_m,
            cells: [n; 2],
            cv_min_m: [lo; 2],
            cv_max_m: [hi; 2],
        };
        let book = GroundBook {
            cells: vec![Default::default(); n * n],
            squares: vec![Default::default(); n * n],
            map,
        };
        let reference = MapReference { origin_m: [500_000.0, 0.5], crs_wkt: None };
        GroundDeposit::of(&book, 0.0, &reference).raster
    }

    #[test]
    fn the_raster_leaves_out_cells_the_domain_cuts_but_not_those_rounding_shaves() {
        // 0.6 m / 0.1 m is 5.999999999999999 in floats, and its last edge lands a rounding
        // off: six whole cells.
        let r = raster_of(-0.3, 0.3, 0.1).unwrap();
        assert_eq!((r.cells, r.row_cells), ([6, 6], 6));
        assert_eq!(r.map_min_m, [499_999.7, 0.2]);
        // 2 m in 60 mm cells: 33 whole and one of 20 mm, left out.
        let r = raster_of(-1.0, 1.0, 0.06).unwrap();
        assert_eq!((r.cells, r.row_cells, r.cell(1, 2)), ([33, 33], 34, 69));
        // A domain narrower than a cell has no whole cell.
        assert!(raster_of(-0.01, 0.01, 0.05).is_none());
    }

    #[test]
    fn the_cv_of_an_even_profile_is_zero_and_of_a_two_level_one_is_known() {
        assert_eq!(cv_percent(&[2.0, 2.0, 2.0]), Some(0.0));
        // Half at 1, half at 3: mean 2, sd 1.
        assert_eq!(cv_percent(&[1.0, 3.0, 1.0, 3.0]), Some(50.0));
        assert_eq!(cv_percent(&[0.0, 0.0]), None);
        assert_eq!(cv_percent(&[]), None);
    }
}
