//! The books: every figure a run reports, kept as accumulators that merge exactly.
//!
//! Volumes are counted in cubic nanometres (1e-27 m3), expected droplet numbers and stain
//! areas in equally fine fixed units, all as u128, so adding is exact and associative: books
//! filled in any order, on any number of threads or in separate shards, merge to the same
//! bits, and the fates add up to the emitted volume exactly. Distributions (spectra, flight
//! times, positions across a patternator) are histograms of such volumes, fine enough that
//! their quantiles differ from the droplets' own by less than a bin.

use super::{Birth, Fate, Impact, ImpactOutcome, Outcome, Parcel};
use crate::geometry::{CurtainCrossing, NO_ORGAN, World};
use crate::nozzle::Spectrum;
use crate::physics::Regime;
use crate::physics::sphere_volume_m3;
use crate::scene::{Field, GroundMap, Scene, Transverse};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::marker::PhantomData;
use std::ops::{Add, AddAssign};

/// The unit of an exact quantity, in SI.
pub trait Unit {
    const SI_PER_UNIT: f64;
}

/// A non-negative quantity in exact integer units.
pub struct Exact<U>(u128, PhantomData<U>);

/// 1e-27 m3.
#[derive(Debug)]
pub struct CubicNanometre;
impl Unit for CubicNanometre {
    const SI_PER_UNIT: f64 = 1e-27;
}

/// 1e-12 of a droplet: expected numbers of real droplets are fractional.
#[derive(Debug)]
pub struct PicoDroplet;
impl Unit for PicoDroplet {
    const SI_PER_UNIT: f64 = 1e-12;
}

/// 1e-18 m2 (a millionth of a square micrometre).
#[derive(Debug)]
pub struct SquareNanometreMilli;
impl Unit for SquareNanometreMilli {
    const SI_PER_UNIT: f64 = 1e-18;
}

/// 1e-36 m6: squares of the volumes simulated droplets stand for (1e-18 m3 and more, in
/// any run whose noise matters), for the sampling error of a sum of them.
#[derive(Debug)]
pub struct VolumeSquaredUnit;
impl Unit for VolumeSquaredUnit {
    const SI_PER_UNIT: f64 = 1e-36;
}

/// A liquid volume.
pub type Volume = Exact<CubicNanometre>;
/// A sum of squared volumes: the variance of a sum of droplets' volumes arriving at random.
pub type VolumeSquared = Exact<VolumeSquaredUnit>;
/// An expected number of real droplets.
pub type Droplets = Exact<PicoDroplet>;
/// An area of stains.
pub type StainArea = Exact<SquareNanometreMilli>;

impl<U> Clone for Exact<U> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<U> Copy for Exact<U> {}
impl<U> Default for Exact<U> {
    fn default() -> Self {
        Exact(0, PhantomData)
    }
}
impl<U> PartialEq for Exact<U> {
    fn eq(&self, other: &Self) -> bool {
        self.0 == other.0
    }
}
impl<U> Eq for Exact<U> {}
impl<U> PartialOrd for Exact<U> {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}
impl<U> Ord for Exact<U> {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.0.cmp(&other.0)
    }
}
impl<U> std::fmt::Debug for Exact<U> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} units", self.0)
    }
}

impl<U: Unit> Exact<U> {
    /// The nearest representable quantity; `si` must be finite and non-negative.
    #[inline]
    pub fn from_si(si: f64) -> Self {
        Exact((si / U::SI_PER_UNIT).round() as u128, PhantomData)
    }

    pub fn si(self) -> f64 {
        self.0 as f64 * U::SI_PER_UNIT
    }

    /// `self - other`, or zero when `other` is larger.
    pub fn saturating_sub(self, other: Self) -> Self {
        Exact(self.0.saturating_sub(other.0), PhantomData)
    }

    /// `n` times `self`, exactly.
    pub fn times(self, n: u64) -> Self {
        Exact(self.0 * n as u128, PhantomData)
    }

    /// `self` in `n` parts that add up to it exactly, the first ones one unit larger.
    pub fn parts(self, n: u32) -> impl Iterator<Item = Self> {
        let (each, over) = (self.0 / n as u128, self.0 % n as u128);
        (0..n as u128).map(move |k| Exact(each + u128::from(k < over), PhantomData))
    }

    /// `self / whole`, never above 1 when `self <= whole` (both are rounded the same way).
    pub fn ratio(self, whole: Self) -> f64 {
        self.0 as f64 / whole.0 as f64
    }
}

impl Volume {
    pub fn from_m3(m3: f64) -> Self {
        Self::from_si(m3)
    }

    /// The square, for the variance of sums of such volumes.
    #[inline]
    pub fn squared(self) -> VolumeSquared {
        VolumeSquared::from_si(self.m3() * self.m3())
    }

    pub fn m3(self) -> f64 {
        self.si()
    }
}

/// Adds `other` to `sums` element by element: how books of one layout merge.
fn add_each<U>(sums: &mut [Exact<U>], other: &[Exact<U>]) {
    sums.iter_mut().zip(other).for_each(|(a, b)| *a += *b);
}

/// A bin of `width` from `lo` holding `x`, values outside falling in the first or last of
/// `bins`.
#[inline]
fn bin_of(x: f64, lo: f64, width: f64, bins: usize) -> usize {
    (((x - lo) / width).floor().max(0.0) as usize).min(bins - 1)
}

// By the integer alone: a shard's books read back are the books it wrote.
impl<U> Serialize for Exact<U> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.0.serialize(s)
    }
}

impl<'de, U> Deserialize<'de> for Exact<U> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        u128::deserialize(d).map(|n| Exact(n, PhantomData))
    }
}

