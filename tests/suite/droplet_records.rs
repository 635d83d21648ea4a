//! droplets.csv: every droplet's birth and fate, written only when a scene asks for it, and
//! agreeing with the books it was booked into.

use crate::common::{PRINTED, dropcast, listing, scene_text, stderr, write};
use std::collections::BTreeMap;

fn run(text: &str) -> (tempfile::TempDir, std::path::PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let scene = write(dir.path(), "scene.toml", text);
    let out = dir.path().join("out");
    let o = dropcast().arg("run").arg(&scene).arg("--out").arg(&out).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    (dir, out)
}

#[test]
fn droplets_csv_lists_every_droplet_once_as_the_books_counted_it() {
    let text = scene_text("flat-plate-500mm.toml")
        .replace("droplets = 20000", "droplets = 3000")
        .replace("[liquid]", "[liquid]\nnonvolatile_g_per_l = 5.0")
        .replace("[outputs.transverse]", "[outputs]\ndroplets = true\n\n[outputs.transverse]");
    let (_dir, out) = run(&text);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let mut rows = csv::Reader::from_path(out.join("droplets.csv")).unwrap();
    let headers = rows.headers().unwrap().clone();
    let col = |name: &str| headers.iter().position(|h| h == name).unwrap();
    let (mut fates, mut plate_ul) = (BTreeMap::<String, u64>::new(), 0.0);
    let film_rows = csv::Reader::from_path(out.join("film_plate.csv")).unwrap().records().count();
    for (i, row) in rows.records().enumerate() {
        let row = row.unwrap();
        let number = |name: &str| row[col(name)].parse::<f64>().unwrap();
        assert_eq!(row[col("droplet")].parse::<usize>().unwrap(), i, "in birth order");
        *fates.entry(row[col("fate")].to_string()).or_default() += 1;
        // 5 g/L of the droplet's own volume, in ng.
        let d_m = 1e-6 * number("birth_diameter_um");
        let own_ng = 5.0 * std::f64::consts::PI / 6.0 * d_m.powi(3) * 1e12;
        // Both printed to seven digits, the diameter's cubed.
        assert!((number("nonvolatile_ng") / own_ng - 1.0).abs() < 4.0 * PRINTED, "row {i}");
        if &row[col("fate")] == "deposited" {
            assert_eq!(&row[col("target")], "plate");
            assert!(row[col("triangle")].parse::<usize>().unwrap() < film_rows);
            plate_ul += number("volume_ul");
        } else {
            assert!(row[col("target")].is_empty() && row[col("triangle")].is_empty());
        }
    }
    assert_eq!(fates.values().sum::<u64>(), 3000);
    for (fate, key) in
        [("deposited", "deposited"), ("ground", "ground"), ("left_domain", "left_domain")]
    {
        let booked = summary["fates"][key]["droplets"].as_u64().unwrap();
        assert_eq!(fates.get(fate).copied().unwrap_or(0), booked, "{fate}");
    }
    // Summed in f64 from rows printed to seven digits, against the exact books.
    let booked_ul = 1e9 * summary["fates"]["deposited"]["volume_m3"].as_f64().unwrap();
    assert!((plate_ul / booked_ul - 1.0).abs() < PRINTED, "{plate_ul} vs {booked_ul}");
}

#[test]
fn without_the_key_no_droplet_is_kept() {
    let text = scene_text("flat-plate-500mm.toml").replace("droplets = 20000", "droplets = 500");
    let (_dir, out) = run(&text);
    assert!(!listing(&out).contains(&"droplets.csv".to_string()), "{:?}", listing(&out));
}
