//! What a user cannot see in a scene file: where the canopies stand, how high the nozzles
//! and their generation planes are above them, and the likely mistakes (a unit mix-up, a
//! Y-up model read as Z-up, plants sunk into the ground, droplets born inside the canopy,
//! droplets that can never land). `dropcast check` prints it; `dropcast run` prints the
//! warnings before it starts.

use super::Scene;
use super::error::{Bounds, SetBy, point};
use crate::geometry::{Aabb, Canopy};
use crate::nozzle::DiameterSampler;

/// A canopy target as placed.
#[derive(Clone, Debug)]
pub struct CanopySurvey {
    /// Index into [`Scene::targets`].
    pub target: usize,
    pub bounds: Aabb,
}

#[derive(Clone, Debug, Default)]
pub struct Survey {
    pub canopies: Vec<CanopySurvey>,
    pub warnings: Vec<String>,
}

/// Plants shorter or taller than this are no crop, m: most likely a unit mix-up.
const SHORTEST_PLANT_M: f64 = 0.01;
const TALLEST_PLANT_M: f64 = 10.0;
/// More layers of surface than this over the ground is no canopy (a leaf area index is
/// rarely above 10) but stacked copies of faces.
const MAX_LAYERS: f64 = 100.0;
/// Plants standing on the ground reach below it by round-off, not by a millimetre.
const BELOW_GROUND_TOLERANCE_M: f64 = 1e-3;

/// Surveys a scene.
pub fn survey(scene: &Scene) -> Survey {
    let mut s = Survey::default();
    for (t, target) in scene.targets.iter().enumerate() {
        let Some(canopy) = target.shape.canopy() else { continue };
        let name = &target.name;
        let start = scene.target_start_pose(t);
        let plants: Vec<Aabb> =
            canopy.plants.iter().map(|p| canopy.plant_bounds(p).transformed(&start)).collect();
        let bounds = plants.iter().copied().reduce(Aabb::union).unwrap_or_default();
        model_warnings(&mut s.warnings, name, canopy);
        let size = bounds.size();
        let layers = projected_area_m2(canopy) / (size.x * size.y).max(f64::MIN_POSITIVE);
        if layers > MAX_LAYERS {
            s.warnings.push(format!(
                "canopy `{name}`: its triangles lie {layers:.0} layers deep on average over the ground they cover (a crop's leaves lie a few, under {MAX_LAYERS}): every droplet that crosses them tests most of them and the run will be slow; look for stacked or repeated faces in its models"
            ));
        }
        if let Some(ground) = scene.ground_z_m {
            let below: Vec<f64> = plants
                .iter()
                .map(|b| ground - b.min.z)
                .filter(|&depth| depth > BELOW_GROUND_TOLERANCE_M)
                .collect();
            if let Some(deepest) = below.iter().copied().reduce(f64::max) {
                s.warnings.push(format!(
                    "canopy `{name}`: {} of {} plants reach below the ground (by up to {deepest:.3} m): a plant's base should sit on the ground (z = {ground} m)",
                    below.len(),
                    plants.len()
                ));
            }
        }
        for (k, n) in scene.nozzles.iter().enumerate() {
            let (_, plane) = scene.nozzle_at_start(k);
            // A nozzle that travels may pass over the canopy wherever it starts.
            let over = scene.nozzle_moves(k)
                || plane.x >= bounds.min.x
                    && plane.x <= bounds.max.x
                    && plane.y >= bounds.min.y
                    && plane.y <= bounds.max.y;
            if over && plane.z < bounds.max.z {
                s.warnings.push(format!(
                    "nozzle `{}`: its {} (z = {:.3} m) lies inside canopy `{name}` (top at z = {:.3} m): droplets are born among the leaves, and leaves above them get none; raise the nozzle",
                    n.name,
                    n.model.birth_place(),
                    plane.z,
                    bounds.max.z
                ));
            }
        }
        s.canopies.push(CanopySurvey { target: t, bounds });
    }
    for n in &scene.nozzles {
        for (k, p) in n.model.points.iter().enumerate() {
            let held = p.diameter.held_fraction();
            if held < DiameterSampler::MIN_HELD_FRACTION {
                s.warnings.push(format!(
                    "nozzle `{}`: at point {k} of its model `{}` the diameter distribution has only {:.1} % of itself inside the model's diameter range; a fit truncated to an instrument's range may do so, but a distribution written by hand is then mostly never drawn",
                    n.name,
                    n.model.name,
                    100.0 * held
                ));
                break;
            }
        }
    }
    if !scene.effects.gravity {
        let steps = scene.end_time_s / scene.accuracy.max_step_s;
        let limit = if steps > scene.accuracy.max_steps as f64 {
            format!(
                "; after accuracy.max_steps = {} steps each is stopped and booked as airborne (summary.json counts them)",
                scene.accuracy.max_steps
            )
        } else {
            String::new()
        };
        s.warnings.push(format!(
            "without gravity droplets settle nowhere: every droplet that misses the targets flies until end_time_s = {} s{limit}; a run can take up to {:.1e} steps",
            scene.end_time_s,
            scene.droplets as f64 * steps.min(scene.accuracy.max_steps as f64)
        ));
    }
    if let Some(f) = &scene.field {
        field_warnings(&mut s.warnings, scene, f);
    }
    resolution_warnings(&mut s.warnings, &scene.motion);
    s
}

