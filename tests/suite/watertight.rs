//! Rays aimed exactly at the shared edges and vertices of a closed mesh and of a leaf of
//! many triangles: none may pass through (parry's own ray-triangle test leaks there, parry
//! issue #444; dropcast tests the BVH's candidates with a watertight test).

use dropcast::Vec3;
use dropcast::geometry::{
    Aabb, Canopy, Crossing, ModelOrgan, Placement, PlantModel, Target, TargetShape, World,
};
use rand::{RngExt, SeedableRng};
use std::collections::BTreeSet;
use std::sync::Arc;

/// An icosphere: an icosahedron subdivided `levels` times, projected onto the sphere.
fn icosphere(centre: Vec3, radius: f64, levels: usize) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut v: Vec<Vec3> = [
        (-1.0, t, 0.0),
        (1.0, t, 0.0),
        (-1.0, -t, 0.0),
        (1.0, -t, 0.0),
        (0.0, -1.0, t),
        (0.0, 1.0, t),
        (0.0, -1.0, -t),
        (0.0, 1.0, -t),
        (t, 0.0, -1.0),
        (t, 0.0, 1.0),
        (-t, 0.0, -1.0),
        (-t, 0.0, 1.0),
    ]
    .iter()
    .map(|&(x, y, z)| Vec3::new(x, y, z).normalize())
    .collect();
    let mut f: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..levels {
        let mut mid = std::collections::HashMap::new();
        let mut midpoint = |a: u32, b: u32, v: &mut Vec<Vec3>| {
            *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                v.push(((v[a as usize] + v[b as usize]) * 0.5).normalize());
                v.len() as u32 - 1
            })
        };
        f = f
            .iter()
            .flat_map(|&[a, b, c]| {
                let (ab, bc, ca) =
                    (midpoint(a, b, &mut v), midpoint(b, c, &mut v), midpoint(c, a, &mut v));
                [[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]
            })
            .collect();
    }
    (v.iter().map(|p| centre + *p * radius).collect(), f)
}

fn targets(vertices: Vec<Vec3>, triangles: Vec<[u32; 3]>) -> World {
    let organ = ModelOrgan { name: "mesh".into(), vertices, triangles };
    let canopy = Canopy::single("test", PlantModel::new("mesh", vec![organ]));
    let shape = TargetShape::Canopy(Arc::new(canopy));
    let target = Target { name: "mesh".into(), shape, placement: Placement::Fixed };
    let domain = Aabb { min: Vec3::splat(-10.0), max: Vec3::splat(10.0) };
    World::build(&[target], f64::NEG_INFINITY, domain)
}

/// A leaf 0.1 m square at z = 0.3 m of 2 x 24 x 24 triangles, curved by `bend_m` (0: flat).
fn leaf(bend_m: f64) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let n = 24;
    let v: Vec<Vec3> = (0..=n)
        .flat_map(|j| (0..=n).map(move |i| (i as f64 / n as f64, j as f64 / n as f64)))
        .map(|(x, y)| Vec3::new(0.1 * x, 0.1 * y, 0.3 + bend_m * (x * 3.0).sin() * y))
        .collect();
    let at = |i: u32, j: u32| j * (n + 1) + i;
    let f: Vec<[u32; 3]> = (0..n)
        .flat_map(|j| {
            (0..n).flat_map(move |i| {
                [
                    [at(i, j), at(i + 1, j), at(i + 1, j + 1)],
                    [at(i, j), at(i + 1, j + 1), at(i, j + 1)],
                ]
            })
        })
        .collect();
    (v, f)
}

/// Points on every vertex and along every edge (at its middle and at random), each with the
/// outward direction to come from.
fn aimed_points(
    v: &[Vec3],
    f: &[[u32; 3]],
    per_edge: usize,
    outward: impl Fn(Vec3) -> Vec3,
    rng: &mut impl rand::Rng,
) -> Vec<(Vec3, Vec3)> {
    let edges: BTreeSet<(u32, u32)> = f
        .iter()
        .flat_map(|t| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])])
        .map(|(a, b)| (a.min(b), a.max(b)))
        .collect();
    let mut points: Vec<(Vec3, Vec3)> = v.iter().map(|&p| (p, outward(p))).collect();
    for &(a, b) in &edges {
        let (pa, pb) = (v[a as usize], v[b as usize]);
        for k in 0..per_edge {
            let s = if k == 0 { 0.5 } else { rng.random::<f64>() };
            let p = pa + (pb - pa) * s;
            points.push((p, outward(p)));
        }
    }
    points
}

