//! dropcast: a simulator of crop-protection spraying.
//!
//! Droplets born from a nozzle model fly under drag, wind and gravity through a BVH of target
//! meshes; on impact a droplet's volume becomes equivalent film thickness on the triangle it
//! hit. ARCHITECTURE.md gives the bird's-eye view; the modules, in the order data flows:
//!
//! - [`scene`]: scene and nozzle files, parsed and validated once into plain typed structs;
//! - [`nozzle`]: the generic nozzle model that gives birth to droplets;
//! - [`physics`]: air, drag law and the droplet's equation of motion with its integrator;
//! - [`bodies`]: rigid bodies that carry nozzles and targets, moved (by rapier, for dynamic
//!   ones) over the whole run before the droplets fly;
//! - [`geometry`]: targets as triangle meshes with their BVHs, fixed or carried along
//!   bodies' tracks, ground and domain bounds;
//! - [`spray`]: a run: births, flights, fates, and the deposit books;
//! - [`crops`]: plants built from architecture tables, wheat and sugar beet by default
//!   (`dropcast plant`);
//! - [`fit`]: nozzle models fitted from droplet measurements (`dropcast nozzle fit`);
//! - [`report`]: the figures users read off a run (fates, spectra, transverse distribution);
//! - [`run`]: a scene flown and reported, with its reference nozzle's drift where it names one;
//! - [`study`]: what accuracy costs (`dropcast study accuracy`);
//! - [`output`]: writers for the report and the film meshes;
//! - [`input`]: reading the files a user names, bounded;
//! - [`budget`]: the memory a run will need, estimated before it starts.

pub mod bodies;
pub mod budget;
pub mod build;
pub mod check;
pub mod crops;
pub mod error;
pub mod fit;
pub mod geometry;
pub mod input;
pub mod nozzle;
pub mod output;
pub mod physics;
pub mod provenance;
pub mod report;
pub mod run;
pub mod scene;
pub mod shards;
pub mod spray;
pub mod study;
pub mod sweep;
pub mod trace;

/// The crate's vector type: parry 0.31 is built on glam, so we use its `DVec3` throughout.
pub use parry3d_f64::glamx::DVec3 as Vec3;

/// A [`Vec3`] in serde formats as its three components (parry's glam is built without
/// serde).
mod vec3_serde {
    use super::Vec3;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer>(v: &Vec3, s: S) -> Result<S::Ok, S::Error> {
        v.to_array().serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec3, D::Error> {
        <[f64; 3]>::deserialize(d).map(Vec3::from_array)
    }
}
