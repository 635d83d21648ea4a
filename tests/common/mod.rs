//! What the end-to-end tests share: the binary, the committed scenes, scratch folders,
//! thread pools of a chosen size, and single droplets in open air.
#![allow(dead_code)]

use dropcast::Vec3;
use dropcast::geometry::{Aabb, World};
use dropcast::physics::Integrator;
use dropcast::scene::{Accuracy, Collision};
use dropcast::spray::{Birth, Volume};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// How far, relatively, a number a table prints may lie from the value it stands for: tables
/// print seven significant digits (src/output/decimal.rs), within half a unit of the
/// seventh, 5e-7 of the value; a sum of such numbers of one sign lies as near its value.
/// The 1 % over it is room for the sum's own f64 rounding.
pub const PRINTED: f64 = 5.05e-7;

/// Runs `f` on a pool of `threads` threads.
pub fn on_threads<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap().install(f)
}

pub fn manifest() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

pub fn dropcast() -> Command {
    Command::new(env!("CARGO_BIN_EXE_dropcast"))
}

/// Runs `dropcast` with `args`; fails the test if it has not ended within `limit` (a hang).
pub fn run_within(args: &[&std::ffi::OsStr], limit: Duration) -> Output {
    let mut child =
        dropcast().args(args).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > limit {
            child.kill().unwrap();
            panic!("dropcast {args:?} did not end within {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

/// A committed scene's text, its `../assets/` paths made absolute so it can live anywhere.
pub fn scene_text(name: &str) -> String {
    let text = std::fs::read_to_string(manifest().join("scenes").join(name)).unwrap();
    text.replace("\"../assets/", &format!("\"{}/assets/", manifest().display()))
}

/// The files of `dir` whose names end in `.ext`, in order.
pub fn files(dir: &Path, ext: &str) -> Vec<PathBuf> {
    let mut found: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == ext))
        .collect();
    found.sort();
    found
}

/// Writes `text` as `name` into `dir`, returning its path.
pub fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// A JSON file an output folder holds (summary.json, provenance.json).
pub fn json(path: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap()
}

/// The names in a folder, hidden ones included, sorted.
pub fn listing(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// Asserts that two runs' output folders hold the same files with the same bytes, but for
/// summary.json's timing and the call that made them (provenance.json's `invocation`, the
/// resolved scene's comment), `what` naming the difference in the message.
pub fn same_outputs(a: &Path, b: &Path, what: &str) {
    assert_eq!(listing(a), listing(b), "{what}: other files");
    for name in listing(a) {
        let (x, y) = (std::fs::read(a.join(&name)).unwrap(), std::fs::read(b.join(&name)).unwrap());
        let without = |bytes: &[u8], keys: &[&str]| {
            let mut v: serde_json::Value = serde_json::from_slice(bytes).unwrap();
            for key in keys {
                v.as_object_mut().unwrap().remove(*key);
            }
            v
        };
        if name == "summary.json" {
            let timing = ["wall_time_s", "droplets_per_s", "threads"];
            assert_eq!(without(&x, &timing), without(&y, &timing), "{what}: summary.json");
        } else if name == "provenance.json" {
            let call = ["invocation"];
            assert_eq!(without(&x, &call), without(&y, &call), "{what}: provenance.json");
        } else if name == "resolved_scene.toml" {
            let scene = |bytes: &[u8]| {
                let text = String::from_utf8(bytes.to_vec()).unwrap();
                text.lines().filter(|l| !l.starts_with('#')).collect::<Vec<_>>().join("\n")
            };
            assert_eq!(scene(&x), scene(&y), "{what}: resolved_scene.toml");
        } else {
            assert!(x == y, "{what}: {name} differs");
        }
    }
}

/// Open air: no targets, a cube of 200 km, its ground at its floor.
pub fn open_air() -> World {
    let far = 1e5;
    World::build(&[], -far, Aabb { min: Vec3::splat(-far), max: Vec3::splat(far) })
}

/// The default integrator at `tolerance_m`, with no step limit to speak of.
pub fn accuracy(tolerance_m: f64) -> Accuracy {
    Accuracy {
        tolerance_m,
        max_step_s: 1.0,
        max_steps: 100_000_000,
        integrator: Integrator::Exponential,
        collision: Collision::Ray,
    }
}

/// Droplet `index` (its random stream) born at rest at `position` at time zero.
pub fn at_rest(index: u32, position: Vec3, diameter_m: f64) -> Birth {
    Birth {
        index,
        nozzle: 0,
        time_s: 0.0,
        position,
        velocity: Vec3::ZERO,
        diameter_m,
        nonvolatile_kg: 0.0,
        volume: Volume::from_m3(1e-12),
    }
}

/// A scene of one canopy target `name`, whose plants are `entries` (`[[targets.plants]]` or
/// `[[targets.rows]]` tables), under `nozzle` (its model key) 0.8 m above the ground in still
/// air, sprayed for `spray_time_s`, in a domain 4 m square and 1.5 m high.
pub fn canopy_scene_text(name: &str, entries: &str, nozzle: &str, spray_time_s: f64) -> String {
    format!(
        r#"seed = 3
droplets = 4000
spray_time_s = {spray_time_s}
end_time_s = 100.0
[physics]
effects = ["gravity", "drag"]
[domain]
min_m = [-2.0, -2.0, 0.0]
max_m = [2.0, 2.0, 1.5]
[ground]
z_m = 0.0
[[nozzles]]
{nozzle}
position_m = [0.0, 0.0, 0.8]
[[targets]]
kind = "canopy"
name = "{name}"
{entries}"#
    )
}

/// Little-endian values of N bytes each.
pub fn le<const N: usize, T>(data: &[u8], from: fn([u8; N]) -> T) -> Vec<T> {
    data.chunks_exact(N).map(|c| from(c.try_into().unwrap())).collect()
}

/// A VTK XML file with raw appended data (little-endian, UInt64 block headers), read as the
/// VTK file formats document describes it: its XML header, then after `_` the blocks, each
/// its length in bytes and its data, that each DataArray's offset points at.
pub struct VtkFile {
    /// The XML before the appended data.
    header: String,
    /// Each array's name (an unnamed one's is "points"), type and data.
    arrays: Vec<(String, String, Vec<u8>)>,
    /// The field data's string arrays (ASCII: each name's bytes as char codes, each name
    /// ended by a 0), by name.
    pub names: Vec<(String, Vec<String>)>,
}

impl VtkFile {
    /// The file at `path`, whose data set must be of `kind` (`UnstructuredGrid`).
    pub fn read(path: &Path, kind: &str) -> Self {
        let bytes = std::fs::read(path).unwrap();
        let tag = b"<AppendedData encoding=\"raw\">";
        let at = bytes.windows(tag.len()).position(|w| w == tag).expect("raw appended data");
        let header = std::str::from_utf8(&bytes[..at]).unwrap().to_string();
        let file = attributes(header.split("<VTKFile").nth(1).unwrap());
        assert_eq!(file["type"], kind);
        assert_eq!(
            (file["byte_order"].as_str(), file["header_type"].as_str()),
            ("LittleEndian", "UInt64")
        );
        assert!(header.contains(&format!("<{kind}")) && bytes.ends_with(b"</VTKFile>\n"));
        let underscore =
            at + tag.len() + bytes[at + tag.len()..].iter().position(|&b| b == b'_').unwrap();
        let data = &bytes[underscore + 1..];
        let arrays = header
            .split("<DataArray")
            .skip(1)
            .map(|a| {
                let a = attributes(a.split("/>").next().unwrap());
                assert_eq!(a["format"], "appended");
                let offset: usize = a["offset"].parse().unwrap();
                let length =
                    u64::from_le_bytes(data[offset..offset + 8].try_into().unwrap()) as usize;
                let block = data[offset + 8..offset + 8 + length].to_vec();
                let name = a.get("Name").cloned().unwrap_or_else(|| "points".into());
                (name, a["type"].clone(), block)
            })
            .collect();
        let names = header
            .split("<Array ")
            .skip(1)
            .map(|a| {
                let attributes = attributes(a);
                let kind = (attributes["type"].as_str(), attributes["format"].as_str());
                assert_eq!(kind, ("String", "ascii"));
                let text = a.split_once('>').unwrap().1.split("</Array>").next().unwrap();
                let codes: Vec<u8> =
                    text.split_whitespace().map(|c| c.parse::<i8>().unwrap() as u8).collect();
                let mut names: Vec<String> = codes
                    .split(|&c| c == 0)
                    .map(|n| String::from_utf8(n.to_vec()).unwrap())
                    .collect();
                assert_eq!(names.pop().as_deref(), Some(""), "every name ends with a 0");
                assert_eq!(names.len().to_string(), attributes["NumberOfTuples"]);
                (attributes["Name"].clone(), names)
            })
            .collect();
        VtkFile { header, arrays, names }
    }

    /// The attributes of the header's first tag `name` (`Piece`).
    pub fn tag(&self, name: &str) -> std::collections::HashMap<String, String> {
        let open = format!("<{name} ");
        attributes(self.header.split(&open).nth(1).unwrap_or_else(|| panic!("no {name}")))
    }

    /// The data of the array `name`, whose type must be `ty`.
    pub fn array(&self, name: &str, ty: &str) -> &[u8] {
        let (_, t, data) =
            self.arrays.iter().find(|a| a.0 == name).unwrap_or_else(|| panic!("no {name}"));
        assert_eq!(t, ty, "{name}");
        data
    }

    /// The field data's list of names `name`.
    pub fn names(&self, name: &str) -> &[String] {
        let (_, names) =
            self.names.iter().find(|n| n.0 == name).unwrap_or_else(|| panic!("no {name}"));
        names
    }
}

/// The attributes of an XML tag's text: `key="value"` pairs.
fn attributes(tag: &str) -> std::collections::HashMap<String, String> {
    let tag = tag.split('>').next().unwrap();
    let mut pairs = std::collections::HashMap::new();
    let mut rest = tag;
    while let Some((key, after)) = rest.split_once("=\"") {
        let (value, next) = after.split_once('"').unwrap();
        pairs.insert(key.split_whitespace().last().unwrap().to_string(), value.to_string());
        rest = next;
    }
    pairs
}
