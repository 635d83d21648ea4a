//! Real-world OBJ variants load as plant models.

use dropcast::Vec3;
use dropcast::geometry::PlantModel;
use dropcast::scene::{ObjOptions, UpAxis, read_obj};

const Z_UP: ObjOptions = ObjOptions { unit_m: 1.0, up: UpAxis::Z, split_components: false };

fn load(text: &str, options: ObjOptions) -> Result<PlantModel, String> {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("plant.obj");
    std::fs::write(&path, text).unwrap();
    read_obj(&path, options).map_err(|e| e.to_string())
}

#[test]
fn quads_and_ngons_are_triangulated() {
    let m = load("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0\nv 3 0 0\nv 3.5 1 0\nv 2.5 2 0\nv 1.5 1 0\nf 1 2 3 4\nf 5 6 7 8 9\n", Z_UP).unwrap();
    assert_eq!(m.triangle_count(), 2 + 3);
    assert!((m.area_m2() - (1.0 + 2.5)).abs() < 1e-12, "{}", m.area_m2());
}

#[test]
fn several_groups_become_organs_with_their_names() {
    let m = load(
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\ng stem\nf 1 2 3\ng leaf_1\nf 1 2 4\no leaf_2\nf 2 3 4\n",
        Z_UP,
    )
    .unwrap();
    let names: Vec<&str> = m.organs.iter().map(|o| o.name.as_str()).collect();
    assert_eq!(names, ["stem", "leaf_1", "leaf_2"]);
}

#[test]
fn negative_indices_count_back_from_the_last_vertex() {
    let m = load("v 0 0 0\nv 2 0 0\nv 0 2 0\nf -3 -2 -1\nv 5 5 5\n", Z_UP).unwrap();
    assert_eq!(m.triangle_count(), 1);
    assert!((m.area_m2() - 2.0).abs() < 1e-12);
}

#[test]
fn a_missing_mtl_normals_and_texture_coordinates_are_fine() {
    let text = "mtllib nowhere.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\nusemtl leafy\nf 1/1/1 2/1/1 3/1/1\n";
    assert_eq!(load(text, Z_UP).unwrap().triangle_count(), 1);
}

#[test]
fn y_up_files_are_turned_z_up_and_scaled() {
    // A leaf lying flat in a Y-up file (normal +Y), in centimetres.
    let options = ObjOptions { unit_m: 0.01, up: UpAxis::Y, split_components: false };
    let m = load("v 0 10 0\nv 100 10 0\nv 0 10 -100\nf 1 2 3\n", options).unwrap();
    let o = &m.organs[0];
    assert!(o.vertices.iter().all(|v| (v.z - 0.1).abs() < 1e-12), "{:?}", o.vertices);
    let [a, b, c] = o.triangles[0].map(|i| o.vertices[i as usize]);
    let normal = (b - a).cross(c - a);
    assert!(normal.z > 0.0 && (m.area_m2() - 0.5).abs() < 1e-12, "{normal:?}");
}

#[test]
fn one_group_splits_into_its_connected_components() {
    let text = "g plant\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nv 5 0 0\nv 6 0 0\nv 5 1 0\nf 1 2 3\nf 2 4 3\nf 5 6 7\n";
    let whole = load(text, Z_UP).unwrap();
    assert_eq!(whole.organs.len(), 1);
    let options = ObjOptions { split_components: true, ..Z_UP };
    let split = load(text, options).unwrap();
    let parts: Vec<(&str, usize)> =
        split.organs.iter().map(|o| (o.name.as_str(), o.triangles.len())).collect();
    assert_eq!(parts, [("plant.1", 2), ("plant.2", 1)]);
}

#[test]
fn duplicate_vertices_merge_and_zero_area_triangles_are_dropped_and_counted() {
    // Two triangles written with their own copies of the shared edge, one collinear sliver,
    // one with a repeated corner, a point and a line.
    let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0\nf 1 2 3\nf 4 5 6\nf 1 2 7\nf 1 1 2\np 1\nl 1 2\n";
    let m = load(text, Z_UP).unwrap();
    assert_eq!(m.triangle_count(), 2);
    assert_eq!(m.degenerate_triangles, 2);
    assert_eq!(m.organs[0].vertices.len(), 4, "{:?}", m.organs[0].vertices);
    assert_eq!(m.organs[0].vertices[0], Vec3::ZERO);
}

