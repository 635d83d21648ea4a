//! A run, in named stages: births (the nozzles' droplets, drawn on demand) -> flights (steps
//! of the composed terms) -> contact (the world) -> impact (the impact model) -> books (exact
//! accumulators of every reported figure). Droplets stream through the threads in blocks;
//! nothing per droplet is kept unless the scene asks for it, so memory does not grow with
//! the droplet count. The stepping core does no I/O; progress is reported through a callback.

mod births;
mod books;
mod flight;
mod impact;

use births::Births;
pub use books::{
    ArrivalBook, BookLayout, Books, DepositionBook, DepositionLayout, DriftBook, DriftLayout,
    Droplets, Exact, Flown, GroundBook, Histogram, OrganBook, SpectrumBook, SpectrumClass,
    StainArea, Tally, TransverseBook, TriangleDeposit, Unit, Volume, VolumeSquared, Work,
};
pub use flight::{Accuracy, Collision, Course, Flight, Step};
pub use impact::{EverythingStays, Impact, ImpactModel, ImpactOutcome};

use crate::Vec3;
use crate::geometry::World;
use crate::physics::{
    DormandPrince, Droplet, ExplicitEuler, Exponential, Integrator, Motion, Rk4, State, Stepper,
    Term, Terms, Wind, WindField, WithTerms,
};
use crate::scene::Scene;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use std::sync::Mutex;

/// A droplet as born, in world coordinates, with the liquid volume it stands for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Birth {
    /// The droplet's number in the run: its random stream.
    pub index: u32,
    pub nozzle: u32,
    pub time_s: f64,
    pub position: Vec3,
    pub velocity: Vec3,
    pub diameter_m: f64,
    /// Of the droplet itself (not of the volume it stands for), kg.
    pub nonvolatile_kg: f64,
    /// The physical volume this simulated droplet represents: its own volume times its
    /// nozzle's statistical weight (flow rate x spray time / simulated volume).
    pub volume: Volume,
}

/// Where a droplet ended. Every droplet has exactly one.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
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

/// A droplet's fate with when and where it met it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outcome {
    pub fate: Fate,
    pub time_s: f64,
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

/// Runs a scene in its world (built once by the caller, [`Scene::world`]). `progress` is
/// called with the number of droplets finished since its last call. The books depend only
/// on the scene (and its seed), not on the thread count.
pub fn simulate(scene: &Scene, world: &World, progress: &(dyn Fn(usize) + Sync)) -> Books {
    let births = Births::new(scene, world);
    let all = FlyAll { scene, world, births: &births, progress };
    let accuracy = &scene.accuracy;
    scene.terms().compose(Compose { wind: scene.wind, world, accuracy, job: all })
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
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(birth.index as u64);
    let state = State { position: birth.position, velocity: birth.velocity };
    let droplet = Droplet::new(state, birth.diameter_m, birth.nonvolatile_kg, rng);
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
    let wind = wind.into();
    terms.compose(Compose { wind, world, accuracy, job: One { birth, droplet, end_time_s } })
}

/// What to do once the flight loop is composed: fly one droplet, or a whole run.
trait Flights {
    type Output;
    fn end_time_s(&self) -> f64;
    fn fly<F: Term, W: Wind, S: Stepper>(self, course: Course<'_, F, W, S>) -> Self::Output;
}

/// Composes the course of `job`'s flights: the terms (as [`WithTerms`]), then the wind
/// field and the integrator's stepper, so that each combination gets its own compiled
/// flight loop.
struct Compose<'a, J> {
    wind: WindField,
    world: &'a World,
    accuracy: &'a Accuracy,
    job: J,
}

impl<J: Flights> WithTerms for Compose<'_, J> {
    type Output = J::Output;
    fn with<F: Term>(self, terms: F) -> J::Output {
        match self.wind {
            WindField::Uniform(wind) => self.stepper(&Motion { terms, wind }),
            WindField::LogProfile(wind) => self.stepper(&Motion { terms, wind }),
        }
    }
}

impl<J: Flights> Compose<'_, J> {
    fn stepper<F: Term, W: Wind>(self, motion: &Motion<F, W>) -> J::Output {
        match self.accuracy.integrator {
            Integrator::Exponential => self.course(motion, Exponential),
            Integrator::Euler => self.course(motion, ExplicitEuler),
            Integrator::Rk4 => self.course(motion, Rk4),
            Integrator::Dopri5 => self.course(motion, DormandPrince),
        }
    }

    fn course<F: Term, W: Wind, S: Stepper>(self, motion: &Motion<F, W>, stepper: S) -> J::Output {
        let end_time_s = self.job.end_time_s();
        self.job.fly(Course {
            motion,
            stepper,
            world: self.world,
            accuracy: self.accuracy,
            impacts: &EverythingStays,
            end_time_s,
        })
    }
}

/// A run's flights.
struct FlyAll<'a> {
    scene: &'a Scene,
    world: &'a World,
    births: &'a Births<'a>,
    progress: &'a (dyn Fn(usize) + Sync),
}

impl Flights for FlyAll<'_> {
    type Output = Books;

    fn end_time_s(&self) -> f64 {
        self.scene.end_time_s
    }

    fn fly<F: Term, W: Wind, S: Stepper>(self, course: Course<'_, F, W, S>) -> Books {
        let fly_block = |book: &mut Books, droplets: std::ops::Range<usize>| {
            let mut crossings = Vec::new();
            for i in droplets {
                let (birth, droplet) = self.births.birth(i);
                let outcome = course.fly_watched(&birth, droplet, &mut crossings);
                book.record(&birth, &outcome, self.world);
                if !crossings.is_empty() {
                    book.record_crossings(birth.volume, &mut crossings);
                }
            }
        };
        in_blocks(&self.scene.book_layout(self.world), self.births.len(), &fly_block, self.progress)
    }
}

/// Blocks of droplets are flown in parallel, each into a book taken from a pool (one per
/// busy thread: a book holds every triangle). The books are exact, so how the blocks fall
/// on the books does not change their sum. Not generic: the thread pool's machinery is
/// compiled once, not once for every composed flight loop.
fn in_blocks(
    layout: &BookLayout,
    droplets: usize,
    fly_block: &(dyn Fn(&mut Books, std::ops::Range<usize>) + Sync),
    progress: &(dyn Fn(usize) + Sync),
) -> Books {
    let pool: Mutex<Vec<Books>> = Mutex::new(Vec::new());
    (0..droplets.div_ceil(BLOCK)).into_par_iter().for_each(|b| {
        let taken = pool.lock().expect("no flight panics").pop();
        let mut book = taken.unwrap_or_else(|| Books::new(layout));
        let block = b * BLOCK..((b + 1) * BLOCK).min(droplets);
        let n = block.len();
        fly_block(&mut book, block);
        pool.lock().expect("no flight panics").push(book);
        progress(n);
    });
    let books = pool.into_inner().expect("no flight panics");
    books.into_iter().reduce(Books::merge).unwrap_or_else(|| Books::new(layout))
}

pub fn sphere_volume_m3(diameter_m: f64) -> f64 {
    std::f64::consts::PI / 6.0 * diameter_m.powi(3)
}
