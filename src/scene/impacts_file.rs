//! What a scene says happens at impacts, `[impacts]`: the model, and the surfaces' wetting
//! and how much film they hold, matched to organs by name.
//!
//! ```toml
//! [impacts]
//! model = "outcomes"                 # adhere, bounce or shatter; "stays" (the default) keeps all
//! # or model = "sticks_below_speed" with stick_below_m_s = 2: a droplet meeting a surface
//! # slower than that (along its normal) stays, a faster one bounces off at half its speed
//!
//! [[impacts.surfaces]]               # the first entry whose pattern matches applies
//! organs = "*.leaf1"                 # the organ's name (a plate's: its target's); * is any run
//! wettability = "difficult"          # or contact_angle_deg = 150 (water's static angle)
//! wax_contact_angle_deg = 105        # water's angle on the surface's wax, smooth
//! max_retained_ul_per_cm2 = 15       # film beyond this runs off (none: holds any amount)
//! ```

use super::SceneError;
use super::error::Check;
use crate::geometry::Target;
use crate::physics::Wetting;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

#[derive(Deserialize, Serialize, Default, JsonSchema)]
#[serde(deny_unknown_fields)]
pub(super) struct ImpactsFile {
    /// The impact model.
    #[serde(default)]
    model: ModelKey,
    /// The speed along a surface's normal below which droplets stay.
    #[schemars(
        extend("x-required" = "required with model = \"sticks_below_speed\", refused otherwise"),
        extend("exclusiveMinimum" = 0)
    )]
    stick_below_m_s: Option<f64>,
    /// Surfaces matched to organs by name: the first entry whose pattern matches applies.
    #[schemars(extend("x-required" = "one for every organ and plate with model = \"outcomes\""))]
    #[serde(default)]
    surfaces: Vec<SurfaceEntry>,
}

#[derive(Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
enum ModelKey {
    /// Every droplet that touches stays.
    #[default]
    Stays,
    /// Adhere, bounce or shatter by the regimes, with each surface's wetting.
    Outcomes,
    /// Stays below `stick_below_m_s` along the surface's normal; bounces off at half its
    /// speed above it.
    SticksBelowSpeed,
}

#[derive(Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
struct SurfaceEntry {
    /// The organs' names (a plate's: its target's); `*` is any run of characters.
    #[schemars(extend("x-bound" = "not empty"))]
    organs: String,
    /// A class of leaf surface; or give `contact_angle_deg`.
    #[schemars(extend("x-required" = "with model = \"outcomes\", this or contact_angle_deg"))]
    wettability: Option<Wettability>,
    /// Water's static contact angle on the surface; or give `wettability`.
    #[schemars(range(min = 0, max = 180))]
    contact_angle_deg: Option<f64>,
    /// Water's angle on the surface's wax, smooth (default 105).
    #[schemars(range(min = 0, max = 180))]
    wax_contact_angle_deg: Option<f64>,
    /// Film beyond this runs off (none: holds any amount).
    #[schemars(extend("exclusiveMinimum" = 0))]
    max_retained_ul_per_cm2: Option<f64>,
}

/// Classes of leaf surfaces, each with water's static contact angle (degrees) we give it.
#[derive(Clone, Copy, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
enum Wettability {
    /// Most broad leaves without heavy wax (bean, cotton, sugar beet): 60 degrees.
    Easy,
    /// Waxy cereal and brassica leaves (wheat, barley, rice, cabbage), above about 140: 150.
    Difficult,
    /// Lotus-like: 160.
    Superhydrophobic,
}

impl Wettability {
    fn water_contact_angle_deg(self) -> f64 {
        match self {
            Wettability::Easy => 60.0,
            Wettability::Difficult => 150.0,
            Wettability::Superhydrophobic => 160.0,
        }
    }
}

/// Water's angle on smooth films of plant wax, degrees: about 100-110.
const WAX_CONTACT_ANGLE_DEG: f64 = 105.0;

/// A surface as the scene describes it.
#[derive(Clone, Debug, PartialEq)]
pub struct Surface {
    /// Matches organs (a plate's target) by name; `*` is any run of characters.
    pub pattern: String,
    pub wetting: Wetting,
    /// The most film it holds, m (volume over area); infinite when it holds any amount.
    pub capacity_m: f64,
}

/// What happens at impacts.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Impacts {
    pub model: ImpactChoice,
    pub surfaces: Vec<Surface>,
}

/// The impact model a scene names (`impacts.model`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum ImpactChoice {
    /// Every droplet that touches stays (the seed's model).
    #[default]
    Stays,
    /// Adhere, bounce or shatter by the regimes, with each surface's wetting.
    Outcomes,
    /// Stays below this speed along the surface's normal, m/s; bounces above it.
    SticksBelow { speed_m_s: f64 },
}

impl Impacts {
    /// Whether impacts are judged (may bounce or shatter); otherwise everything stays.
    pub fn judged(&self) -> bool {
        self.model != ImpactChoice::Stays
    }

    /// The first surface whose pattern matches `name`.
    pub fn surface_of(&self, name: &str) -> Option<usize> {
        self.surfaces.iter().position(|s| glob(&s.pattern, name))
    }

