//! The seed's validation case run as a user runs it: `dropcast run` on the committed scenes,
//! on the fitted nozzle model and on the seed's own setup.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

fn scene(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes").join(name)
}

fn run(scene: &Path, out: &Path, threads: &str) {
    let status = Command::new(env!("CARGO_BIN_EXE_dropcast"))
        .args(["run".as_ref(), scene.as_os_str(), "--out".as_ref(), out.as_os_str()])
        .env("RAYON_NUM_THREADS", threads)
        .output()
        .unwrap();
    assert!(status.status.success(), "{}", String::from_utf8_lossy(&status.stderr));
}

fn summary(out: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

fn csv_column(path: &Path, column: &str) -> Vec<f64> {
    let mut r = csv::Reader::from_path(path).unwrap();
    let i = r.headers().unwrap().iter().position(|h| h == column).unwrap();
    r.records().map(|rec| rec.unwrap()[i].parse().unwrap()).collect()
}

#[test]
fn flat_plate_writes_every_output_balances_and_spreads_as_the_measured_fan() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("flat-plate");
    run(&scene("flat-plate-500mm.toml"), &out, "2");
    for file in [
        "summary.json",
        "transverse.csv",
        "transverse.svg",
        "spectrum.csv",
        "spectrum.svg",
        "film_plate.csv",
        "film_plate.vtu",
    ] {
        assert!(out.join(file).is_file(), "missing {file}");
    }
    assert!(!dir.path().join("flat-plate.partial").exists());

    let s = summary(&out);
    assert_eq!(s["droplets_emitted"], 20_000);
    assert!(f(&s["mass_balance_rel_error"]) <= 1e-9);
    let fates = &s["fates"];
    let total: f64 = ["deposited", "ground", "left_domain", "airborne"]
        .iter()
        .map(|k| f(&fates[k]["fraction"]))
        .sum();
    assert!((total - 1.0).abs() < 1e-12);
    let droplets: u64 = ["deposited", "ground", "left_domain", "airborne"]
        .iter()
        .map(|k| fates[k]["droplets"].as_u64().unwrap())
        .sum();
    assert_eq!(droplets, 20_000);
    // 1.18 L/min for 10 s.
    assert!((f(&s["volume_emitted_m3"]) / (1.18e-3 / 60.0 * 10.0) - 1.0).abs() < 1e-12);

    // The fan keeps widening below the measuring plane, where the model's half spread width
    // is 404 mm (scenes/patternator-305mm.toml), and drag keeps it inside the straight-line
    // projection of the measured fan's edge (y_max 431.8 mm at 305 mm) to 500 mm: 708 mm.
    let half = f(&s["transverse"]["half_spread_width_m"]);
    assert!((0.404..=0.708).contains(&half), "half spread width {half} m");
    for key in ["generation", "plate"] {
        let sp = &s["spectra"][key];
        let (d10, d50, d90) = (f(&sp["dv10_um"]), f(&sp["dv50_um"]), f(&sp["dv90_um"]));
        assert!(10.0 < d10 && d10 < d50 && d50 < d90 && d90 < 1000.0, "{key}: {sp}");
        assert!((f(&sp["relative_span"]) - (d90 - d10) / d50).abs() < 1e-12);
    }
    // Large droplets arrive within about 0.1 s (seed). The finest, 30 um at the instrument's
    // limit, born where the sheet breaks up 31 mm below the orifice, settle most of the
    // 469 mm to the plate at about 2.7 cm/s in still air: some 17 s.
    let arrival = &s["arrival"]["plate"];
    assert!(f(&arrival["largest_droplet_flight_s"]) < 0.1, "{arrival}");
    assert!((10.0..25.0).contains(&f(&arrival["smallest_droplet_flight_s"])), "{arrival}");

    let plate_m3 = f(&fates["deposited"]["targets"]["plate"]["volume_m3"]);
    let gutters = csv_column(&out.join("transverse.csv"), "volume_m3");
    // Rows printed to seven digits, against the exact books.
    assert!((gutters.iter().sum::<f64>() / plate_m3 - 1.0).abs() < crate::common::PRINTED);
    let fraction: f64 = csv_column(&out.join("transverse.csv"), "fraction").iter().sum();
    assert!((fraction - 1.0).abs() < crate::common::PRINTED);
    let header = std::fs::read_to_string(out.join("transverse.csv")).unwrap();
    assert!(header.starts_with("gutter_center_m,volume_m3,deposit_ul_per_cm2,fraction\n"));
    let film = csv_column(&out.join("film_plate.csv"), "volume_m3");
    assert_eq!(film.len(), 2 * 40 * 96);
    assert!((film.iter().sum::<f64>() / plate_m3 - 1.0).abs() < crate::common::PRINTED);
    // Film thickness is volume over area: 1 uL/cm2 is a 10 um film.
    let (um, ul) = (
        csv_column(&out.join("film_plate.csv"), "film_um"),
        csv_column(&out.join("film_plate.csv"), "deposit_ul_per_cm2"),
    );
    // Each printed to seven digits.
    let printed = 2.0 * crate::common::PRINTED;
    assert!(um.iter().zip(&ul).all(|(a, b)| (a - 10.0 * b).abs() <= printed * a.max(1e-30)));
    let vtu =
        String::from_utf8_lossy(&std::fs::read(out.join("film_plate.vtu")).unwrap()).into_owned();
    assert!(vtu.contains("NumberOfCells=\"7680\"") && vtu.contains("Name=\"film_um\""));
}

