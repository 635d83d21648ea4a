//! Field drift trials: the superposed drift curve equals the whole boom flown directly, the
//! collectors' books balance exactly, still air carries nothing past the fan, bad fields are
//! refused by key, and sweeps give the same table on any thread count.

use crate::common::{dropcast, json, manifest, scene_text, stderr, write};
use dropcast::report::{BASIC_DRIFT_FIELD_CROPS, DriftCurve, drift_curve};
use dropcast::scene::{Scene, read_scene};
use dropcast::spray::{Books, Volume, simulate};
use std::path::Path;

/// drift-boom.toml over a narrower strip (4 m: 8 nozzles) with wide collectors, so that a
/// debug build gets a usable curve from a few thousand droplets.
fn small_field(dir: &Path, name: &str, edit: impl Fn(String) -> String) -> Scene {
    let text = scene_text("drift-boom.toml")
        .replace("depth_m = 20.0", "depth_m = 4.0")
        .replace(
            "collectors_m = [1, 2, 3, 5, 10, 15, 20, 30, 50]",
            "collectors_m = [1, 2, 3, 5, 10]",
        )
        .replace("collector_width_m = 0.5", "collector_width_m = 1.0")
        .replace("end_time_s = 300.0", "end_time_s = 30.0")
        // Superposition is exact for the same air under every nozzle; the fans' jets are
        // not (the flown nozzle does not see its neighbours': docs/src/field-drift.md).
        .replace(", \"entrained_air\"]", "]");
    read_scene(&write(dir, name, &edit(text))).unwrap()
}

fn fly(scene: &Scene) -> (Books, DriftCurve) {
    let world = dropcast::build::world(scene);
    let books = simulate(scene, &world, &());
    let curve = drift_curve(scene, &books).expect("a field scene has a drift curve");
    (books, curve)
}

/// The standard error behind a 95 % interval's upper bound, which is never clipped.
fn se(ci_high: f64, value: f64) -> f64 {
    (ci_high - value) / 1.959_964
}

#[test]
fn superposition_equals_the_direct_run_within_statistical_error() {
    let dir = tempfile::tempdir().unwrap();
    let superposed =
        small_field(dir.path(), "s.toml", |t| t.replace("droplets = 400000", "droplets = 12000"));
    let direct = small_field(dir.path(), "d.toml", |t| {
        t.replace("droplets = 400000", "droplets = 48000")
            .replace("method = \"superposition\"", "method = \"direct\"")
    });
    assert_eq!((superposed.nozzles().len(), direct.nozzles().len()), (1, 8));
    let (_, s) = fly(&superposed);
    let (_, d) = fly(&direct);
    // Each collector and each mast band: within 4 combined standard errors (a false alarm
    // about once in 16 000 readings), and the curve must be measured, not empty.
    for (a, b) in s.rows.iter().zip(&d.rows) {
        let sa = se(a.ci_high, a.deposit_percent_of_dose);
        let sb = se(b.ci_high, b.deposit_percent_of_dose);
        let (x, y) = (a.deposit_percent_of_dose, b.deposit_percent_of_dose);
        assert!(x > 0.0 && sa < 0.25 * x, "{} m: {x} +- {sa}", a.distance_m);
        assert!(
            (x - y).abs() < 4.0 * sa.hypot(sb),
            "{} m: superposed {x} +- {sa}, direct {y} +- {sb}",
            a.distance_m
        );
    }
    assert!(s.airborne.len() == 10 && s.airborne.len() == d.airborne.len());
    for (a, b) in s.airborne.iter().zip(&d.airborne).take(4) {
        let sa = se(a.ci_high, a.flux_percent_of_dose);
        let sb = se(b.ci_high, b.flux_percent_of_dose);
        let (x, y) = (a.flux_percent_of_dose, b.flux_percent_of_dose);
        assert!(x > 0.0, "band from {} m: {x}", a.band_low_m);
        assert!(
            (x - y).abs() < 4.0 * sa.hypot(sb),
            "band from {} m: superposed {x} +- {sa}, direct {y} +- {sb}",
            a.band_low_m
        );
    }
}

