//! A body's motion over a run: its pose sampled at a fixed interval from time zero, and
//! interpolated in between (translation lerped, rotation slerped), as a renderer's animated
//! transform. Prescribed motions and rapier's steps both end up as a track, so the flights
//! see one kind of moving body whatever moved it.

use crate::Vec3;
use parry3d_f64::math::Pose;

/// Poses at times `k * interval_s`, k = 0, 1, ...; held at the last sample after it.
#[derive(Clone, Debug, PartialEq)]
pub struct Track {
    interval_s: f64,
    poses: Vec<Pose>,
}

impl Track {
    /// A track of `poses` sampled every `interval_s` (> 0) from time zero.
    ///
    /// # Panics
    /// On no poses, or an interval that is not positive and finite.
    pub fn new(interval_s: f64, poses: Vec<Pose>) -> Self {
        assert!(!poses.is_empty(), "a track has at least one pose");
        assert!(interval_s > 0.0 && interval_s.is_finite(), "bad track interval {interval_s}");
        Self { interval_s, poses }
    }

    /// A body that stays at `pose`.
    pub fn still(pose: Pose) -> Self {
        Self { interval_s: 1.0, poses: vec![pose] }
    }

    /// Whether the body never moves.
    pub fn is_still(&self) -> bool {
        self.poses.windows(2).all(|w| w[0] == w[1])
    }

    pub fn interval_s(&self) -> f64 {
        self.interval_s
    }

    /// The samples, with their times.
    pub fn samples(&self) -> impl Iterator<Item = (f64, &Pose)> {
        self.poses.iter().enumerate().map(|(k, p)| (k as f64 * self.interval_s, p))
    }

    /// The sample interval holding `time_s` and how far into it the time lies.
    #[inline]
    fn locate(&self, time_s: f64) -> (usize, f64) {
        let s = (time_s / self.interval_s).max(0.0);
        let last = self.poses.len() - 1;
        let k = (s as usize).min(last);
        if k == last { (last, 0.0) } else { (k, s - k as f64) }
    }

    /// The body's pose at `time_s`.
    #[inline]
    pub fn pose_at(&self, time_s: f64) -> Pose {
        let (k, f) = self.locate(time_s);
        if f == 0.0 { self.poses[k] } else { self.poses[k].lerp(&self.poses[k + 1], f) }
    }

    /// The velocity, m/s, of the body's point `local` (in the body's frame) at `time_s`: its
    /// motion over the sample interval holding that time (zero after the last sample).
    pub fn point_velocity(&self, local: Vec3, time_s: f64) -> Vec3 {
        let (k, _) = self.locate(time_s);
        if k + 1 == self.poses.len() {
            return Vec3::ZERO;
        }
        let moved = self.poses[k + 1].transform_point(local) - self.poses[k].transform_point(local);
        moved / self.interval_s
    }

    /// The largest acceleration, m/s^2, of any of the body's points `local` over the track,
    /// from second differences of the samples: how far the body's path bends from a
    /// straight line within a step.
    pub fn largest_acceleration(&self, local: &[Vec3]) -> f64 {
        let h2 = self.interval_s * self.interval_s;
        self.poses
            .windows(3)
            .flat_map(|w| {
                local.iter().map(move |&p| {
                    let [a, b, c] = [0, 1, 2].map(|i| w[i].transform_point(p));
                    (a - 2.0 * b + c).length() / h2
                })
            })
            .fold(0.0, f64::max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use parry3d_f64::glamx::DQuat;

    #[test]
    fn a_track_interpolates_between_its_samples_and_holds_after_the_last() {
        let poses = vec![
            Pose::from_translation(Vec3::ZERO),
            Pose::from_parts(Vec3::new(1.0, 0.0, 0.0), DQuat::from_rotation_z(0.5)),
        ];
        let track = Track::new(0.1, poses);
        let mid = track.pose_at(0.05);
        assert!((mid.translation - Vec3::new(0.5, 0.0, 0.0)).length() < 1e-12);
        assert!((mid.rotation.angle_between(DQuat::from_rotation_z(0.25))).abs() < 1e-12);
        assert_eq!(track.pose_at(3.0), track.pose_at(0.1));
        assert_eq!(track.pose_at(-1.0), Pose::IDENTITY);
        assert!(
            (track.point_velocity(Vec3::ZERO, 0.05) - Vec3::new(10.0, 0.0, 0.0)).length() < 1e-9
        );
        assert_eq!(track.point_velocity(Vec3::ZERO, 0.2), Vec3::ZERO);
    }

    #[test]
    fn a_point_turning_at_constant_rate_accelerates_by_omega_squared_r() {
        let omega = 2.0;
        let interval_s = 1e-3;
        let poses = (0..100)
            .map(|k| Pose::from_rotation(DQuat::from_rotation_z(omega * k as f64 * interval_s)));
        let track = Track::new(interval_s, poses.collect());
        let a = track.largest_acceleration(&[Vec3::new(0.3, 0.0, 0.0)]);
        assert!((a / (omega * omega * 0.3) - 1.0).abs() < 1e-5, "{a}");
        assert!(!track.is_still() && Track::still(Pose::IDENTITY).is_still());
    }
}
