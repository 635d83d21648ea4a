//! Targets as one triangle mesh with its BVH (parry's, over loosened boxes) and a
//! watertight ray-triangle test, the ground plane and the domain bounds, and the
//! query the flight loop asks of them: where does a segment first cross something?
//!
//! Geometry knows nothing of droplets: it answers for segments.

mod canopy;
mod plate;
mod ray_triangle;

pub use canopy::{Canopy, ModelOrgan, Organ, PlacedPlant, PlantModel, Surface};
pub use plate::plate_cells;

use crate::Vec3;
use parry3d_f64::bounding_volume::Aabb as BoxAabb;
use parry3d_f64::partitioning::{Bvh, BvhBuildStrategy};
use parry3d_f64::query::Ray;
use ray_triangle::ShearedRay;
use std::ops::Range;
use std::sync::Arc;

/// An axis-aligned box, m.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Aabb {
    pub min: Vec3,
    pub max: Vec3,
}

impl Aabb {
    /// The box around `points`; an empty box at the origin for none.
    pub fn around(points: impl IntoIterator<Item = Vec3>) -> Self {
        let mut points = points.into_iter();
        let Some(first) = points.next() else { return Self::default() };
        points.fold(Self { min: first, max: first }, |b, p| Self {
            min: b.min.min(p),
            max: b.max.max(p),
        })
    }

    pub fn union(self, other: Self) -> Self {
        Self { min: self.min.min(other.min), max: self.max.max(other.max) }
    }

    pub fn contains(&self, p: Vec3) -> bool {
        p.cmpge(self.min).all() && p.cmple(self.max).all()
    }

    pub fn contains_box(&self, other: &Aabb) -> bool {
        self.contains(other.min) && self.contains(other.max)
    }

    pub fn size(&self) -> Vec3 {
        self.max - self.min
    }
}

/// The shape of a target, as a scene describes it.
#[derive(Clone, Debug, PartialEq)]
pub enum TargetShape {
    /// Horizontal plate, front face up; `size_m` is [along X, along Y].
    Plate { center: Vec3, size_m: [f64; 2], cell_m: f64 },
    /// Plants placed from models; their organs are the targets' organs.
    Canopy(Arc<Canopy>),
}

impl TargetShape {
    /// The box the shape occupies.
    pub fn bounds(&self) -> Aabb {
        match self {
            TargetShape::Plate { center, size_m, .. } => {
                let half = Vec3::new(0.5 * size_m[0], 0.5 * size_m[1], 0.0);
                Aabb { min: center - half, max: center + half }
            }
            TargetShape::Canopy(canopy) => canopy.bounds(),
        }
    }

    /// How many triangles the shape's mesh has, known without building it.
    pub fn triangle_count(&self) -> u64 {
        match self {
            TargetShape::Plate { size_m, cell_m, .. } => {
                let (nx, ny) = plate_cells(*size_m, *cell_m);
                2 * nx * ny
            }
            TargetShape::Canopy(canopy) => canopy.triangle_count() as u64,
        }
    }

    /// Vertices, triangles and organs (as local triangle ranges) of the shape.
    fn mesh(&self) -> Surface {
        match self {
            TargetShape::Plate { center, size_m, cell_m } => {
                let (vertices, triangles) = plate::plate_mesh(*center, *size_m, *cell_m);
                Surface { vertices, triangles, organs: Vec::new() }
            }
            TargetShape::Canopy(canopy) => canopy.surface(),
        }
    }
}

/// A named target surface.
#[derive(Clone, Debug, PartialEq)]
pub struct Target {
    pub name: String,
    pub shape: TargetShape,
}

/// The first thing a segment crosses, as the fraction of the segment travelled to it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Crossing {
    Surface { triangle: u32, fraction: f64, backface: bool },
    Ground { fraction: f64 },
    Exit { fraction: f64 },
}

/// All targets of a scene merged into one mesh (one BVH, one cast per step), with the
/// triangle-to-target map and the triangle areas the deposit books need.
pub struct Targets {
    vertices: Vec<Vec3>,
    indices: Vec<[u32; 3]>,
    /// Over the triangles' boxes, loosened so that a ray through a triangle's edge or corner
    /// on the box's face is never culled by round-off.
    bvh: Bvh,
    triangle_target: Vec<u32>,
    areas_m2: Vec<f64>,
    /// Whether each triangle's front face looks up (its normal has z >= 0).
    front_up: Vec<bool>,
    ranges: Vec<Range<u32>>,
    names: Vec<String>,
    /// Every organ of every canopy, with triangle ranges into the merged mesh.
    organs: Vec<PlacedOrgan>,
    ground_z: f64,
    domain: Aabb,
}

/// An organ in the merged mesh.
#[derive(Clone, Debug, PartialEq)]
pub struct PlacedOrgan {
    pub target: u32,
    pub organ: Organ,
}

