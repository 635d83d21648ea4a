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
//! [footprint]                           # along the fan, and elliptic across it
//! sigma_y0_mm = 72.0                    # or profile_y_mm = [...] with profile_flux = [...]
//! y_max_mm = 143.0
//! sigma_x0_mm = 6.0
//!
//! [[points]]
//! position_mm = [0.0, 0.0]              # x, y in the generation plane, nozzle frame
//! # families: log_normal (median_um, sigma_ln); rosin_rammler, gamma, log_logistic,
//! # nukiyama_tanasawa (scale_um, shape); upper_limit_log_normal (median_um, max_um, delta);
//! # generalized_gamma (scale_um, p, q); log_normal_mixture (weights, medians_um, sigmas_ln:
//! # one entry per mode, 1 to 5 modes). measure = "volume" or "number".
//! diameter = { family = "rosin_rammler", measure = "volume", scale_um = 210.0, shape = 2.4 }
//! speed = { diameter_um = [50.0, 400.0], mean_m_s = [6.0, 14.0], sd_m_s = [1.0, 2.0] }
//! angle = { diameter_um = [50.0, 400.0], mean_deg = [0.0, 0.0], sd_deg = [4.0, 2.0] }
//! # With a [near_field], droplets are born where the sheet breaks up; every point then
//! # says how (`dropcast nozzle calibrate` solves these so that the point is reproduced):
//! birth = { diameter_um = [50.0, 400.0], speed_mean_m_s = [20.0, 21.0], speed_sd_m_s = [2.0, 1.5], ray_offset_deg = [-3.0, 1.0] }
//!
//! [near_field]
//! breakup = "dombrowski_johns"          # where breakup_distance_mm comes from, or "stated"
//! breakup_distance_mm = 31.2            # along the sheet from the orifice
//! fan_angle_deg = 110.0                 # nominal
//! discharge_coefficient = 0.9           # sheet speed = this x sqrt(2 p / rho_l)
//! measured_in_co_flow_m_s = 0.9         # the instrument's air stream along the spray
//! ```

use super::SceneError;
use super::error::{Check, exactly};
use crate::input::{TOML_LIMIT_BYTES, read_text_bounded};
use crate::nozzle::{
    AlongFan, Breakup, BreakupSource, DiameterSampler, DiameterTable, Family, FluxProfile,
    Footprint, Measure, Modes, NearField, NozzleModel, Origin, SheetBirth, SupportingPoint,
};
use crate::physics::Liquid;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// A nozzle file as it is on disk; `dropcast nozzle fit` writes one with
/// [`write_nozzle_file`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct NozzleFile {
    /// What the model is and the plane its points lie in.
    pub nozzle: Header,
    /// Where droplets are born in the generation plane.
    pub footprint: FootprintFile,
    /// Births where the sheet breaks up, calibrated to the plane (`dropcast nozzle
    /// calibrate`); without it droplets are born in the generation plane.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub near_field: Option<NearFieldFile>,
    /// The supporting points: spectra, speeds and angles measured in the plane.
    #[schemars(extend("x-required" = "at least one"))]
    pub points: Vec<PointFile>,
}

/// Births on the sheet: where it breaks and the air the births were calibrated in.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct NearFieldFile {
    /// Where `breakup_distance_mm` comes from.
    pub breakup: BreakupFile,
    /// Along the sheet from the orifice.
    #[schemars(
        extend("exclusiveMinimum" = 0),
        extend("x-bound" = "above the generation plane (below nozzle.generation_plane_below_nozzle_m)")
    )]
    pub breakup_distance_mm: f64,
    /// The fan's nominal angle.
    #[schemars(range(min = 1, max = 170))]
    pub fan_angle_deg: f64,
    /// The sheet's speed over the Bernoulli speed sqrt(2 p / rho_l).
    #[schemars(range(min = 0.1, max = 1))]
    pub discharge_coefficient: f64,
    /// The instrument's air stream along the spray.
    #[schemars(range(min = 0))]
    pub measured_in_co_flow_m_s: f64,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum BreakupFile {
    /// Dombrowski and Johns's breakup length of the sheet.
    DombrowskiJohns,
    /// A distance stated (measured, or chosen).
    Stated,
}

