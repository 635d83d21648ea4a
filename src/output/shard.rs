//! A shard's books on disk, for `dropcast merge`: `books.bin` holds what the shard ran and
//! its exact books (postcard, after a line naming the format, and the dropcast version and
//! build that wrote it), and `shard.json` the same manifest for people and job scripts.

use super::{OutputError, OutputFolder, fail};
use crate::spray::{Books, Shard};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The file `merge` reads.
pub const BOOKS_FILE: &str = "books.bin";
/// The first line of [`BOOKS_FILE`], before the version that wrote it.
const MAGIC: &str = "dropcast shard books";

/// What a shard ran: enough to read its scene again as it did, and to tell that shards
/// belong to one run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ShardManifest {
    /// The scene file, as an absolute path.
    pub scene: PathBuf,
    /// The run's `--set` settings, `--droplets` and `--seed`.
    pub settings: Vec<String>,
    pub droplets: Option<usize>,
    pub seed: Option<u64>,
    /// A hash of the bytes of every file the scene read: a file changed between the shards
    /// and the merge is refused.
    pub inputs_fingerprint: String,
    pub shard: Shard,
    pub droplets_flown: usize,
    pub wall_time_s: f64,
    pub threads: usize,
}

impl ShardManifest {
    /// Whether `other` is a shard of the same run: the same scene, settings, input files
    /// and number of shards.
    pub fn same_run(&self, other: &Self) -> bool {
        (&self.scene, &self.settings, self.droplets, self.seed)
            == (&other.scene, &other.settings, other.droplets, other.seed)
            && self.inputs_fingerprint == other.inputs_fingerprint
            && self.shard.count() == other.shard.count()
    }
}

/// A shard's books: the scene's, and the reference nozzle's of a drift trial.
#[derive(Debug, Serialize, Deserialize)]
pub struct ShardBooks {
    pub books: Books,
    pub reference: Option<Books>,
}

/// A shard's folder could not be read back.
#[derive(Debug, thiserror::Error)]
pub enum ShardError {
    /// The folder holds no readable books file: give the `--out` folder of a
    /// `dropcast run --shard` that finished.
    #[error("{path}: cannot read: {message}")]
    Read { path: PathBuf, message: String },
    /// The books file was written by another build of dropcast, or is damaged: run the
    /// shards and the merge with the same binary.
    #[error("{path}: {message}")]
    Format { path: PathBuf, message: String },
}

/// Writes a shard's manifest and books into its claimed folder; `build` names the binary
/// (books are read back only by the build that wrote them: their layout follows the code).
pub fn write_shard(
    folder: OutputFolder,
    build: &str,
    manifest: &ShardManifest,
    books: &ShardBooks,
) -> Result<(), OutputError> {
    folder.write(|dir| {
        let path = dir.join("shard.json");
        let json = serde_json::to_string_pretty(manifest).map_err(|e| fail(&path, e))?;
        std::fs::write(&path, json + "\n").map_err(|e| fail(&path, e))?;
        let path = dir.join(BOOKS_FILE);
        let mut bytes = format!("{MAGIC} {}\n", writer(build)).into_bytes();
        let body = postcard::to_stdvec(&(manifest, books)).map_err(|e| fail(&path, e))?;
        bytes.extend_from_slice(&body);
        std::fs::write(&path, bytes).map_err(|e| fail(&path, e))
    })
}

/// Who writes books: the version and the build.
fn writer(build: &str) -> String {
    format!("{} build {build}", env!("CARGO_PKG_VERSION"))
}

/// Reads back the manifest and books a shard wrote into `dir`, if the build `build` wrote
/// them.
pub fn read_shard(dir: &Path, build: &str) -> Result<(ShardManifest, ShardBooks), ShardError> {
    let path = dir.join(BOOKS_FILE);
    let bytes = crate::input::read_bounded(&path, crate::input::SHARD_BOOKS_LIMIT_BYTES)
        .map_err(|e| ShardError::Read { path: path.clone(), message: e.to_string() })?;
    let format = |message: String| ShardError::Format { path: path.clone(), message };
    let line = bytes.iter().position(|&b| b == b'\n').unwrap_or(bytes.len());
    let head = String::from_utf8_lossy(&bytes[..line]);
    let Some(written_by) = head.strip_prefix(MAGIC).map(str::trim) else {
        return Err(format("is not a dropcast shard's books file".into()));
    };
    if written_by != writer(build) {
        return Err(format(format!(
            "was written by dropcast {written_by}, this is dropcast {}",
            writer(build)
        )));
    }
    let body = bytes.get(line + 1..).unwrap_or_default();
    postcard::from_bytes(body).map_err(|e| format(format!("is damaged: {e}")))
}
