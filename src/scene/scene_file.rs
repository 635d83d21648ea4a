//! The scene file (TOML). Unknown keys are rejected; every value is checked and the error
//! names the file and the key. `scenes/flat-plate-500mm.toml` shows every section, and
//! docs/src/scene-reference.md, generated from these structs (`reference.rs`), lists every
//! key.

use super::air_file::{self, AirFile};
use super::bodies_file::{self, BodyEntry, DynamicsEntry, TerrainEntry};
use super::canopy_file::{self, PlantEntry, RowEntry};
use super::error::{Bounds, Check, MAX_COORDINATE_M, SetBy, either, exactly, metres, point};
use super::field_file::{self, FieldFile};
use super::impacts_file::{self, ImpactsFile};
use super::nozzle_file::{check_held, diameter_range, l_min_to_m3_s, read_nozzle_file, read_text};
use super::{Accuracy, Collision};
use super::{Deposition, GroundMap, GroundRegion, MapReference, Scene, SceneError, Transverse};
use crate::Vec3;
use crate::geometry::{Aabb, Placement, Target, TargetShape};
use crate::nozzle::{FamilyKind, Measure, Nozzle, NozzleModel, Origin, Parametric};
use crate::physics::{Air, Effects, Integrator, Liquid};
use parry3d_f64::math::Pose;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::sync::Arc;

/// The scene file; its fields' doc comments and `schemars` attributes are the scene
/// reference (`reference.rs`), and `tests/suite/scene_reference.rs` holds them to the checks.
#[derive(Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub(super) struct SceneFile {
    /// The scene's name in outputs; the file's name without `.toml` when not given.
    name: Option<String>,
    /// The seed of every droplet's random stream: the same seed flies the same droplets.
    seed: u64,
    /// Droplets simulated, shared among the nozzles by their flow rates.
    #[schemars(range(min = 1, max = u32::MAX), extend("x-bound" = "at least one per nozzle"))]
    droplets: u64,
    /// How long the nozzles spray.
    #[schemars(extend("exclusiveMinimum" = 0))]
    spray_time_s: f64,
    /// When the run ends: droplets still in flight then are booked as airborne.
    #[schemars(extend("exclusiveMinimum" = 0), extend("x-bound" = "at least spray_time_s"))]
    end_time_s: f64,
    /// The air: its properties, wind, turbulence and weather.
    #[serde(default)]
    air: AirFile,
    /// The sprayed liquid (water unless given).
    #[serde(default)]
    liquid: LiquidFile,
    /// What happens where droplets meet surfaces.
    #[serde(default)]
    impacts: ImpactsFile,
    /// The effects that act on droplets in flight.
    physics: PhysicsFile,
    /// How accurately flights are integrated.
    #[serde(default)]
    accuracy: AccuracyFile,
    /// The box droplets fly in; one that leaves it is lost.
    #[schemars(extend("x-required" = "required unless [field] is given, which implies it"))]
    domain: Option<DomainFile>,
    /// The ground plane, where droplets that reach it land.
    ground: Option<GroundFile>,
    /// The nozzles.
    #[schemars(extend("x-required" = "at least one, unless [field] is given"))]
    #[serde(default)]
    nozzles: Vec<NozzleEntry>,
    /// A drift trial (ISO 22866): a boom sprays a strip upwind of collectors and masts.
    field: Option<FieldFile>,
    /// Surfaces that collect spray: plates and canopies.
    #[serde(default)]
    targets: Vec<TargetEntry>,
    /// Rigid bodies that carry nozzles and targets.
    #[serde(default)]
    bodies: Vec<BodyEntry>,
    /// An uneven ground that riding bodies follow.
    terrain: Option<TerrainEntry>,
    /// How often the bodies' poses are recorded (and dynamic bodies stepped).
    dynamics: Option<DynamicsEntry>,
    /// Which outputs to write, and how.
    #[serde(default)]
    outputs: OutputsFile,
}

#[derive(Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
struct LiquidFile {
    /// The liquid's density (water's by default).
    #[schemars(extend("exclusiveMinimum" = 0))]
    density_kg_m3: f64,
    /// What does not evaporate (active ingredient, adjuvants, tracer), as a concentration;
    /// or give `nonvolatile_fraction`.
    #[schemars(range(min = 0), extend("x-bound" = "at most density_kg_m3"))]
    nonvolatile_g_per_l: Option<f64>,
    /// What does not evaporate, as a fraction of the liquid's volume; or give
    /// `nonvolatile_g_per_l`.
    #[schemars(range(min = 0, max = 1))]
    nonvolatile_fraction: Option<f64>,
    /// From a superspreader's to above water's.
    #[schemars(range(min = 0.015, max = 0.08))]
    surface_tension_n_m: f64,
    /// Dynamic viscosity, from water's to a thick oil's.
    #[schemars(range(min = 2e-4, max = 1))]
    viscosity_pa_s: f64,
}

impl Default for LiquidFile {
    fn default() -> Self {
        let water = Liquid::default();
        Self {
            density_kg_m3: water.density_kg_m3,
            nonvolatile_g_per_l: None,
            nonvolatile_fraction: None,
            surface_tension_n_m: water.surface_tension_n_m,
            viscosity_pa_s: water.viscosity_pa_s,
        }
    }
}

#[derive(Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
struct PhysicsFile {
    /// The effects named act; buoyancy needs gravity, and turbulence, evaporation and
    /// entrained air need drag.
    effects: Vec<Effect>,
}

#[derive(Clone, Copy, PartialEq, Eq, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
enum Effect {
    Gravity,
    /// The air's drag (Holterman's law).
    Drag,
    /// The air's buoyancy.
    Buoyancy,
    /// Gusts: the Langevin model of `[air.turbulence]` or of the log profile.
    Turbulence,
    /// The d^2 law, driven by the air's temperature and humidity.
    Evaporation,
    /// The air the fan entrains (needs nozzle models with a `[near_field]`).
    EntrainedAir,
}

#[derive(Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
struct AccuracyFile {
    /// Position error allowed per step.
    #[schemars(range(min = Accuracy::TIGHTEST_TOLERANCE_M, max = Accuracy::LOOSEST_TOLERANCE_M))]
    tolerance_m: f64,
    /// Longest step: bounds the chord a step cuts from the curved path (fixed-step
    /// integrators take steps of this length).
    #[schemars(range(min = Accuracy::SHORTEST_MAX_STEP_S, max = Accuracy::LONGEST_STEP_S))]
    max_step_s: f64,
    /// Steps after which a droplet is stopped and booked as airborne.
    #[schemars(range(min = 1))]
    max_steps: u32,
    /// The integration scheme.
    integrator: Integrator,
    /// How droplets meet surfaces.
    collision: Collision,
    /// How droplet diameters are drawn.
    sampling: crate::nozzle::Sampling,
}

impl Default for AccuracyFile {
    fn default() -> Self {
        Self {
            tolerance_m: 1e-4,
            max_step_s: 1.0,
            max_steps: Accuracy::DEFAULT_MAX_STEPS,
            integrator: Integrator::Exponential,
            collision: Collision::Ray,
            sampling: crate::nozzle::Sampling::Number,
        }
    }
}

#[derive(Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
struct DomainFile {
    /// The lowest corner.
    #[schemars(extend("x-bound" = point_bound()))]
    #[serde(deserialize_with = "exactly")]
    min_m: [f64; 3],
    /// The highest corner, above `min_m` on every axis.
    #[schemars(extend("x-bound" = point_bound()))]
    #[serde(deserialize_with = "exactly")]
    max_m: [f64; 3],
    /// The sides wrap: the domain is one tile of an endless field.
    #[serde(default)]
    periodic_sides: bool,
}