/// Periodic motions the bodies' poses show only roughly (a sway's peaks cut by more than
/// 5 %), and those bodies.csv records too seldom to show at all (it would show them slower,
/// still or reversed). Motions the poses cannot show are refused when the scene is read.
fn resolution_warnings(warnings: &mut Vec<String>, motion: &crate::bodies::Motion) {
    use crate::bodies::{
        BodyKind, GOOD_POSES_PER_PERIOD, ROW_INTERVAL_S, apparent_frequency_hz, rate_of,
    };
    let step_s = motion.step_s;
    let rows_s = ROW_INTERVAL_S.max(step_s);
    for (i, body) in motion.bodies.iter().enumerate() {
        let BodyKind::Kinematic(p) = &body.kind else { continue };
        for (part, period_s) in p.periods() {
            let (poses, rows) = (period_s / step_s, period_s / rows_s);
            if poses < GOOD_POSES_PER_PERIOD {
                warnings.push(format!(
                    "body `{}`: bodies[{i}].{part} repeats every {period_s:.3e} s, {poses:.1} recorded poses a period (dynamics.step_ms = {}): the straight segments between them cut its extremes by up to {:.0} %; set dynamics.step_ms to at most {:.3} for {GOOD_POSES_PER_PERIOD} poses a period",
                    body.name,
                    1e3 * step_s,
                    100.0 * (1.0 - (std::f64::consts::PI / poses).cos()),
                    1e3 * period_s / GOOD_POSES_PER_PERIOD
                ));
            }
            if rows < 2.0 {
                warnings.push(format!(
                    "body `{}`: bodies[{i}].{part} repeats every {period_s:.3e} s, but bodies.csv has a row every {} ms ({rows:.2} rows a period, fewer than the 2 that Nyquist asks): its rows show the motion at {} instead of {}; the flights see every pose, not the rows",
                    body.name,
                    1e3 * rows_s,
                    rate_of(&part, apparent_frequency_hz(period_s, rows_s)),
                    rate_of(&part, 1.0 / period_s)
                ));
            }
        }
    }
}

/// The first nozzle that a moving body carries out of the domain while it sprays (its
/// orifice or its generation plane's centre), as the refusal to print: its droplets would
/// be born outside and be booked as having left the domain.
pub fn nozzle_leaving_domain(
    scene: &Scene,
    bodies: &[(String, crate::geometry::Track)],
) -> Option<String> {
    let d = &scene.domain;
    for (n, nozzle) in scene.nozzles.iter().enumerate() {
        let Some(b) = scene.nozzle_bodies[n] else { continue };
        let (name, track) = &bodies[b as usize];
        let [start, end] = scene.spray_windows_s[n];
        // Every recorded pose while it sprays, and the poses where the spray starts and ends.
        let within = track.samples().filter(|(t, _)| (start..=end).contains(t));
        let ends = [start, end].map(|t| (t, track.pose_at(t)));
        let spraying = within.map(|(t, p)| (t, *p)).chain(ends);
        for (t, pose) in spraying {
            let orifice = pose.transform_point(nozzle.position);
            let plane = pose.transform_point(nozzle.birth_centre());
            let Some((what, at)) = [("orifice", orifice), (nozzle.model.birth_place(), plane)]
                .into_iter()
                .find(|(_, p)| !d.contains(*p))
            else {
                continue;
            };
            let (bounds, widen) = match scene.field {
                Some(_) => (Bounds { aabb: *d, set_by: SetBy::Field }, ""),
                None => (
                    Bounds { aabb: *d, set_by: SetBy::Domain },
                    "widen the domain (domain.min_m, domain.max_m), ",
                ),
            };
            return Some(format!(
                "nozzle `{}`: body `{name}` carries its {what} out of the domain while it sprays: at t = {t:.3} s it is at {} m, where {}; droplets born there would all be booked as having left the domain. Slow body `{name}`, {widen}or end the spray sooner (spray_time_s)",
                nozzle.name,
                point(at),
                bounds.crossed(&Aabb::around([at])),
            ));
        }
    }
    None
}

/// Trials take their drift across the wind: ISO 22866 accepts a wind within 30 degrees of
/// the normal to the field's edge.
const LARGEST_WIND_ANGLE_DEG: f64 = 30.0;

