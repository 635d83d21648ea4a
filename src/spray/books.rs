//! The deposit books: where every droplet's volume ended, kept in exact integer units.
//!
//! Volumes are counted in cubic nanometres (1e-27 m3) as u128, so adding is exact and
//! associative: books filled in any order, on any number of threads or in separate shards,
//! merge to the same bits, and the fates add up to the emitted volume exactly.

use super::{Birth, Fate, Outcome};
use std::ops::{Add, AddAssign};

/// A liquid volume in exact integer units of 1e-27 m3.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord)]
pub struct Volume(u128);

const M3_PER_UNIT: f64 = 1e-27;

impl Volume {
    /// The nearest representable volume; `m3` must be finite and non-negative.
    pub fn from_m3(m3: f64) -> Self {
        Volume((m3 / M3_PER_UNIT).round() as u128)
    }

    pub fn m3(self) -> f64 {
        self.0 as f64 * M3_PER_UNIT
    }

    /// `self - other`, or zero when `other` is larger.
    pub fn saturating_sub(self, other: Volume) -> Volume {
        Volume(self.0.saturating_sub(other.0))
    }

    /// `self / whole`, never above 1 when `self <= whole` (both are rounded the same way).
    pub fn ratio(self, whole: Volume) -> f64 {
        self.0 as f64 / whole.0 as f64
    }
}

impl Add for Volume {
    type Output = Volume;
    fn add(self, rhs: Volume) -> Volume {
        Volume(self.0 + rhs.0)
    }
}

impl AddAssign for Volume {
    fn add_assign(&mut self, rhs: Volume) {
        self.0 += rhs.0;
    }
}

/// Volume and droplet count of one account.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Tally {
    pub volume: Volume,
    pub droplets: u64,
}

impl Tally {
    fn add(&mut self, volume: Volume) {
        self.volume += volume;
        self.droplets += 1;
    }

    fn merge(&mut self, other: &Tally) {
        self.volume += other.volume;
        self.droplets += other.droplets;
    }
}

/// Film on one triangle, split by the side it was hit from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TriangleDeposit {
    pub front: Tally,
    pub back: Tally,
}

impl TriangleDeposit {
    pub fn total(&self) -> Tally {
        let mut t = self.front;
        t.merge(&self.back);
        t
    }
}

/// Every fate's account, per target and per triangle.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Books {
    pub emitted: Tally,
    pub ground: Tally,
    pub left_domain: Tally,
    pub airborne: Tally,
    pub targets: Vec<Tally>,
    pub triangles: Vec<TriangleDeposit>,
}

impl Books {
    pub fn new(targets: usize, triangles: usize) -> Self {
        Self {
            emitted: Tally::default(),
            ground: Tally::default(),
            left_domain: Tally::default(),
            airborne: Tally::default(),
            targets: vec![Tally::default(); targets],
            triangles: vec![TriangleDeposit::default(); triangles],
        }
    }

    /// Books one droplet's birth and its single fate.
    pub fn record(&mut self, birth: &Birth, outcome: &Outcome) {
        let v = birth.volume;
        self.emitted.add(v);
        match outcome.fate {
            Fate::Deposited { target, triangle, backface } => {
                self.targets[target as usize].add(v);
                let t = &mut self.triangles[triangle as usize];
                if backface { t.back.add(v) } else { t.front.add(v) }
            }
            Fate::Ground => self.ground.add(v),
            Fate::LeftDomain => self.left_domain.add(v),
            Fate::Airborne => self.airborne.add(v),
        }
    }

    /// Adds another book of the same scene; exact, so the order of merges does not matter.
    pub fn merge(mut self, other: &Books) -> Self {
        self.emitted.merge(&other.emitted);
        self.ground.merge(&other.ground);
        self.left_domain.merge(&other.left_domain);
        self.airborne.merge(&other.airborne);
        self.targets.iter_mut().zip(&other.targets).for_each(|(a, b)| a.merge(b));
        for (a, b) in self.triangles.iter_mut().zip(&other.triangles) {
            a.front.merge(&b.front);
            a.back.merge(&b.back);
        }
        self
    }

    /// All deposits on targets together.
    pub fn deposited(&self) -> Tally {
        let mut t = Tally::default();
        self.targets.iter().for_each(|x| t.merge(x));
        t
    }

    /// |emitted - sum of fates| / emitted, from the exact books converted once to f64.
    pub fn mass_balance_rel_error(&self) -> f64 {
        let fates = self.deposited().volume
            + self.ground.volume
            + self.left_domain.volume
            + self.airborne.volume;
        let (e, f) = (self.emitted.volume.m3(), fates.m3());
        if e == 0.0 { 0.0 } else { (e - f).abs() / e }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Vec3;

    fn droplet(i: u32) -> (Birth, Outcome) {
        let fate = match i % 4 {
            0 => Fate::Deposited { target: i % 2, triangle: i % 7, backface: i.is_multiple_of(3) },
            1 => Fate::Ground,
            2 => Fate::LeftDomain,
            _ => Fate::Airborne,
        };
        let birth = Birth {
            nozzle: 0,
            time_s: 0.0,
            position: Vec3::ZERO,
            velocity: Vec3::ZERO,
            diameter_m: 1e-4,
            volume: Volume::from_m3(1e-12 * (1.0 + (i as f64).sin().abs())),
        };
        let outcome = Outcome {
            fate,
            time_s: 1.0,
            position: Vec3::ZERO,
            steps: 1,
            rejected_steps: 0,
            stopped: false,
            diverged: false,
        };
        (birth, outcome)
    }

    fn book(range: impl Iterator<Item = u32>) -> Books {
        let mut b = Books::new(2, 7);
        for i in range {
            let (birth, outcome) = droplet(i);
            b.record(&birth, &outcome);
        }
        b
    }

    #[test]
    fn shards_merge_to_the_same_books_in_any_order() {
        let whole = book(0..1000);
        let (a, b, c) = (book(0..137), book(137..600), book(600..1000));
        assert_eq!(a.clone().merge(&b).merge(&c), whole);
        assert_eq!(c.merge(&a).merge(&b), whole);
        assert_eq!(whole.emitted.droplets, 1000);
        assert_eq!(whole.mass_balance_rel_error(), 0.0);
    }
}
