//! Oxford Lasers VisiSize exports: individual particle files (.vsp) and analysis reports
//! (.txt) of the same run, one pair per measuring point.

use super::error::{MeasurementError, line_error, number, read};
use super::{MeasuredDroplet, MeasuredPoint};
use std::path::{Path, PathBuf};

/// What the fit takes from an analysis report.
#[derive(Clone, Debug, PartialEq)]
pub struct InstrumentReport {
    /// The instrument's volume percentiles DV10, DV50, DV90, m.
    pub dv_m: [f64; 3],
    /// Video frames of the run.
    pub frames: f64,
    /// Diameter classes [lower, upper) in m with their probe volume (mm3).
    pub classes: Vec<(f64, f64, f64)>,
}

/// Reads an analysis report.
pub fn read_report(path: &Path) -> Result<InstrumentReport, MeasurementError> {
    let text = read(path)?;
    let missing = |what: &str| MeasurementError::File {
        path: path.into(),
        problem: format!("has no {what}"),
    };
    let mut dv = [None; 3];
    let (mut frames, mut classes) = (None, Vec::new());
    let (mut in_percentiles, mut in_classes) = (false, false);
    for (i, line) in text.lines().enumerate() {
        let n = i + 1;
        let fields: Vec<&str> = line.split('\t').collect();
        let key = fields[0].trim().trim_matches('"');
        if line.starts_with("Volume percentiles") {
            in_percentiles = true;
            continue;
        }
        if in_percentiles {
            match key {
                "10%" | "50%" | "90%" if fields.len() >= 2 => {
                    let k = match key {
                        "10%" => 0,
                        "50%" => 1,
                        _ => 2,
                    };
                    dv[k] = Some(1e-6 * number(path, n, fields[1], key)?);
                    continue;
                }
                _ => in_percentiles = false,
            }
        }
        if key == "Video frames" && fields.len() >= 2 {
            frames = Some(number(path, n, fields[1], "Video frames")?);
        }
        if line.starts_with("\"DIAMETER (microns)\"") {
            in_classes = true;
            continue;
        }
        if in_classes {
            let cols: Vec<&str> = line.split(',').collect();
            if cols.len() < 4 || cols[0].trim().parse::<f64>().is_err() {
                in_classes = false;
                continue;
            }
            let lo = number(path, n, cols[0], "class lower diameter")?;
            let hi = number(path, n, cols[1], "class upper diameter")?;
            let volume = number(path, n, cols[3], "probe volume")?;
            if !(lo > 0.0 && hi > lo && volume > 0.0) {
                return Err(line_error(
                    path,
                    n,
                    "a class needs 0 < lower < upper and a probe volume > 0",
                ));
            }
            classes.push((1e-6 * lo, 1e-6 * hi, volume));
        }
    }
    let dv_m = [
        dv[0].ok_or_else(|| missing("volume percentile 10%"))?,
        dv[1].ok_or_else(|| missing("volume percentile 50%"))?,
        dv[2].ok_or_else(|| missing("volume percentile 90%"))?,
    ];
    if classes.is_empty() {
        return Err(missing("diameter class table (\"DIAMETER (microns)\" with PROBE VOLUME)"));
    }
    Ok(InstrumentReport {
        dv_m,
        frames: frames.ok_or_else(|| missing("\"Video frames\""))?,
        classes,
    })
}

/// Reads an individual particle file: (diameter m, speed m/s, angle deg) per droplet.
pub fn read_particles(path: &Path) -> Result<Vec<(f64, f64, f64)>, MeasurementError> {
    let text = read(path)?;
    let mut rows = Vec::new();
    let mut header = false;
    for (i, line) in text.lines().enumerate() {
        let n = i + 1;
        if !header {
            header = line.trim_start().starts_with("Frame");
            continue;
        }
        if line.trim().is_empty() {
            continue;
        }
        let f: Vec<&str> = line.split('\t').collect();
        if f.len() < 5 {
            return Err(line_error(
                path,
                n,
                format!("expected 6 tab-separated fields, got {}", f.len()),
            ));
        }
        let d = number(path, n, f[2], "Diameter")?;
        let v = number(path, n, f[3], "Velocity")?;
        let a = number(path, n, f[4], "Angle")?;
        if d <= 0.0 || v < 0.0 {
            return Err(line_error(path, n, "needs Diameter > 0 and Velocity >= 0"));
        }
        rows.push((1e-6 * d, v, a));
    }
    if !header {
        return Err(MeasurementError::File {
            path: path.into(),
            problem: "has no `Frame ...` header line".into(),
        });
    }
    Ok(rows)
}

