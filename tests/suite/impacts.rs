//! Impact outcomes and runoff as a run books them: what bounces off and what stays with
//! the surface's wettability and the liquid's surface tension, daughters and runoff that
//! conserve the dose exactly, and the same books on any thread count.

use crate::common::{dropcast, manifest, on_threads, stderr, write};
use dropcast::scene::read_scene;
use dropcast::spray::{Books, Shard, SimulatedVolumes, Volume, fly, settle, simulate};
use serde_json::Value;
use std::path::{Path, PathBuf};

/// The books of [`scene_file`]'s scene.
fn scene(dir: &Path, model: &str, surface: &str, sigma_n_m: f64, spray_time_s: f64) -> Books {
    let scene = read_scene(&scene_file(dir, model, surface, sigma_n_m, spray_time_s)).unwrap();
    let world = dropcast::build::world(&scene);
    simulate(&scene, &world, &())
}

/// An upper leaf tilted 40 degrees under the fitted 110-03 at 0.8 m, and a flat lower leaf
/// under its low edge; `surface` is the `[[impacts.surfaces]]` entry's body.
fn scene_file(
    dir: &Path,
    model: &str,
    surface: &str,
    sigma_n_m: f64,
    spray_time_s: f64,
) -> PathBuf {
    let (c, s) = (40f64.to_radians().cos() * 0.1, 40f64.to_radians().sin() * 0.1);
    let leaves = format!(
        "o upper\nv {} -0.1 {}\nv {} -0.1 {}\nv {} 0.1 {}\nv {} 0.1 {}\nf 1 2 3 4\n\
         o lower\nv -0.25 -0.15 0.1\nv -0.05 -0.15 0.1\nv -0.05 0.15 0.1\nv -0.25 0.15 0.1\nf 5 6 7 8\n",
        -c,
        0.4 - s,
        c,
        0.4 + s,
        c,
        0.4 + s,
        -c,
        0.4 - s
    );
    let model_file = write(dir, "leaves.obj", &leaves);
    let text = format!(
        r#"seed = 5
droplets = 1500
spray_time_s = {spray_time_s}
end_time_s = 30.0
[liquid]
surface_tension_n_m = {sigma_n_m}
[physics]
effects = ["gravity", "drag"]
[domain]
min_m = [-1.5, -1.5, 0.0]
max_m = [1.5, 1.5, 1.2]
[ground]
z_m = 0.0
[[nozzles]]
file = "{}"
position_m = [0.0, 0.0, 0.8]
pressure_bar = 3.0
[[targets]]
kind = "canopy"
name = "leaves"
[[targets.plants]]
model = "{}"
position_m = [0.0, 0.0, 0.0]
[impacts]
model = "{model}"
[[impacts.surfaces]]
organs = "*"
{surface}
"#,
        manifest().join("assets/nozzles/11003-3bar-fitted.toml").display(),
        model_file.display()
    );
    write(dir, "leaves.toml", &text)
}

/// The dose the upper leaf (organ 0) kept, bounced off, and what the run emitted.
fn upper_leaf(b: &Books) -> (f64, f64) {
    let e = b.emitted.volume.m3();
    let i = b.impacts.as_ref().unwrap();
    let kept: Volume =
        (0..2).map(|t| b.triangles[t].total().volume).fold(Volume::default(), |a, v| a + v);
    (kept.m3() / e, i.organs[0].bounced.volume.m3() / e)
}

#[test]
fn a_superhydrophobic_leaf_bounces_what_a_wettable_one_keeps() {
    let dir = tempfile::tempdir().unwrap();
    let lotus = scene(dir.path(), "outcomes", "wettability = \"superhydrophobic\"", 0.072, 0.5);
    let bean = scene(dir.path(), "outcomes", "wettability = \"easy\"", 0.072, 0.5);
    let (lotus_kept, lotus_bounced) = upper_leaf(&lotus);
    let (bean_kept, bean_bounced) = upper_leaf(&bean);
    assert_eq!(bean_bounced, 0.0);
    assert!(lotus_bounced > 0.02, "{lotus_bounced}");
    assert!(lotus_kept < bean_kept - 0.02, "kept {lotus_kept} against {bean_kept}");
}