#[test]
fn a_strip_sprayed_in_passes_drifts_as_one_boom_and_each_pass_sprays_in_its_turn() {
    let dir = tempfile::tempdir().unwrap();
    let direct = |name: &str, swath: &str| {
        small_field(dir.path(), name, |t| {
            t.replace("droplets = 400000", "droplets = 24000")
                .replace("method = \"superposition\"", "method = \"direct\"")
                .replace("speed_m_s = 2.0", &format!("speed_m_s = 2.0\nswath_m = {swath}"))
        })
    };
    let (one, two) = (direct("one.toml", "4.0"), direct("two.toml", "2.0").keeping_droplets());
    assert_eq!((one.field().unwrap().passes, two.field().unwrap().passes), (1, 2));
    let (_, a) = fly(&one);
    let world = dropcast::build::world(&two);
    let books = simulate(&two, &world, &());
    let b = drift_curve(&two, &books).unwrap();
    // The air is steady: two passes deposit what one boom as wide as the strip does.
    for (x, y) in a.rows.iter().zip(&b.rows) {
        let (sa, sb) =
            (se(x.ci_high, x.deposit_percent_of_dose), se(y.ci_high, y.deposit_percent_of_dose));
        let (u, v) = (x.deposit_percent_of_dose, y.deposit_percent_of_dose);
        assert!(
            (u - v).abs() < 4.0 * sa.hypot(sb),
            "{} m: one pass {u} +- {sa}, two {v} +- {sb}",
            x.distance_m
        );
    }
    // The pass at the edge (nozzles 0-3) sprays first going out along +Y, the second
    // (nozzles 4-7) after it, coming back.
    let half = 0.5 * two.spray_time_s();
    for (birth, _) in books.droplets.as_ref().unwrap() {
        let (first, t) = (birth.nozzle < 4, birth.time_s);
        assert!(if first { t <= half } else { t >= half }, "nozzle {} born at {t} s", birth.nozzle);
        // Born where the boom is: out along +Y at 2 m/s, then back from the track's end.
        let track_y = if first { 2.0 * t } else { 2.0 * half - 2.0 * (t - half) };
        assert!((birth.position.y - track_y).abs() < 0.5, "{birth:?}");
    }
}

#[test]
fn the_books_balance_with_the_collectors() {
    let dir = tempfile::tempdir().unwrap();
    // Curtains up to the domain's top, so that every droplet that ends beyond a mast has
    // crossed it, once more downwind than upwind.
    let scene = small_field(dir.path(), "b.toml", |t| {
        t.replace("droplets = 400000", "droplets = 3000")
            .replace("method = \"superposition\"", "method = \"direct\"")
            .replace("masts_m = [5.0]", "masts_m = [2.0, 5.0]")
            .replace("mast_top_m = 5.0", "mast_top_m = 50.0")
    })
    .keeping_droplets();
    let world = dropcast::build::world(&scene);
    let books = simulate(&scene, &world, &());
    let drift = books.drift.as_ref().unwrap();
    assert_eq!(books.mass_balance_rel_error(), 0.0);
    // The ground line holds every droplet that reached the ground, to the unit.
    let line = drift.line.iter().fold(Volume::default(), |a, &v| a + v);
    assert_eq!(line, books.ground.volume);
    // Each mast's net dose is that of the droplets that ended beyond it, to the unit.
    let bands = drift.layout.bands;
    for (m, distance) in [2.0, 5.0].into_iter().enumerate() {
        let net = |v: &[Volume]| {
            v[m * bands..(m + 1) * bands].iter().fold(Volume::default(), |a, &x| a + x)
        };
        let (down, up) = (net(&drift.downwind), net(&drift.upwind));
        let beyond = books
            .droplets
            .as_ref()
            .unwrap()
            .iter()
            .filter(|(_, o)| o.position.x > distance)
            .fold(Volume::default(), |a, (b, _)| a + b.volume);
        assert!(beyond > Volume::default(), "{distance} m: nothing got there");
        assert_eq!(down.saturating_sub(up), beyond, "{distance} m: the curtain's net dose");
        assert!(up <= down);
    }
}

