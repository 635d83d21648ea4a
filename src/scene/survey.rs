//! What a user cannot see in a scene file: where the canopies stand, how high the nozzles
//! and their generation planes are above them, and the likely mistakes (a unit mix-up, a
//! Y-up model read as Z-up, plants sunk into the ground, droplets born inside the canopy,
//! droplets that can never land). `dropcast check` prints it; `dropcast run` prints the
//! warnings before it starts.

use super::Scene;
use super::error::{Bounds, SetBy, point};
use crate::geometry::{Aabb, Canopy, PlantModel};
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
            "field.method = \"superposition\" with entrained_air: the flown nozzle sprays in its own jet, not in its neighbours' too, so drift comes out higher than the whole boom's (docs/src/field-drift.md); method = \"direct\" flies every nozzle in every jet".to_string(),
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
        if let Some(misread) = misread(model, hi) {
            warnings.push(format!("canopy `{name}`: {}", misread.hint));
        }
        if model.duplicate_triangles > 0 {
            warnings.push(format!(
                "canopy `{name}`: {} faces of model `{}` repeat an earlier face of the same organ and were dropped (a copy would split one surface's deposit and slow every droplet that meets it)",
                model.duplicate_triangles, model.name
            ));
        }
    }
}

/// A model whose shape says its file was read with the wrong unit or up axis: the reading
/// option to change (`unit_m`, `up_axis`) and a hint with the model's sizes.
pub(super) struct Misread {
    pub option: &'static str,
    pub hint: String,
}

/// How `model`, placed at `scale`, looks misread, if it does. Sizes come first: a file in
/// millimetres read as metres is also far too wide for its domain, and the size says why.
pub(super) fn misread(model: &PlantModel, scale: f64) -> Option<Misread> {
    let b = model.bounds();
    let size = b.size() * scale;
    let (largest, tall) = (size.max_element(), size.z);
    let m = &model.name;
    if largest < SHORTEST_PLANT_M || tall > TALLEST_PLANT_M {
        let (factor, way) =
            if largest < SHORTEST_PLANT_M { (1e3, "larger") } else { (1e-3, "smaller") };
        let unit = if largest < SHORTEST_PLANT_M {
            "metres read as millimetres"
        } else {
            "millimetres read as metres"
        };
        return Some(Misread {
            option: "unit_m",
            hint: format!(
                "model `{m}` is {} m tall and {} m across as placed: no crop is that size; a file in {unit}? check unit_m (metres per unit of the file: 0.01 for centimetres, 0.001 for millimetres): 1000 times {way}, it would be {} m across",
                sig3(tall),
                sig3(size.x.max(size.y)),
                sig3(factor * size.x.max(size.y))
            ),
        });
    }
    // Plants stand on their base, the model's origin. A model that rises from its base
    // along +Y or -Y while it reaches well below that base along Z is a Y-up file read as
    // Z-up (or the other way round): the reading option swaps exactly these two axes.
    let (lo, hi) = (b.min * scale, b.max * scale);
    let below_base = -lo.z;
    let sunk = size.y > 0.0 && below_base > 0.25 * size.z;
    let up = if sunk && -lo.y <= 0.05 * size.y {
        Some(("+Y", "y"))
    } else if sunk && hi.y <= 0.05 * size.y {
        Some(("-Y", "z"))
    } else {
        None
    };
    // A flat model lying along a horizontal axis, reaching far from its base.
    let lying = [(0, "X"), (1, "Y")].into_iter().find(|&(axis, _)| {
        let centre = 0.5 * (lo[axis] + hi[axis]);
        size[axis] > 1.5 * size.z && centre.abs() > 0.3 * size[axis]
    });
    let hint = match (up, lying) {
        (Some((along, axis)), _) => format!(
            "model `{m}` lies on its side as read: it rises {} m along {along} from its base and spans {} m along Z, {} m of it below its base; if the file's up axis is {}, set up_axis = \"{axis}\"",
            sig3(size.y),
            sig3(size.z),
            sig3(below_base),
            if axis == "y" { "Y (Blender, CloudCompare)" } else { "Z" },
        ),
        (None, Some((1, _))) => {
            let axis = if lo.y + hi.y > 0.0 { "y" } else { "z" };
            format!(
                "model `{m}` looks as if it lies on its side: it reaches {} m along Y from its base but is {} m tall; if the file's up axis is {}, set up_axis = \"{axis}\"",
                sig3(size.y),
                sig3(size.z),
                if axis == "y" { "Y (Blender, CloudCompare)" } else { "Z" },
            )
        }
        (None, Some(_)) => format!(
            "model `{m}` looks as if it lies on its side: it reaches {} m along X from its base but is {} m tall; up_axis reads only Y-up or Z-up files: turn it upright where it was made",
            sig3(size.x),
            sig3(size.z)
        ),
        (None, None) => return None,
    };
    Some(Misread { option: "up_axis", hint })
}

