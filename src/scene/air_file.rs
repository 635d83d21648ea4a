//! The scene's `[air]`: its properties and its wind, uniform (`wind_m_s`, or `[air.wind]`
//! with `profile = "uniform"`) or the surface layer's log profile (`profile = "log"`),
//! with stability and a canopy; its turbulence (`[air.turbulence]`, or the surface layer's)
//! and what drives evaporation (`temperature_c`, `relative_humidity_percent`). Read into
//! [`WindField`], [`Turbulence`] and [`Evaporation`]; every value is checked here.

use super::SceneError;
use super::error::Check;
use crate::Vec3;
use crate::physics::{
    Air, Effects, Evaporation, Liquid, STANDARD_GRAVITY_M_S2, SurfaceLayer, Turbulence,
    TurbulenceField, UniformWind, WindField, wet_bulb_depression_k,
};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

#[derive(Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub(super) struct AirFile {
    /// The air's density (standard air's by default).
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub density_kg_m3: f64,
    /// Dynamic viscosity.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub viscosity_pa_s: f64,
    /// A uniform wind: the shorthand of `[air.wind] profile = "uniform"` (default: still
    /// air); not with `[air.wind]`.
    #[schemars(extend("x-bound" = super::scene_file::point_bound()))]
    #[serde(deserialize_with = "super::scene_file::some_exactly")]
    pub wind_m_s: Option<[f64; 3]>,
    /// The wind: uniform (`velocity_m_s`), or the surface layer's log profile (every other
    /// key, which the uniform profile refuses).
    pub wind: Option<WindFile>,
    /// Homogeneous turbulence, for a uniform wind when `physics.effects` lists turbulence.
    pub turbulence: Option<TurbulenceFile>,
    /// The air's temperature, for evaporation; with `relative_humidity_percent`.
    #[schemars(range(min = -20, max = 50))]
    pub temperature_c: Option<f64>,
    /// The air's humidity, for evaporation; with `temperature_c`.
    #[schemars(range(min = 0, max = 100))]
    pub relative_humidity_percent: Option<f64>,
}

/// Homogeneous turbulence, for a uniform wind.
#[derive(Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub(super) struct TurbulenceFile {
    /// The gusts' standard deviations along X, Y and Z.
    #[schemars(extend("x-bound" = "each > 0 and at most 20"))]
    #[serde(deserialize_with = "super::error::exactly")]
    sigma_m_s: [f64; 3],
    /// How long a gust lasts (the Lagrangian integral time).
    #[schemars(range(min = 1e-4, max = 1e4))]
    lagrangian_time_s: f64,
}

impl Default for AirFile {
    fn default() -> Self {
        let air = Air::default();
        Self {
            density_kg_m3: air.density_kg_m3,
            viscosity_pa_s: air.viscosity_pa_s,
            wind_m_s: None,
            wind: None,
            turbulence: None,
            temperature_c: None,
            relative_humidity_percent: None,
        }
    }
}

#[derive(Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub(super) struct WindFile {
    /// The wind's shape over height.
    profile: Profile,
    /// The uniform wind.
    #[schemars(
        extend("x-required" = "required for the uniform profile; refused by the log one"),
        extend("x-bound" = super::scene_file::point_bound())
    )]
    #[serde(default, deserialize_with = "super::scene_file::some_exactly")]
    velocity_m_s: Option<[f64; 3]>,
    /// The log profile's speed at `reference_height_m`.
    #[schemars(
        extend("x-required" = "required for the log profile"),
        range(min = 0, max = MAX_WIND_SPEED_M_S)
    )]
    speed_m_s: Option<f64>,
    /// Where `speed_m_s` is measured, above the ground.
    #[schemars(
        extend("x-required" = "required for the log profile"),
        extend("exclusiveMinimum" = 0),
        extend("x-bound" = "above displacement_height_m + roughness_length_m")
    )]
    reference_height_m: Option<f64>,
    /// The surface's aerodynamic roughness.
    #[schemars(
        extend("x-required" = "required for the log profile"),
        range(min = 1e-6, max = MAX_ROUGHNESS_M)
    )]
    roughness_length_m: Option<f64>,
    /// Where the log profile's zero lies above the ground (about 2/3 of a crop's height).
    #[schemars(range(min = 0, max = 100))]
    #[serde(default)]
    displacement_height_m: f64,
    /// The direction the wind blows toward, counterclockwise from +X.
    #[schemars(extend("x-bound" = "finite"))]
    #[serde(default)]
    toward_deg: f64,
    /// The Obukhov length of the layer's stability: negative unstable, positive stable
    /// (default: neutral).
    #[schemars(extend("x-bound" = "|L| >= 1"))]
    obukhov_length_m: Option<f64>,
    /// The canopy's top, below which the wind decays (default: the canopy targets' top);
    /// needs `canopy_attenuation`.
    #[schemars(
        extend("exclusiveMinimum" = 0),
        extend(
            "x-bound" = "above displacement_height_m + roughness_length_m, at most reference_height_m"
        )
    )]
    canopy_height_m: Option<f64>,
    /// How fast the wind decays inside the canopy (Cionco's coefficient; none: no decay).
    #[schemars(range(min = 1e-3, max = 20))]
    canopy_attenuation: Option<f64>,
}

