//! The top view of the deposit, an SVG figure: every triangle seen from above, coloured by
//! its deposit, the topmost one winning each pixel, on equal-scale axes in metres, with a
//! colour bar and a swatch for no deposit. Plotters draws the figure; the map is rasterised
//! here and embedded as a PNG (plotters' own bitmap element writes a non-standard
//! `data:png` URI).

use super::colour::{Scale, viridis};
use super::plots::tick;
use crate::Vec3;
use crate::scene::ScaleKind;
use base64::Engine;
use plotters::coord::Shift;
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::error::Error;
use std::ops::Range;
use std::path::Path;

/// Pixels along the map's longer side.
const LONG_PX: f64 = 1000.0;
/// The most elongated map drawn as it is: a narrower scene gets empty space beside it, so
/// the map stays at least LONG_PX / MAX_ASPECT = 333 pixels across.
const MAX_ASPECT: f64 = 3.0;
/// The smallest extent shown, m: it keeps the axes finite when all triangles are at one
/// point or there are none.
const MIN_SPAN_M: f64 = 1e-3;
/// The most pixel tests the map may take, where a triangle costs one plus the pixels of its
/// bounding box. A test takes about 5 ns on one core in a release build, so this is about a
/// second. A canopy of a million small triangles takes a few million tests at full
/// resolution: only pathological input, such as millions of copies of one large face, makes
/// the map coarser.
const WORK_BUDGET: u64 = 200_000_000;
/// The map's long side never gets coarser than this, whatever the work. At 8 pixels, 2.5
/// million copies of a face that fills the map still fit the budget.
const MIN_LONG_PX: f64 = 8.0;

const MARGIN: u32 = 15;
const X_LABEL_AREA: u32 = 45;
const Y_LABEL_AREA: u32 = 75;
/// Height of the caption above the map.
const TITLE_PX: u32 = 30;
/// The colour bar's column beside the map: the bar, its ticks and labels, and margins.
const BAR_AREA: u32 = 130;
const BAR_WIDTH: u32 = 25;

/// What `write_svg` drew: the raster map's size, and whether its resolution was lowered to
/// bound the work.
#[derive(Debug, serde::Serialize)]
pub(super) struct TopView {
    pub width_px: u32,
    pub height_px: u32,
    pub reduced: bool,
}

pub(super) fn write_svg(
    path: &Path,
    triangles: &[[Vec3; 3]],
    deposit: &[f64],
    scale: &Scale,
    title: &str,
) -> Result<TopView, Box<dyn Error>> {
    let (svg, view, _) = figure(triangles, deposit, scale, title, WORK_BUDGET)?;
    std::fs::write(path, svg)?;
    Ok(view)
}

/// A plotting area's pixel columns and rows.
type Pixels = (Range<i32>, Range<i32>);
/// Where the map goes: its ranges in metres and its pixels.
type Placement = (Range<f64>, Range<f64>, Pixels);

/// The figure's SVG text, the map drawn in at most `budget` pixel tests (unless even its
/// coarsest resolution takes more), and the number of tests made.
fn figure(
    triangles: &[[Vec3; 3]],
    deposit: &[f64],
    scale: &Scale,
    title: &str,
    budget: u64,
) -> Result<(String, TopView, u64), Box<dyn Error>> {
    let mut svg = String::new();
    let (x, y, pixels) = frame(&mut svg, triangles, scale, title)?;
    let size = (pixels.0.len() as f64, pixels.1.len() as f64);
    let (raster, reduced) = within_budget(budget, x, y, size, triangles);
    let (image, tests) = raster.draw(triangles, deposit, scale);
    let png = image.png()?;
    // Right after the background, so that everything plotters drew lies above the map.
    let at = svg
        .find("<rect")
        .and_then(|i| svg[i..].find('\n').map(|j| i + j + 1))
        .ok_or("plotters wrote no background")?;
    svg.insert_str(
        at,
        &format!(
            "<image x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" preserveAspectRatio=\"none\" \
             style=\"image-rendering:pixelated\" href=\"data:image/png;base64,{}\"/>\n",
            pixels.0.start,
            pixels.1.start,
            pixels.0.len(),
            pixels.1.len(),
            base64::engine::general_purpose::STANDARD.encode(&png)
        ),
    );
    let view = TopView { width_px: image.width, height_px: image.height, reduced };
    Ok((svg, view, tests))
}

