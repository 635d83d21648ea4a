//! Uneven ground for wheeled bodies: a flat base with raised-cosine bumps, sampled into a
//! heightfield. Wheels read their height off the heightfield's triangles (the surface rapier
//! collides with), and rapier gets the same heightfield as a collider. Droplets still land
//! on the flat ground plane: the bumps move the vehicle, not the deposit's surface.

use crate::Vec3;
use parry3d_f64::glamx::DQuat;
use parry3d_f64::math::Pose;
use parry3d_f64::shape::HeightField;
use parry3d_f64::utils::Array2;
use std::f64::consts::{FRAC_PI_2, PI};

/// A rectangle of terrain and its bumps.
#[derive(Clone, Debug)]
pub struct Terrain {
    pub center_m: [f64; 2],
    pub size_m: [f64; 2],
    pub cell_m: f64,
    /// The height of the flat base, m.
    pub z_m: f64,
    pub bumps: Vec<Bump>,
    heightfield: HeightField,
}

/// A raised-cosine bump: `height_m` at its centre, falling to zero over its half length
/// (along X) and half width (along Y).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bump {
    pub center_m: [f64; 2],
    pub size_m: [f64; 2],
    pub height_m: f64,
}

impl Bump {
    fn height_at(&self, x: f64, y: f64) -> f64 {
        let u = 2.0 * (x - self.center_m[0]) / self.size_m[0];
        let v = 2.0 * (y - self.center_m[1]) / self.size_m[1];
        if u.abs() >= 1.0 || v.abs() >= 1.0 {
            return 0.0;
        }
        self.height_m * 0.25 * (1.0 + (PI * u).cos()) * (1.0 + (PI * v).cos())
    }
}

impl Terrain {
    /// Samples the bumps on a grid of `cell_m` over the rectangle.
    pub fn new(
        center_m: [f64; 2],
        size_m: [f64; 2],
        cell_m: f64,
        z_m: f64,
        bumps: Vec<Bump>,
    ) -> Self {
        let [nx, ny] = size_m.map(|s| (s / cell_m).ceil().max(1.0) as usize + 1);
        // Rows run along the heightfield's local z, which the pose below turns into -Y.
        let mut heights = Array2::zeros(ny, nx);
        for i in 0..ny {
            for j in 0..nx {
                let x = center_m[0] - 0.5 * size_m[0] + size_m[0] * j as f64 / (nx - 1) as f64;
                let y = center_m[1] + 0.5 * size_m[1] - size_m[1] * i as f64 / (ny - 1) as f64;
                let index = heights.flat_index(i, j);
                heights.data_mut()[index] = bumps.iter().map(|b| b.height_at(x, y)).sum();
            }
        }
        let scale = Vec3::new(size_m[0], 1.0, size_m[1]);
        let heightfield = HeightField::new(heights, scale);
        Self { center_m, size_m, cell_m, z_m, bumps, heightfield }
    }

    /// The heightfield turned from parry's Y-up frame into the world's Z-up one, on the
    /// base: its local y (height) is world Z, its local z is world -Y.
    pub fn pose(&self) -> Pose {
        let at = Vec3::new(self.center_m[0], self.center_m[1], self.z_m);
        Pose::from_parts(at, DQuat::from_rotation_x(FRAC_PI_2))
    }

    pub fn heightfield(&self) -> &HeightField {
        &self.heightfield
    }

    /// Height of the terrain above its base at (x, y), m, on the heightfield's triangles:
    /// zero off the rectangle. (Found in the cell's two triangles, not by a ray: parry's
    /// rays slip through a heightfield's vertices and edges, where wheels on a regular path
    /// often are.)
    pub fn relief_at(&self, x: f64, y: f64) -> f64 {
        let local = self.pose().inverse_transform_point(Vec3::new(x, y, self.z_m));
        let Some((i, j)) = self.heightfield.cell_at_point(local) else { return 0.0 };
        let (a, b) = self.heightfield.triangles_at(i, j);
        for t in [a, b].into_iter().flatten() {
            // Barycentric coordinates in the horizontal (x, z) plane of the heightfield.
            let [p, q, r] = [t.a, t.b, t.c].map(|v| (v.x, v.z));
            let det = (q.0 - p.0) * (r.1 - p.1) - (r.0 - p.0) * (q.1 - p.1);
            if det == 0.0 {
                continue;
            }
            let u = ((local.x - p.0) * (r.1 - p.1) - (r.0 - p.0) * (local.z - p.1)) / det;
            let v = ((q.0 - p.0) * (local.z - p.1) - (local.x - p.0) * (q.1 - p.1)) / det;
            const SLACK: f64 = 1e-12;
            if u >= -SLACK && v >= -SLACK && u + v <= 1.0 + SLACK {
                return t.a.y + u * (t.b.y - t.a.y) + v * (t.c.y - t.a.y);
            }
        }
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_heightfield_has_the_bump_where_the_scene_puts_it() {
        let bump = Bump { center_m: [3.0, 0.9], size_m: [0.6, 0.6], height_m: 0.1 };
        let t = Terrain::new([5.0, 0.0], [20.0, 6.0], 0.02, 0.0, vec![bump]);
        assert!((t.relief_at(3.0, 0.9) - 0.1).abs() < 1e-3, "{}", t.relief_at(3.0, 0.9));
        assert!(t.relief_at(3.0, -0.9).abs() < 1e-12);
        assert!(t.relief_at(5.0, 0.9).abs() < 1e-12);
        assert_eq!(t.relief_at(50.0, 0.0), 0.0);
    }
}
