//! Figures of a run, drawn as SVG with plotters.

use crate::nozzle::Spectrum;
use crate::physics::LogProfileWind;
use crate::report::{
    BASIC_DRIFT_FIELD_CROPS, DepositionRow, DriftRow, RegimeMap, TransverseProfile, WindRow,
};
use crate::spray::RegimeKind;
use plotters::prelude::*;
use std::path::Path;

type PlotResult = Result<(), Box<dyn std::error::Error>>;

/// The legend every dropcast figure uses: a framed, nearly opaque box.
pub(super) fn legend<'a, DB, CT>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
) -> Result<(), Box<dyn std::error::Error>>
where
    DB: DrawingBackend + 'a,
    DB::ErrorType: 'static,
    CT: CoordTranslate,
{
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .draw()?;
    Ok(())
}

pub(super) const PALETTE: [RGBColor; 5] =
    [BLUE, RED, RGBColor(0, 140, 0), MAGENTA, RGBColor(200, 120, 0)];

/// DV10, DV50 and DV90 along the fan, um, at positions in mm: `lines` (named by `line_name`)
/// against `dots`, one colour per percentile.
pub(super) fn dv_along_fan(
    path: &Path,
    caption: &str,
    (line_name, lines): (&str, &[(f64, [f64; 3])]),
    dots: &[(f64, [f64; 3])],
) -> PlotResult {
    let root = SVGBackend::new(path, (900, 520)).into_drawing_area();
    root.fill(&WHITE)?;
    let (y0, y1) = (lines[0].0 - 25.0, lines[lines.len() - 1].0 + 25.0);
    let top = lines.iter().flat_map(|(_, dv)| *dv).fold(0.0, f64::max) * 1.15;
    let mut chart = ChartBuilder::on(&root)
        .caption(caption, ("sans-serif", 18))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(y0..y1, 0.0..top)?;
    chart.configure_mesh().x_desc("position along the fan, mm").y_desc("diameter, µm").draw()?;
    for (k, (label, color)) in
        [("DV10", BLUE), ("DV50", RED), ("DV90", RGBColor(0, 140, 0))].into_iter().enumerate()
    {
        chart
            .draw_series(LineSeries::new(
                lines.iter().map(|(y, dv)| (*y, dv[k])),
                color.stroke_width(2),
            ))?
            .label(format!("{label} {line_name}"))
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], color.stroke_width(2)));
        chart
            .draw_series(dots.iter().map(|(y, dv)| Circle::new((*y, dv[k]), 3, color.filled())))?;
    }
    legend(&mut chart, SeriesLabelPosition::UpperMiddle)?;
    root.present()?;
    Ok(())
}

/// Deposit per gutter across the fan, as the step line a patternator shows.
pub fn transverse(path: &Path, profile: &TransverseProfile, scene: &str) -> PlotResult {
    let root = SVGBackend::new(path, (900, 520)).into_drawing_area();
    root.fill(&WHITE)?;
    let w = 1e3 * profile.gutter_width_m;
    let xs: Vec<f64> = profile.gutters.iter().map(|g| 1e3 * g.gutter_center_m).collect();
    let (x0, x1) = (xs.first().copied().unwrap_or(0.0) - w, xs.last().copied().unwrap_or(0.0) + w);
    let y1 =
        profile.gutters.iter().map(|g| g.deposit_ul_per_cm2).fold(0.0, f64::max).max(1e-12) * 1.1;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!("Transverse distribution on {} ({scene})", profile.target),
            ("sans-serif", 20),
        )
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(75)
        .build_cartesian_2d(x0..x1, 0.0..y1)?;
    chart
        .configure_mesh()
        .x_desc("distance across the fan, mm")
        .y_desc("deposit, µL/cm²")
        .draw()?;
    let steps = profile.gutters.iter().flat_map(|g| {
        let c = 1e3 * g.gutter_center_m;
        [(c - 0.5 * w, g.deposit_ul_per_cm2), (c + 0.5 * w, g.deposit_ul_per_cm2)]
    });
    chart
        .draw_series(LineSeries::new(steps, BLUE.stroke_width(2)))?
        .label(format!("simulated, {w:.0} mm gutters"))
        .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLUE.stroke_width(2)));
    legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
    root.present()?;
    Ok(())
}