/// Draws all but the map into `svg`: the caption, the axes and the colour bar.
fn frame(
    svg: &mut String,
    triangles: &[[Vec3; 3]],
    scale: &Scale,
    title: &str,
) -> Result<Placement, Box<dyn Error>> {
    let (lo, hi) = triangles
        .iter()
        .flatten()
        .filter(|p| p.is_finite())
        .fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), p| (lo.min(*p), hi.max(*p)));
    let (lo, hi) = if lo.x <= hi.x { (lo, hi) } else { (Vec3::ZERO, Vec3::ZERO) };
    let centre = 0.5 * (lo + hi);
    let long = (hi.x - lo.x).max(hi.y - lo.y).max(MIN_SPAN_M);
    let span = ((hi.x - lo.x).max(long / MAX_ASPECT), (hi.y - lo.y).max(long / MAX_ASPECT));
    let size = (
        (LONG_PX * span.0 / long).round() as u32 + Y_LABEL_AREA + 2 * MARGIN + BAR_AREA,
        (LONG_PX * span.1 / long).round() as u32 + X_LABEL_AREA + 2 * MARGIN + TITLE_PX,
    );

    let root = SVGBackend::with_string(svg, size).into_drawing_area();
    root.fill(&WHITE)?;
    let body = root.titled(title, ("sans-serif", 20))?;
    let (map_area, bar_area) = body.split_horizontally(size.0 - BAR_AREA);
    let chart = |x: Range<f64>, y: Range<f64>| {
        ChartBuilder::on(&map_area)
            .margin(MARGIN)
            .x_label_area_size(X_LABEL_AREA)
            .y_label_area_size(Y_LABEL_AREA)
            .build_cartesian_2d(x, y)
    };
    // The plotting area's size is known only once plotters has laid out the caption and
    // the labels; the ranges are then fitted to it, so that both axes have the same scale.
    let pixels = chart(0.0..1.0, 0.0..1.0)?.plotting_area().get_pixel_range();
    let (w, h) = (pixels.0.len() as f64, pixels.1.len() as f64);
    let m_per_px = (span.0 / w).max(span.1 / h);
    let x = centre.x - 0.5 * w * m_per_px..centre.x + 0.5 * w * m_per_px;
    let y = centre.y - 0.5 * h * m_per_px..centre.y + 0.5 * h * m_per_px;
    let mut chart = chart(x.clone(), y.clone())?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("x, m")
        .y_desc("y, m")
        .x_label_formatter(&|v| tick(*v, x.end - x.start))
        .y_label_formatter(&|v| tick(*v, y.end - y.start))
        .draw()?;
    chart.draw_series([Rectangle::new([(x.start, y.start), (x.end, y.end)], BLACK)])?;

    match scale.kind {
        ScaleKind::Linear => colour_bar(&bar_area, scale.min..scale.max, scale)?,
        ScaleKind::Log => colour_bar(&bar_area, (scale.min..scale.max).log_scale(), scale)?,
    }
    root.present()?;
    Ok((x, y, pixels))
}

