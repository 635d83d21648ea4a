//! The promises of docs/src/robustness.md for the surfaces added after the first: bodies,
//! air, fields, sweeps, shards, weights and merge. No command writes over what it reads, no
//! derived count aborts before it is bounded, a file-size limit is an error and not a
//! silent death, files one command writes for another are checked, motions the poses
//! cannot show are refused, and a nozzle carried out of the domain is an error at `check`.

use crate::common::{listing, run_within, scene_text, stderr, write};
use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::Output;
use std::time::Duration;

const QUICK: Duration = Duration::from_secs(60);

fn run(args: &[&OsStr]) -> Output {
    run_within(args, QUICK)
}

/// `dropcast ARGS` in a shell after `limit` (`ulimit -v 1000000`, say).
fn run_limited(limit: &str, args: &[&OsStr]) -> Output {
    let mut script = format!("{limit}; exec \"$0\"");
    for i in 1..=args.len() {
        script.push_str(&format!(" \"${i}\""));
    }
    std::process::Command::new("sh")
        .arg("-c")
        .arg(script)
        .arg(env!("CARGO_BIN_EXE_dropcast"))
        .args(args)
        .output()
        .unwrap()
}

fn refused(o: &Output, names: &[&str]) -> String {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(2), "not refused: {err}");
    for name in names {
        assert!(err.contains(name), "the message names no `{name}`: {err}");
    }
    err
}

/// The flat plate's scene at `droplets` droplets, in `dir`.
fn plate(dir: &Path) -> PathBuf {
    let text = scene_text("flat-plate-500mm.toml").replace("droplets = 20000", "droplets = 2000");
    write(dir, "plate.toml", &text)
}

fn os<P: AsRef<OsStr> + ?Sized>(p: &P) -> &OsStr {
    p.as_ref()
}

