//! The scene's `[[bodies]]`, `[terrain]` and `[dynamics]`: what carries nozzles and targets,
//! how it moves, and the uneven ground wheeled bodies ride on. Read into
//! [`crate::bodies::Motion`]; every value is checked here, so that the motion never meets
//! a bad one.

use super::SceneError;
use super::error::{Check, MAX_COORDINATE_M, exactly};
use crate::Vec3;
use crate::bodies::{
    Body, BodyKind, Bump, Cuboid, Dynamic, Hinge, MIN_POSES_PER_PERIOD, Motion, Path, Prescribed,
    Ride, Spin, Sway, SwayMode, Terrain, apparent_frequency_hz, rate_of,
};
use parry3d_f64::glamx::{DQuat, EulerRot};
use parry3d_f64::math::Pose;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

#[derive(Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub(super) struct BodyEntry {
    /// Unique among the bodies; nozzles and targets name it in `body`.
    #[schemars(extend("x-bound" = super::scene_file::NAME))]
    name: String,
    /// How the body moves.
    kind: KindName,
    /// Where the body is at time zero (default: the origin, or the first waypoint).
    #[schemars(extend("x-bound" = super::scene_file::point_bound()))]
    #[serde(default, deserialize_with = "super::scene_file::some_exactly")]
    position_m: Option<[f64; 3]>,
    /// Roll, pitch and yaw at time zero.
    #[schemars(extend("x-bound" = super::scene_file::point_bound()))]
    #[serde(default, deserialize_with = "super::scene_file::some_exactly")]
    rotation_deg: Option<[f64; 3]>,
    /// A kinematic body's constant velocity; not with `waypoints`.
    #[schemars(extend("x-bound" = super::scene_file::point_bound()))]
    #[serde(default, deserialize_with = "super::scene_file::some_exactly")]
    velocity_m_s: Option<[f64; 3]>,
    /// A kinematic body's path, `[time_s, x_m, y_m, z_m]` each, times rising from 0.
    waypoints: Option<Vec<[f64; 4]>>,
    /// A kinematic body's spin about `spin_axis`.
    #[schemars(range(min = -1e4, max = 1e4))]
    spin_rpm: Option<f64>,
    /// The spin's axis (default +Z); needs `spin_rpm`.
    #[schemars(extend("x-bound" = "not zero"))]
    #[serde(default, deserialize_with = "super::scene_file::some_exactly")]
    spin_axis: Option<[f64; 3]>,
    /// A kinematic body's periodic sways about its path.
    sway: Option<Vec<SwayEntry>>,
    /// A kinematic body rides the `[terrain]` on its wheels.
    ride: Option<RideEntry>,
    /// A dynamic body's mass.
    #[schemars(
        extend("x-required" = "required for a dynamic body"),
        range(min = 1e-6, max = 1e9)
    )]
    mass_kg: Option<f64>,
    /// A dynamic body's boxes, for its inertia.
    #[schemars(extend("x-required" = "at least one for a dynamic body"))]
    boxes: Option<Vec<BoxEntry>>,
    /// A dynamic body's hinge to its parent body, a spring and a damper.
    hinge: Option<HingeEntry>,
}

impl BodyEntry {
    /// A kinematic body moving in a straight line at a constant velocity.
    pub(super) fn travelling(name: &str, position_m: [f64; 3], velocity_m_s: [f64; 3]) -> Self {
        BodyEntry {
            name: name.into(),
            kind: KindName::Kinematic,
            position_m: Some(position_m),
            rotation_deg: None,
            velocity_m_s: Some(velocity_m_s),
            waypoints: None,
            spin_rpm: None,
            spin_axis: None,
            sway: None,
            ride: None,
            mass_kg: None,
            boxes: None,
            hinge: None,
        }
    }
}

