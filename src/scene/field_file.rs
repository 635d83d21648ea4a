//! The `[field]` section: a drift trial as ISO 22866 lays it out. A boom sprays a strip
//! upwind of the field's edge while travelling across the wind; collectors on the ground and
//! masts stand downwind of the edge. The section expands into the boom's body, its nozzles
//! and the domain, so that the rest of the run sees an ordinary scene.

use super::error::Check;
use super::scene_file::NozzleEntry;
use super::{Field, FieldMethod, SceneError};
use crate::Vec3;
use crate::geometry::Aabb;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

#[derive(Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub(super) struct FieldFile {
    /// The treated strip's depth along the wind, upwind of the edge at x = 0 (needs
    /// `[ground]`).
    #[schemars(extend("exclusiveMinimum" = 0), range(max = MAX_DEPTH_M))]
    depth_m: f64,
    /// How the boom's deposit is found (`direct` when the field has targets).
    #[serde(default)]
    method: FieldMethod,
    /// The boom and its nozzle.
    pub(super) boom: BoomFile,
    /// Distances of the ground collectors downwind of the edge.
    #[schemars(extend("x-bound" = "each > 0, rising strictly, at most 1000"))]
    #[serde(default = "iso_collectors_m")]
    collectors_m: Vec<f64>,
    /// The collectors' width along the wind.
    #[schemars(
        extend("exclusiveMinimum" = 0),
        extend("x-bound" = "at most twice the first collector's distance")
    )]
    #[serde(default = "default_collector_width_m")]
    collector_width_m: f64,
    /// Distances of the masts downwind of the edge.
    #[schemars(extend(
        "x-bound" = format!("each > 0, rising strictly, at most 1000; at most {MAX_MASTS} masts")
    ))]
    #[serde(default)]
    masts_m: Vec<f64>,
    /// The masts' height bands.
    #[schemars(
        extend("exclusiveMinimum" = 0),
        extend("x-bound" = format!("at most {MAX_MAST_BANDS} bands up to mast_top_m"))
    )]
    #[serde(default = "default_mast_band_m")]
    mast_band_m: f64,
    /// The masts' top above the ground.
    #[schemars(range(max = TOP_M), extend("x-bound" = "at least mast_band_m"))]
    #[serde(default = "default_mast_top_m")]
    mast_top_m: f64,
}

#[derive(Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub(super) struct BoomFile {
    /// Between the boom's nozzles.
    #[schemars(
        extend("exclusiveMinimum" = 0),
        extend(
            "x-bound" = format!("divides depth_m into a whole number of nozzles, at most {MAX_NOZZLES}")
        )
    )]
    pub(super) nozzle_spacing_m: f64,
    /// Of the nozzles above the ground.
    #[schemars(range(min = 0.05, max = 10))]
    pub(super) height_m: f64,
    /// Along +Y, across the wind.
    #[schemars(range(min = 0, max = 20))]
    pub(super) speed_m_s: f64,
    /// The boom's width: the strip is sprayed in depth_m / swath_m passes (default one).
    #[schemars(extend(
        "x-bound" = "from nozzle_spacing_m to depth_m; whole passes of whole nozzle spacings"
    ))]
    pub(super) swath_m: Option<f64>,
    /// The boom's nozzle, placed by the field (no `position_m`, no `body`).
    pub(super) nozzle: NozzleEntry,
    /// A second nozzle the first is compared with, for its drift reduction.
    pub(super) reference_nozzle: Option<NozzleEntry>,
}

/// The distances of the German drift trials' collectors (and of the basic drift values).
fn iso_collectors_m() -> Vec<f64> {
    vec![1.0, 2.0, 3.0, 5.0, 10.0, 15.0, 20.0, 30.0, 50.0]
}
fn default_collector_width_m() -> f64 {
    0.5
}
fn default_mast_band_m() -> f64 {
    0.5
}
fn default_mast_top_m() -> f64 {
    5.0
}

/// Space upwind of the sprayed strip for the fan and for droplets the gusts carry back.
const UPWIND_M: f64 = 5.0;
/// Space along the track beyond its ends, so that no droplet leaves the domain sideways and
/// the deposit integrated across the track is complete.
const ALONG_TRACK_M: f64 = 100.0;
/// Space beyond the farthest collector, so that droplets the gusts carry back upwind from
/// past it still land on it.
const DOWNWIND_M: f64 = 10.0;
/// The domain's top above the ground: fines that rise higher are lost as left_domain.
const TOP_M: f64 = 50.0;
/// A strip deeper than this is no trial's: the ground line is binned every
/// `Field::LINE_BIN_M` over the strip and the collectors, in every thread's books.
const MAX_DEPTH_M: f64 = 10_000.0;
/// A field of more nozzles than this is not a boom.
const MAX_NOZZLES: f64 = 10_000.0;
/// Height bands a mast may have (a 50 m mast in 5 cm bands), and masts a field may have:
/// each band of each mast is a book of every thread.
const MAX_MAST_BANDS: f64 = 1000.0;
const MAX_MASTS: usize = 100;

