//! Meshing of a horizontal flat plate.

use crate::Vec3;

/// Vertices and counter-clockwise (seen from above, so the front face points up) triangles of
/// a horizontal plate of `size_m` = [along X, along Y] centred on `center`, cut into square
/// cells of about `cell_m`, two triangles each.
pub fn plate_mesh(center: Vec3, size_m: [f64; 2], cell_m: f64) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let (nx, ny) = plate_cells(size_m, cell_m);
    let (nx, ny) = (nx as u32, ny as u32);
    let corner = center - Vec3::new(0.5 * size_m[0], 0.5 * size_m[1], 0.0);
    let (dx, dy) = (size_m[0] / nx as f64, size_m[1] / ny as f64);
    let mut vertices = Vec::with_capacity(((nx + 1) * (ny + 1)) as usize);
    for j in 0..=ny {
        for i in 0..=nx {
            vertices.push(corner + Vec3::new(i as f64 * dx, j as f64 * dy, 0.0));
        }
    }
    let at = |i: u32, j: u32| j * (nx + 1) + i;
    let mut triangles = Vec::with_capacity((2 * nx * ny) as usize);
    for j in 0..ny {
        for i in 0..nx {
            triangles.push([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
            triangles.push([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
        }
    }
    (vertices, triangles)
}

/// Cells along X and along Y of a plate of `size_m` cut into cells of about `cell_m`.
pub fn plate_cells(size_m: [f64; 2], cell_m: f64) -> (u64, u64) {
    let cells = |side: f64| (side / cell_m).ceil().max(1.0) as u64;
    (cells(size_m[0]), cells(size_m[1]))
}
