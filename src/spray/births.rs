//! Births: how many droplets each nozzle emits, what volume each stands for, and droplet i
//! itself, drawn from its own random stream whenever it is asked for, so that no list of
//! droplets is ever held. A nozzle a body carries gives birth where the body has it at the
//! droplet's birth time, its fan turned with the body, and the droplet inherits the
//! nozzle's velocity.

use super::{Birth, Volume};
use crate::geometry::{Track, World};
use crate::nozzle::{Draw, Sampling, VolumeQuantiles};
use crate::physics::sphere_volume_m3;
use crate::physics::{Droplet, State, Stream};
use crate::scene::Scene;
use rand::RngExt;
use rayon::prelude::*;

/// The nozzles' shares of a scene's droplets and the liquid volume they stand for.
pub(crate) struct Births<'s> {
    draws: Draws<'s>,
    /// The track of the body that carries each nozzle, if one does.
    carriers: Vec<Option<&'s Track>>,
    /// Represented volume per simulated volume, per nozzle.
    weights: Vec<f64>,
}

/// Which nozzle gives birth to each droplet, when, and from which random stream its draw
/// comes: what the births and the first pass over them share.
struct Draws<'s> {
    scene: &'s Scene,
    /// Index of each nozzle's first droplet.
    starts: Vec<usize>,
    counts: Vec<usize>,
    /// Each nozzle's quantiles drawn by volume, when the scene draws so.
    by_volume: Vec<&'s VolumeQuantiles>,
    /// The key the scene's seed expands to, which every droplet's stream shares: expanded
    /// once, not once a droplet.
    key: [u32; 8],
}

/// Droplets drawn at once while summing the simulated volumes: bounds that pass's memory.
const SUM_BLOCK: usize = 1 << 16;

/// The volume a run's simulated droplets hold, nozzle by nozzle, m3: each droplet's own
/// volume times its importance, summed in droplet order. It sets the volume every droplet
/// stands for, so it needs every droplet's diameter before the first flies: a pass over
/// the whole run, which [`SimulatedVolumes::of`] makes once for all the shards of a run.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SimulatedVolumes {
    pub per_nozzle_m3: Vec<f64>,
}

impl SimulatedVolumes {
    /// Draws the diameter of every droplet of `scene`, blocks of them in parallel, and sums
    /// their volumes in droplet order, so that the sums do not depend on the thread count.
    pub fn of(scene: &Scene) -> Self {
        Self::watched(scene, &())
    }

    /// [`SimulatedVolumes::of`], drawn until `watch` stops it: the sums are then partial,
    /// for the caller to drop (a run of millions of droplets weighs them for seconds).
    pub fn watched(scene: &Scene, watch: &dyn super::Watch) -> Self {
        let draws = Draws::new(scene);
        let mut per_nozzle_m3 = vec![0.0; draws.counts.len()];
        for first in (0..scene.droplets).step_by(SUM_BLOCK) {
            if watch.stopped() {
                break;
            }
            let last = (first + SUM_BLOCK).min(scene.droplets);
            let drawn: Vec<(usize, (f64, f64))> = (first..last)
                .into_par_iter()
                .map(|i| {
                    let (n, _, mut rng) = draws.stream(i);
                    (n, scene.nozzles[n].sample_diameter(&mut rng, draws.draw(n)))
                })
                .collect();
            for (n, (d, importance)) in drawn {
                per_nozzle_m3[n] += sphere_volume_m3(d) * importance;
            }
        }
        Self { per_nozzle_m3 }
    }

    /// Whether these could be the sums of `scene`'s droplets: one positive finite sum per
    /// nozzle. What identifies the run they came from is the caller's to check.
    pub fn fit(&self, scene: &Scene) -> bool {
        self.per_nozzle_m3.len() == scene.nozzles.len()
            && self.per_nozzle_m3.iter().all(|v| v.is_finite() && *v > 0.0)
    }
}

impl<'s> Births<'s> {
    /// Counts per nozzle follow the flow; each nozzle's weight makes its droplets carry its
    /// flow over the spray time exactly, given the run's simulated volumes (which
    /// [`SimulatedVolumes::fit`] the scene).
    pub fn new(scene: &'s Scene, world: &'s World, simulated: &SimulatedVolumes) -> Self {
        assert!(simulated.fit(scene), "simulated volumes of another scene");
        let carriers = scene.nozzle_bodies.iter().map(|b| b.map(|b| world.track(b))).collect();
        let weights = (scene.nozzles.iter().zip(&scene.spray_windows_s))
            .zip(&simulated.per_nozzle_m3)
            .map(|((n, [t0, t1]), v)| n.flow_rate_m3_s * (t1 - t0) / v)
            .collect();
        Self { draws: Draws::new(scene), carriers, weights }
    }

    pub fn len(&self) -> usize {
        self.draws.scene.droplets
    }

    /// Droplet `i` as born, and in flight from there, with its stream.
    pub fn birth(&self, i: usize) -> (Birth, Droplet) {
        let (n, time_s, Drawn { position, velocity, diameter_m, importance, rng }) = self.born(i);
        let own_m3 = sphere_volume_m3(diameter_m);
        let nonvolatile_kg = self.draws.scene.liquid.nonvolatile_kg_m3 * own_m3;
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

    /// Droplet `i`'s nozzle, creation time and local draw.
    fn born(&self, i: usize) -> (usize, f64, Drawn) {
        let d = &self.draws;
        let (n, time_s, mut rng) = d.stream(i);
        let (b, importance) = d.scene.nozzles[n].sample_by(&mut rng, d.draw(n));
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

impl<'s> Draws<'s> {
    fn new(scene: &'s Scene) -> Self {
        let counts = droplets_per_nozzle(scene);
        let starts = counts.iter().scan(0, |s, &c| Some(std::mem::replace(s, *s + c))).collect();
        let by_volume = match scene.sampling {
            Sampling::Number => Vec::new(),
            Sampling::Volume => scene.nozzles.iter().map(|n| n.model.volume_quantiles()).collect(),
        };
        let key = Stream::key_of(scene.seed);
        Self { scene, starts, counts, by_volume, key }
    }

    /// How nozzle `n`'s diameters are drawn.
    fn draw(&self, n: usize) -> Draw<'_> {
        self.by_volume.get(n).map_or(Draw::ByNumber, |&q| Draw::ByVolume(q))
    }

    /// Droplet `i`'s nozzle, creation time, and its stream positioned after the time's draw.
    /// Droplet i uses its own random stream (the scene's seed, stream i), so births do not
    /// depend on how work is split.
    fn stream(&self, i: usize) -> (usize, f64, Stream) {
        let n = self.starts.partition_point(|&s| s <= i) - 1;
        let mut rng = Stream::new(self.key, i as u64);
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
    rng: Stream,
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