/// How measuring points are placed and angles read.
pub struct Layout {
    placement: Placement,
    /// Sign that turns the instrument's angle into positive-outward at positive y.
    angle_sign: f64,
}

enum Placement {
    /// File-name pattern with `{pos}` for the position along the fan, in units of `unit_m`.
    Pattern { regex: regex::Regex, unit_m: f64 },
    /// File stem to (x, y), m.
    Manifest(std::collections::HashMap<String, [f64; 2]>),
}

impl Layout {
    /// `pattern` like `43.5-*-11003-{pos}-2`: `{pos}` matches a signed decimal number and `*`
    /// anything; positions lie on the fan's axis, `unit_m` metres per unit of `{pos}`.
    pub fn from_pattern(pattern: &str, unit_m: f64, angle_sign: f64) -> Result<Self, String> {
        if !pattern.contains("{pos}") {
            return Err(format!("pattern `{pattern}` has no {{pos}}"));
        }
        let escaped = regex::escape(pattern)
            .replace(r"\{pos\}", r"(-?[0-9]+(?:\.[0-9]+)?)")
            .replace(r"\*", ".*?");
        let regex = regex::Regex::new(&format!("^{escaped}$")).map_err(|e| e.to_string())?;
        Ok(Self { placement: Placement::Pattern { regex, unit_m }, angle_sign })
    }

    /// A manifest CSV `file,x_mm,y_mm`, one row per measuring point (file without extension).
    pub fn from_manifest(path: &Path, angle_sign: f64) -> Result<Self, MeasurementError> {
        let text = read(path)?;
        let mut lines = text.lines().enumerate();
        if lines.next().map(|(_, h)| h.replace(' ', "")) != Some("file,x_mm,y_mm".into()) {
            return Err(line_error(path, 1, "header must be file,x_mm,y_mm"));
        }
        let mut points = std::collections::HashMap::new();
        for (i, line) in lines.filter(|(_, l)| !l.trim().is_empty()) {
            let f: Vec<&str> = line.split(',').collect();
            if f.len() != 3 {
                return Err(line_error(path, i + 1, format!("expected 3 fields, got {}", f.len())));
            }
            let (x, y) = (number(path, i + 1, f[1], "x_mm")?, number(path, i + 1, f[2], "y_mm")?);
            let stem = f[0].trim().trim_end_matches(".vsp").to_string();
            if points.insert(stem.clone(), [1e-3 * x, 1e-3 * y]).is_some() {
                return Err(line_error(path, i + 1, format!("`{stem}` is listed twice")));
            }
        }
        Ok(Self { placement: Placement::Manifest(points), angle_sign })
    }

    fn position(&self, stem: &str) -> Option<[f64; 2]> {
        match &self.placement {
            Placement::Pattern { regex, unit_m } => {
                let caps = regex.captures(stem)?;
                caps[1].parse::<f64>().ok().map(|p| [0.0, p * unit_m])
            }
            Placement::Manifest(points) => points.get(stem).copied(),
        }
    }
}

