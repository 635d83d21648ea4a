//! The scene file (TOML). Unknown keys are rejected; every value is checked and the error
//! names the file and the key. `scenes/flat-plate-500mm.toml` shows every section, and
//! README.md lists the keys with their defaults.

use super::canopy_file::{self, PlantEntry, RowEntry};
use super::error::Check;
use super::nozzle_file::{l_min_to_m3_s, parse, read_nozzle_file, read_text};
use super::{Scene, SceneError, Transverse};
use crate::Vec3;
use crate::geometry::{Aabb, Target, TargetShape};
use crate::nozzle::{FamilyKind, Nozzle, NozzleModel, Parametric};
use crate::physics::{Air, Effects, Integrator, Liquid};
use crate::spray::{Accuracy, Collision};
use serde::Deserialize;
use std::path::Path;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SceneFile {
    name: Option<String>,
    seed: u64,
    droplets: usize,
    spray_time_s: f64,
    end_time_s: f64,
    #[serde(default)]
    air: AirFile,
    #[serde(default)]
    liquid: LiquidFile,
    physics: PhysicsFile,
    #[serde(default)]
    accuracy: AccuracyFile,
    domain: DomainFile,
    ground: Option<GroundFile>,
    nozzles: Vec<NozzleEntry>,
    #[serde(default)]
    targets: Vec<TargetEntry>,
    #[serde(default)]
    outputs: OutputsFile,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, default)]
struct AirFile {
    density_kg_m3: f64,
    viscosity_pa_s: f64,
    wind_m_s: [f64; 3],
}

impl Default for AirFile {
    fn default() -> Self {
        let air = Air::default();
        Self {
            density_kg_m3: air.density_kg_m3,
            viscosity_pa_s: air.viscosity_pa_s,
            wind_m_s: [0.0; 3],
        }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, default)]
struct LiquidFile {
    density_kg_m3: f64,
}

