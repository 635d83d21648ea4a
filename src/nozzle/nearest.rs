//! The two supporting points nearest a place in the generation plane. A grid over the
//! points lists, cell by cell, the few that can be nearest or second nearest somewhere in
//! the cell, so that a draw ranks those instead of every point (a fitted nozzle has 33, and
//! each droplet is placed twice: once to weigh it, once at its birth). A place off the grid
//! ranks them all. Either way the answer is that of ranking every point, ties included.

/// Squared distances above the bound times this are surely beyond it, whatever the
/// rounding of either.
const ROUNDING: f64 = 1.0 + 1e-9;
/// The grid reaches this many cells beyond the points on every side.
const MARGIN_CELLS: f64 = 8.0;
/// Cells at most: a model whose points spread wide gets coarser ones.
const MOST_CELLS: f64 = 65_536.0;

#[derive(Clone, Debug)]
pub(super) struct NearestTwo {
    positions_m: Vec<[f64; 2]>,
    grid: Option<Grid>,
}

#[derive(Clone, Debug)]
struct Grid {
    origin_m: [f64; 2],
    cells_per_m: f64,
    cells: [usize; 2],
    /// Cell k's candidates, in ascending order, are `candidates[starts[k]..starts[k + 1]]`.
    starts: Vec<u32>,
    candidates: Vec<u32>,
}

impl NearestTwo {
    pub(super) fn new(positions_m: Vec<[f64; 2]>) -> Self {
        let grid = Grid::new(&positions_m);
        Self { positions_m, grid }
    }

    /// The nearest point and the second nearest (each the first in order on a tie) with their
    /// squared distances; the second's is infinite when there is one point.
    #[inline]
    pub(super) fn find(&self, x: f64, y: f64) -> [(usize, f64); 2] {
        match self.grid.as_ref().and_then(|g| g.cell(x, y)) {
            Some(cell) => self.rank(cell.iter().map(|&i| i as usize), x, y),
            None => self.rank(0..self.positions_m.len(), x, y),
        }
    }

    #[inline]
    fn rank(&self, points: impl Iterator<Item = usize>, x: f64, y: f64) -> [(usize, f64); 2] {
        let mut best = [(0, f64::INFINITY); 2];
        for i in points {
            let [px, py] = self.positions_m[i];
            let (dx, dy) = (px - x, py - y);
            let s = dx * dx + dy * dy;
            if s < best[0].1 {
                best = [(i, s), best[0]];
            } else if s < best[1].1 {
                best[1] = (i, s);
            }
        }
        best
    }
}

impl Grid {
    /// Cells half the median distance between neighbouring points wide; none for fewer than
    /// three points (ranking them all is as quick), or points that coincide.
    fn new(positions: &[[f64; 2]]) -> Option<Self> {
        if positions.len() < 3 {
            return None;
        }
        let mut neighbours: Vec<f64> = positions
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let others = positions.iter().enumerate().filter(|&(j, _)| j != i);
                others.map(|(_, q)| (p[0] - q[0]).hypot(p[1] - q[1])).fold(f64::INFINITY, f64::min)
            })
            .collect();
        neighbours.sort_by(f64::total_cmp);
        let mut cell_m = 0.5 * neighbours[neighbours.len() / 2];
        if !(cell_m > 0.0 && cell_m.is_finite()) {
            return None;
        }
        let low = |k: usize| positions.iter().map(|p| p[k]).fold(f64::INFINITY, f64::min);
        let high = |k: usize| positions.iter().map(|p| p[k]).fold(f64::NEG_INFINITY, f64::max);
        let extent = [high(0) - low(0), high(1) - low(1)];
        let count = |cell: f64| extent.map(|e| (e / cell + 2.0 * MARGIN_CELLS).ceil());
        while count(cell_m).iter().product::<f64>() > MOST_CELLS {
            cell_m *= 2.0;
        }
        let cells = count(cell_m).map(|c| c as usize);
        let origin_m = [0, 1].map(|k| low(k) - MARGIN_CELLS * cell_m);
        let corner = |i: usize, k: usize| origin_m[k] + i as f64 * cell_m;
        // Each cell grown by a hair: a place on an edge may be counted in either cell.
        let hair = 1e-9 * cell_m;
        let mut starts = vec![0];
        let mut candidates = Vec::new();
        for iy in 0..cells[1] {
            for ix in 0..cells[0] {
                let lo = [corner(ix, 0) - hair, corner(iy, 1) - hair];
                let hi = [corner(ix + 1, 0) + hair, corner(iy + 1, 1) + hair];
                candidates.extend(candidates_in(positions, lo, hi));
                starts.push(candidates.len() as u32);
            }
        }
        Some(Self { origin_m, cells_per_m: 1.0 / cell_m, cells, starts, candidates })
    }

    /// The candidates of the cell holding (x, y), if the grid covers it.
    #[inline]
    fn cell(&self, x: f64, y: f64) -> Option<&[u32]> {
        let ix = ((x - self.origin_m[0]) * self.cells_per_m).floor();
        let iy = ((y - self.origin_m[1]) * self.cells_per_m).floor();
        let inside = |i: f64, n: usize| (0.0..n as f64).contains(&i);
        if !(inside(ix, self.cells[0]) && inside(iy, self.cells[1])) {
            return None;
        }
        let k = iy as usize * self.cells[0] + ix as usize;
        Some(&self.candidates[self.starts[k] as usize..self.starts[k + 1] as usize])
    }
}