#[derive(Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
struct GroundFile {
    /// The ground's height.
    #[schemars(extend("x-bound" = "within the domain's heights"))]
    z_m: f64,
    /// Collect the ground's deposit in square cells of this size over the domain.
    #[schemars(
        extend("exclusiveMinimum" = 0),
        extend("x-bound" = format!("at most {} cells over the domain", GroundMap::MAX_CELLS))
    )]
    cell_mm: Option<f64>,
    /// The lower corner of the rectangle whose coefficients of variation are reported
    /// (default: the whole map); needs `cell_mm`.
    #[schemars(extend("x-bound" = "within the domain"))]
    #[serde(default, deserialize_with = "some_exactly")]
    cv_min_m: Option<[f64; 2]>,
    /// The upper corner of that rectangle, above `cv_min_m` on both axes.
    #[schemars(extend("x-bound" = "within the domain"))]
    #[serde(default, deserialize_with = "some_exactly")]
    cv_max_m: Option<[f64; 2]>,
    /// The map's coordinate reference system as well-known text, written verbatim into
    /// ground.prj beside ground.asc; needs `cell_mm`.
    #[schemars(extend("x-bound" = "WKT: a keyword and bracketed parameters, e.g. PROJCS[...]"))]
    crs_wkt: Option<String>,
    /// The easting of the scene's origin on the map (default 0), which ground.asc's corner
    /// is given in; needs `cell_mm`.
    #[schemars(range(min = -MAX_MAP_COORDINATE_M, max = MAX_MAP_COORDINATE_M))]
    origin_easting_m: Option<f64>,
    /// The northing of the scene's origin on the map (default 0); needs `cell_mm`.
    #[schemars(range(min = -MAX_MAP_COORDINATE_M, max = MAX_MAP_COORDINATE_M))]
    origin_northing_m: Option<f64>,
}

/// The reach of a point's (or vector's) components, as the reference says it.
pub(super) fn point_bound() -> String {
    format!("each component within ±{MAX_COORDINATE_M:e}")
}

/// A nozzle as the file has it: in `[[nozzles]]`, or as a field's boom nozzle, whose place
/// (`position_m`, `body`) the field gives and whose fan lies along the boom at
/// `fan_yaw_deg = 0`.
#[derive(Clone, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub(super) struct NozzleEntry {
    /// The nozzle's name in outputs (default `nozzle<i>`; on a boom `boom`, `reference`).
    name: Option<String>,
    /// The orifice (in the carrying body's frame); a boom's nozzle takes none.
    #[schemars(
        extend("x-required" = "required in [[nozzles]]; refused on a boom"),
        extend("x-bound" = "inside the domain")
    )]
    #[serde(default, deserialize_with = "some_exactly")]
    position_m: Option<[f64; 3]>,
    /// Turns the fan about the vertical: at 0 it lies along Y (on a boom, along the boom).
    #[schemars(extend("x-bound" = "finite"))]
    #[serde(default)]
    fan_yaw_deg: f64,
    /// Tilts the spray from straight down, about the fan's long axis.
    #[schemars(range(min = -90, max = 90))]
    #[serde(default)]
    tilt_deg: f64,
    /// A nozzle file, relative to the scene file.
    #[schemars(extend("x-required" = "required unless parametric is given"))]
    file: Option<String>,
    /// A model made from catalogue values, instead of a file.
    #[schemars(extend("x-required" = "required unless file is given"))]
    parametric: Option<ParametricFile>,
    /// Checked against the model's pressure: a model holds for the pressure it was made at.
    #[schemars(
        extend("exclusiveMinimum" = 0),
        extend("x-bound" = "within 1 % of the model's pressure")
    )]
    pressure_bar: Option<f64>,
    /// Overrides the model's flow rate (e.g. the one measured on the rig).
    #[schemars(extend("exclusiveMinimum" = 0))]
    flow_rate_l_min: Option<f64>,
    /// The body that carries the nozzle; its position and angles are then in the body's
    /// frame. A boom's nozzle takes none.
    body: Option<String>,
}

impl NozzleEntry {
    /// This boom nozzle placed on the boom `body`, `x_m` along it, its fan along the boom;
    /// `key` names the entry, which must not give a place of its own.
    fn on_boom(&self, c: &Check, key: &str, x_m: f64, body: &str) -> Result<Self, SceneError> {
        let what = "a boom's nozzle (the field places it)";
        c.absent(self.position_m.is_some(), format!("{key}.position_m"), what)?;
        c.absent(self.body.is_some(), format!("{key}.body"), what)?;
        Ok(NozzleEntry {
            position_m: Some([x_m, 0.0, 0.0]),
            fan_yaw_deg: 90.0 + self.fan_yaw_deg,
            body: Some(body.into()),
            ..self.clone()
        })
    }
}

#[derive(Clone, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
struct ParametricFile {
    /// The fan's nominal angle.
    #[schemars(range(min = 1, max = 170))]
    fan_angle_deg: f64,
    /// The nozzle's flow rate at `pressure_bar`.
    #[schemars(extend("exclusiveMinimum" = 0))]
    flow_rate_l_min: f64,
    /// The pressure the catalogue values hold for.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pressure_bar: f64,
    /// 10 % of the volume is in droplets smaller than this.
    #[schemars(extend("exclusiveMinimum" = 0), extend("x-bound" = "below dv50_um"))]
    dv10_um: f64,
    /// The volume median diameter.
    #[schemars(extend("exclusiveMinimum" = 0), extend("x-bound" = "below dv90_um"))]
    dv50_um: f64,
    /// 90 % of the volume is in droplets smaller than this.
    #[schemars(extend("exclusiveMinimum" = 0))]
    dv90_um: f64,
    /// The distribution fitted to the three percentiles.
    #[serde(default = "default_family")]
    family: FamilyKind,
    /// Where droplets are born, below the orifice.
    #[schemars(extend("exclusiveMinimum" = 0))]
    #[serde(default = "default_breakup_m")]
    generation_plane_below_nozzle_m: f64,
    /// Droplets leave at this fraction of the Bernoulli speed of the pressure.
    #[schemars(range(min = 0, max = 1))]
    #[serde(default = "default_velocity_coefficient")]
    velocity_coefficient: f64,
    /// The diameters drawn, [smallest, largest]; they must hold most of the spectrum.
    #[schemars(extend("x-bound" = diameter_range_bound()))]
    #[serde(default = "default_diameter_range_um", deserialize_with = "exactly")]
    diameter_range_um: [f64; 2],
}

/// What a diameter range must be, as the reference says it.
pub(super) fn diameter_range_bound() -> String {
    format!("0 < smallest < largest <= {}", super::nozzle_file::LARGEST_DIAMETER_UM)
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

/// A target as the file has it: one table for every kind, so that serde's errors point at
/// the key (an internally tagged enum would point at `[[targets]]`); which keys a kind takes
/// is checked after.
#[derive(Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
struct TargetEntry {
    /// What the target is.
    kind: TargetKind,
    /// Names its outputs (`film_<name>.csv`); unique, whatever the case.
    #[schemars(extend("x-bound" = NAME))]
    name: String,
    /// A plate's centre; the plate is horizontal.
    #[schemars(extend("x-required" = "required for a plate"), extend("x-bound" = "inside the domain"))]
    #[serde(default, deserialize_with = "some_exactly")]
    center_m: Option<[f64; 3]>,
    /// A plate's size along X and Y.
    #[schemars(
        extend("x-required" = "required for a plate"),
        extend("x-bound" = "each > 0; inside the domain")
    )]
    #[serde(default, deserialize_with = "some_exactly")]
    size_m: Option<[f64; 2]>,
    /// A plate's square cells, each a film and a pixel of its deposit.
    #[schemars(
        extend("x-required" = "required for a plate"),
        extend("exclusiveMinimum" = 0),
        extend("x-bound" = "at most 10 000 cells along a side")
    )]
    cell_mm: Option<f64>,
    /// A canopy's single plants.
    plants: Option<Vec<PlantEntry>>,
    /// A canopy's rows of plants.
    rows: Option<Vec<RowEntry>>,
    /// A canopy's plants share their models' meshes (for fields of plants); not for a
    /// carried canopy, nor with runoff.
    instanced: Option<bool>,
    /// The body that carries the target; its shape is then given in the body's frame.
    body: Option<String>,
}