#[derive(Clone, Copy, PartialEq, Eq, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
enum Profile {
    /// The same wind everywhere: `velocity_m_s`.
    Uniform,
    /// The surface layer's log profile over the ground, with stability and a canopy.
    Log,
}

/// Winds beyond this are no weather anything is sprayed in, m/s.
pub const MAX_WIND_SPEED_M_S: f64 = 100.0;

/// Roughness lengths beyond this are no surface a crop is sprayed over.
const MAX_ROUGHNESS_M: f64 = 5.0;

/// The scene's wind. `canopy_top_m` is the top of the scene's canopy targets above the
/// ground, if it has any: the canopy height when the file gives an attenuation alone.
pub(super) fn wind(
    c: &Check,
    air: &AirFile,
    ground_z_m: Option<f64>,
    canopy_top_m: Option<f64>,
) -> Result<WindField, SceneError> {
    let Some(w) = &air.wind else {
        let v = c.point("air.wind_m_s", air.wind_m_s.unwrap_or([0.0; 3]))?;
        return Ok(WindField::Uniform(UniformWind(v)));
    };
    if air.wind_m_s.is_some() {
        return Err(c.invalid("air.wind_m_s", "give either air.wind_m_s or [air.wind]"));
    }
    let k = |s: &str| format!("air.wind.{s}");
    let refuse = |present: bool, name: &str, profile: &str| {
        c.absent(present, k(name), &format!("the {profile} profile"))
    };
    if w.profile == Profile::Uniform {
        for (present, name) in [
            (w.speed_m_s.is_some(), "speed_m_s"),
            (w.reference_height_m.is_some(), "reference_height_m"),
            (w.roughness_length_m.is_some(), "roughness_length_m"),
            (w.displacement_height_m != 0.0, "displacement_height_m"),
            (w.toward_deg != 0.0, "toward_deg"),
            (w.obukhov_length_m.is_some(), "obukhov_length_m"),
            (w.canopy_height_m.is_some(), "canopy_height_m"),
            (w.canopy_attenuation.is_some(), "canopy_attenuation"),
        ] {
            refuse(present, name, "uniform")?;
        }
        let v = w.velocity_m_s.ok_or_else(|| c.invalid(k("velocity_m_s"), "is required"))?;
        return Ok(WindField::Uniform(UniformWind(c.point(&k("velocity_m_s"), v)?)));
    }
    refuse(w.velocity_m_s.is_some(), "velocity_m_s", "log")?;
    let ground_z_m = ground_z_m.ok_or_else(|| {
        c.invalid("air.wind.profile", "a log profile is measured from the ground: add [ground]")
    })?;
    let required = |name: &str, v: Option<f64>| v.ok_or_else(|| c.invalid(k(name), "is required"));
    let z0 = c.within(
        &k("roughness_length_m"),
        required("roughness_length_m", w.roughness_length_m)?,
        1e-6,
        MAX_ROUGHNESS_M,
    )?;
    let d = c.within(&k("displacement_height_m"), w.displacement_height_m, 0.0, 100.0)?;
    let z_ref = c.positive(
        &k("reference_height_m"),
        required("reference_height_m", w.reference_height_m)?,
    )?;
    if z_ref <= d + z0 {
        return Err(c.invalid(
            k("reference_height_m"),
            format!("must lie above displacement_height_m + roughness_length_m ({} m), where the log profile starts", d + z0),
        ));
    }
    let inverse_obukhov_length_per_m = match w.obukhov_length_m {
        Some(l) => {
            let l = c.finite(&k("obukhov_length_m"), l)?;
            if l.abs() < 1.0 {
                return Err(c.invalid(
                    k("obukhov_length_m"),
                    format!("is {l} m: |L| below 1 m is beyond the surface layer's similarity laws (omit it for a neutral layer)"),
                ));
            }
            1.0 / l
        }
        None => 0.0,
    };
    let (canopy_height_m, canopy_attenuation) = match (w.canopy_height_m, w.canopy_attenuation) {
        (None, None) => (0.0, 0.0),
        (Some(_), None) => {
            return Err(c.invalid(k("canopy_height_m"), "needs canopy_attenuation"));
        }
        (height, Some(a)) => {
            let a = c.within(&k("canopy_attenuation"), a, 1e-3, 20.0)?;
            let h = match height {
                Some(h) => c.positive(&k("canopy_height_m"), h)?,
                None => canopy_top_m.ok_or_else(|| {
                    c.invalid(
                        k("canopy_attenuation"),
                        "needs canopy_height_m, or a canopy target to take the height from",
                    )
                })?,
            };
            if h <= d + z0 || h > z_ref {
                return Err(c.invalid(
                    k("canopy_height_m"),
                    format!("is {h} m: the canopy's top must lie above displacement_height_m + roughness_length_m ({} m) and at or below reference_height_m ({z_ref} m)", d + z0),
                ));
            }
            (h, a)
        }
    };
    let toward = c.finite(&k("toward_deg"), w.toward_deg)?.to_radians();
    let layer = SurfaceLayer {
        toward: Vec3::new(toward.cos(), toward.sin(), 0.0),
        reference_speed_m_s: c.within(
            &k("speed_m_s"),
            required("speed_m_s", w.speed_m_s)?,
            0.0,
            MAX_WIND_SPEED_M_S,
        )?,
        reference_height_m: z_ref,
        roughness_length_m: z0,
        displacement_height_m: d,
        inverse_obukhov_length_per_m,
        canopy_height_m,
        canopy_attenuation,
        ground_z_m,
    };
    if !layer.friction_velocity_m_s().is_finite() || layer.friction_velocity_m_s() < 0.0 {
        return Err(c.invalid(
            k("obukhov_length_m"),
            "makes the profile fold over below the reference height: the layer is too stable for these heights",
        ));
    }
    Ok(WindField::LogProfile(layer.wind()))
}

