//! What a run will allocate, estimated from the scene before anything is built, so that a
//! run too large for the machine is refused with the figure instead of aborting later
//! ("memory allocation failed") or being killed after hours.
//!
//! The estimate adds the largest structures a run holds at once, per droplet and per
//! triangle; the sizes of the types come from the compiler, the BVH's from parry's layout.
//! Measured against peak resident memory (README, "Memory") it runs 1.3 times high for
//! droplets and 1.6 times for triangles: on the side of refusing.

use crate::Vec3;
use crate::geometry::{TargetShape, plate_cells};
use crate::scene::Scene;
use crate::spray::{Birth, Outcome, TriangleDeposit};
use std::mem::size_of;

/// One line of the estimate: what, how many, and the bytes they take.
#[derive(Clone, Debug, PartialEq)]
pub struct Need {
    pub what: &'static str,
    pub count: u64,
    pub bytes: u64,
}

/// The memory a run needs, line by line.
#[derive(Clone, Debug, PartialEq)]
pub struct Footprint {
    pub needs: Vec<Need>,
}

/// parry's BVH over f64 boxes: a wide node (two 56-byte nodes) per leaf, parent and leaf
/// indices, and the build's sorting workspace.
const BVH_BYTES_PER_TRIANGLE: u64 = 2 * 56 + 16 + 32;

impl Footprint {
    /// The estimate for one run of `scene` on `threads` threads.
    pub fn of_run(scene: &Scene, threads: usize) -> Self {
        let droplets = scene.droplets as u64;
        let triangles: u64 = scene.targets.iter().map(|t| t.shape.triangle_count()).sum();
        let vertices: u64 = scene
            .targets
            .iter()
            .map(|t| match &t.shape {
                TargetShape::Plate { size_m, cell_m, .. } => {
                    let (nx, ny) = plate_cells(*size_m, *cell_m);
                    (nx + 1) * (ny + 1)
                }
                // Built once into the canopy's surface and copied into the merged mesh.
                TargetShape::Canopy(c) => 2 * c.vertex_count() as u64,
            })
            .sum();
        // Births with the draws they are made from, outcomes, and the spectra and transverse
        // deposits of the report (a droplet is in at most two).
        let per_droplet =
            2 * size_of::<Birth>() + size_of::<Outcome>() + 3 * size_of::<(f64, f64)>();
        // The merged mesh and its boxes, areas and maps; the per-thread books (and the one
        // they merge into); the report's organ map; one target's film rows as written.
        let per_triangle = size_of::<[u32; 3]>()
            + size_of::<[Vec3; 2]>()
            + 2 * size_of::<f64>()
            + size_of::<u32>()
            + (threads + 2) * size_of::<TriangleDeposit>()
            + size_of::<u32>()
            + size_of::<[Vec3; 3]>()
            + 15 * size_of::<f64>();
        let gutters = scene
            .transverse
            .as_ref()
            .map_or(0, |t| (t.size_m[1] / t.gutter_width_m).ceil() as u64 + 1);
        Self {
            needs: vec![
                Need { what: "droplets", count: droplets, bytes: droplets * per_droplet as u64 },
                Need {
                    what: "triangles",
                    count: triangles,
                    bytes: triangles * (per_triangle as u64 + BVH_BYTES_PER_TRIANGLE),
                },
                Need {
                    what: "vertices",
                    count: vertices,
                    bytes: vertices * size_of::<Vec3>() as u64,
                },
                Need { what: "gutters", count: gutters, bytes: gutters * 4 * 8 },
            ],
        }
    }

    /// Several runs held at once (a study keeps its reference beside the run it compares).
    pub fn together(runs: impl IntoIterator<Item = Footprint>) -> Self {
        let mut needs: Vec<Need> = Vec::new();
        for run in runs {
            for n in run.needs {
                match needs.iter_mut().find(|m| m.what == n.what) {
                    Some(m) => {
                        m.count += n.count;
                        m.bytes += n.bytes;
                    }
                    None => needs.push(n),
                }
            }
        }
        Self { needs }
    }

    pub fn total_bytes(&self) -> u64 {
        self.needs.iter().map(|n| n.bytes).sum()
    }

    /// Refuses a footprint larger than `limit_bytes`, with the figures.
    pub fn check(&self, limit_bytes: u64) -> Result<(), String> {
        let total = self.total_bytes();
        if total <= limit_bytes {
            return Ok(());
        }
        let parts: Vec<String> = self
            .needs
            .iter()
            .filter(|n| n.count > 0)
            .map(|n| format!("{} {} ({})", n.count, n.what, gigabytes(n.bytes)))
            .collect();
        Err(format!(
            "the run would need about {} of memory ({}), more than the {} it may use",
            gigabytes(total),
            parts.join(", "),
            gigabytes(limit_bytes)
        ))
    }
}

/// Bytes in gigabytes, for messages.
pub fn gigabytes(bytes: u64) -> String {
    format!("{:.2} GB", bytes as f64 / 1e9)
}