#[test]
fn a_field_sprayed_in_still_air_has_no_deposit_beyond_the_fans_reach() {
    let dir = tempfile::tempdir().unwrap();
    for method in ["superposition", "direct"] {
        let scene = small_field(dir.path(), "still.toml", |t| {
            t.replace("droplets = 400000", "droplets = 4000")
                .replace("method = \"superposition\"", &format!("method = \"{method}\""))
                .replace(
                    "[air.wind]\nprofile = \"log\"\nspeed_m_s = 3.0",
                    "[air.wind]\nprofile = \"log\"\nspeed_m_s = 0.0",
                )
                .replace("\"turbulence\", ", "")
        });
        let (books, curve) = fly(&scene);
        // The edge nozzle stands 0.25 m inside the edge and its fan reaches the ground at
        // most 0.5 m x tan 55 deg = 0.71 m from it: nothing lands 0.5 m past the edge, where
        // the first collector's strip begins.
        let drift = books.drift.as_ref().unwrap();
        let farthest = (0..drift.layout.bins)
            .filter(|&j| drift.line[j] > Volume::default())
            .map(|j| drift.layout.x0_m + (j + 1) as f64 * drift.layout.bin_m)
            .fold(f64::MIN, f64::max);
        assert!(farthest > 0.0 && farthest <= 0.5, "{method}: deposit reaches {farthest} m");
        for r in &curve.rows {
            assert_eq!((r.deposit_percent_of_dose, r.ci_high), (0.0, 0.0), "{method}: {r:?}");
        }
        assert!(curve.airborne.iter().all(|a| a.flux_percent_of_dose == 0.0));
        // Residues of a few micrometres still hang in the air; none went anywhere.
        assert_eq!(books.left_domain.droplets, 0, "{method}");
    }
}

#[test]
#[cfg_attr(not(shared_data), ignore = "needs ../shared/data, which a clone has not")]
fn the_basic_drift_values_are_the_shared_table() {
    let path = manifest().join("../shared/data/drift/jki_basic_drift_values_field_crops.csv");
    let text = std::fs::read_to_string(&path).unwrap();
    let table: Vec<(f64, f64)> = text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("distance"))
        .map(|l| {
            let (d, v) = l.split_once(',').unwrap();
            (d.trim().parse().unwrap(), v.trim().parse().unwrap())
        })
        .collect();
    assert_eq!(table, BASIC_DRIFT_FIELD_CROPS);
}

#[test]
fn bad_fields_are_refused_by_key() {
    let dir = tempfile::tempdir().unwrap();
    let cases: [(&str, &str, &str, &str); 6] = [
        (
            "nozzle_spacing_m = 0.5",
            "nozzle_spacing_m = 0.3",
            "field.boom.nozzle_spacing_m",
            "whole number",
        ),
        (
            "collector_width_m = 0.5",
            "collector_width_m = 2.5",
            "field.collector_width_m",
            "reaches into the field",
        ),
        // The fitted nozzle's sheet breaks up 31 mm below its orifice: any boom height the
        // field allows keeps its births above the ground (tests/suite/near_field.rs).
        ("height_m = 0.5", "height_m = 0.02", "field.boom.height_m", "must lie in [0.05, 10]"),
        (
            "[ground]",
            "[domain]\nmin_m = [0, 0, 0]\nmax_m = [1, 1, 1]\n\n[ground]",
            "domain",
            "implied by [field]",
        ),
        ("masts_m = [5.0]", "masts_m = [5.0, 2.0]", "field.masts_m", "increase strictly"),
        (
            "[ground]",
            "[[targets]]\nkind = \"plate\"\nname = \"dish\"\ncenter_m = [2, 0, 0.01]\nsize_m = [0.1, 0.1]\ncell_mm = 50\n\n[ground]",
            "field.method",
            "method = \"direct\"",
        ),
    ];
    for (from, to, key, problem) in cases {
        let text = scene_text("drift-boom.toml").replace(from, to);
        let path = write(dir.path(), "bad.toml", &text);
        let o = dropcast().args(["check".as_ref(), path.as_os_str()]).output().unwrap();
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{to}: {err}");
        assert!(
            err.contains("bad.toml") && err.contains(key) && err.contains(problem),
            "{to}: expected `{key}` {problem}: {err}"
        );
    }
}