impl Default for LiquidFile {
    fn default() -> Self {
        Self { density_kg_m3: Liquid::default().density_kg_m3 }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PhysicsFile {
    effects: Vec<Effect>,
}

#[derive(Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
enum Effect {
    Gravity,
    Drag,
    Buoyancy,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, default)]
struct AccuracyFile {
    tolerance_m: f64,
    max_step_s: f64,
    max_steps: u32,
    integrator: Integrator,
    collision: Collision,
}

impl Default for AccuracyFile {
    fn default() -> Self {
        Self {
            tolerance_m: 1e-4,
            max_step_s: 1.0,
            max_steps: 1_000_000,
            integrator: Integrator::Exponential,
            collision: Collision::Ray,
        }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct DomainFile {
    min_m: [f64; 3],
    max_m: [f64; 3],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct GroundFile {
    z_m: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct NozzleEntry {
    name: Option<String>,
    position_m: [f64; 3],
    #[serde(default)]
    fan_yaw_deg: f64,
    #[serde(default)]
    tilt_deg: f64,
    /// A nozzle file, relative to the scene file.
    file: Option<String>,
    parametric: Option<ParametricFile>,
    /// Checked against the model's pressure: a model holds for the pressure it was made at.
    pressure_bar: Option<f64>,
    /// Overrides the model's flow rate (e.g. the one measured on the rig).
    flow_rate_l_min: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ParametricFile {
    fan_angle_deg: f64,
    flow_rate_l_min: f64,
    pressure_bar: f64,
    dv10_um: f64,
    dv50_um: f64,
    dv90_um: f64,
    #[serde(default = "default_family")]
    family: FamilyKind,
    #[serde(default = "default_breakup_m")]
    generation_plane_below_nozzle_m: f64,
    #[serde(default = "default_velocity_coefficient")]
    velocity_coefficient: f64,
    #[serde(default = "default_diameter_range_um")]
    diameter_range_um: [f64; 2],
}

fn default_family() -> FamilyKind {
    FamilyKind::RosinRammler
}
fn default_breakup_m() -> f64 {
    0.05
}
fn default_velocity_coefficient() -> f64 {
    0.8
}
fn default_diameter_range_um() -> [f64; 2] {
    [10.0, 1500.0]
}

#[derive(Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
enum TargetEntry {
    Plate {
        name: String,
        center_m: [f64; 3],
        size_m: [f64; 2],
        cell_mm: f64,
    },
    Canopy {
        name: String,
        #[serde(default)]
        plants: Vec<PlantEntry>,
        #[serde(default)]
        rows: Vec<RowEntry>,
    },
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct OutputsFile {
    transverse: Option<TransverseFile>,
    #[serde(default = "default_spread_factor")]
    spread_factor: f64,
}

impl Default for OutputsFile {
    fn default() -> Self {
        Self { transverse: None, spread_factor: default_spread_factor() }
    }
}

/// Stains spread to about twice the droplet's diameter on leaves (1.6 to 2.2, MODEL.md).
fn default_spread_factor() -> f64 {
    2.0
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TransverseFile {
    target: String,
    #[serde(default = "default_gutter_mm")]
    gutter_width_mm: f64,
}

fn default_gutter_mm() -> f64 {
    25.0
}

/// Reads and validates a scene file and the nozzle files it names.
pub fn read_scene(path: &Path) -> Result<Scene, SceneError> {
    let file: SceneFile = parse(path, &read_text(path)?)?;
    let c = Check { path };

    let droplets = file.droplets;
    if droplets == 0 || droplets > u32::MAX as usize {
        return Err(c.invalid("droplets", format!("must lie in [1, {}], got {droplets}", u32::MAX)));
    }
    let spray_time_s = c.positive("spray_time_s", file.spray_time_s)?;
    let end_time_s = c.positive("end_time_s", file.end_time_s)?;
    if end_time_s < spray_time_s {
        return Err(c.invalid("end_time_s", format!("must be >= spray_time_s ({spray_time_s} s)")));
    }
    let air = Air {
        density_kg_m3: c.positive("air.density_kg_m3", file.air.density_kg_m3)?,
        viscosity_pa_s: c.positive("air.viscosity_pa_s", file.air.viscosity_pa_s)?,
    };
    let wind_m_s = c.point("air.wind_m_s", file.air.wind_m_s)?;
    let liquid =
        Liquid { density_kg_m3: c.positive("liquid.density_kg_m3", file.liquid.density_kg_m3)? };
    let has = |e| file.physics.effects.contains(&e);
    let effects = Effects {
        gravity: has(Effect::Gravity),
        drag: has(Effect::Drag),
        buoyancy: has(Effect::Buoyancy),
    };
    if effects.buoyancy && !effects.gravity {
        return Err(c.invalid("physics.effects", "lists buoyancy without gravity"));
    }
    let a = &file.accuracy;
    let accuracy = Accuracy {
        tolerance_m: c.within(
            "accuracy.tolerance_m",
            a.tolerance_m,
            Accuracy::TIGHTEST_TOLERANCE_M,
            Accuracy::LOOSEST_TOLERANCE_M,
        )?,
        max_step_s: c.within(
            "accuracy.max_step_s",
            a.max_step_s,
            1e-6,
            Accuracy::LONGEST_STEP_S,
        )?,
        max_steps: if a.max_steps >= 1 {
            a.max_steps
        } else {
            return Err(c.invalid("accuracy.max_steps", "must be >= 1"));
        },
        integrator: a.integrator,
        collision: a.collision,
    };
    let domain = Aabb {
        min: c.point("domain.min_m", file.domain.min_m)?,
        max: c.point("domain.max_m", file.domain.max_m)?,
    };
    if !domain.min.cmplt(domain.max).all() {
        return Err(c.invalid("domain", "min_m must be below max_m on every axis"));
    }
    let ground_z_m = match &file.ground {
        Some(g) => {
            let z = c.finite("ground.z_m", g.z_m)?;
            c.within("ground.z_m", z, domain.min.z, domain.max.z)?;
            Some(z)
        }
        None => None,
    };

    let mut targets: Vec<Target> = Vec::new();
    for (i, t) in file.targets.iter().enumerate() {
        let key = |s: &str| format!("targets[{i}].{s}");
        let name = match t {
            TargetEntry::Plate { name, .. } | TargetEntry::Canopy { name, .. } => name,
        };
        if name == crate::report::GENERATION {
            return Err(c.invalid(
                key("name"),
                format!("`{name}` is reserved for the generation plane's spectrum"),
            ));
        }
        if targets.iter().any(|o| &o.name == name) {
            return Err(c.invalid(key("name"), format!("`{name}` is used by another target")));
        }
        let (shape, place_key) = match t {
            TargetEntry::Plate { center_m, size_m, cell_mm, .. } => {
                let center = c.point(&key("center_m"), *center_m)?;
                let size_m = [
                    c.positive(&key("size_m[0]"), size_m[0])?,
                    c.positive(&key("size_m[1]"), size_m[1])?,
                ];
                let cell_m = 1e-3 * c.positive(&key("cell_mm"), *cell_mm)?;
                if size_m.iter().any(|s| s / cell_m > 10_000.0) {
                    return Err(
                        c.invalid(key("cell_mm"), "makes more than 10 000 cells along a side")
                    );
                }
                (TargetShape::Plate { center, size_m, cell_m }, key("center_m"))
            }
            TargetEntry::Canopy { plants, rows, .. } => {
                let surface = canopy_file::canopy(&c, &key(""), plants, rows)?;
                (TargetShape::Canopy(std::sync::Arc::new(surface)), key("plants"))
            }
        };
        let b = shape.bounds();
        if !(domain.contains(b.min) && domain.contains(b.max)) {
            let problem = format!(
                "puts target `{name}` (partly) outside the domain: it spans {:?} to {:?} m",
                b.min.to_array(),
                b.max.to_array()
            );
            return Err(c.invalid(place_key, problem));
        }
        targets.push(Target { name: name.clone(), shape });
    }

    let nozzles = file
        .nozzles
        .iter()
        .enumerate()
        .map(|(i, n)| nozzle(&c, i, n, &domain, ground_z_m, liquid))
        .collect::<Result<Vec<_>, _>>()?;
    if nozzles.is_empty() {
        return Err(c.invalid("nozzles", "needs at least one nozzle ([[nozzles]])"));
    }
    if droplets < nozzles.len() {
        return Err(c.invalid(
            "droplets",
            format!("must be at least the number of nozzles ({})", nozzles.len()),
        ));
    }

    let plate = |i: usize, gutter_width_m: f64| match targets[i].shape {
        TargetShape::Plate { center, size_m, .. } => {
            Some(Transverse { target: i, center, size_m, gutter_width_m })
        }
        TargetShape::Canopy(_) => None,
    };
    let transverse = match &file.outputs.transverse {
        Some(t) => {
            let key = "outputs.transverse.target";
            let target = targets
                .iter()
                .position(|x| x.name == t.target)
                .ok_or_else(|| c.invalid(key, format!("names no target: `{}`", t.target)))?;
            let w = c.positive("outputs.transverse.gutter_width_mm", t.gutter_width_mm)?;
            Some(plate(target, 1e-3 * w).ok_or_else(|| c.invalid(key, "must name a plate"))?)
        }
        // The first plate collects, with the seed rig's 25 mm gutters.
        None => (0..targets.len()).find_map(|i| plate(i, 1e-3 * default_gutter_mm())),
    };

    let name = file.name.clone().unwrap_or_else(|| {
        path.file_stem().map_or_else(|| "scene".into(), |s| s.to_string_lossy().into_owned())
    });
    Ok(Scene {
        name,
        seed: file.seed,
        droplets,
        spray_time_s,
        end_time_s,
        air,
        wind_m_s,
        liquid,
        effects,
        accuracy,
        domain,
        ground_z_m,
        nozzles,
        targets,
        transverse,
        spread_factor: c.within("outputs.spread_factor", file.outputs.spread_factor, 1.0, 10.0)?,
    })
}

fn nozzle(
    c: &Check,
    i: usize,
    n: &NozzleEntry,
    domain: &Aabb,
    ground_z_m: Option<f64>,
    liquid: Liquid,
) -> Result<Nozzle, SceneError> {
    let key = |s: &str| format!("nozzles[{i}].{s}");
    let model = match (&n.file, &n.parametric) {
        (Some(file), None) => {
            let base = c.path.parent().unwrap_or(Path::new("."));
            read_nozzle_file(&base.join(file)).map_err(|e| SceneError::InFile {
                scene: c.path.into(),
                key: key("file"),
                source: Box::new(e),
            })?
        }
        (None, Some(p)) => parametric(c, &key("parametric"), p, liquid)?,
        _ => return Err(c.invalid(key("file"), "give exactly one of `file` and `parametric`")),
    };
    if let Some(p) = n.pressure_bar {
        let p = c.positive(&key("pressure_bar"), p)?;
        if (1e5 * p / model.pressure_pa - 1.0).abs() > 0.01 {
            return Err(c.invalid(
                key("pressure_bar"),
                format!(
                    "is {p} bar but the nozzle model `{}` holds for {} bar",
                    model.name,
                    model.pressure_pa / 1e5
                ),
            ));
        }
    }
    let flow_rate_m3_s = match n.flow_rate_l_min {
        Some(q) => l_min_to_m3_s(c.positive(&key("flow_rate_l_min"), q)?),
        None => model.flow_rate_m3_s,
    };
    let position = c.point(&key("position_m"), n.position_m)?;
    let orientation = Nozzle::orientation(
        c.finite(&key("fan_yaw_deg"), n.fan_yaw_deg)?.to_radians(),
        c.within(&key("tilt_deg"), n.tilt_deg, -90.0, 90.0)?.to_radians(),
    );
    let plane_centre = position + orientation * Vec3::new(0.0, 0.0, -model.generation_depth_m);
    if !domain.contains(position) || !domain.contains(plane_centre) {
        return Err(c.invalid(
            key("position_m"),
            "puts the nozzle or its generation plane outside the domain",
        ));
    }
    if ground_z_m.is_some_and(|g| plane_centre.z <= g) {
        return Err(
            c.invalid(key("position_m"), "puts the generation plane at or below the ground")
        );
    }
    Ok(Nozzle {
        name: n.name.clone().unwrap_or_else(|| format!("nozzle{i}")),
        model,
        position,
        orientation,
        flow_rate_m3_s,
    })
}

fn parametric(
    c: &Check,
    key: &str,
    p: &ParametricFile,
    liquid: Liquid,
) -> Result<NozzleModel, SceneError> {
    let k = |s: &str| format!("{key}.{s}");
    let dv = [
        c.positive(&k("dv10_um"), p.dv10_um)?,
        c.positive(&k("dv50_um"), p.dv50_um)?,
        c.positive(&k("dv90_um"), p.dv90_um)?,
    ];
    if !(dv[0] < dv[1] && dv[1] < dv[2]) {
        return Err(c.invalid(k("dv50_um"), "percentiles must satisfy dv10_um < dv50_um < dv90_um"));
    }
    let [lo, hi] = p.diameter_range_um;
    if !(lo > 0.0 && lo < hi && hi.is_finite()) {
        return Err(c.invalid(
            k("diameter_range_um"),
            "must be [smallest, largest] with 0 < smallest < largest",
        ));
    }
    let spec = Parametric {
        name: format!("parametric {}-degree fan, DV50 {} um", p.fan_angle_deg, p.dv50_um),
        fan_angle_rad: c.within(&k("fan_angle_deg"), p.fan_angle_deg, 1.0, 170.0)?.to_radians(),
        flow_rate_m3_s: l_min_to_m3_s(c.positive(&k("flow_rate_l_min"), p.flow_rate_l_min)?),
        pressure_pa: 1e5 * c.positive(&k("pressure_bar"), p.pressure_bar)?,
        dv_m: dv.map(|d| 1e-6 * d),
        family: p.family,
        generation_depth_m: c
            .positive(&k("generation_plane_below_nozzle_m"), p.generation_plane_below_nozzle_m)?,
        velocity_coefficient: c.within(
            &k("velocity_coefficient"),
            p.velocity_coefficient,
            0.0,
            1.0,
        )?,
        diameter_range_m: [1e-6 * lo, 1e-6 * hi],
    };
    spec.model(liquid.density_kg_m3)
        .ok_or_else(|| c.invalid(k("diameter_range_um"), "holds none of the fitted spectrum"))
}
