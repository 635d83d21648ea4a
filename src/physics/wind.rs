//! The air's mean velocity: uniform, or the surface layer's logarithmic profile with the
//! Monin-Obukhov stability correction and an exponential decay inside a canopy.
//!
//! Heights are above the ground. Above the canopy the profile is
//! u(z) = u*/kappa [ln((z - d)/z0) - psi_m((z - d)/L) + psi_m(z0/L)], with u* set so that
//! u(z_ref) is the reference speed; inside the canopy (below its top h) it decays as
//! u(h) exp(a (z/h - 1)) (Cionco's attenuation coefficient a), which joins the log profile at
//! the canopy top. Without a canopy the log profile reaches zero at z = d + z0 and the air
//! is still below.

use crate::Vec3;

/// The air's velocity field.
pub trait Wind: Copy + Send + Sync {
    fn velocity_at(&self, position: Vec3, time_s: f64) -> Vec3;
}

/// The same wind everywhere and always, as in the seed's headwind case.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UniformWind(pub Vec3);

impl Wind for UniformWind {
    #[inline]
    fn velocity_at(&self, _position: Vec3, _time_s: f64) -> Vec3 {
        self.0
    }
}

/// Von Karman's constant.
pub const VON_KARMAN: f64 = 0.4;

/// A surface layer's mean wind, as a scene gives it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceLayer {
    /// Horizontal unit vector the wind blows toward.
    pub toward: Vec3,
    pub reference_speed_m_s: f64,
    /// Above the ground.
    pub reference_height_m: f64,
    pub roughness_length_m: f64,
    pub displacement_height_m: f64,
    /// 1/L, 1/m: zero for a neutral layer, positive for a stable one, negative for an
    /// unstable one.
    pub inverse_obukhov_length_per_m: f64,
    /// The canopy's top above the ground and its attenuation coefficient; a height of zero
    /// is no canopy.
    pub canopy_height_m: f64,
    pub canopy_attenuation: f64,
    /// The ground's height in the world, m.
    pub ground_z_m: f64,
}

/// The profile ready to evaluate: the friction velocity is found once.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LogProfileWind {
    layer: SurfaceLayer,
    friction_velocity_m_s: f64,
    /// The speed at the canopy top (zero without a canopy).
    canopy_top_speed_m_s: f64,
}

/// The Businger-Dyer stability function for momentum, psi_m(zeta), zeta = z/L.
fn psi_m(zeta: f64) -> f64 {
    if zeta >= 0.0 {
        -5.0 * zeta
    } else {
        let x = (1.0 - 16.0 * zeta).sqrt().sqrt();
        2.0 * ((1.0 + x) / 2.0).ln() + ((1.0 + x * x) / 2.0).ln() - 2.0 * x.atan()
            + std::f64::consts::FRAC_PI_2
    }
}

impl SurfaceLayer {
    /// The log law's shape at height `z` above the ground: u(z) = u* shape(z) / kappa, zero at
    /// and below z = d + z0.
    fn shape(&self, z: f64) -> f64 {
        let above = z - self.displacement_height_m;
        if above <= self.roughness_length_m {
            return 0.0;
        }
        let l = self.inverse_obukhov_length_per_m;
        (above / self.roughness_length_m).ln() - psi_m(above * l)
            + psi_m(self.roughness_length_m * l)
    }

    /// The friction velocity u*, m/s, that gives the reference speed at the reference height.
    pub fn friction_velocity_m_s(&self) -> f64 {
        VON_KARMAN * self.reference_speed_m_s / self.shape(self.reference_height_m)
    }

    pub fn wind(self) -> LogProfileWind {
        let friction_velocity_m_s = self.friction_velocity_m_s();
        let canopy_top_speed_m_s = if self.canopy_height_m > 0.0 {
            friction_velocity_m_s / VON_KARMAN * self.shape(self.canopy_height_m)
        } else {
            0.0
        };
        LogProfileWind { layer: self, friction_velocity_m_s, canopy_top_speed_m_s }
    }
}

impl LogProfileWind {
    /// The mean speed at height `z_m` above the ground, m/s.
    #[inline]
    pub fn speed_at_height(&self, z_m: f64) -> f64 {
        let l = &self.layer;
        if z_m >= l.canopy_height_m {
            self.friction_velocity_m_s / VON_KARMAN * l.shape(z_m)
        } else if z_m > 0.0 {
            self.canopy_top_speed_m_s
                * (l.canopy_attenuation * (z_m / l.canopy_height_m - 1.0)).exp()
        } else {
            0.0
        }
    }

    pub fn layer(&self) -> &SurfaceLayer {
        &self.layer
    }

    pub fn friction_velocity_m_s(&self) -> f64 {
        self.friction_velocity_m_s
    }
}

