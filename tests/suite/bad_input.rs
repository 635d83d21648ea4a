//! Bad input: a clear error naming the file and the key, exit code 2, and no output.

use std::path::{Path, PathBuf};
use std::process::Command;

fn base_scene() -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/seed-setup-500mm.toml");
    let nozzle =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/nozzles/11003-3bar-catalogue.toml");
    std::fs::read_to_string(path)
        .unwrap()
        .replace("../assets/nozzles/11003-3bar-catalogue.toml", &nozzle.to_string_lossy())
}

/// Runs the edited scene; returns stderr after checking the exit code and that no output
/// directory appeared.
fn fails(edit: impl Fn(String) -> String) -> String {
    let dir = tempfile::tempdir().unwrap();
    let scene: PathBuf = dir.path().join("bad.toml");
    std::fs::write(&scene, edit(base_scene())).unwrap();
    let out = dir.path().join("out");
    let result = Command::new(env!("CARGO_BIN_EXE_dropcast"))
        .args(["run".as_ref(), scene.as_os_str(), "--out".as_ref(), out.as_os_str()])
        .output()
        .unwrap();
    assert_eq!(result.status.code(), Some(2), "{}", String::from_utf8_lossy(&result.stdout));
    assert_eq!(crate::common::listing(dir.path()), ["bad.toml"], "a refused run leaves nothing");
    let err = String::from_utf8(result.stderr).unwrap();
    assert!(err.contains("bad.toml"), "names no file: {err}");
    err
}

#[test]
fn the_committed_scene_is_valid() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("good.toml");
    std::fs::write(&scene, base_scene()).unwrap();
    let r = Command::new(env!("CARGO_BIN_EXE_dropcast")).arg("check").arg(&scene).output().unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert!(String::from_utf8_lossy(&r.stdout).contains("7680 triangles"));
}

#[test]
fn unknown_key() {
    let edit = |s: String| s.replace("seed = 1", "seed = 1\ndroplet_count = 5");
    let line = 1 + edit(base_scene()).lines().position(|l| l.starts_with("droplet_count")).unwrap();
    let err = fails(edit);
    assert!(err.contains("droplet_count") && err.contains(&format!("bad.toml:{line}:")), "{err}");
}

#[test]
fn unknown_effect() {
    let err = fails(|s| {
        s.replace(r#"effects = ["gravity", "drag"]"#, r#"effects = ["gravity", "evaporation"]"#)
    });
    assert!(err.contains("evaporation"), "{err}");
}

#[test]
fn negative_value() {
    let err = fails(|s| s.replace("cell_mm = 25.0", "cell_mm = -25.0"));
    assert!(err.contains("targets[0].cell_mm") && err.contains("> 0"), "{err}");
}

#[test]
fn nan_value() {
    let err = fails(|s| s.replace("density_kg_m3 = 1.204", "density_kg_m3 = nan"));
    assert!(err.contains("air.density_kg_m3") && err.contains("NaN"), "{err}");
}

#[test]
fn a_target_outside_the_domain_says_where_the_limit_is_and_what_to_change() {
    let err = fails(|s| s.replace("size_m = [1.0, 2.4]", "size_m = [1.0, 7.0]"));
    assert!(err.contains("`targets[0].center_m`") && err.contains("outside the domain"), "{err}");
    assert!(err.contains("target `plate`") && err.contains("[-0.5, -3.5, 0.5]"), "{err}");
    assert!(err.contains("y = 3.5 m is above domain.max_m[1] = 3 m"), "{err}");
    assert!(
        err.contains("targets[0].size_m") && err.contains("domain.min_m, domain.max_m"),
        "{err}"
    );
}

/// The catalogue nozzle's file copied into `dir` with its generation plane `depth_m` below
/// the orifice; returns the copy's path.
fn nozzle_with_depth(dir: &Path, depth_m: f64) -> PathBuf {
    let catalogue = "generation_plane_below_nozzle_m = 0.1";
    let text = std::fs::read_to_string(catalogue_nozzle()).unwrap();
    assert!(text.contains(catalogue), "the catalogue file's depth moved");
    let deep = dir.join("deep-nozzle.toml");
    let edited = format!("generation_plane_below_nozzle_m = {depth_m:?}");
    std::fs::write(&deep, text.replace(catalogue, &edited)).unwrap();
    deep
}

fn catalogue_nozzle() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/nozzles/11003-3bar-catalogue.toml")
}

