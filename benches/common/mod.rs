//! What the canopy benches share: the canopy of rows they cast through.

use std::path::{Path, PathBuf};

/// Rows of the committed wheat model: 36 x 35 plants of 816 triangles = 1 028 160.
pub fn rows_scene(dir: &Path) -> PathBuf {
    let model = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/plants/wheat-bbch30.obj");
    let text = format!(
        r#"seed = 1
droplets = 1
spray_time_s = 1.0
end_time_s = 1.0
[physics]
effects = ["gravity", "drag"]
[domain]
min_m = [-10.0, -10.0, 0.0]
max_m = [10.0, 10.0, 2.0]
[[nozzles]]
parametric = {{ fan_angle_deg = 110.0, flow_rate_l_min = 1.0, pressure_bar = 3.0, dv10_um = 100.0, dv50_um = 200.0, dv90_um = 350.0 }}
position_m = [0.0, 0.0, 1.5]
[[targets]]
kind = "canopy"
name = "wheat"
[[targets.rows]]
model = "{}"
origin_m = [-2.2, -2.2, 0.0]
rows = 36
row_spacing_m = 0.125
plants_per_row = 35
plant_spacing_m = 0.125
random_yaw = true
seed = 1
"#,
        model.display()
    );
    let path = dir.join("rows.toml");
    std::fs::write(&path, text).unwrap();
    path
}
