//! Births: how many droplets each nozzle emits, what volume each stands for, and droplet i
//! itself, drawn from its own random stream whenever it is asked for, so that no list of
//! droplets is ever held. A nozzle a body carries gives birth where the body has it at the
//! droplet's birth time, its fan turned with the body, and the droplet inherits the
//! nozzle's velocity.

use super::{Birth, Volume, sphere_volume_m3};
use crate::geometry::{Track, World};
use crate::nozzle::{Draw, Sampling, VolumeQuantiles};
use crate::physics::{Droplet, State};
use crate::scene::Scene;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

/// The nozzles' shares of a scene's droplets and the liquid volume they stand for.
pub(crate) struct Births<'s> {
    scene: &'s Scene,
    /// The track of the body that carries each nozzle, if one does.
    carriers: Vec<Option<&'s Track>>,
    /// Index of each nozzle's first droplet.
    starts: Vec<usize>,
    counts: Vec<usize>,
    /// Represented volume per simulated volume, per nozzle.
    weights: Vec<f64>,
    /// Each nozzle's quantiles drawn by volume, when the scene draws so.
    by_volume: Vec<VolumeQuantiles>,
}

/// Droplets drawn at once while summing the simulated volumes: bounds that pass's memory.
const SUM_BLOCK: usize = 1 << 16;

impl<'s> Births<'s> {
    /// Counts per nozzle follow the flow; each nozzle's weight makes its droplets carry its
    /// flow over the spray time exactly. The simulated volumes are summed in droplet order,
    /// block by block, so the weights do not depend on the thread count.
    pub fn new(scene: &'s Scene, world: &'s World) -> Self {
        let counts = droplets_per_nozzle(scene);
        let starts: Vec<usize> =
            counts.iter().scan(0, |s, &c| Some(std::mem::replace(s, *s + c))).collect();
        let carriers = scene.nozzle_bodies.iter().map(|b| b.map(|b| world.track(b))).collect();
        let by_volume = match scene.sampling {
            Sampling::Number => Vec::new(),
            Sampling::Volume => {
                scene.nozzles.iter().map(|n| VolumeQuantiles::new(&n.model)).collect()
            }
        };
        let mut births = Self { scene, carriers, starts, counts, weights: Vec::new(), by_volume };
        let mut simulated_m3 = vec![0.0; births.counts.len()];
        for first in (0..scene.droplets).step_by(SUM_BLOCK) {
            let last = (first + SUM_BLOCK).min(scene.droplets);
            let drawn: Vec<(usize, (f64, f64))> = (first..last)
                .into_par_iter()
                .map(|i| {
                    let (n, _, mut rng) = births.stream(i);
                    (n, scene.nozzles[n].sample_diameter(&mut rng, births.draw(n)))
                })
                .collect();
            for (n, (d, importance)) in drawn {
                simulated_m3[n] += sphere_volume_m3(d) * importance;
            }
        }
        births.weights = (scene.nozzles.iter().zip(&scene.spray_windows_s))
            .zip(&simulated_m3)
            .map(|((n, [t0, t1]), v)| n.flow_rate_m3_s * (t1 - t0) / v)
            .collect();
        births
    }

    pub fn len(&self) -> usize {
        self.scene.droplets
    }

    /// Droplet `i` as born, and in flight from there, with its stream.
    pub fn birth(&self, i: usize) -> (Birth, Droplet) {
        let (n, time_s, Drawn { position, velocity, diameter_m, importance, rng }) = self.born(i);
        let own_m3 = sphere_volume_m3(diameter_m);
        let nonvolatile_kg = self.scene.liquid.nonvolatile_kg_m3 * own_m3;
        let birth = Birth {
            index: i as u32,
            nozzle: n as u32,
            time_s,
            position,
            velocity,
            diameter_m,
            nonvolatile_kg,
            volume: Volume::from_m3(self.weights[n] * own_m3 * importance),
        };
        let droplet = Droplet::new(State { position, velocity }, diameter_m, nonvolatile_kg, rng);
        (birth, droplet)
    }

    /// How nozzle `n`'s diameters are drawn.
    fn draw(&self, n: usize) -> Draw<'_> {
        self.by_volume.get(n).map_or(Draw::ByNumber, Draw::ByVolume)
    }

    /// Droplet `i`'s nozzle, creation time and local draw.
    fn born(&self, i: usize) -> (usize, f64, Drawn) {
        let (n, time_s, mut rng) = self.stream(i);
        let (b, importance) = self.scene.nozzles[n].sample_by(&mut rng, self.draw(n));
        let (position, velocity) = match self.carriers[n] {
            None => (b.position, b.velocity),
            Some(track) => {
                let pose = track.pose_at(time_s);
                let carried = track.point_velocity(b.position, time_s);
                (pose.transform_point(b.position), pose.transform_vector(b.velocity) + carried)
            }
        };
        (n, time_s, Drawn { position, velocity, diameter_m: b.diameter_m, importance, rng })
    }
}

impl Births<'_> {
    /// Droplet `i`'s nozzle, creation time, and its stream positioned after the time's draw.
    /// Droplet i uses its own random stream (the scene's seed, stream i), so births do not
    /// depend on how work is split.
    fn stream(&self, i: usize) -> (usize, f64, ChaCha8Rng) {
        let n = self.starts.partition_point(|&s| s <= i) - 1;
        let mut rng = ChaCha8Rng::seed_from_u64(self.scene.seed);
        rng.set_stream(i as u64);
        // Creation times follow the flow: stratified uniform over the nozzle's spraying.
        let k = (i - self.starts[n]) as f64;
        let [t0, t1] = self.scene.spray_windows_s[n];
        let time_s = t0 + (t1 - t0) * (k + rng.random::<f64>()) / self.counts[n] as f64;
        (n, time_s, rng)
    }
}

/// A local birth with the stream it was drawn from, positioned after the draw.
struct Drawn {
    position: crate::Vec3,
    velocity: crate::Vec3,
    diameter_m: f64,
    /// How many droplets drawn by number it stands for.
    importance: f64,
    rng: ChaCha8Rng,
}

/// Droplet counts per nozzle in proportion to flow rate (largest remainders), so that every
/// simulated droplet stands for about the same liquid volume (every nozzle sprays for the
/// same time, if not over the same window); at least one per nozzle (a
/// scene holds at least as many droplets as nozzles), so that every nozzle's flow is emitted.
fn droplets_per_nozzle(scene: &Scene) -> Vec<usize> {
    debug_assert!(Scene::droplet_range(scene.nozzles.len()).contains(&scene.droplets));
    let total_flow: f64 = scene.nozzles.iter().map(|n| n.flow_rate_m3_s).sum();
    let exact: Vec<f64> = scene
        .nozzles
        .iter()
        .map(|n| scene.droplets as f64 * n.flow_rate_m3_s / total_flow)
        .collect();
    let mut counts: Vec<usize> = exact.iter().map(|e| e.floor() as usize).collect();
    let mut order: Vec<usize> = (0..counts.len()).collect();
    order.sort_by(|&a, &b| (exact[b] - exact[b].floor()).total_cmp(&(exact[a] - exact[a].floor())));
    let short = scene.droplets - counts.iter().sum::<usize>();
    order.iter().take(short).for_each(|&i| counts[i] += 1);
    // Terminates: there are at least as many droplets as nozzles, so while a nozzle has
    // none, another has two or more.
    while let Some(empty) = counts.iter().position(|&c| c == 0) {
        let largest = (0..counts.len()).max_by_key(|&i| counts[i]).expect("a scene has nozzles");
        counts[largest] -= 1;
        counts[empty] = 1;
    }
    counts
}
