//! The build script: records the git commit the library is built from, so that a run's
//! provenance names it (`provenance::Build::commit`) without hashing the program each run.
//! A build outside a git checkout records `unknown`; one with uncommitted changes to
//! tracked files, the commit and `-dirty`.
//!
//! It also sets the cfg `shared_data` when the developers' reference data sit beside the
//! repository (`../shared/data`, not part of a clone): the tests that read them are then
//! run, and otherwise reported as ignored rather than passed.

use std::process::Command;

fn main() {
    let git = |args: &[&str]| {
        let out = Command::new("git").args(args).output().ok().filter(|o| o.status.success())?;
        Some(String::from_utf8_lossy(&out.stdout).trim().to_string())
    };
    let commit = match (git(&["rev-parse", "HEAD"]), git(&["status", "--porcelain", "-uno"])) {
        (Some(commit), Some(changes)) if !changes.is_empty() => format!("{commit}-dirty"),
        (Some(commit), _) => commit,
        (None, _) => "unknown".into(),
    };
    println!("cargo:rustc-env=DROPCAST_COMMIT={commit}");
    println!("cargo::rustc-check-cfg=cfg(shared_data)");
    if std::path::Path::new("../shared/data").is_dir() {
        println!("cargo:rustc-cfg=shared_data");
    }
    println!("cargo:rerun-if-changed=../shared/data");
    // Again when a commit is made or checked out, or the tracked files change.
    println!("cargo:rerun-if-changed=src");
    if let Some(dir) = git(&["rev-parse", "--git-dir"]) {
        for file in ["HEAD", "index", "packed-refs"] {
            println!("cargo:rerun-if-changed={dir}/{file}");
        }
        if let Some(branch) = git(&["symbolic-ref", "-q", "HEAD"]) {
            println!("cargo:rerun-if-changed={dir}/{branch}");
        }
    }
}
