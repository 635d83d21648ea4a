//! The report of a nozzle fit: per-point and per-family tables, a JSON summary and figures.

use super::plots::legend;
use super::{OutputError, fail, write_csv};
use crate::fit::{DV, NozzleFit, PointFit, SpectrumFit, volume_percentiles};
use crate::nozzle::Spectrum;
use plotters::prelude::*;
use serde::Serialize;
use std::path::Path;

type PlotResult = Result<(), Box<dyn std::error::Error>>;

#[derive(Serialize)]
struct PointRow<'a> {
    x_mm: f64,
    y_mm: f64,
    source: String,
    droplets: usize,
    counted_family: &'a str,
    instrument_dv10_um: Option<f64>,
    instrument_dv50_um: Option<f64>,
    instrument_dv90_um: Option<f64>,
    counted_sample_dv10_um: f64,
    counted_sample_dv50_um: f64,
    counted_sample_dv90_um: f64,
    counted_fit_dv10_um: f64,
    counted_fit_dv50_um: f64,
    counted_fit_dv90_um: f64,
    worst_dv_error_percent: Option<f64>,
    crossing_family: &'a str,
    crossing_sample_dv10_um: f64,
    crossing_sample_dv50_um: f64,
    crossing_sample_dv90_um: f64,
    crossing_sample_dv10_se_um: f64,
    crossing_sample_dv50_se_um: f64,
    crossing_sample_dv90_se_um: f64,
    crossing_fit_dv10_um: f64,
    crossing_fit_dv50_um: f64,
    crossing_fit_dv90_um: f64,
    relative_number_flux: f64,
    relative_volume_flux: f64,
}

#[derive(Serialize)]
struct CandidateRow<'a> {
    y_mm: f64,
    weighting: &'a str,
    family: &'a str,
    mean_log_likelihood: f64,
    aic: f64,
    fit_dv10_um: f64,
    fit_dv50_um: f64,
    fit_dv90_um: f64,
    chosen: bool,
}

#[derive(Serialize)]
struct FitSummary<'a> {
    model: &'a str,
    points: usize,
    criterion: String,
    families_chosen: std::collections::BTreeMap<&'a str, usize>,
    worst_dv_error_percent: Option<f64>,
    points_within_3_percent: usize,
    sigma_y0_mm: f64,
    y_max_mm: f64,
    pooled_measured_dv_um: [f64; 3],
    model_sampled_dv_um: [f64; 3],
    model_sampled_droplets: usize,
    pooled_dv50_error_percent: f64,
}