impl<U> Add for Exact<U> {
    type Output = Self;
    #[inline]
    fn add(self, rhs: Self) -> Self {
        Exact(self.0 + rhs.0, PhantomData)
    }
}

impl<U> AddAssign for Exact<U> {
    #[inline]
    fn add_assign(&mut self, rhs: Self) {
        self.0 += rhs.0;
    }
}

/// Volume and droplet count of one account.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Tally {
    pub volume: Volume,
    pub droplets: u64,
}

impl Tally {
    #[inline]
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
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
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

    /// Keeps at most `holds` of its film and of the liquid `running` onto it from above
    /// (poured on its `upper` side, the back when true); returns what runs on, exactly.
    /// Film taken off comes from both sides in proportion.
    pub(super) fn hold(&mut self, holds: Volume, running: Volume, upper: bool) -> Volume {
        let own = self.front.volume.0 + self.back.volume.0;
        if own > holds.0 {
            let excess = own - holds.0;
            let (front, back) = (self.front.volume.0, self.back.volume.0);
            let share = (excess as f64 * (front as f64 / own as f64)).round() as u128;
            let from_front = share.clamp(excess.saturating_sub(back), front.min(excess));
            self.front.volume.0 -= from_front;
            self.back.volume.0 -= excess - from_front;
            return running + Exact(excess, PhantomData);
        }
        let taken = (holds.0 - own).min(running.0);
        self.pour(Exact(taken, PhantomData), upper);
        Exact(running.0 - taken, PhantomData)
    }

    /// Adds liquid that arrived as a film, not as droplets, on one side.
    pub(super) fn pour(&mut self, volume: Volume, back: bool) {
        if back { self.back.volume += volume } else { self.front.volume += volume }
    }
}

/// Volumes over equal bins of a variable, for volume-weighted quantiles.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Histogram {
    lo: Bits,
    bin: Bits,
    volumes: Vec<Volume>,
    /// Values below `lo` when they are kept apart, and the value quantiles report for them.
    below: Option<(Volume, Bits)>,
}

/// An f64 kept by its bits, so that books compare exactly.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
struct Bits(u64);

impl Bits {
    fn of(x: f64) -> Self {
        Bits(x.to_bits())
    }
    fn get(self) -> f64 {
        f64::from_bits(self.0)
    }
}

impl Histogram {
    /// `bins` bins of `bin` from `lo`; values outside fall in the first or last bin.
    pub fn new(lo: f64, bin: f64, bins: usize) -> Self {
        let volumes = vec![Volume::default(); bins];
        Self { lo: Bits::of(lo), bin: Bits::of(bin), volumes, below: None }
    }

    /// As [`Histogram::new`], with the values below `lo` kept apart and reported as `floor`.
    pub fn with_floor(lo: f64, bin: f64, bins: usize, floor: f64) -> Self {
        Self { below: Some((Volume::default(), Bits::of(floor))), ..Self::new(lo, bin, bins) }
    }

    pub fn bins(&self) -> usize {
        self.volumes.len()
    }

    #[inline]
    fn index(&self, x: f64) -> usize {
        bin_of(x, self.lo.get(), self.bin.get(), self.volumes.len())
    }

    #[inline]
    fn add(&mut self, x: f64, volume: Volume) {
        if let Some((below, _)) = &mut self.below
            && x < self.lo.get()
        {
            *below += volume;
            return;
        }
        let i = self.index(x);
        self.volumes[i] += volume;
    }

    fn merge(&mut self, other: &Histogram) {
        add_each(&mut self.volumes, &other.volumes);
        if let (Some(a), Some(b)) = (&mut self.below, other.below) {
            a.0 += b.0;
        }
    }

    /// The value below which the fraction `p` of the volume lies, interpolated linearly
    /// within its bin; NaN when empty.
    pub fn quantile(&self, p: f64) -> f64 {
        let apart = self.below.map_or(Volume::default(), |b| b.0);
        let total: Volume = self.volumes.iter().fold(apart, |a, &v| a + v);
        if total == Volume::default() {
            return f64::NAN;
        }
        let target = p * total.m3();
        if let Some((_, floor)) = self.below
            && apart.m3() >= target
        {
            return floor.get();
        }
        let mut below = apart.m3();
        for (i, v) in self.volumes.iter().enumerate() {
            let v = v.m3();
            if v > 0.0 && below + v >= target {
                let within = ((target - below) / v).clamp(0.0, 1.0);
                return self.lo.get() + (i as f64 + within) * self.bin.get();
            }
            below += v;
        }
        self.lo.get() + self.volumes.len() as f64 * self.bin.get()
    }
}

/// One diameter class of a spectrum.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct SpectrumClass {
    pub volume: Volume,
    /// Real droplets the class's simulated droplets stand for.
    pub real: Droplets,
    pub simulated: u64,
}

/// A droplet spectrum in diameter classes of [`SpectrumBook::CLASS_M`].
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct SpectrumBook {
    pub classes: Vec<SpectrumClass>,
}

impl SpectrumBook {
    /// Width of a class: percentiles read off it are within a tenth of a micrometre.
    pub const CLASS_M: f64 = 0.1e-6;

    fn new(largest_diameter_m: f64) -> Self {
        let classes = (largest_diameter_m / Self::CLASS_M).floor() as usize + 1;
        Self { classes: vec![SpectrumClass::default(); classes] }
    }

    /// The spectrum of the classes that hold droplets, each at its centre.
    pub fn spectrum(&self) -> Spectrum {
        let held = (self.classes.iter().enumerate()).filter(|(_, c)| c.simulated > 0);
        let classes =
            held.map(|(i, c)| ((i as f64 + 0.5) * Self::CLASS_M, c.volume.m3(), c.real.si()));
        let simulated = self.classes.iter().map(|c| c.simulated as usize).sum();
        Spectrum::of_classes(classes, simulated)
    }

