//! VTK XML unstructured grids of triangles with per-cell fields, which ParaView opens. The
//! data is binary (raw appended, little-endian), so a mesh of millions of triangles is
//! written and read without formatting or parsing a number.

use crate::Vec3;
use std::io::Write;

/// A cell field's values, in the VTK type that holds them exactly.
pub enum Values<'a> {
    Float64(&'a [f64]),
    UInt64(&'a [u64]),
    Int64(&'a [i64]),
}

impl Values<'_> {
    fn vtk_type(&self) -> &'static str {
        match self {
            Values::Float64(_) => "Float64",
            Values::UInt64(_) => "UInt64",
            Values::Int64(_) => "Int64",
        }
    }
}

/// VTK's cell type of a triangle.
const TRIANGLE: u8 = 5;

/// Triangles that share no vertices, with named per-cell fields of one value per triangle.
pub fn write(
    out: &mut impl Write,
    triangles: &[[Vec3; 3]],
    fields: &[(&str, Values)],
) -> std::io::Result<()> {
    let n = triangles.len() as u64;
    // Points, connectivity, offsets, types, then the fields; each block is preceded by its
    // length in bytes (header_type UInt64), and its offset counts those lengths too.
    let bytes = [72 * n, 24 * n, 8 * n, n].into_iter().chain(fields.iter().map(|_| 8 * n));
    let offsets: Vec<u64> = bytes
        .clone()
        .scan(0, |at, b| {
            let offset = *at;
            *at += 8 + b;
            Some(offset)
        })
        .collect();
    let array = |ty: &str, name: &str, offset: u64| {
        format!(
            "<DataArray type=\"{ty}\" Name=\"{name}\" format=\"appended\" offset=\"{offset}\"/>"
        )
    };
    writeln!(out, "<?xml version=\"1.0\"?>")?;
    writeln!(
        out,
        "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">"
    )?;
    writeln!(
        out,
        "<UnstructuredGrid>\n<Piece NumberOfPoints=\"{}\" NumberOfCells=\"{n}\">",
        3 * n
    )?;
    writeln!(
        out,
        "<Points>\n<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"appended\" offset=\"0\"/>\n</Points>"
    )?;
    writeln!(out, "<Cells>")?;
    writeln!(out, "{}", array("Int64", "connectivity", offsets[1]))?;
    writeln!(out, "{}", array("Int64", "offsets", offsets[2]))?;
    writeln!(out, "{}", array("UInt8", "types", offsets[3]))?;
    writeln!(out, "</Cells>\n<CellData>")?;
    for ((name, values), &offset) in fields.iter().zip(&offsets[4..]) {
        writeln!(out, "{}", array(values.vtk_type(), name, offset))?;
    }
    writeln!(out, "</CellData>\n</Piece>\n</UnstructuredGrid>")?;
    write!(out, "<AppendedData encoding=\"raw\">\n_")?;

    let mut bytes = bytes.map(u64::to_le_bytes);
    let mut length = || bytes.next().expect("a length per block");
    out.write_all(&length())?;
    for x in triangles.iter().flatten().flat_map(|p| [p.x, p.y, p.z]) {
        out.write_all(&x.to_le_bytes())?;
    }
    out.write_all(&length())?;
    for v in 0..3 * n as i64 {
        out.write_all(&v.to_le_bytes())?;
    }
    out.write_all(&length())?;
    for i in 1..=n as i64 {
        out.write_all(&(3 * i).to_le_bytes())?;
    }
    out.write_all(&length())?;
    for _ in 0..n {
        out.write_all(&[TRIANGLE])?;
    }
    for (_, values) in fields {
        out.write_all(&length())?;
        match values {
            Values::Float64(v) => v.iter().try_for_each(|x| out.write_all(&x.to_le_bytes()))?,
            Values::UInt64(v) => v.iter().try_for_each(|x| out.write_all(&x.to_le_bytes()))?,
            Values::Int64(v) => v.iter().try_for_each(|x| out.write_all(&x.to_le_bytes()))?,
        }
    }
    writeln!(out, "\n</AppendedData>\n</VTKFile>")
}
