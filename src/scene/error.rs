//! What can be wrong with a scene or nozzle file, and how to fix it.

use std::path::PathBuf;

/// An error reading a scene or nozzle file. Every variant names the file.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// The file could not be read: check the path (nozzle files are relative to the scene).
    #[error("{path}: cannot read the file: {source}")]
    Io { path: PathBuf, source: std::io::Error },

    /// The file is not valid TOML, has a key the format does not know, lacks a required key,
    /// or a value has the wrong type. The message gives the line and column.
    #[error("{path}: {message}")]
    Syntax { path: PathBuf, message: String },

    /// A value is out of range or inconsistent with the rest of the scene: change the key.
    #[error("{path}: `{key}` {problem}")]
    Invalid { path: PathBuf, key: String, problem: String },

    /// A line of a model file (OBJ) cannot be read: the message says what is wrong there.
    #[error("{path}:{line}: {problem}")]
    Line { path: PathBuf, line: usize, problem: String },

    /// A file the scene names is wrong: fix that file (or the scene's key).
    #[error("{scene}: `{key}`: {source}")]
    InFile { scene: PathBuf, key: String, source: Box<SceneError> },
}

/// Range checks that turn a bad value into a [`SceneError::Invalid`] naming its key.
pub(super) struct Check<'a> {
    pub path: &'a std::path::Path,
}

type Checked<T> = Result<T, SceneError>;

impl Check<'_> {
    pub fn invalid(&self, key: impl Into<String>, problem: impl Into<String>) -> SceneError {
        SceneError::Invalid { path: self.path.into(), key: key.into(), problem: problem.into() }
    }

    pub fn finite(&self, key: &str, v: f64) -> Checked<f64> {
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.invalid(key, format!("must be a finite number, got {v}")))
        }
    }

    pub fn positive(&self, key: &str, v: f64) -> Checked<f64> {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(self.invalid(key, format!("must be a finite number > 0, got {v}")))
        }
    }

    pub fn non_negative(&self, key: &str, v: f64) -> Checked<f64> {
        if v.is_finite() && v >= 0.0 {
            Ok(v)
        } else {
            Err(self.invalid(key, format!("must be a finite number >= 0, got {v}")))
        }
    }

    /// A value in [lo, hi].
    pub fn within(&self, key: &str, v: f64, lo: f64, hi: f64) -> Checked<f64> {
        if v >= lo && v <= hi {
            Ok(v)
        } else {
            Err(self.invalid(key, format!("must lie in [{lo}, {hi}], got {v}")))
        }
    }

    pub fn point(&self, key: &str, v: [f64; 3]) -> Checked<crate::Vec3> {
        if v.iter().all(|c| c.is_finite()) {
            Ok(crate::Vec3::from_array(v))
        } else {
            Err(self.invalid(key, format!("must have three finite components, got {v:?}")))
        }
    }

    /// Strictly increasing, finite, positive values.
    pub fn increasing(&self, key: &str, v: &[f64]) -> Checked<()> {
        if v.is_empty() {
            return Err(self.invalid(key, "must not be empty"));
        }
        for (i, x) in v.iter().enumerate() {
            self.positive(&format!("{key}[{i}]"), *x)?;
            if i > 0 && *x <= v[i - 1] {
                return Err(self.invalid(
                    key,
                    format!("must increase strictly, but [{i}] = {x} follows {}", v[i - 1]),
                ));
            }
        }
        Ok(())
    }
}
