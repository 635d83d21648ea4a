//! Writers for a run's outputs, into output folders that are claimed before the run and
//! replaced whole after it (`folder.rs`).

mod colour;
mod fit_report;
mod folder;
mod obj;
mod plane_report;
mod plots;
mod ply;
mod shard;
mod side_view;
mod study_report;
mod sweep_report;
mod top_view;
mod vtu;

pub use folder::{ClaimError, MARKER, OutputFolder, claim_file, write_file};
pub use shard::{
    BOOKS_FILE, RunIdentity, RunWeights, ShardBooks, ShardError, ShardManifest, WEIGHTS_FILE,
    read_shard, read_weights, write_shard, write_weights,
};

use crate::fit::NozzleFit;
use crate::geometry::PlantModel;
use crate::nozzle::Spectrum;
use crate::report::{Film, FilmTables, Report};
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

/// A path refused before anything is written is bad input; a failure to write is not.
impl From<ClaimError> for crate::error::Error {
    fn from(e: ClaimError) -> Self {
        match e {
            ClaimError::Io { .. } => Self::Output(e.to_string()),
            _ => Self::Input(e.to_string()),
        }
    }
}

/// Once a flow has worked, any failure to put its outputs in place is an output error, also
/// a folder that changed under it (the claim is made again before the swap).
impl From<OutputError> for crate::error::Error {
    fn from(e: OutputError) -> Self {
        Self::Output(e.to_string())
    }
}

pub(crate) fn fail(path: &Path, e: impl std::fmt::Display) -> OutputError {
    OutputError::Write { path: path.into(), message: e.to_string() }
}

/// Writes every output of a run's report into its claimed folder, replacing a previous
/// output.
pub fn write_run(folder: OutputFolder, report: &Report) -> Result<(), OutputError> {
    folder.write(|staging| write_all(staging, report))
}

/// Writes the report of a nozzle fit; `model` is the spectrum drawn from the fitted model,
/// for comparison with the pooled measurements, and `plane` the calibration's, when the fit
/// was calibrated.
pub fn write_fit_report(
    folder: OutputFolder,
    fit: &NozzleFit,
    model: &Spectrum,
    plane: Option<&PlaneReport>,
) -> Result<(), OutputError> {
    folder.write(|staging| {
        fit_report::write(staging, fit, model)?;
        plane.map_or(Ok(()), |plane| plane_report::write(staging, plane))
    })
}

pub use plane_report::PlaneReport;

/// Writes the report of a near field's calibration.
pub fn write_plane_report(folder: OutputFolder, report: &PlaneReport) -> Result<(), OutputError> {
    folder.write(|staging| plane_report::write(staging, report))
}

/// Writes the accuracy-cost study.
pub fn write_study(
    folder: OutputFolder,
    rows: &[crate::study::StudyRow],
    laws: &[crate::study::CountLaw],
) -> Result<(), OutputError> {
    folder.write(|staging| study_report::write(staging, rows, laws))
}

/// Writes a sweep's table and figures.
pub fn write_sweep(
    folder: OutputFolder,
    factors: &[crate::sweep::Factor],
    cases: &[crate::sweep::SweepCase],
) -> Result<(), OutputError> {
    folder.write(|staging| sweep_report::write(staging, factors, cases))
}

