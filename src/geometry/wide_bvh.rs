//! The BVH segments are cast through: obvhs's compressed 8-wide BVH (CWBVH, Ylitie et al.
//! 2017) in f32, over f64 triangles. A wide f32 node tests eight boxes at once and takes 80
//! bytes; parry's f64 BVH tests two and takes 112 (BENCHMARKS.md has both on the same
//! segments). The f32 boxes are the triangles' grown by 10 um plus 2^-20 of their
//! coordinates and rounded outward, so the f32 ray (origin and direction rounded to 2^-24)
//! enters every box the f64 segment does; the caller's f64 test decides each candidate, and
//! the traversal is told a hit's parameter rounded up, so it never prunes a nearer one.
//! obvhs treats a direction component under f32's epsilon as that epsilon, which keeps a box
//! the segment runs inside by more than 1.2e-7 m: the 10 um covers it.
//!
//! The traversal is obvhs's (its `traverse!`, in its order); the node test is ours
//! ([`node_hits`]). obvhs's starts every ray at 1e-4 of its length, so a segment starting
//! within that of a surface (less the boxes' 10 um) passed through it: on a long step (a
//! settled droplet's at `max_step_s`) that is tens of micrometres. Ours starts at the
//! segment's start.

use crate::Vec3;
use glam::{UVec2, Vec3A};
use obvhs::aabb::Aabb;
use obvhs::cwbvh::CwBvh;
use obvhs::cwbvh::builder::build_cwbvh;
use obvhs::cwbvh::node::CwBvhNode;
use obvhs::ray::Ray;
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
        let mut ray = Ray::new(f32s(from), direction, 0.0, (best as f32).next_up());
        let mut nearest: Option<(u32, f64)> = None;
        let mut state = bvh.new_traversal(ray.direction);
        let mut node;
        obvhs::traverse!(bvh, node, state, node_hits(node, &ray, state.oct_inv4), {
            let primitive = bvh.primitive_indices[state.primitive_id as usize];
            let bound = nearest.map_or(best, |(_, f)| f);
            if let Some(f) = hit(primitive, bound).filter(|&f| f < bound) {
                nearest = Some((primitive, f));
                ray.tmax = ray.tmax.min((f as f32).next_up());
            }
        });
        nearest
    }
}

/// The node's hit mask for `ray` from its start (t = 0) to `ray.tmax`: the children whose
/// boxes it meets, as obvhs's traversal reads them.
#[inline(always)]
fn node_hits(node: &CwBvhNode, ray: &Ray, oct_inv4: u32) -> u32 {
    let mut met = children_met(node, ray);
    // Each child met sets its bits at its place: an internal node's by the ray's octant, a
    // leaf's by its primitives.
    let (child_bits, bit_index) = node.get_child_and_index_bits(oct_inv4);
    let byte = |x: u64, j: u32| ((x >> (8 * j)) as u32) & 0xff;
    let mut mask = 0;
    while met != 0 {
        let j = met.trailing_zeros();
        mask |= byte(child_bits, j) << byte(bit_index, j);
        met &= met - 1;
    }
    mask
}

/// The children's planes the ray enters and leaves them by, per axis (x, y, z): the lower
/// and upper ones, swapped where the ray runs backward.
#[inline(always)]
fn planes<'n>(node: &'n CwBvhNode, ray: &Ray) -> [(&'n [u8; 8], &'n [u8; 8]); 3] {
    let order =
        |backward: bool, lower, upper| if backward { (upper, lower) } else { (lower, upper) };
    [
        order(ray.direction.x < 0.0, &node.child_min_x, &node.child_max_x),
        order(ray.direction.y < 0.0, &node.child_min_y, &node.child_max_y),
        order(ray.direction.z < 0.0, &node.child_min_z, &node.child_max_z),
    ]
}

/// Bit j for child j, if the ray meets its box between 0 and `ray.tmax`. In SSE2: the eight
/// bytes of a plane widen to f32 in four instructions (obvhs converts them one by one).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn children_met(node: &CwBvhNode, ray: &Ray) -> u32 {
    use safe_arch::{
        add_m128, cmp_le_mask_m128, convert_to_m128_from_i32_m128i, m128, max_m128, min_m128,
        move_mask_m128, mul_m128, set_i64_m128i_s, set_splat_m128, unpack_high_i16_m128i,
        unpack_low_i8_m128i, unpack_low_i16_m128i, zeroed_m128i,
    };
    let scale = node.compute_extent() * ray.inv_direction;
    let shift = (Vec3A::from(node.p) - ray.origin) * ray.inv_direction;
    // The ray's parameters at eight children's planes, lanes in child order.
    let at = |planes: &[u8; 8], axis: usize| -> [m128; 2] {
        let zero = zeroed_m128i();
        let words = unpack_low_i8_m128i(set_i64_m128i_s(i64::from_le_bytes(*planes)), zero);
        let (s, o) = (set_splat_m128(scale[axis]), set_splat_m128(shift[axis]));
        [unpack_low_i16_m128i(words, zero), unpack_high_i16_m128i(words, zero)]
            .map(|q| add_m128(mul_m128(convert_to_m128_from_i32_m128i(q), s), o))
    };
    let [(enter_x, leave_x), (enter_y, leave_y), (enter_z, leave_z)] = planes(node, ray);
    let (enter_x, enter_y, enter_z) = (at(enter_x, 0), at(enter_y, 1), at(enter_z, 2));
    let (leave_x, leave_y, leave_z) = (at(leave_x, 0), at(leave_y, 1), at(leave_z, 2));
    let mut met = 0;
    for g in 0..2 {
        let enter = max_m128(enter_x[g], max_m128(enter_y[g], enter_z[g]));
        let leave = min_m128(leave_x[g], min_m128(leave_y[g], leave_z[g]));
        let enter = max_m128(enter, set_splat_m128(0.0));
        let leave = min_m128(leave, set_splat_m128(ray.tmax));
        met |= move_mask_m128(cmp_le_mask_m128(enter, leave)) << (4 * g);
    }
    met as u32
}

/// [`children_met`] on other CPUs, a child at a time.
#[cfg(not(target_arch = "x86_64"))]
#[inline(always)]
fn children_met(node: &CwBvhNode, ray: &Ray) -> u32 {
    let scale = node.compute_extent() * ray.inv_direction;
    let shift = (Vec3A::from(node.p) - ray.origin) * ray.inv_direction;
    let sides = planes(node, ray);
    let mut met = 0;
    for child in 0..8 {
        let (mut enter, mut leave) = (0.0f32, ray.tmax);
        for (axis, (near, far)) in sides.iter().enumerate() {
            let t = |q: u8| q as f32 * scale[axis] + shift[axis];
            (enter, leave) = (enter.max(t(near[child])), leave.min(t(far[child])));
        }
        met |= u32::from(enter <= leave) << child;
    }
    met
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
