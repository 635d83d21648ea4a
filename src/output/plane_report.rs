//! The calibration's report: the measuring plane as the births on the sheet reproduce it,
//! point by point and class by class, against the measured model.

use super::plots::legend;
use super::{OutputError, fail, write_csv};
use crate::fit::{
    COUNTED, PlanePoint, ReproducedPlane, SheetCalibration, within_tolerance, worst_dv_difference,
};
use crate::nozzle::NearField;
use plotters::prelude::*;
use serde::Serialize;
use std::path::Path;

type PlotResult = Result<(), Box<dyn std::error::Error>>;

impl<'a> PlaneReport<'a> {
    /// The report of a calibration from `sheet` and the plane it reproduced.
    pub fn of(sheet: &'a SheetCalibration, plane: &'a ReproducedPlane) -> Self {
        Self {
            near_field: &sheet.calibrated.near_field,
            jet_momentum_n: sheet.jet_momentum_n(),
            iterations: sheet.calibrated.iterations,
            reproduced: &plane.reproduced,
            in_plane: &plane.in_plane,
        }
    }
}

/// What `nozzle calibrate` found, for its report.
pub struct PlaneReport<'a> {
    pub near_field: &'a NearField,
    /// The jet's momentum at the measuring plane in the measuring air, N.
    pub jet_momentum_n: f64,
    pub iterations: usize,
    /// Born on the sheet and flown to the plane.
    pub reproduced: &'a [PlanePoint],
    /// Born in the plane itself (the measured model as it was), with the same draws.
    pub in_plane: &'a [PlanePoint],
}

#[derive(Serialize)]
struct PointRow {
    y_mm: f64,
    droplets: usize,
    point_dv10_um: f64,
    point_dv50_um: f64,
    point_dv90_um: f64,
    in_plane_dv10_um: f64,
    in_plane_dv50_um: f64,
    in_plane_dv90_um: f64,
    reproduced_dv10_um: f64,
    reproduced_dv50_um: f64,
    reproduced_dv90_um: f64,
    worst_dv_difference_percent: f64,
}

#[derive(Serialize)]
struct ClassRow {
    y_mm: f64,
    diameter_um: f64,
    droplets: usize,
    measured_speed_m_s: f64,
    reproduced_speed_m_s: f64,
    difference_percent: f64,
}

#[derive(Serialize)]
struct Summary<'a> {
    breakup_distance_mm: f64,
    breakup_from: &'a str,
    sheet_speed_m_s: f64,
    calibrated_in_co_flow_m_s: f64,
    jet_momentum_at_plane_n: f64,
    iterations: usize,
    /// Points whose reproduced DV10, DV50 and DV90 lie within 3 % of the in-plane births'.
    points_within_3_percent: usize,
    points: usize,
    /// Classes of at least [`COUNTED`] droplets within 5 % (10 % below 100 um).
    classes_within_tolerance: usize,
    classes_counted: usize,
}

