//! `dropcast nozzle fit` as a user runs it: on the shared VisiSize data, and on a plain CSV
//! drawn from a known model; the plain CSV as spreadsheets and instruments export it.

use dropcast::fit::{MeasuredDroplet, read_plain_csv};
use dropcast::nozzle::{DiameterSampler, Family, Measure};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn manifest() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn dropcast(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_dropcast")).args(args).output().unwrap()
}

/// `dropcast nozzle fit --csv` with fixed nozzle settings, writing `m.toml` and the report
/// `r/` into `dir`.
fn fit_csv(input: &Path, dir: &Path, name: &str) -> Output {
    fit_csv_with(input, (&dir.join("m.toml"), &dir.join("r")), name, &[])
}

fn fit_csv_with(
    input: &Path,
    (model, report): (&Path, &Path),
    name: &str,
    more: &[&str],
) -> Output {
    let mut args = vec![
        "nozzle",
        "fit",
        "--csv",
        input.to_str().unwrap(),
        "--generation-plane-mm",
        "200",
        "--pressure-bar",
        "3",
        "--flow-rate-l-min",
        "1.2",
        "--name",
        name,
        "--out",
        model.to_str().unwrap(),
        "--report",
        report.to_str().unwrap(),
    ];
    args.extend_from_slice(more);
    dropcast(&args)
}

/// The nozzle file without what `nozzle fit` writes from the sheet.
fn without_near_field(path: &Path) -> dropcast::scene::NozzleFile {
    let text = std::fs::read_to_string(path).unwrap();
    let mut file: dropcast::scene::NozzleFile = toml::from_str(&text).unwrap();
    file.nozzle.provenance.clear();
    file.near_field = None;
    file.points.iter_mut().for_each(|p| p.birth = None);
    file
}

fn csv_rows(path: &Path) -> Vec<csv::StringRecord> {
    csv::Reader::from_path(path).unwrap().records().map(|r| r.unwrap()).collect()
}

fn column(path: &Path, name: &str) -> usize {
    csv::Reader::from_path(path).unwrap().headers().unwrap().iter().position(|h| h == name).unwrap()
}

#[test]
#[cfg_attr(not(shared_data), ignore = "needs ../shared/data, which a clone has not")]
fn the_shared_measurements_fit_and_reproduce_the_committed_model() {
    let data = manifest().join("../shared/data/nozzles/11003-3bar-visisize");
    let dir = tempfile::tempdir().unwrap();
    let (model, report) = (dir.path().join("fitted.toml"), dir.path().join("report"));
    // The book's command (docs/src/nozzle-fitting.md), with the committed model's name.
    let out = dropcast(&[
        "nozzle",
        "fit",
        "--visisize",
        data.to_str().unwrap(),
        "--pattern",
        "43.5-*-11003-{pos}-2",
        "--generation-plane-mm",
        "305",
        "--pressure-bar",
        "3",
        "--flow-rate-l-min",
        "1.18",
        "--name",
        "110-03 flat fan, 3 bar (fitted to VisiSize measurements)",
        "--out",
        model.to_str().unwrap(),
        "--report",
        report.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));

    // Everything but the provenance (which names the data folder) and the near field
    // (the book's command adds it with `--fan-angle-deg 110 --co-flow-m-s 0.9`, 40 s in
    // release: tests/suite/near_field.rs checks the shipped one) matches the asset.
    assert!(
        without_near_field(&model)
            == without_near_field(&manifest().join("assets/nozzles/11003-3bar-fitted.toml")),
        "the committed fitted model is out of date"
    );

    let points = report.join("fit_points.csv");
    let rows = csv_rows(&points);
    assert_eq!(rows.len(), 33);
    let err = column(&points, "worst_dv_error_percent");
    let errors: Vec<f64> = rows.iter().map(|r| r[err].parse().unwrap()).collect();
    // The issue's target: the fit's DV10, DV50 and DV90 within 3 % of the instrument's at
    // every point.
    assert!(errors.iter().all(|e| *e < 3.0), "{errors:?}");
    // The weighted sample, binned as the instrument bins it, reproduces the instrument's
    // percentiles: the probe-volume weights and the estimator are the instrument's. The
    // report prints 0.1 um, up to 0.3 % of a DV10 of 35 um; we allow 0.5 %.
    for (row, k) in rows.iter().zip(0..) {
        for dv in ["dv10", "dv50", "dv90"] {
            let inst: f64 = row[column(&points, &format!("instrument_{dv}_um"))].parse().unwrap();
            let sample: f64 =
                row[column(&points, &format!("counted_sample_{dv}_um"))].parse().unwrap();
            assert!((sample / inst - 1.0).abs() < 5e-3, "point {k}: {dv} {sample} vs {inst}");
        }
    }

    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(report.join("fit_report.json")).unwrap())
            .unwrap();
    let pooled = summary["pooled_dv50_error_percent"].as_f64().unwrap();
    assert!(pooled.abs() < 3.0, "pooled DV50 off by {pooled} %");
    patternator_matches_the_measured_volume_flux(&points, summary["y_max_mm"].as_f64().unwrap());
    for plot in [
        "cumulative_volume.svg",
        "dv_across_fan.svg",
        "speed_vs_diameter.svg",
        "pooled_spectrum.svg",
    ] {
        assert!(report.join(plot).is_file(), "{plot}");
    }
}

