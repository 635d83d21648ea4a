//! What users read: the README's quick start, the scene reference and every figure a run
//! writes, held to what they promise. One test binary for the three, as linking each costs
//! seconds of the suite's build.

#[path = "../common/mod.rs"]
mod common;

mod figures;
mod quick_start;
mod scene_reference;