/// The mean wind speed against height, with the canopy's top and the reference point.
pub fn wind(path: &Path, wind: &LogProfileWind, rows: &[WindRow], scene: &str) -> PlotResult {
    let root = SVGBackend::new(path, (700, 620)).into_drawing_area();
    root.fill(&WHITE)?;
    let layer = wind.layer();
    let top = rows.last().map_or(1.0, |r| r.height_m).max(1e-3);
    let fastest = rows.iter().map(|r| r.speed_m_s).fold(0.0, f64::max).max(1e-3) * 1.1;
    // A log profile is a straight line against log height: the axis spans its decades.
    let lowest = rows.iter().map(|r| r.height_m).find(|h| *h > 0.0).unwrap_or(top / 10.0);
    let rows: Vec<&WindRow> = rows.iter().filter(|r| r.height_m > 0.0).collect();
    let mut chart = ChartBuilder::on(&root)
        .caption(format!("Mean wind over the ground ({scene})"), ("sans-serif", 20))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..fastest, (lowest..top).log_scale())?;
    chart
        .configure_mesh()
        .x_desc("wind speed, m/s")
        .y_desc("height above the ground, m (log scale)")
        .y_label_formatter(&|v| log_tick(*v))
        .draw()?;
    let stability = match layer.inverse_obukhov_length_per_m {
        0.0 => "neutral".to_string(),
        inv => format!("L = {:.0} m", 1.0 / inv),
    };
    chart
        .draw_series(LineSeries::new(
            rows.iter().map(|r| (r.speed_m_s, r.height_m)),
            BLUE.stroke_width(2),
        ))?
        .label(format!(
            "log profile: z0 = {} m, d = {} m, u* = {:.3} m/s, {stability}",
            layer.roughness_length_m,
            layer.displacement_height_m,
            layer.friction_velocity_m_s()
        ))
        .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLUE.stroke_width(2)));
    chart
        .draw_series(std::iter::once(Circle::new(
            (layer.reference_speed_m_s, layer.reference_height_m),
            5,
            RED.filled(),
        )))?
        .label(format!(
            "reference: {} m/s at {} m",
            layer.reference_speed_m_s, layer.reference_height_m
        ))
        .legend(|(x, y)| Circle::new((x + 10, y), 5, RED.filled()));
    if layer.canopy_height_m > 0.0 {
        let h = layer.canopy_height_m;
        chart
            .draw_series(LineSeries::new([(0.0, h), (fastest, h)], PALETTE[2].stroke_width(1)))?
            .label(format!(
                "canopy top, {h:.3} m: exponential decay below (a = {})",
                layer.canopy_attenuation
            ))
            .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], PALETTE[2].stroke_width(1)));
    }
    legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
    root.present()?;
    Ok(())
}

