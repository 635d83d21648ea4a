//! A run, in named stages: births (the nozzles' droplets, drawn on demand) -> flights (steps
//! of the composed terms) -> contact (the world) -> impact (the impact model) -> books (exact
//! accumulators of every reported figure) -> runoff (films a leaf cannot hold drip off).
//! Droplets stream through the threads in blocks; nothing per droplet is kept unless the
//! scene asks for it, so memory does not grow with the droplet count. The stepping core does
//! no I/O; progress is reported to, and a stop asked by, the caller's [`Watch`].

mod births;
mod books;
mod entrained;
mod flight;
mod impact;
mod runoff;

use births::Births;
pub use births::SimulatedVolumes;
pub use books::{
    ArrivalBook, BookLayout, Books, DepositionBook, DepositionLayout, DriftBook, DriftLayout,
    Droplets, Exact, Flown, GroundBook, Histogram, IMPACT_SAMPLES, ImpactBook, ImpactSample,
    OrganBook, Rebounds, RegimeKind, RunoffBook, SpectrumBook, SpectrumClass, StainArea, Tally,
    TransverseBook, TriangleDeposit, Unit, Volume, VolumeSquared, Work,
};
pub use flight::{Course, Flight, Hit, Ledger, Step};
pub use impact::{
    BounceCurve, EverythingStays, Impact, ImpactModel, ImpactOutcome, RegimeLines,
    SticksBelowSpeed, SurfaceImpacts, impact_model,
};
pub use runoff::FilmCapacity;

use crate::Vec3;
use crate::build;
use crate::geometry::{CurtainCrossing, World};
use crate::physics::{
    DormandPrince, Droplet, ExplicitEuler, Exponential, Integrator, Motion, Rk4, State, Stepper,
    Stream, Term, Terms, Wind, WindField, WithTerms, sphere_volume_m3,
};
use crate::scene::{Accuracy, Scene};
use rand::SeedableRng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::sync::Mutex;

/// A droplet as born, in world coordinates, with the liquid volume it stands for.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Birth {
    /// The droplet's number in the run: its random stream.
    pub index: u32,
    pub nozzle: u32,
    pub time_s: f64,
    #[serde(with = "crate::vec3_serde")]
    pub position: Vec3,
    #[serde(with = "crate::vec3_serde")]
    pub velocity: Vec3,
    pub diameter_m: f64,
    /// Of the droplet itself (not of the volume it stands for), kg.
    pub nonvolatile_kg: f64,
    /// The physical volume this simulated droplet represents: its own volume times its
    /// nozzle's statistical weight (flow rate x spray time / simulated volume).
    pub volume: Volume,
}

/// What a simulated droplet carries in flight: the dose it stands for. A droplet is one
/// parcel from its birth; a splash splits it into the part that stays and its daughters,
/// each a parcel of its own.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Parcel {
    /// The liquid as sprayed that it stands for.
    pub dose: Volume,
    /// The diameter the droplet would have if it still held all of that liquid: its
    /// liquid is `dose` times (diameter / dose_diameter_m)^3.
    pub dose_diameter_m: f64,
    /// How many real droplets it stands for, each doing what it does.
    pub real_droplets: f64,
    /// Surfaces met so far, by it and the parcels it came from.
    pub impacts: u32,
}

impl Parcel {
    pub fn of(birth: &Birth) -> Self {
        Self {
            dose: birth.volume,
            dose_diameter_m: birth.diameter_m,
            real_droplets: birth.volume.m3() / sphere_volume_m3(birth.diameter_m),
            impacts: 0,
        }
    }

    /// The dose split exactly: the share `retained`, and the rest in `n` equal parts.
    pub fn split(&self, retained: f64, n: u32) -> (Volume, impl Iterator<Item = Volume> + use<>) {
        let kept = Volume::from_m3(self.dose.m3() * retained).min(self.dose);
        (kept, self.dose.saturating_sub(kept).parts(n))
    }

    /// A piece holding `dose`, the share `share` of this parcel's liquid.
    pub fn piece(&self, dose: Volume, share: f64) -> Self {
        Self { dose, dose_diameter_m: self.dose_diameter_m * share.cbrt(), ..*self }
    }
}

/// Where a parcel ended (a droplet, or a piece of a splash). Every parcel has exactly one.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Fate {
    Deposited {
        target: u32,
        triangle: u32,
        backface: bool,
    },
    Ground,
    LeftDomain,
    /// Still in the air at the end time (or stopped at the step limit).
    Airborne,
    /// Evaporated to nothing in the air (a liquid without residue).
    Evaporated,
}

