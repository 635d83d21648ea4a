//! Body forces: gravity, and Archimedes' force of the displaced air.

use super::{Air, Droplet, Force, Liquid, STANDARD_GRAVITY_M_S2, State, SuSp};
use crate::Vec3;

/// Gravity along -Z.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gravity {
    pub acceleration_m_s2: Vec3,
}

impl Gravity {
    pub const STANDARD: Gravity =
        Gravity { acceleration_m_s2: Vec3::new(0.0, 0.0, -STANDARD_GRAVITY_M_S2) };
}

impl Force for Gravity {
    const IMPLICIT: bool = false;
    const STOCHASTIC: bool = false;
    type Frozen = ();

    #[inline]
    fn freeze(&self, _: &Droplet) {}

    #[inline]
    fn su_sp(&self, _: &(), _: &State, _: Vec3, _: Vec3) -> SuSp {
        SuSp::explicit(self.acceleration_m_s2)
    }
}

/// The displaced air's weight, up: g rho_air / rho_liquid (0.12 % of gravity for water).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Buoyancy {
    pub acceleration_m_s2: Vec3,
}

impl Buoyancy {
    pub fn new(air: Air, liquid: Liquid) -> Self {
        let up = STANDARD_GRAVITY_M_S2 * air.density_kg_m3 / liquid.density_kg_m3;
        Self { acceleration_m_s2: Vec3::new(0.0, 0.0, up) }
    }
}

impl Force for Buoyancy {
    const IMPLICIT: bool = false;
    const STOCHASTIC: bool = false;
    type Frozen = ();

    #[inline]
    fn freeze(&self, _: &Droplet) {}

    #[inline]
    fn su_sp(&self, _: &(), _: &State, _: Vec3, _: Vec3) -> SuSp {
        SuSp::explicit(self.acceleration_m_s2)
    }
}
