//! A sugar-beet-like rosette: leaves on petioles, spread by the golden angle.
//!
//! Dimensions (BBCH 12-39; BBCH 1x has x leaves, from 31 on the rosette closes):
//! - leaves: BBCH - 10 for BBCH 12-19, then 10 + (BBCH - 30) for BBCH 31-39 (at most 18);
//! - petiole: 0.04-0.12 m, rising 35-70 deg (young, inner leaves steeper);
//! - blade: ovate, 0.08-0.22 m long and 0.6 times as wide, drooping 20 deg along its length
//!   and cupped a little across; older leaves are the larger.

use super::{direction, sweep};
use crate::Vec3;
use crate::geometry::ModelOrgan;
use rand::{RngExt, SeedableRng};

const GOLDEN_ANGLE: f64 = 2.399_963_229_728_653;
const ALONG: usize = 10;
const ACROSS: usize = 7;

pub fn plant(bbch: u32, seed: u64) -> Result<Vec<ModelOrgan>, String> {
    let leaves = match bbch {
        12..=19 => bbch as usize - 10,
        31..=39 => (10 + bbch as usize - 30).min(18),
        _ => return Err(format!("sugar beet is generated for BBCH 12-19 and 31-39, got {bbch}")),
    };
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut uniform = |lo: f64, hi: f64| lo + (hi - lo) * rng.random::<f64>();
    let mut organs = Vec::new();
    for k in 0..leaves {
        // Leaf 1 is the oldest: largest, flattest, outermost.
        let age = 1.0 - k as f64 / leaves.max(2) as f64;
        let azimuth = GOLDEN_ANGLE * k as f64 + uniform(-0.15, 0.15);
        let rise = (70.0 - 35.0 * age + uniform(-5.0, 5.0)).to_radians();
        let petiole = (0.04 + 0.08 * age) * uniform(0.9, 1.1);
        let length = (0.08 + 0.14 * age) * uniform(0.9, 1.1);
        let base = direction(azimuth, rise) * petiole;
        organs.push(petiole_strip(format!("leaf{}.petiole", k + 1), azimuth, rise, petiole));
        organs.push(blade(format!("leaf{}.blade", k + 1), base, azimuth, rise, length));
    }
    Ok(organs)
}

/// The petiole as a narrow strip (8 mm wide) from the crown to the blade.
fn petiole_strip(name: String, azimuth: f64, rise: f64, length: f64) -> ModelOrgan {
    let side = Vec3::new(-azimuth.sin(), azimuth.cos(), 0.0) * 0.004;
    let heading = direction(azimuth, rise);
    let sections: Vec<Vec<Vec3>> = (0..=4)
        .map(|i| heading * (length * i as f64 / 4.0))
        .map(|p| vec![p - side, p + side])
        .collect();
    sweep(name, &sections)
}

/// An ovate blade from `base`, leaving at `rise` and drooping 20 deg below it by the tip;
/// width 0.6 times the length, cupped across by 8 % of its half-width.
fn blade(name: String, base: Vec3, azimuth: f64, rise: f64, length: f64) -> ModelOrgan {
    let side = Vec3::new(-azimuth.sin(), azimuth.cos(), 0.0);
    let start = (rise - 45f64.to_radians()).max(10f64.to_radians());
    let droop = 20f64.to_radians();
    let mut point = base;
    let mut sections = Vec::with_capacity(ALONG + 1);
    for i in 0..=ALONG {
        let s = i as f64 / ALONG as f64;
        let heading = direction(azimuth, start - droop * s);
        // Ovate outline: widest at 40 % of the length.
        let half = 0.3 * length * (s.powf(0.6) * (1.0 - s)).max(0.0) / (0.4f64.powf(0.6) * 0.6);
        let up = heading.cross(side).normalize_or(Vec3::Z);
        let section = (0..ACROSS)
            .map(|j| {
                let t = 2.0 * j as f64 / (ACROSS - 1) as f64 - 1.0;
                point + side * (t * half) + up * (0.08 * half * t * t)
            })
            .collect();
        sections.push(section);
        point += heading * (length / ALONG as f64);
    }
    sweep(name, &sections)
}