impl Fate {
    /// The fate as droplets.csv and `trace` name it.
    pub fn name(&self) -> &'static str {
        match self {
            Fate::Deposited { .. } => "deposited",
            Fate::Ground => "ground",
            Fate::LeftDomain => "left_domain",
            Fate::Airborne => "airborne",
            Fate::Evaporated => "evaporated",
        }
    }
}

/// A droplet's fate with when and where it met it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Outcome {
    pub fate: Fate,
    pub time_s: f64,
    #[serde(with = "crate::vec3_serde")]
    pub position: Vec3,
    /// The droplet's diameter then.
    pub diameter_m: f64,
    pub steps: u32,
    pub rejected_steps: u32,
    /// Stopped before the end time: at the step limit, or because the scheme diverged.
    pub stopped: bool,
    /// Stopped because an explicit scheme blew up.
    pub diverged: bool,
}

/// Droplets flown between two progress reports.
const BLOCK: usize = 512;

/// What a run tells its caller as it flies, and asks of it: a progress bar hears of every
/// block of droplets flown; a notebook's Ctrl-C stops the run before its next blocks. A
/// closure `|n: usize| ...` is a watch that never stops; `&()` watches nothing.
pub trait Watch: Sync {
    /// `droplets` more droplets have flown.
    fn flown(&self, droplets: usize);
    /// Whether to fly no more blocks. Once it says so it must keep saying so: books flown
    /// under a stopped watch are partial, and the caller that stopped them drops them.
    fn stopped(&self) -> bool {
        false
    }
}

impl<F: Fn(usize) + Sync> Watch for F {
    fn flown(&self, droplets: usize) {
        self(droplets)
    }
}

impl Watch for () {
    fn flown(&self, _: usize) {}
}

/// Runs a scene in its world (built once by the caller, [`build::world`]). `watch` hears
/// of the droplets finished since its last call, and may stop the run. The books depend only
/// on the scene (and its seed), not on the thread count.
pub fn simulate(scene: &Scene, world: &World, watch: &dyn Watch) -> Books {
    simulate_weighed(scene, world, &SimulatedVolumes::of(scene), watch)
}

/// A scene's world, from its bodies' recorded `tracks`, built while its droplets are weighed
/// ([`SimulatedVolumes::of`]): the two need nothing of each other, so no thread waits for the build (on 2 threads it had
/// been a serial 0.09 s of the wheat canopy's 2 s). For [`simulate_weighed`].
/// `watch` may stop the weighing, whose sums are then partial: check it before flying.
pub fn world_and_weights(
    scene: &Scene,
    tracks: Vec<(String, crate::geometry::Track)>,
    watch: &dyn Watch,
) -> (World, SimulatedVolumes) {
    rayon::join(|| build::world_from(scene, tracks), || SimulatedVolumes::watched(scene, watch))
}

/// [`simulate`] with the run's simulated volumes already drawn.
pub fn simulate_weighed(
    scene: &Scene,
    world: &World,
    simulated: &SimulatedVolumes,
    watch: &dyn Watch,
) -> Books {
    settle(scene, world, fly(scene, world, Shard::WHOLE, simulated, watch))
}

/// A deterministic slice of a run's droplets, for a run spread over processes or machines:
/// block `b` of `BLOCK` droplets belongs to shard `b mod count`, so every shard meets
/// every nozzle and every part of the spray time. Droplet `i` flies the same in any shard
/// (its own random stream), and the books are exact, so the shards' books add up to the
/// whole run's to the bit.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    index: u32,
    count: u32,
}

impl Shard {
    /// The whole run.
    pub const WHOLE: Shard = Shard { index: 0, count: 1 };

    /// Shard `index` of `count` (from 0), if there is such a shard.
    pub fn new(index: u32, count: u32) -> Option<Self> {
        (index < count).then_some(Self { index, count })
    }

    pub fn index(&self) -> u32 {
        self.index
    }

    pub fn count(&self) -> u32 {
        self.count
    }

    /// The blocks of a run of `droplets` droplets that this shard flies.
    fn blocks(&self, droplets: usize) -> impl Iterator<Item = std::ops::Range<usize>> + use<> {
        let (index, count) = (self.index as usize, self.count as usize);
        (index..droplets.div_ceil(BLOCK))
            .step_by(count)
            .map(move |b| b * BLOCK..((b + 1) * BLOCK).min(droplets))
    }

    /// How many of a run's `droplets` this shard flies.
    pub fn droplets(&self, droplets: usize) -> usize {
        self.blocks(droplets).map(|b| b.len()).sum()
    }
}

