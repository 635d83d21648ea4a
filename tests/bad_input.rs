//! Bad input: a clear error naming the file and the key, exit code 2, and no output.

use std::path::{Path, PathBuf};
use std::process::Command;

fn base_scene() -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/seed-setup-500mm.toml");
    let nozzle =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/nozzles/11003-3bar-catalogue.toml");
    std::fs::read_to_string(path)
        .unwrap()
        .replace("../assets/nozzles/11003-3bar-catalogue.toml", &nozzle.to_string_lossy())
}

/// Runs the edited scene; returns stderr after checking the exit code and that no output
/// directory appeared.
fn fails(edit: impl Fn(String) -> String) -> String {
    let dir = tempfile::tempdir().unwrap();
    let scene: PathBuf = dir.path().join("bad.toml");
    std::fs::write(&scene, edit(base_scene())).unwrap();
    let out = dir.path().join("out");
    let result = Command::new(env!("CARGO_BIN_EXE_dropcast"))
        .args(["run".as_ref(), scene.as_os_str(), "--out".as_ref(), out.as_os_str()])
        .output()
        .unwrap();
    assert_eq!(result.status.code(), Some(2), "{}", String::from_utf8_lossy(&result.stdout));
    assert!(!out.exists() && !dir.path().join("out.partial").exists());
    let err = String::from_utf8(result.stderr).unwrap();
    assert!(err.contains("bad.toml"), "names no file: {err}");
    err
}

#[test]
fn the_committed_scene_is_valid() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("good.toml");
    std::fs::write(&scene, base_scene()).unwrap();
    let r = Command::new(env!("CARGO_BIN_EXE_dropcast")).arg("check").arg(&scene).output().unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert!(String::from_utf8_lossy(&r.stdout).contains("7680 triangles"));
}

#[test]
fn unknown_key() {
    let err = fails(|s| s.replace("seed = 1", "seed = 1\ndroplet_count = 5"));
    assert!(err.contains("droplet_count") && err.contains("line"), "{err}");
}

#[test]
fn unknown_effect() {
    let err = fails(|s| {
        s.replace(r#"effects = ["gravity", "drag"]"#, r#"effects = ["gravity", "evaporation"]"#)
    });
    assert!(err.contains("evaporation"), "{err}");
}

#[test]
fn negative_value() {
    let err = fails(|s| s.replace("cell_mm = 25.0", "cell_mm = -25.0"));
    assert!(err.contains("targets[0].cell_mm") && err.contains("> 0"), "{err}");
}

#[test]
fn nan_value() {
    let err = fails(|s| s.replace("density_kg_m3 = 1.204", "density_kg_m3 = nan"));
    assert!(err.contains("air.density_kg_m3") && err.contains("NaN"), "{err}");
}

#[test]
fn target_outside_the_domain() {
    let err = fails(|s| s.replace("size_m = [1.0, 2.4]", "size_m = [1.0, 7.0]"));
    assert!(err.contains("targets[0]") && err.contains("outside the domain"), "{err}");
}

#[test]
fn missing_nozzle_file() {
    let err = fails(|s| s.replace("11003-3bar-catalogue.toml", "no-such-nozzle.toml"));
    assert!(err.contains("no-such-nozzle.toml") && err.contains("cannot read"), "{err}");
}

#[test]
fn tolerance_beyond_the_loosest_allowed() {
    let err = fails(|s| s.replace("tolerance_m = 1e-4", "tolerance_m = 0.5"));
    assert!(err.contains("accuracy.tolerance_m"), "{err}");
}

#[test]
fn pressure_the_nozzle_model_was_not_made_for() {
    let err = fails(|s| s.replace("pressure_bar = 3.0", "pressure_bar = 5.0"));
    assert!(err.contains("nozzles[0].pressure_bar") && err.contains("3 bar"), "{err}");
}

#[test]
fn a_malformed_nozzle_file_is_named_with_its_key() {
    let dir = tempfile::tempdir().unwrap();
    let nozzle =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/nozzles/11003-3bar-catalogue.toml");
    let bad = dir.path().join("bad-nozzle.toml");
    let text = std::fs::read_to_string(nozzle).unwrap().replacen("sd_m_s = [", "sd_m_s = [-", 1);
    std::fs::write(&bad, text).unwrap();
    let err = fails(|s| {
        s.replace(
            &Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("assets/nozzles/11003-3bar-catalogue.toml")
                .to_string_lossy()
                .to_string(),
            &bad.to_string_lossy(),
        )
    });
    assert!(err.contains("nozzles[0].file") && err.contains("bad-nozzle.toml"), "{err}");
    assert!(err.contains("points[0].speed.sd_m_s[0]") && err.contains(">= 0"), "{err}");
}
