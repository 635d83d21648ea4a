//! Droplet spectra: volume percentiles and histograms of a set of droplets, as a nozzle
//! sprays them, a fit measures them, or a run's books count them.

use crate::physics::sphere_volume_m3;

/// Droplets, or classes of them, sorted by diameter.
#[derive(Clone, Debug, Default)]
pub struct Spectrum {
    droplets: Vec<Entry>,
    total_m3: f64,
    /// Simulated droplets behind it.
    simulated: usize,
}

/// A droplet or a diameter class.
#[derive(Clone, Copy, Debug)]
struct Entry {
    diameter_m: f64,
    /// The diameters over which percentiles spread its volume: from the previous droplet (or
    /// class) to this one.
    spread_m: (f64, f64),
    volume_m3: f64,
    real_droplets: f64,
}

impl Spectrum {
    /// From (diameter m, represented volume m3) pairs, one per droplet: the number of real
    /// droplets one stands for is its represented volume over its own.
    pub fn new(mut droplets: Vec<(f64, f64)>) -> Self {
        droplets.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut prev = droplets.first().map_or(f64::NAN, |d| d.0);
        let droplets: Vec<Entry> = droplets
            .into_iter()
            .map(|(d, v)| Entry {
                diameter_m: d,
                spread_m: (std::mem::replace(&mut prev, d), d),
                volume_m3: v,
                real_droplets: v / sphere_volume_m3(d),
            })
            .collect();
        let total_m3 = droplets.iter().map(|d| d.volume_m3).sum();
        Self { simulated: droplets.len(), droplets, total_m3 }
    }

    /// From diameter classes as (centre m, volume m3, real droplets), ascending, each
    /// standing at its centre as one droplet would, and the `simulated` droplets behind them.
    pub fn of_classes(classes: impl Iterator<Item = (f64, f64, f64)>, simulated: usize) -> Self {
        let mut prev = f64::NAN;
        let droplets: Vec<Entry> = classes
            .map(|(d, volume_m3, real_droplets)| {
                let from = if prev.is_nan() { d } else { prev };
                prev = d;
                Entry { diameter_m: d, spread_m: (from, d), volume_m3, real_droplets }
            })
            .collect();
        let total_m3 = droplets.iter().map(|d| d.volume_m3).sum();
        Self { droplets, total_m3, simulated }
    }

    /// From diameters alone, each droplet standing for its own volume.
    pub fn by_diameter(diameters: impl Iterator<Item = f64>) -> Self {
        Self::new(diameters.map(|d| (d, sphere_volume_m3(d))).collect())
    }

    pub fn is_empty(&self) -> bool {
        self.droplets.is_empty()
    }

    /// Simulated droplets behind the spectrum.
    pub fn len(&self) -> usize {
        self.simulated
    }

    /// Diameter (m) below which the fraction `p` of the volume lies (DV10 is p = 0.1),
    /// interpolating linearly between droplets, or within a class; NaN for an empty spectrum.
    pub fn dv(&self, p: f64) -> f64 {
        let target = p * self.total_m3;
        let mut acc = 0.0;
        for e in &self.droplets {
            if acc + e.volume_m3 >= target {
                let (lo, hi) = e.spread_m;
                return lo + (target - acc) / e.volume_m3 * (hi - lo);
            }
            acc += e.volume_m3;
        }
        self.droplets.last().map_or(f64::NAN, |e| e.spread_m.1)
    }

    /// Percent of the volume in droplets smaller than `d` (m).
    pub fn percent_volume_below(&self, d: f64) -> f64 {
        // fold from +0.0: an empty f64 sum is -0.0.
        let below =
            self.droplets.iter().take_while(|x| x.diameter_m < d).fold(0.0, |a, x| a + x.volume_m3);
        100.0 * below / self.total_m3
    }

    /// Number and volume fractions per bin of width `bin_m` from zero.
    pub fn histogram(&self, bin_m: f64, bins: usize) -> Vec<(f64, f64)> {
        let mut h = vec![(0.0, 0.0); bins];
        let mut count = 0.0;
        for &Entry { diameter_m: d, volume_m3: v, real_droplets: n, .. } in &self.droplets {
            let i = ((d / bin_m) as usize).min(bins - 1);
            h[i].0 += n;
            h[i].1 += v;
            count += n;
        }
        h.iter().map(|(n, v)| (n / count, v / self.total_m3)).collect()
    }

    /// (diameter m, cumulative volume fraction) at every droplet.
    pub fn cumulative_volume(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        let mut acc = 0.0;
        self.droplets.iter().map(move |e| {
            acc += e.volume_m3;
            (e.diameter_m, acc / self.total_m3)
        })
    }

    /// Largest diameter, m (NaN when empty).
    pub fn max_diameter(&self) -> f64 {
        self.droplets.last().map_or(f64::NAN, |d| d.diameter_m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_of_equal_volumes_interpolate_between_droplets() {
        let s = Spectrum::new(vec![(3.0, 1.0), (1.0, 1.0), (2.0, 1.0), (4.0, 1.0)]);
        assert_eq!(s.dv(0.5), 2.0);
        assert_eq!(s.dv(0.625), 2.5);
        assert_eq!(s.percent_volume_below(2.5), 50.0);
    }
}