/// The committed patternator scene (the committed model at its measuring plane, 200 000
/// droplets) against the measured volume flux: the flux of each point, linear between
/// points and falling to zero at y_max, integrated over each 50 mm gutter. With 200 000
/// droplets the few coarse ones make each gutter's share noisy by about 5 %; we allow 10 %.
fn patternator_matches_the_measured_volume_flux(points: &Path, y_max_mm: f64) {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("patternator");
    let scene = manifest().join("scenes/patternator-305mm.toml");
    let run = dropcast(&["run", scene.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let (y, q) = (column(points, "y_mm"), column(points, "relative_volume_flux"));
    let mut profile = vec![(-y_max_mm, 0.0)];
    profile.extend(csv_rows(points).iter().map(|r| (r[y].parse().unwrap(), r[q].parse().unwrap())));
    profile.push((y_max_mm, 0.0));
    let flux = |at: f64| {
        profile
            .windows(2)
            .find(|w| (w[0].0..=w[1].0).contains(&at))
            .map_or(0.0, |w| w[0].1 + (at - w[0].0) / (w[1].0 - w[0].0) * (w[1].1 - w[0].1))
    };
    let integral = |from: f64, to: f64| {
        let n = 500;
        (0..n).map(|i| flux(from + (i as f64 + 0.5) * (to - from) / n as f64)).sum::<f64>()
            * (to - from)
            / n as f64
    };
    let total = integral(-y_max_mm, y_max_mm);
    let transverse = out.join("transverse.csv");
    let (center, share) = (column(&transverse, "gutter_center_m"), column(&transverse, "fraction"));
    for row in csv_rows(&transverse) {
        let c = 1e3 * row[center].parse::<f64>().unwrap();
        let measured = integral(c - 25.0, c + 25.0) / total;
        let simulated: f64 = row[share].parse().unwrap();
        if measured > 0.0 {
            assert!(
                (simulated / measured - 1.0).abs() < 0.1,
                "gutter {c} mm: {simulated} vs {measured}"
            );
        } else {
            // Born on the sheet, a few droplets cross the plane beyond the measured edge.
            assert!(simulated < 1e-3, "gutter {c} mm lies beyond y_max: {simulated}");
        }
    }
}

#[test]
fn a_known_model_survives_a_round_trip_through_a_plain_csv() {
    // Three points of log-normal volume spectra, drawn by number as an instrument counts; a
    // regular grid of quantiles instead of random draws, so the sample is the distribution.
    let truth = [(-0.2, 250e-6), (0.0, 180e-6), (0.2, 250e-6)];
    let mut text = String::from("x_mm,y_mm,diameter_um,speed_m_s,angle_deg\n");
    for (y, median) in truth {
        let family = Family::LogNormal { median_m: median, sigma_ln: 0.45 };
        let s = DiameterSampler::new(family, Measure::Volume, 30e-6, 900e-6).unwrap();
        let n = 1_000;
        for i in 0..n {
            let d = s.quantile((i as f64 + 0.5) / n as f64);
            text += &format!(
                "0,{},{},{},{}\n",
                1e3 * y,
                1e6 * d,
                5.0 + 2e4 * d,
                if y == 0.0 { 0.0 } else { 30.0 }
            );
        }
    }
    let dir = tempfile::tempdir().unwrap();
    let (input, model, report) =
        (dir.path().join("drops.csv"), dir.path().join("m.toml"), dir.path().join("r"));
    std::fs::write(&input, text).unwrap();
    let out = fit_csv(&input, dir.path(), "round trip");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let points = report.join("fit_points.csv");
    let (family, dv50) =
        (column(&points, "counted_family"), column(&points, "counted_fit_dv50_um"));
    for (row, (_, median)) in csv_rows(&points).iter().zip(truth) {
        // The volume median is recovered within 1 %, and the family is the log-normal or one
        // that nests it (a mixture, an upper limit far out).
        let got: f64 = row[dv50].parse().unwrap();
        assert!((got / (1e6 * median) - 1.0).abs() < 0.01, "{got} vs {}", 1e6 * median);
        let nests = [
            "log_normal",
            "log_normal_mixture_2",
            "log_normal_mixture_3",
            "log_normal_mixture_4",
            "log_normal_mixture_5",
            "upper_limit_log_normal",
        ];
        assert!(nests.contains(&&row[family]), "{:?}", &row[family]);
    }
    // The model reads back and runs.
    assert!(dropcast::scene::read_nozzle_file(&model).is_ok());

    // Given the sheet, the same fit is calibrated: born where Dombrowski and Johns put the
    // breakup, with the plane's report and figures beside the fit's.
    let (sheeted, plane) = (dir.path().join("sheet.toml"), dir.path().join("plane"));
    let sheet = ["--fan-angle-deg", "110", "--co-flow-m-s", "0", "--check-droplets", "3000"];
    let out = fit_csv_with(&input, (&sheeted, &plane), "round trip", &sheet);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(without_near_field(&sheeted) == without_near_field(&model));
    let calibrated = dropcast::scene::read_nozzle_file(&sheeted).unwrap();
    let dropcast::nozzle::Origin::Sheet(near) = &calibrated.origin else {
        panic!("no near field in {}", sheeted.display())
    };
    let (air, liquid) = (dropcast::physics::Air::default(), dropcast::physics::Liquid::default());
    let speed = dropcast::nozzle::Breakup::sheet_speed_m_s(calibrated.pressure_pa, 0.9, &liquid);
    let expected = dropcast::nozzle::Breakup::dombrowski_johns(
        calibrated.flow_rate_m3_s,
        110f64.to_radians(),
        speed,
        &air,
        &liquid,
    );
    assert!((near.breakup.distance_m - expected.distance_m).abs() < 1e-7, "{near:?}");
    for file in [
        "fit_points.csv",
        "fit_report.json",
        "dv_across_fan.svg",
        "plane_points.csv",
        "plane_classes.csv",
        "near_field.json",
        "plane_dv.svg",
        "plane_speeds.svg",
    ] {
        assert!(plane.join(file).is_file(), "{file}");
    }
    assert_eq!(csv_rows(&plane.join("plane_points.csv")).len(), 3);
}

#[test]
fn a_malformed_csv_names_its_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("bad.csv");
    std::fs::write(&input, "x_mm,y_mm,diameter_um,speed_m_s,angle_deg\n0,0,120,5,1\n0,0,-3,5,1\n")
        .unwrap();
    let out = fit_csv(&input, dir.path(), "x");
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("bad.csv:3") && err.contains("diameter_um"), "{err}");
    assert!(!dir.path().join("m.toml").exists() && !dir.path().join("r").exists());
}

