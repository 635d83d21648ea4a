//! Curtains: vertical planes across the wind (x = const), cut into height bands above the
//! ground, that watch what passes through them, as the lines on a drift trial's masts do.
//! They stop nothing; a path's crossings are reported with their direction.

use crate::Vec3;

/// A set of planes, each belonging to a mast, sorted along X.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Curtains {
    planes: Vec<(f64, u32)>,
    ground_z_m: f64,
    band_m: f64,
    bands: u32,
}

/// One crossing of a curtain, in one of its mast's bands.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub struct CurtainCrossing {
    pub mast: u32,
    pub band: u32,
    /// Toward +X.
    pub downwind: bool,
}

impl Curtains {
    /// Planes at `planes` (x, mast), bands of `band_m` from the ground up, `bands` of them.
    pub fn new(mut planes: Vec<(f64, u32)>, ground_z_m: f64, band_m: f64, bands: u32) -> Self {
        planes.sort_by(|a, b| a.0.total_cmp(&b.0));
        Self { planes, ground_z_m, band_m, bands }
    }

    pub fn is_empty(&self) -> bool {
        self.planes.is_empty()
    }

    /// Adds the crossings of the segment `from` -> `to` to `out`. A plane counts where the
    /// segment's X range (open below, closed above) holds it, so a path that ends a step on a
    /// plane crosses it once, and a path that touches it and turns back not at all.
    #[inline]
    pub fn cross(&self, from: Vec3, to: Vec3, out: &mut Vec<CurtainCrossing>) {
        if self.planes.is_empty() || from.x == to.x {
            return;
        }
        let (lo, hi) = if from.x < to.x { (from.x, to.x) } else { (to.x, from.x) };
        let first = self.planes.partition_point(|p| p.0 <= lo);
        for &(x, mast) in self.planes[first..].iter().take_while(|p| p.0 <= hi) {
            let f = (x - from.x) / (to.x - from.x);
            let height = from.z + f * (to.z - from.z) - self.ground_z_m;
            let band = (height / self.band_m).floor();
            if band >= 0.0 && band < self.bands as f64 {
                out.push(CurtainCrossing { mast, band: band as u32, downwind: to.x > from.x });
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_path_that_ends_on_a_plane_and_turns_back_crosses_it_not_at_all() {
        let c = Curtains::new(vec![(2.0, 0), (1.0, 1)], 0.0, 0.5, 4);
        let mut out = Vec::new();
        c.cross(Vec3::new(0.0, 0.0, 0.7), Vec3::new(1.0, 0.0, 0.7), &mut out);
        assert_eq!(out, [CurtainCrossing { mast: 1, band: 1, downwind: true }]);
        c.cross(Vec3::new(1.0, 0.0, 0.7), Vec3::new(0.5, 0.0, 0.7), &mut out);
        assert_eq!(out.len(), 2);
        assert!(!out[1].downwind);
        // Across both planes, rising out of the bands on the way: only the lower one counts.
        out.clear();
        c.cross(Vec3::new(0.0, 0.0, 0.0), Vec3::new(2.5, 0.0, 3.0), &mut out);
        assert_eq!(out, [CurtainCrossing { mast: 1, band: 2, downwind: true }]);
    }
}
