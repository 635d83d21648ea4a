//! The studies' tables and figures: the accuracy-cost study's laws and log-log figures, the
//! air study's spread against Taylor's law and droplets' diameters as they evaporate.

use super::plots::legend;
use super::{OutputError, fail, write_csv};
use crate::physics::Integrator;
use crate::study::{
    CountLaw, EVAPORATION_AIR, EVAPORATION_SHOWN_S, EvaporationRow, StudyRow, TAYLOR_SIGMA_M_S,
    TAYLOR_TIME_SCALE_S, TaylorRow,
};
use plotters::prelude::*;
use std::path::Path;

type PlotResult = Result<(), Box<dyn std::error::Error>>;

pub fn write(dir: &Path, rows: &[StudyRow], laws: &[CountLaw]) -> Result<(), OutputError> {
    write_csv(&dir.join("study_accuracy.csv"), rows)?;
    let path = dir.join("study.json");
    let json = serde_json::to_string_pretty(&laws).map_err(|e| fail(&path, e))?;
    std::fs::write(&path, json + "\n").map_err(|e| fail(&path, e))?;
    if rows.iter().any(|r| r.study == "tolerance") {
        let path = dir.join("tolerance.svg");
        tolerance_plot(&path, rows).map_err(|e| fail(&path, e))?;
    } else {
        let path = dir.join("accuracy.svg");
        cost_plot(&path, rows).map_err(|e| fail(&path, e))?;
    }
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

/// A turbulent scene's landing statistics against the tolerance, each over its value at
/// the tightest, with one standard error as a bar (drift) where the books give one.
fn tolerance_plot(path: &Path, rows: &[StudyRow]) -> PlotResult {
    let points: Vec<&StudyRow> = rows.iter().filter(|r| r.study == "tolerance").collect();
    let Some(reference) = points.last() else { return Ok(()) };
    let root = SVGBackend::new(path, (900, 560)).into_drawing_area();
    root.fill(&WHITE)?;
    let x = log_range(points.iter().map(|r| r.setting));
    type Metric = (&'static str, fn(&StudyRow) -> Option<(f64, f64)>, RGBColor);
    let metrics: [Metric; 4] = [
        ("drift at 5 m", |r| r.drift_5m_percent_per_m.zip(r.drift_5m_se), RGBColor(0, 140, 0)),
        ("drift at 20 m", |r| r.drift_20m_percent_per_m.zip(r.drift_20m_se), MAGENTA),
        ("mean landing distance", |r| r.landing_downwind_mean_m.map(|m| (m, 0.0)), BLUE),
        ("sd of landing distance", |r| r.landing_downwind_sd_m.map(|m| (m, 0.0)), RED),
    ];
    let ratios: Vec<Vec<(f64, f64, f64)>> = metrics
        .iter()
        .map(|(_, pick, _)| {
            let Some((base, _)) = pick(reference).filter(|(b, _)| *b > 0.0) else {
                return Vec::new();
            };
            points
                .iter()
                .filter_map(|r| pick(r).map(|(v, se)| (r.setting, v / base, se / base)))
                .collect()
        })
        .collect();
    let spread =
        ratios.iter().flatten().map(|(_, v, se)| (v - 1.0).abs() + se).fold(0.02, f64::max) * 1.2;
    let mut chart = ChartBuilder::on(&root)
        .caption("Landing statistics against tolerance (turbulent scene)", ("sans-serif", 20))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(x.log_scale(), (1.0 - spread)..(1.0 + spread))?;
    chart
        .configure_mesh()
        .x_desc("tolerance, m")
        .y_desc("over its value at the tightest tolerance")
        .x_label_formatter(&|v| format!("{v:.0e}"))
        .y_label_formatter(&|v| format!("{v:.2}"))
        .draw()?;
    for ((label, _, colour), line) in metrics.iter().zip(&ratios) {
        let colour = *colour;
        chart
            .draw_series(LineSeries::new(line.iter().map(|p| (p.0, p.1)), colour.stroke_width(2)))?
            .label(*label)
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], colour.stroke_width(2)));
        chart.draw_series(line.iter().map(|p| Circle::new((p.0, p.1), 4, colour.filled())))?;
        chart.draw_series(
            line.iter()
                .filter(|p| p.2 > 0.0)
                .map(|p| PathElement::new([(p.0, p.1 - p.2), (p.0, p.1 + p.2)], colour)),
        )?;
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
        .y_desc("error against the reference: L1, or relative for drift")
        .x_label_formatter(&|v| format!("{v:.0e}"))
        .y_label_formatter(&|v| if *v >= 0.01 { format!("{v:.2}") } else { format!("{v:.0e}") })
        .draw()?;
    type Metric = (&'static str, fn(&StudyRow) -> Option<f64>, RGBColor);
    let metrics: [Metric; 4] = [
        ("transverse distribution", |r| r.transverse_l1, BLUE),
        ("per-leaf deposit", |r| r.leaf_error, RED),
        ("drift at 5 m", |r| r.drift_5m_error, RGBColor(0, 140, 0)),
        ("drift at 20 m", |r| r.drift_20m_error, MAGENTA),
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

/// The air study's tables and figures: taylor.csv/svg, evaporation.csv/svg.
pub fn write_air(
    dir: &Path,
    taylor: &[TaylorRow],
    drying: &[EvaporationRow],
) -> Result<(), OutputError> {
    write_csv(&dir.join("taylor.csv"), taylor)?;
    let path = dir.join("taylor.svg");
    taylor_plot(&path, taylor).map_err(|e| fail(&path, e))?;
    write_csv(&dir.join("evaporation.csv"), drying)?;
    let path = dir.join("evaporation.svg");
    evaporation_plot(&path, drying).map_err(|e| fail(&path, e))
}

/// Tracers' spread against time, with Taylor's law and its two limits.
fn taylor_plot(path: &Path, rows: &[TaylorRow]) -> PlotResult {
    let root = SVGBackend::new(path, (900, 560)).into_drawing_area();
    root.fill(&WHITE)?;
    let x = log_range(rows.iter().map(|r| r.time_s));
    let y = log_range(rows.iter().map(|r| r.variance_m2));
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!(
                "Tracers in homogeneous turbulence (sigma {TAYLOR_SIGMA_M_S} m/s, T {TAYLOR_TIME_SCALE_S} s)"
            ),
            ("sans-serif", 20),
        )
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(x.clone().log_scale(), y.clone().log_scale())?;
    chart
        .configure_mesh()
        .x_desc("time since release, s")
        .y_desc("displacement variance per component, m²")
        .x_label_formatter(&|v| format!("{v:.0e}"))
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .draw()?;
    let (s2, t_l) = (TAYLOR_SIGMA_M_S * TAYLOR_SIGMA_M_S, TAYLOR_TIME_SCALE_S);
    let times: Vec<f64> =
        (0..=100).map(|k| x.start * (x.end / x.start).powf(k as f64 / 100.0)).collect();
    let law = |t: f64| 2.0 * s2 * t_l * (t - t_l * (1.0 - (-t / t_l).exp()));
    let grey = RGBColor(150, 150, 150);
    chart
        .draw_series(LineSeries::new(times.iter().map(|&t| (t, law(t))), BLACK.stroke_width(2)))?
        .label("Taylor: 2 sigma^2 T [t - T (1 - exp(-t/T))]")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLACK.stroke_width(2)));
    let short: Vec<(f64, f64)> =
        times.iter().filter(|&&t| t < 2.0 * t_l).map(|&t| (t, s2 * t * t)).collect();
    chart
        .draw_series(DashedLineSeries::new(short, 6, 4, grey.stroke_width(1)))?
        .label("short times: sigma^2 t^2")
        .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], grey.stroke_width(1)));
    let long: Vec<(f64, f64)> =
        times.iter().filter(|&&t| t > 0.5 * t_l).map(|&t| (t, 2.0 * s2 * t_l * t)).collect();
    chart
        .draw_series(DashedLineSeries::new(long, 2, 4, grey.stroke_width(1)))?
        .label("long times: 2 sigma^2 T t");
    chart
        .draw_series(rows.iter().map(|r| Circle::new((r.time_s, r.variance_m2), 5, BLUE.filled())))?
        .label("dropcast: 1 µm droplets, exact Ornstein-Uhlenbeck steps")
        .legend(|(x, y)| Circle::new((x + 10, y), 5, BLUE.filled()));
    legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
    root.present()?;
    Ok(())
}