#[test]
fn a_generation_plane_outside_the_domain_names_the_nozzle_file_the_depth_and_the_limit() {
    let dir = tempfile::tempdir().unwrap();
    let deep = nozzle_with_depth(dir.path(), 100.0);
    let err = fails(|s| {
        s.replace(&catalogue_nozzle().to_string_lossy().to_string(), &deep.to_string_lossy())
    });
    assert!(err.contains("nozzle `11003`'s generation plane outside the domain"), "{err}");
    // Which file, how deep, where the plane lands and which limit it crosses.
    assert!(err.contains(&deep.display().to_string()) && err.contains("100 m below"), "{err}");
    assert!(err.contains("lands at [0, 0, -99] m"), "{err}");
    assert!(err.contains("z = -99 m is below domain.min_m[2] = 0 m"), "{err}");
    // What to change: the depth in the nozzle file, the nozzle's place, or the domain.
    assert!(err.contains("`nozzles[0].file`"), "points at the file's key: {err}");
    assert!(err.contains("nozzle.generation_plane_below_nozzle_m in the nozzle file"), "{err}");
    assert!(err.contains("nozzles[0].position_m, nozzles[0].tilt_deg"), "{err}");
    assert!(err.contains("domain.min_m, domain.max_m"), "{err}");
}

#[test]
fn a_nozzle_outside_the_domain_says_where_it_is_and_where_the_limit_is() {
    let err = fails(|s| s.replace("position_m = [0.0, 0.0, 1.0]", "position_m = [0.0, 0.0, 2.0]"));
    assert!(err.contains("`nozzles[0].position_m` puts nozzle `11003`'s orifice"), "{err}");
    assert!(
        err.contains("at [0, 0, 2] m") && err.contains("above domain.max_m[2] = 1.5 m"),
        "{err}"
    );
    assert!(err.contains("the domain spans [-3, -3, 0] to [3, 3, 1.5] m"), "{err}");
}

#[test]
fn a_generation_plane_below_the_ground_gives_the_heights_of_both() {
    // The domain reaches below the ground, so the ground is the limit the plane crosses.
    let err = fails(|s| {
        s.replace("position_m = [0.0, 0.0, 1.0]", "position_m = [0.0, 0.0, 0.05]")
            .replace("min_m = [-3.0, -3.0, 0.0]", "min_m = [-3.0, -3.0, -1.0]")
    });
    assert!(err.contains("generation plane at or below the ground"), "{err}");
    assert!(err.contains("11003-3bar-catalogue.toml") && err.contains("0.1 m below"), "{err}");
    assert!(err.contains("z = -0.05 m is at or below ground.z_m = 0 m"), "{err}");
    assert!(err.contains("nozzles[0].position_m"), "{err}");
}