#[derive(Clone, Copy, PartialEq, Eq, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
enum KindName {
    /// At rest where it is placed.
    Fixed,
    /// Moves as prescribed: velocity or waypoints, spin, sway, ride.
    Kinematic,
    /// Moved by rapier: a mass, boxes and a hinge to its parent.
    Dynamic,
}

#[derive(Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
struct SwayEntry {
    /// What the sway turns or moves.
    mode: ModeName,
    /// A turning mode's amplitude.
    #[schemars(extend("x-required" = "required for roll, pitch and yaw"), range(min = 0, max = MAX_SWAY_DEG))]
    amplitude_deg: Option<f64>,
    /// Heave's amplitude.
    #[schemars(extend("x-required" = "required for heave"), range(min = 0, max = 10))]
    amplitude_m: Option<f64>,
    /// How often the sway repeats.
    #[schemars(
        range(min = 0, max = 1e3),
        extend("x-bound" = format!("at least {MIN_POSES_PER_PERIOD} poses a period at dynamics.step_ms"))
    )]
    frequency_hz: f64,
    /// Where in its period the sway is at time zero.
    #[schemars(extend("x-bound" = "finite"))]
    #[serde(default)]
    phase_deg: f64,
}

#[derive(Clone, Copy, PartialEq, Eq, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
enum ModeName {
    /// About the body's X.
    Roll,
    /// About the body's Y.
    Pitch,
    /// About the body's Z.
    Yaw,
    /// Up and down.
    Heave,
}

#[derive(Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
struct RideEntry {
    /// From the rear wheels to the front ones.
    #[schemars(range(min = 0.01, max = 100))]
    wheelbase_m: f64,
    /// From the left wheels to the right ones.
    #[schemars(range(min = 0.01, max = 100))]
    track_m: f64,
}

#[derive(Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
struct BoxEntry {
    /// In the body's frame (default: its origin).
    #[schemars(extend("x-bound" = super::scene_file::point_bound()))]
    #[serde(default, deserialize_with = "super::scene_file::some_exactly")]
    center_m: Option<[f64; 3]>,
    /// The box's size along the body's X, Y and Z; its mass is spread evenly in the boxes.
    #[schemars(inner(range(min = 1e-4, max = MAX_COORDINATE_M)))]
    #[serde(deserialize_with = "exactly")]
    size_m: [f64; 3],
}

#[derive(Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
struct HingeEntry {
    /// Another body, which the hinge joins this one to.
    parent: String,
    /// The hinge's point.
    #[schemars(extend("x-bound" = super::scene_file::point_bound()))]
    #[serde(deserialize_with = "exactly")]
    anchor_m: [f64; 3],
    /// The hinge's axis.
    #[schemars(extend("x-bound" = "not zero"))]
    #[serde(deserialize_with = "exactly")]
    axis: [f64; 3],
    /// The spring's torque per radian turned.
    #[schemars(range(min = 0, max = 1e12))]
    stiffness_n_m_per_rad: f64,
    /// The damper's torque per radian per second.
    #[schemars(range(min = 0, max = 1e12))]
    damping_n_m_s_per_rad: f64,
}

#[derive(Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub(super) struct TerrainEntry {
    /// The heightfield's centre on the ground (needs `[ground]`, its base).
    #[schemars(extend("x-bound" = "finite"))]
    #[serde(deserialize_with = "exactly")]
    center_m: [f64; 2],
    /// The heightfield's size along X and Y.
    #[schemars(inner(range(min = 1e-3, max = MAX_COORDINATE_M)))]
    #[serde(deserialize_with = "exactly")]
    size_m: [f64; 2],
    /// The heightfield's square cells.
    #[schemars(
        extend("exclusiveMinimum" = 0),
        extend("x-bound" = format!("at most {MAX_TERRAIN_CELLS:e} cells"))
    )]
    cell_mm: f64,
    /// Raised-cosine bumps on the flat base.
    #[serde(default)]
    bumps: Vec<BumpEntry>,
}