/// What a name must be, as the reference says it.
pub(super) const NAME: &str = "1 to 64 letters, digits, `-`, `_` or `.`, not starting with `.`";

#[derive(Clone, Copy, PartialEq, Eq, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
enum TargetKind {
    /// A horizontal plate: `center_m`, `size_m`, `cell_mm`.
    Plate,
    /// Plants from OBJ models: `[[targets.plants]]`, `[[targets.rows]]`.
    Canopy,
}

pub(super) fn some_exactly<'de, D, const N: usize>(d: D) -> Result<Option<[f64; N]>, D::Error>
where
    D: serde::Deserializer<'de>,
{
    exactly(d).map(Some)
}

/// How deposit values map onto the colour map of the top view (`[outputs]
/// top_view_scale`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, serde::Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum ScaleKind {
    /// Equal colour steps for equal differences, from zero up.
    Linear,
    /// Equal colour steps for equal ratios: shows light deposits beside heavy ones.
    Log,
}

/// The name of the spectrum of the droplets as born, which no target may take.
pub const GENERATION: &str = "generation";

#[derive(Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
struct OutputsFile {
    /// The plate whose gutters give the transverse distribution (default: the first plate
    /// no body carries, 25 mm gutters).
    transverse: Option<TransverseFile>,
    /// A stain's diameter over its droplet's, for coverage.
    #[schemars(range(min = 1, max = 10))]
    #[serde(default = "default_spread_factor")]
    spread_factor: f64,
    /// How deposit maps onto the top view's colours.
    #[serde(default = "default_top_view_scale")]
    top_view_scale: ScaleKind,
    /// Write droplets.csv: every droplet's birth and fate.
    #[serde(default)]
    droplets: bool,
    /// Write `film_<target>.csv`, `.vtu` and `.ply`: every triangle's film.
    #[serde(default = "default_films")]
    films: bool,
    /// Write leaves.jsonl: leaves.csv as JSON lines.
    #[serde(default)]
    leaves_jsonl: bool,
    /// Write deposition.csv/svg: each region's deposition rate over time, in intervals of
    /// this length.
    #[schemars(
        extend("exclusiveMinimum" = 0),
        extend("x-bound" = format!("at most {} intervals in end_time_s", Deposition::MAX_INTERVALS))
    )]
    deposition_interval_s: Option<f64>,
    /// Rectangles of the ground that deposition.csv reports apart; need
    /// `deposition_interval_s`.
    #[schemars(extend("x-bound" = format!("at most {} regions", Deposition::MAX_REGIONS)))]
    #[serde(default)]
    regions: Vec<RegionEntry>,
}

#[derive(Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
struct RegionEntry {
    /// Unlike any target's or other region's, and not `ground`.
    #[schemars(extend("x-bound" = NAME))]
    name: String,
    /// The rectangle's lower corner on the ground.
    #[schemars(extend("x-bound" = "finite"))]
    #[serde(deserialize_with = "exactly")]
    min_m: [f64; 2],
    /// Its upper corner, above `min_m` on both axes.
    #[schemars(extend("x-bound" = "finite"))]
    #[serde(deserialize_with = "exactly")]
    max_m: [f64; 2],
}

impl Default for OutputsFile {
    fn default() -> Self {
        Self {
            transverse: None,
            spread_factor: default_spread_factor(),
            top_view_scale: default_top_view_scale(),
            droplets: false,
            films: default_films(),
            leaves_jsonl: false,
            deposition_interval_s: None,
            regions: Vec::new(),
        }
    }
}

/// The outputs a scene adds to a run's only when it asks for them (`[outputs]`): a new one
/// is a key in `OutputsFile`, a field here, and its writer in `output::RUN_OUTPUTS`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct OptionalOutputs {
    /// leaves.jsonl: one JSON object per organ, leaves.csv's columns as its keys, for tools
    /// that read records rather than tables.
    pub leaves_jsonl: bool,
}

fn default_films() -> bool {
    true
}

fn default_top_view_scale() -> ScaleKind {
    ScaleKind::Linear
}

/// Stains spread to about twice the droplet's diameter on leaves (1.6 to 2.2, MODEL.md).
fn default_spread_factor() -> f64 {
    2.0
}

#[derive(Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
struct TransverseFile {
    /// A plate no body carries.
    target: String,
    /// The patternator's gutters across the plate (along Y).
    #[schemars(
        extend("exclusiveMinimum" = 0),
        extend("x-bound" = format!("at most {MAX_GUTTERS} gutters across the plate"))
    )]
    #[serde(default = "default_gutter_mm")]
    gutter_width_mm: f64,
}

fn default_gutter_mm() -> f64 {
    25.0
}

/// Reads and validates a scene file and the nozzle files it names.
pub fn read_scene(path: &Path) -> Result<Scene, SceneError> {
    read_scene_text(path, &read_text(path)?)
}