/// The colour bar in `area`, on the value axis `y`, and below it the swatch of no deposit.
fn colour_bar<Y>(
    area: &DrawingArea<SVGBackend<'_>, Shift>,
    y: Y,
    scale: &Scale,
) -> Result<(), Box<dyn Error>>
where
    Y: AsRangedCoord<Value = f64>,
    Y::CoordDescType: ValueFormatter<f64>,
{
    // The map's margins and label area below, so that the bar spans the map's height.
    let mut chart = ChartBuilder::on(area)
        .margin(MARGIN)
        .x_label_area_size(X_LABEL_AREA)
        .right_y_label_area_size(BAR_AREA - 2 * MARGIN - BAR_WIDTH)
        .build_cartesian_2d(0.0..1.0, y)?;
    const STEPS: usize = 256;
    let t = |i: usize| i as f64 / STEPS as f64;
    chart.draw_series((0..STEPS).map(|i| {
        let [r, g, b] = viridis(t(i) + 0.5 / STEPS as f64);
        let (lo, hi) = (scale.value_at(t(i)), scale.value_at(t(i + 1)));
        Rectangle::new([(0.0, lo), (1.0, hi)], RGBColor(r, g, b).filled())
    }))?;
    let label = match scale.quantity {
        "deposit_ul_per_cm2" => "deposit, µL/cm²".to_string(),
        q => q.replace('_', " "),
    };
    chart
        .configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .set_all_tick_mark_size(5)
        .label_style(("sans-serif", 12))
        .axis_desc_style(("sans-serif", 12))
        .y_desc(label)
        .y_label_formatter(&|v| match scale.kind {
            ScaleKind::Linear => tick(*v, scale.max - scale.min),
            ScaleKind::Log => tick(*v, *v),
        })
        .draw()?;

    let (bar, (x0, y0)) = (chart.plotting_area().get_pixel_range(), area.get_base_pixel());
    // Values beyond the bar's ends show in its end colours: say so at those ends.
    let mark = TextStyle::from(("sans-serif", 11)).pos(Pos::new(HPos::Center, VPos::Center));
    let centre = (bar.0.start + bar.0.end) / 2 - x0;
    if scale.clipped_above {
        area.draw(&Text::new("▲ more", (centre, bar.1.start - y0 - 7), mark.clone()))?;
    }
    let (left, right, top) = (bar.0.start - x0, bar.0.end - x0, bar.1.end - y0 + 15);
    if scale.clipped_below {
        area.draw(&Text::new("▼ less", (centre, top + 28), mark))?;
    }
    let [r, g, b] = scale.zero_colour_rgb;
    let swatch = [(left, top), (right, top + 15)];
    area.draw(&Rectangle::new(swatch, RGBColor(r, g, b).filled()))?;
    area.draw(&Rectangle::new(swatch, BLACK))?;
    let style = TextStyle::from(("sans-serif", 12)).pos(Pos::new(HPos::Left, VPos::Center));
    area.draw(&Text::new("no deposit", (right + 8, top + 7), style))?;
    Ok(())
}

/// The raster over ranges `x`, `y` of a map `w` x `h` pixels large: at full resolution if
/// drawing the triangles fits the budget, else at the finest that fits (but no coarser than
/// MIN_LONG_PX); and whether it was reduced.
fn within_budget(
    budget: u64,
    x: Range<f64>,
    y: Range<f64>,
    (w, h): (f64, f64),
    triangles: &[[Vec3; 3]],
) -> (Raster, bool) {
    let floor = (MIN_LONG_PX / w.max(h)).min(1.0);
    let n = triangles.len() as f64;
    let mut r: f64 = 1.0;
    loop {
        let raster = Raster::new(x.clone(), y.clone(), (w * r).round(), (h * r).round());
        let work = raster.work(triangles);
        if work <= budget || r <= floor {
            return (raster, r < 1.0);
        }
        // The work is one per triangle plus pixels, which scale as r^2. Bounding boxes round
        // outwards, so aim a little low; one or two rounds do.
        r = (r * (0.95 * (budget as f64 - n).max(0.0) / (work as f64 - n)).sqrt()).max(floor);
    }
}

/// A raster of `w` x `h` pixels whose top left corner is at (x0, y1) m: rows run from +y
/// down.
struct Raster {
    x0: f64,
    y1: f64,
    px_per_m: (f64, f64),
    w: u32,
    h: u32,
}

/// A triangle in pixel coordinates (column, row, height) and the inverse of its signed
/// doubled area.
struct Projected([(f64, f64, f64); 3], f64);

impl Raster {
    fn new(x: Range<f64>, y: Range<f64>, w: f64, h: f64) -> Self {
        let (w, h) = (w.max(1.0), h.max(1.0));
        let px_per_m = (w / (x.end - x.start), h / (y.end - y.start));
        Self { x0: x.start, y1: y.end, px_per_m, w: w as u32, h: h as u32 }
    }