#[derive(Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
struct BumpEntry {
    /// The bump's centre on the ground.
    #[schemars(extend("x-bound" = "finite"))]
    #[serde(deserialize_with = "exactly")]
    center_m: [f64; 2],
    /// The bump's full length along X and Y.
    #[schemars(extend("x-bound" = "each > 0"))]
    #[serde(deserialize_with = "exactly")]
    size_m: [f64; 2],
    /// At its centre; negative for a dip.
    #[schemars(range(min = -10, max = 10))]
    height_m: f64,
}

#[derive(Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub(super) struct DynamicsEntry {
    /// The step between recorded poses (1 ms without `[dynamics]`).
    #[schemars(
        range(min = SHORTEST_STEP_MS, max = 100),
        extend("x-bound" = format!("at most {MAX_SAMPLES:e} poses in end_time_s"))
    )]
    step_ms: f64,
}

/// The shortest dynamics step, ms.
const SHORTEST_STEP_MS: f64 = 0.01;
/// Samples a track may hold: bounds the memory of the bodies' motion.
const MAX_SAMPLES: f64 = 1e7;
/// Cells a terrain may hold.
const MAX_TERRAIN_CELLS: f64 = 1e7;
/// Sways larger than this are no suspension's.
const MAX_SWAY_DEG: f64 = 45.0;

/// The scene's bodies and how they move, checked. `ground_z_m` is the terrain's base.
pub(super) fn motion(
    c: &Check,
    entries: &[BodyEntry],
    terrain: Option<&TerrainEntry>,
    dynamics: Option<&DynamicsEntry>,
    (ground_z_m, end_time_s): (Option<f64>, f64),
) -> Result<Motion, SceneError> {
    let step_s = match dynamics {
        Some(d) => 1e-3 * c.within("dynamics.step_ms", d.step_ms, SHORTEST_STEP_MS, 100.0)?,
        None => 1e-3,
    };
    if !entries.is_empty() && end_time_s / step_s > MAX_SAMPLES {
        return Err(c.invalid(
            "dynamics.step_ms",
            format!("records more than {MAX_SAMPLES:e} poses per body over end_time_s: use a longer step"),
        ));
    }
    let terrain = match terrain {
        Some(t) => Some(terrain_of(c, t, ground_z_m)?),
        None => None,
    };
    let mut bodies: Vec<Body> = Vec::new();
    for (i, e) in entries.iter().enumerate() {
        let key = format!("bodies[{i}].name");
        super::scene_file::target_name(&e.name).map_err(|p| c.invalid(&key, p))?;
        if bodies.iter().any(|b| b.name == e.name) {
            return Err(c.invalid(key, format!("`{}` names two bodies", e.name)));
        }
        bodies.push(body(c, i, e, entries, (terrain.is_some(), step_s))?);
    }
    Ok(Motion { bodies, terrain, step_s })
}

