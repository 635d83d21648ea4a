//! Per-triangle film of each target: film_<target>.csv, .vtu and .ply, and the canopy views.

use super::film;
use crate::Vec3;
use crate::geometry::World;
use crate::spray::Books;
use serde::Serialize;

/// A row of film_<target>.csv: one triangle.
#[derive(Clone, Debug, Serialize)]
pub struct FilmRow {
    /// Numbered within the target.
    pub triangle: u32,
    pub centroid_x_m: f64,
    pub centroid_y_m: f64,
    pub centroid_z_m: f64,
    pub area_m2: f64,
    pub volume_m3: f64,
    pub film_um: f64,
    pub deposit_ul_per_cm2: f64,
    pub droplets: u64,
    pub front_volume_m3: f64,
    pub back_volume_m3: f64,
}

/// One target's film: its triangles (at rest) and their deposit, which a canopy's views
/// colour, and the film files' tables when the scene writes them.
#[derive(Clone, Debug)]
pub struct Film {
    pub target: String,
    /// Whether the target is a canopy (its triangles belong to organs).
    pub canopy: bool,
    pub triangles: Vec<[Vec3; 3]>,
    pub deposit_ul_per_cm2: Vec<f64>,
    /// Only with `[outputs] films`.
    pub tables: Option<FilmTables>,
}

/// What film_<target>.csv, .vtu and .ply hold beyond the triangles and their deposit.
#[derive(Clone, Debug)]
pub struct FilmTables {
    pub rows: Vec<FilmRow>,
    /// Each triangle's organ, numbered within the target in the order of leaves.csv; -1
    /// outside organs (plates).
    pub organ: Vec<i64>,
}

/// Every target's film; without film files, only a canopy's top view needs them.
pub(super) fn films(world: &World, books: &Books, tables: bool) -> Vec<Film> {
    if !tables && world.organs().is_empty() {
        return Vec::new();
    }
    let mut organ = vec![-1i64; world.triangle_count()];
    let mut next = vec![0i64; world.names().len()];
    for o in world.organs() {
        let id = &mut next[o.target as usize];
        organ[o.organ.triangles.start as usize..o.organ.triangles.end as usize].fill(*id);
        *id += 1;
    }
    world
        .names()
        .iter()
        .enumerate()
        .map(|(t, name)| {
            let range = world.triangles_of(t);
            let triangles: Vec<[Vec3; 3]> = range.clone().map(|i| world.triangle(i)).collect();
            let volume_m3 = |i: u32| books.triangles[i as usize].total().volume.m3();
            let deposit_ul_per_cm2 =
                range.clone().map(|i| film(volume_m3(i), world.area_m2(i)).1).collect();
            let tables = tables.then(|| FilmTables {
                rows: range
                    .clone()
                    .zip(&triangles)
                    .map(|(i, &[a, b, c])| {
                        let d = books.triangles[i as usize];
                        let centroid = (a + b + c) / 3.0;
                        let area = world.area_m2(i);
                        let total = d.total();
                        let (film_um, deposit) = film(total.volume.m3(), area);
                        FilmRow {
                            triangle: i - range.start,
                            centroid_x_m: centroid.x,
                            centroid_y_m: centroid.y,
                            centroid_z_m: centroid.z,
                            area_m2: area,
                            volume_m3: total.volume.m3(),
                            film_um,
                            deposit_ul_per_cm2: deposit,
                            droplets: total.droplets,
                            front_volume_m3: d.front.volume.m3(),
                            back_volume_m3: d.back.volume.m3(),
                        }
                    })
                    .collect(),
                organ: organ[range.start as usize..range.end as usize].to_vec(),
            });
            Film {
                target: name.clone(),
                canopy: next[t] > 0,
                triangles,
                deposit_ul_per_cm2,
                tables,
            }
        })
        .collect()
}
