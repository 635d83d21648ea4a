//! The library as its users call it: a scene run through the public API gives what the
//! command line writes for it.

use crate::common::{dropcast, manifest, stderr};
use std::process::Command;

#[test]
fn the_per_leaf_example_prints_the_leaves_csv_of_dropcast_run() {
    // `cargo test` builds the examples beside the test binaries' folder.
    let test = std::env::current_exe().unwrap();
    let name = format!("per_leaf{}", std::env::consts::EXE_SUFFIX);
    let example = test.parent().unwrap().parent().unwrap().join("examples").join(name);
    assert!(
        example.exists(),
        "{} is missing: `cargo test` builds it, as does `cargo build --example per_leaf`",
        example.display()
    );
    let scene = manifest().join("scenes/wheat-canopy.toml");
    let printed = Command::new(&example).arg(&scene).arg("5000").output().unwrap();
    assert!(printed.status.success(), "{}", stderr(&printed));
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let ran = dropcast()
        .args(["run".as_ref(), scene.as_os_str(), "--droplets".as_ref(), "5000".as_ref()])
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(ran.status.success(), "{}", stderr(&ran));
    let leaves = std::fs::read(out.join("leaves.csv")).unwrap();
    assert!(leaves.len() > 10_000, "{} bytes of leaves.csv", leaves.len());
    assert!(printed.stdout == leaves, "the example's table differs from leaves.csv");
}