#[test]
fn malformed_files_name_the_file_and_line() {
    let e = load("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n", Z_UP).unwrap_err();
    assert!(e.contains("plant.obj:4"), "{e}");
    let e = load("v 0 0 0\nv 1 zero 0\nv 0 1 0\nf 1 2 3\n", Z_UP).unwrap_err();
    assert!(e.contains("plant.obj:2"), "{e}");
    let e = load("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x\n", Z_UP).unwrap_err();
    assert!(e.contains("plant.obj:4"), "{e}");
    let e = load("# nothing\n", Z_UP).unwrap_err();
    assert!(e.contains("plant.obj") && e.contains("no surface"), "{e}");
}

#[test]
fn a_vertex_that_is_not_a_finite_number_is_refused_with_its_line() {
    for bad in ["nan", "inf", "-inf", "1e400"] {
        let text = format!("v 0 0 0\nv 1 0 0\nv {bad} 0 0.3\nf 1 2 3\n");
        let e = load(&text, Z_UP).unwrap_err();
        assert!(e.contains("plant.obj:3:") && e.contains("not a finite number"), "{bad}: {e}");
    }
}

#[test]
fn a_latin1_comment_does_not_stop_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("plant.obj");
    let mut bytes = b"# Export de la plante \xe9t\xe9 2024\nv 0 0 0\nv 1 0 0\nv 0 1 0\ng feuille_\xe0\nf 1 2 3\n".to_vec();
    bytes.extend_from_slice("g tige\nf 1 3 2\n".as_bytes());
    std::fs::write(&path, bytes).unwrap();
    let m = read_obj(&path, Z_UP).unwrap();
    let names: Vec<&str> = m.organs.iter().map(|o| o.name.as_str()).collect();
    assert_eq!(names, ["feuille_\u{e0}", "tige"]);
}

#[test]
fn a_group_named_again_later_adds_to_the_same_organ() {
    let m = load(
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\ng leaf\nf 1 2 3\ng stem\nf 1 2 4\ng leaf\nf 2 3 4\n",
        Z_UP,
    )
    .unwrap();
    let names: Vec<&str> = m.organs.iter().map(|o| o.name.as_str()).collect();
    assert_eq!(names, ["leaf", "stem"]);
    assert_eq!(m.organs[0].triangles.len(), 2);
}

#[test]
fn repeated_faces_are_dropped_and_counted() {
    // 100 000 copies of one face: as an exporter that duplicates faces writes them. They
    // would split one surface's deposit at random and slow every ray through it.
    let mut text = String::from("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\n");
    for i in 0..100_000 {
        text += if i % 2 == 0 { "f 1 2 3\n" } else { "f 3 2 1\n" };
    }
    text += "f 2 4 3\n";
    let m = load(&text, Z_UP).unwrap();
    assert_eq!(m.triangle_count(), 2);
    assert_eq!(m.duplicate_triangles, 99_999);
}

#[test]
fn split_components_are_named_from_the_lowest_up() {
    // A stem from the base to 0.5 m, and two leaves, written top leaf first.
    let text = "v 0 0.5 0.4\nv 0.2 0.5 0.45\nv 0.1 0.6 0.45\n\
                v 0 0 0\nv 0.01 0 0\nv 0 0 0.5\n\
                v 0 -0.5 0.2\nv 0.2 -0.5 0.25\nv 0.1 -0.6 0.25\n\
                g plant\nf 1 2 3\nf 4 5 6\nf 7 8 9\n";
    let m = load(text, ObjOptions { split_components: true, ..Z_UP }).unwrap();
    let lows: Vec<(String, f64)> = m
        .organs
        .iter()
        .map(|o| (o.name.clone(), o.vertices.iter().map(|v| v.z).fold(f64::INFINITY, f64::min)))
        .collect();
    assert_eq!(
        lows,
        [("plant.1".to_string(), 0.0), ("plant.2".to_string(), 0.2), ("plant.3".to_string(), 0.4)]
    );
}
