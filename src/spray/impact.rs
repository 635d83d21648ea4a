//! Impacts: what becomes of a droplet that meets a surface. The geometry reports the
//! contact; an impact model decides the outcome; the books record what stayed.
//!
//! Today every droplet that touches stays, as in the seed paper. Bounce, shatter and
//! retention (Weber-number thresholds, leaf wettability) are further impact models: they
//! return more outcomes here, and the droplets they launch fly on from the contact.

use crate::Vec3;
use crate::geometry::Contact;

/// A droplet meeting a surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Impact {
    pub contact: Contact,
    /// The droplet's velocity relative to the surface at the contact, m/s.
    pub velocity_m_s: Vec3,
    pub diameter_m: f64,
}

/// What an impact leaves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ImpactOutcome {
    /// The whole droplet stays on the triangle it met.
    Stays,
}

/// Decides the outcome of each impact. Called once per impact, outside the step loop.
pub trait ImpactModel: Sync {
    fn outcome(&self, impact: &Impact) -> ImpactOutcome;
}

/// The seed's model: every droplet that touches stays.
#[derive(Clone, Copy, Debug, Default)]
pub struct EverythingStays;

impl ImpactModel for EverythingStays {
    fn outcome(&self, _: &Impact) -> ImpactOutcome {
        ImpactOutcome::Stays
    }
}
