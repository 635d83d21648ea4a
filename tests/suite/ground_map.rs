//! The ground as a collecting surface: ground.csv holds exactly what the books booked on
//! the ground, cell by cell, and summary.json its coefficients of variation.

use crate::common::{PRINTED, VtkFile, dropcast, le, stderr, write};
use std::path::{Path, PathBuf};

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
        // Summed in f64 from rows printed to seven digits, against the exact books.
        let booked = ground["volume_m3"].as_f64().unwrap();
        assert!((volume / booked - 1.0).abs() < PRINTED, "{volume} vs {booked}");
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
        (("z_m = 0.0", "z_m = 0.0\ncrs_wkt = \"\""), "ground.crs_wkt"),
        (("z_m = 0.0", "z_m = 0.0\ncrs_wkt = \"EPSG:32632\""), "ground.crs_wkt"),
        (("z_m = 0.0", &format!("z_m = 0.0\ncrs_wkt = '{}]'", UTM_32N)), "ground.crs_wkt"),
        (("z_m = 0.0", "z_m = 0.0\norigin_easting_m = 1e12"), "ground.origin_easting_m"),
        (("z_m = 0.0", "z_m = 0.0\norigin_northing_m = nan"), "ground.origin_northing_m"),
        (
            (
                "cell_mm = 50.0\ncv_min_m = [-0.2, -0.4]\ncv_max_m = [0.2, 0.4]",
                "origin_easting_m = 1.0",
            ),
            "ground.origin_easting_m",
        ),
    ] {
        let o = run(&SCENE.replace(edit.0, edit.1));
        assert_eq!(o.status.code(), Some(2), "{edit:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(key), "{edit:?}: {}", stderr(&o));
        assert!(stderr(&o).contains("ground.toml"), "names the file: {}", stderr(&o));
    }
}

/// The WKT of WGS 84 / UTM zone 32N (EPSG:32632), as ESRI's .prj files have it.
const UTM_32N: &str = r#"PROJCS["WGS_1984_UTM_Zone_32N",GEOGCS["GCS_WGS_1984",DATUM["D_WGS_1984",SPHEROID["WGS_1984",6378137.0,298.257223563]],PRIMEM["Greenwich",0.0],UNIT["Degree",0.0174532925199433]],PROJECTION["Transverse_Mercator"],PARAMETER["False_Easting",500000.0],PARAMETER["False_Northing",0.0],PARAMETER["Central_Meridian",9.0],PARAMETER["Scale_Factor",0.9996],PARAMETER["Latitude_Of_Origin",0.0],UNIT["Meter",1.0]]"#;

/// Runs `text` into a folder of `dir`, which it returns.
fn run_into(dir: &Path, text: &str) -> PathBuf {
    let scene = write(dir, "ground.toml", text);
    let out = dir.join("out");
    let o = dropcast().arg("run").arg(&scene).arg("--out").arg(&out).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    out
}

