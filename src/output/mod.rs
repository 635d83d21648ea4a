//! Writers for a run's outputs, into output folders that are claimed before the run and
//! replaced whole after it (`folder.rs`).

mod colour;
mod fit_report;
mod folder;
mod obj;
mod plots;
mod ply;
mod study_report;
mod top_view;
mod vtk;

pub use colour::ScaleKind;
pub use folder::{ClaimError, MARKER, OutputFolder, claim_file, write_file};

use crate::fit::NozzleFit;
use crate::geometry::PlantModel;
use crate::report::{Report, Spectrum, film};
use crate::spray::Run;
use serde::Serialize;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Width of the diameter classes of spectrum.csv and spectrum.svg.
const SPECTRUM_BIN_M: f64 = 25e-6;

/// Outputs could not be written.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// A file could not be written: check that the output folder's parent is writable and
    /// that the disk is not full.
    #[error("{path}: cannot write: {message}")]
    Write { path: PathBuf, message: String },
    /// The output path could not be claimed or replaced.
    #[error(transparent)]
    Claim(#[from] ClaimError),
}

pub(crate) fn fail(path: &Path, e: impl std::fmt::Display) -> OutputError {
    OutputError::Write { path: path.into(), message: e.to_string() }
}

/// Writes every output of a run into its claimed folder, replacing a previous output;
/// `top_view` is the colour scale of a canopy's top view.
pub fn write_run(
    folder: OutputFolder,
    run: &Run,
    report: &Report,
    top_view: ScaleKind,
) -> Result<(), OutputError> {
    folder.write(|staging| write_all(staging, run, report, top_view))
}

/// Writes the report of a nozzle fit; `model` is the spectrum drawn from the fitted model,
/// for comparison with the pooled measurements.
pub fn write_fit_report(
    folder: OutputFolder,
    fit: &NozzleFit,
    model: &Spectrum,
) -> Result<(), OutputError> {
    folder.write(|staging| fit_report::write(staging, fit, model))
}

/// Writes the accuracy-cost study.
pub fn write_study(
    folder: OutputFolder,
    rows: &[crate::study::StudyRow],
    laws: &[crate::study::CountLaw],
) -> Result<(), OutputError> {
    folder.write(|staging| study_report::write(staging, rows, laws))
}

/// Writes a plant model as OBJ, replacing only a file dropcast wrote (see [`write_file`]).
pub fn write_plant(path: &Path, model: &PlantModel, comment: &str) -> Result<(), OutputError> {
    write_file(path, &[], |staging| {
        File::create(staging)
            .and_then(|f| {
                let mut w = BufWriter::new(f);
                obj::write(&mut w, model, comment)?;
                w.flush()
            })
            .map_err(|e| fail(path, e))
    })
}

fn write_all(
    dir: &Path,
    run: &Run,
    report: &Report,
    top_view: ScaleKind,
) -> Result<(), OutputError> {
    let path = dir.join("summary.json");
    let mut json = serde_json::to_string_pretty(&report.summary).map_err(|e| fail(&path, e))?;
    json.push('\n');
    std::fs::write(&path, json).map_err(|e| fail(&path, e))?;

    if let Some(profile) = &report.transverse {
        write_csv(&dir.join("transverse.csv"), &profile.gutters)?;
        let path = dir.join("transverse.svg");
        plots::transverse(&path, profile, &report.summary.scene).map_err(|e| fail(&path, e))?;
    }

    let largest = report
        .spectra
        .iter()
        .map(|(_, s)| s.max_diameter())
        .filter(|d| d.is_finite())
        .fold(0.0, f64::max);
    let bins = ((largest / SPECTRUM_BIN_M).floor() as usize + 1).max(1);
    write_csv(&dir.join("spectrum.csv"), &spectrum_rows(report, bins))?;
    let path = dir.join("spectrum.svg");
    plots::spectra(&path, &report.spectra, SPECTRUM_BIN_M, bins).map_err(|e| fail(&path, e))?;

    for (t, name) in run.targets.names().iter().enumerate() {
        write_film(dir, run, t, name)?;
    }
    if !report.organs.is_empty() {
        write_canopy(dir, run, report, top_view)?;
    }
    Ok(())
}

/// leaves.csv and leaves.json, a PLY per canopy coloured by deposit, and the top view.
fn write_canopy(
    dir: &Path,
    run: &Run,
    report: &Report,
    kind: ScaleKind,
) -> Result<(), OutputError> {
    write_csv(&dir.join("leaves.csv"), &report.organs)?;
    let targets = &run.targets;
    let deposit_of =
        |t: u32| film(run.books.triangles[t as usize].total().volume.m3(), targets.area_m2(t)).1;
    let canopy: Vec<u32> =
        targets.organs().iter().flat_map(|o| o.organ.triangles.clone()).collect();
    let scale = colour::Scale::of(
        &canopy.iter().map(|&t| deposit_of(t)).collect::<Vec<_>>(),
        "deposit_ul_per_cm2",
        kind,
    );

    let organ_ids = organ_ids(run);
    for (t, name) in targets.names().iter().enumerate() {
        let range = targets.triangles_of(t);
        if !targets.organs().iter().any(|o| o.target as usize == t) {
            continue;
        }
        let triangles: Vec<_> = range.clone().map(|i| targets.triangle(i)).collect();
        let colours: Vec<[u8; 3]> = range.clone().map(|i| scale.colour(deposit_of(i))).collect();
        let path = dir.join(format!("film_{name}.ply"));
        let file = File::create(&path).map_err(|e| fail(&path, e))?;
        let mut w = BufWriter::new(file);
        ply::write(
            &mut w,
            &triangles,
            &colours,
            &organ_ids[range.start as usize..range.end as usize],
        )
        .and_then(|_| w.flush())
        .map_err(|e| fail(&path, e))?;
    }

    let all: Vec<u32> = (0..targets.triangle_count() as u32).collect();
    let triangles: Vec<_> = all.iter().map(|&i| targets.triangle(i)).collect();
    let deposit: Vec<f64> = all.iter().map(|&i| deposit_of(i)).collect();
    let path = dir.join("deposit_top.svg");
    let title = format!("Deposit on {} seen from above", report.summary.scene);
    let top_view = top_view::write_svg(&path, &triangles, &deposit, &scale, &title)
        .map_err(|e| fail(&path, e))?;

    #[derive(Serialize)]
    struct Leaves<'a> {
        colour_scale: colour::Scale,
        top_view: top_view::TopView,
        organs: &'a [crate::report::OrganRow],
    }
    let path = dir.join("leaves.json");
    let leaves = Leaves { colour_scale: scale, top_view, organs: &report.organs };
    let json = serde_json::to_string_pretty(&leaves).map_err(|e| fail(&path, e))?;
    std::fs::write(&path, json + "\n").map_err(|e| fail(&path, e))
}

