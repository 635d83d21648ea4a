//! Canopy scenes as a user runs them: per-leaf books that balance, and the outputs.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

fn manifest() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn run(scene: &Path, out: &Path, extra: &[&str]) {
    let r = Command::new(env!("CARGO_BIN_EXE_dropcast"))
        .args(["run".as_ref(), scene.as_os_str(), "--out".as_ref(), out.as_os_str()])
        .args(extra)
        .output()
        .unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
}

fn column(path: &Path, name: &str) -> Vec<f64> {
    let mut r = csv::Reader::from_path(path).unwrap();
    let i =
        r.headers().unwrap().iter().position(|h| h == name).unwrap_or_else(|| panic!("no {name}"));
    r.records().map(|rec| rec.unwrap()[i].parse().unwrap()).collect()
}

#[test]
fn wheat_leaves_add_up_to_the_canopy_and_the_books_balance() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("wheat");
    run(&manifest().join("scenes/wheat-canopy.toml"), &out, &["--droplets", "30000"]);
    for f in [
        "leaves.csv",
        "leaves.json",
        "film_wheat.ply",
        "film_wheat.vtk",
        "deposit_top.png",
        "summary.json",
    ] {
        assert!(out.join(f).is_file(), "{f}");
    }
    let s: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let f = |v: &Value| v.as_f64().unwrap();
    let canopy_m3 = f(&s["fates"]["deposited"]["targets"]["wheat"]["volume_m3"]);
    let leaves_ul: f64 = column(&out.join("leaves.csv"), "volume_ul").iter().sum();
    assert!((leaves_ul / (1e9 * canopy_m3) - 1.0).abs() < 1e-9, "{leaves_ul} uL vs {canopy_m3} m3");
    let upper: f64 = column(&out.join("leaves.csv"), "upper_volume_ul").iter().sum();
    let lower: f64 = column(&out.join("leaves.csv"), "lower_volume_ul").iter().sum();
    assert!(((upper + lower) / leaves_ul - 1.0).abs() < 1e-9);

    let fates = &s["fates"];
    let sum: f64 = ["deposited", "ground", "left_domain", "airborne"]
        .iter()
        .map(|k| f(&fates[k]["volume_m3"]))
        .sum();
    assert!((sum / f(&s["volume_emitted_m3"]) - 1.0).abs() < 1e-12);
    assert!(f(&s["mass_balance_rel_error"]) <= 1e-9);
    let c = &s["canopy"];
    assert!((f(&c["intercepted_fraction"]) - f(&fates["deposited"]["fraction"])).abs() < 1e-12);
    assert!((f(&c["ground_fraction"]) - f(&fates["ground"]["fraction"])).abs() < 1e-12);
    let plants: f64 = c["plants"].as_object().unwrap().values().map(|p| f(&p["volume_ul"])).sum();
    assert!((plants / leaves_ul - 1.0).abs() < 1e-9);
    assert_eq!(c["plants"].as_object().unwrap().len(), 100);

    // 100 plants of 16 organs; the leaf area is the model's, plant by plant.
    let area: f64 = column(&out.join("leaves.csv"), "area_cm2").iter().sum();
    assert_eq!(column(&out.join("leaves.csv"), "area_cm2").len(), 1600);
    assert!((area / (100.0 * 224.3) - 1.0).abs() < 1e-3, "{area}");
    // Coverage is a percentage that grows with the number of stains.
    let cover = column(&out.join("leaves.csv"), "coverage_percent");
    assert!(cover.iter().all(|c| (0.0..=100.0).contains(c)));
    let ply = std::fs::read_to_string(out.join("film_wheat.ply")).unwrap();
    assert!(ply.starts_with("ply\n") && ply.contains("element face 81600"));
}

#[test]
fn the_upper_side_is_the_one_that_faces_up_whatever_the_winding() {
    let dir = tempfile::tempdir().unwrap();
    // A 20 cm square leaf 0.3 m up, written once counter-clockwise (normal up) and once
    // clockwise (normal down), under a nozzle in still air.
    for (name, faces) in [("up", "f 1 2 3\nf 1 3 4\n"), ("down", "f 1 3 2\nf 1 4 3\n")] {
        let obj = dir.path().join(format!("{name}.obj"));
        std::fs::write(
            &obj,
            format!("o leaf\nv -0.1 -0.1 0\nv 0.1 -0.1 0\nv 0.1 0.1 0\nv -0.1 0.1 0\n{faces}"),
        )
        .unwrap();
        let scene = dir.path().join(format!("{name}.toml"));
        let text = format!(
            r#"seed = 1
droplets = 4000
spray_time_s = 1.0
end_time_s = 100.0
[physics]
effects = ["gravity", "drag"]
[domain]
min_m = [-2.0, -2.0, 0.0]
max_m = [2.0, 2.0, 1.5]
[ground]
z_m = 0.0
[[nozzles]]
parametric = {{ fan_angle_deg = 80.0, flow_rate_l_min = 1.0, pressure_bar = 3.0, dv10_um = 120.0, dv50_um = 250.0, dv90_um = 420.0 }}
position_m = [0.0, 0.0, 0.8]
[[targets]]
kind = "canopy"
name = "leaf"
[[targets.plants]]
model = "{}"
position_m = [0.0, 0.0, 0.3]
"#,
            obj.display()
        );
        std::fs::write(&scene, text).unwrap();
        let out = dir.path().join(format!("out-{name}"));
        run(&scene, &out, &[]);
        let upper = column(&out.join("leaves.csv"), "upper_percent");
        let volume = column(&out.join("leaves.csv"), "volume_ul");
        assert!(volume[0] > 0.0 && upper[0] == 100.0, "{name}: {upper:?}");
    }
}

#[test]
fn the_plant_generator_writes_models_that_read_back() {
    let dir = tempfile::tempdir().unwrap();
    for (crop, stage, organ) in
        [("wheat", "45", "tiller1.leaf1"), ("sugar-beet", "18", "leaf1.blade")]
    {
        let out = dir.path().join(format!("{crop}.obj"));
        let r = Command::new(env!("CARGO_BIN_EXE_dropcast"))
            .args(["plant", "--crop", crop, "--bbch", stage, "--out", out.to_str().unwrap()])
            .output()
            .unwrap();
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
        let options = dropcast::scene::ObjOptions {
            unit_m: 1.0,
            up: dropcast::scene::UpAxis::Z,
            split_components: false,
        };
        let model = dropcast::scene::read_obj(&out, options).unwrap();
        assert!(model.organs.iter().any(|o| o.name == organ), "{crop}");
        assert_eq!(model.degenerate_triangles, 0);
        let min_z = model
            .organs
            .iter()
            .flat_map(|o| o.vertices.iter().map(|v| v.z))
            .fold(f64::INFINITY, f64::min);
        assert!(min_z >= 0.0, "{crop} reaches below the soil: {min_z}");
    }
    let r = Command::new(env!("CARGO_BIN_EXE_dropcast"))
        .args([
            "plant",
            "--crop",
            "wheat",
            "--bbch",
            "90",
            "--out",
            dir.path().join("x.obj").to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("BBCH 21 to 69"));
}