#[test]
fn ground_asc_and_vti_hold_the_whole_cells_of_ground_csv_and_prj_its_crs() {
    // 60 mm cells over 2 m: 33 whole cells and one of 20 mm along each axis, which ground.csv
    // has and the rasters leave out.
    let placed = format!(
        "cell_mm = 60.0\norigin_easting_m = 500000.0\norigin_northing_m = 5400000.25\ncrs_wkt = '{UTM_32N}'"
    );
    let dir = tempfile::tempdir().unwrap();
    let out = run_into(dir.path(), &SCENE.replace("cell_mm = 50.0", &placed));
    let mut csv = csv::Reader::from_path(out.join("ground.csv")).unwrap();
    let headers = csv.headers().unwrap().clone();
    let rows: Vec<csv::StringRecord> = csv.records().map(|r| r.unwrap()).collect();
    assert_eq!(rows.len(), 34 * 34);
    let col = |name: &str| headers.iter().position(|h| h == name).unwrap();
    // Row by row along Y, each along X.
    let cell = |i: usize, j: usize, name: &str| rows[34 * j + i][col(name)].to_string();
    let number = |i: usize, j: usize, name: &str| cell(i, j, name).parse::<f64>().unwrap();
    assert!((number(33, 0, "x_center_m") - 0.99).abs() < 1e-9, "the last column is cut");

    let asc = std::fs::read_to_string(out.join("ground.asc")).unwrap();
    let mut lines = asc.lines();
    let header: Vec<&str> = lines.by_ref().take(6).collect();
    let expected = [
        "ncols 33",
        "nrows 33",
        "xllcorner 499999",
        "yllcorner 5399999.25",
        "cellsize 0.06",
        "NODATA_value -9999",
    ];
    assert_eq!(header, expected);
    let grid: Vec<Vec<&str>> = lines.map(|l| l.split(' ').collect()).collect();
    assert_eq!(grid.len(), 33);
    let mut deposited = 0;
    // From north (the largest Y) to south, each row from west to east: ground.csv's text.
    for (r, row) in grid.iter().enumerate() {
        assert_eq!(row.len(), 33, "row {r}");
        let j = 32 - r;
        for (i, value) in row.iter().enumerate() {
            assert_eq!(*value, cell(i, j, "deposit_ul_per_cm2"), "cell {i}, {j}");
            assert!((number(i, j, "y_center_m") - (-1.0 + 0.06 * (j as f64 + 0.5))).abs() < 1e-9);
            deposited += usize::from(value.parse::<f64>().unwrap() > 0.0);
        }
    }
    assert!(deposited > 50, "{deposited} cells with deposit");
    assert_eq!(std::fs::read_to_string(out.join("ground.prj")).unwrap(), UTM_32N);

    // The same cells in the scene's frame, where the films' grids lie.
    let vti = VtkFile::read(&out.join("ground.vti"), "ImageData");
    let image = vti.tag("ImageData");
    assert_eq!(image["WholeExtent"], "0 33 0 33 0 0");
    assert_eq!(image["Origin"], "-1 -1 0");
    assert_eq!(image["Spacing"], "0.06 0.06 0.06");
    assert_eq!(vti.tag("Piece")["Extent"], "0 33 0 33 0 0");
    let whole = |name: &str| -> Vec<f64> {
        (0..33)
            .flat_map(|j| (0..33).map(move |i| (i, j)))
            .map(|(i, j)| number(i, j, name))
            .collect()
    };
    let printed = |csv: &[f64], exact: &[f64]| {
        csv.len() == exact.len()
            && csv.iter().zip(exact).all(|(c, e)| (c - e).abs() <= PRINTED * e.abs())
    };
    for name in ["deposit_ul_per_cm2", "deposit_se_ul_per_cm2"] {
        let values = le(vti.array(name, "Float64"), f64::from_le_bytes);
        assert!(printed(&whole(name), &values), "{name}");
    }
    let droplets = le(vti.array("droplets", "UInt64"), u64::from_le_bytes);
    let whole_droplets: Vec<u64> = whole("droplets").iter().map(|&d| d as u64).collect();
    assert_eq!(droplets, whole_droplets);
}

#[test]
fn a_ground_map_off_the_map_has_no_prj_and_its_origin_at_the_scenes() {
    let dir = tempfile::tempdir().unwrap();
    let out = run_into(dir.path(), SCENE);
    assert!(!out.join("ground.prj").exists(), "a .prj only with ground.crs_wkt");
    let asc = std::fs::read_to_string(out.join("ground.asc")).unwrap();
    assert!(
        asc.starts_with("ncols 40\nnrows 40\nxllcorner -1\nyllcorner -1\ncellsize 0.05\n"),
        "{asc}"
    );
    let vti = VtkFile::read(&out.join("ground.vti"), "ImageData");
    assert_eq!(vti.tag("ImageData")["WholeExtent"], "0 40 0 40 0 0");
    // Without cells, no map and no raster.
    let dir = tempfile::tempdir().unwrap();
    let plain =
        SCENE.replace("cell_mm = 50.0\ncv_min_m = [-0.2, -0.4]\ncv_max_m = [0.2, 0.4]\n", "");
    let out = run_into(dir.path(), &plain);
    for file in ["ground.csv", "ground.asc", "ground.vti", "ground.prj"] {
        assert!(!out.join(file).exists(), "{file}");
    }
}

#[test]
fn a_cells_standard_error_is_the_spread_between_two_seeds() {
    use dropcast::report::{Timing, report};
    use dropcast::scene::read_scene;
    let scene = read_scene(&crate::common::manifest().join("scenes/boom-steady.toml"))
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