/// Writes the air study.
pub fn write_air_study(
    folder: OutputFolder,
    taylor: &[crate::study::TaylorRow],
    drying: &[crate::study::EvaporationRow],
) -> Result<(), OutputError> {
    folder.write(|staging| study_report::write_air(staging, taylor, drying))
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

/// A plant seen from the side (SVG), its first line a comment that names dropcast, so that
/// a later `dropcast plant --side-view` may replace it.
pub fn write_side_view(path: &Path, model: &PlantModel, title: &str) -> Result<(), OutputError> {
    let svg = side_view::svg(model, title).map_err(|e| fail(path, e))?;
    write_file(path, &[], |staging| {
        let text = format!("<!-- {title}: drawn by dropcast (`dropcast plant`) -->\n{svg}");
        std::fs::write(staging, text).map_err(|e| fail(path, e))
    })
}

/// Writes one kind of a run's outputs into the staging folder, or nothing when the report
/// has none of it.
type RunWriter = fn(&Path, &Report) -> Result<(), OutputError>;

/// Every kind of output a run writes, in the order written: a new kind is a writer here
/// (its rows or figure made in `report/`, from the books).
const RUN_OUTPUTS: &[RunWriter] = &[
    write_summary,
    |dir, r| {
        r.regimes.as_ref().map_or(Ok(()), |map| {
            let path = dir.join("impacts.svg");
            plots::impact_regimes(&path, map, &r.summary.scene).map_err(|e| fail(&path, e))
        })
    },
    |dir, r| {
        r.transverse.as_ref().map_or(Ok(()), |profile| {
            write_csv(&dir.join("transverse.csv"), &profile.gutters)?;
            let path = dir.join("transverse.svg");
            plots::transverse(&path, profile, &r.summary.scene).map_err(|e| fail(&path, e))
        })
    },
    write_spectra,
    |dir, r| {
        (r.films.iter().filter_map(|f| Some((f, f.tables.as_ref()?))))
            .try_for_each(|(f, t)| write_film(dir, f, t))
    },
    |dir, r| if r.organs.is_empty() { Ok(()) } else { write_canopy(dir, r) },
    |dir, r| match r.optional_outputs.leaves_jsonl {
        true => write_json_lines(&dir.join("leaves.jsonl"), &r.organs),
        false => Ok(()),
    },
    |dir, r| r.droplets.as_ref().map_or(Ok(()), |d| write_csv(&dir.join("droplets.csv"), d)),
    |dir, r| r.ground.as_ref().map_or(Ok(()), |g| write_ground(dir, r, g)),
    |dir, r| match r.bodies.is_empty() {
        true => Ok(()),
        false => write_csv(&dir.join("bodies.csv"), &r.bodies),
    },
    |dir, r| r.drift.as_ref().map_or(Ok(()), |d| write_drift(dir, r, d)),
    |dir, r| {
        r.deposition.as_ref().map_or(Ok(()), |rows| {
            write_csv(&dir.join("deposition.csv"), rows)?;
            let path = dir.join("deposition.svg");
            plots::deposition(&path, rows, &r.summary.scene).map_err(|e| fail(&path, e))
        })
    },
    |dir, r| {
        r.wind.as_ref().map_or(Ok(()), |(wind, rows)| {
            write_csv(&dir.join("wind.csv"), rows)?;
            let path = dir.join("wind.svg");
            plots::wind(&path, wind, rows, &r.summary.scene).map_err(|e| fail(&path, e))
        })
    },
];

/// One JSON object per row, one per line.
fn write_json_lines<T: Serialize>(path: &Path, rows: &[T]) -> Result<(), OutputError> {
    write_buffered(path, |w| {
        rows.iter().try_for_each(|row| {
            serde_json::to_writer(&mut *w, row).map_err(std::io::Error::other)?;
            w.write_all(b"\n")
        })
    })
}

fn write_all(dir: &Path, report: &Report) -> Result<(), OutputError> {
    RUN_OUTPUTS.iter().try_for_each(|write| write(dir, report))
}

fn write_summary(dir: &Path, report: &Report) -> Result<(), OutputError> {
    let path = dir.join("summary.json");
    let mut json = serde_json::to_string_pretty(&report.summary).map_err(|e| fail(&path, e))?;
    json.push('\n');
    std::fs::write(&path, json).map_err(|e| fail(&path, e))
}

/// spectrum.csv and spectrum.svg: the generation spectrum and every target's, binned alike.
fn write_spectra(dir: &Path, report: &Report) -> Result<(), OutputError> {
    let largest = report
        .spectra
        .iter()
        .map(|(_, s)| s.max_diameter())
        .filter(|d| d.is_finite())
        .fold(0.0, f64::max);
    let bins = ((largest / SPECTRUM_BIN_M).floor() as usize + 1).max(1);
    write_csv(&dir.join("spectrum.csv"), &spectrum_rows(report, bins))?;
    let path = dir.join("spectrum.svg");
    plots::spectra(&path, &report.spectra, SPECTRUM_BIN_M, bins).map_err(|e| fail(&path, e))
}

/// drift.csv and drift.svg, airborne.csv for masts, drift_reference.csv and
/// drift_reduction.csv when the field has a reference nozzle.
fn write_drift(
    dir: &Path,
    report: &Report,
    drift: &crate::report::DriftCurve,
) -> Result<(), OutputError> {
    write_csv(&dir.join("drift.csv"), &drift.rows)?;
    if !drift.airborne.is_empty() {
        write_csv(&dir.join("airborne.csv"), &drift.airborne)?;
    }
    if let Some(reference) = &report.reference_drift {
        write_csv(&dir.join("drift_reference.csv"), &reference.rows)?;
    }
    if let Some(reduction) = report.drift_reduction() {
        let rows: Vec<_> = reduction.at.iter().chain(&reduction.summed).cloned().collect();
        write_csv(&dir.join("drift_reduction.csv"), &rows)?;
    }
    let path = dir.join("drift.svg");
    let method = match drift.method {
        crate::scene::FieldMethod::Superposition => "superposed",
        crate::scene::FieldMethod::Direct => "direct",
    };
    let mut curves = vec![(format!("simulated ({method}), with 95 % intervals"), &drift.rows[..])];
    if let Some(reference) = &report.reference_drift {
        curves.push(("reference nozzle".into(), &reference.rows[..]));
    }
    let title = format!("Ground deposit downwind of the field's edge ({})", report.summary.scene);
    plots::drift(&path, &curves, &title).map_err(|e| fail(&path, e))
}

/// ground.csv and ground_top.svg: the ground's deposit map.
fn write_ground(
    dir: &Path,
    report: &Report,
    ground: &crate::report::GroundDeposit,
) -> Result<(), OutputError> {
    write_csv(&dir.join("ground.csv"), &ground.cells)?;
    // Two triangles per cell, each with its cell's deposit.
    let deposit: Vec<f64> = ground.cells.iter().flat_map(|c| [c.deposit_ul_per_cm2; 2]).collect();
    let scale = colour::Scale::of(&deposit, "deposit_ul_per_cm2", report.top_view_scale);
    let path = dir.join("ground_top.svg");
    let title = format!("Deposit on the ground of {}", report.summary.scene);
    top_view::write_svg(&path, &ground.triangles, &deposit, &scale, &title)
        .map(|_| ())
        .map_err(|e| fail(&path, e))
}

/// leaves.csv and leaves.json, a PLY per canopy coloured by deposit (with film files), and
/// the top view.
fn write_canopy(dir: &Path, report: &Report) -> Result<(), OutputError> {
    write_csv(&dir.join("leaves.csv"), &report.organs)?;
    write_csv(&dir.join("ranks.csv"), &report.ranks)?;
    let canopies = || report.films.iter().filter(|f| f.canopy);
    let canopy: Vec<f64> = canopies().flat_map(|f| f.deposit_ul_per_cm2.iter().copied()).collect();
    let scale = colour::Scale::of(&canopy, "deposit_ul_per_cm2", report.top_view_scale);

    for film in canopies() {
        let Some(tables) = &film.tables else { continue };
        let colours: Vec<[u8; 3]> =
            film.deposit_ul_per_cm2.iter().map(|&d| scale.colour(d)).collect();
        let path = dir.join(format!("film_{}.ply", film.target));
        write_buffered(&path, |w| ply::write(w, &film.triangles, &colours, &tables.organ))?;
    }

    let placed = || report.films.iter().filter(|f| f.in_world);
    let triangles: Vec<_> = placed().flat_map(|f| f.triangles.iter().copied()).collect();
    let deposit: Vec<f64> = placed().flat_map(|f| f.deposit_ul_per_cm2.iter().copied()).collect();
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

/// film_<target>.csv and film_<target>.vtu: per-triangle film of one target.
fn write_film(dir: &Path, film: &Film, tables: &FilmTables) -> Result<(), OutputError> {
    let name = &film.target;
    let rows = &tables.rows;
    write_csv(&dir.join(format!("film_{name}.csv")), rows)?;
    let film_um: Vec<f64> = rows.iter().map(|r| r.film_um).collect();
    let droplets: Vec<u64> = rows.iter().map(|r| r.droplets).collect();
    let fields = [
        ("film_um", vtu::Values::Float64(&film_um)),
        ("deposit_ul_per_cm2", vtu::Values::Float64(&film.deposit_ul_per_cm2)),
        ("droplets", vtu::Values::UInt64(&droplets)),
        ("organ", vtu::Values::Int64(&tables.organ)),
    ];
    let path = dir.join(format!("film_{name}.vtu"));
    write_buffered(&path, |w| vtu::write(w, &film.triangles, &fields))
}

/// Writes `path` through a buffer.
fn write_buffered(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> std::io::Result<()>,
) -> Result<(), OutputError> {
    File::create(path)
        .and_then(|f| {
            let mut w = BufWriter::new(f);
            write(&mut w)?;
            w.flush()
        })
        .map_err(|e| fail(path, e))
}

pub(crate) fn write_csv<T: Serialize>(path: &Path, rows: &[T]) -> Result<(), OutputError> {
    let mut w = csv::Writer::from_path(path).map_err(|e| fail(path, e))?;
    for r in rows {
        w.serialize(r).map_err(|e| fail(path, e))?;
    }
    w.flush().map_err(|e| fail(path, e))
}
