//! An instanced canopy: plants that share their model's mesh, as ray tracers instance
//! objects. Each model keeps one mesh and BVH in its own frame; a BVH over the plants'
//! boxes finds the plants a segment passes, and the segment is moved into each one's model
//! frame (the plant's turn, scale and shift undone). A segment's fraction is the same in
//! both frames, so a hit needs nothing moved back but its normal. Memory grows with the
//! models, not the plants.
//!
//! Triangles are numbered as the merged canopy would number them, plant after plant and
//! organ after organ, so that organs, droplets.csv and reports read the same either way.

use super::mesh::Mesh;
use super::wide_bvh::WideBvh;
use super::{Canopy, Organ, PlacedPlant};
use crate::Vec3;
use parry3d_f64::bounding_volume::Aabb as BoxAabb;
use parry3d_f64::partitioning::{Bvh, BvhBuildStrategy};
use std::ops::Range;

/// A model's mesh in its own frame and what each of its triangles is.
struct ModelMesh {
    /// The model's name without its file's extension.
    name: String,
    mesh: Mesh,
    /// Each triangle's organ, numbered within the model.
    organ: Vec<u32>,
    /// Each organ's name, in that numbering.
    organ_names: Vec<std::sync::Arc<str>>,
    area_m2: Vec<f64>,
    front_up: Vec<bool>,
    /// Per organ: its triangles, area and lowest and highest z, in the model's frame.
    organs: Vec<(Range<u32>, f64, [f64; 2])>,
    /// The first of its triangles' film books, counted from the canopy's first.
    first_film: u32,
}

/// A plant: where its model's frame is, and where its triangles and organs start in the
/// world's numbering.
struct Instance {
    model: u32,
    position: Vec3,
    cos: f64,
    sin: f64,
    scale: f64,
    inverse_scale: f64,
    first_triangle: u32,
    first_organ: u32,
}

impl Instance {
    #[inline(always)]
    fn to_model(&self, from: Vec3, step: Vec3) -> (Vec3, Vec3) {
        let unturn = |v: Vec3| {
            Vec3::new(self.cos * v.x + self.sin * v.y, self.cos * v.y - self.sin * v.x, v.z)
        };
        let inverse = self.inverse_scale;
        (unturn(from - self.position) * inverse, unturn(step) * inverse)
    }

    /// A model vector turned as the plant is (directions: not scaled).
    #[inline]
    fn turn(&self, v: Vec3) -> Vec3 {
        Vec3::new(self.cos * v.x - self.sin * v.y, self.sin * v.x + self.cos * v.y, v.z)
    }

    fn place(&self, p: Vec3) -> Vec3 {
        self.position + self.turn(p) * self.scale
    }
}

/// A triangle of an instanced canopy, as the world numbers it: its plant and its model
/// triangle.
#[derive(Clone, Copy)]
struct Local<'a> {
    plant: &'a Instance,
    model: &'a ModelMesh,
    triangle: u32,
}

pub(super) struct Instances {
    models: Vec<ModelMesh>,
    plants: Vec<Instance>,
    /// Over the plants' boxes in the world, loosened as a mesh's are: the wide one for
    /// segments, parry's for balls.
    wide: WideBvh,
    bvh: Bvh,
    bounds: BoxAabb,
    first_triangle: u32,
    triangle_count: u32,
    film_count: u32,
}