/// How a point's droplets leave the sheet, by diameter.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct BirthFile {
    /// The table's diameters; the columns below hold one value each.
    #[schemars(extend("x-bound" = "each > 0, rising strictly"))]
    pub diameter_um: Vec<f64>,
    /// The mean speed droplets of each diameter are born at.
    #[schemars(extend("x-bound" = "each >= 0"))]
    pub speed_mean_m_s: Vec<f64>,
    /// The standard deviation of that speed.
    #[schemars(extend("x-bound" = "each >= 0"))]
    pub speed_sd_m_s: Vec<f64>,
    /// How far each diameter's flight turns from the sheet's ray.
    #[schemars(extend("x-bound" = "finite"))]
    pub ray_offset_deg: Vec<f64>,
}

impl NearFieldFile {
    pub fn new(n: &NearField) -> Self {
        Self {
            breakup: match n.breakup_source {
                BreakupSource::DombrowskiJohns => BreakupFile::DombrowskiJohns,
                BreakupSource::Stated => BreakupFile::Stated,
            },
            breakup_distance_mm: 1e3 * n.breakup.distance_m,
            fan_angle_deg: n.fan_angle_rad.to_degrees(),
            discharge_coefficient: n.discharge_coefficient,
            measured_in_co_flow_m_s: n.co_flow_m_s,
        }
    }
}

impl BirthFile {
    pub fn new(b: &SheetBirth) -> Self {
        let (speed, offset) = (b.speed.rows(), b.ray_offset.rows());
        Self {
            diameter_um: speed.iter().map(|r| 1e6 * r[0]).collect(),
            speed_mean_m_s: speed.iter().map(|r| r[1]).collect(),
            speed_sd_m_s: speed.iter().map(|r| r[2]).collect(),
            ray_offset_deg: offset.iter().map(|r| r[1].to_degrees()).collect(),
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Header {
    /// The model's name in outputs.
    pub name: String,
    /// Where the values come from.
    pub provenance: String,
    /// The pressure the model holds for.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub pressure_bar: f64,
    /// The nozzle's flow rate at `pressure_bar`.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub flow_rate_l_min: f64,
    /// The plane the points lie in, below the orifice.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub generation_plane_below_nozzle_m: f64,
    /// The diameters drawn, [smallest, largest].
    #[schemars(extend("x-bound" = super::scene_file::diameter_range_bound()))]
    #[serde(deserialize_with = "exactly")]
    pub diameter_range_um: [f64; 2],
}

/// Along the fan give either `sigma_y0_mm` (the seed's truncated normal) or a measured
/// profile of droplet number flux, `profile_y_mm` with `profile_flux` (relative units).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FootprintFile {
    /// The fan's edge along it, from its centre.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub y_max_mm: f64,
    /// The spread across the fan (an ellipse's, narrowing to its edge).
    #[schemars(range(min = 0))]
    pub sigma_x0_mm: f64,
    /// The truncated normal along the fan; or give `profile_y_mm` and `profile_flux`.
    #[schemars(
        extend("x-required" = "required unless profile_y_mm and profile_flux are given"),
        extend("exclusiveMinimum" = 0)
    )]
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sigma_y0_mm: Option<f64>,
    /// Where a measured profile of droplet number flux along the fan is given.
    #[schemars(
        extend("x-required" = "required with profile_flux"),
        extend("x-bound" = "rising strictly, within (-y_max_mm, y_max_mm)")
    )]
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub profile_y_mm: Option<Vec<f64>>,
    /// The profile's flux there (relative units), one per `profile_y_mm`.
    #[schemars(
        extend("x-required" = "required with profile_y_mm"),
        extend("x-bound" = "each >= 0, not all zero")
    )]
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub profile_flux: Option<Vec<f64>>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PointFile {
    /// x, y in the generation plane, in the nozzle's frame.
    #[schemars(extend("x-bound" = "finite"))]
    #[serde(deserialize_with = "exactly")]
    pub position_mm: [f64; 2],
    /// The point's diameter distribution.
    pub diameter: DiameterFile,
    /// Speeds by diameter.
    pub speed: SpeedFile,
    /// Flight angles by diameter.
    pub angle: AngleFile,
    /// How the point's droplets leave the sheet.
    #[schemars(extend("x-required" = "required with [near_field], refused without"))]
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub birth: Option<BirthFile>,
}

