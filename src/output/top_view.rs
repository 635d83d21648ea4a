//! A top view of the deposit: every triangle seen from above, coloured by its deposit, the
//! topmost one winning each pixel. A colour bar from the scale's minimum (left) to its
//! maximum (right) runs along the bottom; the scale is stated in leaves.json.

use super::colour::Scale;
use crate::Vec3;

/// Pixels along the longer side of the view.
const SIZE: u32 = 1000;
const BAR: u32 = 24;

pub fn render(triangles: &[[Vec3; 3]], deposit: &[f64], scale: &Scale) -> image::RgbImage {
    let (mut lo, mut hi) = (Vec3::splat(f64::INFINITY), Vec3::splat(f64::NEG_INFINITY));
    for t in triangles {
        for p in t {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
    }
    let extent = (hi.x - lo.x).max(hi.y - lo.y).max(1e-9);
    let px = SIZE as f64 / extent;
    let (w, h) =
        (((hi.x - lo.x) * px).ceil().max(1.0) as u32, ((hi.y - lo.y) * px).ceil().max(1.0) as u32);
    let mut image = image::RgbImage::from_pixel(w, h + BAR, image::Rgb([255, 255, 255]));
    let mut depth = vec![f64::NEG_INFINITY; (w * h) as usize];
    for (t, &value) in triangles.iter().zip(deposit) {
        // Image rows run from north (+y) down.
        let p = t.map(|v| ((v.x - lo.x) * px, (hi.y - v.y) * px, v.z));
        let area = (p[1].0 - p[0].0) * (p[2].1 - p[0].1) - (p[2].0 - p[0].0) * (p[1].1 - p[0].1);
        if area == 0.0 {
            continue;
        }
        let colour = image::Rgb(scale.colour(value));
        let (x0, x1) = (
            p.iter().map(|q| q.0).fold(f64::INFINITY, f64::min),
            p.iter().map(|q| q.0).fold(0.0, f64::max),
        );
        let (y0, y1) = (
            p.iter().map(|q| q.1).fold(f64::INFINITY, f64::min),
            p.iter().map(|q| q.1).fold(0.0, f64::max),
        );
        for y in (y0.floor().max(0.0) as u32)..(y1.ceil() as u32).min(h) {
            for x in (x0.floor().max(0.0) as u32)..(x1.ceil() as u32).min(w) {
                let (cx, cy) = (x as f64 + 0.5, y as f64 + 0.5);
                let b = [1, 2, 0].map(|i| {
                    let (a, c) = (p[i], p[(i + 1) % 3]);
                    ((c.0 - a.0) * (cy - a.1) - (cx - a.0) * (c.1 - a.1)) / area
                });
                if b.iter().all(|&v| v >= 0.0) || b.iter().all(|&v| v <= 0.0) {
                    let z = b[0] * p[0].2 + b[1] * p[1].2 + b[2] * p[2].2;
                    let k = (y * w + x) as usize;
                    if z > depth[k] {
                        depth[k] = z;
                        image.put_pixel(x, y, colour);
                    }
                }
            }
        }
    }
    for x in 0..w {
        let colour = image::Rgb(super::colour::viridis(x as f64 / (w - 1).max(1) as f64));
        for y in h + 4..h + BAR {
            image.put_pixel(x, y, colour);
        }
    }
    image
}