#[test]
fn a_boom_nozzle_whose_plane_leaves_the_field_names_the_boom_height() {
    let dir = tempfile::tempdir().unwrap();
    let fitted = "generation_plane_below_nozzle_m = 0.305";
    let nozzle =
        std::fs::read_to_string(manifest().join("assets/nozzles/11003-3bar-fitted.toml")).unwrap();
    assert!(nozzle.contains(fitted), "the fitted file's depth moved");
    // The sheet breaking up 99 m below the orifice, above a plane measured at 100 m.
    let breakup = nozzle.lines().find(|l| l.starts_with("breakup_distance_mm")).unwrap();
    let deep = write(
        dir.path(),
        "deep.toml",
        &nozzle
            .replace(fitted, "generation_plane_below_nozzle_m = 100.0")
            .replace(breakup, "breakup_distance_mm = 99000.0"),
    );
    let err = check_refuses(&scene_text("drift-boom.toml").replace(
        &format!("{}/assets/nozzles/11003-3bar-fitted.toml", manifest().display()),
        &deep.display().to_string(),
    ));
    assert!(err.contains("`field.boom.nozzle.file`") && err.contains("deep.toml"), "{err}");
    assert!(
        err.contains("99 m below") && err.contains("lowest z of the field's domain = -1 m"),
        "{err}"
    );
    assert!(err.contains("field.boom.height_m, field.boom.nozzle.tilt_deg"), "{err}");
    assert!(!err.contains("domain.min_m"), "a field's scene has no [domain]: {err}");
}

#[test]
fn missing_nozzle_file() {
    let err = fails(|s| s.replace("11003-3bar-catalogue.toml", "no-such-nozzle.toml"));
    assert!(err.contains("no-such-nozzle.toml") && err.contains("cannot read"), "{err}");
}

#[test]
fn tolerance_beyond_the_loosest_allowed() {
    let err = fails(|s| s.replace("tolerance_m = 1e-4", "tolerance_m = 0.5"));
    assert!(err.contains("accuracy.tolerance_m"), "{err}");
}

#[test]
fn pressure_the_nozzle_model_was_not_made_for() {
    let err = fails(|s| s.replace("pressure_bar = 3.0", "pressure_bar = 5.0"));
    assert!(err.contains("nozzles[0].pressure_bar") && err.contains("3 bar"), "{err}");
}

#[test]
fn a_malformed_nozzle_file_is_named_with_its_key() {
    let dir = tempfile::tempdir().unwrap();
    let nozzle =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/nozzles/11003-3bar-catalogue.toml");
    let bad = dir.path().join("bad-nozzle.toml");
    let text = std::fs::read_to_string(nozzle).unwrap().replacen("sd_m_s = [", "sd_m_s = [-", 1);
    std::fs::write(&bad, text).unwrap();
    let err = fails(|s| {
        s.replace(
            &Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("assets/nozzles/11003-3bar-catalogue.toml")
                .to_string_lossy()
                .to_string(),
            &bad.to_string_lossy(),
        )
    });
    assert!(err.contains("nozzles[0].file") && err.contains("bad-nozzle.toml"), "{err}");
    assert!(err.contains("points[0].speed.sd_m_s[0]") && err.contains(">= 0"), "{err}");
}

use crate::common::{dropcast, manifest, run_within, scene_text, stderr, stdout, write};
use std::time::Duration;

/// `dropcast check` on `text`, which must be refused within a few seconds (no hang, no
/// allocation before the refusal); returns stderr.
fn check_refuses(text: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    let scene = write(dir.path(), "bad.toml", text);
    let o = run_within(&["check".as_ref(), scene.as_os_str()], Duration::from_secs(60));
    assert_eq!(o.status.code(), Some(2), "{}{}", stdout(&o), stderr(&o));
    let err = stderr(&o);
    assert!(err.contains("bad.toml") && !err.contains("panicked"), "{err}");
    err
}

