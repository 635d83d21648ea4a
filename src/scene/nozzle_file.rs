//! The nozzle file: a generic nozzle model as supporting points of a generation plane.
//!
//! ```toml
//! [nozzle]
//! name = "110-03 flat fan at 3 bar"
//! provenance = "where the values come from"
//! pressure_bar = 3.0
//! flow_rate_l_min = 1.18
//! generation_plane_below_nozzle_m = 0.1
//! diameter_range_um = [10.0, 1000.0]   # diameters drawn
//!
//! [footprint]                           # truncated normal along the fan, elliptic across it
//! sigma_y0_mm = 72.0
//! y_max_mm = 143.0
//! sigma_x0_mm = 6.0
//!
//! [[points]]
//! position_mm = [0.0, 0.0]              # x, y in the generation plane, nozzle frame
//! diameter = { family = "rosin_rammler", measure = "volume", scale_um = 210.0, shape = 2.4 }
//! speed = { diameter_um = [50.0, 400.0], mean_m_s = [6.0, 14.0], sd_m_s = [1.0, 2.0] }
//! angle = { diameter_um = [50.0, 400.0], mean_deg = [0.0, 0.0], sd_deg = [4.0, 2.0] }
//! ```

use super::SceneError;
use super::error::Check;
use crate::nozzle::{
    DiameterSampler, DiameterTable, Family, Footprint, Measure, NozzleModel, SupportingPoint,
};
use serde::Deserialize;
use std::path::Path;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct NozzleFile {
    nozzle: Header,
    footprint: FootprintFile,
    points: Vec<PointFile>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Header {
    name: String,
    provenance: String,
    pressure_bar: f64,
    flow_rate_l_min: f64,
    generation_plane_below_nozzle_m: f64,
    diameter_range_um: [f64; 2],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FootprintFile {
    sigma_y0_mm: f64,
    y_max_mm: f64,
    sigma_x0_mm: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PointFile {
    position_mm: [f64; 2],
    diameter: DiameterFile,
    speed: SpeedFile,
    angle: AngleFile,
}

#[derive(Deserialize)]
#[serde(tag = "family", rename_all = "snake_case", deny_unknown_fields)]
enum DiameterFile {
    LogNormal {
        measure: MeasureFile,
        median_um: f64,
        sigma_ln: f64,
    },
    RosinRammler {
        measure: MeasureFile,
        scale_um: f64,
        shape: f64,
    },
}

#[derive(Clone, Copy, Deserialize)]
#[serde(rename_all = "snake_case")]
enum MeasureFile {
    Number,
    Volume,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SpeedFile {
    diameter_um: Vec<f64>,
    mean_m_s: Vec<f64>,
    sd_m_s: Vec<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct AngleFile {
    diameter_um: Vec<f64>,
    mean_deg: Vec<f64>,
    sd_deg: Vec<f64>,
}

pub(super) fn read_text(path: &Path) -> Result<String, SceneError> {
    std::fs::read_to_string(path).map_err(|source| SceneError::Io {
        path: path.into(),
        source,
    })
}

pub(super) fn parse<T: for<'de> Deserialize<'de>>(
    path: &Path,
    text: &str,
) -> Result<T, SceneError> {
    toml::from_str(text).map_err(|e| SceneError::Syntax {
        path: path.into(),
        message: e.to_string(),
    })
}

/// Reads and validates a nozzle file.
pub fn read_nozzle_file(path: &Path) -> Result<NozzleModel, SceneError> {
    let file: NozzleFile = parse(path, &read_text(path)?)?;
    let c = Check { path };
    let h = &file.nozzle;
    let depth = c.positive(
        "nozzle.generation_plane_below_nozzle_m",
        h.generation_plane_below_nozzle_m,
    )?;
    let [d_lo, d_hi] = h.diameter_range_um;
    c.positive("nozzle.diameter_range_um[0]", d_lo)?;
    c.positive("nozzle.diameter_range_um[1]", d_hi)?;
    if d_hi <= d_lo {
        return Err(c.invalid(
            "nozzle.diameter_range_um",
            "must be [smallest, largest] with smallest < largest",
        ));
    }
    let f = &file.footprint;
    let footprint = Footprint {
        sigma_y0_m: 1e-3 * c.positive("footprint.sigma_y0_mm", f.sigma_y0_mm)?,
        y_max_m: 1e-3 * c.positive("footprint.y_max_mm", f.y_max_mm)?,
        sigma_x0_m: 1e-3 * c.non_negative("footprint.sigma_x0_mm", f.sigma_x0_mm)?,
    };
    if file.points.is_empty() {
        return Err(c.invalid("points", "needs at least one supporting point ([[points]])"));
    }
    let points = file
        .points
        .iter()
        .enumerate()
        .map(|(i, p)| point(&c, &format!("points[{i}]"), p, [1e-6 * d_lo, 1e-6 * d_hi]))
        .collect::<Result<_, _>>()?;
    Ok(NozzleModel {
        name: h.name.clone(),
        provenance: h.provenance.clone(),
        flow_rate_m3_s: l_min_to_m3_s(c.positive("nozzle.flow_rate_l_min", h.flow_rate_l_min)?),
        pressure_pa: 1e5 * c.positive("nozzle.pressure_bar", h.pressure_bar)?,
        generation_depth_m: depth,
        footprint,
        points,
    })
}

pub(super) fn l_min_to_m3_s(l_min: f64) -> f64 {
    l_min * 1e-3 / 60.0
}

fn point(
    c: &Check,
    key: &str,
    p: &PointFile,
    range_m: [f64; 2],
) -> Result<SupportingPoint, SceneError> {
    let k = |s: &str| format!("{key}.{s}");
    for (i, v) in p.position_mm.iter().enumerate() {
        c.finite(&k(&format!("position_mm[{i}]")), *v)?;
    }
    let (family, measure) = match p.diameter {
        DiameterFile::LogNormal {
            measure,
            median_um,
            sigma_ln,
        } => (
            Family::LogNormal {
                median_m: 1e-6 * c.positive(&k("diameter.median_um"), median_um)?,
                sigma_ln: c.positive(&k("diameter.sigma_ln"), sigma_ln)?,
            },
            measure,
        ),
        DiameterFile::RosinRammler {
            measure,
            scale_um,
            shape,
        } => (
            Family::RosinRammler {
                scale_m: 1e-6 * c.positive(&k("diameter.scale_um"), scale_um)?,
                shape: c.positive(&k("diameter.shape"), shape)?,
            },
            measure,
        ),
    };
    let measure = match measure {
        MeasureFile::Number => Measure::Number,
        MeasureFile::Volume => Measure::Volume,
    };
    let diameter =
        DiameterSampler::new(family, measure, range_m[0], range_m[1]).ok_or_else(|| {
            c.invalid(
                k("diameter"),
                "puts no droplets inside nozzle.diameter_range_um",
            )
        })?;
    let s = &p.speed;
    let speed = table(
        c,
        &k("speed"),
        &s.diameter_um,
        [("mean_m_s", &s.mean_m_s), ("sd_m_s", &s.sd_m_s)],
        1.0,
    )?;
    let a = &p.angle;
    let angle = table(
        c,
        &k("angle"),
        &a.diameter_um,
        [("mean_deg", &a.mean_deg), ("sd_deg", &a.sd_deg)],
        1f64.to_radians(),
    )?;
    Ok(SupportingPoint {
        position_m: p.position_mm.map(|v| 1e-3 * v),
        diameter,
        speed,
        angle,
    })
}

/// A diameter table from its columns; `scale` converts the user's unit to SI.
fn table(
    c: &Check,
    key: &str,
    diameter_um: &[f64],
    [(mean_key, mean), (sd_key, sd)]: [(&str, &Vec<f64>); 2],
    scale: f64,
) -> Result<DiameterTable, SceneError> {
    c.increasing(&format!("{key}.diameter_um"), diameter_um)?;
    for (name, col) in [(mean_key, mean), (sd_key, sd)] {
        if col.len() != diameter_um.len() {
            return Err(c.invalid(
                format!("{key}.{name}"),
                format!(
                    "has {} values but diameter_um has {}",
                    col.len(),
                    diameter_um.len()
                ),
            ));
        }
    }
    for (i, (m, s)) in mean.iter().zip(sd).enumerate() {
        c.finite(&format!("{key}.{mean_key}[{i}]"), *m)?;
        c.non_negative(&format!("{key}.{sd_key}[{i}]"), *s)?;
    }
    Ok(DiameterTable::new(
        diameter_um.iter().map(|d| 1e-6 * d).collect(),
        mean.iter().map(|m| m * scale).collect(),
        sd.iter().map(|s| s * scale).collect(),
    ))
}