/// Weights and the two shards of a plate run in `dir`: `w`, `s0`, `s1`.
fn weights_and_shards(dir: &Path) -> PathBuf {
    let scene = plate(dir);
    let o = run(&[os("weights"), scene.as_os_str(), os("--out"), dir.join("w").as_os_str()]);
    assert!(o.status.success(), "{}", stderr(&o));
    for i in 0..2 {
        let shard = format!("{i}/2");
        let out = dir.join(format!("s{i}"));
        let o = run(&[
            os("run"),
            scene.as_os_str(),
            os("--shard"),
            os(&shard),
            os("--weights"),
            dir.join("w").as_os_str(),
            os("--out"),
            out.as_os_str(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    scene
}

#[test]
fn a_shard_never_writes_over_or_into_its_weights_however_the_path_is_spelled() {
    let dir = tempfile::tempdir().unwrap();
    let scene = weights_and_shards(dir.path());
    let w = dir.path().join("w");
    let before = std::fs::read(w.join("weights.json")).unwrap();
    std::os::unix::fs::symlink(&w, dir.path().join("link")).unwrap();
    let spellings = [
        w.clone(),
        w.join("..").join("w"),
        dir.path().join("link"),
        w.join("inner"),
        w.join("new").join("..").join("inner"),
    ];
    for out in &spellings {
        // The weights given by one spelling, the output by another.
        for weights in [&w, &dir.path().join("link")] {
            let o = run(&[
                os("run"),
                scene.as_os_str(),
                os("--shard"),
                os("0/2"),
                os("--weights"),
                weights.as_os_str(),
                os("--out"),
                out.as_os_str(),
            ]);
            refused(&o, &["this run reads"]);
        }
    }
    assert_eq!(std::fs::read(w.join("weights.json")).unwrap(), before, "the weights changed");
    assert_eq!(listing(&w), [".dropcast-output", "weights.json"], "something was written in");
}

#[test]
fn a_merge_never_writes_over_or_into_its_shards() {
    let dir = tempfile::tempdir().unwrap();
    weights_and_shards(dir.path());
    let (s0, s1) = (dir.path().join("s0"), dir.path().join("s1"));
    let books = std::fs::read(s1.join("books.bin")).unwrap();
    for out in [s1.clone(), s1.join("merged"), dir.path().join(".").join("s1")] {
        let o = run(&[os("merge"), s0.as_os_str(), s1.as_os_str(), os("--out"), out.as_os_str()]);
        refused(&o, &["this run reads"]);
    }
    assert_eq!(std::fs::read(s1.join("books.bin")).unwrap(), books);
    assert_eq!(listing(&s1), [".dropcast-output", "books.bin", "shard.json"]);
}

/// The drift trial of scenes/drift-boom.toml with some of its lines replaced.
fn field(dir: &Path, name: &str, edits: &[(&str, &str)]) -> PathBuf {
    let mut text = scene_text("drift-boom.toml");
    for (from, to) in edits {
        assert!(text.contains(from), "{from}");
        text = text.replace(from, to);
    }
    write(dir, name, &text)
}

#[test]
fn a_mast_band_of_a_nanometre_is_refused_by_check_and_run_before_anything_is_allocated() {
    let dir = tempfile::tempdir().unwrap();
    let scene = field(dir.path(), "bands.toml", &[("mast_band_m = 0.5", "mast_band_m = 1e-9")]);
    let out = dir.path().join("out");
    // Under a 2 GB address space an allocation of the bands aborts: the refusal comes first.
    let limit = "ulimit -v 2000000";
    refused(&run_limited(limit, &[os("check"), scene.as_os_str()]), &["field.mast_band_m"]);
    let o = run_limited(limit, &[os("run"), scene.as_os_str(), os("--out"), out.as_os_str()]);
    refused(&o, &["bands.toml", "field.mast_band_m", "at most 1000"]);
    assert!(!out.exists());
}

#[test]
fn check_of_a_field_whose_poses_would_not_fit_refuses_it_without_recording_them() {
    let dir = tempfile::tempdir().unwrap();
    // 40 passes of 0.5 m, each a body with 1e7 poses over end_time_s: 48 GB of tracks.
    let scene = field(
        dir.path(),
        "passes.toml",
        &[
            ("end_time_s = 300.0", "end_time_s = 9999.0"),
            ("method = \"superposition\"", "method = \"direct\""),
            ("speed_m_s = 2.0\n", "speed_m_s = 2.0\nswath_m = 0.5\n"),
        ],
    );
    let o = run_limited("ulimit -v 4000000", &[os("check"), scene.as_os_str()]);
    refused(&o, &["passes.toml", "body poses", "dynamics.step_ms"]);
}

#[test]
fn a_sweep_of_a_million_cases_is_refused_before_any_case_is_read() {
    let dir = tempfile::tempdir().unwrap();
    let scene = plate(dir.path());
    let values: Vec<String> = (1..=1000).map(|v| v.to_string()).collect();
    let (seeds, droplets) =
        (format!("seed={}", values.join(",")), format!("droplets={}", values.join(",")));
    let out = dir.path().join("sweep");
    let args =
        [os("sweep"), scene.as_os_str(), os("--set"), os(&seeds), os("--set"), os(&droplets)];
    let o = run_limited(
        "ulimit -v 1000000",
        &[&args[..], &[os("--grid"), os("--out"), out.as_os_str()]].concat(),
    );
    refused(&o, &["1.000e6 cases", "at most 10000"]);
    assert!(!out.exists());
}

/// The instanced field of scenes/wheat-field-instanced.toml with 10^6 plants, 20 m square.
fn million_plants() -> String {
    scene_text("wheat-field-instanced.toml")
        .replace("rows = 160", "rows = 400")
        .replace("row_spacing_m = 0.125", "row_spacing_m = 0.05")
        .replace("plants_per_row = 625", "plants_per_row = 2500")
        .replace("plant_spacing_m = 0.032", "plant_spacing_m = 0.008")
        .replace("droplets = 200000", "droplets = 3000")
}

#[test]
fn an_instanced_canopy_of_a_million_plants_is_refused_within_the_address_space_limit() {
    let dir = tempfile::tempdir().unwrap();
    let scene = write(dir.path(), "million.toml", &million_plants());
    let out = dir.path().join("out");
    // The machine has far more memory than 1.5 GB, the process may not take it (`ulimit -v`,
    // as a batch system sets it): the limit that counts is the process's.
    let o = run_limited(
        "ulimit -v 1500000",
        &[os("run"), scene.as_os_str(), os("--out"), out.as_os_str()],
    );
    refused(&o, &["million.toml", "1000000 instanced plants", "more than the"]);
    assert!(!out.exists());
}

#[test]
fn memory_that_runs_out_before_the_estimate_is_an_exit_1_with_a_message_not_an_abort() {
    let dir = tempfile::tempdir().unwrap();
    let scene = write(dir.path(), "million.toml", &million_plants());
    // Reading the scene expands its 10^6 placements before anything can be estimated:
    // 150 MB of address space does not hold them.
    let o = run_limited("ulimit -v 150000", &[os("check"), scene.as_os_str()]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "an abort is no exit code: {err}");
    assert!(err.contains("out of memory: an allocation of") && err.contains("ulimit -v"), "{err}");
}

#[test]
fn a_write_past_the_file_size_limit_is_exit_1_and_keeps_the_previous_output() {
    let dir = tempfile::tempdir().unwrap();
    let scene = weights_and_shards(dir.path());
    let (s0, s1, merged) = (dir.path().join("s0"), dir.path().join("s1"), dir.path().join("m"));
    let o = run(&[os("merge"), s0.as_os_str(), s1.as_os_str(), os("--out"), merged.as_os_str()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let summary = std::fs::read(merged.join("summary.json")).unwrap();
    // A run's film file is about 700 kB: 100 blocks of 512 bytes hold none of it.
    let small = "ulimit -f 100";
    let sweep_out = dir.path().join("sweep");
    let commands: [Vec<&OsStr>; 3] = [
        vec![os("run"), scene.as_os_str(), os("--out"), merged.as_os_str()],
        vec![os("merge"), s0.as_os_str(), s1.as_os_str(), os("--out"), merged.as_os_str()],
        vec![
            os("sweep"),
            scene.as_os_str(),
            os("--set"),
            os("seed=1,2"),
            os("--out"),
            sweep_out.as_os_str(),
        ],
    ];
    for args in &commands[..2] {
        let o = run_limited(small, args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
        assert!(err.contains("m/film_plate.csv") && err.contains("too large"), "{err}");
        assert_eq!(std::fs::read(merged.join("summary.json")).unwrap(), summary);
    }
    // A sweep's table is small, its figures larger.
    let o = run_limited("ulimit -f 4", &commands[2]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("too large"), "{}", stderr(&o));
    assert!(!sweep_out.exists());
    let staged = listing(dir.path()).into_iter().filter(|n| n.contains("staging"));
    assert_eq!(staged.count(), 0, "a staging folder was left: {:?}", listing(dir.path()));
}

#[test]
fn damaged_or_edited_books_and_weights_are_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let scene = weights_and_shards(dir.path());
    let (s0, s1) = (dir.path().join("s0"), dir.path().join("s1"));
    let books = std::fs::read(s0.join("books.bin")).unwrap();
    let damaged = dir.path().join("damaged");
    std::fs::create_dir(&damaged).unwrap();
    std::fs::copy(s0.join("shard.json"), damaged.join("shard.json")).unwrap();
    let merge = |books: &[u8]| {
        std::fs::write(damaged.join("books.bin"), books).unwrap();
        let out = dir.path().join("merged");
        run(&[os("merge"), damaged.as_os_str(), s1.as_os_str(), os("--out"), out.as_os_str()])
    };
    // Single bits flipped all through the file, its first line included, and cut short.
    for k in 0..24 {
        let mut flipped = books.clone();
        let at = k * (books.len() - 1) / 23;
        flipped[at] ^= 1 << (k % 8);
        refused(&merge(&flipped), &["damaged/books.bin"]);
    }
    for keep in [books.len() - 1, books.len() / 2, 40] {
        refused(&merge(&books[..keep]), &["damaged/books.bin", "damaged"]);
    }
    assert!(merge(&books).status.success(), "the undamaged books merge");

    // The weights: a summed volume edited by a fifth, a flipped digit, a file cut short.
    let w = dir.path().join("w").join("weights.json");
    let text = std::fs::read_to_string(&w).unwrap();
    let sums = text.find("per_nozzle_m3").unwrap();
    let first = sums + text[sums..].find(|c: char| c.is_ascii_digit()).unwrap();
    let end = first + text[first..].find(|c: char| !"0123456789.e-".contains(c)).unwrap();
    let sum: f64 = text[first..end].parse().unwrap();
    let edited = format!("{}{:e}{}", &text[..first], 1.2 * sum, &text[end..]);
    let digit = text.find("\"wall_time_s\"").unwrap() + "\"wall_time_s\": ".len() + 2;
    let mut flipped = text.clone().into_bytes();
    flipped[digit] = if flipped[digit] == b'7' { b'8' } else { b'7' };
    let cut = text[..text.len() / 2].to_string();
    for bad in [edited.into_bytes(), flipped, cut.into_bytes()] {
        std::fs::write(&w, bad).unwrap();
        let o = run(&[
            os("run"),
            scene.as_os_str(),
            os("--shard"),
            os("1/2"),
            os("--weights"),
            dir.path().join("w").as_os_str(),
            os("--out"),
            dir.path().join("s2").as_os_str(),
        ]);
        refused(&o, &["w/weights.json"]);
    }
}

/// The turntable of scenes/turntable.toml spinning at `rpm`, its poses `step_ms` apart.
fn turntable(dir: &Path, rpm: f64, step_ms: Option<f64>) -> PathBuf {
    let mut text = scene_text("turntable.toml")
        .replace("spin_rpm = 10.0", &format!("spin_rpm = {rpm}"))
        .replace("end_time_s = 60.0", "end_time_s = 10.0");
    if let Some(step) = step_ms {
        text.push_str(&format!("\n[dynamics]\nstep_ms = {step}\n"));
    }
    write(dir, "turntable.toml", &text)
}

#[test]
fn a_sway_or_spin_faster_than_the_poses_can_show_is_refused_with_the_numbers() {
    let dir = tempfile::tempdir().unwrap();
    // 10 000 rpm with poses every 100 ms: 16.7 turns between poses, seen as -200 rpm.
    let scene = turntable(dir.path(), 10_000.0, Some(100.0));
    let o = run(&[os("check"), scene.as_os_str()]);
    refused(&o, &["bodies[0].spin_rpm", "100 ms", "dynamics.step_ms", "-200.0000 rpm"]);
    let out = dir.path().join("out");
    refused(&run(&[os("run"), scene.as_os_str(), os("--out"), out.as_os_str()]), &["spin_rpm"]);
    assert!(!out.exists());

    // A boom swaying at 1000 Hz, sampled every 1 ms: no motion at all.
    let text = scene_text("boom-roll.toml");
    assert!(text.contains("frequency_hz = 0.25"), "boom-roll sways at 0.25 Hz");
    let text = text.replace("frequency_hz = 0.25", "frequency_hz = 1000.0");
    let scene = write(dir.path(), "sway.toml", &text);
    let o = run(&[os("check"), scene.as_os_str()]);
    refused(&o, &["sway[0].frequency_hz", "1 ms", "500.0000 Hz", "0.0000 Hz"]);
}

#[test]
fn a_spin_that_bodies_csv_cannot_show_is_warned_of_and_runs() {
    let dir = tempfile::tempdir().unwrap();
    // 10 000 rpm with poses every 1 ms (6 a turn) and bodies.csv every 10 ms.
    let scene = turntable(dir.path(), 10_000.0, None);
    let o = run(&[os("check"), scene.as_os_str()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let said = crate::common::stdout(&o);
    assert!(said.contains("6.0 recorded poses a period") && said.contains("13 %"), "{said}");
    assert!(said.contains("bodies.csv has a row every 10 ms"), "{said}");
    assert!(said.contains("-2000.0000 rpm instead of 10000.0000 rpm"), "{said}");
}

#[test]
fn a_nozzle_carried_out_of_the_domain_is_an_error_at_check_and_run() {
    let dir = tempfile::tempdir().unwrap();
    let text = scene_text("track-sprayer.toml")
        .replace("velocity_m_s = [1.0, 0.0, 0.0]", "velocity_m_s = [1e6, 0.0, 0.0]");
    let scene = write(dir.path(), "fast.toml", &text);
    let names = [
        "fast.toml",
        "nozzle `11003`",
        "body `carriage`",
        "out of the domain while it sprays",
        "x = 999.4 m is above domain.max_m[0] = 2.5 m",
    ];
    refused(&run(&[os("check"), scene.as_os_str()]), &names);
    let out = dir.path().join("out");
    refused(&run(&[os("run"), scene.as_os_str(), os("--out"), out.as_os_str()]), &names);
    assert_eq!(listing(dir.path()), ["fast.toml"], "a refused run leaves nothing");
    // At 1 m/s the carriage stays inside while it sprays.
    let slow = write(dir.path(), "slow.toml", &scene_text("track-sprayer.toml"));
    assert!(run(&[os("check"), slow.as_os_str()]).status.success());
}
