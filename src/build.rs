//! What a run builds from its scene's description before droplets fly: the world (the
//! targets' meshes and BVHs moved along their bodies' tracks, the ground, the domain, its
//! periodic tiling and a field's masts), the terms its effects name, and the surface each
//! organ and target meets droplets with.

use crate::geometry::{Curtains, Track, World};
use crate::physics::Terms;
use crate::scene::Scene;

/// The scene's world, its bodies moved over the run first (rapier steps the dynamic ones).
/// The largest structure of a run: check [`crate::budget::Footprint`] first.
pub fn world(scene: &Scene) -> World {
    world_from(scene, scene.motion().tracks(scene.end_time_s()))
}

/// [`world`] with the bodies' tracks already recorded (`motion().tracks`), as a command that
/// checked them before it claimed its outputs has them.
pub fn world_from(scene: &Scene, tracks: Vec<(String, Track)>) -> World {
    let world = World::with_bodies(scene.targets(), tracks, scene.ground_z_m(), scene.domain());
    let world = if scene.periodic_sides() { world.with_periodic_sides() } else { world };
    match scene.field() {
        Some(f) if !f.masts_m.is_empty() => world.with_curtains(Curtains::new(
            f.curtain_planes(),
            scene.ground_z_m(),
            f.mast_band_m,
            f.mast_bands,
        )),
        _ => world,
    }
}

/// The terms the scene's effects name.
pub fn terms(scene: &Scene) -> Terms {
    Terms {
        turbulence: scene.turbulence().copied(),
        evaporation: scene.evaporation().copied(),
        ..Terms::of(scene.effects(), scene.air(), scene.liquid())
    }
}

/// The surface of every organ of `world`, and of every target (its own name's, for a target
/// without organs); `None` where none matches, which reading the scene refuses when impacts
/// are judged.
pub fn surfaces(scene: &Scene, world: &World) -> (Vec<Option<usize>>, Vec<Option<usize>>) {
    let impacts = scene.impacts();
    let organs = world.organs().iter().map(|o| impacts.surface_of(&o.organ.name));
    let targets = scene.targets().iter().map(|t| impacts.surface_of(&t.name));
    (organs.collect(), targets.collect())
}