#[test]
fn a_device_given_as_measurements_is_refused_without_reading_it() {
    let dir = tempfile::tempdir().unwrap();
    let out = fit_csv(Path::new("/dev/zero"), dir.path(), "x");
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("/dev/zero") && err.contains("not a regular file"), "{err}");
}

/// Four droplets at three points, with weights, in no order: what every export below holds.
const PLAIN: &str = "x_mm,y_mm,diameter_um,speed_m_s,angle_deg,weight
0,200,310.5,8.25,30,2
0,-200,250,7.5,-30,1.5
0,0,120.25,5,0,1
0,200,95,3.5,12.5,0.5
";

type Read = (Vec<([f64; 2], Vec<MeasuredDroplet>)>, [f64; 2]);

/// `text` read as the plain CSV `name`: each point's position and droplets, and the range.
fn read_text(name: &str, text: &str) -> Result<Read, String> {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(name);
    std::fs::write(&path, text).unwrap();
    let (points, range) = read_plain_csv(&path).map_err(|e| e.to_string())?;
    for p in &points {
        assert!(p.source == path && p.duration == 1.0 && p.report.is_none(), "{p:?}");
    }
    Ok((points.into_iter().map(|p| (p.position_m, p.droplets)).collect(), range))
}

fn reads_as_plain(name: &str, text: &str) {
    assert_eq!(read_text(name, text), read_text("plain.csv", PLAIN), "{text:?}");
}

