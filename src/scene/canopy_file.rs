//! Canopy targets of a scene file: plants placed one by one and in rows.
//!
//! ```toml
//! [[targets]]
//! kind = "canopy"
//! name = "wheat"
//!
//! [[targets.plants]]                    # a single plant
//! model = "../assets/plants/wheat-bbch30.obj"
//! position_m = [0.0, 0.0, 0.0]          # where the model's origin goes
//! yaw_deg = 30.0                        # turn about the vertical
//! scale = 1.0
//!
//! [[targets.rows]]                      # rows of plants
//! model = "../assets/plants/wheat-bbch30.obj"
//! origin_m = [-0.5, -0.25, 0.0]         # first plant of the first row
//! row_direction_deg = 0.0               # rows run along +X; the next row is to the left
//! rows = 5
//! row_spacing_m = 0.125
//! plants_per_row = 20
//! plant_spacing_m = 0.05
//! random_yaw = true                     # each plant turned at random about the vertical
//! jitter_m = 0.01                       # and moved at random by up to this, along and across
//! seed = 1
//! ```
//!
//! Either entry takes the model's reading options: `up_axis` ("z" or "y"), `unit_m`
//! (metres per file unit) and `split_components`.

use super::SceneError;
use super::error::Check;
use super::obj_file::{ObjOptions, UpAxis, read_obj};
use crate::Vec3;
use crate::geometry::{PlantModel, Surface};
use parry3d_f64::glamx::DMat3;
use rand::{RngExt, SeedableRng};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// How a model file is read; the same keys in single plants and rows (serde's `flatten`
/// would share them but cannot reject unknown keys).
struct ModelKeys<'a> {
    model: &'a str,
    up_axis: UpAxis,
    unit_m: f64,
    split_components: bool,
}

fn default_up() -> UpAxis {
    UpAxis::Z
}
fn default_unit() -> f64 {
    1.0
}
fn default_scale() -> f64 {
    1.0
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct PlantEntry {
    name: Option<String>,
    model: String,
    #[serde(default = "default_up")]
    up_axis: UpAxis,
    #[serde(default = "default_unit")]
    unit_m: f64,
    #[serde(default)]
    split_components: bool,
    position_m: [f64; 3],
    #[serde(default)]
    yaw_deg: f64,
    #[serde(default = "default_scale")]
    scale: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RowEntry {
    model: String,
    #[serde(default = "default_up")]
    up_axis: UpAxis,
    #[serde(default = "default_unit")]
    unit_m: f64,
    #[serde(default)]
    split_components: bool,
    origin_m: [f64; 3],
    #[serde(default)]
    row_direction_deg: f64,
    rows: usize,
    row_spacing_m: f64,
    plants_per_row: usize,
    plant_spacing_m: f64,
    #[serde(default)]
    random_yaw: bool,
    #[serde(default)]
    jitter_m: f64,
    #[serde(default)]
    seed: u64,
    #[serde(default = "default_scale")]
    scale: f64,
}

/// More plants than this in one canopy is almost surely a typo.
const MAX_PLANTS: usize = 1_000_000;

/// Models read once per (file, options).
struct Models<'a> {
    c: &'a Check<'a>,
    loaded: Vec<(PathBuf, ObjOptions, PlantModel)>,
}

impl Models<'_> {
    fn get(&mut self, key: &str, m: ModelKeys) -> Result<usize, SceneError> {
        let unit_m = self.c.positive(&format!("{key}.unit_m"), m.unit_m)?;
        let options = ObjOptions { unit_m, up: m.up_axis, split_components: m.split_components };
        let base = self.c.path.parent().unwrap_or(Path::new("."));
        let path = base.join(m.model);
        if let Some(i) = self.loaded.iter().position(|(p, o, _)| *p == path && *o == options) {
            return Ok(i);
        }
        let model = read_obj(&path, options).map_err(|e| SceneError::InFile {
            scene: self.c.path.into(),
            key: format!("{key}.model"),
            source: Box::new(e),
        })?;
        self.loaded.push((path, options, model));
        Ok(self.loaded.len() - 1)
    }
}