    #[inline]
    fn add(&mut self, diameter_m: f64, volume: Volume) {
        let i = ((diameter_m / Self::CLASS_M) as usize).min(self.classes.len() - 1);
        let c = &mut self.classes[i];
        c.volume += volume;
        c.real += Droplets::from_si(volume.m3() / sphere_volume_m3(diameter_m));
        c.simulated += 1;
    }

    fn merge(&mut self, other: &SpectrumBook) {
        for (a, b) in self.classes.iter_mut().zip(&other.classes) {
            a.volume += b.volume;
            a.real += b.real;
            a.simulated += b.simulated;
        }
    }
}

/// A droplet's diameter and flight time, ordered by diameter then time.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Flown {
    diameter: Bits,
    flight: Bits,
}

impl Flown {
    pub fn diameter_m(&self) -> f64 {
        self.diameter.get()
    }
    pub fn flight_s(&self) -> f64 {
        self.flight.get()
    }
    fn key(&self) -> (f64, f64) {
        (self.diameter.get(), self.flight.get())
    }
    fn larger(a: Flown, b: Flown) -> Flown {
        let (ka, kb) = (a.key(), b.key());
        if kb.0.total_cmp(&ka.0).then(kb.1.total_cmp(&ka.1)).is_gt() { b } else { a }
    }
    fn smaller(a: Flown, b: Flown) -> Flown {
        if Flown::larger(a, b) == a { b } else { a }
    }
}

/// Flight times of the droplets that reached one target.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ArrivalBook {
    pub largest: Option<Flown>,
    pub smallest: Option<Flown>,
    /// Volume by log10 of the flight time.
    pub flight_log10_s: Histogram,
}

/// Flight times are classed from 1 us, 1 000 classes a decade (0.23 % apart); shorter ones
/// (a target at the generation plane) count as instant.
const FLIGHT_LOG10_FROM: f64 = -6.0;
const FLIGHT_CLASSES_PER_DECADE: f64 = 1000.0;

impl ArrivalBook {
    fn new(end_time_s: f64) -> Self {
        let decades = (end_time_s.log10() - FLIGHT_LOG10_FROM).max(1.0);
        let bins = (decades * FLIGHT_CLASSES_PER_DECADE).ceil() as usize + 1;
        Self {
            largest: None,
            smallest: None,
            flight_log10_s: Histogram::with_floor(
                FLIGHT_LOG10_FROM,
                1.0 / FLIGHT_CLASSES_PER_DECADE,
                bins,
                f64::NEG_INFINITY,
            ),
        }
    }

    fn add(&mut self, diameter_m: f64, flight_s: f64, volume: Volume) {
        let f = Flown { diameter: Bits::of(diameter_m), flight: Bits::of(flight_s) };
        self.largest = Some(self.largest.map_or(f, |l| Flown::larger(l, f)));
        self.smallest = Some(self.smallest.map_or(f, |s| Flown::smaller(s, f)));
        self.flight_log10_s.add(flight_s.log10(), volume);
    }

    fn merge(&mut self, other: &ArrivalBook) {
        let pick = |a: Option<Flown>, b: Option<Flown>, f: fn(Flown, Flown) -> Flown| match (a, b) {
            (Some(a), Some(b)) => Some(f(a, b)),
            (a, b) => a.or(b),
        };
        self.largest = pick(self.largest, other.largest, Flown::larger);
        self.smallest = pick(self.smallest, other.smallest, Flown::smaller);
        self.flight_log10_s.merge(&other.flight_log10_s);
    }
}

/// The deposit on the patternator plate, gutter by gutter, and its spread across the fan.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TransverseBook {
    pub spec: Transverse,
    /// Index of the first gutter edge from the centre line, in gutter widths.
    pub first_gutter: i64,
    pub gutters: Vec<Volume>,
    /// Volume by distance from the centre line, m, in classes of at most 0.1 mm.
    pub across: Histogram,
}

impl TransverseBook {
    fn new(spec: &Transverse) -> Self {
        let w = spec.gutter_width_m;
        let half = 0.5 * spec.size_m[1];
        let first = (-half / w).floor() as i64;
        let last = (half / w).ceil() as i64;
        let classes = ((2.0 * half / 1e-4).ceil() as usize).clamp(1, 100_000);
        Self {
            spec: spec.clone(),
            first_gutter: first,
            gutters: vec![Volume::default(); (last - first) as usize],
            across: Histogram::new(-half, 2.0 * half / classes as f64, classes),
        }
    }

    fn add(&mut self, y_m: f64, volume: Volume) {
        let y = y_m - self.spec.center.y;
        let w = self.spec.gutter_width_m;
        let last = self.gutters.len() - 1;
        let i = ((y / w).floor() as i64 - self.first_gutter).max(0) as usize;
        self.gutters[i.min(last)] += volume;
        self.across.add(y, volume);
    }

    fn merge(&mut self, other: &TransverseBook) {
        add_each(&mut self.gutters, &other.gutters);
        self.across.merge(&other.across);
    }
}

/// The ground's deposit, cell by cell.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GroundBook {
    pub map: GroundMap,
    /// Row by row along Y, each along X.
    pub cells: Vec<Tally>,
    /// The squares of the volumes each cell got, in the order of `cells`.
    pub squares: Vec<VolumeSquared>,
}

impl GroundBook {
    fn new(map: &GroundMap) -> Self {
        let n = map.cells[0] * map.cells[1];
        Self {
            map: map.clone(),
            cells: vec![Tally::default(); n],
            squares: vec![Exact::default(); n],
        }
    }

