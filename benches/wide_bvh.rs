//! The wide f32 BVH dropcast casts segments through (obvhs's CWBVH, `geometry/wide_bvh.rs`)
//! against parry's f64 BVH, on the same segments, both deciding hits with dropcast's
//! watertight test: `World::first_crossing` on the merged canopy of `benches/canopy.rs`
//! (36 x 35 wheat plants, 1 028 160 triangles) against parry's `Bvh::cast_ray` over the
//! same triangles' loosened boxes.
//! `cargo bench --bench wide_bvh`.

use dropcast::Vec3;
use dropcast::geometry::{Crossing, ShearedRay, World};
use dropcast::scene::read_scene;
use parry3d_f64::bounding_volume::Aabb;
use parry3d_f64::partitioning::{Bvh, BvhBuildStrategy};
use parry3d_f64::query::Ray;
use rand::{RngExt, SeedableRng};
use std::sync::OnceLock;

mod common;

fn main() {
    divan::main();
}

const SEGMENTS: usize = 200_000;

struct Fixture {
    world: World,
    triangles: Vec<[Vec3; 3]>,
    parry: Bvh,
    /// Downward from 1 m to the ground, and short steps inside the canopy.
    long: Vec<(Vec3, Vec3)>,
    short: Vec<(Vec3, Vec3)>,
}

fn fixture() -> &'static Fixture {
    static FIXTURE: OnceLock<Fixture> = OnceLock::new();
    FIXTURE.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let scene = common::rows_scene(dir.path());
        let scene = read_scene(&scene).unwrap();
        let world = dropcast::build::world(&scene);
        let triangles: Vec<[Vec3; 3]> =
            (0..world.triangle_count() as u32).map(|t| world.triangle(t)).collect();
        // Loosened as dropcast loosens a mesh's boxes for parry's BVH.
        let boxes: Vec<Aabb> = triangles
            .iter()
            .map(|&[a, b, c]| {
                let (lo, hi) = (a.min(b).min(c), a.max(b).max(c));
                let margin =
                    1e-9 * (lo.abs().max(hi.abs()).max_element() + (hi - lo).max_element());
                Aabb::new(lo - Vec3::splat(margin), hi + Vec3::splat(margin))
            })
            .collect();
        let parry = Bvh::from_leaves(BvhBuildStrategy::default(), &boxes);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        let long = (0..SEGMENTS)
            .map(|_| {
                let (x, y) = (rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0));
                (Vec3::new(x, y, 1.0), Vec3::new(x, y, 0.0))
            })
            .collect();
        let short = (0..SEGMENTS)
            .map(|_| {
                let from = Vec3::new(
                    rng.random_range(-2.0..2.0),
                    rng.random_range(-2.0..2.0),
                    rng.random_range(0.01..0.2),
                );
                let d = Vec3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), -1.0);
                (from, from + 0.02 * d.normalize())
            })
            .collect();
        Fixture { world, triangles, parry, long, short }
    })
}

/// The nearest triangle the segment meets, through parry's BVH.
fn cast_parry(f: &Fixture, from: Vec3, to: Vec3) -> Option<(u32, f64)> {
    let step = to - from;
    let sheared = ShearedRay::new(from, step);
    f.parry.cast_ray(&Ray::new(from, step), 1.0, |t, nearest| {
        let [a, b, c] = f.triangles[t as usize];
        sheared.hit(a, b, c, nearest)
    })
}

fn segments(kind: &str) -> &'static [(Vec3, Vec3)] {
    let f = fixture();
    if kind == "long" { &f.long } else { &f.short }
}

/// The same triangles met at the same fractions, to the last bit but for ties.
fn check_same_hits(kind: &str) {
    let f = fixture();
    let mut differ = 0;
    for &(from, to) in segments(kind) {
        let wide = match f.world.first_crossing(from, to, 0.0, 1.0) {
            Some(Crossing::Surface(c)) => Some((c.triangle, c.fraction)),
            _ => None,
        };
        let parry = cast_parry(f, from, to);
        if parry.map(|h| h.1) != wide.map(|h| h.1) {
            differ += 1;
        }
    }
    assert!(differ <= SEGMENTS / 100_000, "{differ} of {SEGMENTS} {kind} segments differ");
}

#[divan::bench(sample_count = 5, args = ["long", "short"])]
fn dropcast_wide_f32(bencher: divan::Bencher, kind: &str) {
    let f = fixture();
    check_same_hits(kind);
    bencher.counter(divan::counter::ItemsCount::new(SEGMENTS)).bench(|| {
        segments(kind)
            .iter()
            .filter(|(a, b)| {
                matches!(f.world.first_crossing(*a, *b, 0.0, 1.0), Some(Crossing::Surface(_)))
            })
            .count()
    });
}

#[divan::bench(sample_count = 5, args = ["long", "short"])]
fn parry_f64(bencher: divan::Bencher, kind: &str) {
    let f = fixture();
    bencher
        .counter(divan::counter::ItemsCount::new(SEGMENTS))
        .bench(|| segments(kind).iter().filter(|(a, b)| cast_parry(f, *a, *b).is_some()).count());
}