/// Reads every `.vsp` in `dir` whose name matches the layout, with its `.txt` report, into
/// measuring points sorted along the fan; returns them with the diameter range covered.
pub fn read_visisize_dir(
    dir: &Path,
    layout: &Layout,
) -> Result<(Vec<MeasuredPoint>, [f64; 2]), MeasurementError> {
    let entries = std::fs::read_dir(dir)
        .map_err(|source| MeasurementError::Io { path: dir.into(), source })?;
    let mut files: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x.eq_ignore_ascii_case("vsp")))
        .collect();
    files.sort();
    let mut points = Vec::new();
    let mut range = [f64::INFINITY, 0.0f64];
    for vsp in files {
        let stem = vsp.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        let Some(position_m) = layout.position(&stem) else { continue };
        let y = position_m[1];
        let txt = vsp.with_extension("txt");
        let report = read_report(&txt)?;
        let particles = read_particles(&vsp)?;
        let mut droplets = Vec::with_capacity(particles.len());
        for (d, v, a) in particles {
            let class = report.classes.iter().find(|c| d >= c.0 && d < c.1).or_else(|| {
                // Droplets on the outer edges of the table belong to its first or last class.
                if d < report.classes[0].0 { report.classes.first() } else { report.classes.last() }
            });
            let probe = class.expect("a report has classes").2;
            let outward = layout.angle_sign * if y < 0.0 { -a } else { a };
            droplets.push(MeasuredDroplet {
                diameter_m: d,
                speed_m_s: v,
                angle_rad: outward.to_radians(),
                weight: 1.0 / probe,
            });
        }
        if droplets.is_empty() {
            return Err(MeasurementError::File { path: vsp, problem: "holds no droplets".into() });
        }
        range[0] = range[0].min(report.classes[0].0);
        range[1] = range[1].max(report.classes[report.classes.len() - 1].1);
        points.push(MeasuredPoint {
            source: vsp,
            position_m,
            droplets,
            duration: report.frames,
            report: Some(report),
        });
    }
    if points.is_empty() {
        return Err(MeasurementError::File {
            path: dir.into(),
            problem: "has no .vsp file matching the pattern".into(),
        });
    }
    points.sort_by(|a, b| a.position_m[1].total_cmp(&b.position_m[1]));
    if let Some(w) = points.windows(2).find(|w| w[0].position_m[1] == w[1].position_m[1]) {
        return Err(MeasurementError::File {
            path: w[1].source.clone(),
            problem: format!("has the same position as {}", w[0].source.display()),
        });
    }
    Ok((points, range))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_pattern_reads_signed_positions_with_a_double_minus() {
        let l = Layout::from_pattern("43.5-*-11003-{pos}-2", 0.0254, -1.0).unwrap();
        assert_eq!(l.position("43.5-10-11003--7-2"), Some([0.0, -7.0 * 0.0254]));
        assert_eq!(l.position("43.5-18-11003-0-2"), Some([0.0, 0.0]));
        assert_eq!(l.position("43.5-34-11003-16-2"), Some([0.0, 16.0 * 0.0254]));
        assert_eq!(l.position("other"), None);
    }

    #[test]
    fn a_manifest_places_points_by_file() {
        let dir = tempfile::tempdir().unwrap();
        let m = dir.path().join("points.csv");
        std::fs::write(&m, "file,x_mm,y_mm\nrun-a.vsp,0,-25.4\nrun-b,10,50\n").unwrap();
        let l = Layout::from_manifest(&m, 1.0).unwrap();
        assert_eq!(l.position("run-a"), Some([0.0, -0.0254]));
        assert_eq!(l.position("run-b"), Some([0.01, 0.05]));
        assert_eq!(l.position("run-c"), None);
        std::fs::write(&m, "file,x_mm,y_mm\nrun-a,0,x\n").unwrap();
        let e = Layout::from_manifest(&m, 1.0).err().unwrap().to_string();
        assert!(e.contains("points.csv:2") && e.contains("y_mm"), "{e}");
    }

    #[test]
    fn malformed_files_name_the_file_and_line() {
        let dir = tempfile::tempdir().unwrap();
        let vsp = dir.path().join("a.vsp");
        std::fs::write(&vsp, "header\nFrame \tParticle ID\tDiameter\tVelocity\tAngle\tShape Factor\n1\t1\t82.1\t4.1\t-5.7\t0.86\n1\t2\tabc\t3.7\t-3.5\t0.87\n").unwrap();
        let e = read_particles(&vsp).unwrap_err().to_string();
        assert!(e.contains("a.vsp:4") && e.contains("Diameter") && e.contains("abc"), "{e}");
        let txt = dir.path().join("a.txt");
        std::fs::write(&txt, "Volume percentiles:\n\"10%\"\t74.8\n\"50%\"\t158.0\n").unwrap();
        let e = read_report(&txt).unwrap_err().to_string();
        assert!(e.contains("a.txt") && e.contains("90%"), "{e}");
    }
}
