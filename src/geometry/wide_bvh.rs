//! The BVH segments are cast through: obvhs's compressed 8-wide BVH (CWBVH, Ylitie et al.
//! 2017) in f32, over f64 triangles. A wide f32 node tests eight boxes at once and takes 80
//! bytes; parry's f64 BVH tests two and takes 112 (BENCHMARKS.md has both on the same
//! segments). The f32 boxes are the triangles' grown by 10 um plus 2^-20 of their
//! coordinates and rounded outward, so the f32 ray (origin and direction rounded to 2^-24)
//! enters every box the f64 segment does; the caller's f64 test decides each candidate, and
//! the traversal is told a hit's parameter rounded up, so it never prunes a nearer one.
//! obvhs treats a direction component under f32's epsilon as that epsilon, which keeps a box
//! the segment runs inside by more than 1.2e-7 m: the 10 um covers it.

use crate::Vec3;
use glam::Vec3A;
use obvhs::aabb::Aabb;
use obvhs::cwbvh::CwBvh;
use obvhs::cwbvh::builder::build_cwbvh;
use obvhs::ray::{Ray, RayHit};
use std::time::Duration;

pub(super) struct WideBvh {
    /// None without primitives (obvhs needs one).
    bvh: Option<CwBvh>,
}

impl WideBvh {
    /// Over primitives of these f64 boxes, `[min, max]`.
    pub(super) fn new(boxes: impl Iterator<Item = [Vec3; 2]>) -> Self {
        let boxes: Vec<Aabb> = boxes.map(|[lo, hi]| outward(lo, hi)).collect();
        let params = obvhs::BvhBuildParams::medium_build();
        Self {
            bvh: (!boxes.is_empty()).then(|| build_cwbvh(&boxes, params, &mut Duration::default())),
        }
    }

    /// The primitive `hit` finds nearest along `from -> from + step` before `best` (a
    /// fraction of the step), with the fraction: `hit(primitive, nearest)` answers the
    /// primitive's fraction if it is met before `nearest`.
    #[inline(always)]
    pub(super) fn cast(
        &self,
        from: Vec3,
        step: Vec3,
        best: f64,
        mut hit: impl FnMut(u32, f64) -> Option<f64>,
    ) -> Option<(u32, f64)> {
        let bvh = self.bvh.as_ref()?;
        let f32s = |v: Vec3| Vec3A::new(v.x as f32, v.y as f32, v.z as f32);
        // obvhs takes a direction's -0.0 as negative for its inverse and as positive for its
        // octant, and then misses every box: a component rounded to zero is made +0.0.
        let direction = f32s(step) + Vec3A::ZERO;
        let ray = Ray::new(f32s(from), direction, 0.0, (best as f32).next_up());
        let mut nearest: Option<(u32, f64)> = None;
        let mut ray_hit = RayHit::none();
        bvh.ray_traverse(ray, &mut ray_hit, |_, k| {
            let primitive = bvh.primitive_indices[k];
            let bound = nearest.map_or(best, |(_, f)| f);
            match hit(primitive, bound) {
                Some(f) if f < bound => {
                    nearest = Some((primitive, f));
                    (f as f32).next_up()
                }
                _ => f32::INFINITY,
            }
        });
        nearest
    }
}

/// The f32 box around [lo, hi], grown and rounded outward.
fn outward(lo: Vec3, hi: Vec3) -> Aabb {
    let grow = |v: f64| 1e-5 + v.abs() * 2f64.powi(-20);
    let down = |v: f64| {
        let target = v - grow(v);
        let f = target as f32;
        if f as f64 > target { f.next_down() } else { f }
    };
    let up = |v: f64| {
        let target = v + grow(v);
        let f = target as f32;
        if (f as f64) < target { f.next_up() } else { f }
    };
    Aabb {
        min: Vec3A::new(down(lo.x), down(lo.y), down(lo.z)),
        max: Vec3A::new(up(hi.x), up(hi.y), up(hi.z)),
    }
}
