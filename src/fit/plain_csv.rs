//! A plain CSV of droplets for instruments without a reader of their own (PDPA, other
//! shadowgraphs): `x_mm,y_mm,diameter_um,speed_m_s,angle_deg[,weight]`, one row per droplet,
//! angles from the downward vertical and positive away from the fan centre, weights the
//! droplets' number weights (1 when absent). Rows with the same position form a point.

use super::error::{MeasurementError, line_error, number, read};
use super::{MeasuredDroplet, MeasuredPoint};
use std::path::Path;

pub fn read_plain_csv(path: &Path) -> Result<(Vec<MeasuredPoint>, [f64; 2]), MeasurementError> {
    let text = read(path)?;
    let mut lines = text.lines().enumerate();
    let header: Vec<String> = lines
        .next()
        .map(|(_, l)| l.split(',').map(|h| h.trim().to_string()).collect())
        .unwrap_or_default();
    let want = ["x_mm", "y_mm", "diameter_um", "speed_m_s", "angle_deg"];
    if header.len() < 5
        || header[..5] != want
        || (header.len() == 6 && header[5] != "weight")
        || header.len() > 6
    {
        return Err(line_error(
            path,
            1,
            format!("header must be {} with an optional `weight`", want.join(",")),
        ));
    }
    let mut points: Vec<MeasuredPoint> = Vec::new();
    let mut range = [f64::INFINITY, 0.0f64];
    for (i, line) in lines {
        let n = i + 1;
        if line.trim().is_empty() {
            continue;
        }
        let f: Vec<&str> = line.split(',').collect();
        if f.len() != header.len() {
            return Err(line_error(
                path,
                n,
                format!("expected {} fields, got {}", header.len(), f.len()),
            ));
        }
        let v: Vec<f64> =
            f.iter().zip(&header).map(|(x, h)| number(path, n, x, h)).collect::<Result<_, _>>()?;
        let weight = v.get(5).copied().unwrap_or(1.0);
        if v[2] <= 0.0 || v[3] < 0.0 || weight <= 0.0 {
            return Err(line_error(
                path,
                n,
                "needs diameter_um > 0, speed_m_s >= 0 and weight > 0",
            ));
        }
        let position = [1e-3 * v[0], 1e-3 * v[1]];
        let d = 1e-6 * v[2];
        range = [range[0].min(d), range[1].max(d)];
        let droplet = MeasuredDroplet {
            diameter_m: d,
            speed_m_s: v[3],
            angle_rad: v[4].to_radians(),
            weight,
        };
        match points.iter_mut().find(|p| p.position_m == position) {
            Some(p) => p.droplets.push(droplet),
            None => points.push(MeasuredPoint {
                source: path.into(),
                position_m: position,
                droplets: vec![droplet],
                duration: 1.0,
                report: None,
            }),
        }
    }
    if points.is_empty() {
        return Err(MeasurementError::File {
            path: path.into(),
            problem: "holds no droplets".into(),
        });
    }
    points.sort_by(|a, b| {
        a.position_m[1]
            .total_cmp(&b.position_m[1])
            .then(a.position_m[0].total_cmp(&b.position_m[0]))
    });
    Ok((points, [range[0] * 0.999, range[1] * 1.001]))
}
