//! What can be wrong with measurement files, and how to fix it.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum MeasurementError {
    /// The file or folder could not be read: check the path.
    #[error("{path}: cannot read: {source}")]
    Io { path: PathBuf, source: std::io::Error },

    /// A line does not have the expected form: the message says which field.
    #[error("{path}:{line}: {problem}")]
    Line { path: PathBuf, line: usize, problem: String },

    /// The file lacks a section or value the fit needs.
    #[error("{path}: {problem}")]
    File { path: PathBuf, problem: String },
}

pub(super) fn line_error(
    path: &std::path::Path,
    line: usize,
    problem: impl Into<String>,
) -> MeasurementError {
    MeasurementError::Line { path: path.into(), line, problem: problem.into() }
}

pub(super) fn read(path: &std::path::Path) -> Result<String, MeasurementError> {
    let bytes = crate::input::read_bounded(path, crate::input::MEASUREMENT_LIMIT_BYTES)
        .map_err(|source| MeasurementError::Io { path: path.into(), source })?;
    // Instrument exports are often Windows-1252; the fields read here are ASCII.
    Ok(String::from_utf8_lossy(&bytes).into_owned())
}

/// Parses a finite number from a field, naming the field on failure.
pub(super) fn number(
    path: &std::path::Path,
    line: usize,
    field: &str,
    what: &str,
) -> Result<f64, MeasurementError> {
    number_as(path, line, field, what, field.trim().trim_matches('"'))
}

/// As [`number`], parsing `text`, the field rewritten for the file's locale (a decimal
/// comma), while the message quotes the field as the file has it.
pub(super) fn number_as(
    path: &std::path::Path,
    line: usize,
    field: &str,
    what: &str,
    text: &str,
) -> Result<f64, MeasurementError> {
    match text.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(line_error(
            path,
            line,
            format!("{what}: expected a finite number, got `{}`", field.trim()),
        )),
    }
}