/// Each droplet's diameter over its flight, one line per start diameter and liquid.
fn evaporation_plot(path: &Path, rows: &[EvaporationRow]) -> PlotResult {
    let root = SVGBackend::new(path, (900, 560)).into_drawing_area();
    root.fill(&WHITE)?;
    // Residues take minutes to land: the figure shows the first seconds, the legend the end.
    const SHOWN_S: f64 = EVAPORATION_SHOWN_S;
    let longest = rows.iter().map(|r| r.time_s).fold(0.0, f64::max).clamp(1e-3, SHOWN_S);
    let largest = rows.iter().map(|r| r.start_diameter_um).fold(0.0, f64::max) * 1.05;
    let (t, rh) = EVAPORATION_AIR;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!("Droplets falling from 1 m at {t} C, {rh} % relative humidity"),
            ("sans-serif", 20),
        )
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..longest * 1.02, 0.0..largest)?;
    chart.configure_mesh().x_desc("time since release, s").y_desc("diameter, µm").draw()?;
    let mut starts: Vec<(f64, f64)> =
        rows.iter().map(|r| (r.start_diameter_um, r.nonvolatile_fraction)).collect();
    starts.dedup();
    for (i, &(d0, fraction)) in starts.iter().enumerate() {
        let line: Vec<&EvaporationRow> = rows
            .iter()
            .filter(|r| r.start_diameter_um == d0 && r.nonvolatile_fraction == fraction)
            .collect();
        let colour = super::plots::PALETTE[i % super::plots::PALETTE.len()];
        let points = line.iter().filter(|r| r.time_s <= SHOWN_S).map(|r| (r.time_s, r.diameter_um));
        let Some(end) = line.last() else { continue };
        let label = format!(
            "{d0} µm, {} % non-volatile: {} at {:.1} s, {:.1} µm",
            100.0 * fraction,
            end.fate,
            end.time_s,
            end.diameter_um
        );
        let style = colour.stroke_width(2);
        if fraction > 0.0 {
            chart.draw_series(DashedLineSeries::new(points, 8, 4, style))?
        } else {
            chart.draw_series(LineSeries::new(points, style))?
        }
        .label(label)
        .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], style));
    }
    legend(&mut chart, SeriesLabelPosition::UpperRight)?;
    root.present()?;
    Ok(())
}