/// Number and volume distributions per diameter class at each plane.
pub fn spectra(path: &Path, spectra: &[(String, Spectrum)], bin_m: f64, bins: usize) -> PlotResult {
    let root = SVGBackend::new(path, (1100, 480)).into_drawing_area();
    root.fill(&WHITE)?;
    let panels = root.split_evenly((1, 2));
    let hist: Vec<(&str, Vec<(f64, f64)>)> = spectra
        .iter()
        .filter(|(_, s)| !s.is_empty())
        .map(|(n, s)| (n.as_str(), s.histogram(bin_m, bins)))
        .collect();
    let bin_um = 1e6 * bin_m;
    for (panel, (title, pick)) in panels.iter().zip([
        ("number", (|h: &(f64, f64)| h.0) as fn(&(f64, f64)) -> f64),
        ("volume", |h: &(f64, f64)| h.1),
    ]) {
        let y1 = hist.iter().flat_map(|(_, h)| h.iter().map(pick)).fold(0.0, f64::max).max(1e-12)
            * 110.0;
        let mut chart = ChartBuilder::on(panel)
            .caption(format!("Droplet spectrum by {title}"), ("sans-serif", 20))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..bin_um * bins as f64, 0.0..y1)?;
        chart
            .configure_mesh()
            .x_desc("droplet diameter, µm")
            .y_desc(format!("{title} per {bin_um:.0} µm class, %"))
            .draw()?;
        for (i, (name, h)) in hist.iter().enumerate() {
            let color = PALETTE[i % PALETTE.len()];
            let steps = h.iter().enumerate().flat_map(|(k, b)| {
                let v = 100.0 * pick(b);
                [(k as f64 * bin_um, v), ((k + 1) as f64 * bin_um, v)]
            });
            chart.draw_series(LineSeries::new(steps, color.stroke_width(2)))?.label(*name).legend(
                move |(x, y)| PathElement::new([(x, y), (x + 20, y)], color.stroke_width(2)),
            );
        }
        legend(&mut chart, SeriesLabelPosition::MiddleRight)?;
    }
    root.present()?;
    Ok(())
}

/// Drift curves on log-log axes with their 95 % intervals, over the basic drift values:
/// a run's (and its reference nozzle's), or a sweep's cases.
pub fn drift(path: &Path, curves: &[(String, &[DriftRow])], title: &str) -> PlotResult {
    let root = SVGBackend::new(path, (900, 600)).into_drawing_area();
    root.fill(&WHITE)?;
    let rows = || curves.iter().flat_map(|(_, rows)| rows.iter());
    let positive = |v: f64| v > 0.0 && v.is_finite();
    let values = rows()
        .flat_map(|r| [r.deposit_percent_of_dose, r.ci_high])
        .chain(BASIC_DRIFT_FIELD_CROPS.iter().map(|p| p.1))
        .filter(|&v| positive(v));
    let (lo, hi) = values.fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(v), b.max(v)));
    let (y0, y1) = (lo / 2.0, hi * 2.0);
    let far = rows().map(|r| r.distance_m).fold(50.0, f64::max);
    let near = rows().map(|r| r.distance_m).fold(1.0, f64::min);
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d((near * 0.8..far * 1.25).log_scale(), (y0..y1).log_scale())?;
    chart
        .configure_mesh()
        .x_desc("distance downwind of the field's edge, m")
        .y_desc("deposit, % of the applied dose")
        .x_label_formatter(&|v| format!("{v:.0}"))
        .y_label_formatter(&|v| if *v >= 0.1 { format!("{v:.1}") } else { format!("{v:.0e}") })
        .draw()?;
    let basic = BASIC_DRIFT_FIELD_CROPS;
    let grey = RGBColor(110, 110, 110);
    chart
        .draw_series(LineSeries::new(basic, grey.stroke_width(2)))?
        .label("basic drift values, field crops (JKI, 90th percentile of trials)")
        .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], grey.stroke_width(2)));
    chart.draw_series(basic.iter().map(|&p| Cross::new(p, 5, grey)))?;
    for (k, (label, rows)) in curves.iter().enumerate() {
        let colour = PALETTE[k % PALETTE.len()];
        let shown = || rows.iter().filter(|r| positive(r.deposit_percent_of_dose));
        let line: Vec<(f64, f64)> =
            shown().map(|r| (r.distance_m, r.deposit_percent_of_dose)).collect();
        chart
            .draw_series(LineSeries::new(line.clone(), colour.stroke_width(2)))?
            .label(label.as_str())
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], colour.stroke_width(2)));
        chart.draw_series(line.iter().map(|&p| Circle::new(p, 4, colour.filled())))?;
        chart.draw_series(shown().map(|r| {
            let low = if positive(r.ci_low) { r.ci_low } else { y0 };
            PathElement::new([(r.distance_m, low), (r.distance_m, r.ci_high)], colour)
        }))?;
    }
    legend(&mut chart, SeriesLabelPosition::UpperRight)?;
    root.present()?;
    Ok(())
}

