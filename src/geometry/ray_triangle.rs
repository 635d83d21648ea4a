//! A watertight ray-triangle test (Woop, Benthin and Wald, JCGT 2013).
//!
//! parry's own test is not watertight (parry issue #444): rays through a shared edge or
//! vertex can slip between the triangles. Here each vertex is sheared into the ray's frame
//! once, and each edge function is computed from its two vertices alone, so the two
//! triangles that share an edge see it with exactly opposite signs: a ray on the edge hits
//! at least one of them, and the nearest hit is kept once.

use crate::Vec3;

/// How far behind its origin (in units of the ray's direction) a hit still counts, as a hit
/// at the origin: a droplet born on a surface, or ending a step on one, is caught even when
/// round-off puts its start a hair past the plane. Consecutive steps share their end points,
/// so this also closes the seam between them.
pub(super) const START_SLACK: f64 = 1e-9;

/// The ray's shear, computed once per ray.
#[derive(Clone, Copy, Debug)]
pub struct ShearedRay {
    origin: Vec3,
    axes: [usize; 3],
    shear: Vec3,
}

impl ShearedRay {
    /// `direction` must not be zero.
    pub fn new(origin: Vec3, direction: Vec3) -> Self {
        let d = direction.to_array();
        let kz = if d[0].abs() > d[1].abs() {
            if d[0].abs() > d[2].abs() { 0 } else { 2 }
        } else if d[1].abs() > d[2].abs() {
            1
        } else {
            2
        };
        let (mut kx, mut ky) = ((kz + 1) % 3, (kz + 2) % 3);
        if d[kz] < 0.0 {
            std::mem::swap(&mut kx, &mut ky);
        }
        let shear = Vec3::new(d[kx] / d[kz], d[ky] / d[kz], 1.0 / d[kz]);
        Self { origin, axes: [kx, ky, kz], shear }
    }

    /// The ray parameter of the hit with triangle (a, b, c), if the ray meets it with
    /// 0 <= t <= t_max; points on edges and vertices count as inside.
    #[inline]
    pub fn hit(&self, a: Vec3, b: Vec3, c: Vec3, t_max: f64) -> Option<f64> {
        let [kx, ky, kz] = self.axes;
        let s = self.shear;
        let local = |p: Vec3| {
            let q = (p - self.origin).to_array();
            (q[kx] - s.x * q[kz], q[ky] - s.y * q[kz], s.z * q[kz])
        };
        let (a, b, c) = (local(a), local(b), local(c));
        let u = c.0 * b.1 - c.1 * b.0;
        let v = a.0 * c.1 - a.1 * c.0;
        let w = b.0 * a.1 - b.1 * a.0;
        if (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0) {
            return None;
        }
        let det = u + v + w;
        if det == 0.0 {
            return None;
        }
        let t = (u * a.2 + v * b.2 + w * c.2) / det;
        (t >= -START_SLACK && t <= t_max).then_some(t.max(0.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hits_inside_misses_outside_and_gives_the_parameter() {
        let (a, b, c) = (Vec3::ZERO, Vec3::X, Vec3::Y);
        let down = ShearedRay::new(Vec3::new(0.2, 0.2, 1.0), Vec3::new(0.0, 0.0, -2.0));
        assert_eq!(down.hit(a, b, c, 1.0), Some(0.5));
        assert_eq!(down.hit(a, c, b, 1.0), Some(0.5), "either winding");
        let beside = ShearedRay::new(Vec3::new(0.8, 0.8, 1.0), Vec3::new(0.0, 0.0, -2.0));
        assert_eq!(beside.hit(a, b, c, 1.0), None);
        assert_eq!(down.hit(a, b, c, 0.4), None, "beyond t_max");
    }

    #[test]
    fn a_ray_through_a_shared_edge_or_vertex_hits_a_triangle_of_the_fan() {
        // A fan of triangles around the origin; rays through its vertex and each of its edges.
        let ring: Vec<Vec3> = (0..7)
            .map(|k| {
                let a = k as f64 * std::f64::consts::TAU / 7.0;
                Vec3::new(a.cos(), a.sin(), 0.1 * a.sin())
            })
            .collect();
        let tri = |k: usize| (Vec3::ZERO, ring[k], ring[(k + 1) % 7]);
        for target in std::iter::once(Vec3::ZERO).chain(ring.iter().map(|p| *p * 0.37)) {
            for dir in
                [Vec3::new(0.0, 0.0, -1.0), Vec3::new(0.3, -0.2, -1.0), Vec3::new(-0.7, 0.1, -0.4)]
            {
                let ray = ShearedRay::new(target - dir, dir);
                let hits = (0..7)
                    .filter(|&k| {
                        let (a, b, c) = tri(k);
                        ray.hit(a, b, c, 2.0).is_some()
                    })
                    .count();
                assert!(hits >= 1, "{target:?} {dir:?}");
            }
        }
    }
}
