//! Scenes simulate the effects they list, and the parametric nozzle keeps its catalogue
//! spectrum.

use serde_json::Value;
use std::path::Path;
use std::process::Command;

fn run_scene(text: &str) -> (tempfile::TempDir, Value) {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("scene.toml");
    std::fs::write(&scene, text).unwrap();
    let out = dir.path().join("out");
    let r = Command::new(env!("CARGO_BIN_EXE_dropcast"))
        .args(["run".as_ref(), scene.as_os_str(), "--out".as_ref(), out.as_os_str()])
        .output()
        .unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let summary =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    (dir, summary)
}

fn parametric() -> String {
    std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/parametric-nozzle.toml"),
    )
    .unwrap()
}

#[test]
fn the_parametric_nozzle_draws_its_catalogue_percentiles() {
    let (_dir, s) = run_scene(&parametric());
    let g = &s["spectra"]["generation"];
    // A two-parameter fit through three percentiles misses each by a few percent; the
    // draw of 20 000 droplets adds about 2 %: 10 % in all.
    for (key, want) in [("dv10_um", 120.0), ("dv50_um", 260.0), ("dv90_um", 450.0)] {
        let got = g[key].as_f64().unwrap();
        assert!((got / want - 1.0).abs() < 0.10, "{key}: {got} vs {want}");
    }
    assert_eq!(s["mass_balance_rel_error"].as_f64(), Some(0.0));
}

#[test]
fn without_drag_the_wind_does_nothing_and_droplets_fly_ballistic() {
    let no_drag =
        parametric().replace(r#"effects = ["gravity", "drag"]"#, r#"effects = ["gravity"]"#);
    let windy = no_drag.replace("[physics]", "[air]\nwind_m_s = [-5.0, 0.0, 0.0]\n\n[physics]");
    let (_a, calm) = run_scene(&no_drag);
    let (_b, wind) = run_scene(&windy);
    assert_eq!(calm["fates"], wind["fates"]);
    assert_eq!(calm["transverse"], wind["transverse"]);
    // Ballistic droplets keep their speed: every one reaches the plate within 0.1 s.
    let a = &calm["arrival"]["plate"];
    assert!(a["flight_s_for_90pct_volume"].as_f64().unwrap() < 0.05, "{a}");
    assert!(a["smallest_droplet_flight_s"].as_f64().unwrap() < 0.1, "{a}");
}

#[test]
fn a_patternator_at_the_generation_plane_catches_every_droplet_as_it_is_born() {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/patternator-305mm.toml"),
    )
    .unwrap()
    .replace("../assets", &format!("{}/assets", env!("CARGO_MANIFEST_DIR")))
    .replace("droplets = 200000", "droplets = 20000");
    let (_dir, s) = run_scene(&text);
    assert_eq!(s["fates"]["deposited"]["droplets"], 20000, "{}", s["fates"]);
    let (g, p) = (&s["spectra"]["generation"], &s["spectra"]["patternator"]);
    assert_eq!(g, p);
}
