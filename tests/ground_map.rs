//! The ground as a collecting surface: ground.csv holds exactly what the books booked on
//! the ground, cell by cell, and summary.json its coefficients of variation.

mod common;

use common::{dropcast, stderr, write};

const SCENE: &str = r#"seed = 3
droplets = 20000
spray_time_s = 1.0
end_time_s = 30.0
[physics]
effects = ["gravity", "drag"]
[domain]
min_m = [-1.0, -1.0, 0.0]
max_m = [1.0, 1.0, 1.0]
[ground]
z_m = 0.0
cell_mm = 50.0
cv_min_m = [-0.2, -0.4]
cv_max_m = [0.2, 0.4]
[[nozzles]]
parametric = { fan_angle_deg = 110.0, flow_rate_l_min = 1.2, pressure_bar = 3.0, dv10_um = 110.0, dv50_um = 240.0, dv90_um = 400.0 }
position_m = [0.0, 0.0, 0.5]
"#;

fn run(text: &str) -> std::process::Output {
    let dir = tempfile::tempdir().unwrap();
    let scene = write(dir.path(), "ground.toml", text);
    let out = dir.path().join("out");
    let o = dropcast().arg("run").arg(&scene).arg("--out").arg(&out).output().unwrap();
    if o.status.success() {
        let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
        let mut rows = csv::Reader::from_path(out.join("ground.csv")).unwrap();
        let headers = rows.headers().unwrap().clone();
        let col = |name: &str| headers.iter().position(|h| h == name).unwrap();
        let (mut cells, mut area, mut volume, mut droplets) = (0, 0.0, 0.0, 0u64);
        for row in rows.records() {
            let row = row.unwrap();
            cells += 1;
            area += row[col("area_m2")].parse::<f64>().unwrap();
            volume += row[col("volume_m3")].parse::<f64>().unwrap();
            droplets += row[col("droplets")].parse::<u64>().unwrap();
        }
        let s: serde_json::Value = serde_json::from_str(&summary).unwrap();
        let ground = &s["fates"]["ground"];
        assert_eq!(cells, 40 * 40);
        assert!((area - 4.0).abs() < 1e-9, "the cells tile the domain: {area}");
        assert_eq!(droplets, ground["droplets"].as_u64().unwrap());
        // Summed in f64 from rows printed to 17 digits, against the exact books.
        let booked = ground["volume_m3"].as_f64().unwrap();
        assert!((volume / booked - 1.0).abs() < 1e-12, "{volume} vs {booked}");
        let map = &s["ground_map"];
        assert_eq!(map["cell_m"].as_f64(), Some(0.05));
        // A standing fan lays a stripe along Y, thin along X: its deposit varies far more
        // from column to column along X than from row to row along Y.
        let across = map["transverse_cv_percent"].as_f64().unwrap();
        let along = map["longitudinal_cv_percent"].as_f64().unwrap();
        assert!(across > 0.0 && along > 2.0 * across, "{map}");
        assert!(out.join("ground_top.svg").exists());
    }
    o
}

#[test]
fn ground_csv_holds_what_the_books_booked_on_the_ground() {
    let o = run(SCENE);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn bad_ground_maps_are_refused_with_their_key() {
    for (edit, key) in [
        (("cell_mm = 50.0", "cell_mm = 0.5"), "ground.cell_mm"),
        (("cell_mm = 50.0", "cell_mm = -1.0"), "ground.cell_mm"),
        (("cv_min_m = [-0.2, -0.4]", "cv_min_m = [-2.0, -0.4]"), "ground.cv_min_m"),
        (("cv_max_m = [0.2, 0.4]", "cv_max_m = [-0.3, 0.4]"), "ground.cv_max_m"),
        (("cell_mm = 50.0\n", ""), "cv_min_m and cv_max_m need cell_mm"),
    ] {
        let o = run(&SCENE.replace(edit.0, edit.1));
        assert_eq!(o.status.code(), Some(2), "{edit:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(key), "{edit:?}: {}", stderr(&o));
    }
}

#[test]
fn a_cells_standard_error_is_the_spread_between_two_seeds() {
    use dropcast::report::{Timing, report};
    use dropcast::scene::read_scene;
    let scene = read_scene(&common::manifest().join("scenes/boom-steady.toml"))
        .unwrap()
        .with_droplets(200_000)
        .unwrap();
    let cells = |seed: u64| {
        let s = scene.clone().with_seed(seed);
        let world = dropcast::build::world(&s);
        let books = dropcast::spray::simulate(&s, &world, &());
        let r = report(&s, &world, &books, Timing { wall_time_s: 1.0, threads: 1 });
        r.ground.unwrap().cells
    };
    let (a, b) = (cells(1), cells(2));
    // Where both runs put droplets, the squared difference of two independent estimates
    // over the sum of their variances averages 1 when the standard errors are right.
    let ratios: Vec<f64> = a
        .iter()
        .zip(&b)
        .filter(|(x, y)| x.droplets >= 5 && y.droplets >= 5)
        .map(|(x, y)| {
            let d = x.deposit_ul_per_cm2 - y.deposit_ul_per_cm2;
            d * d / (x.deposit_se_ul_per_cm2.powi(2) + y.deposit_se_ul_per_cm2.powi(2))
        })
        .collect();
    assert!(ratios.len() > 5000, "{} cells", ratios.len());
    let mean = ratios.iter().sum::<f64>() / ratios.len() as f64;
    // Over 5000 cells the mean of such ratios has a sampling spread of about 2 %; a
    // standard error off by a factor of 1.2 moves it by 30 %.
    assert!((mean - 1.0).abs() < 0.1, "mean ratio {mean}");
}