/// Reads the plants of a canopy and places them into one surface.
pub(super) fn canopy(
    c: &Check,
    key: &str,
    plants: &[PlantEntry],
    rows: &[RowEntry],
) -> Result<Surface, SceneError> {
    if plants.is_empty() && rows.is_empty() {
        return Err(
            c.invalid(key.trim_end_matches('.'), "needs [[targets.plants]] or [[targets.rows]]")
        );
    }
    let mut models = Models { c, loaded: Vec::new() };
    let mut surface = Surface::default();
    for (i, p) in plants.iter().enumerate() {
        let k = format!("{key}plants[{i}]");
        let keys = ModelKeys {
            model: &p.model,
            up_axis: p.up_axis,
            unit_m: p.unit_m,
            split_components: p.split_components,
        };
        let model = models.get(&k, keys)?;
        let position = c.point(&format!("{k}.position_m"), p.position_m)?;
        let yaw = c.finite(&format!("{k}.yaw_deg"), p.yaw_deg)?.to_radians();
        let scale = c.positive(&format!("{k}.scale"), p.scale)?;
        let name = p.name.clone().unwrap_or_else(|| format!("plant{i}"));
        place(&mut surface, &name, &models.loaded[model].2, position, yaw, scale);
    }
    for (i, r) in rows.iter().enumerate() {
        let k = format!("{key}rows[{i}]");
        let keys = ModelKeys {
            model: &r.model,
            up_axis: r.up_axis,
            unit_m: r.unit_m,
            split_components: r.split_components,
        };
        let model = models.get(&k, keys)?;
        let origin = c.point(&format!("{k}.origin_m"), r.origin_m)?;
        let direction =
            c.finite(&format!("{k}.row_direction_deg"), r.row_direction_deg)?.to_radians();
        let row_spacing = c.positive(&format!("{k}.row_spacing_m"), r.row_spacing_m)?;
        let plant_spacing = c.positive(&format!("{k}.plant_spacing_m"), r.plant_spacing_m)?;
        let jitter = c.non_negative(&format!("{k}.jitter_m"), r.jitter_m)?;
        let scale = c.positive(&format!("{k}.scale"), r.scale)?;
        if r.rows == 0
            || r.plants_per_row == 0
            || r.rows.saturating_mul(r.plants_per_row) > MAX_PLANTS
        {
            return Err(c.invalid(
                format!("{k}.rows"),
                format!("rows x plants_per_row must lie in [1, {MAX_PLANTS}]"),
            ));
        }
        let along = Vec3::new(direction.cos(), direction.sin(), 0.0);
        let across = Vec3::new(-direction.sin(), direction.cos(), 0.0);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(r.seed);
        for row in 0..r.rows {
            for plant in 0..r.plants_per_row {
                let mut spread = |amount: f64| amount * (2.0 * rng.random::<f64>() - 1.0);
                let (da, dc) = (spread(jitter), spread(jitter));
                let yaw = if r.random_yaw {
                    std::f64::consts::TAU * rng.random::<f64>()
                } else {
                    direction
                };
                let position = origin
                    + along * (plant as f64 * plant_spacing + da)
                    + across * (row as f64 * row_spacing + dc);
                let name = format!("row{}.plant{}", row + 1, plant + 1);
                place(&mut surface, &name, &models.loaded[model].2, position, yaw, scale);
            }
        }
    }
    surface.degenerate_triangles = models.loaded.iter().map(|m| m.2.degenerate_triangles).sum();
    Ok(surface)
}

/// Adds every organ of `model`, scaled, turned by `yaw` about the vertical and moved to
/// `position`.
fn place(
    surface: &mut Surface,
    plant: &str,
    model: &PlantModel,
    position: Vec3,
    yaw: f64,
    scale: f64,
) {
    let turn = DMat3::from_rotation_z(yaw);
    for organ in &model.organs {
        surface.push_organ(plant, &organ.name, &organ.vertices, &organ.triangles, |v| {
            position + turn * (scale * v)
        });
    }
}
