//! The accuracy-cost study's table, laws and log-log figures.

use super::plots::legend;
use super::{OutputError, fail, write_csv};
use crate::physics::Integrator;
use crate::study::{CountLaw, StudyRow};
use plotters::prelude::*;
use std::path::Path;

type PlotResult = Result<(), Box<dyn std::error::Error>>;

pub fn write(dir: &Path, rows: &[StudyRow], laws: &[CountLaw]) -> Result<(), OutputError> {
    write_csv(&dir.join("study_accuracy.csv"), rows)?;
    let path = dir.join("study.json");
    let json = serde_json::to_string_pretty(&laws).map_err(|e| fail(&path, e))?;
    std::fs::write(&path, json + "\n").map_err(|e| fail(&path, e))?;
    let path = dir.join("accuracy.svg");
    cost_plot(&path, rows).map_err(|e| fail(&path, e))?;
    let path = dir.join("droplets.svg");
    count_plot(&path, rows).map_err(|e| fail(&path, e))
}

fn log_range(values: impl Iterator<Item = f64>) -> std::ops::Range<f64> {
    let (lo, hi) = values
        .filter(|v| *v > 0.0 && v.is_finite())
        .fold((f64::INFINITY, 0.0f64), |(a, b), v| (a.min(v), b.max(v)));
    if lo.is_finite() { lo / 2.0..hi * 2.0 } else { 1e-9..1.0 }
}

/// Landing error against wall time, one line per integrator.
fn cost_plot(path: &Path, rows: &[StudyRow]) -> PlotResult {
    let points: Vec<&StudyRow> = rows.iter().filter(|r| r.study == "integrator").collect();
    let root = SVGBackend::new(path, (900, 560)).into_drawing_area();
    root.fill(&WHITE)?;
    let x = log_range(points.iter().map(|r| r.wall_time_s));
    let y = log_range(points.iter().filter_map(|r| r.landing_error_mean_m));
    let mut chart = ChartBuilder::on(&root)
        .caption("What accuracy costs: landing error against time", ("sans-serif", 20))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(x.log_scale(), y.log_scale())?;
    chart
        .configure_mesh()
        .x_desc("wall time of the run, s")
        .y_desc("mean landing error, m")
        .x_label_formatter(&|v| format!("{v:.0e}"))
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .draw()?;
    let schemes = [
        (Integrator::Exponential, "exponential (tolerance)", BLUE),
        (Integrator::Dopri5, "Dormand-Prince 5(4) (tolerance)", RED),
        (Integrator::Rk4, "RK4 (fixed step)", RGBColor(0, 140, 0)),
        (Integrator::Euler, "explicit Euler (fixed step)", MAGENTA),
    ];
    for (scheme, label, colour) in schemes {
        let line: Vec<(f64, f64)> = points
            .iter()
            .filter(|r| r.integrator == scheme && r.diverged == 0)
            .filter_map(|r| r.landing_error_mean_m.map(|e| (r.wall_time_s, e)))
            .collect();
        chart
            .draw_series(LineSeries::new(line.clone(), colour.stroke_width(2)))?
            .label(label)
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], colour.stroke_width(2)));
        chart.draw_series(line.into_iter().map(|p| Circle::new(p, 4, colour.filled())))?;
    }
    legend(&mut chart, SeriesLabelPosition::UpperRight)?;
    root.present()?;
    Ok(())
}

/// Statistical error against droplet count, with the 1/sqrt(N) law through the first point.
fn count_plot(path: &Path, rows: &[StudyRow]) -> PlotResult {
    let points: Vec<&StudyRow> = rows.iter().filter(|r| r.study == "droplets").collect();
    let root = SVGBackend::new(path, (900, 560)).into_drawing_area();
    root.fill(&WHITE)?;
    let x = log_range(points.iter().map(|r| r.droplets as f64));
    let y = log_range(points.iter().flat_map(|r| [r.transverse_l1, r.leaf_error]).flatten());
    let mut chart = ChartBuilder::on(&root)
        .caption("Statistical error against droplet count", ("sans-serif", 20))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(x.clone().log_scale(), y.log_scale())?;
    chart
        .configure_mesh()
        .x_desc("simulated droplets")
        .y_desc("L1 error against the reference")
        .x_label_formatter(&|v| format!("{v:.0e}"))
        .y_label_formatter(&|v| format!("{v:.2}"))
        .draw()?;
    type Metric = (&'static str, fn(&StudyRow) -> Option<f64>, RGBColor);
    let metrics: [Metric; 2] = [
        ("transverse distribution", |r| r.transverse_l1, BLUE),
        ("per-leaf deposit", |r| r.leaf_error, RED),
    ];
    for (label, pick, colour) in metrics {
        let line: Vec<(f64, f64)> =
            points.iter().filter_map(|r| pick(r).map(|e| (r.droplets as f64, e))).collect();
        let Some(&(n0, e0)) = line.first() else { continue };
        chart
            .draw_series(LineSeries::new(line.clone(), colour.stroke_width(2)))?
            .label(label)
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], colour.stroke_width(2)));
        chart.draw_series(line.iter().map(|p| Circle::new(*p, 4, colour.filled())))?;
        let law = [x.start, x.end].map(|n| (n, e0 * (n0 / n).sqrt()));
        chart.draw_series(LineSeries::new(law, colour.mix(0.5).stroke_width(1)))?;
    }
    legend(&mut chart, SeriesLabelPosition::UpperRight)?;
    root.draw(&Text::new(
        "thin lines: 1/sqrt(N) through the first point",
        (90, 520),
        ("sans-serif", 14),
    ))?;
    root.present()?;
    Ok(())
}