    /// `t` in pixel coordinates, or None if seen from above it has no area (it is vertical).
    fn project(&self, t: &[Vec3; 3]) -> Option<Projected> {
        let p =
            t.map(|v| ((v.x - self.x0) * self.px_per_m.0, (self.y1 - v.y) * self.px_per_m.1, v.z));
        let area = (p[1].0 - p[0].0) * (p[2].1 - p[0].1) - (p[2].0 - p[0].0) * (p[1].1 - p[0].1);
        (area != 0.0 && area.is_finite()).then(|| Projected(p, 1.0 / area))
    }

    /// The columns and rows of the pixels around `p`, clipped to the raster.
    fn bounds(&self, p: &Projected) -> (Range<u32>, Range<u32>) {
        let span = |k: fn(&(f64, f64, f64)) -> f64, n: u32| {
            let (lo, hi) =
                p.0.iter()
                    .map(k)
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
            (lo.floor() as u32).min(n)..(hi.ceil() as u32).min(n)
        };
        (span(|q| q.0, self.w), span(|q| q.1, self.h))
    }

    /// The most pixel tests `draw` makes for `triangles`.
    fn work(&self, triangles: &[[Vec3; 3]]) -> u64 {
        let pixels = |p: Projected| {
            let (cols, rows) = self.bounds(&p);
            (cols.len() * rows.len()) as u64
        };
        triangles.iter().map(|t| 1 + self.project(t).map_or(0, pixels)).sum()
    }

    /// The map, white outside the triangles, and the number of pixel tests made.
    fn draw(&self, triangles: &[[Vec3; 3]], deposit: &[f64], scale: &Scale) -> (Image, u64) {
        let mut image = Image::white(self.w, self.h);
        let mut top = vec![f64::NEG_INFINITY; (self.w * self.h) as usize];
        let mut tests = 0;
        for (t, &value) in triangles.iter().zip(deposit) {
            let Some(p) = self.project(t) else { continue };
            let colour = scale.colour(value);
            let mut paint = |x: u32, y: u32, z: f64| {
                let k = (y * self.w + x) as usize;
                if z > top[k] {
                    top[k] = z;
                    image.rgb[k] = colour;
                }
            };
            let (cols, rows) = self.bounds(&p);
            let mut covered = false;
            for y in rows {
                for x in cols.clone() {
                    tests += 1;
                    let (cx, cy) = (x as f64 + 0.5, y as f64 + 0.5);
                    let b = [1, 2, 0].map(|i| {
                        let (a, c) = (p.0[i], p.0[(i + 1) % 3]);
                        ((c.0 - a.0) * (cy - a.1) - (cx - a.0) * (c.1 - a.1)) * p.1
                    });
                    if b.iter().all(|&v| v >= 0.0) {
                        covered = true;
                        paint(x, y, b[0] * p.0[0].2 + b[1] * p.0[1].2 + b[2] * p.0[2].2);
                    }
                }
            }
            // A triangle that covers no pixel centre (smaller than a pixel, or a sliver)
            // still shows at its centroid, so that fine meshes do not vanish.
            if !covered {
                tests += 1;
                let [a, b, c] = p.0;
                let (x, y) = ((a.0 + b.0 + c.0) / 3.0, (a.1 + b.1 + c.1) / 3.0);
                paint(
                    (x as u32).min(self.w - 1),
                    (y as u32).min(self.h - 1),
                    (a.2 + b.2 + c.2) / 3.0,
                );
            }
        }
        (image, tests)
    }
}

/// The map's pixels, row by row from the top.
struct Image {
    width: u32,
    height: u32,
    rgb: Vec<[u8; 3]>,
}

impl Image {
    fn white(width: u32, height: u32) -> Self {
        Self { width, height, rgb: vec![[255; 3]; (width * height) as usize] }
    }