impl Instances {
    /// The canopy's plants, their triangles numbered from `first_triangle` and their organs
    /// from zero (until [`Instances::number_organs_from`]).
    pub(super) fn new(canopy: &Canopy, first_triangle: u32) -> Self {
        let mut first_film = 0;
        let models: Vec<ModelMesh> = canopy
            .models
            .iter()
            .zip(canopy.organ_names())
            .map(|(m, organ_names)| {
                let (mut vertices, mut indices) = (Vec::new(), Vec::new());
                let (mut organ, mut organs) = (Vec::new(), Vec::new());
                for (k, o) in m.organs.iter().enumerate() {
                    let (offset, start) = (vertices.len() as u32, indices.len() as u32);
                    vertices.extend_from_slice(&o.vertices);
                    indices.extend(o.triangles.iter().map(|t| t.map(|i| i + offset)));
                    organ.resize(indices.len(), k as u32);
                    let area = o.triangles.iter().map(|t| {
                        let [a, b, c] = t.map(|i| o.vertices[i as usize]);
                        0.5 * (b - a).cross(c - a).length()
                    });
                    let z = o
                        .vertices
                        .iter()
                        .fold([f64::INFINITY, f64::NEG_INFINITY], |[lo, hi], v| {
                            [lo.min(v.z), hi.max(v.z)]
                        });
                    organs.push((start..indices.len() as u32, area.sum(), z));
                }
                let normals: Vec<Vec3> = indices
                    .iter()
                    .map(|t: &[u32; 3]| {
                        let [a, b, c] = t.map(|i| vertices[i as usize]);
                        (b - a).cross(c - a)
                    })
                    .collect();
                let stem = std::path::Path::new(&m.name).file_stem();
                let model = ModelMesh {
                    name: stem.map_or(m.name.clone(), |s| s.to_string_lossy().into_owned()),
                    organ,
                    organ_names,
                    area_m2: normals.iter().map(|n| 0.5 * n.length()).collect(),
                    front_up: normals.iter().map(|n| n.z >= 0.0).collect(),
                    organs,
                    first_film,
                    mesh: Mesh::new(vertices, indices),
                };
                first_film += model.mesh.triangle_count() as u32;
                model
            })
            .collect();
        let (mut triangle, mut organ) = (first_triangle, 0);
        let plants: Vec<Instance> = canopy
            .plants
            .iter()
            .map(|p: &PlacedPlant| {
                let model = &models[p.model];
                let plant = Instance {
                    model: p.model as u32,
                    position: p.position,
                    cos: p.yaw_rad.cos(),
                    sin: p.yaw_rad.sin(),
                    scale: p.scale,
                    inverse_scale: 1.0 / p.scale,
                    first_triangle: triangle,
                    first_organ: organ,
                };
                triangle += model.mesh.triangle_count() as u32;
                organ += model.organs.len() as u32;
                plant
            })
            .collect();
        let boxes: Vec<BoxAabb> = canopy
            .plants
            .iter()
            .map(|p| {
                let b = canopy.plant_bounds(p);
                let margin = super::mesh::BOX_SLACK
                    * (b.min.abs().max(b.max.abs()).max_element() + b.size().max_element());
                BoxAabb::new(b.min - Vec3::splat(margin), b.max + Vec3::splat(margin))
            })
            .collect();
        let bounds = boxes.iter().fold(BoxAabb::new_invalid(), |all, b| {
            use parry3d_f64::bounding_volume::BoundingVolume;
            all.merged(b)
        });
        Self {
            wide: WideBvh::new(boxes.iter().map(|b| [b.mins, b.maxs])),
            bvh: Bvh::from_leaves(BvhBuildStrategy::default(), &boxes),
            bounds,
            models,
            plants,
            first_triangle,
            triangle_count: triangle - first_triangle,
            film_count: first_film,
        }
    }

    /// Every plant's organs, in the world's numbering of triangles, named as `canopy` (the
    /// one they were built from) names them.
    pub(super) fn organs<'c>(&'c self, canopy: &'c Canopy) -> impl Iterator<Item = Organ> + 'c {
        self.plants.iter().zip(&canopy.plants).flat_map(move |(plant, placed)| {
            let name: std::sync::Arc<str> = placed.name.as_str().into();
            let model = &self.models[plant.model as usize];
            let first = plant.first_triangle;
            model.organs.iter().zip(&model.organ_names).map(move |((range, _, _), organ)| Organ {
                plant: name.clone(),
                name: organ.clone(),
                triangles: first + range.start..first + range.end,
            })
        })
    }

    /// Numbers the organs from `first` on.
    pub(super) fn number_organs_from(&mut self, first: u32) {
        for p in &mut self.plants {
            p.first_organ += first;
        }
    }

    /// The box around its plants, if it has any.
    pub(super) fn bounds(&self) -> Option<super::Aabb> {
        let b = &self.bounds;
        b.mins.cmple(b.maxs).all().then_some(super::Aabb { min: b.mins, max: b.maxs })
    }

    pub(super) fn triangles(&self) -> Range<u32> {
        self.first_triangle..self.first_triangle + self.triangle_count
    }

    /// Film books: one per model triangle.
    pub(super) fn film_count(&self) -> u32 {
        self.film_count
    }

