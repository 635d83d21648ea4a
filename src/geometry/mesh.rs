//! A triangle mesh with its BVHs, and the two casts the world asks of it: a segment
//! (watertight, through the wide BVH of `wide_bvh.rs`) and a ball swept along a segment
//! (through parry's BVH, built when a ball is first cast).

use super::ray_triangle::{START_SLACK, ShearedRay};
use super::wide_bvh::WideBvh;
use crate::Vec3;
use parry3d_f64::bounding_volume::{Aabb as BoxAabb, BoundingVolume};
use parry3d_f64::partitioning::{Bvh, BvhBuildStrategy};
use std::sync::OnceLock;

pub(super) struct Mesh {
    vertices: Vec<Vec3>,
    indices: Vec<[u32; 3]>,
    /// Over the triangles, for segments.
    wide: WideBvh,
    /// parry's, over the triangles' boxes loosened so that a ball through a triangle's edge
    /// or corner on the box's face is never culled by round-off; only for balls.
    ball_bvh: OnceLock<Bvh>,
    /// The union of those boxes (inverted when there are none).
    bounds: BoxAabb,
}

/// The box a ball of `radius` sweeps along `from -> from + step`.
pub(super) fn swept_box(from: Vec3, step: Vec3, radius: f64) -> BoxAabb {
    let (to, reach) = (from + step, Vec3::splat(radius));
    BoxAabb::new(from.min(to) - reach, from.max(to) + reach)
}

/// Relative loosening of the triangles' boxes: far above round-off (1e-16), far below any
/// triangle (a millimetre at 1 000 km from the origin).
pub(super) const BOX_SLACK: f64 = 1e-9;

impl Mesh {
    pub(super) fn new(vertices: Vec<Vec3>, indices: Vec<[u32; 3]>) -> Self {
        let mut mesh = Self {
            wide: WideBvh::new(std::iter::empty()),
            ball_bvh: OnceLock::new(),
            bounds: BoxAabb::new_invalid(),
            vertices,
            indices,
        };
        let boxes: Vec<BoxAabb> = mesh.loosened_boxes().collect();
        mesh.bounds = boxes.iter().fold(BoxAabb::new_invalid(), |all, b| all.merged(b));
        mesh.wide = WideBvh::new(boxes.iter().map(|b| [b.mins, b.maxs]));
        mesh
    }

    /// Each triangle's box, loosened by round-off's far upper bound.
    fn loosened_boxes(&self) -> impl Iterator<Item = BoxAabb> + '_ {
        self.indices.iter().map(|t: &[u32; 3]| {
            let [a, b, c] = t.map(|i| self.vertices[i as usize]);
            let (lo, hi) = (a.min(b).min(c), a.max(b).max(c));
            let margin =
                BOX_SLACK * (lo.abs().max(hi.abs()).max_element() + (hi - lo).max_element());
            BoxAabb::new(lo - Vec3::splat(margin), hi + Vec3::splat(margin))
        })
    }

    pub(super) fn triangle_count(&self) -> usize {
        self.indices.len()
    }

    /// The box around its triangles, if it has any.
    pub(super) fn bounds(&self) -> Option<super::Aabb> {
        let b = &self.bounds;
        b.mins.cmple(b.maxs).all().then_some(super::Aabb { min: b.mins, max: b.maxs })
    }

    /// Corner positions of a triangle.
    #[inline]
    pub(super) fn triangle(&self, triangle: u32) -> [Vec3; 3] {
        self.indices[triangle as usize].map(|i| self.vertices[i as usize])
    }

    /// The nearest triangle the segment `from -> from + step` crosses before `best` (a
    /// fraction of the step), with the fraction.
    #[inline(always)]
    pub(super) fn cast_segment(&self, from: Vec3, step: Vec3, best: f64) -> Option<(u32, f64)> {
        // Most steps of a flight pass nowhere near the mesh (above a canopy, say): a box
        // test settles them before the ray's set-up and the BVH's first node.
        // From as far behind the start as the triangle test still counts a hit.
        let (start, to) = (from - step * START_SLACK, from + step * best.min(1.0));
        if start.min(to).cmpgt(self.bounds.maxs).any()
            || start.max(to).cmplt(self.bounds.mins).any()
        {
            return None;
        }
        self.cast_segment_into(from, step, best)
    }

    /// As [`Mesh::cast_segment`], for a segment known to reach the mesh's box (an instanced
    /// plant's, whose box the plants' BVH has tested).
    #[inline(always)]
    pub(super) fn cast_segment_into(
        &self,
        from: Vec3,
        step: Vec3,
        best: f64,
    ) -> Option<(u32, f64)> {
        // The BVH proposes candidates; the watertight test decides.
        let sheared = ShearedRay::new(from, step);
        self.wide.cast(from, step, best, |t, nearest| {
            let [a, b, c] = self.triangle(t);
            sheared.hit(a, b, c, nearest)
        })
    }

    /// As [`Mesh::cast_segment`], for a ball of `radius` swept along the segment: the
    /// triangle is met where the ball first touches it.
    pub(super) fn cast_ball(
        &self,
        from: Vec3,
        step: Vec3,
        radius: f64,
        best: f64,
    ) -> Option<(u32, f64)> {
        use parry3d_f64::math::Pose;
        use parry3d_f64::query::{ShapeCastOptions, cast_shapes};
        use parry3d_f64::shape::{Ball, Triangle};
        let swept = swept_box(from, step, radius);
        let ball = Ball::new(radius);
        let start = Pose::from_translation(from);
        let options = ShapeCastOptions::with_max_time_of_impact(best);
        let mut nearest: Option<(u32, f64)> = None;
        let bvh = self.ball_bvh.get_or_init(|| {
            let boxes: Vec<BoxAabb> = self.loosened_boxes().collect();
            Bvh::from_leaves(BvhBuildStrategy::default(), &boxes)
        });
        for t in bvh.intersect_aabb(&swept) {
            let [a, b, c] = self.triangle(t);
            let hit = cast_shapes(
                &start,
                step,
                &ball,
                &Pose::IDENTITY,
                Vec3::ZERO,
                &Triangle::new(a, b, c),
                options,
            );
            if let Ok(Some(hit)) = hit
                && nearest.is_none_or(|(_, f)| hit.time_of_impact < f)
            {
                nearest = Some((t, hit.time_of_impact));
            }
        }
        nearest
    }
}