/// Each triangle's organ, numbered within its target in the order of leaves.csv; -1 outside
/// organs (plates).
fn organ_ids(run: &Run) -> Vec<i64> {
    let mut ids = vec![-1; run.targets.triangle_count()];
    let mut next = vec![0i64; run.targets.names().len()];
    for o in run.targets.organs() {
        let id = &mut next[o.target as usize];
        ids[o.organ.triangles.start as usize..o.organ.triangles.end as usize].fill(*id);
        *id += 1;
    }
    ids
}

#[derive(Serialize)]
struct SpectrumRow<'a> {
    plane: &'a str,
    diameter_lo_um: f64,
    diameter_hi_um: f64,
    number_fraction: f64,
    volume_fraction: f64,
}

fn spectrum_rows(report: &Report, bins: usize) -> Vec<SpectrumRow<'_>> {
    let mut rows = Vec::new();
    for (plane, s) in report.spectra.iter().filter(|(_, s)| !s.is_empty()) {
        for (k, (n, v)) in s.histogram(SPECTRUM_BIN_M, bins).into_iter().enumerate() {
            rows.push(SpectrumRow {
                plane: plane.as_str(),
                diameter_lo_um: 1e6 * SPECTRUM_BIN_M * k as f64,
                diameter_hi_um: 1e6 * SPECTRUM_BIN_M * (k + 1) as f64,
                number_fraction: n,
                volume_fraction: v,
            });
        }
    }
    rows
}

#[derive(Serialize)]
struct FilmRow {
    triangle: u32,
    centroid_x_m: f64,
    centroid_y_m: f64,
    centroid_z_m: f64,
    area_m2: f64,
    volume_m3: f64,
    film_um: f64,
    deposit_ul_per_cm2: f64,
    droplets: u64,
    front_volume_m3: f64,
    back_volume_m3: f64,
}

/// film_<target>.csv and film_<target>.vtk: per-triangle film of one target.
fn write_film(dir: &Path, run: &Run, t: usize, name: &str) -> Result<(), OutputError> {
    let tri = run.targets.triangles_of(t);
    let (tri_start, tri_end) = (tri.start, tri.end);
    let rows: Vec<FilmRow> = tri
        .clone()
        .map(|i| {
            let d = run.books.triangles[i as usize];
            let [a, b, c] = run.targets.triangle(i);
            let centroid = (a + b + c) / 3.0;
            let area = run.targets.area_m2(i);
            let total = d.total();
            let (film_um, deposit) = film(total.volume.m3(), area);
            FilmRow {
                triangle: i - tri.start,
                centroid_x_m: centroid.x,
                centroid_y_m: centroid.y,
                centroid_z_m: centroid.z,
                area_m2: area,
                volume_m3: total.volume.m3(),
                film_um,
                deposit_ul_per_cm2: deposit,
                droplets: total.droplets,
                front_volume_m3: d.front.volume.m3(),
                back_volume_m3: d.back.volume.m3(),
            }
        })
        .collect();
    write_csv(&dir.join(format!("film_{name}.csv")), &rows)?;

    let triangles: Vec<_> = tri.map(|i| run.targets.triangle(i)).collect();
    let fields = [
        ("film_um", rows.iter().map(|r| r.film_um).collect()),
        ("deposit_ul_per_cm2", rows.iter().map(|r| r.deposit_ul_per_cm2).collect()),
        ("droplets", rows.iter().map(|r| r.droplets as f64).collect()),
        (
            "organ",
            organ_ids(run)[tri_start as usize..tri_end as usize]
                .iter()
                .map(|&o| o as f64)
                .collect(),
        ),
    ];
    let path = dir.join(format!("film_{name}.vtk"));
    let mesh = vtk::CellMesh {
        title: &format!("dropcast film on {name}"),
        triangles: &triangles,
        fields: &fields,
    };
    let file = File::create(&path).map_err(|e| fail(&path, e))?;
    let mut w = BufWriter::new(file);
    vtk::write(&mut w, &mesh).and_then(|_| w.flush()).map_err(|e| fail(&path, e))
}

pub(crate) fn write_csv<T: Serialize>(path: &Path, rows: &[T]) -> Result<(), OutputError> {
    let mut w = csv::Writer::from_path(path).map_err(|e| fail(path, e))?;
    for r in rows {
        w.serialize(r).map_err(|e| fail(path, e))?;
    }
    w.flush().map_err(|e| fail(path, e))
}