    /// The plant and model triangle of a triangle in the world's numbering.
    #[inline]
    fn local(&self, triangle: u32) -> Local<'_> {
        let p = self.plants.partition_point(|p| p.first_triangle <= triangle) - 1;
        let plant = &self.plants[p];
        let model = &self.models[plant.model as usize];
        Local { plant, model, triangle: triangle - plant.first_triangle }
    }

    /// The organ, in the world's numbering.
    #[inline]
    pub(super) fn organ_of(&self, triangle: u32) -> u32 {
        let l = self.local(triangle);
        l.plant.first_organ + l.model.organ[l.triangle as usize]
    }

    /// The film book, counted from the canopy's first: the model triangle's.
    #[inline]
    pub(super) fn film_of(&self, triangle: u32) -> u32 {
        let l = self.local(triangle);
        l.model.first_film + l.triangle
    }

    pub(super) fn area_m2(&self, triangle: u32) -> f64 {
        let l = self.local(triangle);
        l.plant.scale * l.plant.scale * l.model.area_m2[l.triangle as usize]
    }

    /// Whether its front face looks up: as in the model, since plants turn only about the
    /// vertical.
    pub(super) fn front_up(&self, triangle: u32) -> bool {
        let l = self.local(triangle);
        l.model.front_up[l.triangle as usize]
    }

    /// Corner positions in the world.
    pub(super) fn triangle(&self, triangle: u32) -> [Vec3; 3] {
        let l = self.local(triangle);
        l.model.mesh.triangle(l.triangle).map(|v| l.plant.place(v))
    }

    /// The front normal (not unit) in the world.
    #[inline]
    pub(super) fn front_normal(&self, triangle: u32) -> Vec3 {
        let l = self.local(triangle);
        let [a, b, c] = l.model.mesh.triangle(l.triangle);
        l.plant.turn((b - a).cross(c - a))
    }

    /// An organ's area and its lowest and highest z in the world, for organ `k` counted from
    /// the plant's first: what a report needs without its triangles' films.
    pub(super) fn organ_extent(&self, plant_organ: u32) -> (f64, [f64; 2]) {
        let p = self.plants.partition_point(|p| p.first_organ <= plant_organ) - 1;
        let plant = &self.plants[p];
        let (_, area, [lo, hi]) =
            &self.models[plant.model as usize].organs[(plant_organ - plant.first_organ) as usize];
        let s = plant.scale;
        (s * s * area, [plant.position.z + s * lo, plant.position.z + s * hi])
    }

    /// Per model: its name, its triangles in its own frame, each one's organ (numbered within
    /// the model) and the organs' names, area and film book (counted from the canopy's first), and the summed
    /// square of its plants' scales (the model triangle's area over all its plants is its
    /// own times that).
    pub(super) fn model_films(&self) -> Vec<ModelFilm> {
        self.models
            .iter()
            .enumerate()
            .map(|(m, model)| ModelFilm {
                name: model.name.clone(),
                triangles: (0..model.mesh.triangle_count() as u32)
                    .map(|t| model.mesh.triangle(t))
                    .collect(),
                organ: model.organ.clone(),
                organ_names: model.organ_names.clone(),
                area_m2: model.area_m2.clone(),
                first_film: model.first_film,
                plants_scale2: self
                    .plants
                    .iter()
                    .filter(|p| p.model as usize == m)
                    .map(|p| p.scale * p.scale)
                    .sum(),
            })
            .collect()
    }

    /// The nearest triangle the segment `from -> from + step` crosses before `best`, with
    /// the fraction, as [`Mesh::cast_segment`].
    #[inline]
    pub(super) fn cast_segment(&self, from: Vec3, step: Vec3, best: f64) -> Option<(u32, f64)> {
        if !self.may_meet(from, step, best, 0.0) {
            return None;
        }
        let mut met = 0;
        // The model's cast only answers a hit nearer than `nearest`, which the BVH then
        // keeps: the last answer is the nearest.
        let (_, fraction) = self.wide.cast(from, step, best, |p, nearest| {
            let plant = &self.plants[p as usize];
            let (from, step) = plant.to_model(from, step);
            let mesh = &self.models[plant.model as usize].mesh;
            let (t, fraction) = mesh.cast_segment_into(from, step, nearest)?;
            met = plant.first_triangle + t;
            Some(fraction)
        })?;
        Some((met, fraction))
    }

    /// As [`Mesh::cast_ball`]: the plants whose boxes the swept ball reaches, each with the
    /// ball in its model's frame.
    pub(super) fn cast_ball(
        &self,
        from: Vec3,
        step: Vec3,
        radius: f64,
        best: f64,
    ) -> Option<(u32, f64)> {
        if !self.may_meet(from, step, best, radius) {
            return None;
        }
        let mut nearest: Option<(u32, f64)> = None;
        for p in self.bvh.intersect_aabb(&super::mesh::swept_box(from, step, radius)) {
            let plant = &self.plants[p as usize];
            let (local_from, local_step) = plant.to_model(from, step);
            let mesh = &self.models[plant.model as usize].mesh;
            let bound = nearest.map_or(best, |(_, f)| f);
            if let Some((t, f)) =
                mesh.cast_ball(local_from, local_step, radius / plant.scale, bound)
                && nearest.is_none_or(|(_, g)| f < g)
            {
                nearest = Some((plant.first_triangle + t, f));
            }
        }
        nearest
    }

    /// Whether the segment, grown by `reach`, comes near any plant before `best`.
    #[inline(always)]
    fn may_meet(&self, from: Vec3, step: Vec3, best: f64, reach: f64) -> bool {
        let start = from - step * super::ray_triangle::START_SLACK;
        let to = from + step * best.min(1.0);
        let reach = Vec3::splat(reach);
        !((start.min(to) - reach).cmpgt(self.bounds.maxs).any()
            || (start.max(to) + reach).cmplt(self.bounds.mins).any())
    }
}

/// What the report needs of one model of an instanced canopy to write its film.
pub struct ModelFilm {
    pub name: String,
    pub triangles: Vec<[Vec3; 3]>,
    pub organ: Vec<u32>,
    pub organ_names: Vec<std::sync::Arc<str>>,
    pub area_m2: Vec<f64>,
    pub first_film: u32,
    pub plants_scale2: f64,
}