/// [`PLAIN`] with each field rewritten by `field` and each line ended by `end`.
fn each_field(field: impl Fn(&str) -> String, end: &str) -> String {
    PLAIN.lines().map(|l| l.split(',').map(&field).collect::<Vec<_>>().join(",") + end).collect()
}

/// Asserts that `text`, as `bad.csv`, is refused with a message containing `want`.
fn refused_with(text: &str, want: &str) {
    let err = read_text("bad.csv", text).unwrap_err();
    assert!(err.contains(want), "{err}");
}

#[test]
fn a_plain_csv_reads_as_it_always_has() {
    // The values as the reader before the csv crate computed them, bit for bit: sorted by
    // y, rows at one position one point, the range widened by 0.1 %.
    let droplet = |d: f64, speed_m_s, angle: f64, weight| MeasuredDroplet {
        diameter_m: 1e-6 * d,
        speed_m_s,
        angle_rad: angle.to_radians(),
        weight,
    };
    let want = vec![
        ([0.0, 1e-3 * -200.0], vec![droplet(250.0, 7.5, -30.0, 1.5)]),
        ([0.0, 0.0], vec![droplet(120.25, 5.0, 0.0, 1.0)]),
        ([0.0, 1e-3 * 200.0], vec![droplet(310.5, 8.25, 30.0, 2.0), droplet(95.0, 3.5, 12.5, 0.5)]),
    ];
    let range = [1e-6 * 95.0 * 0.999, 1e-6 * 310.5 * 1.001];
    assert_eq!(read_text("plain.csv", PLAIN).unwrap(), (want.clone(), range));
    // Without the weight column every droplet weighs 1.
    let unweighted: String =
        PLAIN.lines().map(|l| l.rsplit_once(',').unwrap().0.to_string() + "\n").collect();
    let (points, _) = read_text("unweighted.csv", &unweighted).unwrap();
    assert!(points.iter().flat_map(|p| &p.1).all(|d| d.weight == 1.0), "{points:?}");
    assert_eq!(points.len(), want.len());
}

#[test]
fn a_byte_order_mark_is_skipped() {
    reads_as_plain("bom.csv", &format!("\u{feff}{PLAIN}"));
}

#[test]
fn semicolons_with_decimal_commas_read_as_the_plain_file() {
    let european = PLAIN.replace(',', ";").replace('.', ",");
    assert!(european.contains("310,5;8,25"), "{european}");
    reads_as_plain("european.csv", &european);
}

#[test]
fn quoted_names_and_fields_read_as_the_plain_file() {
    let quoted = each_field(|f| format!("\"{f}\""), "\n");
    assert!(quoted.starts_with("\"x_mm\",\"y_mm\""), "{quoted}");
    reads_as_plain("quoted.csv", &quoted);
    // Spaces around the quotes, which csv then reads as text.
    reads_as_plain("spaced-quotes.csv", &quoted.replace(',', " , ").replace('\n', " \n"));
}

#[test]
fn crlf_line_ends_read_as_the_plain_file() {
    reads_as_plain("crlf.csv", &PLAIN.replace('\n', "\r\n"));
}

#[test]
fn tabs_read_as_the_plain_file() {
    reads_as_plain("tabs.tsv", &PLAIN.replace(',', "\t"));
}

