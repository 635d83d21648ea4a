//! Forces as terms, in OpenFOAM's explicit/implicit split: per unit mass, a term adds an
//! explicit acceleration `su` and an implicit rate `sp` (1/s) that relaxes the velocity
//! toward the air's, dv/dt = su + sp (u_air - v). The stable exponential step treats the sum
//! of the `sp`s exactly, however many terms there are.
//!
//! The terms a scene names are composed once, into a tuple type ([`Terms::compose`]): the
//! flight loop is compiled for that tuple, so a term the scene does not name is not in it.

use super::{Air, BodyForce, Drag, Droplet, Effects, Liquid, State};
use crate::Vec3;
use std::ops::Add;

/// A term's share of the acceleration: dv/dt = su + sp (u_air - v).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SuSp {
    /// Explicit acceleration, m/s2.
    pub su: Vec3,
    /// Implicit rate toward the air's velocity, 1/s; never negative.
    pub sp: f64,
}

impl SuSp {
    /// No acceleration, as -0.0: x + (-0.0) is x for every x, so the compiler drops the
    /// additions of absent parts from the composed sum (+0.0 it must keep, for x = -0.0).
    pub const NONE: SuSp = SuSp { su: Vec3::splat(-0.0), sp: -0.0 };

    /// An explicit acceleration alone.
    #[inline]
    pub fn explicit(su: Vec3) -> Self {
        SuSp { su, ..Self::NONE }
    }

    /// An implicit rate alone.
    #[inline]
    pub fn implicit(sp: f64) -> Self {
        SuSp { sp, ..Self::NONE }
    }
}

impl Add for SuSp {
    type Output = SuSp;
    #[inline]
    fn add(self, rhs: SuSp) -> SuSp {
        SuSp { su: self.su + rhs.su, sp: self.sp + rhs.sp }
    }
}

/// One physical effect on a droplet in flight.
pub trait Force: Copy + Send + Sync {
    /// Whether the term can have `sp > 0`. Without any such term, flight is ballistic and
    /// its step is exact; with one, the summed `sp` must be positive.
    const IMPLICIT: bool = false;
    /// Whether the term reads the step's noise: three standard normal draws from the
    /// droplet's own stream, made once per accepted step.
    const STOCHASTIC: bool = false;
    /// What the term needs of the droplet (the drag law of its diameter), taken at its birth
    /// and again whenever a term changes the droplet: never within a step.
    type Frozen: Copy;

    fn freeze(&self, droplet: &Droplet) -> Self::Frozen;

    /// The term at `state`, in air moving at `air_m_s`.
    fn su_sp(&self, frozen: &Self::Frozen, state: &State, air_m_s: Vec3, noise: Vec3) -> SuSp;
}

/// No force at all.
impl Force for () {
    type Frozen = ();

    #[inline]
    fn freeze(&self, _: &Droplet) {}

    #[inline]
    fn su_sp(&self, _: &(), _: &State, _: Vec3, _: Vec3) -> SuSp {
        SuSp::NONE
    }
}

/// Two terms together: the composition is a nested tuple.
impl<A: Force, B: Force> Force for (A, B) {
    const IMPLICIT: bool = A::IMPLICIT || B::IMPLICIT;
    const STOCHASTIC: bool = A::STOCHASTIC || B::STOCHASTIC;
    type Frozen = (A::Frozen, B::Frozen);

    #[inline]
    fn freeze(&self, droplet: &Droplet) -> Self::Frozen {
        (self.0.freeze(droplet), self.1.freeze(droplet))
    }

    #[inline]
    fn su_sp(&self, frozen: &Self::Frozen, state: &State, air: Vec3, noise: Vec3) -> SuSp {
        self.0.su_sp(&frozen.0, state, air, noise) + self.1.su_sp(&frozen.1, state, air, noise)
    }
}

/// The terms a scene names, as plain values; [`Terms::compose`] turns them into one type.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Terms {
    pub gravity: Option<BodyForce>,
    pub buoyancy: Option<BodyForce>,
    pub drag: Option<Drag>,
}

/// Code to run with the composed terms: implemented by whoever flies droplets.
pub trait WithForces {
    type Output;
    fn with<F: Force>(self, forces: F) -> Self::Output;
}

impl Terms {
    /// The terms of a scene's effects.
    pub fn of(effects: Effects, air: Air, liquid: Liquid) -> Self {
        Self {
            gravity: effects.gravity.then_some(BodyForce::GRAVITY),
            buoyancy: (effects.gravity && effects.buoyancy)
                .then(|| BodyForce::buoyancy(air, liquid)),
            drag: effects.drag.then_some(Drag { air, liquid }),
        }
    }

    /// Runs `job` with the terms composed into one type. Each named term adds itself to the
    /// tuple; to add an effect, add its term here, one stage like the others.
    pub fn compose<V: WithForces>(&self, job: V) -> V::Output {
        self.add_gravity((), job)
    }

    fn add_gravity<F: Force, V: WithForces>(&self, f: F, job: V) -> V::Output {
        match self.gravity {
            Some(g) => self.add_buoyancy((f, g), job),
            None => self.add_buoyancy(f, job),
        }
    }

    fn add_buoyancy<F: Force, V: WithForces>(&self, f: F, job: V) -> V::Output {
        match self.buoyancy {
            Some(b) => self.add_drag((f, b), job),
            None => self.add_drag(f, job),
        }
    }

    fn add_drag<F: Force, V: WithForces>(&self, f: F, job: V) -> V::Output {
        match self.drag {
            Some(d) => job.with((f, d)),
            None => job.with(f),
        }
    }

    /// The names of the terms, in the order they are composed.
    pub fn names(&self) -> Vec<&'static str> {
        [
            self.gravity.map(|_| "gravity"),
            self.buoyancy.map(|_| "buoyancy"),
            self.drag.map(|_| "drag"),
        ]
        .into_iter()
        .flatten()
        .collect()
    }
}