/// Reads and validates a scene given as the text of the file at `path`; the files it names
/// are relative to that path.
pub(super) fn read_scene_text(path: &Path, text: &str) -> Result<Scene, SceneError> {
    let c = Check::new(path, text);
    let mut file: SceneFile = c.parse()?;
    let name = file.name.clone().unwrap_or_else(|| {
        path.file_stem().map_or_else(|| "scene".into(), |s| s.to_string_lossy().into_owned())
    });
    let resolved = resolved(&mut file, &name, c.path.parent().unwrap_or(Path::new(".")));

    let spray_time_s = c.positive("spray_time_s", file.spray_time_s)?;
    let end_time_s = c.positive("end_time_s", file.end_time_s)?;
    if end_time_s < spray_time_s {
        return Err(c.invalid("end_time_s", format!("must be >= spray_time_s ({spray_time_s} s)")));
    }
    let air = Air {
        density_kg_m3: c.positive("air.density_kg_m3", file.air.density_kg_m3)?,
        viscosity_pa_s: c.positive("air.viscosity_pa_s", file.air.viscosity_pa_s)?,
    };
    let density_kg_m3 = c.positive("liquid.density_kg_m3", file.liquid.density_kg_m3)?;
    // g/L is kg/m3; what is dissolved cannot weigh more than the liquid. A volume fraction
    // is taken at the liquid's density: the residue it dries to.
    let nonvolatile_kg_m3 =
        match (file.liquid.nonvolatile_g_per_l, file.liquid.nonvolatile_fraction) {
            (Some(_), Some(_)) => {
                return Err(c.invalid(
                    "liquid.nonvolatile_fraction",
                    "give either nonvolatile_fraction or nonvolatile_g_per_l",
                ));
            }
            (Some(g), None) => c.within("liquid.nonvolatile_g_per_l", g, 0.0, density_kg_m3)?,
            (None, Some(f)) => {
                c.within("liquid.nonvolatile_fraction", f, 0.0, 1.0)? * density_kg_m3
            }
            (None, None) => 0.0,
        };
    // From a superspreader's 0.02 N/m to above water's; from water to a thick oil.
    let surface_tension_n_m =
        c.within("liquid.surface_tension_n_m", file.liquid.surface_tension_n_m, 0.015, 0.08)?;
    let viscosity_pa_s =
        c.within("liquid.viscosity_pa_s", file.liquid.viscosity_pa_s, 2e-4, 1.0)?;
    let liquid = Liquid { density_kg_m3, nonvolatile_kg_m3, surface_tension_n_m, viscosity_pa_s };
    let has = |e| file.physics.effects.contains(&e);
    let effects = Effects {
        gravity: has(Effect::Gravity),
        drag: has(Effect::Drag),
        buoyancy: has(Effect::Buoyancy),
        turbulence: has(Effect::Turbulence),
        evaporation: has(Effect::Evaporation),
        entrained_air: has(Effect::EntrainedAir),
    };
    if effects.buoyancy && !effects.gravity {
        return Err(c.invalid("physics.effects", "lists buoyancy without gravity"));
    }
    if (effects.turbulence || effects.evaporation || effects.entrained_air) && !effects.drag {
        return Err(c.invalid(
            "physics.effects",
            "lists turbulence, evaporation or entrained_air without drag: the air acts on droplets through drag",
        ));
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
            Accuracy::SHORTEST_MAX_STEP_S,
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
    let ground_at = match &file.ground {
        Some(g) => Some(c.finite("ground.z_m", g.z_m)?),
        None => None,
    };
    let (domain, mut field) = match (&file.domain, &file.field) {
        (Some(d), None) => {
            let domain = Aabb {
                min: c.point("domain.min_m", d.min_m)?,
                max: c.point("domain.max_m", d.max_m)?,
            };
            if !domain.min.cmplt(domain.max).all() {
                return Err(c.invalid("domain", "min_m must be below max_m on every axis"));
            }
            (domain, None)
        }
        (None, Some(f)) => {
            let (field, domain) = field_file::field(&c, f, ground_at, spray_time_s)?;
            (domain, Some(field))
        }
        (Some(_), Some(_)) => {
            return Err(c.invalid("domain", "is implied by [field] in a field scene: remove it"));
        }
        (None, None) => return Err(c.invalid("domain", "is required ([domain] min_m, max_m)")),
    };
    let ground_z_m = match ground_at {
        Some(z) => Some(c.within("ground.z_m", z, domain.min.z, domain.max.z)?),
        None => None,
    };
    let (ground_map, map_reference) = match &file.ground {
        Some(g) => (ground_map(&c, g, &domain)?, map_reference(&c, g)?),
        None => (None, MapReference::default()),
    };

    // A field's boom is its scene's one body and carries every nozzle.
    let boom = match (&file.field, file.bodies.first(), file.nozzles.first()) {
        (Some(_), Some(_), _) => {
            return Err(c.invalid("bodies", "is not for a field scene: its boom is its one body"));
        }
        (Some(_), None, Some(_)) => {
            return Err(c.invalid("nozzles", "is not for a field scene: give field.boom.nozzle"));
        }
        (Some(_), None, None) => {
            let field = field.as_ref().expect("read with the scene's [field]");
            let passes = field_file::passes(field, ground_z_m.unwrap_or_default(), spray_time_s);
            let named = |p: usize| {
                if passes.len() == 1 { BOOM.to_string() } else { format!("{BOOM}-pass{}", p + 1) }
            };
            (passes.iter().enumerate())
                .map(|(p, pass)| BodyEntry::travelling(&named(p), pass.start_m, pass.velocity_m_s))
                .collect()
        }
        (None, _, _) => Vec::new(),
    };
    let motion = bodies_file::motion(
        &c,
        if boom.is_empty() { &file.bodies } else { &boom },
        file.terrain.as_ref(),
        file.dynamics.as_ref(),
        (ground_z_m, end_time_s),
    )?;
    let carrier = |key: String, name: &Option<String>| -> Result<Option<u32>, SceneError> {
        let Some(name) = name else { return Ok(None) };
        let b = motion.bodies.iter().position(|b| &b.name == name);
        b.map(|b| Some(b as u32)).ok_or_else(|| c.invalid(key, format!("names no body: `{name}`")))
    };

    let periodic_sides = file.domain.as_ref().is_some_and(|d| d.periodic_sides);
    if periodic_sides && motion.moves() {
        return Err(c.invalid(
            "domain.periodic_sides",
            "needs targets and nozzles at rest: a moving body would leave the tile; remove the moving bodies or the periodic sides",
        ));
    }
    let set_by = if file.field.is_some() { SetBy::Field } else { SetBy::Domain };
    let bounds = Bounds { aabb: domain, set_by };
    // With periodic sides, fixed targets may reach over a side by up to half the tile: the
    // neighbouring copies' parts come in from the other side.
    let target_domain = match periodic_sides {
        true => {
            let half = 0.5 * Vec3::new(domain.size().x, domain.size().y, 0.0);
            let aabb = Aabb { min: domain.min - half, max: domain.max + half };
            Bounds { aabb, set_by: SetBy::PeriodicDomain }
        }
        false => bounds,
    };
    let mut inputs = Inputs { files: vec![path.to_path_buf()], nozzle_models: Vec::new() };
    let mut targets: Vec<Target> = Vec::new();
    for (i, t) in file.targets.iter().enumerate() {
        let body = carrier(format!("targets[{i}].body"), &t.body)?;
        if body.is_some() && t.instanced == Some(true) {
            return Err(c.invalid(
                format!("targets[{i}].instanced"),
                "is for a canopy at rest: a carried canopy is merged into its body's mesh; drop `instanced` or `body`",
            ));
        }
        // A carried shape is checked against the domain where its body puts it.
        let frame = body.map(|b| motion.bodies[b as usize].start);
        let shape_domain = match frame {
            Some(_) => anywhere(),
            None => target_domain,
        };
        let shape =
            target_shape(&c, &format!("targets[{i}]."), t, shape_domain, &mut inputs.files)?;
        if let Some(pose) = frame {
            let placed = shape.bounds().transformed(&pose);
            if !bounds.contains_box(&placed) {
                let body = t.body.as_deref().unwrap_or_default();
                let change = vec![
                    format!("move body `{body}`"),
                    format!("move the target in its frame (targets[{i}])"),
                ];
                return Err(c.invalid(
                    format!("targets[{i}].body"),
                    format!(
                        "puts target `{}` (partly) outside the domain at time zero: {}",
                        t.name,
                        bounds.outside(&placed, change)
                    ),
                ));
            }
        }
        let key = format!("targets[{i}].name");
        target_name(&t.name).map_err(|problem| c.invalid(&key, problem))?;
        if let Some(other) = targets.iter().find(|o| o.name.eq_ignore_ascii_case(&t.name)) {
            // Film files are named after targets, and some file systems ignore case.
            return Err(c.invalid(key, format!("`{}` is used by target `{}`", t.name, other.name)));
        }
        let placement = body.map_or(Placement::Fixed, |body| Placement::Carried { body });
        targets.push(Target { name: t.name.clone(), shape, placement });
    }

    let mut nozzles = Vec::with_capacity(file.nozzles.len());
    let mut nozzle_bodies = Vec::with_capacity(file.nozzles.len());
    let mut spray_windows_s = vec![[0.0, spray_time_s]; file.nozzles.len()];
    for (i, n) in file.nozzles.iter().enumerate() {
        let body = carrier(format!("nozzles[{i}].body"), &n.body)?;
        let frame = body.map_or(Pose::IDENTITY, |b| motion.bodies[b as usize].start);
        let at = (&bounds, frame);
        let (prefix, name) = (format!("nozzles[{i}]"), format!("nozzle{i}"));
        let place_key = format!("{prefix}.position_m");
        let moved_by = match &n.body {
            Some(b) => vec![format!("{place_key} in body `{b}`'s frame"), format!("body `{b}`")],
            None => vec![place_key.clone()],
        };
        let carrier_key = body.map(|b| format!("bodies[{b}].position_m"));
        let keys = NozzleKeys {
            prefix: &prefix,
            default_name: &name,
            place_key: &place_key,
            carrier_key,
            moved_by,
        };
        nozzles.push(nozzle(&c, &keys, n, at, ground_z_m, liquid, &mut inputs)?);
        nozzle_bodies.push(body);
    }
    if let (Some(f), Some(field)) = (&file.field, &mut field) {
        if field.method == super::FieldMethod::Superposition && !targets.is_empty() {
            return Err(c.invalid(
                "field.method",
                "superposition needs the same ground under every nozzle: a field with targets takes method = \"direct\"",
            ));
        }
        let at = (&bounds, motion.bodies[0].start);
        let passes = field_file::passes(field, ground_z_m.unwrap_or_default(), spray_time_s);
        for (k, n) in boom_nozzles(&c, f, field, at, (ground_z_m, liquid), &mut inputs)?
            .into_iter()
            .enumerate()
        {
            let pass = if passes.len() == 1 { 0 } else { field.pass_of(k) };
            nozzles.push(n);
            nozzle_bodies.push(Some(pass as u32));
            spray_windows_s.push(passes[pass].window_s);
        }
    }
    if nozzles.is_empty() {
        return Err(c.invalid("nozzles", "needs at least one nozzle ([[nozzles]])"));
    }
    let droplets = usize::try_from(file.droplets).unwrap_or(usize::MAX);
    let allowed = Scene::droplet_range(nozzles.len());
    if !allowed.contains(&droplets) {
        return Err(c.invalid(
            "droplets",
            format!(
                "must lie in [{}, {}] (at least one per nozzle), got {}",
                allowed.start(),
                allowed.end(),
                file.droplets
            ),
        ));
    }

    // The canopy's top for a wind that decays inside it: the highest plant of any canopy.
    let canopy_top_m = targets
        .iter()
        .filter_map(|t| {
            let start = super::start_of(&motion, t.placement);
            t.shape.canopy().map(|canopy| canopy.bounds().transformed(&start).max.z)
        })
        .reduce(f64::max)
        .zip(ground_z_m)
        .map(|(top, ground)| top - ground);
    let wind = air_file::wind(&c, &file.air, ground_z_m, canopy_top_m)?;
    let turbulence = air_file::turbulence(&c, &file.air, &wind, (air, liquid, effects))?;
    let weather = air_file::weather(&c, &file.air)?;
    let evaporation = air_file::evaporation(&c, weather, &air, density_kg_m3, effects.evaporation)?;
    let transverse = transverse(&c, file.outputs.transverse.as_ref(), &targets)?;
    let deposition = deposition(&c, &file.outputs, &targets, end_time_s)?;
    let impacts = impacts_file::impacts(&c, &file.impacts, &targets)?;
    if impacts.runs_off()
        && let Some(i) = targets.iter().position(|t| t.shape.canopy().is_some_and(|c| c.instanced))
    {
        return Err(c.invalid(
            format!("targets[{i}].instanced"),
            "cannot be used with runoff (`[[impacts.surfaces]] max_retained_ul_per_cm2`): runoff needs each plant's own films, which an instanced canopy does not keep; set `instanced = false`",
        ));
    }
    let mut inputs = inputs.files;
    inputs.sort();
    inputs.dedup();
    let jets = jets(&c, effects, &nozzles, (air, liquid))?;
    Ok(Scene {
        nozzles,
        name,
        seed: file.seed,
        droplets,
        spray_time_s,
        end_time_s,
        air,
        wind,
        turbulence,
        weather,
        evaporation,
        liquid,
        impacts,
        effects,
        accuracy,
        domain,
        periodic_sides,
        ground_z_m,
        nozzle_bodies,
        spray_windows_s,
        targets,
        motion,
        transverse,
        spread_factor: c.within("outputs.spread_factor", file.outputs.spread_factor, 1.0, 10.0)?,
        top_view_scale: file.outputs.top_view_scale,
        sampling: file.accuracy.sampling,
        keep_droplets: file.outputs.droplets,
        optional_outputs: OptionalOutputs { leaves_jsonl: file.outputs.leaves_jsonl },
        write_films: file.outputs.films,
        deposition,
        ground_map,
        map_reference,
        field,
        inputs,
        jets,
        resolved,
    })
}

/// The scene file as read, with every default filled in: named `name`, the paths of the
/// files it reads made absolute against `base` (the scene file's folder), so that it reads
/// the same from any folder. Its seed is left for [`resolved_toml`] to write: a seed the file
/// read may lie beyond TOML's integers.
fn resolved(file: &mut SceneFile, name: &str, base: &Path) -> toml::Table {
    let seed = std::mem::take(&mut file.seed);
    let table = toml::Table::try_from(&*file);
    file.seed = seed;
    let mut table = table.expect("a scene file read from TOML prints as TOML");
    table.insert("name".into(), name.into());
    let absolute = |v: Option<&mut toml::Value>| {
        if let Some(toml::Value::String(file)) = v {
            let joined = base.join(&*file);
            *file = std::path::absolute(&joined).unwrap_or(joined).to_string_lossy().into_owned();
        }
    };
    fn each(v: Option<&mut toml::Value>) -> impl Iterator<Item = &mut toml::Value> {
        v.and_then(toml::Value::as_array_mut).into_iter().flatten()
    }
    // Every key that names a file: `NozzleEntry::file`, a plant's or row's `model`, a row's
    // `models`.
    for n in each(table.get_mut("nozzles")) {
        absolute(n.get_mut("file"));
    }
    if let Some(boom) = table.get_mut("field").and_then(|f| f.get_mut("boom")) {
        for key in ["nozzle", "reference_nozzle"] {
            absolute(boom.get_mut(key).and_then(|n| n.get_mut("file")));
        }
    }
    for t in each(table.get_mut("targets")) {
        for p in each(t.get_mut("plants")) {
            absolute(p.get_mut("model"));
        }
        for r in each(t.get_mut("rows")) {
            absolute(r.get_mut("model"));
            for m in each(r.get_mut("models")) {
                absolute(Some(m));
            }
        }
    }
    table
}

/// `scene`'s file as it runs now: its resolved file with the droplets, seed, end time,
/// accuracy and outputs that `Scene`'s `with_*` methods may have changed since.
pub(super) fn resolved_toml(scene: &Scene) -> String {
    let mut table = scene.resolved.clone();
    let a = &scene.accuracy;
    let accuracy = AccuracyFile {
        tolerance_m: a.tolerance_m,
        max_step_s: a.max_step_s,
        max_steps: a.max_steps,
        integrator: a.integrator,
        collision: a.collision,
        sampling: scene.sampling,
    };
    let accuracy = toml::Value::try_from(accuracy).expect("an accuracy prints as TOML");
    table.insert("accuracy".into(), accuracy);
    table.insert("droplets".into(), toml::Value::Integer(scene.droplets as i64));
    table.insert("end_time_s".into(), toml::Value::Float(scene.end_time_s));
    if let Some(outputs) = table.get_mut("outputs").and_then(toml::Value::as_table_mut) {
        outputs.insert("droplets".into(), toml::Value::Boolean(scene.keep_droplets));
    }
    // TOML's integers stop at 2^63 - 1: a larger seed (`--seed`) cannot be written.
    let refused = match i64::try_from(scene.seed) {
        Ok(seed) => {
            table.insert("seed".into(), toml::Value::Integer(seed));
            String::new()
        }
        Err(_) => {
            table.remove("seed");
            format!(
                "# seed = {} is beyond TOML's integers (at most 2^63 - 1): give it as --seed\n",
                scene.seed
            )
        }
    };
    refused + &toml::to_string(&table).expect("a table prints as TOML")
}

/// Every nozzle's jet, when the effects name `entrained_air`: one per nozzle model, shared by
/// the nozzles that use it, induced in the scene's air (its wind adds to it).
fn jets(
    c: &Check,
    effects: Effects,
    nozzles: &[Nozzle],
    (air, liquid): (Air, Liquid),
) -> Result<Option<Vec<Arc<crate::physics::FanJet>>>, SceneError> {
    if !effects.entrained_air {
        return Ok(None);
    }
    let mut made: Vec<(*const NozzleModel, Arc<crate::physics::FanJet>)> = Vec::new();
    let mut jets = Vec::with_capacity(nozzles.len());
    for n in nozzles {
        let key = Arc::as_ptr(&n.model);
        if let Some((_, jet)) = made.iter().find(|(m, _)| *m == key) {
            jets.push(jet.clone());
            continue;
        }
        let jet = crate::nozzle::induced_jet(&n.model, air, liquid, 0.0).ok_or_else(|| {
            c.invalid(
                "physics.effects",
                format!(
                    "lists entrained_air, but nozzle `{}`'s model `{}` is born in its generation plane, without the sheet whose droplets drive the jet: give it a [near_field] (`dropcast nozzle calibrate`)",
                    n.name, n.model.name
                ),
            )
        })?;
        let jet = Arc::new(jet);
        made.push((key, jet.clone()));
        jets.push(jet);
    }
    Ok(Some(jets))
}

/// Deposition over time: intervals over the run, and the ground's named rectangles.
fn deposition(
    c: &Check,
    o: &OutputsFile,
    targets: &[Target],
    end_time_s: f64,
) -> Result<Option<Deposition>, SceneError> {
    let Some(interval) = o.deposition_interval_s else {
        if !o.regions.is_empty() {
            return Err(c.invalid("outputs.regions", "needs outputs.deposition_interval_s"));
        }
        return Ok(None);
    };
    let interval_s = c.positive("outputs.deposition_interval_s", interval)?;
    if end_time_s / interval_s > Deposition::MAX_INTERVALS as f64 {
        return Err(c.invalid(
            "outputs.deposition_interval_s",
            format!("cuts end_time_s into more than {} intervals", Deposition::MAX_INTERVALS),
        ));
    }
    if o.regions.len() > Deposition::MAX_REGIONS {
        return Err(c.invalid(
            "outputs.regions",
            format!("lists {} regions; at most {}", o.regions.len(), Deposition::MAX_REGIONS),
        ));
    }
    let mut regions: Vec<GroundRegion> = Vec::new();
    for (i, r) in o.regions.iter().enumerate() {
        let key = |s: &str| format!("outputs.regions[{i}].{s}");
        target_name(&r.name).map_err(|p| c.invalid(key("name"), p))?;
        let taken = targets.iter().any(|t| t.name == r.name)
            || regions.iter().any(|g| g.name == r.name)
            || r.name == Deposition::GROUND;
        if taken {
            return Err(c.invalid(key("name"), format!("`{}` names another region", r.name)));
        }
        for axis in 0..2 {
            c.finite(&key("min_m"), r.min_m[axis])?;
            c.finite(&key("max_m"), r.max_m[axis])?;
        }
        if !(r.min_m[0] < r.max_m[0] && r.min_m[1] < r.max_m[1]) {
            return Err(c.invalid(key("max_m"), "must lie above min_m on both axes"));
        }
        regions.push(GroundRegion { name: r.name.clone(), min_m: r.min_m, max_m: r.max_m });
    }
    Ok(Some(Deposition { interval_s, regions }))
}

/// The nozzles a field flies on its boom (body 0): the one at the edge (superposition) or
/// every one across the strip (direct), from one reading of the nozzle's model; and the
/// reference nozzle, kept in the field.
fn boom_nozzles(
    c: &Check,
    f: &FieldFile,
    field: &mut super::Field,
    at: (&Bounds, Pose),
    (ground_z_m, liquid): (Option<f64>, Liquid),
    inputs: &mut Inputs,
) -> Result<Vec<Nozzle>, SceneError> {
    let x_m = field.nozzle_x_m(0);
    // The field places its nozzles: the boom's height moves them.
    let on_boom = |prefix, default_name| NozzleKeys {
        prefix,
        default_name,
        place_key: "field.boom.height_m",
        carrier_key: None,
        moved_by: vec!["field.boom.height_m".into()],
    };
    let key = "field.boom.nozzle";
    let placed = f.boom.nozzle.on_boom(c, key, x_m, BOOM)?;
    let first = nozzle(c, &on_boom(key, "boom"), &placed, at, ground_z_m, liquid, inputs)?;
    if let Some(r) = &f.boom.reference_nozzle {
        let key = "field.boom.reference_nozzle";
        let placed = r.on_boom(c, key, x_m, BOOM)?;
        let keys = on_boom(key, "reference");
        field.reference_nozzle = Some(nozzle(c, &keys, &placed, at, ground_z_m, liquid, inputs)?);
    }
    let flown = match field.method {
        super::FieldMethod::Superposition => 1,
        super::FieldMethod::Direct => field.nozzles,
    };
    Ok((0..flown)
        .map(|k| Nozzle {
            name: format!("{}-{k}", first.name),
            position: Vec3::new(field.nozzle_x_m(k), 0.0, 0.0),
            ..first.clone()
        })
        .collect())
}

/// The body a field's boom is.
const BOOM: &str = "boom";

/// The grid that collects the ground's deposit: cells of `cell_mm` from the domain's lower
/// corner, at most 1 000 000 of them.
fn ground_map(c: &Check, g: &GroundFile, domain: &Aabb) -> Result<Option<GroundMap>, SceneError> {
    let Some(cell_mm) = g.cell_mm else {
        if g.cv_min_m.is_some() || g.cv_max_m.is_some() {
            return Err(c.invalid("ground", "cv_min_m and cv_max_m need cell_mm"));
        }
        return Ok(None);
    };
    let cell_m = 1e-3 * c.positive("ground.cell_mm", cell_mm)?;
    let size = domain.size();
    let cells = [(size.x / cell_m).ceil(), (size.y / cell_m).ceil()];
    if cells[0] * cells[1] > GroundMap::MAX_CELLS as f64 {
        return Err(c.invalid(
            "ground.cell_mm",
            format!(
                "cuts the domain's {} m x {} m into more than {} cells: use larger cells",
                size.x,
                size.y,
                GroundMap::MAX_CELLS
            ),
        ));
    }
    let lo = [domain.min.x, domain.min.y];
    let hi = [domain.max.x, domain.max.y];
    let corner =
        |key: &str, v: Option<[f64; 2]>, default: [f64; 2]| -> Result<[f64; 2], SceneError> {
            let Some(v) = v else { return Ok(default) };
            for axis in 0..2 {
                c.within(key, v[axis], lo[axis], hi[axis])?;
            }
            Ok(v)
        };
    let cv_min_m = corner("ground.cv_min_m", g.cv_min_m, lo)?;
    let cv_max_m = corner("ground.cv_max_m", g.cv_max_m, hi)?;
    if !(cv_min_m[0] < cv_max_m[0] && cv_min_m[1] < cv_max_m[1]) {
        return Err(c.invalid("ground.cv_max_m", "must lie above cv_min_m on both axes"));
    }
    Ok(Some(GroundMap {
        min_m: lo,
        max_m: hi,
        cell_m,
        cells: cells.map(|n| (n as usize).max(1)),
        cv_min_m,
        cv_max_m,
    }))
}

/// Map coordinates beyond any projected coordinate reference system's on Earth (UTM's
/// northings reach 1e7 m, Web Mercator's 2e7 m).
const MAX_MAP_COORDINATE_M: f64 = 1e8;

/// Where the ground map lies on a map: only a map that is written (`cell_mm`) has a place.
fn map_reference(c: &Check, g: &GroundFile) -> Result<MapReference, SceneError> {
    let keys = [
        ("ground.crs_wkt", g.crs_wkt.is_some()),
        ("ground.origin_easting_m", g.origin_easting_m.is_some()),
        ("ground.origin_northing_m", g.origin_northing_m.is_some()),
    ];
    if let (None, Some((key, _))) = (g.cell_mm, keys.iter().find(|(_, set)| *set)) {
        return Err(c.invalid(*key, "places the ground map on a map: it needs ground.cell_mm"));
    }
    let coordinate = |key: &str, v: Option<f64>| match v {
        Some(v) => c.within(key, v, -MAX_MAP_COORDINATE_M, MAX_MAP_COORDINATE_M),
        None => Ok(0.0),
    };
    let origin_m = [
        coordinate("ground.origin_easting_m", g.origin_easting_m)?,
        coordinate("ground.origin_northing_m", g.origin_northing_m)?,
    ];
    let crs_wkt = match &g.crs_wkt {
        Some(text) => {
            if let Some(problem) = wkt_problem(text) {
                return Err(c.invalid(
                    "ground.crs_wkt",
                    format!("is not well-known text of a coordinate reference system (PROJCS[...], PROJCRS[...]): {problem}"),
                ));
            }
            Some(text.clone())
        }
        None => None,
    };
    Ok(MapReference { origin_m, crs_wkt })
}

/// What makes `text` no WKT: a keyword opening brackets that close at its end, quotes
/// closed, no control characters but line breaks and tabs. The CRS itself is for GIS to read.
fn wkt_problem(text: &str) -> Option<String> {
    let text = text.trim();
    let keyword = text.find(['[', '(']).map_or(text, |open| &text[..open]);
    if keyword.is_empty() || !keyword.chars().all(|c| c.is_ascii_uppercase() || c == '_') {
        return Some("it must start with a keyword in capitals and a bracket".into());
    }
    if let Some(c) = text.chars().find(|c| c.is_control() && !matches!(c, '\n' | '\r' | '\t')) {
        return Some(format!("it holds the control character {c:?}"));
    }
    let (mut depth, mut quoted) = (0usize, false);
    for (at, ch) in text.char_indices() {
        match ch {
            // WKT doubles a quote inside a quoted string: two toggles.
            '"' => quoted = !quoted,
            '[' | '(' if !quoted => depth += 1,
            ']' | ')' if !quoted => {
                depth = match depth.checked_sub(1) {
                    Some(d) => d,
                    None => return Some(format!("a bracket at character {at} closes nothing")),
                };
                if depth == 0 && at + 1 < text.len() {
                    return Some(format!("text follows its closing bracket at character {at}"));
                }
            }
            _ => {}
        }
    }
    match (quoted, depth) {
        (true, _) => Some("a quoted name is not closed".into()),
        (false, 0) => None,
        (false, d) => Some(format!("{d} brackets are not closed")),
    }
}

/// Names become file names (`film_<name>.csv`): letters, digits, `-`, `_` and `.`, not
/// starting with `.`, at most 64 characters.
pub(super) fn target_name(name: &str) -> Result<(), String> {
    let allowed = |c: char| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.');
    if name.is_empty() || name.len() > 64 || name.starts_with('.') || !name.chars().all(allowed) {
        return Err(format!(
            "`{name}` cannot name output files: use 1 to 64 letters, digits, `-`, `_` or `.`, not starting with `.`"
        ));
    }
    if name == GENERATION {
        return Err(format!("`{name}` is reserved for the generation plane's spectrum"));
    }
    Ok(())
}

/// A target's shape from the keys its kind takes (`key` ends with `.`), inside `domain`.
fn target_shape(
    c: &Check,
    key: &str,
    t: &TargetEntry,
    domain: Bounds,
    inputs: &mut Vec<std::path::PathBuf>,
) -> Result<TargetShape, SceneError> {
    let k = |s: &str| format!("{key}{s}");
    let refuses =
        |present: bool, name: &str, kind: &str| c.absent(present, k(name), &format!("a {kind}"));
    match t.kind {
        TargetKind::Plate => {
            refuses(t.plants.is_some(), "plants", "plate")?;
            refuses(t.rows.is_some(), "rows", "plate")?;
            refuses(t.instanced.is_some(), "instanced", "plate")?;
            let required = |name: &str| c.invalid(k(name), "is required for a plate");
            let center_m = t.center_m.ok_or_else(|| required("center_m"))?;
            let size_m = t.size_m.ok_or_else(|| required("size_m"))?;
            let cell_mm = t.cell_mm.ok_or_else(|| required("cell_mm"))?;
            let center = c.point(&k("center_m"), center_m)?;
            let size_m =
                [c.positive(&k("size_m[0]"), size_m[0])?, c.positive(&k("size_m[1]"), size_m[1])?];
            let cell_m = 1e-3 * c.positive(&k("cell_mm"), cell_mm)?;
            if size_m.iter().any(|s| s / cell_m > 10_000.0) {
                return Err(c.invalid(k("cell_mm"), "makes more than 10 000 cells along a side"));
            }
            let shape = TargetShape::Plate { center, size_m, cell_m };
            let b = shape.bounds();
            if !domain.contains_box(&b) {
                let change = vec![
                    format!("move it ({})", k("center_m")),
                    format!("shrink it ({})", k("size_m")),
                ];
                return Err(c.invalid(
                    k("center_m"),
                    format!(
                        "puts target `{}` (partly) outside the domain: {}",
                        t.name,
                        domain.outside(&b, change)
                    ),
                ));
            }
            Ok(shape)
        }
        TargetKind::Canopy => {
            for (present, name) in [
                (t.center_m.is_some(), "center_m"),
                (t.size_m.is_some(), "size_m"),
                (t.cell_mm.is_some(), "cell_mm"),
            ] {
                refuses(present, name, "canopy")?;
            }
            let (plants, rows) =
                (t.plants.as_deref().unwrap_or(&[]), t.rows.as_deref().unwrap_or(&[]));
            let mut canopy = canopy_file::canopy(c, key, plants, rows, domain, inputs)?;
            canopy.instanced = t.instanced.unwrap_or(false);
            Ok(TargetShape::Canopy(std::sync::Arc::new(canopy)))
        }
    }
}

/// A domain that holds any shape: carried shapes are checked where their body puts them.
fn anywhere() -> Bounds {
    let aabb = Aabb { min: Vec3::splat(-MAX_COORDINATE_M), max: Vec3::splat(MAX_COORDINATE_M) };
    Bounds { aabb, set_by: SetBy::Reach }
}

/// More gutters than this is no patternator.
const MAX_GUTTERS: f64 = 100_000.0;

/// The plate that collects the transverse distribution: the one named, or the first plate,
/// with the seed rig's 25 mm gutters.
fn transverse(
    c: &Check,
    file: Option<&TransverseFile>,
    targets: &[Target],
) -> Result<Option<Transverse>, SceneError> {
    let plate = |i: usize, gutter_width_m: f64| {
        if targets[i].placement != Placement::Fixed {
            return None;
        }
        let (center, size_m) = targets[i].shape.plate()?;
        Some(Transverse { target: i, center, size_m, gutter_width_m })
    };
    let Some(t) = file else {
        return Ok((0..targets.len()).find_map(|i| plate(i, 1e-3 * default_gutter_mm())));
    };
    let key = "outputs.transverse.target";
    let target = targets
        .iter()
        .position(|x| x.name == t.target)
        .ok_or_else(|| c.invalid(key, format!("names no target: `{}`", t.target)))?;
    let width_key = "outputs.transverse.gutter_width_mm";
    let w = 1e-3 * c.positive(width_key, t.gutter_width_mm)?;
    let transverse =
        plate(target, w).ok_or_else(|| c.invalid(key, "must name a plate that no body carries"))?;
    let gutters = transverse.size_m[1] / w + 1.0;
    if gutters > MAX_GUTTERS {
        return Err(c.invalid(
            width_key,
            format!("makes {gutters:.3e} gutters across the plate; at most {MAX_GUTTERS}"),
        ));
    }
    Ok(Some(transverse))
}

/// The files a scene reads, so that no output can replace one, and the nozzle models read
/// from them so far.
struct Inputs {
    files: Vec<std::path::PathBuf>,
    nozzle_models: Vec<(std::path::PathBuf, Arc<NozzleModel>)>,
}

impl Inputs {
    /// The model in nozzle file `path`, read once however many nozzles use it.
    fn nozzle_model(&mut self, path: &Path) -> Result<Arc<NozzleModel>, SceneError> {
        if let Some((_, model)) = self.nozzle_models.iter().find(|(p, _)| p == path) {
            return Ok(model.clone());
        }
        let model = Arc::new(read_nozzle_file(path)?);
        self.files.push(path.to_path_buf());
        self.nozzle_models.push((path.to_path_buf(), model.clone()));
        Ok(model)
    }
}

/// How a nozzle's refusals name it: its entry (`nozzles[0]`, `field.boom.nozzle`), the name
/// it takes when it gives none, and the keys that place its orifice.
struct NozzleKeys<'a> {
    prefix: &'a str,
    default_name: &'a str,
    /// The key refused when the orifice is misplaced: `nozzles[0].position_m`, or
    /// `field.boom.height_m` for a boom's nozzle (the field places it).
    place_key: &'a str,
    /// The key that places the body carrying the nozzle, if one does: refused instead of
    /// the nozzle's offset when the body itself starts outside the domain.
    carrier_key: Option<String>,
    /// The keys that move the orifice, as a message names them.
    moved_by: Vec<String>,
}