#[test]
fn a_lower_surface_tension_keeps_more_on_a_waxy_leaf() {
    let dir = tempfile::tempdir().unwrap();
    let water = scene(dir.path(), "outcomes", "wettability = \"difficult\"", 0.072, 0.5);
    let adjuvant = scene(dir.path(), "outcomes", "wettability = \"difficult\"", 0.03, 0.5);
    let (water_kept, water_bounced) = upper_leaf(&water);
    let (adjuvant_kept, adjuvant_bounced) = upper_leaf(&adjuvant);
    assert!(water_bounced > 0.02 && adjuvant_bounced == 0.0, "{water_bounced} {adjuvant_bounced}");
    assert!(adjuvant_kept > water_kept + 0.02, "kept {adjuvant_kept} against {water_kept}");
}

#[test]
fn daughters_and_runoff_conserve_the_dose_exactly_on_any_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    // Holds 2 uL/cm2; two seconds of spray put several times that on the upper leaf.
    let surface = "wettability = \"difficult\"\nmax_retained_ul_per_cm2 = 2.0";
    let one = on_threads(1, || scene(dir.path(), "outcomes", surface, 0.072, 2.0));
    let two = on_threads(2, || scene(dir.path(), "outcomes", surface, 0.072, 2.0));
    assert_eq!(one, two);
    let b = &one;
    assert_eq!(b.mass_balance_rel_error(), 0.0);
    // Every parcel meets one fate: the emitted droplets and the splashes' daughters.
    assert!(b.daughters.droplets > 0);
    let fates = b.deposited_total().droplets
        + b.ground.droplets
        + b.left_domain.droplets
        + b.airborne.droplets
        + b.evaporated.droplets;
    assert_eq!(fates, b.emitted.droplets + b.daughters.droplets);
    // Runoff moves the dose: off the upper leaf, onto the lower one and the ground.
    let r = b.runoff.as_ref().unwrap();
    assert!(r.off_organs[0] > Volume::default() && r.on_organs[1] > Volume::default());
    let off = r.off_organs.iter().fold(Volume::default(), |a, &v| a + v);
    let on = r.on_organs.iter().fold(Volume::default(), |a, &v| a + v);
    assert_eq!(off, on + r.ground);
    let held = b.triangles.iter().fold(Volume::default(), |a, t| a + t.total().volume);
    assert_eq!(held + r.ground, b.deposited_total().volume);
    // The upper leaf holds what it can, to the rounding of its capacity.
    let area = 0.2 * 0.2;
    let upper = (0..2).fold(Volume::default(), |a, t| a + b.triangles[t].total().volume);
    assert!((upper.m3() / (2e-5 * area) - 1.0).abs() < 1e-9, "{:e}", upper.m3());
}