    #[inline]
    fn add(&mut self, x_m: f64, y_m: f64, volume: Volume) {
        let m = &self.map;
        let index = |v: f64, axis: usize| bin_of(v, m.min_m[axis], m.cell_m, m.cells[axis]);
        let cell = index(y_m, 1) * m.cells[0] + index(x_m, 0);
        self.cells[cell].add(volume);
        self.squares[cell] += volume.squared();
    }

    fn merge(&mut self, other: &GroundBook) {
        self.cells.iter_mut().zip(&other.cells).for_each(|(a, b)| a.merge(b));
        add_each(&mut self.squares, &other.squares);
    }
}

/// How deposition over time is laid out: intervals from time zero, and the ground's
/// rectangles ([min, max] of [x, y]) reported apart.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DepositionLayout {
    pub interval_s: f64,
    pub intervals: usize,
    pub regions: Vec<[[f64; 2]; 2]>,
}

/// The dose that arrived in each interval, region by region: every target, the ground, then
/// the ground's rectangles (region-major).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DepositionBook {
    pub layout: DepositionLayout,
    pub arrived: Vec<Volume>,
}

impl DepositionBook {
    fn new(layout: &DepositionLayout, targets: usize) -> Self {
        let regions = targets + 1 + layout.regions.len();
        Self {
            layout: layout.clone(),
            arrived: vec![Volume::default(); regions * layout.intervals],
        }
    }

    #[inline]
    fn add(&mut self, region: usize, time_s: f64, volume: Volume) {
        let n = self.layout.intervals;
        let i = bin_of(time_s, 0.0, self.layout.interval_s, n);
        self.arrived[region * n + i] += volume;
    }

    /// A droplet on the ground at `position`, in the ground's region and every rectangle
    /// that holds it; the ground is region `ground`.
    fn land(&mut self, ground: usize, time_s: f64, x: f64, y: f64, volume: Volume) {
        self.add(ground, time_s, volume);
        for k in 0..self.layout.regions.len() {
            let [lo, hi] = self.layout.regions[k];
            if x >= lo[0] && x < hi[0] && y >= lo[1] && y < hi[1] {
                self.add(ground + 1 + k, time_s, volume);
            }
        }
    }

    fn merge(&mut self, other: &DepositionBook) {
        add_each(&mut self.arrived, &other.arrived);
    }
}

/// How a drift trial's collectors are laid out in the books.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DriftLayout {
    /// The ground's deposit along the wind in bins of `bin_m` from `x0_m`, summed across it.
    pub x0_m: f64,
    pub bin_m: f64,
    pub bins: usize,
    pub masts: usize,
    pub bands: usize,
}

/// A drift trial's collectors: the ground's deposit along the wind, summed over the track's
/// whole length, and the net dose through each band of each mast's curtains. Both keep the
/// sums of squares of what each droplet put there, for their sampling errors.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DriftBook {
    pub layout: DriftLayout,
    pub line: Vec<Volume>,
    pub line_squares: Vec<VolumeSquared>,
    /// Mast by mast, band by band: the dose carried through downwind, and back upwind.
    pub downwind: Vec<Volume>,
    pub upwind: Vec<Volume>,
    /// The squares of each droplet's net dose through each band.
    pub flux_squares: Vec<VolumeSquared>,
}

impl DriftBook {
    fn new(layout: &DriftLayout) -> Self {
        let bands = layout.masts * layout.bands;
        Self {
            layout: layout.clone(),
            line: vec![Volume::default(); layout.bins],
            line_squares: vec![Exact::default(); layout.bins],
            downwind: vec![Volume::default(); bands],
            upwind: vec![Volume::default(); bands],
            flux_squares: vec![Exact::default(); bands],
        }
    }

    #[inline]
    fn land(&mut self, x_m: f64, volume: Volume) {
        let l = &self.layout;
        let bin = bin_of(x_m, l.x0_m, l.bin_m, l.bins);
        self.line[bin] += volume;
        self.line_squares[bin] += volume.squared();
    }

    /// Books one droplet's crossings by their net count per band; empties `crossings`.
    fn cross(&mut self, volume: Volume, crossings: &mut Vec<CurtainCrossing>) {
        crossings.sort_unstable_by_key(|c| (c.mast, c.band));
        for same in crossings.chunk_by(|a, b| (a.mast, a.band) == (b.mast, b.band)) {
            let down = same.iter().filter(|c| c.downwind).count() as i64;
            let net = 2 * down - same.len() as i64;
            let at = same[0].mast as usize * self.layout.bands + same[0].band as usize;
            let n = net.unsigned_abs();
            if net > 0 {
                self.downwind[at] += volume.times(n);
            } else if net < 0 {
                self.upwind[at] += volume.times(n);
            }
            let carried = volume.m3() * n as f64;
            self.flux_squares[at] += VolumeSquared::from_si(carried * carried);
        }
        crossings.clear();
    }

    fn merge(&mut self, other: &DriftBook) {
        add_each(&mut self.line, &other.line);
        add_each(&mut self.line_squares, &other.line_squares);
        add_each(&mut self.downwind, &other.downwind);
        add_each(&mut self.upwind, &other.upwind);
        add_each(&mut self.flux_squares, &other.flux_squares);
    }
}

/// What reached one organ: the real droplets it stands for, and their stains.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct OrganBook {
    pub real: Droplets,
    pub stains: StainArea,
    pub simulated: u64,
    /// The squares of the doses that reached it, for the sampling error of its volume.
    pub squares: VolumeSquared,
    /// The dose that landed on its upper side and on its lower side, as it landed (an
    /// instanced canopy's organ has no film books of its own to read them from).
    pub upper: Volume,
    pub lower: Volume,
}

