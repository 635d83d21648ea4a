//! The air a flat fan drags with it: a plane turbulent jet in the fan's plane whose momentum
//! flux is the momentum the droplets have lost to the air.
//!
//! The Silsoe spray model (Miller and Hadfield 1989, J. Agric. Eng. Res. 42:135) treats the
//! air a fan entrains as a two-dimensional jet driven by the droplets' momentum; this is that
//! idea with the self-similar plane jet of Goertler (1942; Schlichting, Boundary-Layer Theory,
//! ch. 22): u = u_c sech^2(sigma x / s), sigma = 7.67, u_c^2 = (3 sigma / 4) J / (rho_a s)
//! for a momentum flux J per unit length of the jet. A fan is a wedge of such jets: at the
//! distance s from the orifice and the angle psi along the fan, the length of the fan is
//! s dpsi, so J = G(psi, s) / s with G the momentum per unit fan angle that the droplets have
//! given the air within s, N/rad. So u_c = sqrt(3 sigma G / (4 rho_a)) / s, radial, and the
//! jet carries exactly G: its momentum budget closes by construction (tested against a
//! quadrature of rho u^2 over a sphere).
//!
//! Everything here is in the nozzle frame (the fan along Y, spraying along -Z, the orifice at
//! the origin) and steady; where the jet starts and stops with its nozzle is the caller's.

use crate::Vec3;

/// Goertler's spreading parameter of the plane jet (half width 0.881 s / sigma = 0.115 s).
pub const JET_SPREAD: f64 = 7.67;

/// Beyond this many half widths across the fan the jet is taken as still air
/// (sech^2(4) = 0.0013).
const ACROSS_REACH: f64 = 4.0;

/// The jet of one nozzle model: its strength tabulated over angle along the fan and
/// distance from the orifice.
#[derive(Clone, Debug, PartialEq)]
pub struct FanJet {
    /// Angles along the fan from the downward vertical, rad: evenly spaced, increasing.
    angles_rad: Vec<f64>,
    /// Distances from the orifice, m: a geometric series from the breakup distance.
    distances_m: Vec<f64>,
    /// G(psi_j, s_k), N/rad, row j holding every distance.
    momentum_n_per_rad: Vec<f64>,
    /// sqrt(3 sigma G / (4 rho_a)), m2/s: the centre plane's speed times s.
    strength: Vec<f64>,
    /// When the jet's front reaches each distance after the nozzle opens, s.
    front_s: Vec<f64>,
    /// tan of the first and last angle: the fan's edges as slopes |y| / -z, so that a point
    /// outside them is found without an arc tangent (a boom's 40 jets share one plane).
    edge_slopes: [f64; 2],
}

impl FanJet {
    /// A jet from the momentum per fan angle the droplets have given the air within each
    /// distance: `momentum[j][k]` at `angles_rad[j]` (evenly spaced, increasing) and
    /// `distances_m[k]` (a geometric series, at least two). Negative momentum (air that
    /// would have to push the droplets) is none.
    pub fn new(
        angles_rad: Vec<f64>,
        distances_m: Vec<f64>,
        momentum: &[Vec<f64>],
        air_density_kg_m3: f64,
    ) -> Self {
        debug_assert!(angles_rad.len() >= 2 && distances_m.len() >= 2);
        debug_assert!(momentum.len() == angles_rad.len());
        let momentum_n_per_rad: Vec<f64> = momentum.iter().flatten().map(|g| g.max(0.0)).collect();
        let c = 0.75 * JET_SPREAD / air_density_kg_m3;
        let strength: Vec<f64> = momentum_n_per_rad.iter().map(|g| (c * g).sqrt()).collect();
        let slope = |psi: f64| {
            if psi.abs() < std::f64::consts::FRAC_PI_2 {
                psi.tan()
            } else {
                psi.signum() * f64::INFINITY
            }
        };
        let edge_slopes = [slope(angles_rad[0]), slope(angles_rad[angles_rad.len() - 1])];
        let mut jet = Self {
            angles_rad,
            distances_m,
            momentum_n_per_rad,
            strength,
            front_s: Vec::new(),
            edge_slopes,
        };
        // The front travels at the centre line's speed where the fan is strongest.
        let n = jet.distances_m.len();
        let fastest = |k: usize| {
            (0..jet.angles_rad.len()).map(|j| jet.strength[j * n + k]).fold(0.0, f64::max)
                / jet.distances_m[k]
        };
        let mut front = vec![0.0; n];
        for k in 1..n {
            let speed = 0.5 * (fastest(k - 1) + fastest(k));
            let ds = jet.distances_m[k] - jet.distances_m[k - 1];
            front[k] = front[k - 1] + if speed > 0.0 { ds / speed } else { f64::INFINITY };
        }
        jet.front_s = front;
        jet
    }