#[test]
fn fewer_droplets_than_nozzles_is_refused_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let scene = manifest().join("scenes/wheat-canopy.toml");
    let out = dir.path().join("o");
    let args = ["run".as_ref(), scene.as_os_str(), "--out".as_ref(), out.as_os_str()];
    let o = run_within(
        &[&args[..], &["--droplets".as_ref(), "2".as_ref()]].concat(),
        Duration::from_secs(60),
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--droplets must lie in [3,"), "{}", stderr(&o));
    assert!(!out.exists());
    let err = check_refuses(
        &scene_text("wheat-canopy.toml").replace("droplets = 200000", "droplets = 2"),
    );
    assert!(err.contains("`droplets` must lie in [3,"), "{err}");
}

#[test]
fn runs_too_large_for_memory_are_refused_before_they_start() {
    // The documented maximum of droplets, each kept for droplets.csv: about 1 TB.
    let keep_all = base_scene()
        .replace("droplets = 20000", "droplets = 4294967295")
        .replace("[outputs.transverse]", "[outputs]\ndroplets = true\n\n[outputs.transverse]");
    let err = check_refuses(&keep_all);
    assert!(err.contains("4294967295 kept droplets") && err.contains("GB"), "{err}");
    let dir = tempfile::tempdir().unwrap();
    let scene = write(dir.path(), "big.toml", &keep_all);
    let out = dir.path().join("out");
    let o = run_within(
        &["run".as_ref(), scene.as_os_str(), "--out".as_ref(), out.as_os_str()],
        Duration::from_secs(60),
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(!out.exists());
    // 0.1 mm cells over a 1 m x 1 m plate: 2e8 triangles, tens of GB.
    let err = check_refuses(
        &base_scene()
            .replace("size_m = [1.0, 2.4]", "size_m = [1.0, 1.0]")
            .replace("cell_mm = 25.0", "cell_mm = 0.1"),
    );
    assert!(err.contains("200000000 triangles"), "{err}");
    // The limit can be set for a job's allocation.
    let ok = write(dir.path(), "ok.toml", &base_scene());
    let o = dropcast().arg("check").arg(&ok).args(["--memory-limit-gb", "0.001"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("more than the 0.00 GB"), "{}", stderr(&o));
}

#[test]
fn gutters_finer_than_any_patternator_are_refused() {
    for w in ["1e-9", "1e-300"] {
        let err = check_refuses(
            &base_scene().replace("gutter_width_mm = 25.0", &format!("gutter_width_mm = {w}")),
        );
        assert!(
            err.contains("outputs.transverse.gutter_width_mm") && err.contains("gutters"),
            "{err}"
        );
    }
}

#[test]
fn a_million_plants_outside_the_domain_are_refused_without_building_them() {
    let text = scene_text("wheat-canopy.toml")
        .replace("origin_m = [-0.18, -0.5625, 0.0]", "origin_m = [100.0, 0.0, 0.0]")
        .replace("rows = 10", "rows = 1000")
        .replace("plants_per_row = 10", "plants_per_row = 1000");
    let err = check_refuses(&text);
    assert!(
        err.contains("targets[0].rows[0].origin_m") && err.contains("outside the domain"),
        "{err}"
    );
    assert!(err.contains("is above domain.max_m[0] = 3 m"), "{err}");
    assert!(err.contains("targets[0].rows[0].scale") && err.contains("domain.max_m)"), "{err}");
}

#[test]
fn extra_array_elements_are_refused() {
    for (from, to, key) in [
        ("wind_m_s = [0.0, 0.0, 0.0]", "wind_m_s = [0.0, 0.0, 0.0, 99.0]", "wind_m_s"),
        ("min_m = [-3.0, -3.0, 0.0]", "min_m = [-3.0, -3.0, 0.0, 1.0]", "min_m"),
        ("size_m = [1.0, 2.4]", "size_m = [1.0, 2.4, 3.0]", "size_m"),
    ] {
        let text = base_scene().replace(from, to);
        let line = 1 + text.lines().position(|l| l.contains(to)).unwrap();
        let err = check_refuses(&text);
        assert!(
            err.contains(&format!("bad.toml:{line}:")) && err.contains("exactly"),
            "{key}: {err}"
        );
    }
    let dir = tempfile::tempdir().unwrap();
    let nozzle =
        std::fs::read_to_string(manifest().join("assets/nozzles/11003-3bar-catalogue.toml"))
            .unwrap()
            .replace(
                "diameter_range_um = [10.0, 1000.0]",
                "diameter_range_um = [10.0, 1000.0, 2000.0]",
            );
    assert!(nozzle.contains("2000.0]"), "the catalogue file's range moved");
    let nozzle = write(dir.path(), "n.toml", &nozzle);
    let err = check_refuses(&base_scene().replace(
        &format!("{}/assets/nozzles/11003-3bar-catalogue.toml", manifest().display()),
        &nozzle.display().to_string(),
    ));
    assert!(
        err.contains("names a nozzle file") && err.contains("n.toml:") && err.contains("exactly 2"),
        "{err}"
    );
}

#[test]
fn target_names_that_cannot_name_files_are_refused() {
    for name in ["film/sub", "..", ".hidden", "a b", ""] {
        let err =
            check_refuses(&base_scene().replace("name = \"plate\"", &format!("name = {name:?}")));
        assert!(
            err.contains("targets[0].name") && err.contains("cannot name output files"),
            "{name}: {err}"
        );
    }
    let two = base_scene()
        + "\n[[targets]]\nkind = \"plate\"\nname = \"PLATE\"\ncenter_m = [0.0, 0.0, 0.2]\nsize_m = [0.5, 0.5]\ncell_mm = 50.0\n";
    let err = check_refuses(&two);
    assert!(err.contains("targets[1].name") && err.contains("used by target `plate`"), "{err}");
}

#[test]
fn devices_fifos_and_folders_are_not_read() {
    let dir = tempfile::tempdir().unwrap();
    for path in ["/dev/zero".to_string(), dir.path().display().to_string()] {
        let o = run_within(&["check".as_ref(), path.as_ref()], Duration::from_secs(20));
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert!(stderr(&o).contains("not a regular file"), "{}", stderr(&o));
        let err = check_refuses(&base_scene().replace(
            &format!("{}/assets/nozzles/11003-3bar-catalogue.toml", manifest().display()),
            &path,
        ));
        assert!(err.contains("not a regular file"), "{err}");
        let err =
            check_refuses(&scene_text("wheat-canopy.toml").replace(
                &format!("{}/assets/plants/wheat-bbch30.obj", manifest().display()),
                &path,
            ));
        assert!(err.contains("OBJ model") && err.contains("not a regular file"), "{err}");
    }
    let fifo = dir.path().join("fifo.toml");
    if std::process::Command::new("mkfifo").arg(&fifo).status().is_ok_and(|s| s.success()) {
        let o = run_within(&["check".as_ref(), fifo.as_os_str()], Duration::from_secs(20));
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert!(stderr(&o).contains("FIFO"), "{}", stderr(&o));
    }
}

#[test]
fn a_range_that_holds_almost_none_of_the_spectrum_is_refused() {
    let text = scene_text("parametric-nozzle.toml").replace(
        "family = \"rosin_rammler\"",
        "family = \"rosin_rammler\"\ndiameter_range_um = [5000.0, 6000.0]",
    );
    let err = check_refuses(&text);
    assert!(
        err.contains("nozzles[0].parametric.dv50_um") && err.contains("% of its volume inside"),
        "{err}"
    );
    let err = check_refuses(&scene_text("parametric-nozzle.toml").replace(
        "family = \"rosin_rammler\"",
        "family = \"rosin_rammler\"\ndiameter_range_um = [10.0, 1e9]",
    ));
    assert!(err.contains("diameter_range_um") && err.contains("10000"), "{err}");
}

#[test]
fn errors_in_targets_point_at_the_key_and_name_it() {
    let canopy = scene_text("wheat-canopy.toml");
    let line_of =
        |text: &str, what: &str| 1 + text.lines().position(|l| l.starts_with(what)).unwrap();
    // A bad value inside [[targets.rows]].
    let text = canopy.replace("random_yaw = true", "random_yaw = true\nup_axis = \"x\"");
    let err = check_refuses(&text);
    assert!(
        err.contains(&format!("bad.toml:{}:", line_of(&text, "up_axis"))) && err.contains("`x`"),
        "{err}"
    );
    // A wrong length inside [[targets]].
    let text = base_scene().replace("size_m = [1.0, 2.4]", "size_m = [1.0, 2.4, 3.0]");
    let err = check_refuses(&text);
    assert!(err.contains(&format!("bad.toml:{}:", line_of(&text, "size_m"))), "{err}");
    // A missing key: the line of its table, and its name.
    let text = base_scene().replace("cell_mm = 25.0\n", "");
    let err = check_refuses(&text);
    assert!(
        err.contains(&format!("bad.toml:{}:", line_of(&text, "[[targets]]")))
            && err.contains("cell_mm"),
        "{err}"
    );
    // An out-of-range value: its own line.
    let text = base_scene().replace("cell_mm = 25.0", "cell_mm = -25.0");
    let err = check_refuses(&text);
    assert!(err.contains(&format!("bad.toml:{}:", line_of(&text, "cell_mm"))), "{err}");
}

#[test]
fn a_path_to_the_wrong_kind_of_file_names_it_without_echoing_it() {
    let obj = manifest().join("assets/plants/wheat-bbch30.obj");
    let err = check_refuses(&base_scene().replace(
        &format!("{}/assets/nozzles/11003-3bar-catalogue.toml", manifest().display()),
        &obj.display().to_string(),
    ));
    let first = std::fs::read_to_string(&obj).unwrap().lines().nth(1).unwrap().to_string();
    assert!(err.contains("names a nozzle file") && err.contains("wheat-bbch30.obj:"), "{err}");
    assert!(!err.contains(&first), "echoes the file: {err}");
}

#[test]
fn errors_in_bodies_point_at_the_key_and_say_what_is_wrong() {
    let cart =
        "\n[[bodies]]\nname = \"cart\"\nkind = \"kinematic\"\nvelocity_m_s = [1.0, 0.0, 0.0]\n";
    let carried = |s: String| s.replace("name = \"11003\"", "name = \"11003\"\nbody = \"cart\"");
    type Edit = Box<dyn Fn(String) -> String>;
    let cases: Vec<(Edit, &str, &str)> = vec![
        (Box::new(carried), "nozzles[0].body", "names no body: `cart`"),
        (
            Box::new(move |s| s + cart + "mass_kg = 10.0\n"),
            "bodies[0].mass_kg",
            "is not a key of a kinematic body",
        ),
        (
            Box::new(move |s| s + cart + "ride = { wheelbase_m = 2.0, track_m = 1.5 }\n"),
            "bodies[0].ride",
            "needs a [terrain]",
        ),
        (
            Box::new(|s| {
                s + "\n[[bodies]]\nname = \"cart\"\nkind = \"kinematic\"\nwaypoints = [[0.0, 0, 0, 1], [2.0, 1, 0, 1], [1.0, 2, 0, 1]]\n"
            }),
            "bodies[0].waypoints[2]",
            "times increase",
        ),
        (
            Box::new(move |s| {
                s + cart
                    + "sway = [{ mode = \"roll\", amplitude_deg = 60.0, frequency_hz = 0.5 }]\n"
            }),
            "bodies[0].sway[0].amplitude_deg",
            "60",
        ),
        (
            Box::new(|s| {
                s + "\n[[bodies]]\nname = \"boom\"\nkind = \"dynamic\"\nmass_kg = 100.0\nboxes = [{ size_m = [0.1, 6.0, 0.1] }]\nhinge = { parent = \"tractor\", anchor_m = [0, 0, 1], axis = [1, 0, 0], stiffness_n_m_per_rad = 1.0, damping_n_m_s_per_rad = 1.0 }\n"
            }),
            "bodies[0].hinge.parent",
            "names no body: `tractor`",
        ),
        (
            Box::new(move |s| {
                (s + cart).replace("name = \"plate\"\n", "name = \"plate\"\nbody = \"cart\"\n")
            }),
            "outputs.transverse.target",
            "no body carries",
        ),
    ];
    for (edit, key, problem) in cases {
        let err = fails(edit);
        assert!(err.contains(key) && err.contains(problem), "expected `{key}` {problem}: {err}");
    }
}

#[test]
fn errors_in_turbulence_and_evaporation_name_their_key() {
    let effects =
        |list: &'static str| move |s: String| s.replace("effects = [\"gravity\", \"drag\"]", list);
    type Edit = Box<dyn Fn(String) -> String>;
    let cases: Vec<(Edit, &str, &str)> = vec![
        (
            Box::new(effects("effects = [\"gravity\", \"drag\", \"turbulence\"]")),
            "physics.effects",
            "give [air.turbulence] sigma_m_s and lagrangian_time_s",
        ),
        (
            Box::new(effects("effects = [\"gravity\", \"evaporation\"]")),
            "physics.effects",
            "without drag",
        ),
        (
            Box::new(effects("effects = [\"gravity\", \"drag\", \"evaporation\"]")),
            "physics.effects",
            "give [air] temperature_c and relative_humidity_percent",
        ),
        (
            Box::new(|s: String| s.replace("[air]", "[air]\ntemperature_c = 20.0")),
            "air.temperature_c",
            "needs relative_humidity_percent",
        ),
        (
            Box::new(|s: String| {
                s.replace("[air]", "[air]\ntemperature_c = 20.0\nrelative_humidity_percent = 120.0")
            }),
            "air.relative_humidity_percent",
            "120",
        ),
        (
            Box::new(|s: String| {
                s + "\n[air.turbulence]\nsigma_m_s = [0.5, 0.5, 0.3]\nlagrangian_time_s = 1.0\n"
            }),
            "air.turbulence",
            "without turbulence",
        ),
        (
            Box::new(|s: String| s.replace("[liquid]", "[liquid]\nnonvolatile_fraction = 1.5")),
            "liquid.nonvolatile_fraction",
            "1.5",
        ),
    ];
    for (edit, key, problem) in cases {
        let err = fails(edit);
        assert!(err.contains(key) && err.contains(problem), "expected `{key}` {problem}: {err}");
    }
}

#[test]
fn periodic_sides_with_a_moving_body_are_refused() {
    let err = fails(|s| {
        s.replace("[domain]", "[[bodies]]\nname = \"table\"\nkind = \"kinematic\"\nposition_m = [0.0, 0.0, 0.0]\nspin_rpm = 10.0\n\n[domain]\nperiodic_sides = true")
    });
    assert!(err.contains("domain.periodic_sides") && err.contains("moving body"), "{err}");
}

#[test]
fn an_instanced_canopy_on_a_body_is_refused() {
    let model = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/plants/wheat-bbch30.obj");
    let err = fails(|s| {
        format!(
            "{s}\n[[bodies]]\nname = \"cart\"\nkind = \"kinematic\"\nposition_m = [0.0, 0.0, 0.0]\n\n[[targets]]\nkind = \"canopy\"\nname = \"wheat\"\ninstanced = true\nbody = \"cart\"\n[[targets.plants]]\nmodel = \"{}\"\nposition_m = [0.0, 0.0, 0.0]\n",
            model.display()
        )
    });
    assert!(err.contains("targets[1].instanced") && err.contains("body"), "{err}");
}

#[test]
fn a_scene_changed_through_the_library_keeps_the_files_ranges() {
    // The study changes scenes for its runs; a library caller may too. Valid by
    // construction means the same ranges as the file: a tolerance, step limit or end
    // time the file would refuse is refused by name.
    use dropcast::scene::{Accuracy, read_scene};
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("scene.toml");
    std::fs::write(&path, base_scene()).unwrap();
    let scene = read_scene(&path).unwrap();
    let accuracy = *scene.accuracy();
    let refused = |a: Accuracy| scene.clone().with_accuracy(a).unwrap_err().to_string();
    assert!(refused(Accuracy { tolerance_m: 1.0, ..accuracy }).contains("accuracy.tolerance_m"));
    assert!(refused(Accuracy { max_step_s: 0.0, ..accuracy }).contains("accuracy.max_step_s"));
    assert!(refused(Accuracy { max_steps: 0, ..accuracy }).contains("accuracy.max_steps"));
    let tight = Accuracy { tolerance_m: Accuracy::TIGHTEST_TOLERANCE_M, ..accuracy };
    assert_eq!(scene.clone().with_accuracy(tight).unwrap().accuracy(), &tight);
    let early = scene.spray_time_s() * 0.5;
    let late = scene.end_time_s() * 2.0;
    for t in [early, late, f64::NAN] {
        let e = scene.clone().with_end_time_s(t).unwrap_err().to_string();
        assert!(e.starts_with("end_time_s must lie in"), "{t}: {e}");
    }
    assert_eq!(
        scene.clone().with_end_time_s(scene.spray_time_s()).unwrap().end_time_s(),
        scene.spray_time_s()
    );
}

/// `dropcast check` of a shipped scene with `--set` flags, refused; its stderr.
fn refused_setting(settings: &[&str]) -> String {
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/quick-start.toml");
    let mut command = Command::new(env!("CARGO_BIN_EXE_dropcast"));
    command.arg("check").arg(&scene);
    for s in settings {
        command.args(["--set", s]);
    }
    let o = command.output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    String::from_utf8(o.stderr).unwrap()
}

#[test]
fn a_bad_setting_is_named_by_its_flag_in_the_files_words() {
    // The scene is rewritten with the settings applied; its errors point at the flag, with
    // the user's key, and never at a line of the rewritten text nor at a Rust type.
    for (setting, says) in [
        ("air.wind=3", "--set air.wind=3: `air.wind`: invalid type: integer `3`, expected a table"),
        (
            "air.wind.speed_m_s=abc",
            "`air.wind.speed_m_s`: invalid type: string \"abc\", expected a number",
        ),
        ("air.wind_m_s=[1,2]", "--set air.wind_m_s=[1, 2]: `air.wind_m_s`: invalid length 2"),
        (
            "nozzles[0].tilt_deg=200",
            "--set nozzles[0].tilt_deg=200: `nozzles[0].tilt_deg` must lie in [-90, 90]",
        ),
        ("nozzles[5].tilt_deg=1", "--set nozzles[5].tilt_deg=1: `nozzles` has 2 elements, not 6"),
        ("physics.effects=[\"gravity\",\"wind\"]", "`physics.effects[1]`: unknown variant `wind`"),
    ] {
        let err = refused_setting(&["droplets=300000", setting]);
        assert!(err.contains(says), "{setting}: {err}");
        assert!(
            err.contains("scenes/quick-start.toml: --set"),
            "no line of the rewritten file: {err}"
        );
        for internal in ["WindFile", "f64", "struct"] {
            assert!(!err.contains(internal), "{setting}: {err}");
        }
    }
    // An error about a key no flag set points at the key's own line in the user's file.
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/quick-start.toml"),
    )
    .unwrap()
    .replace("\"../assets/", &format!("\"{}/assets/", env!("CARGO_MANIFEST_DIR")))
    .replace("name = \"right\"\n", "name = \"right\"\ntilt_deg = 95.0\n");
    let line = 1 + text.lines().position(|l| l.starts_with("tilt_deg")).unwrap();
    let scene = dir.path().join("tilted.toml");
    std::fs::write(&scene, &text).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_dropcast"))
        .arg("check")
        .arg(&scene)
        .args(["--set", "seed=2"])
        .output()
        .unwrap();
    let err = String::from_utf8(o.stderr).unwrap();
    assert!(
        err.contains(&format!("tilted.toml:{line}: `nozzles[1].tilt_deg` must lie in [-90, 90]")),
        "{err}"
    );
}