fn body(
    c: &Check,
    i: usize,
    e: &BodyEntry,
    entries: &[BodyEntry],
    (has_terrain, step_s): (bool, f64),
) -> Result<Body, SceneError> {
    let k = |s: &str| format!("bodies[{i}].{s}");
    let refuse = |present: bool, name: &str, kind: &str| {
        c.absent(present, k(name), &format!("a {kind} body"))
    };
    let motion_keys = [
        (e.velocity_m_s.is_some(), "velocity_m_s"),
        (e.waypoints.is_some(), "waypoints"),
        (e.spin_rpm.is_some(), "spin_rpm"),
        (e.spin_axis.is_some(), "spin_axis"),
        (e.sway.is_some(), "sway"),
        (e.ride.is_some(), "ride"),
    ];
    let dynamic_keys = [
        (e.mass_kg.is_some(), "mass_kg"),
        (e.boxes.is_some(), "boxes"),
        (e.hinge.is_some(), "hinge"),
    ];
    let rotation = match e.rotation_deg {
        Some(r) => {
            let [roll, pitch, yaw] =
                c.point(&k("rotation_deg"), r)?.to_array().map(f64::to_radians);
            DQuat::from_euler(EulerRot::ZYX, yaw, pitch, roll)
        }
        None => DQuat::IDENTITY,
    };
    let position = match (e.position_m, &e.waypoints) {
        (Some(_), Some(_)) => {
            return Err(
                c.invalid(k("position_m"), "is the first waypoint's when there are waypoints")
            );
        }
        (Some(p), None) => c.point(&k("position_m"), p)?,
        (None, Some(w)) if !w.is_empty() => {
            c.point(&k("waypoints[0]"), [w[0][1], w[0][2], w[0][3]])?
        }
        _ => Vec3::ZERO,
    };
    let start = Pose::from_parts(position, rotation);
    let kind = match e.kind {
        KindName::Fixed => {
            for (present, name) in motion_keys.into_iter().chain(dynamic_keys) {
                refuse(present, name, "fixed")?;
            }
            BodyKind::Fixed
        }
        KindName::Kinematic => {
            for (present, name) in dynamic_keys {
                refuse(present, name, "kinematic")?;
            }
            let motion = prescribed(c, i, e, has_terrain)?;
            resolved(c, i, &motion, step_s)?;
            BodyKind::Kinematic(motion)
        }
        KindName::Dynamic => {
            for (present, name) in motion_keys {
                refuse(present, name, "dynamic")?;
            }
            BodyKind::Dynamic(dynamic(c, i, e, entries)?)
        }
    };
    Ok(Body { name: e.name.clone(), start, kind })
}

fn prescribed(
    c: &Check,
    i: usize,
    e: &BodyEntry,
    has_terrain: bool,
) -> Result<Prescribed, SceneError> {
    let k = |s: &str| format!("bodies[{i}].{s}");
    let path = match (&e.velocity_m_s, &e.waypoints) {
        (Some(_), Some(_)) => {
            return Err(c.invalid(k("waypoints"), "give either velocity_m_s or waypoints"));
        }
        (_, Some(points)) => {
            if points.is_empty() {
                return Err(c.invalid(k("waypoints"), "needs at least one [time_s, x_m, y_m, z_m]"));
            }
            let mut path = Vec::with_capacity(points.len());
            for (j, p) in points.iter().enumerate() {
                let key = k(&format!("waypoints[{j}]"));
                let time_s = c.non_negative(&key, p[0])?;
                if path.last().is_some_and(|&(t, _)| time_s <= t) {
                    return Err(
                        c.invalid(key, "must come after the waypoint before it (times increase)")
                    );
                }
                path.push((time_s, c.point(&key, [p[1], p[2], p[3]])?));
            }
            Path::Waypoints(path)
        }
        (Some(v), None) => Path::Velocity(c.point(&k("velocity_m_s"), *v)?),
        (None, None) => Path::Velocity(Vec3::ZERO),
    };
    let spin = match e.spin_rpm {
        Some(rpm) => {
            let rpm = c.within(&k("spin_rpm"), rpm, -1e4, 1e4)?;
            let axis = c.point(&k("spin_axis"), e.spin_axis.unwrap_or([0.0, 0.0, 1.0]))?;
            if axis.length() == 0.0 {
                return Err(c.invalid(k("spin_axis"), "must not be zero"));
            }
            Some(Spin { axis: axis.normalize(), rate_rad_s: rpm * std::f64::consts::TAU / 60.0 })
        }
        None if e.spin_axis.is_some() => return Err(c.invalid(k("spin_axis"), "needs spin_rpm")),
        None => None,
    };
    let mut sway = Vec::new();
    for (j, s) in e.sway.iter().flatten().enumerate() {
        let key = |n: &str| k(&format!("sway[{j}].{n}"));
        let mode = match s.mode {
            ModeName::Roll => SwayMode::Roll,
            ModeName::Pitch => SwayMode::Pitch,
            ModeName::Yaw => SwayMode::Yaw,
            ModeName::Heave => SwayMode::Heave,
        };
        let amplitude = match (mode, s.amplitude_deg, s.amplitude_m) {
            (SwayMode::Heave, None, Some(a)) => c.within(&key("amplitude_m"), a, 0.0, 10.0)?,
            (SwayMode::Heave, _, _) => {
                return Err(c.invalid(key("amplitude_m"), "heave takes amplitude_m (only)"));
            }
            (_, Some(a), None) => {
                c.within(&key("amplitude_deg"), a, 0.0, MAX_SWAY_DEG)?.to_radians()
            }
            _ => return Err(c.invalid(key("amplitude_deg"), "an angle takes amplitude_deg (only)")),
        };
        sway.push(Sway {
            mode,
            amplitude,
            frequency_hz: c.within(&key("frequency_hz"), s.frequency_hz, 0.0, 1e3)?,
            phase_rad: c.finite(&key("phase_deg"), s.phase_deg)?.to_radians(),
        });
    }
    let ride = match &e.ride {
        Some(_) if !has_terrain => {
            return Err(c.invalid(k("ride"), "needs a [terrain] to ride on"));
        }
        Some(r) => Some(Ride {
            wheelbase_m: c.within(&k("ride.wheelbase_m"), r.wheelbase_m, 0.01, 100.0)?,
            track_m: c.within(&k("ride.track_m"), r.track_m, 0.01, 100.0)?,
        }),
        None => None,
    };
    Ok(Prescribed { path, spin, sway, ride })
}