#[test]
fn the_seed_setup_spreads_and_settles_like_the_seed() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("seed");
    run(&scene("seed-setup-500mm.toml"), &out, "2");
    let s = summary(&out);
    assert!(f(&s["mass_balance_rel_error"]) <= 1e-9);
    // The seed reports about 750 mm; geometry gives 714 mm. Core issue's range: 650-850 mm.
    let half = f(&s["transverse"]["half_spread_width_m"]);
    assert!((0.65..=0.85).contains(&half), "half spread width {half} m");
    // Large droplets arrive within about 0.1 s, the finest need 40 s or more (seed).
    let arrival = &s["arrival"]["plate"];
    assert!(f(&arrival["largest_droplet_flight_s"]) < 0.1, "{arrival}");
    assert!(f(&arrival["smallest_droplet_flight_s"]) > 40.0, "{arrival}");
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    let (one, two) = (dir.path().join("one"), dir.path().join("two"));
    let headwind = scene("flat-plate-500mm-headwind.toml");
    run(&headwind, &one, "1");
    run(&headwind, &two, "2");
    // Seven outputs, what produced them (provenance.json, resolved_scene.toml) and the
    // marker that lists them.
    assert_eq!(crate::common::listing(&one).len(), 10);
    crate::common::same_outputs(&one, &two, "1 and 2 threads");
}

#[test]
fn a_headwind_moves_deposit_off_the_plate_and_downwind() {
    let dir = tempfile::tempdir().unwrap();
    let (still, wind) = (dir.path().join("still"), dir.path().join("wind"));
    run(&scene("flat-plate-500mm.toml"), &still, "2");
    run(&scene("flat-plate-500mm-headwind.toml"), &wind, "2");
    let (s, w) = (summary(&still), summary(&wind));
    assert!(f(&w["mass_balance_rel_error"]) <= 1e-9);
    let plate = |v: &Value| f(&v["fates"]["deposited"]["fraction"]);
    assert!(plate(&w) < plate(&s) - 0.1, "still {} vs wind {}", plate(&s), plate(&w));
    assert!(f(&w["fates"]["ground"]["fraction"]) > 0.1);
    // The fines are the ones blown away: what reaches the plate is coarser.
    let fines = |v: &Value| f(&v["spectra"]["plate"]["percent_volume_below_100um"]);
    assert!(fines(&w) < 0.5 * fines(&s));
}

