//! Legacy VTK polydata with per-triangle cell data, which ParaView opens directly.

use std::io::Write;

/// A triangle mesh with named per-cell scalar fields.
pub struct CellMesh<'a> {
    pub title: &'a str,
    pub triangles: &'a [[crate::Vec3; 3]],
    pub fields: &'a [(&'a str, Vec<f64>)],
}

pub fn write(out: &mut impl Write, mesh: &CellMesh) -> std::io::Result<()> {
    let n = mesh.triangles.len();
    writeln!(out, "# vtk DataFile Version 3.0\n{}\nASCII\nDATASET POLYDATA", mesh.title)?;
    writeln!(out, "POINTS {} double", 3 * n)?;
    for t in mesh.triangles {
        for p in t {
            writeln!(out, "{} {} {}", p.x, p.y, p.z)?;
        }
    }
    writeln!(out, "POLYGONS {n} {}", 4 * n)?;
    for i in 0..n {
        writeln!(out, "3 {} {} {}", 3 * i, 3 * i + 1, 3 * i + 2)?;
    }
    writeln!(out, "CELL_DATA {n}")?;
    for (name, values) in mesh.fields {
        writeln!(out, "SCALARS {name} double 1\nLOOKUP_TABLE default")?;
        for v in values {
            writeln!(out, "{v}")?;
        }
    }
    Ok(())
}