    pub fn angles_rad(&self) -> &[f64] {
        &self.angles_rad
    }

    pub fn distances_m(&self) -> &[f64] {
        &self.distances_m
    }

    /// The farthest distance the table reaches, m: beyond it no droplet gives the air more,
    /// and the jet carries on with the momentum it has.
    pub fn reach_m(&self) -> f64 {
        self.distances_m[self.distances_m.len() - 1]
    }

    /// G at angle row `j` and distance `s_m`, interpolated in ln s, N/rad.
    pub fn momentum_n_per_rad(&self, j: usize, s_m: f64) -> f64 {
        self.along(&self.momentum_n_per_rad, j, s_m)
    }

    /// The jet's whole momentum flux through the sphere of radius `s_m`, N: G integrated
    /// over the fan's angle (trapezoids between the table's angles).
    pub fn momentum_flux_n(&self, s_m: f64) -> f64 {
        let h = self.angles_rad[1] - self.angles_rad[0];
        let g: Vec<f64> =
            (0..self.angles_rad.len()).map(|j| self.momentum_n_per_rad(j, s_m)).collect();
        h * (g.iter().sum::<f64>() - 0.5 * (g[0] + g[g.len() - 1]))
    }

    /// When the jet's front reaches `s_m` after the nozzle opens, s.
    pub fn front_time_s(&self, s_m: f64) -> f64 {
        let (k, t) = self.cell(s_m);
        self.front_s[k] + t * (self.front_s[k + 1] - self.front_s[k])
    }

    /// The jet's velocity at `p` in the nozzle frame, m/s; still air above the orifice,
    /// before breakup, beyond the fan's edges and far across it.
    #[inline]
    pub fn velocity_at(&self, p: Vec3) -> Vec3 {
        let s = p.length();
        if -p.z <= 0.0 || s <= self.distances_m[0] {
            return Vec3::ZERO;
        }
        let across = JET_SPREAD * p.x / s;
        if across.abs() >= ACROSS_REACH
            || p.y <= self.edge_slopes[0] * -p.z
            || p.y >= self.edge_slopes[1] * -p.z
        {
            return Vec3::ZERO;
        }
        let psi = p.y.atan2(-p.z);
        let (first, last) = (self.angles_rad[0], self.angles_rad[self.angles_rad.len() - 1]);
        if psi <= first || psi >= last {
            return Vec3::ZERO;
        }
        let step = (last - first) / (self.angles_rad.len() - 1) as f64;
        let u = (psi - first) / step;
        let j = (u as usize).min(self.angles_rad.len() - 2);
        let w = u - j as f64;
        let a =
            (1.0 - w) * self.along(&self.strength, j, s) + w * self.along(&self.strength, j + 1, s);
        let sech = 1.0 / across.cosh();
        p * (a * sech * sech / (s * s))
    }

    /// A row's value at `s_m`, interpolated in ln s within the table and held beyond it.
    #[inline]
    fn along(&self, table: &[f64], j: usize, s_m: f64) -> f64 {
        let n = self.distances_m.len();
        let (k, t) = self.cell(s_m);
        let row = &table[j * n..(j + 1) * n];
        row[k] + t * (row[k + 1] - row[k])
    }