/// Flies a shard's droplets: the books of their flights, before anything that happens
/// once they have all landed ([`settle`]). `simulated` are the whole run's simulated
/// volumes ([`SimulatedVolumes::of`] the scene, which every shard may compute, or read
/// from one computation for all).
pub fn fly(
    scene: &Scene,
    world: &World,
    shard: Shard,
    simulated: &SimulatedVolumes,
    watch: &dyn Watch,
) -> Books {
    let births = Births::new(scene, world, simulated);
    let all = FlyAll { scene, world, births: &births, shard, watch };
    let accuracy = &scene.accuracy;
    let model = impact_model(scene, world);
    let impacts: &dyn ImpactModel = model.as_ref();
    let jets = entrained::Jets::of(scene, world);
    let compose =
        Compose { wind: scene.wind, jets: jets.as_ref(), world, accuracy, impacts, job: all };
    build::terms(scene).compose(compose)
}

/// What happens once every droplet has landed, on the books of all of them: films beyond
/// what a surface holds run off.
pub fn settle(scene: &Scene, world: &World, mut books: Books) -> Books {
    if let Some(holding) = FilmCapacity::of(scene, world) {
        runoff::run_off(&mut books, world, &holding, scene.end_time_s);
    }
    books
}

/// Flies one droplet with the given terms, wind and integrator, as `simulate` would; its
/// random stream is stream `birth.index` of `seed`.
pub fn fly_one(
    terms: &Terms,
    wind: impl Into<WindField>,
    world: &World,
    accuracy: &Accuracy,
    (birth, seed): (&Birth, u64),
    end_time_s: f64,
) -> Outcome {
    terms.compose(one_flight(wind.into(), world, accuracy, (birth, seed), end_time_s))
}

/// As [`fly_one`], with terms the caller composed: a [`Term`] the library does not have (a
/// force of one's own, `(scene_terms, MyForce)`) flies through the same loop as a scene's
/// (tests/suite/seams.rs flies a lift of half of gravity).
pub fn fly_one_with<F: Term>(
    terms: F,
    wind: impl Into<WindField>,
    world: &World,
    accuracy: &Accuracy,
    (birth, seed): (&Birth, u64),
    end_time_s: f64,
) -> Outcome {
    one_flight(wind.into(), world, accuracy, (birth, seed), end_time_s).with(terms)
}

/// The flight of the droplet of `birth`, with stream `birth.index` of `seed`, ready for its
/// terms.
fn one_flight<'a>(
    wind: WindField,
    world: &'a World,
    accuracy: &'a Accuracy,
    (birth, seed): (&'a Birth, u64),
    end_time_s: f64,
) -> Compose<'a, One<'a>> {
    let mut rng = Stream::seed_from_u64(seed);
    rng.restart(birth.index as u64);
    let state = State { position: birth.position, velocity: birth.velocity };
    let droplet = Droplet::new(state, birth.diameter_m, birth.nonvolatile_kg, rng);
    let job = One { birth, droplet, end_time_s };
    Compose { wind, jets: None, world, accuracy, impacts: &EverythingStays, job }
}

/// One droplet's flight, as [`fly_one`] flies it.
struct One<'a> {
    birth: &'a Birth,
    droplet: Droplet,
    end_time_s: f64,
}

impl Flights for One<'_> {
    type Output = Outcome;
    fn end_time_s(&self) -> f64 {
        self.end_time_s
    }
    fn fly<F: Term, W: Wind, S: Stepper>(self, course: Course<'_, F, W, S>) -> Outcome {
        course.fly(self.birth, self.droplet)
    }
}

/// What to do once the flight loop is composed: fly one droplet, or a whole run.
trait Flights {
    type Output;
    fn end_time_s(&self) -> f64;
    fn fly<F: Term, W: Wind, S: Stepper>(self, course: Course<'_, F, W, S>) -> Self::Output;
}

/// Composes the course of `job`'s flights: the terms (as [`WithTerms`]), then the wind
/// field and the integrator's stepper. The exponential scheme, which every scene flies by
/// default, gets a flight loop compiled for each combination; the schemes that are there to
/// show what accuracy costs see the wind through one match per evaluation ([`AnyWind`]), a
/// quarter of the loops to compile.
struct Compose<'a, J> {
    wind: WindField,
    /// The fans' jets, when the scene names `entrained_air`.
    jets: Option<&'a entrained::Jets<'a>>,
    world: &'a World,
    accuracy: &'a Accuracy,
    impacts: &'a dyn ImpactModel,
    job: J,
}

