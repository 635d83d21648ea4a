//! VTK XML unstructured grids of triangles with per-cell fields and named field data, which
//! ParaView opens. The data is binary (raw appended, little-endian), so a mesh of millions of
//! triangles is written and read without formatting or parsing a number; the blocks and
//! arrays are written as `vti.rs`'s image data writes them too.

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

    fn len(&self) -> usize {
        match self {
            Values::Float64(v) => v.len(),
            Values::UInt64(v) => v.len(),
            Values::Int64(v) => v.len(),
        }
    }

    /// The values' block of appended data: its length in bytes, then the values.
    fn write_block(&self, out: &mut impl Write) -> std::io::Result<()> {
        out.write_all(&(8 * self.len() as u64).to_le_bytes())?;
        match self {
            Values::Float64(v) => v.iter().try_for_each(|x| out.write_all(&x.to_le_bytes())),
            Values::UInt64(v) => v.iter().try_for_each(|x| out.write_all(&x.to_le_bytes())),
            Values::Int64(v) => v.iter().try_for_each(|x| out.write_all(&x.to_le_bytes())),
        }
    }
}

/// A list of names (`vtkStringArray`) in a file's field data: values that belong to no
/// point or cell, such as what each organ number names.
pub struct Names<'a> {
    pub name: &'a str,
    pub names: Vec<&'a str>,
}

/// The file's first lines, up to its data set's element, for a data set of `kind`.
pub(super) fn open(out: &mut impl Write, kind: &str) -> std::io::Result<()> {
    writeln!(out, "<?xml version=\"1.0\"?>")?;
    writeln!(
        out,
        "<VTKFile type=\"{kind}\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">"
    )
}

/// The field data's string arrays, written as VTK's XML writer writes them in ASCII: each
/// name's bytes as (signed) char codes, each name ended by a 0.
fn field_data(out: &mut impl Write, lists: &[Names]) -> std::io::Result<()> {
    if lists.is_empty() {
        return Ok(());
    }
    writeln!(out, "<FieldData>")?;
    for list in lists {
        writeln!(
            out,
            "<Array type=\"String\" Name=\"{}\" NumberOfTuples=\"{}\" format=\"ascii\">",
            list.name,
            list.names.len()
        )?;
        for name in &list.names {
            for &b in name.as_bytes() {
                write!(out, "{} ", b as i8)?;
            }
            writeln!(out, "0")?;
        }
        writeln!(out, "</Array>")?;
    }
    writeln!(out, "</FieldData>")
}

/// Where each block of `bytes` bytes starts in the appended data, each block preceded by its
/// length (header_type UInt64), which the offsets count too.
pub(super) fn offsets(bytes: impl Iterator<Item = u64>) -> Vec<u64> {
    bytes
        .scan(0, |at, b| {
            let offset = *at;
            *at += 8 + b;
            Some(offset)
        })
        .collect()
}

/// A named field's array, whose data is appended at `offset`.
pub(super) fn field_array(name: &str, values: &Values, offset: u64) -> String {
    let ty = values.vtk_type();
    format!("<DataArray type=\"{ty}\" Name=\"{name}\" format=\"appended\" offset=\"{offset}\"/>")
}

/// The appended data: the blocks' of `before` (written by the caller), then the fields'.
pub(super) fn appended<W: Write>(
    out: &mut W,
    before: impl FnOnce(&mut W) -> std::io::Result<()>,
    fields: &[(&str, Values)],
) -> std::io::Result<()> {
    write!(out, "<AppendedData encoding=\"raw\">\n_")?;
    before(out)?;
    fields.iter().try_for_each(|(_, values)| values.write_block(out))?;
    writeln!(out, "\n</AppendedData>\n</VTKFile>")
}

/// VTK's cell type of a triangle.
const TRIANGLE: u8 = 5;

/// Triangles that share no vertices, with named per-cell fields of one value per triangle
/// and lists of names as field data.
pub fn write<W: Write>(
    out: &mut W,
    triangles: &[[Vec3; 3]],
    fields: &[(&str, Values)],
    lists: &[Names],
) -> std::io::Result<()> {
    let n = triangles.len() as u64;
    // Points, connectivity, offsets, types, then the fields.
    let blocks = [72 * n, 24 * n, 8 * n, n];
    let offsets = offsets(blocks.into_iter().chain(fields.iter().map(|_| 8 * n)));
    let array = |ty: &str, name: &str, offset: u64| {
        format!(
            "<DataArray type=\"{ty}\" Name=\"{name}\" format=\"appended\" offset=\"{offset}\"/>"
        )
    };
    open(out, "UnstructuredGrid")?;
    writeln!(out, "<UnstructuredGrid>")?;
    field_data(out, lists)?;
    writeln!(out, "<Piece NumberOfPoints=\"{}\" NumberOfCells=\"{n}\">", 3 * n)?;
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
        writeln!(out, "{}", field_array(name, values, offset))?;
    }
    writeln!(out, "</CellData>\n</Piece>\n</UnstructuredGrid>")?;
    let mesh = |out: &mut W| {
        let mut lengths = blocks.map(u64::to_le_bytes).into_iter();
        let mut length = || lengths.next().expect("a length per block");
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
        (0..n).try_for_each(|_| out.write_all(&[TRIANGLE]))
    };
    appended(out, mesh, fields)
}
