//! Binary PLY (little-endian) with per-face colour and organ id, which Blender and MeshLab
//! open.

use crate::Vec3;
use std::io::Write;

/// Triangles that share no vertices, each with its colour and organ.
pub fn write(
    out: &mut impl Write,
    triangles: &[[Vec3; 3]],
    colours: &[[u8; 3]],
    organs: &[i64],
) -> std::io::Result<()> {
    let n = triangles.len();
    // PLY's int is 32 bits: the vertex indices, and the organs (fewer than the triangles).
    let vertices = i32::try_from(3 * n)
        .map_err(|_| std::io::Error::other(format!("{n} triangles: too many for PLY")))?;
    writeln!(
        out,
        "ply\nformat binary_little_endian 1.0\ncomment dropcast deposit, colour by deposit_ul_per_cm2"
    )?;
    writeln!(
        out,
        "element vertex {vertices}\nproperty double x\nproperty double y\nproperty double z"
    )?;
    writeln!(out, "element face {n}\nproperty list uchar int vertex_indices")?;
    writeln!(
        out,
        "property uchar red\nproperty uchar green\nproperty uchar blue\nproperty int organ\nend_header"
    )?;
    for x in triangles.iter().flatten().flat_map(|p| [p.x, p.y, p.z]) {
        out.write_all(&x.to_le_bytes())?;
    }
    for ((v, c), &organ) in (0..vertices).step_by(3).zip(colours).zip(organs) {
        out.write_all(&[3])?;
        for i in v..v + 3 {
            out.write_all(&i.to_le_bytes())?;
        }
        out.write_all(c)?;
        out.write_all(&(organ as i32).to_le_bytes())?;
    }
    Ok(())
}
