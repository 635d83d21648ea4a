//! Triangle surfaces in world coordinates made of named organs (leaves, stems) of plants.

use super::Aabb;
use crate::Vec3;
use std::ops::Range;

/// A triangle surface whose triangles are grouped into organs.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Surface {
    pub vertices: Vec<Vec3>,
    pub triangles: Vec<[u32; 3]>,
    pub organs: Vec<Organ>,
    /// Zero-area triangles dropped from the model files it was built from (once per file).
    pub degenerate_triangles: usize,
}

/// A contiguous run of a surface's triangles that belongs to one organ of one plant.
#[derive(Clone, Debug, PartialEq)]
pub struct Organ {
    pub plant: String,
    pub name: String,
    pub triangles: Range<u32>,
}

impl Surface {
    /// Appends an organ whose `vertices` are mapped into the world by `place`.
    pub fn push_organ(
        &mut self,
        plant: &str,
        name: &str,
        vertices: &[Vec3],
        triangles: &[[u32; 3]],
        place: impl Fn(Vec3) -> Vec3,
    ) {
        let offset = self.vertices.len() as u32;
        let first = self.triangles.len() as u32;
        self.vertices.extend(vertices.iter().map(|&v| place(v)));
        self.triangles.extend(triangles.iter().map(|t| t.map(|i| i + offset)));
        let triangles = first..self.triangles.len() as u32;
        self.organs.push(Organ { plant: plant.into(), name: name.into(), triangles });
    }

    /// The box around every vertex (an empty box at the origin for no vertices).
    pub fn bounds(&self) -> Aabb {
        let first = self.vertices.first().copied().unwrap_or(Vec3::ZERO);
        let (min, max) =
            self.vertices.iter().fold((first, first), |(lo, hi), &v| (lo.min(v), hi.max(v)));
        Aabb { min, max }
    }
}

/// A plant in its own frame, organ by organ.
#[derive(Clone, Debug, PartialEq)]
pub struct PlantModel {
    pub organs: Vec<ModelOrgan>,
    /// Zero-area triangles dropped on reading: they cannot carry film.
    pub degenerate_triangles: usize,
}

#[derive(Clone, Debug, PartialEq)]
pub struct ModelOrgan {
    pub name: String,
    pub vertices: Vec<Vec3>,
    pub triangles: Vec<[u32; 3]>,
}

impl PlantModel {
    pub fn triangle_count(&self) -> usize {
        self.organs.iter().map(|o| o.triangles.len()).sum()
    }
}