/// A diameter distribution; `measure` says whether it describes number or volume.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "family", rename_all = "snake_case", deny_unknown_fields)]
pub enum DiameterFile {
    /// `median_um`, `sigma_ln`.
    LogNormal {
        /// Whether the distribution describes number or volume.
        measure: MeasureFile,
        /// The distribution's median diameter.
        #[schemars(extend("exclusiveMinimum" = 0))]
        median_um: f64,
        /// The standard deviation of the diameters' logarithm.
        #[schemars(extend("exclusiveMinimum" = 0))]
        sigma_ln: f64,
    },
    /// `scale_um`, `shape`.
    RosinRammler {
        /// Whether the distribution describes number or volume.
        measure: MeasureFile,
        /// The distribution's scale diameter.
        #[schemars(extend("exclusiveMinimum" = 0))]
        scale_um: f64,
        /// The distribution's shape parameter.
        #[schemars(extend("exclusiveMinimum" = 0))]
        shape: f64,
    },
    /// `scale_um`, `shape`.
    Gamma {
        /// Whether the distribution describes number or volume.
        measure: MeasureFile,
        /// The distribution's scale diameter.
        #[schemars(extend("exclusiveMinimum" = 0))]
        scale_um: f64,
        /// The distribution's shape parameter.
        #[schemars(extend("exclusiveMinimum" = 0))]
        shape: f64,
    },
    /// `scale_um`, `shape`.
    LogLogistic {
        /// Whether the distribution describes number or volume.
        measure: MeasureFile,
        /// The distribution's scale diameter.
        #[schemars(extend("exclusiveMinimum" = 0))]
        scale_um: f64,
        /// The distribution's shape parameter.
        #[schemars(extend("exclusiveMinimum" = 0))]
        shape: f64,
    },
    /// `scale_um`, `shape`.
    NukiyamaTanasawa {
        /// Whether the distribution describes number or volume.
        measure: MeasureFile,
        /// The distribution's scale diameter.
        #[schemars(extend("exclusiveMinimum" = 0))]
        scale_um: f64,
        /// The distribution's shape parameter.
        #[schemars(extend("exclusiveMinimum" = 0))]
        shape: f64,
    },
    /// `median_um`, `max_um` (above the median), `delta`.
    UpperLimitLogNormal {
        /// Whether the distribution describes number or volume.
        measure: MeasureFile,
        /// The distribution's median diameter.
        #[schemars(extend("exclusiveMinimum" = 0))]
        median_um: f64,
        /// The largest diameter, above median_um.
        #[schemars(extend("exclusiveMinimum" = 0))]
        max_um: f64,
        /// The spread parameter.
        #[schemars(extend("exclusiveMinimum" = 0))]
        delta: f64,
    },
    /// `scale_um`, `p`, `q`.
    GeneralizedGamma {
        /// Whether the distribution describes number or volume.
        measure: MeasureFile,
        /// The distribution's scale diameter.
        #[schemars(extend("exclusiveMinimum" = 0))]
        scale_um: f64,
        /// The first shape parameter.
        #[schemars(extend("exclusiveMinimum" = 0))]
        p: f64,
        /// The second shape parameter.
        #[schemars(extend("exclusiveMinimum" = 0))]
        q: f64,
    },
    /// One weight, median and sigma per mode; the weights add up to 1.
    LogNormalMixture {
        /// Whether the distribution describes number or volume.
        measure: MeasureFile,
        /// Each mode's share, adding up to 1.
        #[schemars(extend("x-bound" = format!("each > 0; 1 to {} modes", Modes::MAX)))]
        weights: Vec<f64>,
        /// Each mode's median diameter.
        #[schemars(extend("x-bound" = format!("each > 0; 1 to {} modes", Modes::MAX)))]
        medians_um: Vec<f64>,
        /// Each mode's standard deviation of the logarithm.
        #[schemars(extend("x-bound" = format!("each > 0; 1 to {} modes", Modes::MAX)))]
        sigmas_ln: Vec<f64>,
    },
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum MeasureFile {
    /// The distribution of droplet counts.
    Number,
    /// The distribution of droplet volume.
    Volume,
}

impl DiameterFile {
    /// The file form of a distribution, diameters in um.
    pub fn new(family: Family, measure: Measure) -> Self {
        use DiameterFile as F;
        let measure = match measure {
            Measure::Number => MeasureFile::Number,
            Measure::Volume => MeasureFile::Volume,
        };
        let um = |m: f64| 1e6 * m;
        match family {
            Family::LogNormal { median_m, sigma_ln } => {
                F::LogNormal { measure, median_um: um(median_m), sigma_ln }
            }
            Family::RosinRammler { scale_m, shape } => {
                F::RosinRammler { measure, scale_um: um(scale_m), shape }
            }
            Family::Gamma { scale_m, shape } => F::Gamma { measure, scale_um: um(scale_m), shape },
            Family::LogLogistic { scale_m, shape } => {
                F::LogLogistic { measure, scale_um: um(scale_m), shape }
            }
            Family::NukiyamaTanasawa { scale_m, shape } => {
                F::NukiyamaTanasawa { measure, scale_um: um(scale_m), shape }
            }
            Family::UpperLimitLogNormal { median_m, max_m, delta } => F::UpperLimitLogNormal {
                measure,
                median_um: um(median_m),
                max_um: um(max_m),
                delta,
            },
            Family::GeneralizedGamma { scale_m, p, q } => {
                F::GeneralizedGamma { measure, scale_um: um(scale_m), p, q }
            }
            Family::LogNormalMixture(modes) => F::LogNormalMixture {
                measure,
                weights: modes.iter().map(|m| m.0).collect(),
                medians_um: modes.iter().map(|m| um(m.1)).collect(),
                sigmas_ln: modes.iter().map(|m| m.2).collect(),
            },
        }
    }

