//! A wide f32 BVH against parry's f64 one, on the same segments, both deciding hits with
//! dropcast's watertight test: obvhs's compressed 8-wide BVH (CWBVH, Ylitie et al. 2017)
//! against `World::first_crossing` on the merged canopy of `benches/canopy.rs` (36 x 35
//! wheat plants, 1 028 160 triangles).
//! `cargo bench --bench wide_bvh --features wide-bvh`.
//!
//! The f32 boxes are the triangles' boxes grown by 10 um plus 2^-20 of their coordinates
//! and rounded outward, so that the f32 ray (its origin and direction rounded, 2^-24) never
//! misses a box the f64 segment enters; the f64 test decides, and the traversal is told a
//! hit's parameter rounded up, so it never prunes a nearer one.

use dropcast::Vec3;
use dropcast::geometry::{Crossing, ShearedRay, World};
use dropcast::scene::read_scene;
use glam::Vec3A;
use obvhs::aabb::Aabb;
use obvhs::cwbvh::CwBvh;
use obvhs::cwbvh::builder::build_cwbvh;
use obvhs::ray::{Ray, RayHit};
use rand::{RngExt, SeedableRng};
use std::sync::OnceLock;
use std::time::Duration;

fn main() {
    divan::main();
}

const SEGMENTS: usize = 200_000;

struct Fixture {
    world: World,
    triangles: Vec<[Vec3; 3]>,
    cwbvh: CwBvh,
    /// Downward from 1 m to the ground, and short steps inside the canopy.
    long: Vec<(Vec3, Vec3)>,
    short: Vec<(Vec3, Vec3)>,
}

fn fixture() -> &'static Fixture {
    static FIXTURE: OnceLock<Fixture> = OnceLock::new();
    FIXTURE.get_or_init(|| {
        let model = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/plants/wheat-bbch30.obj");
        let dir = tempfile::tempdir().unwrap();
        let scene = dir.path().join("rows.toml");
        std::fs::write(
            &scene,
            format!(
                r#"seed = 1
droplets = 1
spray_time_s = 1.0
end_time_s = 1.0
[physics]
effects = ["gravity", "drag"]
[domain]
min_m = [-10.0, -10.0, 0.0]
max_m = [10.0, 10.0, 2.0]
[[nozzles]]
parametric = {{ fan_angle_deg = 110.0, flow_rate_l_min = 1.0, pressure_bar = 3.0, dv10_um = 100.0, dv50_um = 200.0, dv90_um = 350.0 }}
position_m = [0.0, 0.0, 1.5]
[[targets]]
kind = "canopy"
name = "wheat"
[[targets.rows]]
model = "{}"
origin_m = [-2.2, -2.2, 0.0]
rows = 36
row_spacing_m = 0.125
plants_per_row = 35
plant_spacing_m = 0.125
random_yaw = true
seed = 1
"#,
                model.display()
            ),
        )
        .unwrap();
        let scene = read_scene(&scene).unwrap();
        let world = scene.world();
        let triangles: Vec<[Vec3; 3]> =
            (0..world.triangle_count() as u32).map(|t| world.triangle(t)).collect();
        let boxes: Vec<Aabb> = triangles.iter().map(|&[a, b, c]| outward(a.min(b).min(c), a.max(b).max(c))).collect();
        let cwbvh = build_cwbvh(&boxes, obvhs::BvhBuildParams::medium_build(), &mut Duration::default());
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        let long = (0..SEGMENTS)
            .map(|_| {
                let (x, y) = (rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0));
                (Vec3::new(x, y, 1.0), Vec3::new(x, y, 0.0))
            })
            .collect();
        let short = (0..SEGMENTS)
            .map(|_| {
                let from = Vec3::new(rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0), rng.random_range(0.01..0.2));
                let d = Vec3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), -1.0);
                (from, from + 0.02 * d.normalize())
            })
            .collect();
        Fixture { world, triangles, cwbvh, long, short }
    })
}

/// The f32 box around [lo, hi], grown and rounded outward.
fn outward(lo: Vec3, hi: Vec3) -> Aabb {
    let grow = |v: f64| 1e-5 + v.abs() * 2f64.powi(-20);
    let down = |v: f64| {
        let f = (v - grow(v)) as f32;
        if f as f64 > v - grow(v) { f.next_down() } else { f }
    };
    let up = |v: f64| {
        let f = (v + grow(v)) as f32;
        if (f as f64) < v + grow(v) { f.next_up() } else { f }
    };
    Aabb {
        min: Vec3A::new(down(lo.x), down(lo.y), down(lo.z)),
        max: Vec3A::new(up(hi.x), up(hi.y), up(hi.z)),
    }
}

/// The nearest triangle the segment meets, through the wide BVH.
fn cast_wide(f: &Fixture, from: Vec3, to: Vec3) -> Option<(u32, f64)> {
    let step = to - from;
    let sheared = ShearedRay::new(from, step);
    let ray = Ray::new(
        Vec3A::new(from.x as f32, from.y as f32, from.z as f32),
        Vec3A::new(step.x as f32, step.y as f32, step.z as f32),
        0.0,
        1.0f32.next_up(),
    );
    let mut best: Option<(u32, f64)> = None;
    let mut hit = RayHit::none();
    f.cwbvh.ray_traverse(ray, &mut hit, |_, id| {
        let t = f.cwbvh.primitive_indices[id];
        let [a, b, c] = f.triangles[t as usize];
        let nearest = best.map_or(1.0, |(_, g)| g);
        match sheared.hit(a, b, c, nearest) {
            Some(g) if best.is_none_or(|(_, h)| g < h) => {
                best = Some((t, g));
                (g as f32).next_up()
            }
            _ => f32::INFINITY,
        }
    });
    best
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
        let parry = match f.world.first_crossing(from, to, 0.0, 1.0) {
            Some(Crossing::Surface(c)) => Some((c.triangle, c.fraction)),
            _ => None,
        };
        let wide = cast_wide(f, from, to);
        if parry.map(|h| h.1) != wide.map(|h| h.1) {
            differ += 1;
        }
    }
    assert!(differ <= SEGMENTS / 100_000, "{differ} of {SEGMENTS} {kind} segments differ");
}

#[divan::bench(sample_count = 5, args = ["long", "short"])]
fn parry_f64_bvh(bencher: divan::Bencher, kind: &str) {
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
fn obvhs_f32_cwbvh(bencher: divan::Bencher, kind: &str) {
    let f = fixture();
    bencher
        .counter(divan::counter::ItemsCount::new(SEGMENTS))
        .bench(|| segments(kind).iter().filter(|(a, b)| cast_wide(f, *a, *b).is_some()).count());
}
