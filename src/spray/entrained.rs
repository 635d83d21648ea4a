//! The air the scene's fans entrain, placed in the world: each spraying nozzle's jet
//! ([`FanJet`], in the nozzle's frame) carried where its nozzle is, added to the wind.
//!
//! A jet is quasi-steady in its nozzle's frame: it follows a nozzle a body carries, and it is
//! swept by the air it moves through. The jet's air at a distance s left the orifice the
//! front's travel time tau(s) ago, and the air around it, relative to the nozzle (wind less
//! the nozzle's own motion), has since carried it across the fan's axis by that air times
//! tau(s): the jet is evaluated that far back. Along the axis the surrounding air does not
//! displace it (a co-flow is part of the jet the calibration solved). Without the sweep, a
//! boom travelling at 2 m/s moved its fines out of a jet that stayed upright beneath it and
//! the jet lost most of its effect on drift. It starts and stops with its nozzle: the air at
//! a distance s moves from when the jet's front reaches s after the nozzle opens until the
//! front of the still air reaches it after it closes.

use crate::Vec3;
use crate::geometry::{Track, World};
use crate::physics::{FanJet, Wind};
use crate::scene::Scene;
use parry3d_f64::glamx::DMat3;
use std::sync::Arc;

/// One nozzle's jet where the nozzle is.
#[derive(Clone, Debug)]
struct PlacedJet {
    jet: Arc<FanJet>,
    /// The orifice and the nozzle frame's rotation, in the carrier's frame.
    orifice: Vec3,
    rotation: DMat3,
    /// Its inverse, into the nozzle frame.
    into_nozzle: DMat3,
    window_s: [f64; 2],
    /// How far the jet reaches, m: beyond it a point is in still air.
    reach_m: f64,
}

/// The jets one carrier holds (the world's, or a body's): its pose is found once per point
/// for all of them, which on a boom of 40 nozzles is most of the cost.
#[derive(Clone, Debug)]
struct Carried<'w> {
    carrier: Option<&'w Track>,
    jets: Vec<PlacedJet>,
    /// When any of its jets blows: from the first spray window's start to the last one's
    /// end plus its front's travel over the jet's reach. Outside it the carrier's pose is
    /// not looked up (a drift trial's fines fly for minutes after the boom has passed; the
    /// pose's lookup was a sixth of the run).
    blowing_s: [f64; 2],
}

/// Every spraying nozzle's jet.
#[derive(Clone, Debug)]
pub(crate) struct Jets<'w> {
    carried: Vec<Carried<'w>>,
}

impl PlacedJet {
    /// When the jet blows: its spray window, and after it the front's travel over its
    /// reach (the travel time is the table's, held beyond its last distance).
    fn blowing_s(&self) -> [f64; 2] {
        [self.window_s[0], self.window_s[1] + self.jet.front_time_s(self.jet.reach_m())]
    }
}

impl<'w> Carried<'w> {
    fn new(carrier: Option<&'w Track>, jet: PlacedJet) -> Self {
        Self { carrier, blowing_s: jet.blowing_s(), jets: vec![jet] }
    }

    fn add(&mut self, jet: PlacedJet) {
        let [start, end] = jet.blowing_s();
        self.blowing_s = [self.blowing_s[0].min(start), self.blowing_s[1].max(end)];
        self.jets.push(jet);
    }
}

