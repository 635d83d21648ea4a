//! One droplet flown alone in uniform air down to the ground (`dropcast trace`): its
//! settings checked against the ranges where the drag law answers, its flight bounded before
//! it starts, and its outcome as plain figures.

use crate::Vec3;
use crate::geometry::{Aabb, World};
use crate::physics::{
    Air, DragLaw, Effects, Integrator, Liquid, STANDARD_GRAVITY_M_S2, Terms, terminal_velocity,
};
use crate::scene::{
    Accuracy, Collision, LARGEST_DIAMETER_UM, MAX_COORDINATE_M, MAX_WIND_SPEED_M_S,
};
use crate::spray::{Birth, Fate, Volume, fly_one};

// The ranges a scene file leaves open (it asks only for positive values): beyond them the
// drag law gives no finite answer, or none about a spray.

/// Below this slip and Brownian motion, which the drag law leaves out, govern a droplet, um.
const SMALLEST_TRACED_UM: f64 = 0.1;
/// From the stratosphere's air to a compressed gas's, kg/m3.
const AIR_DENSITY_KG_M3: [f64; 2] = [0.01, 100.0];
/// Gases' viscosities, Pa s.
const AIR_VISCOSITY_PA_S: [f64; 2] = [1e-6, 1e-3];
/// From a foam's density to beyond mercury's, kg/m3.
const LIQUID_DENSITY_KG_M3: [f64; 2] = [100.0, 20_000.0];
/// Far beyond any nozzle's droplets (tens of m/s), m/s.
const FASTEST_START_M_S: f64 = 1000.0;

/// What a trace flies; each field is a setting of `dropcast trace` (`diameter_um` is
/// `--diameter-um`).
#[derive(Clone, Debug)]
pub struct TraceSettings {
    pub diameter_um: f64,
    /// Release height above the ground.
    pub height_m: f64,
    pub velocity_m_s: Vec3,
    /// Horizontal wind along +X.
    pub wind_m_s: f64,
    pub air_density_kg_m3: f64,
    pub air_viscosity_pa_s: f64,
    pub liquid_density_kg_m3: f64,
    pub tolerance_m: f64,
    pub max_step_s: f64,
    /// The flight stops here if the droplet has not landed; it is then reported airborne.
    pub end_time_s: f64,
    pub max_steps: u32,
}

impl TraceSettings {
    /// A droplet of `diameter_um` released at rest `height_m` above the ground, in still
    /// standard air, with the defaults `dropcast trace` shows for the rest.
    pub fn new(diameter_um: f64, height_m: f64) -> Self {
        Self {
            diameter_um,
            height_m,
            velocity_m_s: Vec3::ZERO,
            wind_m_s: 0.0,
            air_density_kg_m3: Air::default().density_kg_m3,
            air_viscosity_pa_s: Air::default().viscosity_pa_s,
            liquid_density_kg_m3: Liquid::default().density_kg_m3,
            tolerance_m: 1e-4,
            max_step_s: 1.0,
            end_time_s: 3600.0,
            max_steps: Accuracy::DEFAULT_MAX_STEPS,
        }
    }
}

/// Why a trace was refused: `setting` names the setting at fault (none when the flight
/// itself gave no finite answer), `message` says what is wrong and what to do, naming other
/// settings as `{max_step_s}`, so that each front end names them as its users type them
/// ([`TraceRefused::named`]).
#[derive(Debug, thiserror::Error)]
#[error("{}", self.named(|s| s.to_string()))]
pub struct TraceRefused {
    pub setting: Option<&'static str>,
    pub message: String,
}

impl TraceRefused {
    /// The refusal with every setting named by `name` (the command line's `--max-step-s`).
    pub fn named(&self, name: impl Fn(&str) -> String) -> String {
        let mut told = self.setting.map_or(String::new(), |s| name(s) + " ");
        let mut rest = self.message.as_str();
        while let Some((before, after)) = rest.split_once('{') {
            let (setting, after) = after.split_once('}').expect("a setting's name is closed");
            told.push_str(before);
            told.push_str(&name(setting));
            rest = after;
        }
        told + rest
    }
}

/// A traced flight's outcome, in the order its JSON lists it.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Trace {
    pub diameter_um: f64,
    /// Along the wind, where the flight ended, m.
    pub drift_m: f64,
    pub end_time_s: f64,
    pub fate: &'static str,
    pub flight_time_s: f64,
    pub height_m: f64,
    pub landed: bool,
    /// Where it landed on the ground, when it did.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub landing_m: Option<[f64; 2]>,
    pub max_step_s: f64,
    pub max_steps: u32,
    pub position_m: [f64; 3],
    pub rejected_steps: u32,
    pub start_velocity_m_s: [f64; 3],
    pub steps: u32,
    pub stopped_at_step_limit: bool,
    pub terminal_velocity_m_s: f64,
    pub tolerance_m: f64,
    pub wind_m_s: f64,
}