fn field_warnings(warnings: &mut Vec<String>, scene: &Scene, field: &super::Field) {
    let at = crate::Vec3::new(0.0, 0.0, scene.ground_z_m() + field.height_m);
    let wind = scene.wind.velocity_at(at);
    let angle = wind.y.atan2(wind.x).to_degrees();
    if wind.x.hypot(wind.y) > 0.0 && angle.abs() > LARGEST_WIND_ANGLE_DEG {
        warnings.push(format!(
            "the wind at the boom blows {angle:.0} deg from +X, more than {LARGEST_WIND_ANGLE_DEG} deg off the normal to the field's edge: the drift curve is still read along +X"
        ));
    }
    if field.method == super::FieldMethod::Superposition && scene.jets.is_some() {
        warnings.push(
            "field.method = \"superposition\" with entrained_air: the flown nozzle sprays in its own jet, not in its neighbours' too, so drift comes out higher than the whole boom's (README, \"Field drift trials\"); method = \"direct\" flies every nozzle in every jet".to_string(),
        );
    }
}

/// Warnings about the models of one canopy: sizes no crop has, a model lying on its side,
/// and faces repeated in the files.
fn model_warnings(warnings: &mut Vec<String>, name: &str, canopy: &Canopy) {
    for (m, model) in canopy.models.iter().enumerate() {
        let scales = canopy.plants.iter().filter(|p| p.model == m).map(|p| p.scale);
        let hi = scales.fold(0.0f64, f64::max);
        if hi == 0.0 {
            continue;
        }
        let b = model.bounds();
        let size = b.size();
        let tallest = hi * size.z;
        let largest = size.max_element() * hi;
        let model_name = &model.name;
        if largest < SHORTEST_PLANT_M || tallest > TALLEST_PLANT_M {
            warnings.push(format!(
                "canopy `{name}`: model `{model_name}` is {tallest:.3e} m tall and {:.3e} m across as placed: no crop is that size; check unit_m (metres per unit of the file: 0.01 for centimetres, 0.001 for millimetres)",
                hi * size.x.max(size.y)
            ));
        }
        // On its side, a plant reaches far along one horizontal axis from its base (the
        // model's origin) and is short; a rosette is wide but centred on its base.
        for (axis, label) in [(0, "X"), (1, "Y")] {
            let extent = size[axis];
            let centre = 0.5 * (b.min[axis] + b.max[axis]);
            if extent > 1.5 * size.z && centre.abs() > 0.3 * extent {
                warnings.push(format!(
                    "canopy `{name}`: model `{model_name}` looks as if it lies on its side: it reaches {extent:.3} m along {label} from its base but is {:.3} m tall; if the file's up axis is Y (Blender, CloudCompare), set up_axis = \"y\"",
                    size.z
                ));
                break;
            }
        }
        if model.duplicate_triangles > 0 {
            warnings.push(format!(
                "canopy `{name}`: {} faces of model `{model_name}` repeat an earlier face of the same organ and were dropped (a copy would split one surface's deposit and slow every droplet that meets it)",
                model.duplicate_triangles
            ));
        }
    }
}

/// The area of every plant's triangles seen from above, m2.
fn projected_area_m2(canopy: &Canopy) -> f64 {
    let per_model: Vec<f64> = canopy
        .models
        .iter()
        .map(|m| {
            m.organs
                .iter()
                .flat_map(|o| o.triangles.iter().map(|t| t.map(|v| o.vertices[v as usize])))
                .map(|[a, b, c]| 0.5 * (b - a).cross(c - a).z.abs())
                .sum()
        })
        .collect();
    canopy.plants.iter().map(|p| per_model[p.model] * p.scale * p.scale).sum()
}

/// Warnings only the bodies' recorded motion can give: a carried nozzle whose births go
/// down to the ground during the spray (its droplets would be born under it).
pub fn motion_warnings(scene: &Scene, bodies: &[(String, crate::geometry::Track)]) -> Vec<String> {
    let Some(ground) = scene.ground_z_m else { return Vec::new() };
    let mut warnings = Vec::new();
    for (n, nozzle) in scene.nozzles.iter().enumerate() {
        let Some(b) = scene.nozzle_bodies[n] else { continue };
        let (name, track) = &bodies[b as usize];
        let plane = nozzle.birth_centre();
        let lowest = track
            .samples()
            .take_while(|(t, _)| *t <= scene.spray_time_s + track.interval_s())
            .map(|(t, p)| (t, p.transform_point(plane).z))
            .min_by(|a, b| a.1.total_cmp(&b.1));
        if let Some((t, z)) = lowest.filter(|(_, z)| *z <= ground) {
            warnings.push(format!(
                "nozzle `{}`: body `{name}` brings its {} down to z = {z:.3} m at t = {t:.2} s, at or below the ground (z = {ground} m): droplets born there land where they are born; lessen the body's motion or raise the nozzle",
                nozzle.name,
                nozzle.model.birth_place()
            ));
        }
    }
    warnings
}
