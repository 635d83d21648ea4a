//! Wavefront OBJ of a plant model: one `o` group per organ.

use crate::geometry::PlantModel;
use std::io::Write;

pub fn write(out: &mut impl Write, model: &PlantModel, comment: &str) -> std::io::Result<()> {
    for line in comment.lines() {
        writeln!(out, "# {line}")?;
    }
    let mut offset = 1;
    for organ in &model.organs {
        writeln!(out, "o {}", organ.name)?;
        for v in &organ.vertices {
            writeln!(out, "v {:.6} {:.6} {:.6}", v.x, v.y, v.z)?;
        }
        for t in &organ.triangles {
            writeln!(out, "f {} {} {}", t[0] + offset, t[1] + offset, t[2] + offset)?;
        }
        offset += organ.vertices.len() as u32;
    }
    Ok(())
}