/// What left one surface at its impacts, as sprayed: droplets that bounced off, and the
/// part of shattered droplets that their daughters carried away.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Rebounds {
    pub bounced: Tally,
    /// The daughters' dose, and how many daughters.
    pub shattered: Tally,
    /// The droplets that shattered on it.
    pub shatters: u64,
}

impl Rebounds {
    fn merge(&mut self, other: &Rebounds) {
        self.bounced.merge(&other.bounced);
        self.shattered.merge(&other.shattered);
        self.shatters += other.shatters;
    }
}

/// One impact as judged, for the figure of the regimes.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ImpactSample {
    /// The droplet's number in the run, which orders the samples.
    pub droplet: u32,
    pub weber: f64,
    pub ohnesorge: f64,
    pub regime: RegimeKind,
}

/// A regime without its figures.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
pub enum RegimeKind {
    Adheres,
    Bounces,
    Shatters,
}

/// What the impacts did, per target and per organ, with the first droplets' impacts.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ImpactBook {
    pub targets: Vec<Rebounds>,
    pub organs: Vec<Rebounds>,
    /// Every impact of every `sample_every`-th droplet, in their order: about
    /// [`IMPACT_SAMPLES`] droplets spread over the whole run.
    pub samples: Vec<ImpactSample>,
    sample_every: u32,
}

/// About how many droplets' impacts are drawn on the figure of the regimes.
pub const IMPACT_SAMPLES: u32 = 8000;

impl ImpactBook {
    fn new(targets: usize, organs: usize, droplets: usize) -> Self {
        Self {
            targets: vec![Rebounds::default(); targets],
            organs: vec![Rebounds::default(); organs],
            samples: Vec::new(),
            sample_every: droplets.div_ceil(IMPACT_SAMPLES as usize).max(1) as u32,
        }
    }

    fn merge(&mut self, other: &ImpactBook) {
        self.targets.iter_mut().zip(&other.targets).for_each(|(a, b)| a.merge(b));
        self.organs.iter_mut().zip(&other.organs).for_each(|(a, b)| a.merge(b));
        // Put in droplet order by `Books::merge`.
        self.samples.extend_from_slice(&other.samples);
    }
}

/// Liquid moved by runoff, as sprayed: off each organ (and target), onto each, and to the
/// ground. What ran off equals what ran on and what reached the ground, exactly.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct RunoffBook {
    pub off_targets: Vec<Volume>,
    pub on_targets: Vec<Volume>,
    pub off_organs: Vec<Volume>,
    pub on_organs: Vec<Volume>,
    pub ground: Volume,
}

/// The integrator's work.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Work {
    pub steps: u64,
    pub rejected_steps: u64,
    /// Stopped at the step limit before the end time (booked as airborne).
    pub stopped: Tally,
    /// Stopped because an explicit scheme blew up (booked as airborne).
    pub diverged: u64,
}

/// What the books are laid out for: the scene's targets, triangles and organs, and the
/// ranges its distributions span.
#[derive(Clone, Debug)]
pub struct BookLayout {
    pub targets: usize,
    pub triangles: usize,
    pub organs: usize,
    pub largest_diameter_m: f64,
    pub end_time_s: f64,
    pub transverse: Option<Transverse>,
    /// Stain diameter over droplet diameter.
    pub spread_factor: f64,
    /// Keep every droplet's birth and outcome (droplets.csv).
    pub keep_droplets: bool,
    pub ground_map: Option<GroundMap>,
    pub drift: Option<DriftLayout>,
    pub deposition: Option<DepositionLayout>,
    /// Book what impacts do: when the scene judges them.
    pub impacts: bool,
    /// Droplets the run flies.
    pub droplets: usize,
}

impl BookLayout {
    /// What the books of a run of `scene` hold, in its world.
    pub fn of(scene: &Scene, world: &World) -> Self {
        Self::sized(scene, world.film_count(), world.organs().len())
    }

    /// The books' layout for `scene` in a world of `triangles` film books in `organs`
    /// organs.
    pub(crate) fn sized(scene: &Scene, triangles: usize, organs: usize) -> Self {
        Self {
            targets: scene.targets.len(),
            triangles,
            organs,
            largest_diameter_m: scene.largest_diameter_m(),
            end_time_s: scene.end_time_s,
            transverse: scene.transverse.clone(),
            spread_factor: scene.spread_factor,
            keep_droplets: scene.keep_droplets,
            deposition: scene.deposition.as_ref().map(|d| DepositionLayout {
                interval_s: d.interval_s,
                intervals: (scene.end_time_s / d.interval_s).ceil() as usize,
                regions: d.regions.iter().map(|r| [r.min_m, r.max_m]).collect(),
            }),
            ground_map: scene.ground_map.clone(),
            drift: scene.field.as_ref().map(|f| DriftLayout {
                x0_m: scene.domain.min.x,
                bin_m: Field::LINE_BIN_M,
                bins: (scene.domain.size().x / Field::LINE_BIN_M).ceil() as usize,
                masts: f.masts_m.len(),
                bands: f.mast_bands as usize,
            }),
            impacts: scene.impacts.judged(),
            droplets: scene.droplets,
        }
    }
}

/// The liquid as the droplets met their fates, and what evaporated on the way. The other
/// accounts count the liquid as sprayed, the dose: what a tracer in it measures.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct LiquidBook {
    pub targets: Vec<Volume>,
    pub ground: Volume,
    pub left_domain: Volume,
    pub airborne: Volume,
    /// Evaporated from every droplet, those that evaporated to nothing included.
    pub vapour: Volume,
}

impl LiquidBook {
    fn merge(&mut self, other: &LiquidBook) {
        add_each(&mut self.targets, &other.targets);
        self.ground += other.ground;
        self.left_domain += other.left_domain;
        self.airborne += other.airborne;
        self.vapour += other.vapour;
    }

