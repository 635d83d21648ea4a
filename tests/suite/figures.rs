//! Figures a researcher can put in a paper: every shipped scene's figures, and a sweep's of
//! a plate and of a field, are read back as SVG and checked for axis labels with units,
//! typeset units (µm, µL/cm², never `um`, `uL`, `cm2`), titles without Markdown, and no
//! empty panel: each title stands over a stretch of the figure that holds data.

use crate::common::{dropcast, files, manifest, stderr};
use std::path::{Path, PathBuf};

/// What a figure shows: its width, its texts (with their size and place), and the
/// horizontal extent of every mark drawn in a colour (data, legends, colour bars).
struct Figure {
    width: f64,
    texts: Vec<(String, f64, f64)>,
    marks: Vec<(f64, f64)>,
}

fn number(node: roxmltree::Node, name: &str) -> Option<f64> {
    node.attribute(name)?.parse().ok()
}

/// Whether a colour is one of data (not black, white or a grey of the axes and grid).
fn coloured(colour: Option<&str>) -> bool {
    let Some(hex) = colour.and_then(|c| c.strip_prefix('#')).filter(|c| c.len() == 6) else {
        return false;
    };
    let channel = |i: usize| u8::from_str_radix(&hex[i..i + 2], 16).unwrap_or(0);
    !(channel(0) == channel(2) && channel(2) == channel(4))
}

fn read(path: &Path) -> Figure {
    let text = std::fs::read_to_string(path).unwrap();
    let doc = roxmltree::Document::parse(&text).unwrap_or_else(|e| panic!("{path:?}: {e}"));
    let root = doc.root_element();
    let width = number(root, "width").expect("an SVG width");
    let mut texts = Vec::new();
    let mut marks = Vec::new();
    for node in root.descendants().filter(|n| n.is_element()) {
        let x = number(node, "x").unwrap_or(0.0);
        match node.tag_name().name() {
            "text" => {
                let content: String =
                    node.descendants().filter(|n| n.is_text()).filter_map(|n| n.text()).collect();
                let size = number(node, "font-size").unwrap_or(0.0);
                texts.push((content.trim().to_string(), size, x));
            }
            "image" => marks.push((x, x + number(node, "width").unwrap_or(0.0))),
            tag => {
                if !(coloured(node.attribute("stroke")) || coloured(node.attribute("fill"))) {
                    continue;
                }
                let xs: Vec<f64> = match tag {
                    "polyline" | "polygon" => node
                        .attribute("points")
                        .unwrap_or("")
                        .split_whitespace()
                        .filter_map(|p| p.split(',').next()?.parse().ok())
                        .collect(),
                    "circle" => number(node, "cx").into_iter().collect(),
                    "rect" => vec![x, x + number(node, "width").unwrap_or(0.0)],
                    "line" => ["x1", "x2"].iter().filter_map(|a| number(node, a)).collect(),
                    _ => Vec::new(),
                };
                if let (Some(lo), Some(hi)) =
                    (xs.iter().copied().reduce(f64::min), xs.iter().copied().reduce(f64::max))
                {
                    marks.push((lo, hi));
                }
            }
        }
    }
    Figure { width, texts, marks }
}

/// Units as the figures typeset them, after the `, ` that ends an axis label.
const UNITS: [&str; 14] =
    ["m", "mm", "µm", "s", "m/s", "µL/cm²", "kg/m³", "m²", "°", "L/min", "bar", "Hz", "K", "°C"];

/// Whether an axis label says its unit: `quantity, unit` (possibly `(log scale)` after it),
/// a percentage, or a dimensionless number or fraction named as such.
fn has_unit(label: &str) -> bool {
    let unit = label.rsplit_once(", ").map(|(_, u)| u.trim_end_matches(" (log scale)"));
    unit.is_some_and(|u| UNITS.contains(&u))
        || label.contains('%')
        || label.contains("number")
        || label.contains("fraction")
}

fn check(path: &Path) -> Vec<String> {
    let f = read(path);
    let name = path.display();
    let mut problems = Vec::new();
    for (text, _, _) in &f.texts {
        for ascii in ["um", "uL", "cm2", "m2", "m3", "kg/m3", "uL/cm2"] {
            let word =
                |w: &str| w.trim_matches(|c: char| !c.is_alphanumeric() && c != '/') == ascii;
            if text.split([' ', ',', '(', ')']).any(word) {
                problems.push(format!("{name}: `{text}` types `{ascii}`"));
            }
        }
        if text.contains('`') {
            problems.push(format!("{name}: `{text}` shows Markdown backticks"));
        }
    }
    // Axis labels are the texts of the tick labels' size that name a quantity: words, not
    // numbers. Every figure has at least two, each with its unit.
    let axis_labels: Vec<&String> = f
        .texts
        .iter()
        .filter(|(t, size, _)| {
            let quantity = t.contains(", ") || t.contains('%');
            *size < 13.0 && quantity && t.chars().any(char::is_alphabetic)
        })
        .map(|(t, _, _)| t)
        .collect();
    let with_units = axis_labels.iter().filter(|l| has_unit(l)).count();
    if with_units < 2 {
        problems.push(format!("{name}: fewer than two axis labels with units in {axis_labels:?}"));
    }
    // Titles (the large texts) split the figure into panels; each panel holds data, and its
    // title stands over it.
    let mut titles: Vec<f64> =
        f.texts.iter().filter(|(_, size, _)| *size >= 13.0).map(|(_, _, x)| *x).collect();
    titles.sort_by(f64::total_cmp);
    if titles.is_empty() {
        problems.push(format!("{name}: no title"));
    }
    for (i, x) in titles.iter().enumerate() {
        let lo = if i == 0 { 0.0 } else { 0.5 * (titles[i - 1] + x) };
        let hi = titles.get(i + 1).map_or(f.width, |next| 0.5 * (x + next));
        let inside: Vec<&(f64, f64)> =
            f.marks.iter().filter(|(a, b)| *a >= lo - 1.0 && *b <= hi + 1.0).collect();
        let (a, b) = inside.iter().fold((f64::MAX, f64::MIN), |(a, b), m| (a.min(m.0), b.max(m.1)));
        // Plotting areas fill most of their panel; a blank half does not.
        if inside.is_empty() || b - a < 0.6 * (hi - lo) {
            problems.push(format!(
                "{name}: the panel from x = {lo} to {hi} under the title at {x} is (nearly) empty"
            ));
        }
    }
    problems
}