impl Targets {
    /// Merges the targets' meshes. `ground_z` is the ground's height, or -inf without ground.
    pub fn build(targets: &[Target], ground_z: f64, domain: Aabb) -> Self {
        let (mut vertices, mut indices) = (Vec::new(), Vec::new());
        let (mut triangle_target, mut ranges, mut organs) = (Vec::new(), Vec::new(), Vec::new());
        for (t, target) in targets.iter().enumerate() {
            let mesh = target.shape.mesh();
            let offset = vertices.len() as u32;
            let first = indices.len() as u32;
            vertices.extend(mesh.vertices);
            indices.extend(mesh.triangles.iter().map(|f| f.map(|i| i + offset)));
            triangle_target.resize(indices.len(), t as u32);
            ranges.push(first..indices.len() as u32);
            organs.extend(mesh.organs.iter().map(|o| PlacedOrgan {
                target: t as u32,
                organ: Organ {
                    triangles: o.triangles.start + first..o.triangles.end + first,
                    ..o.clone()
                },
            }));
        }
        let normals: Vec<Vec3> = indices
            .iter()
            .map(|&[a, b, c]: &[u32; 3]| {
                let (a, b, c) = (vertices[a as usize], vertices[b as usize], vertices[c as usize]);
                (b - a).cross(c - a)
            })
            .collect();
        let areas_m2 = normals.iter().map(|n| 0.5 * n.length()).collect();
        let front_up = normals.iter().map(|n| n.z >= 0.0).collect();
        let boxes: Vec<BoxAabb> = indices
            .iter()
            .map(|t: &[u32; 3]| {
                let [a, b, c] = t.map(|i| vertices[i as usize]);
                let (lo, hi) = (a.min(b).min(c), a.max(b).max(c));
                let margin =
                    BOX_SLACK * (lo.abs().max(hi.abs()).max_element() + (hi - lo).max_element());
                BoxAabb::new(lo - Vec3::splat(margin), hi + Vec3::splat(margin))
            })
            .collect();
        let bvh = Bvh::from_leaves(BvhBuildStrategy::default(), &boxes);
        Self {
            vertices,
            indices,
            bvh,
            triangle_target,
            areas_m2,
            front_up,
            ranges,
            organs,
            names: targets.iter().map(|t| t.name.clone()).collect(),
            ground_z,
            domain,
        }
    }

    /// The first crossing of the segment `from -> to`: a target surface, the ground, or the
    /// domain boundary; `None` when the segment stays clear. On a tie the surface wins.
    #[inline]
    pub fn first_crossing(&self, from: Vec3, to: Vec3) -> Option<Crossing> {
        let step = to - from;
        let (bounds, best) = self.first_crossing_bounds(from, to);
        // The BVH proposes candidates; the watertight test decides.
        let ray = Ray::new(from, step);
        let sheared = ShearedRay::new(from, step);
        let hit = self.bvh.cast_ray(&ray, best, |t, nearest| {
            let [a, b, c] = self.triangle(t);
            sheared.hit(a, b, c, nearest)
        });
        hit.map(|(triangle, fraction)| self.surface(triangle, fraction, step)).or(bounds)
    }

