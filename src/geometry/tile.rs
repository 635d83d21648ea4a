//! Periodic sides: the domain as one tile of an endless field of copies of itself, as canopy
//! radiation models treat a canopy's interior. A droplet flies on in the endless plane; a
//! segment is folded into the tile to be cast, and cut where it crosses a side, each piece
//! moved back into the tile. Targets may reach over a side by up to half the tile: where
//! they do, the segment is cast at the neighbouring copies too.

use super::Aabb;
use crate::Vec3;

pub(super) struct Tile {
    min: [f64; 2],
    size: [f64; 2],
    /// Shifts, besides none, at which a piece is cast as well: toward the neighbours that
    /// targets reach into.
    neighbours: Vec<Vec3>,
}

impl Tile {
    /// The domain's sides as a tile, its targets spanning `targets`.
    pub(super) fn new(domain: &Aabb, targets: Option<Aabb>) -> Self {
        let size = [domain.size().x, domain.size().y];
        // What reaches over the upper side comes in at the lower one from the copy below:
        // the segment there is cast one tile up, against the targets themselves.
        let reach = |axis: usize| -> Vec<f64> {
            let Some(t) = targets else { return vec![0.0] };
            let mut shifts = vec![0.0];
            if t.max[axis] > domain.max[axis] {
                shifts.push(size[axis]);
            }
            if t.min[axis] < domain.min[axis] {
                shifts.push(-size[axis]);
            }
            shifts
        };
        let (xs, ys) = (reach(0), reach(1));
        let neighbours = xs
            .iter()
            .flat_map(|&x| ys.iter().map(move |&y| Vec3::new(x, y, 0.0)))
            .filter(|s| *s != Vec3::ZERO)
            .collect();
        Self { min: [domain.min.x, domain.min.y], size, neighbours }
    }

    /// The shift that brings `p` into the tile.
    #[inline]
    pub(super) fn fold(&self, p: Vec3) -> Vec3 {
        let shift =
            |axis: usize| -((p[axis] - self.min[axis]) / self.size[axis]).floor() * self.size[axis];
        Vec3::new(shift(0), shift(1), 0.0)
    }

    /// Where the segment `a -> a + step`, which starts in the tile, first leaves it through
    /// a side (a fraction of the step, infinite for none), and the shift that brings it back
    /// in through the opposite side.
    #[inline]
    pub(super) fn side_crossed(&self, a: Vec3, step: Vec3) -> (f64, Vec3) {
        let mut first = (f64::INFINITY, Vec3::ZERO);
        for axis in 0..2 {
            let (lo, d) = (self.min[axis], step[axis]);
            let (side, back) = match d {
                d if d > 0.0 => (lo + self.size[axis], -self.size[axis]),
                d if d < 0.0 => (lo, self.size[axis]),
                _ => continue,
            };
            let fraction = (side - a[axis]) / d;
            if fraction < first.0 {
                let mut wrap = Vec3::ZERO;
                wrap[axis] = back;
                first = (fraction, wrap);
            }
        }
        first
    }

    /// The shifts a piece is cast at: none, then the neighbours'.
    #[inline]
    pub(super) fn copies(&self) -> impl Iterator<Item = Vec3> + '_ {
        std::iter::once(Vec3::ZERO).chain(self.neighbours.iter().copied())
    }
}