/// Refuses a periodic motion the bodies' poses, one every `step_s`, cannot show: fewer
/// than [`MIN_POSES_PER_PERIOD`] a period, where the track would show it slower, still or
/// turning backwards (1000 Hz sampled every 1 ms is no motion at all).
fn resolved(c: &Check, i: usize, motion: &Prescribed, step_s: f64) -> Result<(), SceneError> {
    for (part, period_s) in motion.periods() {
        let poses = period_s / step_s;
        if poses < MIN_POSES_PER_PERIOD {
            let key = match part.as_str() {
                "spin_rpm" => format!("bodies[{i}].spin_rpm"),
                sway => format!("bodies[{i}].{sway}.frequency_hz"),
            };
            let step_ms = 1e3 * period_s / MIN_POSES_PER_PERIOD;
            let remedy = match step_ms >= SHORTEST_STEP_MS {
                true => format!("Set dynamics.step_ms to at most {step_ms:.3}, or slow the motion"),
                false => format!(
                    "No dynamics.step_ms (from {SHORTEST_STEP_MS}) records it: slow the motion"
                ),
            };
            return Err(c.invalid(
                key,
                format!(
                    "repeats every {:.3e} s, but the bodies' poses are recorded every {} ms (dynamics.step_ms): {poses:.2} poses a period, where a track shows a motion only below half its sampling rate ({}) and dropcast asks for {MIN_POSES_PER_PERIOD} poses a period; recorded so, it would appear at {}. {remedy}",
                    period_s,
                    1e3 * step_s,
                    rate_of(&part, 0.5 / step_s),
                    rate_of(&part, apparent_frequency_hz(period_s, step_s)),
                ),
            ));
        }
    }
    Ok(())
}