/// The points that may be nearest or second nearest to some place in the box [lo, hi]: two
/// points lie within the second smallest of the points' farthest distances from the box, so
/// a point nearer than that nowhere in the box is never among the two.
fn candidates_in(positions: &[[f64; 2]], lo: [f64; 2], hi: [f64; 2]) -> Vec<u32> {
    let nearest = |p: &[f64; 2]| {
        let d = [0, 1].map(|k| (lo[k] - p[k]).max(p[k] - hi[k]).max(0.0));
        d[0] * d[0] + d[1] * d[1]
    };
    let farthest = |p: &[f64; 2]| {
        let d = [0, 1].map(|k| (p[k] - lo[k]).abs().max((hi[k] - p[k]).abs()));
        d[0] * d[0] + d[1] * d[1]
    };
    let mut far: Vec<f64> = positions.iter().map(farthest).collect();
    far.select_nth_unstable_by(1, f64::total_cmp);
    let bound = far[1] * ROUNDING;
    (0..positions.len() as u32).filter(|&i| nearest(&positions[i as usize]) <= bound).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    #[test]
    fn the_grid_finds_what_ranking_every_point_finds() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        // A fan's points on a line, with two coinciding and one off it; and points at random.
        let mut line: Vec<[f64; 2]> = (-16..=16).map(|k| [0.0, 0.0254 * k as f64]).collect();
        line.extend([[0.0, 0.0254], [0.01, 0.1]]);
        let scattered = (0..40).map(|_| [rng.random::<f64>() - 0.5, rng.random::<f64>()]).collect();
        for positions in [line, scattered] {
            let near = NearestTwo::new(positions.clone());
            assert!(near.grid.is_some());
            let whole = |x, y| near.rank(0..positions.len(), x, y);
            // Places at random, on the points, and on the cells' edges.
            let grid = near.grid.as_ref().unwrap();
            let edge = |i: usize, k: usize| grid.origin_m[k] + i as f64 / grid.cells_per_m;
            let edges = (0..grid.cells[0])
                .flat_map(|i| (0..grid.cells[1]).step_by(7).map(move |j| (edge(i, 0), edge(j, 1))));
            let random = (0..100_000)
                .map(|_| (0.3 * (rng.random::<f64>() - 0.5), 1.2 * rng.random::<f64>() - 0.5));
            let on_points = positions.iter().map(|p| (p[0], p[1]));
            for (x, y) in random.chain(on_points).chain(edges.collect::<Vec<_>>()) {
                let (found, all) = (near.find(x, y), whole(x, y));
                assert_eq!(found.map(|f| f.0), all.map(|f| f.0), "({x}, {y})");
                assert_eq!(found.map(|f| f.1.to_bits()), all.map(|f| f.1.to_bits()));
            }
            // A cell holds a few of the points (3.8 of the line's 35, 3.3 of the 40 scattered).
            let mean = grid.candidates.len() as f64 / (grid.starts.len() - 1) as f64;
            assert!(mean < 5.0, "{mean}");
        }
    }
}