#[test]
fn spaces_blank_lines_and_columns_in_any_order_read_as_the_plain_file() {
    let spaced = each_field(|f| format!("  {f} "), "\n\n  \n");
    reads_as_plain("spaced.csv", &spaced);
    // Columns found by name: the plain file's columns in reverse.
    let reversed: String =
        PLAIN.lines().map(|l| l.split(',').rev().collect::<Vec<_>>().join(",") + "\n").collect();
    assert!(reversed.starts_with("weight,angle_deg"), "{reversed}");
    reads_as_plain("reversed.csv", &reversed);
    // Excel in a European locale: all of it at once, with an empty row as `;;;;;`.
    let excel = format!(
        "\u{feff}{}\r\n;;;;;\r\n",
        PLAIN.replace(',', ";").replace('.', ",").replace('\n', "\r\n").replacen(
            "x_mm;y_mm",
            "\"x_mm\";\"y_mm\"",
            1
        )
    );
    reads_as_plain("excel.csv", &excel);
}

#[test]
fn a_header_of_unknown_names_or_separator_is_refused_on_its_line() {
    let text = "x_mm|y_mm|diameter_um|speed_m_s|angle_deg\n0|0|120|5|1\n";
    refused_with(text, "bad.csv:1: no separator in `x_mm|y_mm");
    refused_with(text, "separated by `,`, `;` or tabs");
    let text = "\n\nx_mm,y_mm,diameter,speed_m_s,angle_deg\n0,0,120,5,1\n";
    refused_with(text, "bad.csv:3: unknown column `diameter`");
    refused_with(
        "x_mm;y_mm;diameter_um;speed_m_s\n0;0;120;5\n",
        "bad.csv:1: no `angle_deg` column",
    );
    let text = "x_mm,y_mm,diameter_um,speed_m_s,angle_deg,x_mm\n0,0,120,5,1,0\n";
    refused_with(text, "bad.csv:1: `x_mm` is named twice");
    refused_with("", "bad.csv:1: no header");
}

#[test]
fn a_missing_field_names_its_line_and_column() {
    // Line 4 behind a byte-order mark and a blank line with CRLF ends, where csv's own
    // line count is off.
    refused_with(
        "\u{feff}x_mm,y_mm,diameter_um,speed_m_s,angle_deg,weight\r\n0,0,120,5,1,1\r\n\r\n0,0,120,5,1\r\n",
        "bad.csv:4: expected 6 fields, got 5: no `weight`",
    );
    refused_with(
        "x_mm;y_mm;diameter_um;speed_m_s;angle_deg\n\n\n0;0;120\n",
        "bad.csv:4: expected 5 fields, got 3: no `speed_m_s`, `angle_deg`",
    );
    refused_with(
        "x_mm,y_mm,diameter_um,speed_m_s,angle_deg\n0,0,120,5,1,\n",
        "bad.csv:2: expected 5 fields, got 6",
    );
}

#[test]
fn a_field_not_a_number_names_its_line_and_column() {
    refused_with(
        "x_mm;y_mm;diameter_um;speed_m_s;angle_deg\r\n0;0;120,5;5;1\r\n\r\n \r\n0;0;120;abc;1\r\n",
        "bad.csv:5: speed_m_s: expected a finite number, got `abc`",
    );
    // A decimal comma only where `;` separates the fields.
    refused_with(
        &PLAIN.replace(',', "\t").replace("310.5", "310,5"),
        "bad.csv:2: diameter_um: expected a finite number, got `310,5`",
    );
    refused_with(
        "x_mm,y_mm,diameter_um,speed_m_s,angle_deg\n0,0,\"120,5\",5,1\n",
        "bad.csv:2: diameter_um: expected a finite number, got `120,5`",
    );
    // Out of range and non-finite values as before.
    refused_with(
        "x_mm;y_mm;diameter_um;speed_m_s;angle_deg\n0;0;120;5;inf\n",
        "bad.csv:2: angle_deg: expected a finite number, got `inf`",
    );
    refused_with(
        "angle_deg\tx_mm\ty_mm\tdiameter_um\tspeed_m_s\n1\t0\t0\t120\t-5\n",
        "bad.csv:2: needs diameter_um > 0, speed_m_s >= 0",
    );
}