impl Wind for LogProfileWind {
    #[inline]
    fn velocity_at(&self, position: Vec3, _time_s: f64) -> Vec3 {
        self.layer.toward * self.speed_at_height(position.z - self.layer.ground_z_m)
    }
}

/// The scene's wind, as the flights are composed with it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum WindField {
    Uniform(UniformWind),
    LogProfile(LogProfileWind),
}

impl From<Vec3> for WindField {
    fn from(v: Vec3) -> Self {
        WindField::Uniform(UniformWind(v))
    }
}

impl WindField {
    /// The mean velocity at a point, for reports (`dropcast check`, the profile figure).
    pub fn velocity_at(&self, position: Vec3) -> Vec3 {
        match self {
            WindField::Uniform(w) => w.velocity_at(position, 0.0),
            WindField::LogProfile(w) => w.velocity_at(position, 0.0),
        }
    }

    pub fn is_uniform(&self) -> bool {
        matches!(self, WindField::Uniform(_))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn layer() -> SurfaceLayer {
        SurfaceLayer {
            toward: Vec3::new(0.0, 1.0, 0.0),
            reference_speed_m_s: 3.0,
            reference_height_m: 2.0,
            roughness_length_m: 0.01,
            displacement_height_m: 0.0,
            inverse_obukhov_length_per_m: 0.0,
            canopy_height_m: 0.0,
            canopy_attenuation: 0.0,
            ground_z_m: 0.0,
        }
    }

    #[test]
    fn a_neutral_profile_is_the_log_law_through_its_reference_speed() {
        let w = layer().wind();
        assert!((w.speed_at_height(2.0) - 3.0).abs() < 1e-12);
        // u* = kappa u_ref / ln(z_ref / z0) = 0.4 x 3 / ln(200).
        let u_star = 0.4 * 3.0 / 200f64.ln();
        assert!((layer().friction_velocity_m_s() - u_star).abs() < 1e-12);
        let ratio = w.speed_at_height(10.0) / w.speed_at_height(0.5);
        assert!((ratio - 1000f64.ln() / 50f64.ln()).abs() < 1e-12);
        assert_eq!(w.speed_at_height(0.005), 0.0);
        let v = w.velocity_at(Vec3::new(5.0, -3.0, 2.0), 7.0);
        assert!((v - Vec3::new(0.0, 3.0, 0.0)).length() < 1e-12);
    }

    #[test]
    fn stability_slows_the_wind_below_the_reference_height_and_speeds_it_above() {
        let neutral = layer().wind();
        let stable = SurfaceLayer { inverse_obukhov_length_per_m: 1.0 / 50.0, ..layer() }.wind();
        let unstable = SurfaceLayer { inverse_obukhov_length_per_m: -1.0 / 50.0, ..layer() }.wind();
        for w in [stable, unstable] {
            assert!((w.speed_at_height(2.0) - 3.0).abs() < 1e-12);
        }
        // A stable layer is more sheared: slower below z_ref, faster above; unstable, less.
        assert!(stable.speed_at_height(0.5) < neutral.speed_at_height(0.5));
        assert!(stable.speed_at_height(10.0) > neutral.speed_at_height(10.0));
        assert!(unstable.speed_at_height(0.5) > neutral.speed_at_height(0.5));
        assert!(unstable.speed_at_height(10.0) < neutral.speed_at_height(10.0));
        // psi_m: -5 zeta when stable; the Businger-Dyer form when unstable (zeta = -1: x = 17^0.25).
        assert!((psi_m(0.1) + 0.5).abs() < 1e-15);
        let x = 17f64.powf(0.25);
        let expected = 2.0 * ((1.0 + x) / 2.0).ln() + ((1.0 + x * x) / 2.0).ln() - 2.0 * x.atan()
            + std::f64::consts::FRAC_PI_2;
        assert!((psi_m(-1.0) - expected).abs() < 1e-12 && psi_m(0.0) == 0.0);
    }

    #[test]
    fn inside_a_canopy_the_wind_decays_exponentially_from_its_top() {
        let crop = SurfaceLayer {
            roughness_length_m: 0.05,
            displacement_height_m: 0.35,
            canopy_height_m: 0.5,
            canopy_attenuation: 2.5,
            ..layer()
        }
        .wind();
        let top = crop.speed_at_height(0.5);
        assert!(top > 0.0);
        // Continuous at the top, and exp(-a/2) of it half way down.
        assert!((crop.speed_at_height(0.5 - 1e-9) - top).abs() < 1e-6);
        assert!((crop.speed_at_height(0.25) / top - (-1.25f64).exp()).abs() < 1e-12);
        assert_eq!(crop.speed_at_height(0.0), 0.0);
        assert!((crop.speed_at_height(2.0) - 3.0).abs() < 1e-12);
    }
}