/// A scene of the fitted 110-03 at 1 m over a 1.0 m x 0.5 m plate at 0.5 m with 25 mm
/// gutters across, in a domain `y_m` wide across the fan; one nozzle per entry of `nozzles_y_m`.
fn boom_over_plate(droplets: usize, y_m: [f64; 2], periodic: bool, nozzles_y_m: &[f64]) -> String {
    let nozzle = crate::common::manifest().join("assets/nozzles/11003-3bar-fitted.toml");
    let nozzles: String = nozzles_y_m
        .iter()
        .enumerate()
        .map(|(k, y)| {
            format!(
                "[[nozzles]]\nname = \"n{k}\"\nfile = \"{}\"\nposition_m = [0.0, {y}, 1.0]\npressure_bar = 3.0\n",
                nozzle.display()
            )
        })
        .collect();
    format!(
        r#"seed = 1
droplets = {droplets}
spray_time_s = 10.0
end_time_s = 60.0
[physics]
effects = ["gravity", "drag"]
[accuracy]
tolerance_m = 1e-4
max_step_s = 1.0
sampling = "volume"
[domain]
min_m = [-1.0, {}, 0.0]
max_m = [1.0, {}, 1.5]
periodic_sides = {periodic}
[ground]
z_m = 0.0
{nozzles}
[[targets]]
kind = "plate"
name = "plate"
center_m = [0.0, 0.0, 0.5]
size_m = [1.0, 0.5]
cell_mm = 25.0
[outputs.transverse]
target = "plate"
gutter_width_mm = 25.0
"#,
        y_m[0], y_m[1]
    )
}

#[test]
fn a_periodic_tile_under_one_nozzle_is_the_middle_of_an_endless_boom() {
    // One nozzle in a tile one nozzle spacing (0.5 m) wide, against the middle 0.5 m of an
    // open boom of seven nozzles, whose fans (about 1.4 m wide at the plate) reach the
    // middle from three nozzles either side.
    let dir = tempfile::tempdir().unwrap();
    let tile = crate::common::write(
        dir.path(),
        "tile.toml",
        &boom_over_plate(20_000, [-0.25, 0.25], true, &[0.0]),
    );
    let boom: Vec<f64> = (-3..=3).map(|k| 0.5 * k as f64).collect();
    let open = crate::common::write(
        dir.path(),
        "open.toml",
        &boom_over_plate(140_000, [-3.0, 3.0], false, &boom),
    );
    let (tile_out, open_out) = (dir.path().join("tile"), dir.path().join("open"));
    run(&tile, &tile_out, "2");
    run(&open, &open_out, "2");
    // Per nozzle: the share of one nozzle's volume in each gutter.
    let per_nozzle = |out: &Path, nozzles: f64| {
        let emitted = f(&summary(out)["volume_emitted_m3"]) / nozzles;
        csv_column(&out.join("transverse.csv"), "volume_m3")
            .iter()
            .map(|v| v / emitted)
            .collect::<Vec<f64>>()
    };
    let (tiled, middle) = (per_nozzle(&tile_out, 1.0), per_nozzle(&open_out, 7.0));
    // Nothing leaves a tile sideways: every droplet lands on the plate that spans it.
    let s = summary(&tile_out);
    assert_eq!(f(&s["fates"]["left_domain"]["fraction"]), 0.0);
    assert!((tiled.iter().sum::<f64>() - 1.0).abs() < crate::common::PRINTED);
    // The boom's middle catches a nozzle's worth: between seeds its total spreads by 1.3 %,
    // and the nozzles beyond the seven would add their far tails (0.5 %).
    let total: f64 = middle.iter().sum();
    assert!((total - 1.0).abs() < 0.03, "the boom's middle caught {total} nozzles' worth");
    // Gutter by gutter: two runs of either setup differ by an L1 of 0.045-0.05 here.
    let l1: f64 = tiled.iter().zip(&middle).map(|(a, b)| (a - b).abs()).sum();
    assert!(l1 < 0.1, "L1 {l1} between the tile and the boom's middle");
}
