//! What a droplet does when it meets a leaf: adhere, bounce or shatter, from its impact
//! speed normal to the surface, its diameter, the liquid and the surface's wettability.
//!
//! - **Shatter** when Mundo et al.'s (1995) splashing parameter K = Oh Re^1.25 exceeds
//!   57.7, as in Dorr et al.'s (2014, 2015) impaction model for leaves. Bai and Gosman's
//!   (1995) splashed mass is 0.2-0.8 of the droplet on a dry wall; the droplet keeps the
//!   middle of that range, half.
//! - **Bounce** when Mao, Kuhn and Tran's (1997) excess rebound energy is positive: the
//!   energy left at the end of the spread, after viscous dissipation and the work of
//!   adhesion, at the liquid's static contact angle. This is the bounce criterion of Dorr et
//!   al.; the energy left sets the rebound speed.
//! - **Adhere** otherwise.
//!
//! The liquid's contact angle follows from water's on the surface: on a low-energy
//! (waxy) surface the adhesion tension of surfactant solutions falls with the surface
//! tension at a slope of -1 (Bernett and Zisman 1959, Lucassen-Reynders 1963), so
//! sigma (1 + cos theta) stays what it is for water. On a rough, water-repellent leaf this
//! holds while the liquid's own angle on the smooth wax stays above 90 degrees (the Cassie
//! state); below that the liquid enters the texture and the leaf wets at the wax's angle.

use super::Liquid;
use std::f64::consts::PI;

/// Mundo et al. (1995): droplets splash on a dry smooth wall above this K = Oh Re^1.25.
pub const SPLASH_K: f64 = 57.7;

/// The share of a shattered droplet that stays: Bai and Gosman's (1995) splashed mass on
/// a dry wall is uniform on 0.2-0.8 of the droplet.
pub const SHATTER_RETAINED: f64 = 0.5;

/// Water's surface tension at 20 C, N/m: the surface's angles are given for water.
pub const WATER_SURFACE_TENSION_N_M: f64 = 0.072;

/// How a surface wets: water's static contact angle on it, and on its wax when smooth.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wetting {
    pub water_contact_angle_rad: f64,
    /// Water's angle on the surface's wax as a smooth film; a leaf more water-repellent than
    /// this owes the difference to its roughness.
    pub wax_contact_angle_rad: f64,
}

impl Wetting {
    /// The static contact angle of a liquid of surface tension `sigma` (N/m), rad.
    pub fn contact_angle_rad(&self, sigma_n_m: f64) -> f64 {
        let keep = |angle: f64| {
            let cos = WATER_SURFACE_TENSION_N_M * (1.0 + angle.cos()) / sigma_n_m - 1.0;
            cos.clamp(-1.0, 1.0).acos()
        };
        let apparent = keep(self.water_contact_angle_rad);
        if self.water_contact_angle_rad <= self.wax_contact_angle_rad {
            return apparent;
        }
        let on_wax = keep(self.wax_contact_angle_rad);
        if on_wax > PI / 2.0 { apparent } else { on_wax }
    }
}

/// A droplet's impact in the groups that decide it, from the speed normal to the surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImpactGroups {
    pub weber: f64,
    pub reynolds: f64,
    pub ohnesorge: f64,
}

impl ImpactGroups {
    pub fn new(liquid: &Liquid, normal_speed_m_s: f64, diameter_m: f64) -> Self {
        let (rho, sigma, mu) =
            (liquid.density_kg_m3, liquid.surface_tension_n_m, liquid.viscosity_pa_s);
        let v = normal_speed_m_s.abs();
        Self {
            weber: rho * v * v * diameter_m / sigma,
            reynolds: rho * v * diameter_m / mu,
            ohnesorge: mu / (rho * sigma * diameter_m).sqrt(),
        }
    }

    /// Mundo et al.'s splashing parameter.
    pub fn splash_k(&self) -> f64 {
        self.ohnesorge * self.reynolds.powf(1.25)
    }