/// Each region's deposition rate against time, as a step line per region, on a log axis
/// (regions take up the dose at rates decades apart), up to the last deposit.
pub fn deposition(path: &Path, rows: &[DepositionRow], scene: &str) -> PlotResult {
    let root = SVGBackend::new(path, (900, 560)).into_drawing_area();
    root.fill(&WHITE)?;
    let positive = |r: &&DepositionRow| r.rate_percent_of_dose_per_s > 0.0;
    let end = rows.iter().filter(positive).map(|r| r.time_end_s).fold(0.0, f64::max);
    let end = if end > 0.0 { end * 1.1 } else { rows.last().map_or(1.0, |r| r.time_end_s) };
    let rates = rows.iter().filter(positive).map(|r| r.rate_percent_of_dose_per_s);
    let (lo, hi) = rates.fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(v), b.max(v)));
    let (lo, hi) = if lo <= hi { (lo / 2.0, hi * 2.0) } else { (1e-6, 1.0) };
    let mut chart = ChartBuilder::on(&root)
        .caption(format!("Deposition rate by region ({scene})"), ("sans-serif", 20))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..end, (lo..hi).log_scale())?;
    chart
        .configure_mesh()
        .x_desc("time, s")
        .y_desc("deposition rate, % of the dose per s")
        .y_label_formatter(&|v| if *v >= 0.1 { format!("{v:.1}") } else { format!("{v:.0e}") })
        .draw()?;
    let mut regions: Vec<&str> = Vec::new();
    for r in rows {
        if !regions.contains(&r.region.as_str()) {
            regions.push(&r.region);
        }
    }
    for (k, region) in regions.iter().enumerate() {
        let colour = PALETTE[k % PALETTE.len()];
        // Steps of the intervals with a deposit; an empty interval breaks the line.
        let mut runs: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
        for r in rows.iter().filter(|r| r.region == *region && r.time_start_s < end) {
            let v = r.rate_percent_of_dose_per_s;
            if v > 0.0 {
                let run = runs.last_mut().expect("never empty");
                run.extend([(r.time_start_s, v), (r.time_end_s, v)]);
            } else if !runs.last().expect("never empty").is_empty() {
                runs.push(Vec::new());
            }
        }
        for (i, run) in runs.into_iter().filter(|r| !r.is_empty()).enumerate() {
            let series = chart.draw_series(LineSeries::new(run, colour.stroke_width(2)))?;
            if i == 0 {
                series.label(*region).legend(move |(x, y)| {
                    PathElement::new([(x, y), (x + 20, y)], colour.stroke_width(2))
                });
            }
        }
    }
    legend(&mut chart, SeriesLabelPosition::UpperRight)?;
    root.present()?;
    Ok(())
}

