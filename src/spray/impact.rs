//! Impacts: what becomes of a droplet that meets a surface. The geometry reports the
//! contact; an impact model judges it (adhere, bounce, shatter); the flight carries the
//! outcome out, launching what bounces or splashes off, and the books record it.
//!
//! Three models: [`EverythingStays`], the seed's (every droplet that touches stays),
//! [`SurfaceImpacts`], which judges each impact by the regimes of [`crate::physics::regime`]
//! with the wettability of the surface it met, and [`SticksBelowSpeed`], a threshold on the
//! speed of impact. A model is one [`ImpactModel`]; [`impact_model`] chooses it.

use crate::Vec3;
use crate::build;
use crate::geometry::{Contact, NO_ORGAN, World};
use crate::physics::{ImpactGroups, Liquid, Regime, SPLASH_K, Wetting, regime};
use crate::scene::{ImpactChoice, Scene};

/// A droplet meeting a surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Impact {
    pub contact: Contact,
    /// The droplet's velocity relative to the surface at the contact, m/s.
    pub velocity_m_s: Vec3,
    pub diameter_m: f64,
    pub target: u32,
    /// The organ met, or [`NO_ORGAN`].
    pub organ: u32,
}

impl Impact {
    /// The speed toward the surface, m/s.
    pub fn normal_speed_m_s(&self) -> f64 {
        -self.velocity_m_s.dot(self.contact.normal)
    }

    fn tangential_m_s(&self) -> Vec3 {
        self.velocity_m_s + self.contact.normal * self.normal_speed_m_s()
    }

    /// Leaving the surface at `rebound_m_s` along its normal, keeping the speed along it,
    /// relative to the surface.
    pub fn bounced_m_s(&self, rebound_m_s: f64) -> Vec3 {
        self.tangential_m_s() + self.contact.normal * rebound_m_s
    }

    /// Daughter `k` of `n` of a splash, relative to the surface: a crown whose droplets
    /// leave at 45 degrees to the surface, at 0.28 of the normal impact speed (0.2 along the
    /// normal and 0.2 outward), evenly round it, on top of the speed along the surface.
    pub fn daughter_m_s(&self, k: u32, n: u32) -> Vec3 {
        let normal = self.contact.normal;
        let along = self.tangential_m_s();
        let e1 = along.try_normalize().unwrap_or_else(|| normal.any_orthonormal_vector());
        let e2 = normal.cross(e1);
        let phi = std::f64::consts::TAU * (k as f64 + 0.5) / n as f64;
        let out = e1 * phi.cos() + e2 * phi.sin();
        along + (normal + out) * (CROWN_SPEED * self.normal_speed_m_s())
    }
}

/// Each component of a daughter's velocity, over the normal impact speed.
const CROWN_SPEED: f64 = 0.2;

/// An impact as judged: its regime, and the groups that decided it (zero when the model
/// decides without them).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImpactOutcome {
    pub regime: Regime,
    pub weber: f64,
    pub ohnesorge: f64,
}

/// Judges each impact. Called once per impact, outside the step loop.
pub trait ImpactModel: Sync {
    fn outcome(&self, impact: &Impact) -> ImpactOutcome;

    /// Where its regimes part in the plane of the Weber and Ohnesorge numbers, at the
    /// Ohnesorge numbers `ohs`, for the regime figure; `None` for a model without regimes.
    fn regime_lines(&self, _ohs: &[f64]) -> Option<RegimeLines> {
        None
    }
}

/// The lines between an impact model's regimes, as (We, Oh) points.
#[derive(Clone, Debug, PartialEq)]
pub struct RegimeLines {
    /// Above it droplets shatter.
    pub splash: Vec<(f64, f64)>,
    /// Per distinct contact angle, the smallest We at which droplets bounce.
    pub bounce: Vec<BounceCurve>,
}

/// Where droplets start to bounce on the surfaces of one contact angle.
#[derive(Clone, Debug, PartialEq)]
pub struct BounceCurve {
    pub contact_angle_deg: f64,
    /// The surfaces with that angle, as indices into the scene's `[impacts]` surfaces.
    pub surfaces: Vec<usize>,
    pub points: Vec<(f64, f64)>,
}

/// The impact model `scene` names (`impacts.model`), for its surfaces in `world`.
pub fn impact_model(scene: &Scene, world: &World) -> Box<dyn ImpactModel> {
    match scene.impacts.model {
        ImpactChoice::Stays => Box::new(EverythingStays),
        ImpactChoice::Outcomes => Box::new(SurfaceImpacts::of(scene, world)),
        ImpactChoice::SticksBelow { speed_m_s } => Box::new(SticksBelowSpeed { speed_m_s }),
    }
}

/// A threshold model: a droplet meeting a surface slower than `speed_m_s` along its normal
/// stays; a faster one bounces off, keeping [`SticksBelowSpeed::RESTITUTION`] of that
/// speed. The groups are not computed (zero).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SticksBelowSpeed {
    pub speed_m_s: f64,
}

impl SticksBelowSpeed {
    /// The share of its normal speed a bouncing droplet leaves with.
    pub const RESTITUTION: f64 = 0.5;
}