    /// Mao et al.'s maximum spread factor (the widest lamella over the droplet's diameter)
    /// at contact angle `theta`: the larger root of
    /// [(1 - cos theta)/4 + 0.2 We^0.83 / Re^0.33] b^3 - (We/12 + 1) b + 2/3 = 0, and 1 when
    /// the droplet is too slow to spread.
    pub fn spread_factor(&self, theta_rad: f64) -> f64 {
        let a = 0.25 * (1.0 - theta_rad.cos())
            + 0.2 * self.weber.powf(0.83) / self.reynolds.max(f64::MIN_POSITIVE).powf(0.33);
        let b = self.weber / 12.0 + 1.0;
        let f = |x: f64| (a * x * x - b) * x + 2.0 / 3.0;
        // The cubic falls to its minimum for x > 0 and rises beyond: a root above 1 lies
        // beyond the minimum and 1.
        let (mut lo, mut hi) = ((b / (3.0 * a)).sqrt().max(1.0), 2.0 * (b / a).sqrt() + 1.0);
        if f(lo) >= 0.0 {
            return 1.0;
        }
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if f(mid) > 0.0 { hi = mid } else { lo = mid }
        }
        0.5 * (lo + hi)
    }

    /// Mao et al.'s excess rebound energy over pi d^2 sigma at contact angle `theta`:
    /// positive means the droplet has energy left to leave the surface.
    pub fn rebound_energy(&self, theta_rad: f64) -> f64 {
        let beta = self.spread_factor(theta_rad);
        let c = 1.0 - theta_rad.cos();
        0.25 * beta * beta * c - 0.12 * beta.powf(2.3) * c.powf(0.63) + 2.0 / (3.0 * beta) - 1.0
    }
}

/// What an impact does to the droplet.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Regime {
    Adheres,
    /// Leaves the surface with this speed normal to it, m/s.
    Bounces {
        rebound_m_s: f64,
    },
    /// Keeps [`SHATTER_RETAINED`] of its volume; the rest leaves as `daughters` droplets.
    Shatters {
        daughters: u32,
    },
}

/// The outcome of an impact at `normal_speed_m_s` of a droplet of `diameter_m` on a
/// surface that `liquid` meets at `theta_rad`.
pub fn regime(liquid: &Liquid, groups: &ImpactGroups, theta_rad: f64, diameter_m: f64) -> Regime {
    let k = groups.splash_k();
    if k > SPLASH_K {
        return Regime::Shatters { daughters: daughters(k) };
    }
    let energy = groups.rebound_energy(theta_rad);
    if energy > 0.0 {
        // The energy left, pi d^2 sigma E, as the kinetic energy of the droplet leaving.
        let speed = (12.0 * liquid.surface_tension_n_m * energy
            / (liquid.density_kg_m3 * diameter_m))
            .sqrt();
        return Regime::Bounces { rebound_m_s: speed };
    }
    Regime::Adheres
}