/// The impact regimes in the plane of the Weber number (normal impact speed) and the
/// Ohnesorge number, with Mundo et al.'s splashing line, the bounce boundary of each
/// surface, and a run's impacts as dots coloured by what they did.
pub fn impact_regimes(path: &Path, map: &RegimeMap, scene: &str) -> PlotResult {
    let root = SVGBackend::new(path, (900, 620)).into_drawing_area();
    root.fill(&WHITE)?;
    let shown = |v: f64| v > 0.0 && v.is_finite();
    let samples = || map.samples.iter().filter(|s| shown(s.weber) && shown(s.ohnesorge));
    let (we_lo, we_hi) =
        samples().fold((0.1f64, 1e3f64), |(a, b), s| (a.min(s.weber), b.max(s.weber)));
    let (oh_lo, oh_hi) =
        samples().fold((3e-3f64, 0.1f64), |(a, b), s| (a.min(s.ohnesorge), b.max(s.ohnesorge)));
    let mut chart = ChartBuilder::on(&root)
        .caption(format!("Impact regimes ({scene})"), ("sans-serif", 20))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(
            (we_lo / 1.5..we_hi * 1.5).log_scale(),
            (oh_lo / 1.5..oh_hi * 1.5).log_scale(),
        )?;
    chart
        .configure_mesh()
        .x_desc("Weber number of the normal impact speed, rho v_n^2 d / sigma")
        .y_desc("Ohnesorge number, mu / sqrt(rho sigma d)")
        .x_label_formatter(&|v| format!("{v:.0e}"))
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .draw()?;
    let kinds = [
        (RegimeKind::Adheres, "adhered", RGBColor(0, 140, 0)),
        (RegimeKind::Bounces, "bounced", BLUE),
        (RegimeKind::Shatters, "shattered", RED),
    ];
    for (kind, label, colour) in kinds {
        let n = samples().filter(|s| s.regime == kind).count();
        chart
            .draw_series(
                samples()
                    .filter(|s| s.regime == kind)
                    .map(|s| Circle::new((s.weber, s.ohnesorge), 2, colour.mix(0.5).filled())),
            )?
            .label(format!("{label} ({n} impacts)"))
            .legend(move |(x, y)| Circle::new((x + 10, y), 4, colour.filled()));
    }
    let inside = |&(we, oh): &(f64, f64)| {
        (we_lo / 1.5..=we_hi * 1.5).contains(&we) && (oh_lo / 1.5..=oh_hi * 1.5).contains(&oh)
    };
    let splash: Vec<_> = map.splash.iter().copied().filter(inside).collect();
    chart
        .draw_series(LineSeries::new(splash, BLACK.stroke_width(2)))?
        .label("shatter above: K = Oh Re^1.25 = 57.7 (Mundo et al. 1995)")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLACK.stroke_width(2)));
    for (k, b) in map.bounce.iter().enumerate() {
        let colour = PALETTE[(k + 3) % PALETTE.len()];
        let line: Vec<_> = b.points.iter().copied().filter(inside).collect();
        let (theta, names) = (b.contact_angle_deg, &b.surfaces);
        chart
            .draw_series(LineSeries::new(line, colour.stroke_width(2)))?
            .label(format!("bounce right of: {theta:.0} deg ({names}; Mao et al. 1997)"))
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], colour.stroke_width(2)));
    }
    legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
    root.present()?;
    Ok(())
}

/// A tick label to a thousandth of `span`, trailing zeros trimmed. Plotters would print a
/// tick at zero with rounding noise as -0.0, and log ticks as Debug: 0.30000000000000004.
pub fn tick(v: f64, span: f64) -> String {
    let step = 1e-3 * span;
    if v.abs() < step {
        return "0".into();
    }
    let digits = (-step.log10().floor()).clamp(0.0, 17.0) as usize;
    let s = format!("{v:.digits$}");
    if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.').to_string() } else { s }
}

/// A tick label on a log axis: plain decimals down to 0.001, powers of ten below, without
/// the rounding noise plotters' own labels show (0.30000000000000004).
pub fn log_tick(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if v >= 1e-3 {
        // To the tick's own first digit.
        tick(v, 1e3 * v)
    } else {
        format!("{v:.0e}")
    }
}

/// An axis label for a scene key: the key as the user writes it, and the unit its name
/// ends in, typeset (`air.wind.speed_m_s, m/s`).
pub fn key_label(key: &str) -> String {
    let name = key.rsplit('.').next().unwrap_or(key);
    match crate::scene::reference::unit_of_name(name) {
        Some(unit) => format!("{key}, {unit}"),
        None => key.to_string(),
    }
}