    /// The distribution in SI, each parameter checked under `key`.
    fn family(&self, c: &Check, key: &str) -> Result<(Family, Measure), SceneError> {
        use DiameterFile as F;
        let pos = |name: &str, v: f64| c.positive(&format!("{key}.{name}"), v);
        let m = |name: &str, um: f64| pos(name, um).map(|v| 1e-6 * v);
        let (family, measure) = match *self {
            F::LogNormal { measure, median_um, sigma_ln } => (
                Family::LogNormal {
                    median_m: m("median_um", median_um)?,
                    sigma_ln: pos("sigma_ln", sigma_ln)?,
                },
                measure,
            ),
            F::RosinRammler { measure, scale_um, shape } => (
                Family::RosinRammler {
                    scale_m: m("scale_um", scale_um)?,
                    shape: pos("shape", shape)?,
                },
                measure,
            ),
            F::Gamma { measure, scale_um, shape } => (
                Family::Gamma { scale_m: m("scale_um", scale_um)?, shape: pos("shape", shape)? },
                measure,
            ),
            F::LogLogistic { measure, scale_um, shape } => (
                Family::LogLogistic {
                    scale_m: m("scale_um", scale_um)?,
                    shape: pos("shape", shape)?,
                },
                measure,
            ),
            F::NukiyamaTanasawa { measure, scale_um, shape } => (
                Family::NukiyamaTanasawa {
                    scale_m: m("scale_um", scale_um)?,
                    shape: pos("shape", shape)?,
                },
                measure,
            ),
            F::UpperLimitLogNormal { measure, median_um, max_um, delta } => {
                let (median_m, max_m) = (m("median_um", median_um)?, m("max_um", max_um)?);
                if max_m <= median_m {
                    return Err(c.invalid(format!("{key}.max_um"), "must exceed median_um"));
                }
                let delta = pos("delta", delta)?;
                (Family::UpperLimitLogNormal { median_m, max_m, delta }, measure)
            }
            F::GeneralizedGamma { measure, scale_um, p, q } => (
                Family::GeneralizedGamma {
                    scale_m: m("scale_um", scale_um)?,
                    p: pos("p", p)?,
                    q: pos("q", q)?,
                },
                measure,
            ),
            F::LogNormalMixture { measure, ref weights, ref medians_um, ref sigmas_ln } => {
                let count = weights.len();
                if !(1..=Modes::MAX).contains(&count)
                    || medians_um.len() != count
                    || sigmas_ln.len() != count
                {
                    let problem = format!(
                        "needs 1 to {} modes, each with a weight, a median and a sigma",
                        Modes::MAX
                    );
                    return Err(c.invalid(key, problem));
                }
                let mut modes = Modes {
                    count,
                    weight: [0.0; Modes::MAX],
                    median_m: [0.0; Modes::MAX],
                    sigma_ln: [0.0; Modes::MAX],
                };
                for k in 0..count {
                    modes.weight[k] = pos(&format!("weights[{k}]"), weights[k])?;
                    modes.median_m[k] = m(&format!("medians_um[{k}]"), medians_um[k])?;
                    modes.sigma_ln[k] = pos(&format!("sigmas_ln[{k}]"), sigmas_ln[k])?;
                }
                if (modes.weight.iter().sum::<f64>() - 1.0).abs() > 1e-6 {
                    return Err(c.invalid(format!("{key}.weights"), "must add up to 1"));
                }
                (Family::LogNormalMixture(modes), measure)
            }
        };
        let measure = match measure {
            MeasureFile::Number => Measure::Number,
            MeasureFile::Volume => Measure::Volume,
        };
        Ok((family, measure))
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SpeedFile {
    /// The table's diameters; the columns below hold one value each.
    #[schemars(extend("x-bound" = "each > 0, rising strictly"))]
    pub diameter_um: Vec<f64>,
    /// The mean speed of droplets of each diameter, crossing the plane.
    #[schemars(extend("x-bound" = "finite"))]
    pub mean_m_s: Vec<f64>,
    /// The standard deviation of that speed.
    #[schemars(extend("x-bound" = "each >= 0"))]
    pub sd_m_s: Vec<f64>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct AngleFile {
    /// The table's diameters; the columns below hold one value each.
    #[schemars(extend("x-bound" = "each > 0, rising strictly"))]
    pub diameter_um: Vec<f64>,
    /// The flight's angle from the vertical, in the plane of the fan.
    #[schemars(extend("x-bound" = "finite"))]
    pub mean_deg: Vec<f64>,
    /// The standard deviation of that angle.
    #[schemars(extend("x-bound" = "each >= 0"))]
    pub sd_deg: Vec<f64>,
}

/// Writes a nozzle file with `comment` as its leading comment lines.
pub fn write_nozzle_file(path: &Path, file: &NozzleFile, comment: &str) -> std::io::Result<()> {
    let body = toml::to_string(file).map_err(std::io::Error::other)?;
    let header: String = comment.lines().map(|l| format!("# {l}\n")).collect();
    std::fs::write(path, format!("{header}\n{body}"))
}

/// A scene or nozzle file's text, read as [`read_text_bounded`] reads.
pub(super) fn read_text(path: &Path) -> Result<String, SceneError> {
    read_text_bounded(path, TOML_LIMIT_BYTES)
        .map_err(|source| SceneError::Io { path: path.into(), source })
}

/// Reads and validates a nozzle file.
pub fn read_nozzle_file(path: &Path) -> Result<NozzleModel, SceneError> {
    read_nozzle_file_as_written(path).map(|(_, model)| model)
}

/// Reads and validates a nozzle file, and gives it as written too.
pub fn read_nozzle_file_as_written(path: &Path) -> Result<(NozzleFile, NozzleModel), SceneError> {
    let text = read_text(path)?;
    let c = Check::new(path, &text);
    let file: NozzleFile = c.parse()?;
    let model = model_of(&c, &file)?;
    Ok((file, model))
}

fn model_of(c: &Check, file: &NozzleFile) -> Result<NozzleModel, SceneError> {
    let h = &file.nozzle;
    let depth =
        c.positive("nozzle.generation_plane_below_nozzle_m", h.generation_plane_below_nozzle_m)?;
    let [d_lo, d_hi] = diameter_range(c, "nozzle.diameter_range_um", h.diameter_range_um)?;
    let f = &file.footprint;
    let y_max_m = 1e-3 * c.positive("footprint.y_max_mm", f.y_max_mm)?;
    let along = match (f.sigma_y0_mm, &f.profile_y_mm, &f.profile_flux) {
        (Some(sigma), None, None) => AlongFan::TruncatedNormal {
            sigma_m: 1e-3 * c.positive("footprint.sigma_y0_mm", sigma)?,
        },
        (None, Some(y_mm), Some(flux)) => AlongFan::Profile(profile(c, y_mm, flux, y_max_m)?),
        _ => {
            return Err(c.invalid(
                "footprint",
                "needs either sigma_y0_mm or both profile_y_mm and profile_flux",
            ));
        }
    };
    let footprint = Footprint {
        along,
        y_max_m,
        sigma_x0_m: 1e-3 * c.non_negative("footprint.sigma_x0_mm", f.sigma_x0_mm)?,
    };
    if file.points.is_empty() {
        return Err(c.invalid("points", "needs at least one supporting point ([[points]])"));
    }
    let points = file
        .points
        .iter()
        .enumerate()
        .map(|(i, p)| point(c, &format!("points[{i}]"), p, [d_lo, d_hi]))
        .collect::<Result<_, _>>()?;
    let pressure_pa = 1e5 * c.positive("nozzle.pressure_bar", h.pressure_bar)?;
    let origin = match &file.near_field {
        None => {
            if let Some(i) = file.points.iter().position(|p| p.birth.is_some()) {
                return Err(c.invalid(
                    format!("points[{i}].birth"),
                    "needs a [near_field] that says where the sheet breaks up (`dropcast nozzle calibrate` writes both)",
                ));
            }
            Origin::Plane
        }
        Some(n) => Origin::Sheet(near_field(c, n, &file.points, pressure_pa, depth)?),
    };
    Ok(NozzleModel {
        name: h.name.clone(),
        provenance: h.provenance.clone(),
        flow_rate_m3_s: l_min_to_m3_s(c.positive("nozzle.flow_rate_l_min", h.flow_rate_l_min)?),
        pressure_pa,
        generation_depth_m: depth,
        footprint,
        points,
        origin,
        by_volume: Default::default(),
    })
}

/// The near field of a nozzle file: its breakup and every point's births.
fn near_field(
    c: &Check,
    n: &NearFieldFile,
    points: &[PointFile],
    pressure_pa: f64,
    depth_m: f64,
) -> Result<NearField, SceneError> {
    let k = |s: &str| format!("near_field.{s}");
    let distance_m = 1e-3 * c.positive(&k("breakup_distance_mm"), n.breakup_distance_mm)?;
    if distance_m >= depth_m {
        return Err(c.invalid(
            k("breakup_distance_mm"),
            format!(
                "is {} mm, not above the generation plane {} mm below the orifice: droplets are born before they are measured",
                n.breakup_distance_mm,
                1e3 * depth_m
            ),
        ));
    }
    let discharge_coefficient =
        c.within(&k("discharge_coefficient"), n.discharge_coefficient, 0.1, 1.0)?;
    let liquid = Liquid::default();
    let births = points
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let key = format!("points[{i}].birth");
            let b = p.birth.as_ref().ok_or_else(|| {
                c.invalid(
                    &key,
                    "is required with a [near_field] (`dropcast nozzle calibrate` writes it)",
                )
            })?;
            let speed = table(
                c,
                &key,
                &b.diameter_um,
                [("speed_mean_m_s", &b.speed_mean_m_s), ("speed_sd_m_s", &b.speed_sd_m_s)],
                1.0,
            )?;
            for (j, v) in b.speed_mean_m_s.iter().enumerate() {
                c.non_negative(&format!("{key}.speed_mean_m_s[{j}]"), *v)?;
            }
            let zeros = vec![0.0; b.ray_offset_deg.len()];
            let ray_offset = table(
                c,
                &key,
                &b.diameter_um,
                [("ray_offset_deg", &b.ray_offset_deg), ("ray_offset_deg", &zeros)],
                1f64.to_radians(),
            )?;
            Ok(SheetBirth { speed, ray_offset })
        })
        .collect::<Result<_, SceneError>>()?;
    Ok(NearField {
        breakup: Breakup {
            distance_m,
            sheet_speed_m_s: Breakup::sheet_speed_m_s(pressure_pa, discharge_coefficient, &liquid),
        },
        fan_angle_rad: c.within(&k("fan_angle_deg"), n.fan_angle_deg, 1.0, 170.0)?.to_radians(),
        discharge_coefficient,
        breakup_source: match n.breakup {
            BreakupFile::DombrowskiJohns => BreakupSource::DombrowskiJohns,
            BreakupFile::Stated => BreakupSource::Stated,
        },
        co_flow_m_s: c.non_negative(&k("measured_in_co_flow_m_s"), n.measured_in_co_flow_m_s)?,
        births,
    })
}

pub(super) fn l_min_to_m3_s(l_min: f64) -> f64 {
    l_min * 1e-3 / 60.0
}

/// Droplets beyond this break up in flight (raindrops do above about 8 mm), um.
pub const LARGEST_DIAMETER_UM: f64 = 10_000.0;

/// A diameter range [smallest, largest] in um, checked, in m.
pub(super) fn diameter_range(
    c: &Check,
    key: &str,
    [lo, hi]: [f64; 2],
) -> Result<[f64; 2], SceneError> {
    if !(lo > 0.0 && lo < hi && hi <= LARGEST_DIAMETER_UM) {
        return Err(c.invalid(
            key,
            format!(
                "must be [smallest, largest] with 0 < smallest < largest <= {LARGEST_DIAMETER_UM} um, got [{lo}, {hi}]"
            ),
        ));
    }
    Ok([1e-6 * lo, 1e-6 * hi])
}

/// Refuses a diameter range that cuts away most of a distribution given by percentiles of the
/// whole spectrum: 5-6 mm around a DV50 of 260 um would run with droplets no nozzle makes.
/// (A fitted file's family may extend far beyond the instrument's range it was fitted on;
/// `dropcast check` only warns about those.)
pub(super) fn check_held(
    c: &Check,
    key: &str,
    sampler: &DiameterSampler,
    measure: Measure,
    range_key: &str,
    [lo, hi]: [f64; 2],
) -> Result<(), SceneError> {
    let held = sampler.held_fraction();
    if held >= DiameterSampler::MIN_HELD_FRACTION {
        return Ok(());
    }
    let measure = match measure {
        Measure::Volume => "volume",
        Measure::Number => "number",
    };
    Err(c.invalid(
        key,
        format!(
            "has only {:.3} % of its {measure} inside {range_key} = [{}, {}] um; the range must hold at least {} % of the spectrum",
            100.0 * held,
            1e6 * lo,
            1e6 * hi,
            100.0 * DiameterSampler::MIN_HELD_FRACTION
        ),
    ))
}

fn profile(c: &Check, y_mm: &[f64], flux: &[f64], y_max_m: f64) -> Result<FluxProfile, SceneError> {
    if y_mm.len() != flux.len() || y_mm.is_empty() {
        return Err(c.invalid("footprint.profile_flux", "needs one value per profile_y_mm"));
    }
    for (i, (y, f)) in y_mm.iter().zip(flux).enumerate() {
        if !(y.is_finite() && (1e-3 * y).abs() < y_max_m) || (i > 0 && *y <= y_mm[i - 1]) {
            return Err(c.invalid(
                format!("footprint.profile_y_mm[{i}]"),
                "must increase strictly within (-y_max_mm, y_max_mm)",
            ));
        }
        c.non_negative(&format!("footprint.profile_flux[{i}]"), *f)?;
    }
    if flux.iter().all(|f| *f == 0.0) {
        return Err(c.invalid("footprint.profile_flux", "must not be all zero"));
    }
    let y_m: Vec<f64> = y_mm.iter().map(|y| 1e-3 * y).collect();
    Ok(FluxProfile::new(&y_m, flux, y_max_m))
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
    let (family, measure) = p.diameter.family(c, &k("diameter"))?;
    let diameter =
        DiameterSampler::new(family, measure, range_m[0], range_m[1]).ok_or_else(|| {
            c.invalid(k("diameter"), "puts no droplets inside nozzle.diameter_range_um")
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
    Ok(SupportingPoint { position_m: p.position_mm.map(|v| 1e-3 * v), diameter, speed, angle })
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
                format!("has {} values but diameter_um has {}", col.len(), diameter_um.len()),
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