/// How many droplets a splash throws: two at the threshold, more the harder it is (the
/// secondary droplets get smaller as K grows, Mundo et al. 1995); the count is ours.
fn daughters(k: f64) -> u32 {
    ((2.0 * k / SPLASH_K).round() as u32).clamp(2, 16)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_groups_are_those_of_the_definitions() {
        let g = ImpactGroups::new(&Liquid::default(), 2.0, 200e-6);
        assert!((g.weber - 998.0 * 4.0 * 200e-6 / 0.072).abs() < 1e-12);
        assert!((g.ohnesorge - g.weber.sqrt() / g.reynolds).abs() < 1e-15);
    }

    const WATER_150: f64 = 150.0;

    fn angle(deg: f64) -> f64 {
        deg.to_radians()
    }

    /// The regime of a water droplet of `d` at normal speed `v` on a surface at `theta`.
    fn of(v: f64, d: f64, theta_deg: f64) -> Regime {
        let water = Liquid::default();
        regime(&water, &ImpactGroups::new(&water, v, d), angle(theta_deg), d)
    }

    #[test]
    fn a_droplet_shatters_just_above_mundos_threshold_and_not_just_below() {
        let (water, d) = (Liquid::default(), 300e-6);
        // K = Oh Re^1.25 = 57.7 at v = (K / Oh)^0.8 mu / (rho d).
        let oh = ImpactGroups::new(&water, 1.0, d).ohnesorge;
        let v = (SPLASH_K / oh).powf(0.8) * water.viscosity_pa_s / (water.density_kg_m3 * d);
        assert!((ImpactGroups::new(&water, v, d).splash_k() / SPLASH_K - 1.0).abs() < 1e-12);
        assert_eq!(of(v * (1.0 - 1e-9), d, 60.0), Regime::Adheres);
        assert_eq!(of(v * (1.0 + 1e-9), d, 60.0), Regime::Shatters { daughters: 2 });
        assert_eq!(of(4.0 * v, d, 60.0), Regime::Shatters { daughters: 11 });
    }

    #[test]
    fn a_droplet_bounces_just_above_the_rebound_energy_threshold_and_not_just_below() {
        let (water, d) = (Liquid::default(), 100e-6);
        let energy = |v: f64| ImpactGroups::new(&water, v, d).rebound_energy(angle(WATER_150));
        // An independent evaluation of Mao et al.'s criterion puts the change between
        // We = 5.5 (E = -0.04) and We = 11 (E = +0.04): 2.0-2.83 m/s here.
        let (mut lo, mut hi) = (2.0, 2.83);
        assert!(energy(lo) < 0.0 && energy(hi) > 0.0);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if energy(mid) > 0.0 { hi = mid } else { lo = mid }
        }
        assert_eq!(of(lo, d, WATER_150), Regime::Adheres);
        let Regime::Bounces { rebound_m_s } = of(hi, d, WATER_150) else { panic!("stays") };
        // At the threshold there is no energy left to leave with.
        assert!(rebound_m_s < 1e-3, "{rebound_m_s}");
        // The same droplet on a wettable surface stays, however close to shattering.
        assert_eq!(of(hi, d, 60.0), Regime::Adheres);
        assert_eq!(of(5.0, d, 60.0), Regime::Adheres);
        let Regime::Bounces { rebound_m_s } = of(5.0, d, WATER_150) else { panic!("stays") };
        assert!(rebound_m_s > 0.3 && rebound_m_s < 5.0, "{rebound_m_s}");
    }

    #[test]
    fn the_spread_factor_is_the_larger_root_of_maos_balance() {
        let g = ImpactGroups::new(&Liquid::default(), 3.0, 250e-6);
        let theta = angle(120.0);
        let b = g.spread_factor(theta);
        let a = 0.25 * (1.0 - theta.cos()) + 0.2 * g.weber.powf(0.83) / g.reynolds.powf(0.33);
        let residual = a * b.powi(3) - (g.weber / 12.0 + 1.0) * b + 2.0 / 3.0;
        assert!(residual.abs() < 1e-9 && b > 1.5, "{b}: {residual}");
        // Too slow to spread: no root beyond 1.
        assert_eq!(ImpactGroups::new(&Liquid::default(), 0.05, 50e-6).spread_factor(theta), 1.0);
    }

    #[test]
    fn a_waxy_leaf_wets_just_below_the_surface_tension_that_wets_its_wax() {
        let leaf = Wetting {
            water_contact_angle_rad: angle(WATER_150),
            wax_contact_angle_rad: angle(105.0),
        };
        // The liquid's own angle on the wax reaches 90 degrees at sigma (1 + cos 105) / 1.
        let wets = WATER_SURFACE_TENSION_N_M * (1.0 + angle(105.0).cos());
        let above = leaf.contact_angle_rad(wets * (1.0 + 1e-9)).to_degrees();
        let below = leaf.contact_angle_rad(wets * (1.0 - 1e-9)).to_degrees();
        assert!(above > 145.0 && (below - 90.0).abs() < 1e-3, "{above} {below}");
        // A smooth surface follows the adhesion tension at any surface tension.
        let smooth = Wetting { water_contact_angle_rad: angle(80.0), ..leaf };
        let theta = smooth.contact_angle_rad(0.05);
        assert!(
            (0.05 * (1.0 + theta.cos()) / (0.072 * (1.0 + angle(80.0).cos())) - 1.0).abs() < 1e-12
        );
    }

    #[test]
    fn water_keeps_its_own_angle_and_a_wetting_agent_wets_a_waxy_leaf() {
        let leaf = Wetting {
            water_contact_angle_rad: 150f64.to_radians(),
            wax_contact_angle_rad: 105f64.to_radians(),
        };
        assert!((leaf.contact_angle_rad(0.072) - leaf.water_contact_angle_rad).abs() < 1e-12);
        // Still on the air pockets at 60 mN/m, into the texture at 40.
        assert!(leaf.contact_angle_rad(0.060).to_degrees() > 140.0);
        assert!(leaf.contact_angle_rad(0.040).to_degrees() < 75.0);
    }
}
