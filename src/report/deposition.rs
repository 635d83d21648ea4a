//! Deposition over time (deposition.csv/svg): the rate at which each region (every target,
//! the ground, the ground's named rectangles) takes up the dose, interval by interval, as
//! seed 001 reports its segments. While the nozzles spray at a constant rate, each region's
//! rate rises to a steady value; the summary gives that value and when it was reached.

use crate::geometry::World;
use crate::scene::{Deposition, Scene};
use crate::spray::{Books, DepositionBook};
use serde::Serialize;
use std::collections::BTreeMap;

/// deposition.csv.
#[derive(Clone, Debug, Serialize)]
pub struct DepositionRow {
    pub region: String,
    pub time_start_s: f64,
    pub time_end_s: f64,
    pub rate_percent_of_dose_per_s: f64,
    pub cumulative_percent_of_dose: f64,
}

/// A region's deposition in summary.json.
#[derive(Clone, Debug, Serialize)]
pub struct RegionFigures {
    pub total_percent_of_dose: f64,
    /// The mean rate over the second half of the spraying, when that holds whole intervals.
    pub steady_rate_percent_of_dose_per_s: Option<f64>,
    /// The end of the first interval whose rate reached 90 % of the steady rate.
    pub time_to_90pct_of_steady_s: Option<f64>,
}

pub struct DepositionReport {
    pub rows: Vec<DepositionRow>,
    pub regions: BTreeMap<String, RegionFigures>,
}

pub fn deposition(scene: &Scene, world: &World, books: &Books) -> Option<DepositionReport> {
    let (spec, book) = (scene.deposition()?, books.deposition.as_ref()?);
    let names = region_names(world, spec);
    let emitted = books.emitted.volume.m3();
    let percent = if emitted > 0.0 { 100.0 / emitted } else { 0.0 };
    let (n, dt) = (book.layout.intervals, book.layout.interval_s);
    let (mut rows, mut regions) = (Vec::with_capacity(names.len() * n), BTreeMap::new());
    for (r, name) in names.iter().enumerate() {
        let rates: Vec<f64> = (0..n).map(|i| percent * rate(book, r, i)).collect();
        let mut cumulative = 0.0;
        for (i, &rate) in rates.iter().enumerate() {
            cumulative += rate * dt;
            rows.push(DepositionRow {
                region: name.clone(),
                time_start_s: i as f64 * dt,
                time_end_s: (i + 1) as f64 * dt,
                rate_percent_of_dose_per_s: rate,
                cumulative_percent_of_dose: cumulative,
            });
        }
        let spray = scene.spray_time_s();
        let steady: Vec<f64> = (0..n)
            .filter(|&i| i as f64 * dt >= 0.5 * spray && (i + 1) as f64 * dt <= spray)
            .map(|i| rates[i])
            .collect();
        let steady = (!steady.is_empty()).then(|| steady.iter().sum::<f64>() / steady.len() as f64);
        let reached = steady
            .filter(|&s| s > 0.0)
            .and_then(|s| rates.iter().position(|&r| r >= 0.9 * s).map(|i| (i + 1) as f64 * dt));
        regions.insert(
            name.clone(),
            RegionFigures {
                total_percent_of_dose: cumulative,
                steady_rate_percent_of_dose_per_s: steady,
                time_to_90pct_of_steady_s: reached,
            },
        );
    }
    Some(DepositionReport { rows, regions })
}

/// The targets, the ground, then the ground's rectangles: the books' order.
fn region_names(world: &World, spec: &Deposition) -> Vec<String> {
    let targets = world.names().iter().cloned();
    let ground = std::iter::once(Deposition::GROUND.to_string());
    targets.chain(ground).chain(spec.regions.iter().map(|r| r.name.clone())).collect()
}

/// Dose per second into region `r` over interval `i`, m3/s.
fn rate(book: &DepositionBook, r: usize, i: usize) -> f64 {
    book.arrived[r * book.layout.intervals + i].m3() / book.layout.interval_s
}
