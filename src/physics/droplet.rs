//! A droplet's state in flight: what moves (position, velocity) and what the terms change
//! (the turbulent gust it sees, its diameter), with its own random stream.

use super::Stream;
use crate::Vec3;
use rand::RngExt;
use rand_distr::StandardNormal;

/// Position and velocity of a droplet, m and m/s: what the integrators advance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct State {
    pub position: Vec3,
    pub velocity: Vec3,
}

/// One droplet in flight.
#[derive(Clone, Debug)]
pub struct Droplet {
    pub state: State,
    pub diameter_m: f64,
    /// The turbulent part of the air velocity the droplet sees, m/s (zero in smooth air).
    pub gust_m_s: Vec3,
    /// Mass of what does not evaporate (active ingredient, adjuvants, tracer), kg: the dose
    /// that deposits and that drift trials measure.
    pub nonvolatile_kg: f64,
    /// The droplet's own stream: the one its birth was drawn from, continued. The flight
    /// draws from it only on accepted steps, so results do not depend on rejected steps or
    /// on how droplets are shared among threads.
    pub rng: Stream,
}

impl Droplet {
    /// A droplet as born: in smooth air until a term gives it a gust.
    pub fn new(state: State, diameter_m: f64, nonvolatile_kg: f64, rng: Stream) -> Self {
        Self { state, diameter_m, gust_m_s: Vec3::ZERO, nonvolatile_kg, rng }
    }

    /// Three independent standard normal draws.
    pub fn standard_normals(&mut self) -> Vec3 {
        let mut draw = || self.rng.sample::<f64, _>(StandardNormal);
        Vec3::new(draw(), draw(), draw())
    }
}

/// The volume of a sphere of `diameter_m`, m3.
pub fn sphere_volume_m3(diameter_m: f64) -> f64 {
    std::f64::consts::PI / 6.0 * diameter_m.powi(3)
}
