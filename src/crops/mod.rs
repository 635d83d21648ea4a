//! Procedural crop plants written by the project: a cereal (wheat-like) and a broad-leaf
//! rosette (sugar-beet-like), each organ a named group, at a chosen growth stage (BBCH).
//! The dimensions used are documented on each generator and in README.md.

mod beet;
mod wheat;

use crate::Vec3;
use crate::geometry::{ModelOrgan, PlantModel};

/// The crops the generator knows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Crop {
    Wheat,
    SugarBeet,
}

/// Builds one plant at growth stage `bbch`, its base at the origin, Z up, in metres. `seed`
/// varies the plant's details (angles, lengths) within the stage's ranges.
pub fn generate(crop: Crop, bbch: u32, seed: u64) -> Result<PlantModel, String> {
    let organs = match crop {
        Crop::Wheat => wheat::plant(bbch, seed)?,
        Crop::SugarBeet => beet::plant(bbch, seed)?,
    };
    Ok(PlantModel::new(format!("{crop:?} at BBCH {bbch}"), organs))
}

/// A surface swept along a centre line: cross-sections of `across` points (from one edge to
/// the other) at each of the line's stations, joined by two triangles per quad.
fn sweep(name: String, sections: &[Vec<Vec3>]) -> ModelOrgan {
    let across = sections[0].len();
    let vertices: Vec<Vec3> = sections.iter().flatten().copied().collect();
    let mut triangles = Vec::new();
    for i in 0..sections.len() - 1 {
        for j in 0..across - 1 {
            let (a, b) = ((i * across + j) as u32, (i * across + j + 1) as u32);
            let (c, d) = (a + across as u32, b + across as u32);
            // Skip the collapsed quads at a pointed tip.
            if vertices[c as usize] != vertices[d as usize] {
                triangles.push([a, b, d]);
            }
            triangles.push([a, d, c]);
        }
    }
    triangles.retain(|t| {
        let [p, q, r] = t.map(|i| vertices[i as usize]);
        (q - p).cross(r - p).length_squared() > 0.0
    });
    ModelOrgan { name, vertices, triangles }
}

/// A unit vector at azimuth `phi` (from +X) and elevation `theta` (above horizontal).
fn direction(phi: f64, theta: f64) -> Vec3 {
    Vec3::new(theta.cos() * phi.cos(), theta.cos() * phi.sin(), theta.sin())
}
