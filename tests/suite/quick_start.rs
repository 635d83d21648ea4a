//! The README's quick start runs as written: its scene is `scenes/quick-start.toml` to the
//! byte, and its commands, run from a folder laid out as a clone is, write the files it
//! tells the user to open.

use crate::common::{dropcast, manifest, stderr};

/// The fenced block that follows the marker line `marker` in `text`, without its fences.
fn block_after<'a>(text: &'a str, marker: &str) -> &'a str {
    let after = &text[text.find(marker).unwrap_or_else(|| panic!("README lacks {marker}"))..];
    let open = after.find("```").expect("a fenced block after the marker");
    let body = &after[open..];
    let body = &body[body.find('\n').unwrap() + 1..];
    &body[..body.find("```").expect("a closed block")]
}

#[test]
fn the_readmes_quick_start_runs_as_written() {
    let readme = std::fs::read_to_string(manifest().join("README.md")).unwrap();
    let scene = std::fs::read_to_string(manifest().join("scenes/quick-start.toml")).unwrap();
    assert_eq!(
        block_after(&readme, "<!-- quick-start: scenes/quick-start.toml -->"),
        scene,
        "the README shows scenes/quick-start.toml verbatim; paste the file in again"
    );
    // A folder laid out as a clone: the commands' relative paths mean what they say.
    let clone = tempfile::tempdir().unwrap();
    for dir in ["scenes", "assets"] {
        std::os::unix::fs::symlink(manifest().join(dir), clone.path().join(dir)).unwrap();
    }
    let commands: Vec<&str> = block_after(&readme, "<!-- quick-start commands -->")
        .lines()
        .filter(|l| !l.trim().is_empty())
        .collect();
    assert_eq!(commands.len(), 2, "{commands:?}");
    for command in &commands {
        let args: Vec<&str> = command
            .strip_prefix("target/release/dropcast ")
            .unwrap_or_else(|| panic!("`{command}` runs the built binary"))
            .split_whitespace()
            .collect();
        let o = dropcast().args(&args).current_dir(clone.path()).output().unwrap();
        assert!(o.status.success(), "`{command}`: {}", stderr(&o));
    }
    assert!(commands[0].contains(" check ") && commands[1].contains(" run "), "{commands:?}");
    // What the README tells the user to open is there, and the plant caught spray.
    let out = clone.path().join("out/quick-start");
    for file in ["leaves.csv", "deposit_top.svg", "film_plant.ply", "film_plant.vtu", "bodies.csv"]
    {
        assert!(out.join(file).is_file(), "{file} missing");
    }
    let summary = crate::common::json(&out.join("summary.json"));
    let deposited = summary["fates"]["deposited"]["fraction"].as_f64().unwrap();
    assert!(deposited > 0.01, "the plant caught {deposited} of the spray");
    let leaves = std::fs::read_to_string(out.join("leaves.csv")).unwrap();
    assert_eq!(leaves.lines().count(), 1 + 12, "12 organs split from the scan's one group");
}