pub fn write(dir: &Path, fit: &NozzleFit, model: &Spectrum) -> Result<(), OutputError> {
    let um = |m: f64| 1e6 * m;
    let total_flux: f64 = fit.points.iter().map(|p| p.number_flux).sum();
    let total_volume_flux: f64 = fit.points.iter().map(|p| p.volume_flux).sum();
    let rows: Vec<PointRow> = fit
        .points
        .iter()
        .map(|p| PointRow {
            x_mm: 1e3 * p.position_m[0],
            y_mm: 1e3 * p.position_m[1],
            source: p
                .source
                .file_name()
                .map(|f| f.to_string_lossy().into_owned())
                .unwrap_or_default(),
            droplets: p.droplets,
            counted_family: p.counted.best.name,
            instrument_dv10_um: p.instrument_dv_m.map(|d| um(d[0])),
            instrument_dv50_um: p.instrument_dv_m.map(|d| um(d[1])),
            instrument_dv90_um: p.instrument_dv_m.map(|d| um(d[2])),
            counted_sample_dv10_um: um(p.counted.sample_dv_m[0]),
            counted_sample_dv50_um: um(p.counted.sample_dv_m[1]),
            counted_sample_dv90_um: um(p.counted.sample_dv_m[2]),
            counted_fit_dv10_um: um(p.counted.best.dv_m[0]),
            counted_fit_dv50_um: um(p.counted.best.dv_m[1]),
            counted_fit_dv90_um: um(p.counted.best.dv_m[2]),
            worst_dv_error_percent: p.worst_dv_error().map(|e| 100.0 * e),
            crossing_family: p.crossing.best.name,
            crossing_sample_dv10_um: um(p.crossing.sample_dv_m[0]),
            crossing_sample_dv50_um: um(p.crossing.sample_dv_m[1]),
            crossing_sample_dv90_um: um(p.crossing.sample_dv_m[2]),
            crossing_sample_dv10_se_um: um(p.crossing.sample_dv_se_m[0]),
            crossing_sample_dv50_se_um: um(p.crossing.sample_dv_se_m[1]),
            crossing_sample_dv90_se_um: um(p.crossing.sample_dv_se_m[2]),
            crossing_fit_dv10_um: um(p.crossing.best.dv_m[0]),
            crossing_fit_dv50_um: um(p.crossing.best.dv_m[1]),
            crossing_fit_dv90_um: um(p.crossing.best.dv_m[2]),
            relative_number_flux: p.number_flux / total_flux,
            relative_volume_flux: p.volume_flux / total_volume_flux,
        })
        .collect();
    write_csv(&dir.join("fit_points.csv"), &rows)?;

    let range = fit.file.nozzle.diameter_range_um.map(|d| 1e-6 * d);
    let mut candidates = Vec::new();
    for p in &fit.points {
        for (weighting, spectrum) in [("counted", &p.counted), ("crossing", &p.crossing)] {
            for c in &spectrum.candidates {
                let dv = c.dv_m;
                candidates.push(CandidateRow {
                    y_mm: 1e3 * p.position_m[1],
                    weighting,
                    family: c.name,
                    mean_log_likelihood: c.mean_log_likelihood,
                    aic: c.aic,
                    fit_dv10_um: um(dv[0]),
                    fit_dv50_um: um(dv[1]),
                    fit_dv90_um: um(dv[2]),
                    chosen: c.name == spectrum.best.name,
                });
            }
        }
    }
    write_csv(&dir.join("fit_candidates.csv"), &candidates)?;

    let mut families_chosen = std::collections::BTreeMap::new();
    fit.points.iter().for_each(|p| *families_chosen.entry(p.crossing.best.name).or_insert(0) += 1);
    let pooled_dv = DV.map(|p| um(fit.pooled.dv(p)));
    let sampled = DV.map(|p| um(model.dv(p)));
    let summary = FitSummary {
        model: &fit.file.nozzle.name,
        points: fit.points.len(),
        criterion: format!(
            "of the families whose DV10, DV50 and DV90 lie within {} % of the weighted \
             sample's, the lowest AIC on the Kish effective sample size; where none does, the \
             closest",
            100.0 * fit.dv_tolerance
        ),
        families_chosen,
        points_within_3_percent: fit
            .points
            .iter()
            .filter(|p| p.worst_dv_error().is_some_and(|e| e < 0.03))
            .count(),
        worst_dv_error_percent: fit
            .points
            .iter()
            .filter_map(|p| p.worst_dv_error())
            .reduce(f64::max)
            .map(|e| 100.0 * e),
        sigma_y0_mm: 1e3 * fit.sigma_y0_m,
        y_max_mm: 1e3 * fit.y_max_m,
        pooled_measured_dv_um: pooled_dv,
        model_sampled_dv_um: sampled,
        model_sampled_droplets: model.len(),
        pooled_dv50_error_percent: 100.0 * (sampled[1] / pooled_dv[1] - 1.0),
    };
    let path = dir.join("fit_report.json");
    let json = serde_json::to_string_pretty(&summary).map_err(|e| fail(&path, e))? + "\n";
    std::fs::write(&path, json).map_err(|e| fail(&path, e))?;

    let plot = |name: &str, draw: &dyn Fn(&Path) -> PlotResult| {
        let path = dir.join(name);
        draw(&path).map_err(|e| fail(&path, e))
    };
    plot("cumulative_volume.svg", &|p| cumulative_panels(p, &fit.points, range))?;
    plot("dv_across_fan.svg", &|p| dv_across_fan(p, &fit.points))?;
    plot("speed_vs_diameter.svg", &|p| speed_vs_diameter(p, &fit.points))?;
    plot("pooled_spectrum.svg", &|p| pooled_curves(p, &fit.pooled, model))?;
    Ok(())
}

/// The best fit's cumulative volume fraction against diameter (um), on the range.
fn fitted_curve(fit: &SpectrumFit, range: [f64; 2]) -> Vec<(f64, f64)> {
    let fractions: Vec<f64> = (1..100).map(|i| i as f64 / 100.0).collect();
    let d = volume_percentiles(&fit.best.family, range, &fractions);
    d.into_iter().zip(fractions).map(|(d, f)| (1e6 * d, f)).collect()
}

