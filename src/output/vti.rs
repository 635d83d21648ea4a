//! VTK XML image data: a raster of square cells in a plane with per-cell fields (the ground's
//! map, ground.vti), which ParaView opens beside the films' grids. Binary as `vtu.rs`
//! writes them.

use super::vtu::{Values, appended, field_array, offsets, open};
use std::io::Write;

/// A raster of `cells` (along X, along Y) cells of `cell_m`, its lower corner at `origin_m`,
/// in the plane z = `origin_m[2]`, with named fields of one value per cell, row by row along
/// Y, each along X (VTK's order).
pub fn write(
    out: &mut impl Write,
    cells: [usize; 2],
    cell_m: f64,
    origin_m: [f64; 3],
    fields: &[(&str, Values)],
) -> std::io::Result<()> {
    let n = (cells[0] * cells[1]) as u64;
    let offsets = offsets(fields.iter().map(|_| 8 * n));
    // Extents count points: a raster of n cells has n + 1 of them; a plane is one point deep.
    let extent = format!("0 {} 0 {} 0 0", cells[0], cells[1]);
    let [x, y, z] = origin_m;
    open(out, "ImageData")?;
    writeln!(
        out,
        "<ImageData WholeExtent=\"{extent}\" Origin=\"{x} {y} {z}\" Spacing=\"{cell_m} {cell_m} {cell_m}\">"
    )?;
    writeln!(out, "<Piece Extent=\"{extent}\">\n<CellData>")?;
    for ((name, values), &offset) in fields.iter().zip(&offsets) {
        writeln!(out, "{}", field_array(name, values, offset))?;
    }
    writeln!(out, "</CellData>\n</Piece>\n</ImageData>")?;
    appended(out, |_| Ok(()), fields)
}