pub fn write(dir: &Path, r: &PlaneReport) -> Result<(), OutputError> {
    let um = |m: f64| 1e6 * m;
    let points: Vec<PointRow> = r
        .reproduced
        .iter()
        .zip(r.in_plane)
        .map(|(p, q)| PointRow {
            y_mm: 1e3 * p.position_m[1],
            droplets: p.droplets,
            point_dv10_um: um(p.model_dv_m[0]),
            point_dv50_um: um(p.model_dv_m[1]),
            point_dv90_um: um(p.model_dv_m[2]),
            in_plane_dv10_um: um(q.dv_m[0]),
            in_plane_dv50_um: um(q.dv_m[1]),
            in_plane_dv90_um: um(q.dv_m[2]),
            reproduced_dv10_um: um(p.dv_m[0]),
            reproduced_dv50_um: um(p.dv_m[1]),
            reproduced_dv90_um: um(p.dv_m[2]),
            worst_dv_difference_percent: worst_dv_difference(p, q) * 100.0,
        })
        .collect();
    let classes: Vec<ClassRow> = r
        .reproduced
        .iter()
        .flat_map(|p| {
            p.classes.iter().filter(|c| c.droplets > 0).map(|c| ClassRow {
                y_mm: 1e3 * p.position_m[1],
                diameter_um: um(c.diameter_m),
                droplets: c.droplets,
                measured_speed_m_s: c.measured_m_s,
                reproduced_speed_m_s: c.reproduced_m_s,
                difference_percent: 100.0 * (c.reproduced_m_s / c.measured_m_s - 1.0),
            })
        })
        .collect();
    let counted: Vec<&ClassRow> = classes.iter().filter(|c| c.droplets >= COUNTED).collect();
    let n = r.near_field;
    let summary = Summary {
        breakup_distance_mm: 1e3 * n.breakup.distance_m,
        breakup_from: n.breakup_source.name(),
        sheet_speed_m_s: n.breakup.sheet_speed_m_s,
        calibrated_in_co_flow_m_s: n.co_flow_m_s,
        jet_momentum_at_plane_n: r.jet_momentum_n,
        iterations: r.iterations,
        points_within_3_percent: points
            .iter()
            .filter(|p| p.worst_dv_difference_percent <= 3.0)
            .count(),
        points: points.len(),
        classes_within_tolerance: counted
            .iter()
            .filter(|c| {
                within_tolerance(1e-6 * c.diameter_um, c.measured_speed_m_s, c.reproduced_speed_m_s)
            })
            .count(),
        classes_counted: counted.len(),
    };
    write_csv(&dir.join("plane_points.csv"), &points)?;
    write_csv(&dir.join("plane_classes.csv"), &classes)?;
    let path = dir.join("near_field.json");
    let json = serde_json::to_string_pretty(&summary).map_err(|e| fail(&path, e))?;
    std::fs::write(&path, json + "\n").map_err(|e| fail(&path, e))?;
    let plot = |name: &str, draw: &dyn Fn(&Path) -> PlotResult| {
        let path = dir.join(name);
        draw(&path).map_err(|e| fail(&path, e))
    };
    plot("plane_dv.svg", &|p| dv_across_plane(p, &points))?;
    plot("plane_speeds.svg", &|p| speeds(p, &counted))
}

/// DV10, DV50, DV90 along the fan: the measured model born in its plane against the births
/// on the sheet flown to it.
fn dv_across_plane(path: &Path, points: &[PointRow]) -> PlotResult {
    let sheet: Vec<_> = (points.iter())
        .map(|p| (p.y_mm, [p.reproduced_dv10_um, p.reproduced_dv50_um, p.reproduced_dv90_um]))
        .collect();
    let plane: Vec<_> = (points.iter())
        .map(|p| (p.y_mm, [p.in_plane_dv10_um, p.in_plane_dv50_um, p.in_plane_dv90_um]))
        .collect();
    super::plots::dv_along_fan(
        path,
        "DV10, DV50, DV90 at the measuring plane: measured model (dots), born on the sheet (lines)",
        ("born on the sheet", &sheet),
        &plane,
    )
}

/// Every counted class's mean speed, reproduced against measured, with the tolerance band.
fn speeds(path: &Path, classes: &[&ClassRow]) -> PlotResult {
    let root = SVGBackend::new(path, (760, 700)).into_drawing_area();
    root.fill(&WHITE)?;
    let top = (classes.iter())
        .map(|c| c.measured_speed_m_s.max(c.reproduced_speed_m_s))
        .fold(1.0, f64::max)
        * 1.08;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!("Mean speed per class at the plane ({COUNTED} droplets or more)"),
            ("sans-serif", 18),
        )
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..top, 0.0..top)?;
    chart
        .configure_mesh()
        .x_desc("measured, m/s")
        .y_desc("born on the sheet and flown, m/s")
        .draw()?;
    let grey = RGBColor(150, 150, 150);
    for factor in [0.95, 1.0, 1.05] {
        let style = if factor == 1.0 { BLACK.stroke_width(1) } else { grey.stroke_width(1) };
        chart.draw_series(LineSeries::new([(0.0, 0.0), (top, factor * top)], style))?;
    }
    let within = |c: &&&ClassRow| {
        within_tolerance(1e-6 * c.diameter_um, c.measured_speed_m_s, c.reproduced_speed_m_s)
    };
    for (label, color, inside) in
        [("within 5 % (10 % below 100 µm)", BLUE, true), ("outside", RED, false)]
    {
        let dots = (classes.iter()).filter(|c| within(c) == inside).map(|c| {
            Circle::new((c.measured_speed_m_s, c.reproduced_speed_m_s), 3, color.filled())
        });
        chart
            .draw_series(dots)?
            .label(label)
            .legend(move |(x, y)| Circle::new((x + 10, y), 3, color.filled()));
    }
    legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
    root.present()?;
    Ok(())
}