#[test]
fn every_shipped_scenes_figures_have_units_and_no_empty_panel() {
    let out = tempfile::tempdir().unwrap();
    let scenes = files(&manifest().join("scenes"), "toml");
    assert!(scenes.len() >= 20, "{scenes:?}");
    // Small runs: the figures, not the statistics, are under test. Two at a time.
    let runs: Vec<(PathBuf, Vec<String>)> = scenes
        .iter()
        .map(|scene| {
            let name = scene.file_stem().unwrap().to_string_lossy().into_owned();
            // A direct boom shares its droplets among 40 nozzles: at 500 which collectors
            // catch one is luck, and its curve can span less than the panel's check asks.
            let droplets = if name == "drift-boom-direct" { "5000" } else { "500" };
            let args = ["run", &scene.to_string_lossy(), "--droplets", droplets, "--out"]
                .map(String::from)
                .into_iter()
                .chain([out.path().join(&name).to_string_lossy().into_owned()])
                .collect();
            (out.path().join(name), args)
        })
        .chain(
            [
                ("flat-plate-500mm.toml", "liquid.density_kg_m3=998,1100"),
                ("drift-boom.toml", "field.boom.height_m=0.5,0.7"),
            ]
            .map(|(scene, set)| {
                let dir = out.path().join(format!("sweep-{scene}"));
                let scene = manifest().join("scenes").join(scene);
                let args =
                    ["sweep", &scene.to_string_lossy(), "--set", set, "--droplets", "500", "--out"]
                        .map(String::from)
                        .into_iter()
                        .chain([dir.to_string_lossy().into_owned()])
                        .collect();
                (dir, args)
            }),
        )
        .collect();
    std::thread::scope(|s| {
        for half in runs.chunks(runs.len().div_ceil(2)) {
            s.spawn(move || {
                for (_, args) in half {
                    let o = dropcast().args(args).output().unwrap();
                    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
                }
            });
        }
    });
    let mut problems = Vec::new();
    let mut figures = 0;
    for (dir, _) in &runs {
        for svg in files(dir, "svg") {
            figures += 1;
            problems.extend(check(&svg));
        }
    }
    assert!(figures >= 50, "only {figures} figures");
    assert!(problems.is_empty(), "{} problems:\n{}", problems.len(), problems.join("\n"));
}

#[test]
fn the_checks_find_what_they_look_for() {
    let dir = tempfile::tempdir().unwrap();
    let write = |name: &str, body: &str| {
        let path = dir.path().join(name);
        std::fs::write(&path, format!("<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"1200\" height=\"500\">{body}</svg>")).unwrap();
        path
    };
    let axes = "<text x=\"10\" font-size=\"9\">diameter, µm</text><text x=\"10\" font-size=\"9\">volume, %</text>";
    let good = write(
        "good.svg",
        &format!(
            "<text x=\"600\" font-size=\"16\">Title</text>{axes}<polyline stroke=\"#0000FF\" points=\"100,1 1100,2\"/>"
        ),
    );
    assert_eq!(check(&good), Vec::<String>::new());
    // Data in the right half only, under a title over the right half: the left is blank.
    let blank = write(
        "blank.svg",
        &format!(
            "<text x=\"900\" font-size=\"16\">Title</text>{axes}<polyline stroke=\"#0000FF\" points=\"700,1 1100,2\"/>"
        ),
    );
    assert!(check(&blank).iter().any(|p| p.contains("empty")), "{:?}", check(&blank));
    let ascii = write(
        "ascii.svg",
        "<text x=\"600\" font-size=\"16\">On `plate`</text><text font-size=\"9\">deposit, uL/cm2</text><text font-size=\"9\">x</text><polyline stroke=\"#0000FF\" points=\"100,1 1100,2\"/>",
    );
    let problems = check(&ascii);
    assert!(problems.iter().any(|p| p.contains("types `uL/cm2`")), "{problems:?}");
    assert!(problems.iter().any(|p| p.contains("backticks")), "{problems:?}");
    assert!(problems.iter().any(|p| p.contains("axis labels with units")), "{problems:?}");
}