    /// All the liquid that met a fate, and the vapour: the emitted volume, exactly.
    pub fn total(&self) -> Volume {
        let fates = self.ground + self.left_domain + self.airborne + self.vapour;
        self.targets.iter().fold(fates, |a, &v| a + v)
    }
}

/// Every account of a run. Volumes are the liquid as sprayed (the dose a tracer measures)
/// except in `liquid`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Books {
    pub emitted: Tally,
    pub ground: Tally,
    pub left_domain: Tally,
    pub airborne: Tally,
    /// Droplets that evaporated to nothing, with the dose they carried into the air.
    pub evaporated: Tally,
    pub liquid: LiquidBook,
    pub targets: Vec<Tally>,
    pub triangles: Vec<TriangleDeposit>,
    pub organs: Vec<OrganBook>,
    /// The spectrum at the generation plane (as born), and that of each target's deposit.
    pub generation: SpectrumBook,
    pub deposited: Vec<SpectrumBook>,
    pub arrival: Vec<ArrivalBook>,
    pub transverse: Option<TransverseBook>,
    pub ground_map: Option<GroundBook>,
    /// A drift trial's collectors, in a field scene.
    pub drift: Option<DriftBook>,
    /// Deposition over time, when the scene asks for it.
    pub deposition: Option<DepositionBook>,
    /// The daughters of splashes: new droplets, with the dose they took from their parents.
    /// The fates count emitted droplets and daughters; their doses add up to the emitted.
    pub daughters: Tally,
    /// What impacts did, when the scene judges them.
    pub impacts: Option<ImpactBook>,
    /// What ran off, when a surface holds only so much (after the flights).
    pub runoff: Option<RunoffBook>,
    pub work: Work,
    /// Every droplet's birth and outcome, in birth order, when the layout keeps them.
    pub droplets: Option<Vec<(Birth, Outcome)>>,
    spread_factor: f64,
}

impl Books {
    pub fn new(layout: &BookLayout) -> Self {
        let spectrum = SpectrumBook::new(layout.largest_diameter_m);
        Self {
            emitted: Tally::default(),
            ground: Tally::default(),
            left_domain: Tally::default(),
            airborne: Tally::default(),
            evaporated: Tally::default(),
            liquid: LiquidBook {
                targets: vec![Volume::default(); layout.targets],
                ..LiquidBook::default()
            },
            targets: vec![Tally::default(); layout.targets],
            triangles: vec![TriangleDeposit::default(); layout.triangles],
            organs: vec![OrganBook::default(); layout.organs],
            deposited: vec![spectrum.clone(); layout.targets],
            generation: spectrum,
            arrival: vec![ArrivalBook::new(layout.end_time_s); layout.targets],
            transverse: layout.transverse.as_ref().map(TransverseBook::new),
            ground_map: layout.ground_map.as_ref().map(GroundBook::new),
            drift: layout.drift.as_ref().map(DriftBook::new),
            deposition: layout.deposition.as_ref().map(|d| DepositionBook::new(d, layout.targets)),
            daughters: Tally::default(),
            impacts: layout
                .impacts
                .then(|| ImpactBook::new(layout.targets, layout.organs, layout.droplets)),
            runoff: None,
            work: Work::default(),
            droplets: layout.keep_droplets.then(Vec::new),
            spread_factor: layout.spread_factor,
        }
    }

    /// Books one droplet's birth.
    pub fn record_birth(&mut self, birth: &Birth) {
        self.emitted.add(birth.volume);
        self.generation.add(birth.diameter_m, birth.volume);
    }

    /// Books one parcel's fate: a droplet's, or a piece's of it after a splash.
    pub fn record_end(&mut self, birth: &Birth, parcel: &Parcel, outcome: &Outcome, world: &World) {
        let v = parcel.dose;
        let d = outcome.diameter_m;
        let liquid = if d == parcel.dose_diameter_m {
            v
        } else {
            Volume::from_m3(v.m3() * (d / parcel.dose_diameter_m).powi(3))
        };
        self.liquid.vapour += v.saturating_sub(liquid);
        match outcome.fate {
            Fate::Deposited { target, triangle, backface } => {
                self.targets[target as usize].add(v);
                self.liquid.targets[target as usize] += liquid;
                let t = &mut self.triangles[world.film_of(triangle) as usize];
                if backface {
                    t.back.add(v)
                } else {
                    t.front.add(v)
                }
                self.deposited[target as usize].add(d, liquid);
                if let Some(book) = &mut self.deposition {
                    book.add(target as usize, outcome.time_s, v);
                }
                self.arrival[target as usize].add(d, outcome.time_s - birth.time_s, v);
                if let Some(tr) = &mut self.transverse
                    && tr.spec.target == target as usize
                {
                    tr.add(outcome.position.y, v);
                }
                let organ = world.organ_of(triangle);
                if organ != NO_ORGAN {
                    let real = parcel.real_droplets;
                    let stain = std::f64::consts::FRAC_PI_4 * (self.spread_factor * d).powi(2);
                    let o = &mut self.organs[organ as usize];
                    o.real += Droplets::from_si(real);
                    o.stains += StainArea::from_si(real * stain);
                    o.simulated += 1;
                    o.squares += v.squared();
                    match world.is_upper_side(triangle, backface) {
                        true => o.upper += v,
                        false => o.lower += v,
                    }
                }
            }
            Fate::Ground => {
                self.ground.add(v);
                self.liquid.ground += liquid;
                if let Some(map) = &mut self.ground_map {
                    map.add(outcome.position.x, outcome.position.y, v);
                }
                if let Some(drift) = &mut self.drift {
                    drift.land(outcome.position.x, v);
                }
                if let Some(book) = &mut self.deposition {
                    let p = outcome.position;
                    book.land(self.targets.len(), outcome.time_s, p.x, p.y, v);
                }
            }
            Fate::LeftDomain => {
                self.left_domain.add(v);
                self.liquid.left_domain += liquid;
            }
            Fate::Airborne => {
                self.airborne.add(v);
                self.liquid.airborne += liquid;
            }
            Fate::Evaporated => self.evaporated.add(v),
        }
        self.work.steps += outcome.steps as u64;
        self.work.rejected_steps += outcome.rejected_steps as u64;
        if outcome.diverged {
            self.work.diverged += 1;
        } else if outcome.stopped {
            self.work.stopped.add(v);
        }
        if let Some(droplets) = &mut self.droplets {
            // A splash's pieces each get a row under their droplet's number, with their dose.
            droplets.push((Birth { volume: v, ..*birth }, *outcome));
        }
    }