/// The air's turbulence when the scene's effects name it: the surface layer's for a log
/// profile, or `[air.turbulence]`'s homogeneous statistics for a uniform wind.
pub(super) fn turbulence(
    c: &Check,
    file: &AirFile,
    wind: &WindField,
    (air, liquid, effects): (Air, Liquid, Effects),
) -> Result<Option<Turbulence>, SceneError> {
    let air_file = file;
    if !effects.turbulence {
        let present = air_file.turbulence.is_some();
        c.absent(present, "air.turbulence", "physics.effects without turbulence")?;
        return Ok(None);
    }
    let field = match (wind, &air_file.turbulence) {
        (WindField::LogProfile(w), None) => TurbulenceField::SurfaceLayer(*w),
        (WindField::LogProfile(_), Some(_)) => {
            return Err(c.invalid(
                "air.turbulence",
                "the log profile's turbulence follows from its friction velocity and stability: remove [air.turbulence]",
            ));
        }
        (WindField::Uniform(_), None) => {
            return Err(c.invalid(
                "physics.effects",
                "lists turbulence in a uniform wind: give [air.turbulence] sigma_m_s and lagrangian_time_s, or a log profile in [air.wind]",
            ));
        }
        (WindField::Uniform(_), Some(t)) => {
            let sigma = c.point("air.turbulence.sigma_m_s", t.sigma_m_s)?;
            if sigma.min_element() <= 0.0 || sigma.max_element() > 20.0 {
                return Err(c.invalid(
                    "air.turbulence.sigma_m_s",
                    "each standard deviation must be above 0 and at most 20 m/s",
                ));
            }
            let time =
                c.within("air.turbulence.lagrangian_time_s", t.lagrangian_time_s, 1e-4, 1e4)?;
            TurbulenceField::Homogeneous { sigma_m_s: sigma, lagrangian_time_s: time }
        }
    };
    let gravity = if effects.gravity { STANDARD_GRAVITY_M_S2 } else { 0.0 };
    Ok(Some(Turbulence::new(field, air, liquid, gravity)))
}

/// The air's temperature and humidity, C and %, when given.
pub(super) fn weather(c: &Check, air: &AirFile) -> Result<Option<(f64, f64)>, SceneError> {
    match (air.temperature_c, air.relative_humidity_percent) {
        (None, None) => Ok(None),
        (Some(t), Some(rh)) => Ok(Some((
            c.within("air.temperature_c", t, -20.0, 50.0)?,
            c.within("air.relative_humidity_percent", rh, 0.0, 100.0)?,
        ))),
        (Some(_), None) => Err(c.invalid("air.temperature_c", "needs relative_humidity_percent")),
        (None, Some(_)) => Err(c.invalid("air.relative_humidity_percent", "needs temperature_c")),
    }
}

/// Evaporation when the scene's effects name it, driven by the air's wet-bulb depression.
pub(super) fn evaporation(
    c: &Check,
    weather: Option<(f64, f64)>,
    air: &Air,
    liquid_density_kg_m3: f64,
    named: bool,
) -> Result<Option<Evaporation>, SceneError> {
    if !named {
        return Ok(None);
    }
    let (t, rh) = weather.ok_or_else(|| {
        c.invalid(
            "physics.effects",
            "lists evaporation: give [air] temperature_c and relative_humidity_percent",
        )
    })?;
    Ok(Some(Evaporation::new(air, liquid_density_kg_m3, wet_bulb_depression_k(t, rh))))
}
