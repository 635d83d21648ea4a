//! A plant seen from the side: its triangles projected on the x-z plane, far ones first,
//! coloured by leaf rank (counted from the top, as the organs are named), the flag leaf red.

use crate::geometry::PlantModel;
use plotters::prelude::*;

/// Colours of leaf ranks 1, 2, ... (the last for every higher number).
const RANKS: [RGBColor; 6] = [
    RGBColor(215, 25, 28),
    RGBColor(253, 174, 97),
    RGBColor(166, 217, 106),
    RGBColor(26, 150, 65),
    RGBColor(43, 131, 186),
    RGBColor(94, 60, 153),
];
const SENESCENT: RGBColor = RGBColor(190, 160, 110);
const STEM: RGBColor = RGBColor(120, 120, 120);
const EAR: RGBColor = RGBColor(150, 110, 20);

/// What an organ's name says it is: a leaf of rank k (1 = top), senescent, a stem or an ear.
#[derive(Clone, Copy, PartialEq)]
enum Part {
    Leaf(usize),
    Senescent,
    Stem,
    Ear,
}

fn part(name: &str) -> Part {
    if name.ends_with(".senescent") {
        return Part::Senescent;
    }
    for piece in name.split('.') {
        if let Some(k) = piece.strip_prefix("leaf").and_then(|k| k.parse::<usize>().ok()) {
            return Part::Leaf(k);
        }
        if piece == "ear" {
            return Part::Ear;
        }
    }
    Part::Stem
}

/// A projected triangle: its depth (y), what it belongs to, and its corners in x-z (cm).
type Face = (f64, Part, [(f64, f64); 3]);

/// The legend's order: leaf ranks from the top (the lowest ones sharing a colour share an
/// entry), then senescent leaves, stems and ears.
fn order(p: &Part) -> usize {
    match p {
        Part::Leaf(k) => (*k).min(RANKS.len()),
        Part::Senescent => 1000,
        Part::Stem => 1001,
        Part::Ear => 1002,
    }
}

fn colour(p: Part) -> RGBColor {
    match p {
        Part::Leaf(k) => RANKS[(k.max(1) - 1).min(RANKS.len() - 1)],
        Part::Senescent => SENESCENT,
        Part::Stem => STEM,
        Part::Ear => EAR,
    }
}

/// The side view as SVG text.
pub(super) fn svg(model: &PlantModel, title: &str) -> Result<String, Box<dyn std::error::Error>> {
    let b = model.bounds();
    let x0 = 100.0 * b.min.x.min(-0.05) - 1.0;
    let x1 = 100.0 * b.max.x.max(0.05) + 1.0;
    // Room on the right for the legend, clear of the plant.
    let x1 = x1 + (0.75 * (x1 - x0)).max(16.0);
    let (z0, z1) = (0.0, 100.0 * b.max.z.max(0.05) * 1.05);
    // Equal scales on both axes: 14 pixels per centimetre at most, 800 pixels high at most.
    let per_cm = (800.0 / (z1 - z0)).min(1400.0 / (x1 - x0)).min(14.0);
    let size = ((per_cm * (x1 - x0)) as u32 + 110, (per_cm * (z1 - z0)) as u32 + 90);
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, size).into_drawing_area();
        root.fill(&WHITE)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(format!("{title}: side view (x-z)"), ("sans-serif", 18))
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(x0..x1, z0..z1)?;
        chart
            .configure_mesh()
            .light_line_style(WHITE)
            .x_desc("x, cm")
            .y_desc("height, cm")
            .draw()?;
        let mut faces: Vec<Face> = model
            .organs
            .iter()
            .flat_map(|o| {
                let p = part(&o.name);
                o.triangles.iter().map(move |t| {
                    let v = t.map(|i| o.vertices[i as usize]);
                    let depth = (v[0].y + v[1].y + v[2].y) / 3.0;
                    (depth, p, v.map(|q| (100.0 * q.x, 100.0 * q.z)))
                })
            })
            .collect();
        // Seen from -y: the farthest first, so nearer faces cover them.
        faces.sort_by(|a, b| b.0.total_cmp(&a.0));
        chart.draw_series(faces.iter().map(|(_, p, corners)| {
            let c = colour(*p);
            Polygon::new(corners.to_vec(), ShapeStyle::from(&c).filled().stroke_width(1))
        }))?;
        let mut seen: Vec<Part> = faces.iter().map(|f| f.1).collect();
        seen.sort_by_key(order);
        seen.dedup_by_key(|p| order(p));
        for p in seen {
            let label = match p {
                Part::Leaf(1) => "leaf 1 (flag leaf on a cereal)".to_string(),
                Part::Leaf(k) if k >= RANKS.len() => format!("leaf {}+", RANKS.len()),
                Part::Leaf(k) => format!("leaf {k}"),
                Part::Senescent => "senescent leaves".into(),
                Part::Stem => "stems".into(),
                Part::Ear => "ears".into(),
            };
            let c = colour(p);
            chart
                .draw_series(std::iter::empty::<Polygon<(f64, f64)>>())?
                .label(label)
                .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 15, y + 5)], c.filled()));
        }
        super::plots::legend(&mut chart, SeriesLabelPosition::UpperRight)?;
        root.present()?;
    }
    Ok(text)
}