    /// Books one impact: the dose `thrown` off the surface, and the figure's sample.
    pub fn record_impact(
        &mut self,
        birth: &Birth,
        impact: &Impact,
        outcome: &ImpactOutcome,
        thrown: Volume,
    ) {
        let Some(book) = &mut self.impacts else { return };
        let organ = (impact.organ != NO_ORGAN).then_some(impact.organ as usize);
        let regime = match outcome.regime {
            Regime::Adheres => RegimeKind::Adheres,
            Regime::Bounces { .. } => RegimeKind::Bounces,
            Regime::Shatters { daughters } => {
                let daughters = Tally { volume: thrown, droplets: daughters as u64 };
                self.daughters.merge(&daughters);
                RegimeKind::Shatters
            }
        };
        let surfaces = [Some(&mut book.targets[impact.target as usize])]
            .into_iter()
            .chain([organ.map(|o| &mut book.organs[o])]);
        for r in surfaces.flatten() {
            match outcome.regime {
                Regime::Adheres => {}
                Regime::Bounces { .. } => r.bounced.add(thrown),
                Regime::Shatters { daughters } => {
                    r.shattered.merge(&Tally { volume: thrown, droplets: daughters as u64 });
                    r.shatters += 1;
                }
            }
        }
        if birth.index.is_multiple_of(book.sample_every) {
            book.samples.push(ImpactSample {
                droplet: birth.index,
                weber: outcome.weber,
                ohnesorge: outcome.ohnesorge,
                regime,
            });
        }
    }

    /// Books the curtains one droplet of dose `volume` crossed; empties `crossings`.
    pub fn record_crossings(&mut self, volume: Volume, crossings: &mut Vec<CurtainCrossing>) {
        match &mut self.drift {
            Some(drift) => drift.cross(volume, crossings),
            None => crossings.clear(),
        }
    }

    /// The droplets kept and the impacts sampled, in droplet order. A book holds them in the
    /// order its droplets met their fates, and a flight loop flies several droplets at once;
    /// a merge appends another book's. Stable: one droplet's own (its impacts, its parcels)
    /// are in one book, and stay in the order they happened.
    pub fn in_droplet_order(mut self) -> Self {
        if let Some(impacts) = &mut self.impacts {
            impacts.samples.sort_by_key(|s| s.droplet);
        }
        if let Some(droplets) = &mut self.droplets {
            droplets.sort_by_key(|(birth, _)| birth.index);
        }
        self
    }

    /// Adds another book of the same layout; exact, so the order of merges does not matter.
    pub fn merge(mut self, other: Books) -> Self {
        // Every field named, none skipped by `..`: a new account does not compile until it
        // says how it merges. Runoff happens once, after the merge; the spread factor is
        // the scene's.
        let Books {
            emitted,
            ground,
            left_domain,
            airborne,
            evaporated,
            liquid,
            targets,
            triangles,
            organs,
            generation,
            deposited,
            arrival,
            transverse,
            ground_map,
            drift,
            deposition,
            daughters,
            impacts,
            runoff: _,
            work,
            droplets,
            spread_factor: _,
        } = other;
        self.emitted.merge(&emitted);
        self.ground.merge(&ground);
        self.left_domain.merge(&left_domain);
        self.airborne.merge(&airborne);
        self.evaporated.merge(&evaporated);
        self.liquid.merge(&liquid);
        self.targets.iter_mut().zip(&targets).for_each(|(a, b)| a.merge(b));
        for (a, b) in self.triangles.iter_mut().zip(&triangles) {
            a.front.merge(&b.front);
            a.back.merge(&b.back);
        }
        for (a, b) in self.organs.iter_mut().zip(&organs) {
            let OrganBook { real, stains, simulated, squares, upper, lower } = *b;
            a.real += real;
            a.stains += stains;
            a.simulated += simulated;
            a.squares += squares;
            a.upper += upper;
            a.lower += lower;
        }
        self.generation.merge(&generation);
        self.deposited.iter_mut().zip(&deposited).for_each(|(a, b)| a.merge(b));
        self.arrival.iter_mut().zip(&arrival).for_each(|(a, b)| a.merge(b));
        if let (Some(a), Some(b)) = (&mut self.transverse, &transverse) {
            a.merge(b);
        }
        if let (Some(a), Some(b)) = (&mut self.ground_map, &ground_map) {
            a.merge(b);
        }
        if let (Some(a), Some(b)) = (&mut self.drift, &drift) {
            a.merge(b);
        }
        if let (Some(a), Some(b)) = (&mut self.deposition, &deposition) {
            a.merge(b);
        }
        self.daughters.merge(&daughters);
        if let (Some(a), Some(b)) = (&mut self.impacts, &impacts) {
            a.merge(b);
        }
        let Work { steps, rejected_steps, stopped, diverged } = work;
        self.work.steps += steps;
        self.work.rejected_steps += rejected_steps;
        self.work.stopped.merge(&stopped);
        self.work.diverged += diverged;
        if let (Some(a), Some(b)) = (&mut self.droplets, droplets) {
            a.extend(b);
        }
        self.in_droplet_order()
    }

