//! Runoff, after the flights: a film thicker than its surface can hold runs down the organ
//! (filling what lower parts of it can still hold) to its lowest point and drips from
//! there, straight down onto whatever lies below (a lower leaf, which may overflow in
//! turn) or the ground. The liquid moved is booked in [`RunoffBook`]; the droplets' fates
//! stay what they were.

use super::books::{Books, RunoffBook, Volume};
use crate::Vec3;
use crate::build;
use crate::geometry::{Crossing, NO_ORGAN, World};
use crate::scene::Scene;
use std::ops::Range;

/// The most film each surface holds, m (volume over one side's area): per organ, and per
/// target for targets without organs. Infinite where a surface holds any amount.
#[derive(Clone, Debug, PartialEq)]
pub struct FilmCapacity {
    pub organs_m: Vec<f64>,
    pub targets_m: Vec<f64>,
}

impl FilmCapacity {
    /// How much film each surface of `scene` holds in `world`, when one holds only so much.
    pub fn of(scene: &Scene, world: &World) -> Option<Self> {
        if !scene.impacts.runs_off() {
            return None;
        }
        let (organs, targets) = build::surfaces(scene, world);
        let capacity =
            |s: Option<usize>| s.map_or(f64::INFINITY, |s| scene.impacts.surfaces[s].capacity_m);
        Some(Self {
            organs_m: organs.into_iter().map(capacity).collect(),
            targets_m: targets.into_iter().map(capacity).collect(),
        })
    }
}

/// A surface that runs off as one: an organ, or a target without organs.
struct Runner {
    triangles: Range<u32>,
    target: u32,
    organ: u32,
    capacity_m: f64,
    /// Its lowest corner, where it drips from.
    lowest: Vec3,
}

/// Lets every film thicker than its surface holds run off, highest surfaces first, so that
/// what drips onto a lower one is counted before that one runs off. The drip falls at the
/// end time's poses.
pub(super) fn run_off(books: &mut Books, world: &World, capacity: &FilmCapacity, t_s: f64) {
    let mut runners = runners(world, capacity);
    runners.sort_by(|a, b| b.lowest.z.total_cmp(&a.lowest.z).then(a.target.cmp(&b.target)));
    let mut book = RunoffBook {
        off_targets: vec![Volume::default(); books.targets.len()],
        on_targets: vec![Volume::default(); books.targets.len()],
        off_organs: vec![Volume::default(); books.organs.len()],
        on_organs: vec![Volume::default(); books.organs.len()],
        ground: Volume::default(),
    };
    for r in &runners {
        let mut order: Vec<u32> = r.triangles.clone().collect();
        let height = |t: u32| world.triangle(t).iter().map(|p| p.z).sum::<f64>();
        order.sort_by(|&a, &b| height(b).total_cmp(&height(a)).then(a.cmp(&b)));
        let mut running = Volume::default();
        for t in order {
            let holds = Volume::from_m3(r.capacity_m * world.area_m2(t));
            let upper_is_back = !world.is_upper_side(t, false);
            running = books.triangles[t as usize].hold(holds, running, upper_is_back);
        }
        if running == Volume::default() {
            continue;
        }
        book.off_targets[r.target as usize] += running;
        if r.organ != NO_ORGAN {
            book.off_organs[r.organ as usize] += running;
        }
        let from = r.lowest - Vec3::Z * 1e-6;
        let floor = Vec3::new(from.x, from.y, world.domain().min.z - 1.0);
        match world.first_crossing(from, floor, t_s, t_s) {
            Some(Crossing::Surface(contact)) => {
                let t = contact.triangle;
                books.triangles[t as usize].pour(running, contact.backface);
                book.on_targets[world.target_of(t) as usize] += running;
                let organ = world.organ_of(t);
                if organ != NO_ORGAN {
                    book.on_organs[organ as usize] += running;
                }
            }
            _ => book.ground += running,
        }
    }
    books.runoff = Some(book);
}

fn runners(world: &World, capacity: &FilmCapacity) -> Vec<Runner> {
    let lowest = |triangles: Range<u32>| {
        triangles
            .flat_map(|t| world.triangle(t))
            .min_by(|a, b| a.z.total_cmp(&b.z))
            .unwrap_or(Vec3::ZERO)
    };
    let mut runners = Vec::new();
    let mut with_organs = vec![false; capacity.targets_m.len()];
    for (k, placed) in world.organs().iter().enumerate() {
        with_organs[placed.target as usize] = true;
        let capacity_m = capacity.organs_m[k];
        if capacity_m.is_finite() {
            let triangles = placed.organ.triangles.clone();
            runners.push(Runner {
                lowest: lowest(triangles.clone()),
                triangles,
                target: placed.target,
                organ: k as u32,
                capacity_m,
            });
        }
    }
    for (t, &capacity_m) in capacity.targets_m.iter().enumerate() {
        if !with_organs[t] && capacity_m.is_finite() {
            let triangles = world.triangles_of(t);
            runners.push(Runner {
                lowest: lowest(triangles.clone()),
                triangles,
                target: t as u32,
                organ: NO_ORGAN,
                capacity_m,
            });
        }
    }
    runners
}
