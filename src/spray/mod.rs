//! A run, in named stages: births (the nozzles' droplets, drawn on demand) -> flights (steps
//! of the composed forces) -> contact (the world) -> impact (the impact model) -> books (exact
//! accumulators of every reported figure). Droplets stream through the threads in blocks;
//! nothing per droplet is kept unless the scene asks for it, so memory does not grow with
//! the droplet count. The stepping core does no I/O; progress is reported through a callback.

mod births;
mod books;
mod flight;
mod impact;

pub use births::Births;
pub use books::{
    ArrivalBook, Books, Droplets, Exact, Flown, Histogram, Layout, OrganBook, SpectrumBook,
    SpectrumClass, StainArea, Tally, TransverseBook, TriangleDeposit, Unit, Volume, Work,
};
pub use flight::{Accuracy, Collision, Course, Flight, Step};
pub use impact::{EverythingStays, Impact, ImpactModel, ImpactOutcome};

use crate::Vec3;
use crate::geometry::World;
use crate::physics::{
    DormandPrince, Droplet, ExplicitEuler, Exponential, Force, Integrator, Motion, Rk4, State,
    Stepper, Terms, UniformWind, Wind, WithForces,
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
    let births = Births::new(scene);
    let job = FlyAll { scene, world, births: &births, progress };
    scene.terms().compose(job)
}

/// Flies one droplet with the given terms and integrator, as `simulate` would; its random
/// stream is stream `birth.index` of `seed`.
pub fn fly_one(
    terms: &Terms,
    wind: Vec3,
    world: &World,
    accuracy: &Accuracy,
    (birth, seed): (&Birth, u64),
    end_time_s: f64,
) -> Outcome {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(birth.index as u64);
    let droplet = Droplet {
        state: State { position: birth.position, velocity: birth.velocity },
        diameter_m: birth.diameter_m,
        nonvolatile_kg: birth.nonvolatile_kg,
        rng,
    };
    struct One<'a> {
        wind: Vec3,
        world: &'a World,
        accuracy: &'a Accuracy,
        birth: &'a Birth,
        droplet: Droplet,
        end_time_s: f64,
    }
    impl WithForces for One<'_> {
        type Output = Outcome;
        fn with<F: Force>(self, forces: F) -> Outcome {
            let motion = Motion { forces, wind: UniformWind(self.wind) };
            match self.accuracy.integrator {
                Integrator::Exponential => self.fly(&motion, Exponential),
                Integrator::Euler => self.fly(&motion, ExplicitEuler),
                Integrator::Rk4 => self.fly(&motion, Rk4),
                Integrator::Dopri5 => self.fly(&motion, DormandPrince),
            }
        }
    }
    impl One<'_> {
        fn fly<F: Force, W: Wind, S: Stepper>(self, motion: &Motion<F, W>, stepper: S) -> Outcome {
            let course = Course {
                motion,
                stepper,
                world: self.world,
                accuracy: self.accuracy,
                impacts: &EverythingStays,
                end_time_s: self.end_time_s,
            };
            course.fly(self.birth, self.droplet)
        }
    }
    terms.compose(One { wind, world, accuracy, birth, droplet, end_time_s })
}

/// The run's flights with the composed terms.
struct FlyAll<'a> {
    scene: &'a Scene,
    world: &'a World,
    births: &'a Births<'a>,
    progress: &'a (dyn Fn(usize) + Sync),
}

impl WithForces for FlyAll<'_> {
    type Output = Books;
    fn with<F: Force>(self, forces: F) -> Books {
        let motion = Motion { forces, wind: UniformWind(self.scene.wind_m_s) };
        match self.scene.accuracy.integrator {
            Integrator::Exponential => self.fly(&motion, Exponential),
            Integrator::Euler => self.fly(&motion, ExplicitEuler),
            Integrator::Rk4 => self.fly(&motion, Rk4),
            Integrator::Dopri5 => self.fly(&motion, DormandPrince),
        }
    }
}

impl FlyAll<'_> {
    /// Blocks of droplets are flown in parallel, each into a book taken from a pool (one
    /// per busy thread: a book holds every triangle). The books are exact, so how the
    /// blocks fall on the books does not change their sum.
    fn fly<F: Force, W: Wind, S: Stepper>(&self, motion: &Motion<F, W>, stepper: S) -> Books {
        let scene = self.scene;
        let course = Course {
            motion,
            stepper,
            world: self.world,
            accuracy: &scene.accuracy,
            impacts: &EverythingStays,
            end_time_s: scene.end_time_s,
        };
        let layout = scene.book_layout(self.world);
        let pool: Mutex<Vec<Books>> = Mutex::new(Vec::new());
        let blocks = self.births.len().div_ceil(BLOCK);
        (0..blocks).into_par_iter().for_each(|b| {
            let taken = pool.lock().expect("no flight panics").pop();
            let mut book = taken.unwrap_or_else(|| Books::new(&layout));
            let droplets = b * BLOCK..((b + 1) * BLOCK).min(self.births.len());
            let n = droplets.len();
            for i in droplets {
                let (birth, droplet) = self.births.birth(i);
                let outcome = course.fly(&birth, droplet);
                book.record(&birth, &outcome, self.world);
            }
            pool.lock().expect("no flight panics").push(book);
            (self.progress)(n);
        });
        let books = pool.into_inner().expect("no flight panics");
        books.into_iter().reduce(Books::merge).unwrap_or_else(|| Books::new(&layout))
    }
}

pub fn sphere_volume_m3(diameter_m: f64) -> f64 {
    std::f64::consts::PI / 6.0 * diameter_m.powi(3)
}