    /// All deposits on targets together.
    pub fn deposited_total(&self) -> Tally {
        let mut t = Tally::default();
        self.targets.iter().for_each(|x| t.merge(x));
        t
    }

    /// The larger of |emitted - sum of fates| / emitted for the doses, and for the liquid at
    /// the fates with the vapour; from the exact books converted once to f64.
    pub fn mass_balance_rel_error(&self) -> f64 {
        let doses = self.deposited_total().volume
            + self.ground.volume
            + self.left_domain.volume
            + self.airborne.volume
            + self.evaporated.volume;
        let e = self.emitted.volume.m3();
        let off = |f: Volume| (e - f.m3()).abs();
        if e == 0.0 { 0.0 } else { off(doses).max(off(self.liquid.total())) / e }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Vec3;
    use crate::geometry::{Aabb, Placement, Target, TargetShape};
    use crate::scene::Transverse;

    fn world() -> World {
        let plate = |name: &str, z: f64| Target {
            name: name.into(),
            shape: TargetShape::Plate {
                center: Vec3::new(0.0, 0.0, z),
                size_m: [1.0, 1.0],
                cell_m: 0.25,
            },
            placement: Placement::Fixed,
        };
        let domain = Aabb { min: Vec3::splat(-5.0), max: Vec3::splat(5.0) };
        World::build(&[plate("a", 0.5), plate("b", 0.2)], 0.0, domain)
    }

    fn layout(world: &World) -> BookLayout {
        BookLayout {
            targets: 2,
            triangles: world.film_count(),
            organs: 0,
            largest_diameter_m: 1e-3,
            end_time_s: 10.0,
            transverse: Some(Transverse {
                target: 0,
                center: Vec3::new(0.0, 0.0, 0.5),
                size_m: [1.0, 1.0],
                gutter_width_m: 0.1,
            }),
            spread_factor: 2.0,
            keep_droplets: true,
            ground_map: None,
            drift: None,
            deposition: None,
            impacts: false,
            droplets: 1000,
        }
    }

    fn droplet(i: u32) -> (Birth, Outcome) {
        let x = (i as f64 * 0.618_034).fract();
        let fate = match i % 4 {
            0 => {
                Fate::Deposited { target: i % 2, triangle: 32 * (i % 2) + i % 32, backface: false }
            }
            1 => Fate::Ground,
            2 => Fate::LeftDomain,
            _ => Fate::Airborne,
        };
        let birth = Birth {
            index: i,
            nozzle: 0,
            time_s: 0.1 * x,
            position: Vec3::ZERO,
            velocity: Vec3::ZERO,
            diameter_m: 1e-5 + 9e-4 * x,
            nonvolatile_kg: 0.0,
            volume: Volume::from_m3(1e-12 * (1.0 + x)),
        };
        let outcome = Outcome {
            fate,
            time_s: 0.5 + x,
            position: Vec3::new(0.0, x - 0.5, 0.5),
            diameter_m: birth.diameter_m,
            steps: 1 + i % 7,
            rejected_steps: i % 3,
            stopped: i % 11 == 3,
            diverged: false,
        };
        (birth, outcome)
    }

    fn book(world: &World, range: impl Iterator<Item = u32>) -> Books {
        let mut b = Books::new(&layout(world));
        for i in range {
            let (birth, outcome) = droplet(i);
            b.record_birth(&birth);
            b.record_end(&birth, &Parcel::of(&birth), &outcome, world);
        }
        b
    }

    #[test]
    fn shards_merge_to_the_same_books_in_any_order() {
        let w = world();
        let whole = book(&w, 0..1000);
        let (a, b, c) = (book(&w, 0..137), book(&w, 137..600), book(&w, 600..1000));
        assert_eq!(a.clone().merge(b.clone()).merge(c.clone()), whole);
        assert_eq!(c.merge(a).merge(b), whole);
        assert_eq!(whole.emitted.droplets, 1000);
        assert_eq!(whole.mass_balance_rel_error(), 0.0);
        assert_eq!(whole.droplets.as_ref().map(Vec::len), Some(1000));
        assert!(
            whole.work.stopped.droplets > 0
                && whole.deposited.iter().all(|s| s.classes.len() == 10_001)
        );
    }

    #[test]
    fn a_volume_splits_into_parts_that_add_up_to_it_exactly() {
        let v = Volume::from_m3(1.234_567_891e-9);
        for n in [1, 2, 3, 7, 16] {
            let parts: Vec<Volume> = v.parts(n).collect();
            assert_eq!(parts.len(), n as usize);
            assert_eq!(parts.iter().fold(Volume::default(), |a, &p| a + p), v);
            let (lo, hi) = (parts.iter().min().unwrap(), parts.iter().max().unwrap());
            assert!(hi.saturating_sub(*lo) <= Exact(1, PhantomData));
        }
    }

    #[test]
    fn quantiles_of_a_histogram_interpolate_within_their_bin() {
        let mut h = Histogram::with_floor(0.0, 1.0, 4, -1.0);
        let v = Volume::from_m3(1e-9);
        h.add(0.5, v);
        h.add(2.5, v);
        h.add(-3.0, v);
        assert_eq!(h.quantile(0.2), -1.0);
        assert!((h.quantile(0.5) - 0.5).abs() < 1e-12);
        assert!((h.quantile(5.0 / 6.0) - 2.5).abs() < 1e-12);
    }
}