    fn png(&self) -> Result<Vec<u8>, png::EncodingError> {
        let mut bytes = Vec::new();
        let mut encoder = png::Encoder::new(&mut bytes, self.width, self.height);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        encoder.write_header()?.write_image_data(self.rgb.as_flattened())?;
        Ok(bytes)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::colour::NO_DEPOSIT;

    /// The two triangles of a horizontal rectangle [x0, x1] x [y0, y1] at height z.
    fn rectangle(x: Range<f64>, y: Range<f64>, z: f64) -> [[Vec3; 3]; 2] {
        let p = |x, y| Vec3::new(x, y, z);
        [
            [p(x.start, y.start), p(x.end, y.start), p(x.end, y.end)],
            [p(x.start, y.start), p(x.end, y.end), p(x.start, y.end)],
        ]
    }

    fn scale(kind: ScaleKind) -> Scale {
        Scale::of(&[0.0, 0.1, 1.0, 2.0], "deposit_ul_per_cm2", kind)
    }

    /// Checks that `svg` is well-formed tag by tag and returns the PNG embedded in it.
    fn embedded_png(svg: &str) -> Image {
        let mut open = Vec::new();
        for tag in svg.split('<').skip(1).map(|t| &t[..t.find('>').expect("unclosed tag")]) {
            let name = |t: &str| t.split([' ', '/', '\n']).next().unwrap().to_string();
            if let Some(closing) = tag.strip_prefix('/') {
                assert_eq!(open.pop(), Some(name(closing)), "misnested </{closing}>");
            } else if !tag.ends_with('/') {
                open.push(name(tag));
            }
        }
        assert!(open.is_empty(), "unclosed {open:?}");
        assert!(!svg.contains("NaN") && !svg.contains("inf"));
        let (_, rest) = svg.split_once("<image").expect("no <image");
        let (_, rest) = rest.split_once("href=\"data:image/png;base64,").expect("no PNG href");
        let png =
            base64::engine::general_purpose::STANDARD.decode(&rest[..rest.find('"').unwrap()]);
        let mut reader = png::Decoder::new(std::io::Cursor::new(png.unwrap())).read_info().unwrap();
        let mut bytes = vec![0; reader.output_buffer_size().unwrap()];
        let frame = reader.next_frame(&mut bytes).unwrap();
        assert_eq!(
            (frame.color_type, frame.bit_depth),
            (png::ColorType::Rgb, png::BitDepth::Eight)
        );
        let rgb =
            bytes[..frame.buffer_size()].chunks_exact(3).map(|p| [p[0], p[1], p[2]]).collect();
        Image { width: frame.width, height: frame.height, rgb }
    }

    impl Image {
        fn pixel(&self, x: u32, y: u32) -> [u8; 3] {
            self.rgb[(y * self.width + x) as usize]
        }
    }

    #[test]
    fn svg_holds_the_map_axes_and_colour_bar() {
        for kind in [ScaleKind::Linear, ScaleKind::Log] {
            // A hit plate over an unhit one: the top one wins.
            let mut triangles = rectangle(0.0..1.0, 0.0..0.5, 0.0).to_vec();
            triangles.extend(rectangle(0.25..0.75, 0.0..0.5, 0.1));
            let (svg, view, _) =
                figure(&triangles, &[0.0, 0.0, 2.0, 2.0], &scale(kind), "test", WORK_BUDGET)
                    .unwrap();
            let png = embedded_png(&svg);
            assert_eq!((png.width, png.height), (view.width_px, view.height_px));
            assert!(!view.reduced);
            assert!((990..=1010).contains(&view.width_px), "{view:?}");
            assert!(view.height_px.abs_diff(view.width_px / 2) <= 10, "{view:?}");
            let (w, h) = (view.width_px, view.height_px);
            assert_eq!(png.pixel(w / 10, h / 2), NO_DEPOSIT);
            assert_eq!(png.pixel(w / 2, h / 2), viridis(1.0));
            let image_at = svg.find("<image").unwrap();
            for label in ["x, m", "y, m", "deposit, µL/cm²", "no deposit", "test"] {
                let at = svg.find(label).unwrap_or_else(|| panic!("no {label}"));
                assert!(at > image_at, "{label} lies under the map");
            }
        }
    }

    #[test]
    fn log_colour_bar_has_a_tick_per_decade() {
        let values: Vec<f64> = (0..=300).map(|i| 10f64.powf(i as f64 / 100.0 - 2.0)).collect();
        let scale = Scale::of(&values, "deposit_ul_per_cm2", ScaleKind::Log);
        let triangles = rectangle(0.0..1.0, 0.0..1.0, 0.0);
        let (svg, _, _) = figure(&triangles, &[1.0; 2], &scale, "log", WORK_BUDGET).unwrap();
        for label in ["0.1", "1", "10"] {
            assert!(svg.contains(&format!("\n{label}\n")), "no tick {label}");
        }
    }

    #[test]
    fn narrow_scene_keeps_a_wide_map() {
        let triangles = rectangle(0.0..0.05, 0.0..1.5, 0.0);
        let (svg, view, _) =
            figure(&triangles, &[1.0; 2], &scale(ScaleKind::Linear), "narrow", WORK_BUDGET)
                .unwrap();
        embedded_png(&svg);
        assert!(view.width_px >= 300 && view.height_px >= 900, "{view:?}");
    }

    #[test]
    fn degenerate_scenes_still_make_a_figure() {
        let point = [Vec3::splat(0.3); 3];
        let vertical = [Vec3::ZERO, Vec3::X, Vec3::Z];
        for triangles in
            [vec![], vec![point], vec![vertical], rectangle(0.0..1e-9, 0.0..1e-9, 0.0).to_vec()]
        {
            let deposit = vec![1.0; triangles.len()];
            let (svg, view, _) =
                figure(&triangles, &deposit, &scale(ScaleKind::Log), "degenerate", WORK_BUDGET)
                    .unwrap();
            let png = embedded_png(&svg);
            assert_eq!((png.width, png.height), (view.width_px, view.height_px));
        }
    }

    #[test]
    fn copies_of_a_large_face_are_drawn_within_the_budget() {
        const COPIES: usize = 200_000;
        const BUDGET: u64 = 20_000_000;
        let face = rectangle(0.0..1.0, 0.0..1.0, 0.0);
        let triangles: Vec<[Vec3; 3]> = face.iter().copied().cycle().take(COPIES).collect();
        // Check the plan first: drawing at full resolution would take hours.
        let (raster, reduced) =
            within_budget(BUDGET, 0.0..1.0, 0.0..1.0, (1000.0, 1000.0), &triangles);
        assert!(reduced && raster.work(&triangles) <= BUDGET);
        let (svg, view, tests) =
            figure(&triangles, &vec![2.0; COPIES], &scale(ScaleKind::Linear), "copies", BUDGET)
                .unwrap();
        assert!(view.reduced && tests <= BUDGET, "{view:?}, {tests} tests");
        // Reduced just enough: it uses more than half the budget.
        assert!(tests as f64 > 0.5 * BUDGET as f64, "{tests} tests");
        let png = embedded_png(&svg);
        assert_eq!(png.pixel(view.width_px / 2, view.height_px / 2), viridis(1.0));
    }

    #[test]
    fn triangles_smaller_than_a_pixel_still_show() {
        let triangles = [
            rectangle(0.0..1.0, 0.0..1.0, 0.0)[0],
            [Vec3::new(0.5, 0.5, 1.0), Vec3::new(0.5001, 0.5, 1.0), Vec3::new(0.5, 0.5001, 1.0)],
        ];
        let (svg, view, _) =
            figure(&triangles, &[0.0, 2.0], &scale(ScaleKind::Linear), "tiny", WORK_BUDGET)
                .unwrap();
        let png = embedded_png(&svg);
        let hit = png.rgb.iter().filter(|&&p| p == viridis(1.0)).count();
        assert_eq!(hit, 1, "{view:?}");
    }

    #[test]
    fn ticks_have_few_digits() {
        assert_eq!(tick(0.30000000000000004, 0.3), "0.3");
        assert_eq!(tick(-1e-17, 1.4), "0");
        assert_eq!(tick(0.25, 1.4), "0.25");
        assert_eq!(tick(10.05, 0.5), "10.05");
        assert_eq!(tick(2e-3, 2e-3), "0.002");
        assert_eq!(tick(1500.0, 2000.0), "1500");
    }
}
