//! Scenes: the plain typed description of a run, read and validated once from a scene file.
//!
//! Only this module knows the scene and nozzle file formats; everything downstream works on
//! [`Scene`], whose values are already checked (finite, in range, inside the domain).

mod canopy_file;
mod error;
mod nozzle_file;
mod obj_file;
mod scene_file;
mod survey;

pub use error::SceneError;
pub use nozzle_file::{
    AngleFile, DiameterFile, FootprintFile, Header, MeasureFile, NozzleFile, PointFile, SpeedFile,
    read_nozzle_file, write_nozzle_file,
};
pub use obj_file::{ObjOptions, UpAxis, read_obj};
pub use scene_file::read_scene;
pub use survey::{CanopySurvey, Survey, survey};

use crate::Vec3;
use crate::geometry::{Aabb, Target};
use crate::nozzle::Nozzle;
use crate::output::ScaleKind;
use crate::physics::{Air, Effects, Liquid};
use crate::spray::Accuracy;
use std::ops::RangeInclusive;
use std::path::PathBuf;

/// A validated scene.
#[derive(Clone, Debug)]
pub struct Scene {
    pub name: String,
    pub seed: u64,
    pub droplets: usize,
    /// Droplets are created uniformly over [0, spray_time_s].
    pub spray_time_s: f64,
    /// Droplets still in the air then are booked as airborne.
    pub end_time_s: f64,
    pub air: Air,
    pub wind_m_s: Vec3,
    pub liquid: Liquid,
    pub effects: Effects,
    pub accuracy: Accuracy,
    pub domain: Aabb,
    /// Height of the ground plane, if the scene has one; without it droplets leave through the
    /// domain's floor.
    pub ground_z_m: Option<f64>,
    pub nozzles: Vec<Nozzle>,
    pub targets: Vec<Target>,
    pub transverse: Option<Transverse>,
    /// Stain diameter over droplet diameter, for leaf coverage.
    pub spread_factor: f64,
    /// How the top view of a canopy's deposit maps values to colours.
    pub top_view_scale: ScaleKind,
    /// Every file the scene was read from: the scene file, nozzle files and OBJ models.
    pub inputs: Vec<PathBuf>,
}

/// Where and how finely the transverse distribution is collected, as on a patternator.
#[derive(Clone, Debug, PartialEq)]
pub struct Transverse {
    /// Index into [`Scene::targets`] of the plate that collects.
    pub target: usize,
    /// That plate's centre and size, m ([along X, along Y]).
    pub center: Vec3,
    pub size_m: [f64; 2],
    pub gutter_width_m: f64,
}

impl Scene {
    /// The droplet counts a scene of `nozzles` nozzles can run: at least one per nozzle, and
    /// no more than droplet indices (and random streams) can tell apart.
    pub fn droplet_range(nozzles: usize) -> RangeInclusive<usize> {
        nozzles.max(1)..=u32::MAX as usize
    }

    /// The ground's height for the geometry: -inf when there is no ground.
    pub fn ground_z_m(&self) -> f64 {
        self.ground_z_m.unwrap_or(f64::NEG_INFINITY)
    }
}