/// The typed field and the domain it implies; the boom's nozzles are the caller's.
pub(super) fn field(
    c: &Check,
    f: &FieldFile,
    ground_z_m: Option<f64>,
    spray_time_s: f64,
) -> Result<(Field, Aabb), SceneError> {
    let Some(ground) = ground_z_m else {
        return Err(c.invalid("field", "needs [ground]: its collectors lie on the ground"));
    };
    let depth_m = c.positive("field.depth_m", f.depth_m)?;
    if depth_m > MAX_DEPTH_M {
        return Err(c.invalid(
            "field.depth_m",
            format!("is {depth_m} m; a treated strip is at most {MAX_DEPTH_M} m deep"),
        ));
    }
    let b = &f.boom;
    let spacing = c.positive("field.boom.nozzle_spacing_m", b.nozzle_spacing_m)?;
    let nozzles = depth_m / spacing;
    if (nozzles - nozzles.round()).abs() > 1e-6 * nozzles || nozzles.round() > MAX_NOZZLES {
        return Err(c.invalid(
            "field.boom.nozzle_spacing_m",
            format!(
                "must divide depth_m ({depth_m} m) into a whole number of nozzles, at most {MAX_NOZZLES}"
            ),
        ));
    }
    let swath_m = match b.swath_m {
        Some(w) => c.within("field.boom.swath_m", w, spacing, depth_m)?,
        None => depth_m,
    };
    let (passes, per_pass) = (depth_m / swath_m, swath_m / spacing);
    let whole = |x: f64| (x - x.round()).abs() <= 1e-6 * x;
    if !whole(passes) || !whole(per_pass) {
        return Err(c.invalid(
            "field.boom.swath_m",
            format!(
                "must divide depth_m ({depth_m} m) into whole passes and hold whole nozzle spacings"
            ),
        ));
    }
    let height_m = c.within("field.boom.height_m", b.height_m, 0.05, 10.0)?;
    let speed_m_s = c.within("field.boom.speed_m_s", b.speed_m_s, 0.0, 20.0)?;
    c.increasing("field.collectors_m", &f.collectors_m)?;
    let width = c.positive("field.collector_width_m", f.collector_width_m)?;
    if 0.5 * width > f.collectors_m[0] {
        return Err(c.invalid(
            "field.collector_width_m",
            format!(
                "reaches into the field: the first collector is {} m from its edge",
                f.collectors_m[0]
            ),
        ));
    }
    if !f.masts_m.is_empty() {
        c.increasing("field.masts_m", &f.masts_m)?;
    }
    let band_m = c.positive("field.mast_band_m", f.mast_band_m)?;
    let top_m = c.within("field.mast_top_m", f.mast_top_m, band_m, TOP_M)?;
    let bands = (top_m / band_m).round().max(1.0);
    if bands > MAX_MAST_BANDS {
        return Err(c.invalid(
            "field.mast_band_m",
            format!(
                "cuts the masts' {top_m} m into {bands:.3e} bands of {band_m} m; at most {MAX_MAST_BANDS}: use bands of at least {} m",
                top_m / MAX_MAST_BANDS
            ),
        ));
    }
    if f.masts_m.len() > MAX_MASTS {
        return Err(c.invalid(
            "field.masts_m",
            format!("lists {} masts; at most {MAX_MASTS}", f.masts_m.len()),
        ));
    }
    let last = f.collectors_m.iter().chain(&f.masts_m).fold(0.0f64, |a, &d| a.max(d));
    if last > 1000.0 {
        return Err(c.invalid("field.collectors_m", "reaches beyond 1000 m downwind"));
    }
    let field = Field {
        depth_m,
        nozzle_spacing_m: spacing,
        nozzles: nozzles.round() as usize,
        passes: passes.round() as usize,
        height_m,
        speed_m_s,
        method: f.method,
        collectors_m: f.collectors_m.clone(),
        collector_width_m: width,
        masts_m: f.masts_m.clone(),
        mast_band_m: band_m,
        mast_bands: bands as u32,
        reference_nozzle: None,
    };
    // The simulated nozzles span the strip (direct) or stand at its downwind edge, and their
    // deposit is read as far as the farthest shifted collector (superposition).
    let (upwind, reach) = match field.method {
        FieldMethod::Direct => (depth_m, last),
        FieldMethod::Superposition => (spacing, last + depth_m - spacing),
    };
    let track_m = speed_m_s * spray_time_s;
    let domain = Aabb {
        min: Vec3::new(-upwind - UPWIND_M, -ALONG_TRACK_M, ground - 1.0),
        max: Vec3::new(reach + width + DOWNWIND_M, track_m + ALONG_TRACK_M, ground + TOP_M),
    };
    Ok((field, domain))
}

/// A pass of the boom: where its body is at time zero, how it moves, and when it sprays.
pub(super) struct Pass {
    pub start_m: [f64; 3],
    pub velocity_m_s: [f64; 3],
    pub window_s: [f64; 2],
}

/// The passes flown: the field's passes one after another over the spray time, the first
/// along the edge travelling along +Y and each next one turning back at the headland
/// (direct); or one pass over the whole spray time (superposition, where when a nozzle
/// sprays does not change where its droplets land).
pub(super) fn passes(field: &Field, ground_z_m: f64, spray_time_s: f64) -> Vec<Pass> {
    let flown = match field.method {
        FieldMethod::Direct => field.passes,
        FieldMethod::Superposition => 1,
    };
    let (z, v) = (ground_z_m + field.height_m, field.speed_m_s);
    let duration = spray_time_s / flown as f64;
    let track_m = v * duration;
    (0..flown)
        .map(|p| {
            let t0 = p as f64 * duration;
            // At t0 the boom is at the start of its track: y = 0 going out, the far end coming back.
            let (y0, vy) = if p % 2 == 0 { (-v * t0, v) } else { (track_m + v * t0, -v) };
            Pass {
                start_m: [0.0, y0, z],
                velocity_m_s: [0.0, vy, 0.0],
                window_s: [t0, if p + 1 == flown { spray_time_s } else { t0 + duration }],
            }
        })
        .collect()
}