    /// As [`Targets::first_crossing`], for a ball of `radius` swept along the segment: the
    /// surface is met where the ball first touches it (the ground and the boundary still by
    /// its centre).
    pub fn first_crossing_ball(&self, from: Vec3, to: Vec3, radius: f64) -> Option<Crossing> {
        use parry3d_f64::query::{ShapeCastOptions, cast_shapes};
        use parry3d_f64::shape::{Ball, Triangle};
        let step = to - from;
        let (bounds, best) = self.first_crossing_bounds(from, to);
        let reach = Vec3::splat(radius);
        let swept = BoxAabb::new(from.min(to) - reach, from.max(to) + reach);
        let ball = Ball::new(radius);
        let start = parry3d_f64::math::Pose::from_translation(from);
        let options = ShapeCastOptions::with_max_time_of_impact(best);
        let mut nearest: Option<(u32, f64)> = None;
        for t in self.bvh.intersect_aabb(&swept) {
            let [a, b, c] = self.triangle(t);
            let hit = cast_shapes(
                &start,
                step,
                &ball,
                &parry3d_f64::math::Pose::IDENTITY,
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
        nearest.map(|(triangle, fraction)| self.surface(triangle, fraction, step)).or(bounds)
    }

    /// A hit on `triangle` at `fraction` of `step`, on the side the step comes from.
    #[inline]
    fn surface(&self, triangle: u32, fraction: f64, step: Vec3) -> Crossing {
        let [a, b, c] = self.triangle(triangle);
        let backface = (b - a).cross(c - a).dot(step) > 0.0;
        Crossing::Surface { triangle, fraction, backface }
    }

    pub fn target_of(&self, triangle: u32) -> u32 {
        self.triangle_target[triangle as usize]
    }

    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The triangles of target `t`, as a range of triangle indices.
    pub fn triangles_of(&self, t: usize) -> Range<u32> {
        self.ranges[t].clone()
    }

    pub fn triangle_count(&self) -> usize {
        self.areas_m2.len()
    }

    pub fn area_m2(&self, triangle: u32) -> f64 {
        self.areas_m2[triangle as usize]
    }

    /// Whether a hit on the given side of a triangle lands on its upper side (the side whose
    /// outward normal points up).
    pub fn is_upper_side(&self, triangle: u32, backface: bool) -> bool {
        self.front_up[triangle as usize] != backface
    }

    /// The first of the ground and the domain boundary that the segment crosses, and the
    /// fraction of the segment a surface must be met within to come first (1 when neither
    /// is crossed).
    #[inline]
    fn first_crossing_bounds(&self, from: Vec3, to: Vec3) -> (Option<Crossing>, f64) {
        let mut first = None;
        let mut best = 1.0;
        if !self.domain.contains(to) {
            best = exit_fraction(&self.domain, from, to - from);
            first = Some(Crossing::Exit { fraction: best });
        }
        if to.z <= self.ground_z {
            let fraction = ((from.z - self.ground_z) / (from.z - to.z)).clamp(0.0, 1.0);
            if fraction <= best {
                best = fraction;
                first = Some(Crossing::Ground { fraction });
            }
        }
        (first, best)
    }

    /// Every organ of every canopy target.
    pub fn organs(&self) -> &[PlacedOrgan] {
        &self.organs
    }

    /// Corner positions of a triangle.
    #[inline]
    pub fn triangle(&self, triangle: u32) -> [Vec3; 3] {
        self.indices[triangle as usize].map(|i| self.vertices[i as usize])
    }
}

/// Relative loosening of the triangles' boxes: far above round-off (1e-16), far below any
/// triangle (a millimetre at 1 000 km from the origin).
const BOX_SLACK: f64 = 1e-9;

/// Fraction of `step` at which a segment starting inside `domain` leaves it.
fn exit_fraction(domain: &Aabb, from: Vec3, step: Vec3) -> f64 {
    let mut fraction: f64 = 1.0;
    for axis in 0..3 {
        let (p, d) = (from[axis], step[axis]);
        let bound = if d > 0.0 { domain.max[axis] } else { domain.min[axis] };
        if d != 0.0 {
            fraction = fraction.min(((bound - p) / d).max(0.0));
        }
    }
    fraction
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene() -> Targets {
        let plate = Target {
            name: "plate".into(),
            shape: TargetShape::Plate {
                center: Vec3::new(0.0, 0.0, 0.5),
                size_m: [1.0, 2.0],
                cell_m: 0.1,
            },
        };
        let domain = Aabb { min: Vec3::new(-2.0, -2.0, 0.0), max: Vec3::new(2.0, 2.0, 2.0) };
        Targets::build(&[plate], 0.0, domain)
    }

    #[test]
    fn plate_area_is_its_size_and_every_triangle_belongs_to_it() {
        let t = scene();
        let area: f64 = (0..t.triangle_count() as u32).map(|i| t.area_m2(i)).sum();
        assert!((area - 2.0).abs() < 1e-12);
        assert_eq!(t.triangles_of(0), 0..400);
        assert!((0..400).all(|i| t.target_of(i) == 0));
    }

    #[test]
    fn a_segment_through_the_plate_hits_its_front_at_the_right_fraction() {
        let t = scene();
        let c = t.first_crossing(Vec3::new(0.03, 0.01, 0.6), Vec3::new(0.03, 0.01, 0.1));
        match c {
            Some(Crossing::Surface { fraction, backface, .. }) => {
                assert!((fraction - 0.2).abs() < 1e-12);
                assert!(!backface);
            }
            other => panic!("{other:?}"),
        }
        let up = t.first_crossing(Vec3::new(0.03, 0.01, 0.4), Vec3::new(0.03, 0.01, 0.6));
        assert!(matches!(up, Some(Crossing::Surface { backface: true, .. })));
    }

    #[test]
    fn beside_the_plate_the_ground_or_the_boundary_comes_first() {
        let t = scene();
        let g = t.first_crossing(Vec3::new(1.5, 0.0, 0.2), Vec3::new(1.5, 0.0, -0.2));
        assert_eq!(g, Some(Crossing::Ground { fraction: 0.5 }));
        let e = t.first_crossing(Vec3::new(1.5, 0.0, 0.2), Vec3::new(2.5, 0.0, 0.2));
        assert_eq!(e, Some(Crossing::Exit { fraction: 0.5 }));
        assert_eq!(t.first_crossing(Vec3::new(1.5, 0.0, 0.2), Vec3::new(1.6, 0.0, 0.2)), None);
    }
}