fn cumulative_panels(path: &Path, points: &[PointFit], range: [f64; 2]) -> PlotResult {
    let cols = 6;
    let rows = points.len().div_ceil(cols);
    let root =
        SVGBackend::new(path, (300 * cols as u32, 240 * rows as u32 + 40)).into_drawing_area();
    root.fill(&WHITE)?;
    let root = root.titled(
        "Cumulative volume at each point, titled with the families chosen: as counted (black \
         measured, red fit) / crossing the plane (grey measured, blue fit)",
        ("sans-serif", 20),
    )?;
    let x_max = 1e6 * range[1];
    for (panel, p) in root.split_evenly((rows, cols)).iter().zip(points) {
        let mut chart = ChartBuilder::on(panel)
            .caption(
                format!(
                    "y = {:.0} mm: {} / {}",
                    1e3 * p.position_m[1],
                    p.counted.best.name,
                    p.crossing.best.name
                ),
                ("sans-serif", 14),
            )
            .margin(6)
            .x_label_area_size(28)
            .y_label_area_size(34)
            .build_cartesian_2d(0.0..x_max, 0.0..1.0)?;
        chart
            .configure_mesh()
            .x_desc("diameter, µm")
            .y_desc("cum. volume")
            .label_style(("sans-serif", 10))
            .draw()?;
        for (spectrum, measured, fitted) in
            [(&p.counted, BLACK, RED), (&p.crossing, RGBColor(150, 150, 150), BLUE)]
        {
            let curve = spectrum.measured.cumulative_volume().map(|(d, f)| (1e6 * d, f));
            chart.draw_series(LineSeries::new(curve, measured))?;
            chart.draw_series(LineSeries::new(
                fitted_curve(spectrum, range),
                fitted.stroke_width(2),
            ))?;
        }
    }
    root.present()?;
    Ok(())
}

fn dv_across_fan(path: &Path, points: &[PointFit]) -> PlotResult {
    let um = |dv: [f64; 3]| dv.map(|d| 1e6 * d);
    let y = |p: &PointFit| 1e3 * p.position_m[1];
    let fit: Vec<_> = points.iter().map(|p| (y(p), um(p.counted.best.dv_m))).collect();
    let inst: Vec<_> =
        points.iter().filter_map(|p| p.instrument_dv_m.map(|d| (y(p), um(d)))).collect();
    super::plots::dv_along_fan(
        path,
        "DV10, DV50, DV90 across the fan: instrument (dots) and fit (lines)",
        ("fit", &fit),
        &inst,
    )
}

fn speed_vs_diameter(path: &Path, points: &[PointFit]) -> PlotResult {
    let root = SVGBackend::new(path, (900, 520)).into_drawing_area();
    root.fill(&WHITE)?;
    let d_max =
        points.iter().flat_map(|p| p.speed.diameter_um.iter().copied()).fold(0.0, f64::max) * 1.05;
    let v_max =
        points.iter().flat_map(|p| p.speed.mean_m_s.iter().copied()).fold(0.0, f64::max) * 1.15;
    let mut chart = ChartBuilder::on(&root)
        .caption("Mean speed by diameter class at each measuring point", ("sans-serif", 18))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..d_max, 0.0..v_max)?;
    chart.configure_mesh().x_desc("diameter, µm").y_desc("speed, m/s").draw()?;
    let y_max = points.iter().map(|p| p.position_m[1].abs()).fold(0.0, f64::max).max(1e-9);
    for p in points {
        let t = p.position_m[1].abs() / y_max;
        let color = RGBColor((255.0 * t) as u8, 40, (255.0 * (1.0 - t)) as u8);
        let line = p.speed.diameter_um.iter().copied().zip(p.speed.mean_m_s.iter().copied());
        chart.draw_series(LineSeries::new(line, color))?;
    }
    root.draw(&Text::new("blue: fan centre, red: fan edges", (110, 60), ("sans-serif", 14)))?;
    root.present()?;
    Ok(())
}

fn pooled_curves(path: &Path, measured: &Spectrum, model: &Spectrum) -> PlotResult {
    let root = SVGBackend::new(path, (900, 520)).into_drawing_area();
    root.fill(&WHITE)?;
    let d_max = 1e6 * measured.max_diameter().max(model.max_diameter());
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "Spectrum over the whole fan: pooled measurements and fitted model",
            ("sans-serif", 18),
        )
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..d_max, 0.0..1.0)?;
    chart.configure_mesh().x_desc("diameter, µm").y_desc("cumulative volume fraction").draw()?;
    for (label, spectrum, color) in
        [("measured, flux-weighted", measured, BLACK), ("sampled from the model", model, RED)]
    {
        // Thin the curve to about 2000 points: the model holds 10^5 droplets or more.
        let step = (spectrum.len() / 2000).max(1);
        let curve: Vec<(f64, f64)> =
            spectrum.cumulative_volume().step_by(step).map(|(d, f)| (1e6 * d, f)).collect();
        chart
            .draw_series(LineSeries::new(curve, color.stroke_width(2)))?
            .label(label)
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], color.stroke_width(2)));
    }
    legend(&mut chart, SeriesLabelPosition::LowerRight)?;
    root.present()?;
    Ok(())
}
