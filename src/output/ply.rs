//! ASCII PLY with per-face colour and organ id, which Blender and MeshLab open.

use crate::Vec3;
use std::io::Write;

pub fn write(
    out: &mut impl Write,
    triangles: &[[Vec3; 3]],
    colours: &[[u8; 3]],
    organs: &[i64],
) -> std::io::Result<()> {
    let n = triangles.len();
    writeln!(out, "ply\nformat ascii 1.0\ncomment dropcast deposit, colour by deposit_ul_per_cm2")?;
    writeln!(
        out,
        "element vertex {}\nproperty double x\nproperty double y\nproperty double z",
        3 * n
    )?;
    writeln!(out, "element face {n}\nproperty list uchar int vertex_indices")?;
    writeln!(
        out,
        "property uchar red\nproperty uchar green\nproperty uchar blue\nproperty int organ\nend_header"
    )?;
    for t in triangles {
        for p in t {
            writeln!(out, "{} {} {}", p.x, p.y, p.z)?;
        }
    }
    for (i, (c, organ)) in colours.iter().zip(organs).enumerate() {
        writeln!(
            out,
            "3 {} {} {} {} {} {} {organ}",
            3 * i,
            3 * i + 1,
            3 * i + 2,
            c[0],
            c[1],
            c[2]
        )?;
    }
    Ok(())
}