/// Flies the droplet `s` describes. Refuses settings outside the ranges where the drag
/// law answers, and a flight that could not end within `max_steps`.
///
/// ```
/// let t = dropcast::trace::trace(&dropcast::trace::TraceSettings::new(300.0, 2.0))?;
/// // Gunn and Kinzer measured 1.17 m/s for 300 um; the drag law is held within 6 % there.
/// assert!((t.terminal_velocity_m_s / 1.17 - 1.0).abs() < 0.06 && t.landed);
/// # Ok::<(), dropcast::trace::TraceRefused>(())
/// ```
pub fn trace(s: &TraceSettings) -> Result<Trace, TraceRefused> {
    let refuse = |setting, message| TraceRefused { setting: Some(setting), message };
    let within = |setting: &'static str, v: f64, [lo, hi]: [f64; 2]| {
        if v >= lo && v <= hi {
            Ok(v)
        } else {
            Err(refuse(
                setting,
                format!("must lie in [{}, {}], got {}", plain(lo), plain(hi), plain(v)),
            ))
        }
    };
    let diameter_m =
        1e-6 * within("diameter_um", s.diameter_um, [SMALLEST_TRACED_UM, LARGEST_DIAMETER_UM])?;
    let height_m = s.height_m;
    if !(height_m > 0.0 && height_m <= MAX_COORDINATE_M) {
        return Err(refuse(
            "height_m",
            format!(
                "must lie in (0, {MAX_COORDINATE_M}], above the ground, got {}",
                plain(height_m)
            ),
        ));
    }
    let velocity = s.velocity_m_s;
    if !(velocity.is_finite() && velocity.abs().max_element() <= FASTEST_START_M_S) {
        return Err(refuse(
            "velocity_m_s",
            format!(
                "must have each component in [-{FASTEST_START_M_S}, {FASTEST_START_M_S}], got {}",
                velocity.to_array().map(plain).join(",")
            ),
        ));
    }
    let wind = within("wind_m_s", s.wind_m_s, [-MAX_WIND_SPEED_M_S, MAX_WIND_SPEED_M_S])?;
    let air = Air {
        density_kg_m3: within("air_density_kg_m3", s.air_density_kg_m3, AIR_DENSITY_KG_M3)?,
        viscosity_pa_s: within("air_viscosity_pa_s", s.air_viscosity_pa_s, AIR_VISCOSITY_PA_S)?,
    };
    let liquid = Liquid {
        density_kg_m3: within(
            "liquid_density_kg_m3",
            s.liquid_density_kg_m3,
            LIQUID_DENSITY_KG_M3,
        )?,
        ..Liquid::default()
    };
    let tolerance_m = within(
        "tolerance_m",
        s.tolerance_m,
        [Accuracy::TIGHTEST_TOLERANCE_M, Accuracy::LOOSEST_TOLERANCE_M],
    )?;
    let max_step_s = within(
        "max_step_s",
        s.max_step_s,
        [Accuracy::SHORTEST_MAX_STEP_S, Accuracy::LONGEST_STEP_S],
    )?;
    let end_time_s = s.end_time_s;
    if !(end_time_s.is_finite() && end_time_s > 0.0) {
        return Err(refuse(
            "end_time_s",
            format!("must be a finite number > 0, got {}", plain(end_time_s)),
        ));
    }
    if s.max_steps == 0 {
        return Err(refuse("max_steps", "must be at least 1".into()));
    }

    let drag = DragLaw::new(diameter_m, &air, &liquid);
    let vt = terminal_velocity(&drag, STANDARD_GRAVITY_M_S2);
    let flight = FlightEstimate::of(height_m, velocity, vt, drag.relaxation_time_s(0.0));
    let flown_s = flight.fall_s.min(end_time_s);
    // No step is longer than max_step_s: a flight that cannot end within max_steps is
    // refused now rather than flown for hours.
    let steps = flown_s / max_step_s;
    if steps > s.max_steps as f64 {
        return Err(refuse(
            "max_steps",
            format!(
                "{} is too few: the droplet would fly at least {} s ({}), and needs at least {} steps of at most {{max_step_s}} {} s; lengthen {{max_step_s}} (up to {} s), shorten {{end_time_s}} or raise {{max_steps}}",
                s.max_steps,
                shown(flown_s),
                flight.says(height_m, vt, end_time_s),
                shown(steps),
                plain(max_step_s),
                Accuracy::LONGEST_STEP_S,
            ),
        ));
    }

    let effects = Effects { gravity: true, drag: true, ..Effects::default() };
    let terms = Terms::of(effects, air, liquid);
    let far = 1e9;
    let domain = Aabb { min: Vec3::new(-far, -far, 0.0), max: Vec3::new(far, far, far) };
    let world = World::build(&[], 0.0, domain);
    let birth = Birth {
        index: 0,
        nozzle: 0,
        time_s: 0.0,
        position: Vec3::new(0.0, 0.0, height_m),
        velocity,
        diameter_m,
        nonvolatile_kg: 0.0,
        volume: Volume::default(),
    };
    let accuracy = Accuracy {
        tolerance_m,
        max_step_s,
        max_steps: s.max_steps,
        integrator: Integrator::Exponential,
        collision: Collision::Ray,
    };
    let wind = Vec3::new(wind, 0.0, 0.0);
    let outcome = fly_one(&terms, wind, &world, &accuracy, (&birth, 0), end_time_s);
    let landed = outcome.fate == Fate::Ground;
    let position = outcome.position;
    let trace = Trace {
        diameter_um: s.diameter_um,
        drift_m: position.x,
        end_time_s,
        fate: outcome.fate.name(),
        flight_time_s: outcome.time_s,
        height_m,
        landed,
        landing_m: landed.then_some([position.x, position.y]),
        max_step_s,
        max_steps: s.max_steps,
        position_m: position.to_array(),
        rejected_steps: outcome.rejected_steps,
        start_velocity_m_s: velocity.to_array(),
        steps: outcome.steps,
        stopped_at_step_limit: outcome.stopped && !outcome.diverged,
        terminal_velocity_m_s: vt,
        tolerance_m,
        wind_m_s: wind.x,
    };
    // A NaN in JSON is written null: no reader could tell it from a missing value.
    let finite = [trace.drift_m, trace.flight_time_s, trace.terminal_velocity_m_s]
        .into_iter()
        .chain(trace.position_m)
        .all(f64::is_finite);
    if !finite {
        return Err(TraceRefused {
            setting: None,
            message: format!("the flight gave no finite answer with these settings: {trace:?}")
                .replace(['{', '}'], ""),
        });
    }
    Ok(trace)
}