fn dynamic(
    c: &Check,
    i: usize,
    e: &BodyEntry,
    entries: &[BodyEntry],
) -> Result<Dynamic, SceneError> {
    let k = |s: &str| format!("bodies[{i}].{s}");
    let mass_kg = c.within(
        &k("mass_kg"),
        e.mass_kg.ok_or_else(|| c.invalid(k("mass_kg"), "is required for a dynamic body"))?,
        1e-6,
        1e9,
    )?;
    let entries_boxes = e.boxes.as_deref().unwrap_or(&[]);
    if entries_boxes.is_empty() {
        return Err(c.invalid(
            k("boxes"),
            "a dynamic body needs at least one box ([[bodies.boxes]]) for its inertia",
        ));
    }
    let mut boxes = Vec::new();
    for (j, b) in entries_boxes.iter().enumerate() {
        let key = |n: &str| k(&format!("boxes[{j}].{n}"));
        let size = c.point(&key("size_m"), b.size_m)?;
        for a in 0..3 {
            c.within(&key(&format!("size_m[{a}]")), size[a], 1e-4, MAX_COORDINATE_M)?;
        }
        boxes.push(Cuboid {
            center_m: c.point(&key("center_m"), b.center_m.unwrap_or([0.0; 3]))?,
            size_m: size,
        });
    }
    let hinge = match &e.hinge {
        Some(h) => {
            let key = |n: &str| k(&format!("hinge.{n}"));
            let parent = entries.iter().position(|o| o.name == h.parent).ok_or_else(|| {
                c.invalid(key("parent"), format!("names no body: `{}`", h.parent))
            })?;
            if parent == i {
                return Err(c.invalid(key("parent"), "must be another body"));
            }
            let axis = c.point(&key("axis"), h.axis)?;
            if axis.length() == 0.0 {
                return Err(c.invalid(key("axis"), "must not be zero"));
            }
            Some(Hinge {
                parent: parent as u32,
                anchor_m: c.point(&key("anchor_m"), h.anchor_m)?,
                axis: axis.normalize(),
                stiffness_n_m_per_rad: c.within(
                    &key("stiffness_n_m_per_rad"),
                    h.stiffness_n_m_per_rad,
                    0.0,
                    1e12,
                )?,
                damping_n_m_s_per_rad: c.within(
                    &key("damping_n_m_s_per_rad"),
                    h.damping_n_m_s_per_rad,
                    0.0,
                    1e12,
                )?,
            })
        }
        None => None,
    };
    Ok(Dynamic { mass_kg, boxes, hinge })
}

fn terrain_of(c: &Check, t: &TerrainEntry, ground_z_m: Option<f64>) -> Result<Terrain, SceneError> {
    let z_m = ground_z_m.ok_or_else(|| {
        c.invalid("terrain", "needs a [ground]: the terrain's base is the ground's height")
    })?;
    let center_m = [
        c.finite("terrain.center_m[0]", t.center_m[0])?,
        c.finite("terrain.center_m[1]", t.center_m[1])?,
    ];
    let size_m = [
        c.within("terrain.size_m[0]", t.size_m[0], 1e-3, MAX_COORDINATE_M)?,
        c.within("terrain.size_m[1]", t.size_m[1], 1e-3, MAX_COORDINATE_M)?,
    ];
    let cell_m = 1e-3 * c.positive("terrain.cell_mm", t.cell_mm)?;
    if (size_m[0] / cell_m + 1.0) * (size_m[1] / cell_m + 1.0) > MAX_TERRAIN_CELLS {
        return Err(c.invalid(
            "terrain.cell_mm",
            format!("makes more than {MAX_TERRAIN_CELLS:e} cells: use larger cells"),
        ));
    }
    let mut bumps = Vec::new();
    for (j, b) in t.bumps.iter().enumerate() {
        let key = |n: &str| format!("terrain.bumps[{j}].{n}");
        bumps.push(Bump {
            center_m: [
                c.finite(&key("center_m[0]"), b.center_m[0])?,
                c.finite(&key("center_m[1]"), b.center_m[1])?,
            ],
            size_m: [
                c.positive(&key("size_m[0]"), b.size_m[0])?,
                c.positive(&key("size_m[1]"), b.size_m[1])?,
            ],
            height_m: c.within(&key("height_m"), b.height_m, -10.0, 10.0)?,
        });
    }
    Ok(Terrain::new(center_m, size_m, cell_m, z_m, bumps))
}