impl ImpactModel for SticksBelowSpeed {
    fn outcome(&self, impact: &Impact) -> ImpactOutcome {
        let speed = impact.normal_speed_m_s();
        let regime = if speed < self.speed_m_s {
            Regime::Adheres
        } else {
            Regime::Bounces { rebound_m_s: Self::RESTITUTION * speed }
        };
        ImpactOutcome { regime, weber: 0.0, ohnesorge: 0.0 }
    }
}

/// The seed's model: every droplet that touches stays.
#[derive(Clone, Copy, Debug, Default)]
pub struct EverythingStays;

impl ImpactModel for EverythingStays {
    fn outcome(&self, _: &Impact) -> ImpactOutcome {
        ImpactOutcome { regime: Regime::Adheres, weber: 0.0, ohnesorge: 0.0 }
    }
}

/// Adhesion, bounce and shatter on surfaces of known wettability, for one liquid.
#[derive(Clone, Debug, PartialEq)]
pub struct SurfaceImpacts {
    liquid: Liquid,
    /// The liquid's contact angle on each surface, rad.
    angles_rad: Vec<f64>,
    /// The surface of each target, for targets without organs.
    target_surface: Vec<u32>,
    /// The surface of each organ.
    organ_surface: Vec<u32>,
}

impl SurfaceImpacts {
    /// The regimes on the surfaces `scene` gives every organ and target of `world`.
    pub fn of(scene: &Scene, world: &World) -> Self {
        let (organs, targets) = build::surfaces(scene, world);
        // A target with organs never asks for its own surface.
        let index = |s: Option<usize>| s.unwrap_or(0) as u32;
        let wetting: Vec<_> = scene.impacts.surfaces.iter().map(|s| s.wetting).collect();
        Self::new(
            scene.liquid,
            &wetting,
            targets.into_iter().map(index).collect(),
            organs.into_iter().map(index).collect(),
        )
    }

    /// `target_surface` and `organ_surface` index into `wetting`, one for every target and
    /// every organ of the world.
    pub fn new(
        liquid: Liquid,
        wetting: &[Wetting],
        target_surface: Vec<u32>,
        organ_surface: Vec<u32>,
    ) -> Self {
        let angles_rad =
            wetting.iter().map(|w| w.contact_angle_rad(liquid.surface_tension_n_m)).collect();
        Self { liquid, angles_rad, target_surface, organ_surface }
    }

    /// The liquid's contact angle on the surface an impact met, rad.
    pub fn contact_angle_rad(&self, target: u32, organ: u32) -> f64 {
        let surface = if organ == NO_ORGAN {
            self.target_surface[target as usize]
        } else {
            self.organ_surface[organ as usize]
        };
        self.angles_rad[surface as usize]
    }
}

impl ImpactModel for SurfaceImpacts {
    fn regime_lines(&self, ohs: &[f64]) -> Option<RegimeLines> {
        // K = Oh Re^1.25 with Re = We^0.5 / Oh: We = (K Oh^0.25)^1.6.
        let splash = ohs.iter().map(|&oh| ((SPLASH_K * oh.powf(0.25)).powf(1.6), oh)).collect();
        let mut angles: Vec<(f64, Vec<usize>)> = Vec::new();
        for (i, theta) in self.angles_rad.iter().map(|a| a.to_degrees()).enumerate() {
            match angles.iter_mut().find(|(a, _)| (*a - theta).abs() < 0.05) {
                Some((_, surfaces)) => surfaces.push(i),
                None => angles.push((theta, vec![i])),
            }
        }
        let bounce = angles
            .into_iter()
            .map(|(theta, surfaces)| BounceCurve {
                contact_angle_deg: theta,
                surfaces,
                points: ohs.iter().filter_map(|&oh| Some((bounce_weber(oh, theta)?, oh))).collect(),
            })
            .collect();
        Some(RegimeLines { splash, bounce })
    }

    fn outcome(&self, impact: &Impact) -> ImpactOutcome {
        let d = impact.diameter_m;
        let groups = ImpactGroups::new(&self.liquid, impact.normal_speed_m_s().max(0.0), d);
        let theta = self.contact_angle_rad(impact.target, impact.organ);
        ImpactOutcome {
            regime: regime(&self.liquid, &groups, theta, d),
            weber: groups.weber,
            ohnesorge: groups.ohnesorge,
        }
    }
}

/// The smallest Weber number at which a droplet of Ohnesorge number `oh` bounces at
/// contact angle `theta_deg`, between 0.1 and the splashing threshold; `None` when none.
fn bounce_weber(oh: f64, theta_deg: f64) -> Option<f64> {
    let theta = theta_deg.to_radians();
    let energy = |we: f64| {
        let groups = ImpactGroups { weber: we, reynolds: we.sqrt() / oh, ohnesorge: oh };
        groups.rebound_energy(theta)
    };
    let top = (SPLASH_K * oh.powf(0.25)).powf(1.6);
    let steps = 400;
    let at = |i: usize| 0.1 * (top / 0.1).powf(i as f64 / steps as f64);
    let first = (0..=steps).find(|&i| energy(at(i)) > 0.0)?;
    if first == 0 {
        return Some(at(0));
    }
    // Bisect between the last We that stays and the first that bounces.
    let (mut lo, mut hi) = (at(first - 1), at(first));
    for _ in 0..40 {
        let mid = (lo * hi).sqrt();
        if energy(mid) > 0.0 { hi = mid } else { lo = mid }
    }
    Some(hi)
}
