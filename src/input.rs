//! Reading the files a user names: regular files only, and no more than a limit, so that a
//! device (`/dev/zero`), a FIFO or a folder given by mistake fails at once instead of blocking
//! or filling memory.

use std::io::{self, Read};
use std::path::Path;

/// The largest scene or nozzle file (TOML): far above any real one (a fitted nozzle file of
/// 33 points is 30 kB).
pub const TOML_LIMIT_BYTES: u64 = 16 << 20;
/// The largest OBJ model: a scanned field plot of 20 million triangles.
pub const OBJ_LIMIT_BYTES: u64 = 2 << 30;
/// The largest plant architecture table (CSV): a plant has tens of rows.
pub const TABLE_LIMIT_BYTES: u64 = 16 << 20;
/// The largest shard's books: a shard of a canopy of 10^8 triangles, every one hit.
pub const SHARD_BOOKS_LIMIT_BYTES: u64 = 64 << 30;
/// The largest instrument export (one VisiSize particle file, or a plain CSV of droplets).
pub const MEASUREMENT_LIMIT_BYTES: u64 = 1 << 30;

/// The bytes of the regular file at `path`, refused when it is anything else or larger than
/// `limit` bytes.
pub fn read_bounded(path: &Path, limit: u64) -> io::Result<Vec<u8>> {
    // Ask before opening: opening a FIFO blocks until someone writes to it.
    let meta = std::fs::metadata(path)?;
    if !meta.is_file() {
        let kind = if meta.is_dir() { "a folder" } else { "a device, FIFO or socket" };
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("is {kind}, not a regular file"),
        ));
    }
    let too_large = |size: u64| {
        io::Error::new(
            io::ErrorKind::FileTooLarge,
            format!("is {size} bytes, more than the {limit} bytes such a file may have"),
        )
    };
    if meta.len() > limit {
        return Err(too_large(meta.len()));
    }
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    // The file may grow while it is read.
    std::fs::File::open(path)?.take(limit + 1).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > limit {
        return Err(too_large(bytes.len() as u64));
    }
    Ok(bytes)
}

/// A regular file's text, refused as [`read_bounded`] refuses, or when it is not UTF-8.
pub fn read_text_bounded(path: &Path, limit: u64) -> io::Result<String> {
    String::from_utf8(read_bounded(path, limit)?).map_err(|e| {
        let line = 1 + e.as_bytes()[..e.utf8_error().valid_up_to()]
            .iter()
            .filter(|&&b| b == b'\n')
            .count();
        io::Error::new(io::ErrorKind::InvalidData, format!("line {line} is not UTF-8 text"))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn devices_folders_and_oversized_files_are_refused_without_reading_them() {
        let dev = read_bounded(Path::new("/dev/zero"), 1 << 20).unwrap_err();
        assert!(dev.to_string().contains("not a regular file"), "{dev}");
        let dir = tempfile::tempdir().unwrap();
        let folder = read_bounded(dir.path(), 1 << 20).unwrap_err();
        assert!(folder.to_string().contains("a folder"), "{folder}");
        let file = dir.path().join("f");
        std::fs::write(&file, b"0123456789").unwrap();
        assert_eq!(read_bounded(&file, 10).unwrap(), b"0123456789");
        let big = read_bounded(&file, 9).unwrap_err();
        assert_eq!(big.kind(), io::ErrorKind::FileTooLarge);
    }

    #[cfg(unix)]
    #[test]
    fn a_fifo_is_refused_without_blocking() {
        let dir = tempfile::tempdir().unwrap();
        let fifo = dir.path().join("fifo");
        let made = std::process::Command::new("mkfifo").arg(&fifo).status();
        if !made.is_ok_and(|s| s.success()) {
            eprintln!("skipping: mkfifo is not available");
            return;
        }
        let e = read_bounded(&fifo, 1 << 20).unwrap_err();
        assert!(e.to_string().contains("FIFO"), "{e}");
    }
}
