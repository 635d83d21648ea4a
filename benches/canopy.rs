//! Canopies: loading a 1 000 000-triangle canopy and building its collision structure, and
//! ray casts through one merged BVH against a BVH of per-plant BVHs: parry's own casts, and
//! dropcast's world query (watertight test, dropcast's node test) on the same segments,
//! merged and instanced.
//! `cargo bench --bench canopy`.

use dropcast::Vec3;
use dropcast::geometry::{Surface, World};
use dropcast::scene::{Scene, read_scene};
use parry3d_f64::partitioning::{Bvh, BvhBuildStrategy};
use parry3d_f64::query::{Ray, RayCast};
use parry3d_f64::shape::TriMesh;
use rand::{RngExt, SeedableRng};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

mod common;

use common::rows_scene;

fn main() {
    divan::main();
}

/// The rows scene, and a scene of one plant read from a single OBJ file holding that whole
/// canopy (one group per organ), as a scan or an exported field model would be.
struct Fixture {
    _dir: tempfile::TempDir,
    rows: PathBuf,
    one_file: PathBuf,
    /// The rows, `instanced`.
    instanced: PathBuf,
}

fn fixture() -> &'static Fixture {
    static FIXTURE: OnceLock<Fixture> = OnceLock::new();
    FIXTURE.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let rows = rows_scene(dir.path());
        let surface = canopy_of(&rows);
        let mut obj = String::new();
        for o in &surface.organs {
            obj += &format!("o {}.{}\n", o.plant, o.name);
            for t in &surface.triangles[o.triangles.start as usize..o.triangles.end as usize] {
                for v in t {
                    let p = surface.vertices[*v as usize];
                    obj += &format!("v {} {} {}\n", p.x, p.y, p.z);
                }
                obj += "f -3 -2 -1\n";
            }
        }
        let obj_path = dir.path().join("canopy.obj");
        std::fs::write(&obj_path, obj).unwrap();
        let text = std::fs::read_to_string(&rows).unwrap();
        let cut = text.find("[[targets.rows]]").unwrap();
        let single = format!(
            "{}[[targets.plants]]\nmodel = \"{}\"\nposition_m = [0.0, 0.0, 0.0]\n",
            &text[..cut],
            obj_path.display()
        );
        let one_file = dir.path().join("one-file.toml");
        std::fs::write(&one_file, single).unwrap();
        let instanced = dir.path().join("instanced.toml");
        std::fs::write(
            &instanced,
            text.replace("name = \"wheat\"", "name = \"wheat\"\ninstanced = true"),
        )
        .unwrap();
        Fixture { _dir: dir, rows, one_file, instanced }
    })
}

fn canopy_of(path: &Path) -> Surface {
    let scene = read_scene(path).unwrap();
    scene.targets()[0].shape.canopy().expect("the fixture is a canopy").surface()
}

fn build(scene: &Scene) -> World {
    dropcast::build::world(scene)
}

/// Reading the scene (and its model), placing the plants, merging and building the BVH.
#[divan::bench(sample_count = 3, args = ["rows of one model", "one 1M-triangle OBJ file"])]
fn load_and_build_1m_triangles(bencher: divan::Bencher, source: &str) {
    let f = fixture();
    let path = if source.starts_with("rows") { &f.rows } else { &f.one_file };
    bencher.counter(divan::counter::ItemsCount::new(1_028_160usize)).bench(|| {
        let scene = read_scene(path).unwrap();
        let triangles = build(&scene).triangle_count();
        assert_eq!(triangles, 1_028_160);
        triangles
    });
}

fn surface() -> Surface {
    canopy_of(&fixture().rows)
}

/// Downward rays from 1 m over the canopy's middle 4 m x 4 m.
fn rays(n: usize) -> Vec<Ray> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
    (0..n)
        .map(|_| {
            let (x, y) = (rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0));
            Ray::new(Vec3::new(x, y, 1.0), Vec3::new(0.0, 0.0, -1.0))
        })
        .collect()
}

const RAYS: usize = 200_000;

#[divan::bench(sample_count = 5)]
fn cast_merged_bvh(bencher: divan::Bencher) {
    let s = surface();
    let mesh = TriMesh::new(s.vertices.clone(), s.triangles.clone()).unwrap();
    let rays = rays(RAYS);
    bencher
        .counter(divan::counter::ItemsCount::new(RAYS))
        .bench(|| rays.iter().filter(|r| mesh.cast_local_ray(r, 1.0, false).is_some()).count());
}

#[divan::bench(sample_count = 5)]
fn cast_per_plant_bvhs(bencher: divan::Bencher) {
    let s = surface();
    // One TriMesh per plant, under a top-level BVH of the plants' boxes (parry's compounds
    // refuse nested meshes).
    let mut parts = Vec::new();
    let mut start = 0;
    while start < s.organs.len() {
        let plant = &s.organs[start].plant;
        let end = s.organs[start..]
            .iter()
            .position(|o| &o.plant != plant)
            .map_or(s.organs.len(), |k| start + k);
        let tris =
            s.organs[start].triangles.start as usize..s.organs[end - 1].triangles.end as usize;
        let triangles: Vec<[u32; 3]> = s.triangles[tris].to_vec();
        let first = triangles.iter().flatten().min().copied().unwrap();
        let last = triangles.iter().flatten().max().copied().unwrap();
        let vertices = s.vertices[first as usize..=last as usize].to_vec();
        let local: Vec<[u32; 3]> = triangles.iter().map(|t| t.map(|i| i - first)).collect();
        parts.push(TriMesh::new(vertices, local).unwrap());
        start = end;
    }
    let boxes: Vec<_> = parts.iter().map(|m| m.local_aabb()).collect();
    let top = Bvh::from_leaves(BvhBuildStrategy::default(), &boxes);
    let rays = rays(RAYS);
    bencher.counter(divan::counter::ItemsCount::new(RAYS)).bench(|| {
        rays.iter()
            .filter(|r| {
                top.cast_ray(r, 1.0, |plant, best| {
                    parts[plant as usize].cast_local_ray(r, best, false)
                })
                .is_some()
            })
            .count()
    });
}

/// The same downward rays as segments from 1 m to the ground, through dropcast's world.
#[divan::bench(sample_count = 5, args = ["merged", "instanced"])]
fn cast_world(bencher: divan::Bencher, kind: &str) {
    let f = fixture();
    let scene = read_scene(if kind == "merged" { &f.rows } else { &f.instanced }).unwrap();
    let world = dropcast::build::world(&scene);
    let rays = rays(RAYS);
    let hits = || {
        rays.iter()
            .filter(|r| {
                let crossing = world.first_crossing(r.origin, r.origin + r.dir, 0.0, 1.0);
                matches!(crossing, Some(dropcast::geometry::Crossing::Surface(_)))
            })
            .count()
    };
    // The same segments meet the canopy as often as parry's own casts find it.
    let s = surface();
    let mesh = TriMesh::new(s.vertices.clone(), s.triangles.clone()).unwrap();
    let parry = rays.iter().filter(|r| mesh.cast_local_ray(r, 1.0, false).is_some()).count();
    let ours = hits();
    assert!(ours.abs_diff(parry) <= RAYS / 10_000, "{ours} hits against parry's {parry}");
    bencher.counter(divan::counter::ItemsCount::new(RAYS)).bench(hits);
}
