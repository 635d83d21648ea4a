//! `dropcast trace` within bounds: the scene file's ranges for its flags, an end time, and a
//! step limit it checks before it flies.

use crate::common::{run_within, stderr, stdout};
use serde_json::Value;
use std::process::Output;
use std::time::Duration;

/// `dropcast trace` with `args`; a flight still going after a few seconds fails the test.
fn trace(args: &[&str]) -> Output {
    let args: Vec<&std::ffi::OsStr> =
        std::iter::once("trace").chain(args.iter().copied()).map(|a| a.as_ref()).collect();
    run_within(&args, Duration::from_secs(10))
}

/// The JSON of a trace that succeeded, checked to hold no null (serde_json's NaN).
fn flown(args: &[&str]) -> Value {
    let o = trace(args);
    assert_eq!(o.status.code(), Some(0), "{args:?}: {}", stderr(&o));
    let json: Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert!(all_finite(&json), "{args:?}: {json}");
    json
}

/// The message of a trace that was refused as bad input.
fn refused(args: &[&str]) -> String {
    let o = trace(args);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stdout(&o));
    assert!(stdout(&o).is_empty(), "{args:?}: a refused trace prints no JSON");
    stderr(&o)
}

fn all_finite(v: &Value) -> bool {
    match v {
        Value::Null => false,
        Value::Number(n) => n.as_f64().is_some_and(f64::is_finite),
        Value::Array(a) => a.iter().all(all_finite),
        Value::Object(o) => o.values().all(all_finite),
        _ => true,
    }
}

#[test]
fn a_fall_of_days_is_refused_before_it_starts() {
    // 0.5 um settles at 7.5 um/s: 30 m take 46 days, an hour (the default end) 3.6e7 steps.
    let err = refused(&["--diameter-um", "0.5", "--height-m", "30", "--max-step-s", "1e-4"]);
    assert!(err.contains("--max-steps 1000000 is too few"), "{err}");
    assert!(err.contains("3.600e7 steps") && err.contains("fly at least 3600 s"), "{err}");
    assert!(err.contains("--max-step-s") && err.contains("--end-time-s"), "{err}");
}

#[test]
fn flags_beyond_the_scene_files_bounds_are_refused_by_name() {
    let d = ["--diameter-um", "100", "--height-m", "0.5"];
    for (flag, value, says) in [
        ("--max-step-s", "1e-300", "--max-step-s must lie in [0.000001, 1], got 1e-300"),
        ("--diameter-um", "1e300", "--diameter-um must lie in [0.1, 10000], got 1e300"),
        ("--height-m", "1e7", "--height-m must lie in (0, 1000000]"),
        ("--tolerance-m", "0.5", "--tolerance-m must lie in [1e-12, 0.01]"),
        ("--wind-m-s", "1e4", "--wind-m-s must lie in [-100, 100]"),
        ("--velocity-m-s", "0,0,-1e9", "--velocity-m-s must have each component in"),
        ("--air-density-kg-m3", "1e300", "--air-density-kg-m3 must lie in"),
        ("--liquid-density-kg-m3", "1e-300", "--liquid-density-kg-m3 must lie in"),
        ("--end-time-s", "inf", "--end-time-s must be a finite number > 0"),
        ("--max-steps", "0", "--max-steps must be at least 1"),
    ] {
        let mut args = d.to_vec();
        if flag == "--diameter-um" || flag == "--height-m" {
            let at = args.iter().position(|a| *a == flag).unwrap();
            args[at + 1] = value;
        } else {
            args.extend([flag, value]);
        }
        let err = refused(&args);
        assert!(err.contains(says), "{flag} {value}: {err}");
    }
}

#[test]
fn at_the_end_time_the_droplet_is_airborne_where_it_is() {
    let t = flown(&["--diameter-um", "10", "--height-m", "10", "--end-time-s", "1"]);
    assert_eq!(t["fate"], "airborne", "{t}");
    assert_eq!(t["landed"], false, "{t}");
    assert_eq!(t["stopped_at_step_limit"], false, "{t}");
    assert_eq!(t["flight_time_s"].as_f64(), Some(1.0), "{t}");
    // It settles at 3 mm/s.
    let z = t["position_m"][2].as_f64().unwrap();
    assert!(z > 9.99 && z < 10.0, "{t}");
    assert!(t.get("landing_m").is_none(), "an airborne droplet has landed nowhere: {t}");
}

#[test]
fn the_step_limit_stops_the_flight_airborne() {
    let t = flown(&["--diameter-um", "100", "--height-m", "0.5", "--max-steps", "3"]);
    assert_eq!(t["fate"], "airborne", "{t}");
    assert_eq!(t["stopped_at_step_limit"], true, "{t}");
    assert_eq!(t["steps"], 3, "{t}");
    assert!(t["flight_time_s"].as_f64().unwrap() < 1.0, "{t}");
}

#[test]
fn a_settling_droplet_still_lands() {
    let t = flown(&["--diameter-um", "100", "--height-m", "0.5"]);
    assert_eq!(t["fate"], "ground", "{t}");
    assert_eq!(t["landed"], true, "{t}");
    assert_eq!(t["end_time_s"], 3600.0, "{t}");
    let flight = t["flight_time_s"].as_f64().unwrap();
    // 0.5 m at 0.235 m/s, and the few milliseconds it takes to reach that speed.
    assert!(flight > 0.5 / 0.2351 && flight < 2.2, "{t}");
    assert_eq!(t["landing_m"], serde_json::json!([0.0, 0.0]), "{t}");
    assert_eq!(t["position_m"][2], 0.0, "{t}");
}

#[test]
fn flags_at_their_bounds_give_numbers_or_a_refusal() {
    for args in [
        ["--diameter-um", "0.1", "--height-m", "1e-9", "--max-step-s", "1e-6"],
        ["--diameter-um", "10000", "--height-m", "1e6", "--velocity-m-s", "1000,-1000,1000"],
        ["--diameter-um", "0.1", "--height-m", "0.5", "--air-viscosity-pa-s", "1e-3"],
        ["--diameter-um", "10000", "--height-m", "0.5", "--air-viscosity-pa-s", "1e-6"],
        ["--diameter-um", "10000", "--height-m", "0.5", "--air-density-kg-m3", "0.01"],
        ["--diameter-um", "0.1", "--height-m", "1", "--liquid-density-kg-m3", "100"],
        ["--diameter-um", "5000", "--height-m", "1", "--liquid-density-kg-m3", "20000"],
        ["--diameter-um", "50", "--height-m", "1", "--wind-m-s", "-100"],
    ] {
        let o = trace(&args);
        match o.status.code() {
            Some(0) => {
                let json: Value = serde_json::from_str(&stdout(&o)).unwrap();
                assert!(all_finite(&json), "{args:?}: {json}");
            }
            Some(2) => assert!(stderr(&o).contains("is too few"), "{args:?}: {}", stderr(&o)),
            code => panic!("{args:?}: exit {code:?}: {}", stderr(&o)),
        }
    }
}