#[test]
fn sweeps_are_reproducible_on_any_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    let text = scene_text("drift-boom.toml")
        .replace("depth_m = 20.0", "depth_m = 2.0")
        .replace("end_time_s = 300.0", "end_time_s = 20.0");
    let scene = write(dir.path(), "sweep.toml", &text);
    let run = |threads: &str, out: &str| {
        let out = dir.path().join(out);
        let o = dropcast()
            .env("RAYON_NUM_THREADS", threads)
            .args([
                "sweep".as_ref(),
                scene.as_os_str(),
                "--set".as_ref(),
                "air.wind.speed_m_s=1,5".as_ref(),
            ])
            .args(["--set", "field.boom.height_m=0.5,0.7", "--droplets", "1500", "--out"])
            .arg(&out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", stderr(&o));
        std::fs::read_to_string(out.join("sweep.csv")).unwrap()
    };
    let (one, two) = (run("1", "one"), run("2", "two"));
    // A factor of words has no axis: its cases are tabulated, not drawn (a drawing of no
    // points once hung the sweep).
    let out = dir.path().join("words");
    let o = dropcast()
        .args([
            "sweep".as_ref(),
            scene.as_os_str(),
            "--set".as_ref(),
            "field.method=direct".as_ref(),
        ])
        .args(["--droplets", "200", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let table = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    assert!(table.lines().nth(1).is_some_and(|l| l.starts_with("1,direct,")), "{table}");
    assert!(!out.join("sweep_field_method.svg").exists());
    // The folder records its factors and the scene before them, which reads back.
    let provenance = json(&out.join("provenance.json"));
    let settings = &provenance["run_settings"];
    assert_eq!(
        *settings,
        serde_json::json!({"set": ["field.method=direct"], "droplets": 200, "seed": null})
    );
    let swept = dropcast::scene::read_scene(&out.join("resolved_scene.toml")).unwrap();
    assert_eq!(swept.droplets(), 200);
    assert_eq!(one, two, "the sweep's table differs between 1 and 2 threads");
    let rows: Vec<Vec<&str>> = one.lines().skip(1).map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 4, "one factor at a time: 2 + 2 cases\n{one}");
    // Five times the wind carries far more to 5 m.
    let at_5m = |r: &Vec<&str>| r[3].parse::<f64>().unwrap();
    assert!(at_5m(&rows[1]) > 3.0 * at_5m(&rows[0]), "{one}");
    for name in ["sweep_air_wind_speed_m_s.svg", "sweep_field_boom_height_m.svg", "sweep_drift.csv"]
    {
        assert!(dir.path().join("one").join(name).is_file(), "{name}");
    }
}

#[test]
fn a_drift_trial_in_shards_that_read_its_weights_is_the_single_run() {
    let dir = tempfile::tempdir().unwrap();
    let path = write(dir.path(), "reduction.toml", &scene_text("drift-reduction.toml"));
    let out = |name: &str| dir.path().join(name);
    let run = |args: &[&std::ffi::OsStr]| {
        let o = dropcast().args(args).args(["--droplets", "2000"]).output().unwrap();
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    };
    let (weights, single) = (out("weights"), out("single"));
    run(&["weights".as_ref(), path.as_ref(), "--out".as_ref(), weights.as_ref()]);
    // The boom's and its reference nozzle's sums: the reference is a run of its own.
    let text = std::fs::read_to_string(weights.join("weights.json")).unwrap();
    assert_eq!(text.matches("per_nozzle_m3").count(), 2, "{text}");
    let shards: Vec<_> = (0..3).map(|i| out(&format!("shard-{i}"))).collect();
    for (i, shard) in shards.iter().enumerate() {
        let of = format!("{i}/3");
        run(&[
            "run".as_ref(),
            path.as_ref(),
            "--out".as_ref(),
            shard.as_ref(),
            "--shard".as_ref(),
            of.as_ref(),
            "--weights".as_ref(),
            weights.as_ref(),
        ]);
    }
    let merged = out("merged");
    let o = dropcast().arg("merge").args(&shards).arg("--out").arg(&merged).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    run(&["run".as_ref(), path.as_ref(), "--out".as_ref(), single.as_ref()]);
    crate::common::same_outputs(&single, &merged, "a drift trial's shards with its weights");
}

#[test]
fn superposition_with_the_fans_jets_is_flagged() {
    let dir = tempfile::tempdir().unwrap();
    let check = |name: &str, text: &str| {
        let path = write(dir.path(), name, text);
        let o = dropcast().args(["check".as_ref(), path.as_os_str()]).output().unwrap();
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        String::from_utf8(o.stdout).unwrap()
    };
    let jets = scene_text("drift-boom.toml");
    assert!(jets.contains("\"entrained_air\"]"));
    let flagged = "superposition\" with entrained_air";
    assert!(check("jets.toml", &jets).contains(flagged));
    let direct = jets.replace("method = \"superposition\"", "method = \"direct\"");
    assert!(!check("direct.toml", &direct).contains(flagged));
    let calm = jets.replace(", \"entrained_air\"]", "]");
    assert!(!check("calm.toml", &calm).contains(flagged));
}