/// Casts a segment from outside through each point (the point at its middle) and counts the
/// rays whose first crossing is not at the point.
fn leaks(
    targets: &World,
    points: &[(Vec3, Vec3)],
    rays_per_point: usize,
    rng: &mut impl rand::Rng,
) -> (usize, usize) {
    let (mut rays, mut leaks) = (0, 0);
    for &(p, out) in points {
        for _ in 0..rays_per_point {
            // Within 25 degrees of the outward direction.
            let tilt = Vec3::new(
                rng.random_range(-0.45..0.45),
                rng.random_range(-0.45..0.45),
                rng.random_range(-0.45..0.45),
            );
            let from = p + (out + tilt - out * out.dot(tilt)).normalize() * 0.05;
            let to = p + (p - from);
            rays += 1;
            match targets.first_crossing(from, to, 0.0, 1.0) {
                Some(Crossing::Surface(c)) if (c.fraction - 0.5).abs() < 1e-6 => {}
                _ => leaks += 1,
            }
        }
    }
    (rays, leaks)
}

#[test]
fn a_million_rays_at_shared_edges_and_vertices_leak_none() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(444);
    // A closed mesh: 1 280 triangles, 642 vertices, 1 920 edges.
    let centre = Vec3::new(0.0, 0.0, 0.5);
    let (v, f) = icosphere(centre, 0.1, 3);
    let sphere = targets(v.clone(), f.clone());
    let points = aimed_points(&v, &f, 50, |p| (p - centre).normalize(), &mut rng);
    let (rays_a, leaks_a) = leaks(&sphere, &points, 7, &mut rng);

    // A leaf of 2 x 24 x 24 triangles, gently curved, hit from above.
    let (leaf_v, leaf_f) = leaf(0.01);
    let leaf = targets(leaf_v.clone(), leaf_f.clone());
    // Only interior points: a ray at the leaf's outer rim may graze past it.
    let inside = |p: &Vec3| p.x > 1e-9 && p.x < 0.1 - 1e-9 && p.y > 1e-9 && p.y < 0.1 - 1e-9;
    let leaf_points: Vec<(Vec3, Vec3)> = aimed_points(&leaf_v, &leaf_f, 40, |_| Vec3::Z, &mut rng)
        .into_iter()
        .filter(|(p, _)| inside(p))
        .collect();
    let (rays_b, leaks_b) = leaks(&leaf, &leaf_points, 6, &mut rng);

    assert!(rays_a + rays_b >= 1_000_000, "{} rays", rays_a + rays_b);
    assert_eq!((leaks_a, leaks_b), (0, 0), "of {rays_a} and {rays_b} rays");
}

/// A droplet whose step ends a few micrometres above a leaf and whose next step is long (a
/// settled droplet's, at `max_step_s`) must still meet the leaf. obvhs's node test starts
/// every ray at 1e-4 of its length, so such a segment passed through: 100 of 100 did here
/// from 1e-7 m to 4e-5 m above the leaf on steps of 0.3 m to 1 m, and one of the seed
/// setup's 200 000 droplets reached the ground through its plate.
#[test]
fn long_segments_that_start_just_above_a_leaf_meet_it() {
    let (leaf_v, leaf_f) = leaf(0.0);
    let leaf = targets(leaf_v, leaf_f);
    let mut missed = Vec::new();
    for above_m in [0.0, 1e-9, 1e-7, 1e-6, 5e-6, 2e-5, 4e-5, 1e-4, 1e-3] {
        for length_m in [0.01, 0.1, 0.3, 0.5, 1.0, 3.0] {
            for k in 0..100 {
                let from =
                    Vec3::new(0.013 + 7e-4 * k as f64, 0.05 + 3e-4 * k as f64, 0.3 + above_m);
                let to = from + Vec3::new(1e-3, 0.0, -length_m);
                if !matches!(leaf.first_crossing(from, to, 0.0, 1.0), Some(Crossing::Surface(_))) {
                    missed.push((above_m, length_m, k));
                }
            }
        }
    }
    assert!(
        missed.is_empty(),
        "{} missed, first {:?}",
        missed.len(),
        &missed[..missed.len().min(5)]
    );
}
