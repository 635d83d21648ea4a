//! Droplet spectra: volume percentiles and histograms of a set of droplets.

use crate::spray::sphere_volume_m3;

/// Droplets as (diameter, represented volume), sorted by diameter.
#[derive(Clone, Debug, Default)]
pub struct Spectrum {
    droplets: Vec<(f64, f64)>,
    total_m3: f64,
}

impl Spectrum {
    /// From (diameter m, represented volume m3) pairs.
    pub fn new(mut droplets: Vec<(f64, f64)>) -> Self {
        droplets.sort_by(|a, b| a.0.total_cmp(&b.0));
        let total_m3 = droplets.iter().map(|d| d.1).sum();
        Self { droplets, total_m3 }
    }

    /// From diameters alone, each droplet standing for its own volume.
    pub fn by_diameter(diameters: impl Iterator<Item = f64>) -> Self {
        Self::new(diameters.map(|d| (d, sphere_volume_m3(d))).collect())
    }

    pub fn is_empty(&self) -> bool {
        self.droplets.is_empty()
    }

    pub fn len(&self) -> usize {
        self.droplets.len()
    }

    /// Diameter (m) below which the fraction `p` of the volume lies (DV10 is p = 0.1),
    /// interpolating linearly between droplets; NaN for an empty spectrum.
    pub fn dv(&self, p: f64) -> f64 {
        let target = p * self.total_m3;
        let mut acc = 0.0;
        let mut prev = self.droplets.first().map_or(f64::NAN, |d| d.0);
        for &(d, v) in &self.droplets {
            if acc + v >= target {
                return prev + (target - acc) / v * (d - prev);
            }
            acc += v;
            prev = d;
        }
        prev
    }

    /// Percent of the volume in droplets smaller than `d` (m).
    pub fn percent_volume_below(&self, d: f64) -> f64 {
        // fold from +0.0: an empty f64 sum is -0.0.
        let below = self.droplets.iter().take_while(|x| x.0 < d).fold(0.0, |a, x| a + x.1);
        100.0 * below / self.total_m3
    }

    /// Number and volume fractions per bin of width `bin_m` from zero; the number of real
    /// droplets a simulated one stands for is its represented volume over its own volume.
    pub fn histogram(&self, bin_m: f64, bins: usize) -> Vec<(f64, f64)> {
        let mut h = vec![(0.0, 0.0); bins];
        let mut count = 0.0;
        for &(d, v) in &self.droplets {
            let i = ((d / bin_m) as usize).min(bins - 1);
            let n = v / sphere_volume_m3(d);
            h[i].0 += n;
            h[i].1 += v;
            count += n;
        }
        h.iter().map(|(n, v)| (n / count, v / self.total_m3)).collect()
    }

    /// (diameter m, cumulative volume fraction) at every droplet.
    pub fn cumulative_volume(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        let mut acc = 0.0;
        self.droplets.iter().map(move |&(d, v)| {
            acc += v;
            (d, acc / self.total_m3)
        })
    }

    /// Largest diameter, m (NaN when empty).
    pub fn max_diameter(&self) -> f64 {
        self.droplets.last().map_or(f64::NAN, |d| d.0)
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