impl<J: Flights> WithTerms for Compose<'_, J> {
    type Output = J::Output;
    fn with<F: Term>(self, terms: F) -> J::Output {
        use entrained::Entrained;
        let any = AnyWind { wind: self.wind, jets: self.jets };
        match self.accuracy.integrator {
            Integrator::Exponential => match (self.wind, self.jets) {
                (WindField::Uniform(wind), None) => {
                    self.course(&Motion { terms, wind }, Exponential)
                }
                (WindField::LogProfile(wind), None) => {
                    self.course(&Motion { terms, wind }, Exponential)
                }
                (WindField::Uniform(wind), Some(jets)) => {
                    self.course(&Motion { terms, wind: Entrained { wind, jets } }, Exponential)
                }
                (WindField::LogProfile(wind), Some(jets)) => {
                    self.course(&Motion { terms, wind: Entrained { wind, jets } }, Exponential)
                }
            },
            Integrator::Euler => self.course(&Motion { terms, wind: any }, ExplicitEuler),
            Integrator::Rk4 => self.course(&Motion { terms, wind: any }, Rk4),
            Integrator::Dopri5 => self.course(&Motion { terms, wind: any }, DormandPrince),
        }
    }
}

impl<J: Flights> Compose<'_, J> {
    fn course<F: Term, W: Wind, S: Stepper>(self, motion: &Motion<F, W>, stepper: S) -> J::Output {
        let end_time_s = self.job.end_time_s();
        self.job.fly(Course {
            motion,
            stepper,
            world: self.world,
            accuracy: self.accuracy,
            impacts: self.impacts,
            end_time_s,
        })
    }
}

/// A scene's wind and its fans' jets as one type, chosen at each evaluation.
#[derive(Clone, Copy)]
struct AnyWind<'a> {
    wind: WindField,
    jets: Option<&'a entrained::Jets<'a>>,
}

impl Wind for AnyWind<'_> {
    #[inline]
    fn velocity_at(&self, position: Vec3, time_s: f64) -> Vec3 {
        let ambient = match self.wind {
            WindField::Uniform(w) => w.velocity_at(position, time_s),
            WindField::LogProfile(w) => w.velocity_at(position, time_s),
        };
        match self.jets {
            Some(jets) => ambient + jets.velocity_at(position, time_s, ambient),
            None => ambient,
        }
    }
}

/// A run's flights.
struct FlyAll<'a> {
    scene: &'a Scene,
    world: &'a World,
    births: &'a Births<'a>,
    shard: Shard,
    watch: &'a dyn Watch,
}

impl Flights for FlyAll<'_> {
    type Output = Books;

    fn end_time_s(&self) -> f64 {
        self.scene.end_time_s
    }

    fn fly<F: Term, W: Wind, S: Stepper>(self, course: Course<'_, F, W, S>) -> Books {
        let fly_block = |books: &mut Books, droplets: std::ops::Range<usize>| {
            let mut ledger = Booking { books, world: self.world };
            course.fly_all(&mut droplets.map(|i| self.births.birth(i)), &mut ledger);
        };
        let blocks: Vec<_> = self.shard.blocks(self.births.len()).collect();
        in_blocks(&BookLayout::of(self.scene, self.world), &blocks, &fly_block, self.watch)
            .in_droplet_order()
    }
}

/// Droplets' flights told to the books.
struct Booking<'b> {
    books: &'b mut Books,
    world: &'b World,
}

impl Ledger for Booking<'_> {
    fn birth(&mut self, birth: &Birth) {
        self.books.record_birth(birth);
    }

    fn impact(
        &mut self,
        birth: &Birth,
        _: &Parcel,
        impact: &Impact,
        outcome: &ImpactOutcome,
        thrown: Volume,
    ) {
        self.books.record_impact(birth, impact, outcome, thrown);
    }

    fn end(
        &mut self,
        birth: &Birth,
        parcel: &Parcel,
        outcome: &Outcome,
        crossings: &mut Vec<CurtainCrossing>,
    ) {
        self.books.record_end(birth, parcel, outcome, self.world);
        if !crossings.is_empty() {
            self.books.record_crossings(parcel.dose, crossings);
        }
    }
}

/// Blocks of droplets are flown in parallel, each into a book taken from a pool (one per
/// busy thread: a book holds every triangle). The books are exact, so how the blocks fall
/// on the books does not change their sum. Not generic: the thread pool's machinery is
/// compiled once, not once for every composed flight loop.
fn in_blocks(
    layout: &BookLayout,
    blocks: &[std::ops::Range<usize>],
    fly_block: &(dyn Fn(&mut Books, std::ops::Range<usize>) + Sync),
    watch: &dyn Watch,
) -> Books {
    let pool: Mutex<Vec<Books>> = Mutex::new(Vec::new());
    blocks.par_iter().for_each(|block| {
        if watch.stopped() {
            return;
        }
        let taken = pool.lock().expect("no flight panics").pop();
        let mut book = taken.unwrap_or_else(|| Books::new(layout));
        let n = block.len();
        fly_block(&mut book, block.clone());
        pool.lock().expect("no flight panics").push(book);
        watch.flown(n);
    });
    let books = pool.into_inner().expect("no flight panics");
    books.into_iter().reduce(Books::merge).unwrap_or_else(|| Books::new(layout))
}