    /// The table's cell holding `s_m` and the place in it, in [0, 1] (clamped at the ends).
    #[inline]
    fn cell(&self, s_m: f64) -> (usize, f64) {
        let n = self.distances_m.len();
        let (s0, s1) = (self.distances_m[0], self.distances_m[n - 1]);
        let u = ((s_m / s0).ln() / (s1 / s0).ln() * (n - 1) as f64).clamp(0.0, (n - 1) as f64);
        let k = (u as usize).min(n - 2);
        (k, u - k as f64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fan of 110 degrees that has given the air 0.2 N, evenly along its angle, by 0.3 m.
    fn jet() -> FanJet {
        let half = 55f64.to_radians();
        let angles: Vec<f64> = (0..23).map(|j| -half + 2.0 * half * j as f64 / 22.0).collect();
        let distances: Vec<f64> = (0..30).map(|k| 0.03 * 100f64.powf(k as f64 / 29.0)).collect();
        let momentum: Vec<Vec<f64>> = angles
            .iter()
            .map(|_| distances.iter().map(|s| 0.2 / (2.0 * half) * (s / 0.3).min(1.0)).collect())
            .collect();
        FanJet::new(angles, distances, &momentum, 1.204)
    }

    #[test]
    fn the_jet_carries_the_momentum_the_droplets_gave_it() {
        // rho u (u . n) over the sphere of radius s, by quadrature in the fan's angle and
        // across it, against the table's G integrated over the angle.
        let (jet, rho) = (jet(), 1.204);
        for s in [0.1, 0.3, 1.0] {
            let (n_psi, n_x) = (400, 400);
            let half = 55f64.to_radians();
            let x_reach = ACROSS_REACH * s / JET_SPREAD;
            let mut flux = 0.0;
            for a in 0..n_psi {
                let psi = -half + 2.0 * half * (a as f64 + 0.5) / n_psi as f64;
                for b in 0..n_x {
                    let x = -x_reach + 2.0 * x_reach * (b as f64 + 0.5) / n_x as f64;
                    let r = (s * s - x * x).sqrt();
                    let p = Vec3::new(x, r * psi.sin(), -r * psi.cos());
                    let u = jet.velocity_at(p);
                    // Area element on the sphere: s dpsi dx (to first order in x / s).
                    flux += rho
                        * u.dot(p / s)
                        * u.length()
                        * s
                        * (2.0 * half / n_psi as f64)
                        * (2.0 * x_reach / n_x as f64);
                }
            }
            let expected = jet.momentum_flux_n(s);
            let within = (flux / expected - 1.0).abs();
            // The sphere's curvature across the jet (x / s up to 0.5) and the ends of the
            // fan, where the angle table falls to its edge cells: 2 %.
            assert!(within < 0.02, "s = {s}: {flux} N against {expected} N");
        }
        assert!((jet.momentum_flux_n(1.0) - 0.2).abs() < 1e-9);
    }

    #[test]
    fn the_centre_line_speed_falls_as_one_over_the_distance_once_the_momentum_is_given() {
        let jet = jet();
        let centre = |s: f64| jet.velocity_at(Vec3::new(0.0, 0.0, -s)).length();
        assert!((centre(0.5) * 0.5 / (centre(1.0) * 1.0) - 1.0).abs() < 1e-6);
        // u_c = sqrt(3 sigma G / 4 rho) / s with G = 0.2 / (110 degrees).
        let g = 0.2 / 110f64.to_radians();
        let u = (0.75 * JET_SPREAD * g / 1.204).sqrt() / 0.5;
        assert!((centre(0.5) / u - 1.0).abs() < 1e-6, "{} {u}", centre(0.5));
        // Half of it at 0.881 s / sigma across the fan; none above the orifice or outside.
        let x = 0.881_373_587 * 0.5 / JET_SPREAD;
        let off = jet.velocity_at(Vec3::new(x, 0.0, -(0.25f64 - x * x).sqrt())).length();
        assert!((off / centre(0.5) - 0.5).abs() < 1e-3);
        assert_eq!(jet.velocity_at(Vec3::new(0.0, 0.0, 0.1)), Vec3::ZERO);
        assert_eq!(jet.velocity_at(Vec3::new(0.0, 0.6, -0.1)), Vec3::ZERO);
        // The front reaches farther later.
        assert!(jet.front_time_s(1.0) > jet.front_time_s(0.3) && jet.front_time_s(0.03) == 0.0);
    }
}
