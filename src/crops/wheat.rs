//! A wheat-like cereal: tillers, each a stem with narrow, arching leaf blades.
//!
//! Dimensions (BBCH 21-69; stems elongate from BBCH 30 on):
//! - tillers: 1 + (BBCH - 20) / 3, at most 5 (3 at BBCH 27-29), tilted 4-14 deg from vertical;
//! - stem: square prism 2.5 mm wide, 0.12 m tall at BBCH 30 rising to 0.75 m at BBCH 60;
//! - leaves per tiller: 3 + (BBCH - 30) / 8 (at most 6), alternating sides, from nodes
//!   spread over the lower 80 % of the stem;
//! - blade: 0.14-0.24 m long, 10-14 mm wide at a third of its length, tapering to the tip;
//!   leaves the stem 55-70 deg above horizontal and arches down to about -30 deg at the tip.

use super::{direction, sweep};
use crate::Vec3;
use crate::geometry::ModelOrgan;
use rand::{RngExt, SeedableRng};
use std::f64::consts::{PI, TAU};

/// Stations along a blade and along a stem.
const BLADE_STATIONS: usize = 14;
const STEM_STATIONS: usize = 6;

pub fn plant(bbch: u32, seed: u64) -> Result<Vec<ModelOrgan>, String> {
    if !(21..=69).contains(&bbch) {
        return Err(format!(
            "wheat is generated for BBCH 21 to 69 (tillering to flowering), got {bbch}"
        ));
    }
    let stage = bbch as f64;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut uniform = |lo: f64, hi: f64| lo + (hi - lo) * rng.random::<f64>();
    let tillers = (1 + (bbch as usize - 20) / 3).min(5);
    let height = 0.12 + (0.75 - 0.12) * ((stage - 30.0) / 30.0).clamp(0.0, 1.0);
    let leaves = (3 + (bbch.saturating_sub(30) / 8) as usize).min(6);
    let mut organs = Vec::new();
    for t in 0..tillers {
        let azimuth = TAU * t as f64 / tillers as f64 + uniform(-0.3, 0.3);
        let tilt = if t == 0 { uniform(0.0, 0.05) } else { uniform(4f64, 14f64).to_radians() };
        // Side tillers rise 8 mm from the main stem.
        let offset = if t == 0 { 0.0 } else { 0.008 };
        let base = Vec3::new(offset * azimuth.cos(), offset * azimuth.sin(), 0.0);
        let axis = direction(azimuth, PI / 2.0 - tilt);
        let stem_height = height * uniform(0.85, 1.0);
        organs.push(stem(format!("tiller{}.stem", t + 1), base, axis, stem_height));
        for k in 0..leaves {
            let node = base + axis * (stem_height * 0.8 * (k as f64 + 0.5) / leaves as f64);
            let side = azimuth + PI * k as f64 + uniform(-0.4, 0.4);
            let length = uniform(0.14, 0.24) * (0.7 + 0.3 * (k as f64 + 1.0) / leaves as f64);
            let width = uniform(0.010, 0.014);
            let rise = uniform(55f64, 70f64).to_radians();
            organs.push(blade(
                format!("tiller{}.leaf{}", t + 1, k + 1),
                node,
                side,
                length,
                width,
                rise,
            ));
        }
    }
    Ok(organs)
}

/// A square prism along `axis` from `base`, 2.5 mm wide: four faces swept up the stem.
fn stem(name: String, base: Vec3, axis: Vec3, height: f64) -> ModelOrgan {
    let half = 0.00125;
    let side = axis.cross(Vec3::X).normalize_or(Vec3::Y);
    let other = axis.cross(side);
    let corners = [side + other, other - side, -side - other, side - other, side + other];
    let sections: Vec<Vec<Vec3>> = (0..=STEM_STATIONS)
        .map(|i| {
            let centre = base + axis * (height * i as f64 / STEM_STATIONS as f64);
            // The prism's corners at a tilted base would dip into the soil.
            corners
                .iter()
                .map(|c| centre + *c * half)
                .map(|p| Vec3::new(p.x, p.y, p.z.max(0.0)))
                .collect()
        })
        .collect();
    sweep(name, &sections)
}

/// A blade leaving `node` toward azimuth `side`, rising at `rise` and arching down to about
/// -30 deg at its tip, widest at a third of its length; three points across, the midrib
/// raised a little (the blade is folded along it).
fn blade(name: String, node: Vec3, side: f64, length: f64, width: f64, rise: f64) -> ModelOrgan {
    let tip_angle = -30f64.to_radians();
    let normal_side = Vec3::new(-side.sin(), side.cos(), 0.0);
    let mut point = node;
    let ds = length / BLADE_STATIONS as f64;
    let mut sections = Vec::with_capacity(BLADE_STATIONS + 1);
    for i in 0..=BLADE_STATIONS {
        let s = i as f64 / BLADE_STATIONS as f64;
        let theta = rise + (tip_angle - rise) * s * s;
        let heading = direction(side, theta);
        let u = 0.25 + 0.75 * s;
        let half = 2.0 * width * u * (1.0 - u);
        let up = heading.cross(normal_side).normalize_or(Vec3::Z) * (0.15 * half);
        sections.push(vec![point - normal_side * half, point + up, point + normal_side * half]);
        point += heading * ds;
        // A blade that arches down to the soil lies on it rather than through it.
        point.z = point.z.max(0.003);
    }
    sweep(name, &sections)
}
