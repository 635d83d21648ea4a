//! Binary PLY (little-endian) of a canopy's film, which Blender, MeshLab and CloudCompare
//! open. Everything is per vertex, each triangle with three of its own: MeshLab dropped a
//! face's organ and CloudCompare cannot use a face's colour, while both show per-vertex
//! colours and take per-vertex scalar properties as scalar fields.

use crate::Vec3;
use std::io::Write;

/// One triangle's values, which its three vertices carry.
pub struct Face {
    pub colour: [u8; 3],
    pub deposit_ul_per_cm2: f64,
    pub film_um: f64,
    /// -1 outside organs.
    pub organ: i64,
}

/// Triangles that share no vertices, each with its values.
pub fn write(out: &mut impl Write, triangles: &[[Vec3; 3]], faces: &[Face]) -> std::io::Result<()> {
    let n = triangles.len();
    // PLY's int is 32 bits: the vertex indices, and the organs (fewer than the triangles).
    let vertices = i32::try_from(3 * n)
        .map_err(|_| std::io::Error::other(format!("{n} triangles: too many for PLY")))?;
    writeln!(
        out,
        "ply\nformat binary_little_endian 1.0\ncomment dropcast deposit, colour by deposit_ul_per_cm2; organ numbered as in leaves.csv, -1 outside organs"
    )?;
    writeln!(
        out,
        "element vertex {vertices}\nproperty double x\nproperty double y\nproperty double z"
    )?;
    writeln!(
        out,
        "property float deposit_ul_per_cm2\nproperty float film_um\nproperty int organ\nproperty uchar red\nproperty uchar green\nproperty uchar blue"
    )?;
    writeln!(out, "element face {n}\nproperty list uchar int vertex_indices\nend_header")?;
    for (corners, face) in triangles.iter().zip(faces) {
        for p in corners {
            for x in [p.x, p.y, p.z] {
                out.write_all(&x.to_le_bytes())?;
            }
            out.write_all(&(face.deposit_ul_per_cm2 as f32).to_le_bytes())?;
            out.write_all(&(face.film_um as f32).to_le_bytes())?;
            out.write_all(&(face.organ as i32).to_le_bytes())?;
            out.write_all(&face.colour)?;
        }
    }
    for v in (0..vertices).step_by(3) {
        out.write_all(&[3])?;
        for i in v..v + 3 {
            out.write_all(&i.to_le_bytes())?;
        }
    }
    Ok(())
}
