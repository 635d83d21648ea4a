//! `dropcast nozzle fit` as a user runs it: on the shared VisiSize data, and on a plain CSV
//! drawn from a known model.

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

fn csv_rows(path: &Path) -> Vec<csv::StringRecord> {
    csv::Reader::from_path(path).unwrap().records().map(|r| r.unwrap()).collect()
}

fn column(path: &Path, name: &str) -> usize {
    csv::Reader::from_path(path).unwrap().headers().unwrap().iter().position(|h| h == name).unwrap()
}

#[test]
fn the_shared_measurements_fit_and_reproduce_the_committed_model() {
    let data = manifest().join("../shared/data/nozzles/11003-3bar-visisize");
    if !data.is_dir() {
        eprintln!("skipping: {} not found (../shared is absent)", data.display());
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let (model, report) = (dir.path().join("fitted.toml"), dir.path().join("report"));
    // The README's command, with the committed model's name.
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

    // Everything but the provenance (which names the data folder) matches the asset.
    let strip = |p: &Path| {
        std::fs::read_to_string(p)
            .unwrap()
            .lines()
            .filter(|l| !l.starts_with('#') && !l.starts_with("provenance"))
            .collect::<Vec<_>>()
            .join("\n")
    };
    assert!(
        strip(&model) == strip(&manifest().join("assets/nozzles/11003-3bar-fitted.toml")),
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
    for plot in [
        "cumulative_volume.svg",
        "dv_across_fan.svg",
        "speed_vs_diameter.svg",
        "pooled_spectrum.svg",
    ] {
        assert!(report.join(plot).is_file(), "{plot}");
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
        let n = 10_000;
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
    let out = dropcast(&[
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
        "round trip",
        "--out",
        model.to_str().unwrap(),
        "--report",
        report.to_str().unwrap(),
    ]);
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
}

#[test]
fn a_malformed_csv_names_its_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("bad.csv");
    std::fs::write(&input, "x_mm,y_mm,diameter_um,speed_m_s,angle_deg\n0,0,120,5,1\n0,0,-3,5,1\n")
        .unwrap();
    let out = dropcast(&[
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
        "x",
        "--out",
        dir.path().join("m.toml").to_str().unwrap(),
        "--report",
        dir.path().join("r").to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("bad.csv:3") && err.contains("diameter_um"), "{err}");
    assert!(!dir.path().join("m.toml").exists() && !dir.path().join("r").exists());
}