/// A nozzle, in the frame of the body that carries it (the world's for none); it is checked
/// where that frame puts it at time zero.
fn nozzle(
    c: &Check,
    keys: &NozzleKeys,
    n: &NozzleEntry,
    (domain, frame): (&Bounds, Pose),
    ground_z_m: Option<f64>,
    liquid: Liquid,
    inputs: &mut Inputs,
) -> Result<Nozzle, SceneError> {
    let key = |s: &str| format!("{}.{s}", keys.prefix);
    // The depth of the generation plane: the key a misplaced plane is refused under, the
    // model that sets it and its key there, and what to shorten.
    let (model, depth_key, depth_from, depth_name, shorten) = match (&n.file, &n.parametric) {
        (Some(file), None) => {
            let path = c.path.parent().unwrap_or(Path::new(".")).join(file);
            let model = inputs
                .nozzle_model(&path)
                .map_err(|e| c.in_file(key("file"), "a nozzle file", e))?;
            let from = format!("the nozzle file {} (model `{}`)", path.display(), model.name);
            let name = match model.origin {
                Origin::Plane => format!("nozzle.{DEPTH_KEY}"),
                Origin::Sheet(_) => "near_field.breakup_distance_mm".into(),
            };
            let shorten = format!("{name} in the nozzle file");
            (model, key("file"), from, name, shorten)
        }
        (None, Some(p)) => {
            let model = Arc::new(parametric(c, &key("parametric"), p, liquid)?);
            let from = format!("its parametric model `{}`", model.name);
            let name = key(&format!("parametric.{DEPTH_KEY}"));
            (model, name.clone(), from, name.clone(), name)
        }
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
    let position_m = n.position_m.ok_or_else(|| c.invalid(key("position_m"), "is required"))?;
    let position = c.point(&key("position_m"), position_m)?;
    let orientation = Nozzle::orientation(
        c.finite(&key("fan_yaw_deg"), n.fan_yaw_deg)?.to_radians(),
        c.within(&key("tilt_deg"), n.tilt_deg, -90.0, 90.0)?.to_radians(),
    );
    let nozzle = Nozzle {
        name: n.name.clone().unwrap_or_else(|| keys.default_name.into()),
        model,
        position,
        orientation,
        flow_rate_m3_s,
    };
    let orifice = frame.transform_point(position);
    let plane_centre = frame.transform_point(nozzle.birth_centre());
    let place = nozzle.model.birth_place();
    let name = &nozzle.name;
    let at_start = if n.body.is_some() { " at time zero" } else { "" };
    if !domain.contains(orifice) {
        let mut change = vec![format!("move the nozzle ({})", keys.moved_by.join(", "))];
        change.extend(domain.widen().map(String::from));
        let body_outside = !domain.contains(frame.translation);
        let refused = match &keys.carrier_key {
            Some(body_key) if body_outside => body_key.as_str(),
            _ => keys.place_key,
        };
        return Err(c.invalid(
            refused,
            format!(
                "puts nozzle `{name}`'s orifice outside the domain{at_start}, at {} m: {}; {}",
                point(orifice),
                domain.crossed(&Aabb::around([orifice])),
                either(&change)
            ),
        ));
    }
    // Where the plane is and why: the model's depth below the orifice, the nozzle's place.
    let depth_m = nozzle.model.birth_depth_m();
    let lands = format!(
        "{depth_from} has its {place} {} m below the orifice ({depth_name}), so from the orifice at {} m{at_start} its centre lands at {} m",
        metres(depth_m),
        point(orifice),
        point(plane_centre)
    );
    let mut change = vec![
        format!("shorten {shorten}"),
        format!("move the nozzle ({}, {})", keys.moved_by.join(", "), key("tilt_deg")),
    ];
    if !domain.contains(plane_centre) {
        change.extend(domain.widen().map(String::from));
        return Err(c.invalid(
            depth_key,
            format!(
                "puts nozzle `{name}`'s {place} outside the domain: {lands}, where {}; {}",
                domain.crossed(&Aabb::around([plane_centre])),
                either(&change)
            ),
        ));
    }
    if let Some(ground) = ground_z_m.filter(|g| plane_centre.z <= *g) {
        return Err(c.invalid(
            depth_key,
            format!(
                "puts nozzle `{name}`'s {place} at or below the ground: {lands}, where z = {} m is at or below ground.z_m = {ground} m; {}",
                metres(plane_centre.z),
                either(&change)
            ),
        ));
    }
    Ok(nozzle)
}

/// The key of the generation plane's depth below the orifice, in a nozzle file's `[nozzle]`
/// and in a parametric model.
const DEPTH_KEY: &str = "generation_plane_below_nozzle_m";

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
    let range_key = k("diameter_range_um");
    let diameter_range_m = diameter_range(c, &range_key, p.diameter_range_um)?;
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
        diameter_range_m,
    };
    let model = spec
        .model(liquid.density_kg_m3)
        .ok_or_else(|| c.invalid(&range_key, "holds none of the fitted spectrum"))?;
    // Every point has the same spectrum.
    let sampler = &model.points[0].diameter;
    check_held(c, &k("dv50_um"), sampler, Measure::Volume, &range_key, diameter_range_m)?;
    Ok(model)
}
