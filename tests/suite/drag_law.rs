//! The drag law as a user meets it: through `dropcast trace`.

use serde_json::Value;
use std::path::Path;
use std::process::Command;

fn trace(args: &[&str]) -> Value {
    let out =
        Command::new(env!("CARGO_BIN_EXE_dropcast")).arg("trace").args(args).output().unwrap();
    assert!(out.status.success(), "trace {args:?}: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

fn terminal(diameter_um: f64) -> f64 {
    trace(&[
        "--diameter-um",
        &diameter_um.to_string(),
        "--height-m",
        "0.5",
    ])["terminal_velocity_m_s"]
        .as_f64()
        .unwrap()
}

#[test]
fn terminal_velocities_agree_with_gunn_and_kinzer() {
    // Shipped with the tests (a copy of ../shared/data/terminal-velocity), so that a fresh
    // clone checks the drag law too.
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/gunn_kinzer_1949.csv");
    let text = std::fs::read_to_string(&path).unwrap();
    let mut checked = 0;
    for line in text.lines().filter(|l| !l.starts_with('#') && !l.starts_with("diameter")) {
        let (d_mm, v) = line.split_once(',').unwrap();
        let (d_mm, measured): (f64, f64) = (d_mm.parse().unwrap(), v.parse().unwrap());
        // A sphere correlation: 6 % over 0.2-2 mm; at 0.1 mm the correlation sits about 12 %
        // under the table, hence 15 %. Above 2 mm drops flatten and the law no longer applies.
        let tolerance = match d_mm {
            d if (0.2..=2.0).contains(&d) => 0.06,
            d if (0.09..0.2).contains(&d) => 0.15,
            _ => continue,
        };
        let simulated = terminal(1e3 * d_mm);
        let error = simulated / measured - 1.0;
        assert!(
            error.abs() < tolerance,
            "{d_mm} mm: {simulated} m/s vs {measured} m/s ({error:+.3})"
        );
        checked += 1;
    }
    assert!(checked >= 15, "only {checked} rows checked");
}

#[test]
fn small_droplets_follow_stokes_law() {
    let air = (1.204, 1.818e-5);
    for d_um in [1.0, 3.0, 10.0] {
        let d = 1e-6 * d_um;
        let stokes = 998.0 * 9.80665 * d * d / (18.0 * air.1);
        let simulated = terminal(d_um);
        // Holterman departs from Stokes as Re^0.52: by 0.02 % at 1 um, 0.12 % at 3 um and
        // 0.8 % at 10 um (Re = 0.002).
        let tolerance = if d_um <= 3.0 { 2e-3 } else { 0.01 };
        assert!(
            (simulated / stokes - 1.0).abs() < tolerance,
            "{d_um} um: {simulated} vs Stokes {stokes}"
        );
        assert!(simulated <= stokes, "inertia only slows a droplet below Stokes' speed");
    }
}

#[test]
fn a_droplet_released_at_terminal_speed_falls_at_it() {
    let vt = terminal(100.0);
    let v = format!("0,0,{}", -vt);
    let t = trace(&["--diameter-um", "100", "--height-m", "0.5", "--velocity-m-s", &v]);
    let flight = t["flight_time_s"].as_f64().unwrap();
    assert!((flight * vt / 0.5 - 1.0).abs() < 1e-6, "{flight} s at {vt} m/s");
}

#[test]
fn wind_carries_a_settling_droplet_at_its_own_speed() {
    // Released at rest in a 2 m/s wind, a 50 um droplet takes up the wind within
    // milliseconds: it drifts the wind times the flight time less a lag, and the lag is at
    // most the wind speed times the Stokes relaxation time (drag at Re > 0 only shortens it).
    let t = trace(&["--diameter-um", "50", "--height-m", "1", "--wind-m-s", "2"]);
    let (flight, drift) = (t["flight_time_s"].as_f64().unwrap(), t["drift_m"].as_f64().unwrap());
    let lag = 2.0 * flight - drift;
    let stokes_lag_m = 2.0 * 998.0 * 50e-6f64.powi(2) / (18.0 * 1.818e-5);
    assert!(lag > 0.3 * stokes_lag_m && lag <= stokes_lag_m, "drift {drift} m in {flight} s");
}

#[test]
fn extreme_sizes_trace_without_nan_at_the_loosest_settings() {
    for d in ["1", "2000", "3000"] {
        // 1 um settles 0.5 m in 4.6 hours, beyond the default end time of one.
        let t = trace(&[
            "--end-time-s",
            "86400",
            "--diameter-um",
            d,
            "--height-m",
            "0.5",
            "--velocity-m-s",
            "5,0,-20",
            "--wind-m-s",
            "3",
            "--tolerance-m",
            "0.01",
            "--max-step-s",
            "1",
        ]);
        assert_eq!(t["landed"], Value::Bool(true), "{d} um: {t}");
        for key in ["flight_time_s", "drift_m", "terminal_velocity_m_s"] {
            let v = t[key].as_f64().unwrap_or(f64::NAN);
            assert!(v.is_finite() && v >= 0.0, "{d} um: {key} = {v}");
        }
    }
}