impl<'w> Jets<'w> {
    /// The scene's jets, when it names `entrained_air`.
    pub fn of(scene: &Scene, world: &'w World) -> Option<Self> {
        let jets = scene.jets.as_ref()?;
        let mut carried: Vec<Carried<'w>> = Vec::new();
        for (n, nozzle) in scene.nozzles.iter().enumerate() {
            let body = scene.nozzle_bodies[n];
            let placed = PlacedJet {
                jet: jets[n].clone(),
                orifice: nozzle.position,
                rotation: nozzle.orientation,
                into_nozzle: nozzle.orientation.transpose(),
                window_s: scene.spray_windows_s[n],
                reach_m: 2.0 * jets[n].reach_m(),
            };
            let carrier = body.map(|b| world.track(b));
            let same = |c: &&mut Carried<'w>| match (c.carrier, carrier) {
                (None, None) => true,
                (Some(a), Some(b)) => std::ptr::eq(a, b),
                _ => false,
            };
            match carried.iter_mut().find(same) {
                Some(c) => c.add(placed),
                None => carried.push(Carried::new(carrier, placed)),
            }
        }
        Some(Self { carried })
    }

    /// The jets' air at `p` at time `t`, m/s, in the air `ambient` that sweeps them.
    #[inline]
    pub(super) fn velocity_at(&self, p: Vec3, t: f64, ambient: Vec3) -> Vec3 {
        let mut sum = Vec3::ZERO;
        for c in &self.carried {
            if t < c.blowing_s[0] || t > c.blowing_s[1] {
                continue;
            }
            let (at, turn) = match c.carrier {
                None => (p, DMat3::IDENTITY),
                Some(track) => {
                    let pose = track.pose_at(t);
                    (pose.inverse_transform_point(p), DMat3::from_quat(pose.rotation))
                }
            };
            for j in &c.jets {
                if t < j.window_s[0] {
                    continue;
                }
                let local = at - j.orifice;
                let s = local.length();
                if s >= j.reach_m {
                    continue;
                }
                let moving =
                    c.carrier.map_or(Vec3::ZERO, |track| track.point_velocity(j.orifice, t));
                let back = turn * j.rotation;
                let axis = back.col(2);
                let relative = ambient - moving;
                // Carried across the axis, in the nozzle frame, per second of the jet's travel.
                let drift = back.transpose() * (relative - relative.dot(axis) * axis);
                let here = j.into_nozzle * local;
                // The air at `p` left the orifice tau(s*) ago, s* its distance along the jet
                // before it was carried: two fixed-point steps, from s (an overestimate).
                let first = here - drift * j.jet.front_time_s(s);
                let travelled = j.jet.front_time_s(first.length());
                if t < j.window_s[0] + travelled || t > j.window_s[1] + travelled {
                    continue;
                }
                let swept = here - drift * travelled;
                let air = j.jet.velocity_at(swept);
                if air != Vec3::ZERO {
                    sum += back * air;
                }
            }
        }
        sum
    }
}

/// A wind with the fans' jets added.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Entrained<'a, W> {
    pub wind: W,
    pub jets: &'a Jets<'a>,
}

impl<W: Wind> Wind for Entrained<'_, W> {
    #[inline]
    fn velocity_at(&self, position: Vec3, time_s: f64) -> Vec3 {
        let ambient = self.wind.velocity_at(position, time_s);
        ambient + self.jets.velocity_at(position, time_s, ambient)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::UniformWind;

    /// One still nozzle at the origin spraying down, its fan along Y, open from time 0 on.
    fn jets() -> Jets<'static> {
        let half = 55f64.to_radians();
        let angles: Vec<f64> = (0..23).map(|j| -half + 2.0 * half * j as f64 / 22.0).collect();
        let distances: Vec<f64> = (0..30).map(|k| 0.03 * 100f64.powf(k as f64 / 29.0)).collect();
        let momentum: Vec<Vec<f64>> = angles
            .iter()
            .map(|_| distances.iter().map(|s| 0.2 * (s / 0.3).min(1.0)).collect())
            .collect();
        let jet = Arc::new(FanJet::new(angles, distances, &momentum, 1.204));
        let placed = PlacedJet {
            reach_m: 2.0 * jet.reach_m(),
            jet,
            orifice: Vec3::ZERO,
            rotation: DMat3::IDENTITY,
            into_nozzle: DMat3::IDENTITY,
            window_s: [0.0, f64::INFINITY],
        };
        Jets { carried: vec![Carried::new(None, placed)] }
    }

    fn air(wind: Vec3, p: Vec3) -> Vec3 {
        let jets = jets();
        let w = Entrained { wind: UniformWind(wind), jets: &jets };
        w.velocity_at(p, 10.0) - wind
    }

    #[test]
    fn a_cross_wind_sweeps_the_jet_downwind_by_its_travel_time() {
        let jets = jets();
        let jet = &jets.carried[0].jets[0].jet;
        let depth = 0.4;
        let still = air(Vec3::ZERO, Vec3::new(0.0, 0.0, -depth)).length();
        assert!(still > 1.0, "the jet's centre line: {still} m/s");
        // Across the thin fan, the strongest air at this depth lies downwind, where the
        // wind has carried the jet's air in the time it took to get there.
        let wind = Vec3::new(2.0, 0.0, 0.0);
        let line = (0..1000).map(|i| Vec3::new(1e-3 * i as f64, 0.0, -depth));
        let (peak, strongest) = line
            .map(|p| (p, air(wind, p).length()))
            .fold((Vec3::ZERO, 0.0), |a, b| if b.1 > a.1 { b } else { a });
        let carried = wind.x * jet.front_time_s(depth);
        assert!(carried > 0.05, "carried {carried} m");
        assert!(
            (peak.x - carried).abs() < 0.02 * carried,
            "peak at {} m, carried {carried} m",
            peak.x
        );
        // It is the centre line's air, carried: as strong as in still air.
        assert!((strongest / still - 1.0).abs() < 0.02, "{strongest} against {still} m/s");
        // A co-flow along the axis does not move it.
        let centre = Vec3::new(0.0, 0.0, -depth);
        assert_eq!(air(Vec3::new(0.0, 0.0, -0.9), centre), air(Vec3::ZERO, centre));
    }
}