/// How long a traced droplet takes to fall, at the least, for the step estimate made
/// before it flies.
struct FlightEstimate {
    fall_s: f64,
    /// The distance a droplet started down faster than its terminal velocity covers while it
    /// slows to it, m.
    overshoot_m: f64,
}

impl FlightEstimate {
    /// A droplet is never faster down than its terminal velocity `vt` but for what a faster
    /// start carries it in its relaxation time `tau_s` (at rest, the longest); rising or
    /// blown sideways only lengthens the fall.
    fn of(height_m: f64, velocity: Vec3, vt: f64, tau_s: f64) -> Self {
        let overshoot_m = ((-velocity.z - vt).max(0.0) * tau_s).min(height_m);
        let rest_m = height_m - overshoot_m;
        let fall_s = if vt > 0.0 { rest_m / vt } else { f64::INFINITY };
        Self { fall_s, overshoot_m }
    }

    /// Where the estimate comes from, for a message.
    fn says(&self, height_m: f64, vt: f64, end_time_s: f64) -> String {
        let fall = if self.fall_s.is_finite() {
            format!("at least {} s", shown(self.fall_s))
        } else {
            "forever".into()
        };
        let start = if self.overshoot_m > 0.0 {
            format!(" less the {} m its start speed carries it", shown(self.overshoot_m))
        } else {
            String::new()
        };
        format!(
            "its fall of {} m{start} at its terminal velocity of {} m/s takes {fall}, and {{end_time_s}} is {} s",
            plain(height_m),
            shown(vt),
            plain(end_time_s)
        )
    }
}

/// A value the user gave, as they would have typed it: `1e-300`, not 300 digits.
fn plain(v: f64) -> String {
    let s = v.to_string();
    if s.len() <= 12 { s } else { format!("{v:e}") }
}

/// An estimate to four figures: `3600`, `4.013e6`.
fn shown(v: f64) -> String {
    let a = v.abs();
    if !(1e-3..1e6).contains(&a) {
        return if a == 0.0 || !a.is_finite() { v.to_string() } else { format!("{v:.3e}") };
    }
    let decimals = (3 - a.log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.decimals$}");
    if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.').to_string() } else { s }
}