    /// Whether any surface holds only so much film.
    pub fn runs_off(&self) -> bool {
        self.surfaces.iter().any(|s| s.capacity_m.is_finite())
    }
}

/// Reads `[impacts]`; when impacts are judged every organ and every target without organs
/// must match a surface.
pub(super) fn impacts(
    c: &Check,
    file: &ImpactsFile,
    targets: &[Target],
) -> Result<Impacts, SceneError> {
    let mut surfaces = Vec::new();
    for (i, s) in file.surfaces.iter().enumerate() {
        let key = |k: &str| format!("impacts.surfaces[{i}].{k}");
        if s.organs.is_empty() {
            return Err(c.invalid(key("organs"), "is empty; `*` matches every organ"));
        }
        let water = match (s.wettability, s.contact_angle_deg) {
            (Some(_), Some(_)) => {
                return Err(c.invalid(
                    key("contact_angle_deg"),
                    "give either wettability or contact_angle_deg",
                ));
            }
            (Some(w), None) => w.water_contact_angle_deg(),
            (None, Some(a)) => c.within(&key("contact_angle_deg"), a, 0.0, 180.0)?,
            (None, None) if file.model == ModelKey::Outcomes => {
                return Err(c.invalid(
                    key("wettability"),
                    "is needed to judge impacts: easy, difficult, superhydrophobic, or give contact_angle_deg",
                ));
            }
            (None, None) => WAX_CONTACT_ANGLE_DEG,
        };
        let wax = s.wax_contact_angle_deg.unwrap_or(WAX_CONTACT_ANGLE_DEG);
        let wax = c.within(&key("wax_contact_angle_deg"), wax, 0.0, 180.0)?;
        // 1 uL/cm2 is a film 10 um thick.
        let capacity_m = match s.max_retained_ul_per_cm2 {
            Some(v) => c.positive(&key("max_retained_ul_per_cm2"), v)? * 1e-5,
            None => f64::INFINITY,
        };
        surfaces.push(Surface {
            pattern: s.organs.clone(),
            wetting: Wetting {
                water_contact_angle_rad: water.to_radians(),
                wax_contact_angle_rad: wax.to_radians(),
            },
            capacity_m,
        });
    }
    let model = match (file.model, file.stick_below_m_s) {
        (ModelKey::SticksBelowSpeed, Some(v)) => {
            ImpactChoice::SticksBelow { speed_m_s: c.positive("impacts.stick_below_m_s", v)? }
        }
        (ModelKey::SticksBelowSpeed, None) => {
            return Err(c.invalid("impacts.model", "\"sticks_below_speed\" needs impacts.stick_below_m_s, the speed below which droplets stay"));
        }
        (_, Some(_)) => {
            return Err(c.invalid(
                "impacts.stick_below_m_s",
                "is read only with model = \"sticks_below_speed\"",
            ));
        }
        (ModelKey::Stays, None) => ImpactChoice::Stays,
        (ModelKey::Outcomes, None) => ImpactChoice::Outcomes,
    };
    let impacts = Impacts { model, surfaces };
    // The regimes need every surface's wetting.
    if model == ImpactChoice::Outcomes {
        for t in targets {
            let names: Vec<&str> = match t.shape.canopy() {
                Some(canopy) => canopy
                    .models
                    .iter()
                    .flat_map(|m| m.organs.iter().map(|o| o.name.as_str()))
                    .collect(),
                None => vec![t.name.as_str()],
            };
            if let Some(name) = names.into_iter().find(|n| impacts.surface_of(n).is_none()) {
                return Err(c.invalid(
                    "impacts.surfaces",
                    format!(
                        "no entry matches `{name}` of target `{}`; add one, or a last entry with organs = \"*\"",
                        t.name
                    ),
                ));
            }
        }
    }
    Ok(impacts)
}

/// Whether `name` matches `pattern`, where `*` stands for any run of characters.
fn glob(pattern: &str, name: &str) -> bool {
    let mut parts = pattern.split('*');
    let first = parts.next().unwrap_or("");
    let Some(mut rest) = name.strip_prefix(first) else { return false };
    let parts: Vec<&str> = parts.collect();
    let Some((last, middle)) = parts.split_last() else { return rest.is_empty() };
    for part in middle {
        match rest.find(part) {
            Some(at) => rest = &rest[at + part.len()..],
            None => return false,
        }
    }
    rest.len() >= last.len() && rest.ends_with(last)
}

#[cfg(test)]
mod tests {
    use super::glob;

    #[test]
    fn a_star_stands_for_any_run_of_characters() {
        assert!(glob("*", "main.leaf1"));
        assert!(glob("*.leaf1", "t2.leaf1"));
        assert!(!glob("*.leaf1", "t2.leaf10"));
        assert!(glob("*.leaf*", "t2.leaf10.senescent"));
        assert!(glob("main.stem", "main.stem") && !glob("main.stem", "main.stem2"));
        assert!(glob("a*b*c", "abc") && glob("a*b*c", "a-b-b-c") && !glob("a*b*c", "acb"));
        assert!(!glob("ab*ba", "aba"));
    }
}