/// A length as a hint gives it: three significant digits.
fn sig3(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let decimals = (2 - v.abs().log10().floor() as i32).max(0) as usize;
    format!("{v:.decimals$}")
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

/// Warnings only the nozzles' and bodies' places over the spray time can give: a nozzle
/// whose fan never passes over a target or sprays from far above a canopy, a fan wider than
/// the domain, and a carried nozzle whose births go down to the ground during the spray
/// (its droplets would be born under it). `bodies` are the bodies' recorded tracks.
pub fn motion_warnings(scene: &Scene, bodies: &[(String, crate::geometry::Track)]) -> Vec<String> {
    let mut warnings = spray_warnings(scene, bodies);
    let Some(ground) = scene.ground_z_m else { return warnings };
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

/// Booms spray 0.3-1 m above a crop; from much higher, most fine droplets drift away.
const FAR_ABOVE_CANOPY_M: f64 = 1.5;
/// Places of each nozzle looked at over its spray window.
const SPRAY_SAMPLES: usize = 64;

/// A nozzle's place and fan at one time while it sprays.
struct FanAt {
    t: f64,
    /// The centre of its births, m.
    centre: crate::Vec3,
    /// The fan's long axis, horizontal, unit.
    along: crate::Vec3,
}

/// The keys that move nozzle `n`: its body's place, or its own.
fn moved_by(scene: &Scene, n: usize) -> String {
    match (scene.field.is_some(), scene.nozzle_bodies[n]) {
        (true, _) => "field.boom.height_m".into(),
        (false, Some(b)) => format!("bodies[{b}].position_m"),
        (false, None) => format!("nozzles[{n}].position_m"),
    }
}

/// Whether the horizontal segment from `a` to `z` passes over the box `b` (seen from above):
/// the segment clipped to the box's X and Y slabs is not empty.
fn crosses_from_above(a: crate::Vec3, z: crate::Vec3, b: &Aabb) -> bool {
    let (mut enter, mut leave) = (0.0f64, 1.0f64);
    for axis in 0..2 {
        let (from, step) = (a[axis], z[axis] - a[axis]);
        let (lo, hi) = (b.min[axis], b.max[axis]);
        if step == 0.0 {
            if from < lo || from > hi {
                return false;
            }
        } else {
            let (t0, t1) = ((lo - from) / step, (hi - from) / step);
            enter = enter.max(t0.min(t1));
            leave = leave.min(t0.max(t1));
        }
    }
    enter <= leave
}

/// A point as a warning gives it: to the millimetre.
fn millimetres(p: crate::Vec3) -> String {
    format!("[{:.3}, {:.3}, {:.3}]", p.x, p.y, p.z)
}

fn spray_warnings(scene: &Scene, bodies: &[(String, crate::geometry::Track)]) -> Vec<String> {
    let mut warnings = Vec::new();
    let pose_of = |body: Option<u32>, t: f64| match body {
        Some(b) => bodies.get(b as usize).map_or(scene.start_pose(Some(b)), |(_, k)| k.pose_at(t)),
        None => parry3d_f64::math::Pose::IDENTITY,
    };
    let target_body = |t: &crate::geometry::Target| match t.placement {
        crate::geometry::Placement::Fixed => None,
        crate::geometry::Placement::Carried { body } => Some(body),
    };
    let floor = scene.ground_z_m.unwrap_or(scene.domain.min.z);
    // Each target's box in its own frame, once: a field's canopy has a million plants.
    let boxes: Vec<Aabb> = scene.targets.iter().map(|t| t.shape.bounds()).collect();
    for (n, nozzle) in scene.nozzles.iter().enumerate() {
        let model = &nozzle.model;
        let tan_half = model.footprint.y_max_m / model.generation_depth_m;
        let [start, end] = scene.spray_windows_s[n];
        let fans: Vec<FanAt> = (0..SPRAY_SAMPLES)
            .map(|k| {
                let t = start + (end - start) * k as f64 / (SPRAY_SAMPLES - 1) as f64;
                let pose = pose_of(scene.nozzle_bodies[n], t);
                let along = pose.rotation * (nozzle.orientation * crate::Vec3::Y);
                let along = crate::Vec3::new(along.x, along.y, 0.0).normalize_or_zero();
                FanAt { t, centre: pose.transform_point(nozzle.birth_centre()), along }
            })
            .collect();
        // The fan's ends where it comes down to height z, if it is above it.
        let ends = |f: &FanAt, z: f64| {
            let half = (f.centre.z - z) * tan_half;
            let down = crate::Vec3::new(f.centre.x, f.centre.y, z);
            (half > 0.0).then(|| (down - f.along * half, down + f.along * half, half))
        };
        let mut over_any = false;
        // The lowest height of the births over a canopy the fan passes over: the height,
        // the canopy's name and its top.
        let mut lowest: Option<(f64, &str, f64)> = None;
        for (target, at_rest) in scene.targets.iter().zip(&boxes) {
            let body = target_body(target);
            for f in &fans {
                let b = at_rest.transformed(&pose_of(body, f.t));
                let Some((a, z, _)) = ends(f, b.max.z) else { continue };
                if crosses_from_above(a, z, &b) {
                    over_any = true;
                    let height = f.centre.z - b.max.z;
                    if target.shape.canopy().is_some() && lowest.is_none_or(|(h, _, _)| height < h)
                    {
                        lowest = Some((height, &target.name, b.max.z));
                    }
                }
            }
        }
        let name = &nozzle.name;
        let keys = moved_by(scene, n);
        if !scene.targets.is_empty() && !over_any {
            let (first, last) = (&fans[0], &fans[SPRAY_SAMPLES - 1]);
            let spans: Vec<String> = scene
                .targets
                .iter()
                .zip(&boxes)
                .map(|(t, at_rest)| {
                    let b = at_rest.transformed(&pose_of(target_body(t), start));
                    format!(
                        "`{}` spans x {} to {} m, y {} to {} m, top at z = {} m",
                        t.name,
                        sig3(b.min.x),
                        sig3(b.max.x),
                        sig3(b.min.y),
                        sig3(b.max.y),
                        sig3(b.max.z)
                    )
                })
                .collect();
            let path = if scene.nozzle_moves(n) {
                format!(
                    "its births' centre goes from {} to {} m",
                    millimetres(first.centre),
                    millimetres(last.centre)
                )
            } else {
                format!("its births' centre is at {} m", millimetres(first.centre))
            };
            warnings.push(format!(
                "nozzle `{name}`: while it sprays (t = {start} to {end} s) its fan never passes over a target: {path}; {}; move it ({keys}){}",
                spans.join("; "),
                if scene.nozzle_moves(n) { " or spray longer (spray_time_s)" } else { "" }
            ));
        }
        if let Some((height, canopy, top)) = lowest.filter(|(h, _, _)| *h > FAR_ABOVE_CANOPY_M) {
            warnings.push(format!(
                "nozzle `{name}`: its {} passes {} m above the top of canopy `{canopy}` (z = {} m) at the lowest: booms spray 0.3-1 m above a crop, and from {} m up most fine droplets drift away before they reach it; lower it ({keys})",
                model.birth_place(),
                sig3(height),
                sig3(top),
                sig3(height)
            ));
        }
        // A fan wider than the domain: its edges' droplets leave before they land. A field
        // sizes its domain itself, and periodic sides wrap.
        if scene.field.is_none() && !scene.periodic_sides {
            let d = &scene.domain;
            let outside = fans.iter().find_map(|f| {
                let (a, b, half) = ends(f, floor)?;
                let out = |p: crate::Vec3| {
                    p.x < d.min.x || p.x > d.max.x || p.y < d.min.y || p.y > d.max.y
                };
                (out(a) || out(b)).then_some((f.t, a, b, half))
            });
            if let Some((t, a, b, half)) = outside {
                warnings.push(format!(
                    "nozzle `{name}`: at t = {t:.3} s its fan reaches {} m either side where it comes down to z = {} m, from {} to {} m, beyond the domain's sides (x {} to {} m, y {} to {} m): droplets at the fan's edges leave the domain before they land; widen the domain (domain.min_m, domain.max_m) or move the nozzle ({keys})",
                    sig3(half),
                    sig3(floor),
                    millimetres(a),
                    millimetres(b),
                    d.min.x,
                    d.max.x,
                    d.min.y,
                    d.max.y
                ));
            }
        }
    }
    warnings
}