#[test]
fn an_instanced_canopy_refuses_runoff_which_needs_each_plants_films() {
    let dir = tempfile::tempdir().unwrap();
    let surface = "wettability = \"difficult\"\nmax_retained_ul_per_cm2 = 2.0";
    let file = scene_file(dir.path(), "outcomes", surface, 0.072, 0.1);
    let out = dir.path().join("out");
    let r = dropcast()
        .arg("run")
        .arg(&file)
        .args(["--set", "targets[0].instanced=true", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(r.status.code(), Some(2));
    let e = stderr(&r);
    assert!(e.contains("targets[0].instanced") && e.contains("runoff"), "{e}");
    assert!(!out.exists());
}

#[test]
fn shards_merged_are_the_single_run_to_the_bit() {
    let dir = tempfile::tempdir().unwrap();
    let surface = "wettability = \"difficult\"\nmax_retained_ul_per_cm2 = 2.0";
    let path = scene_file(dir.path(), "outcomes", surface, 0.072, 2.0);
    // The books: bounces, splashes and runoff (which runs once, on all the shards' books).
    let scene = read_scene(&path).unwrap();
    let world = dropcast::build::world(&scene);
    let whole = simulate(&scene, &world, &());
    let simulated = SimulatedVolumes::of(&scene);
    for n in [2, 7] {
        let shard = |i| fly(&scene, &world, Shard::new(i, n).unwrap(), &simulated, &());
        let merged = (0..n).map(shard).reduce(Books::merge).unwrap();
        assert!(settle(&scene, &world, merged) == whole, "{n} shards' books differ");
    }
    // The outputs, every droplet's row among them, through the command line.
    let run = |args: &[&std::ffi::OsStr]| {
        let o = dropcast().args(args).output().unwrap();
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    };
    let out = |name: &str| dir.path().join(name);
    let keep = ["--set".as_ref(), "outputs.droplets=true".as_ref()];
    let single = out("single");
    run(&[&["run".as_ref(), path.as_ref(), "--out".as_ref(), single.as_ref()], &keep[..]].concat());
    // 7 shards read the run's weights, drawn once; the others draw them each.
    let weights = out("weights");
    run(&[&["weights".as_ref(), path.as_ref(), "--out".as_ref(), weights.as_ref()], &keep[..]]
        .concat());
    let weighed = ["--weights".as_ref(), weights.as_os_str()];
    for n in [1, 2, 7] {
        let shards: Vec<_> = (0..n).map(|i| out(&format!("{n}-{i}"))).collect();
        for (i, shard) in shards.iter().enumerate() {
            let of = format!("{i}/{n}");
            let mut args = [
                &["run".as_ref(), path.as_ref(), "--out".as_ref(), shard.as_ref()],
                &keep[..],
                &["--shard".as_ref(), of.as_ref()],
            ]
            .concat();
            if n == 7 {
                args.extend(weighed);
            }
            run(&args);
        }
        let merged = out(&format!("merged-{n}"));
        let mut args: Vec<&std::ffi::OsStr> =
            vec!["merge".as_ref(), "--out".as_ref(), merged.as_ref()];
        args.extend(shards.iter().map(|s| s.as_os_str()));
        if n == 7 {
            // A shard left out is refused, and nothing is written.
            let o = dropcast().args(&args[..args.len() - 1]).output().unwrap();
            assert_eq!(o.status.code(), Some(2));
            assert!(stderr(&o).contains("shard 6 of 7 is missing"), "{}", stderr(&o));
            assert!(!merged.exists());
        }
        run(&args);
        crate::common::same_outputs(&single, &merged, &format!("{n} shards merged"));
    }
    // Weights of another run (here, of another seed) are refused, and nothing is written.
    let shard = out("other-seed");
    let o = dropcast()
        .args(["run".as_ref(), path.as_os_str(), "--out".as_ref(), shard.as_os_str()])
        .args(keep)
        .args(["--shard", "0/2", "--seed", "9"])
        .args(weighed)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(e.contains("weights.json") && e.contains("--seed"), "{e}");
    assert!(!shard.exists());
}

#[test]
fn the_seed_model_keeps_every_droplet_that_touches() {
    let dir = tempfile::tempdir().unwrap();
    let b = scene(dir.path(), "stays", "wettability = \"superhydrophobic\"", 0.072, 0.5);
    assert!(b.impacts.is_none() && b.runoff.is_none());
    assert_eq!(b.daughters.droplets, 0);
}

#[test]
fn a_run_writes_the_regimes_and_ranks_and_set_turns_the_judging_off() {
    let dir = tempfile::tempdir().unwrap();
    let scene = scene_file(dir.path(), "outcomes", "wettability = \"difficult\"", 0.072, 0.5);
    let summary = |out: &Path, set: &[&str]| -> Value {
        let r = dropcast()
            .args(["run".as_ref(), scene.as_os_str(), "--out".as_ref(), out.as_os_str()])
            .args(set)
            .output()
            .unwrap();
        assert!(r.status.success(), "{}", stderr(&r));
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
    };
    let judged = dir.path().join("judged");
    let s = summary(&judged, &[]);
    assert!(s["impacts"]["targets"]["leaves"]["bounced_fraction"].as_f64().unwrap() > 0.0);
    assert!(judged.join("impacts.svg").is_file() && judged.join("ranks.csv").is_file());
    let stays = dir.path().join("stays");
    let s = summary(&stays, &["--set", "impacts.model=stays"]);
    assert!(s.get("impacts").is_none() && !stays.join("impacts.svg").exists());
}
