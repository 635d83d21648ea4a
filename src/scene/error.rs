//! What can be wrong with a scene, nozzle or model file, and how to fix it; and the range
//! checks that point at the line of the key they refuse.

use crate::Vec3;
use crate::geometry::Aabb;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// An error reading a scene, nozzle or model file. Every variant names the file, and the line
/// where it knows it.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// The file could not be read: check the path (files a scene names are relative to it).
    /// Only regular files are read, and only up to a size limit.
    #[error("{path}: cannot read the file: {source}")]
    Io { path: PathBuf, source: std::io::Error },

    /// The file is not valid TOML, has a key the format does not know, lacks a required key,
    /// or a value has the wrong type or length: fix it at that line and column.
    #[error("{path}:{line}:{column}: {message}")]
    Syntax { path: PathBuf, line: usize, column: usize, message: String },

    /// A value is out of range or inconsistent with the rest of the file: change the key.
    #[error("{}: `{key}` {problem}", located(path, *line))]
    Invalid { path: PathBuf, line: Option<usize>, key: String, problem: String },

    /// A line of a model file (OBJ) cannot be read: the message says what is wrong there.
    #[error("{path}:{line}: {problem}")]
    Line { path: PathBuf, line: usize, problem: String },

    /// The scene as a whole is wrong where no key or line can be named (a key that
    /// `--set` settings leave missing): the message says which.
    #[error("{}: {problem}", path.display())]
    Whole { path: PathBuf, problem: String },

    /// A value given with `--set` (a run's or a sweep's setting) is wrong: change the flag.
    #[error("{}: --set {setting}: {problem}", path.display())]
    Setting { path: PathBuf, setting: String, key: String, problem: String },

    /// A file the scene names is wrong: fix that file (or the scene's key that names it).
    #[error("{}: `{key}` names {kind} with an error: {source}", located(scene, *line))]
    InFile {
        scene: PathBuf,
        line: Option<usize>,
        key: String,
        /// "a nozzle file" or "an OBJ model".
        kind: &'static str,
        source: Box<SceneError>,
    },
}

/// Where an error is: the file, and the line and the key where the error knows them. For a
/// file a scene names, the scene's line and key that name it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Place<'a> {
    pub file: &'a Path,
    pub line: Option<usize>,
    pub key: Option<&'a str>,
}

impl SceneError {
    /// Where the error is, for a front end that shows it apart from the message (a Python
    /// exception's `file`, `line` and `key`).
    pub fn place(&self) -> Place<'_> {
        let (file, line, key) = match self {
            SceneError::Io { path, .. } => (path, None, None),
            SceneError::Syntax { path, line, .. } | SceneError::Line { path, line, .. } => {
                (path, Some(*line), None)
            }
            SceneError::Invalid { path, line, key, .. } => (path, *line, Some(key.as_str())),
            SceneError::Setting { path, key, .. } => (path, None, Some(key.as_str())),
            SceneError::Whole { path, .. } => (path, None, None),
            SceneError::InFile { scene, line, key, .. } => (scene, *line, Some(key.as_str())),
        };
        Place { file, line, key }
    }
}

/// A parser's message in the file's terms: serde names the Rust types it expected
/// (`expected struct WindFile`, `expected f64`), which a scene's author never wrote.
fn plain(message: &str) -> String {
    let mut out = String::with_capacity(message.len());
    let mut rest = message;
    while let Some(at) = rest.find("expected ") {
        let (before, after) = rest.split_at(at + "expected ".len());
        out.push_str(before);
        let word_end =
            |t: &str| t.find(|c: char| !(c.is_alphanumeric() || c == '_')).unwrap_or(t.len());
        let (said, tail) = if let Some(t) = after.strip_prefix("struct ") {
            ("a table", &t[word_end(t)..])
        } else if let Some(t) = after.strip_prefix("internally tagged enum ") {
            ("a table with its `family`", &t[word_end(t)..])
        } else if let Some(t) = after.strip_prefix("enum ") {
            ("one of the names the key takes", &t[word_end(t)..])
        } else {
            let n = word_end(after);
            match &after[..n] {
                "f64" | "f32" => ("a number", &after[n..]),
                "u64" | "u32" | "usize" | "u8" | "u16" => ("a whole number >= 0", &after[n..]),
                "i64" | "i32" => ("a whole number", &after[n..]),
                "bool" => ("true or false", &after[n..]),
                _ => ("", after),
            }
        };
        out.push_str(said);
        rest = tail;
    }
    out.push_str(rest);
    out
}

/// The dotted key (`nozzles[1].tilt_deg`) whose value holds byte `offset` of `text`, the
/// innermost one, if any.
pub(super) fn key_at(text: &str, offset: usize) -> Option<String> {
    use toml::de::{DeTable, DeValue};
    fn inside(value: &toml::Spanned<DeValue>, prefix: String, offset: usize) -> Option<String> {
        // A `[table]`'s span is its header alone: its keys lie outside it.
        let deeper = match value.get_ref() {
            DeValue::Table(t) => in_table(t, &prefix, offset),
            DeValue::Array(a) => {
                a.iter().enumerate().find_map(|(i, v)| inside(v, format!("{prefix}[{i}]"), offset))
            }
            _ => None,
        };
        let span = value.span();
        deeper.or_else(|| (span.start..=span.end).contains(&offset).then_some(prefix))
    }
    fn in_table(t: &DeTable, prefix: &str, offset: usize) -> Option<String> {
        t.iter().find_map(|(k, v)| {
            let key = if prefix.is_empty() {
                k.get_ref().to_string()
            } else {
                format!("{prefix}.{}", k.get_ref())
            };
            let on_key = (k.span().start..=k.span().end).contains(&offset);
            if on_key { Some(key) } else { inside(v, key, offset) }
        })
    }
    let root = DeTable::parse(text).ok()?;
    in_table(root.get_ref(), "", offset)
}

/// The byte offset of a 1-based line and column.
pub(super) fn offset_of(text: &str, line: usize, column: usize) -> usize {
    let start: usize = text.split_inclusive('\n').take(line.saturating_sub(1)).map(str::len).sum();
    (start + column.saturating_sub(1)).min(text.len())
}

fn located(path: &Path, line: Option<usize>) -> String {
    match line {
        Some(line) => format!("{}:{line}", path.display()),
        None => path.display().to_string(),
    }
}

/// A TOML file being read: its path and text, so that every error can name the file and
/// point at the line of the key it is about.
pub(super) struct Check<'a> {
    pub path: &'a Path,
    text: &'a str,
}

type Checked<T> = Result<T, SceneError>;

impl<'a> Check<'a> {
    pub fn new(path: &'a Path, text: &'a str) -> Self {
        Self { path, text }
    }

    /// The file's contents as `T`. Errors give the line and column and never echo the file:
    /// a path given by mistake must not print the first line of whatever it names.
    pub fn parse<T: for<'de> Deserialize<'de>>(&self) -> Checked<T> {
        toml::from_str(self.text).map_err(|e| {
            let (line, column) = line_column(self.text, e.span().map_or(0, |s| s.start));
            SceneError::Syntax {
                path: self.path.into(),
                line,
                column,
                message: plain(e.message().trim_end()),
            }
        })
    }

    pub fn invalid(&self, key: impl Into<String>, problem: impl Into<String>) -> SceneError {
        let key = key.into();
        let line = key_line(self.text, &key);
        SceneError::Invalid { path: self.path.into(), line, key, problem: problem.into() }
    }

    /// `error` in the file that `key` of this one names.
    pub fn in_file(&self, key: String, kind: &'static str, error: SceneError) -> SceneError {
        let line = key_line(self.text, &key);
        SceneError::InFile { scene: self.path.into(), line, key, kind, source: Box::new(error) }
    }

    pub fn finite(&self, key: &str, v: f64) -> Checked<f64> {
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.invalid(key, format!("must be a finite number, got {v}")))
        }
    }

    pub fn positive(&self, key: &str, v: f64) -> Checked<f64> {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(self.invalid(key, format!("must be a finite number > 0, got {v}")))
        }
    }

    pub fn non_negative(&self, key: &str, v: f64) -> Checked<f64> {
        if v.is_finite() && v >= 0.0 {
            Ok(v)
        } else {
            Err(self.invalid(key, format!("must be a finite number >= 0, got {v}")))
        }
    }

    /// A value in [lo, hi].
    pub fn within(&self, key: &str, v: f64, lo: f64, hi: f64) -> Checked<f64> {
        if v >= lo && v <= hi {
            Ok(v)
        } else {
            Err(self.invalid(key, format!("must lie in [{lo}, {hi}], got {v}")))
        }
    }

    /// A point within [`MAX_COORDINATE_M`] of the origin on every axis.
    pub fn point(&self, key: &str, v: [f64; 3]) -> Checked<crate::Vec3> {
        if v.iter().all(|c| c.abs() <= MAX_COORDINATE_M) {
            Ok(crate::Vec3::from_array(v))
        } else {
            Err(self.invalid(
                key,
                format!(
                    "must have three finite components within {MAX_COORDINATE_M:e} m of the origin, got {v:?}"
                ),
            ))
        }
    }

    /// Refuses a key that is present where it does not belong (`what`: "a plate", "a fixed
    /// body"), naming it.
    pub fn absent(&self, present: bool, key: impl Into<String>, what: &str) -> Checked<()> {
        if present { Err(self.invalid(key, format!("is not a key of {what}"))) } else { Ok(()) }
    }

    /// Strictly increasing, finite, positive values.
    pub fn increasing(&self, key: &str, v: &[f64]) -> Checked<()> {
        if v.is_empty() {
            return Err(self.invalid(key, "must not be empty"));
        }
        for (i, x) in v.iter().enumerate() {
            self.positive(&format!("{key}[{i}]"), *x)?;
            if i > 0 && *x <= v[i - 1] {
                return Err(self.invalid(
                    key,
                    format!("must increase strictly, but [{i}] = {x} follows {}", v[i - 1]),
                ));
            }
        }
        Ok(())
    }
}

/// How far from the origin a scene may reach, m. Products of coordinates stay far from
/// overflow, and the BVH's loosening (1e-9 relative) stays below a millimetre.
pub const MAX_COORDINATE_M: f64 = 1e6;

/// The box a scene's shapes must stay inside, and what sets it, so that a refusal can say
/// where the limit is and which key moves it.
#[derive(Clone, Copy, Debug)]
pub(super) struct Bounds {
    pub aabb: Aabb,
    pub set_by: SetBy,
}

/// What sets a scene's [`Bounds`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum SetBy {
    /// `[domain]` min_m and max_m.
    Domain,
    /// `[domain]` with periodic sides, which fixed targets may reach over by half a tile.
    PeriodicDomain,
    /// `[field]`, which implies the domain.
    Field,
    /// Only the reach of every coordinate: a carried shape is checked where its body puts it.
    Reach,
}

impl Bounds {
    pub fn contains(&self, p: Vec3) -> bool {
        self.aabb.contains(p)
    }

    pub fn contains_box(&self, b: &Aabb) -> bool {
        self.aabb.contains_box(b)
    }

    /// Where `b` crosses the bounds (`z = -99 m is below domain.min_m[2] = 0 m`), and how far
    /// they reach.
    pub fn crossed(&self, b: &Aabb) -> String {
        let (lo, hi) = (self.aabb.min.to_array(), self.aabb.max.to_array());
        let (b_lo, b_hi) = (b.min.to_array(), b.max.to_array());
        // To the micrometre, unless that would round it onto the limit it crosses.
        let shown = |v: f64, limit: f64| if metres(v) == limit { v } else { metres(v) };
        let mut crossings = Vec::new();
        for axis in 0..3 {
            let name = ["x", "y", "z"][axis];
            if b_lo[axis] < lo[axis] {
                let (at, limit) = (shown(b_lo[axis], lo[axis]), self.limit(axis, false));
                crossings.push(format!("{name} = {at} m is below {limit} = {} m", lo[axis]));
            }
            if b_hi[axis] > hi[axis] {
                let (at, limit) = (shown(b_hi[axis], hi[axis]), self.limit(axis, true));
                crossings.push(format!("{name} = {at} m is above {limit} = {} m", hi[axis]));
            }
        }
        let (lo, hi) = (point(self.aabb.min), point(self.aabb.max));
        let extent = match self.set_by {
            SetBy::Domain => format!("the domain spans {lo} to {hi} m"),
            SetBy::PeriodicDomain => format!(
                "with periodic sides fixed targets may reach half a tile beyond the domain, from {lo} to {hi} m"
            ),
            SetBy::Field => format!("the domain [field] implies spans {lo} to {hi} m"),
            SetBy::Reach => format!("no coordinate may lie beyond {MAX_COORDINATE_M:e} m"),
        };
        format!("{} ({extent})", crossings.join(" and "))
    }

    /// The key that sets the limit along `axis`, the upper one if `high`.
    fn limit(&self, axis: usize, high: bool) -> String {
        let key = if high { "max_m" } else { "min_m" };
        match self.set_by {
            SetBy::Domain => format!("domain.{key}[{axis}]"),
            SetBy::PeriodicDomain if axis < 2 => {
                format!("domain.{key}[{axis}] {} half a tile", if high { "+" } else { "-" })
            }
            SetBy::PeriodicDomain => format!("domain.{key}[{axis}]"),
            SetBy::Field => format!(
                "the {} {} of the field's domain",
                if high { "highest" } else { "lowest" },
                ["x", "y", "z"][axis]
            ),
            SetBy::Reach => "the reach of a coordinate".into(),
        }
    }

    /// Why the box `b` of a shape is refused, and what to do: `it spans A to B m, where
    /// y = 3.5 m is above domain.max_m[1] = 3 m (...); move it (...), or widen the domain`.
    /// `change` lists the shape's own remedies; widening the bounds is added where a key
    /// sets them.
    pub fn outside(&self, b: &Aabb, mut change: Vec<String>) -> String {
        change.extend(self.widen().map(String::from));
        format!(
            "it spans {} to {} m, where {}; {}",
            point(b.min),
            point(b.max),
            self.crossed(b),
            either(&change)
        )
    }

    /// The keys that widen the bounds, if the file has any.
    pub fn widen(&self) -> Option<&'static str> {
        match self.set_by {
            SetBy::Domain | SetBy::PeriodicDomain => {
                Some("widen the domain (domain.min_m, domain.max_m)")
            }
            SetBy::Field | SetBy::Reach => None,
        }
    }
}

/// Metres as a message gives them: to the micrometre, without a negative zero.
pub(super) fn metres(v: f64) -> f64 {
    if v.abs() < 1e9 { (v * 1e6).round() / 1e6 + 0.0 } else { v }
}

/// A point as a message gives it, m.
pub(super) fn point(p: Vec3) -> String {
    let [x, y, z] = p.to_array().map(metres);
    format!("[{x}, {y}, {z}]")
}

/// What can be changed, as one sentence: `a`, `a or b`, `a, b or c`.
pub(super) fn either(choices: &[String]) -> String {
    match choices {
        [] => String::new(),
        [one] => one.clone(),
        [rest @ .., last] => format!("{} or {last}", rest.join(", ")),
    }
}

/// 1-based line and column of a byte offset.
fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
    (line, column)
}

/// The line of a key path such as `targets[0].size_m[1]` in a TOML text: of the deepest part
/// of the path the file has (the table, for a key that is missing).
pub(super) fn key_line(text: &str, key: &str) -> Option<usize> {
    use toml::de::{DeTable, DeValue};
    let root = DeTable::parse(text).ok()?;
    let mut span = None;
    let mut table = Some(root.get_ref());
    let mut value: Option<&DeValue> = None;
    for part in key.split('.').filter(|p| !p.is_empty()) {
        let (name, indices) = part.split_once('[').map_or((part, ""), |(n, i)| (n, i));
        let current = match (value, table) {
            (Some(v), _) => v.as_table(),
            (None, t) => t,
        };
        let Some(found) = current.and_then(|t| t.get(name)) else { break };
        span = Some(found.span());
        let mut at = found;
        for index in indices.split('[').map(|i| i.trim_end_matches(']')) {
            let Some(next) = index.parse::<usize>().ok().and_then(|i| at.get_ref().get(i)) else {
                break;
            };
            span = Some(next.span());
            at = next;
        }
        value = Some(at.get_ref());
        table = None;
    }
    span.map(|s| line_column(text, s.start).0)
}

/// A fixed-length array that refuses extra elements (serde's arrays drop them silently).
pub(super) fn exactly<'de, D, const N: usize>(d: D) -> Result<[f64; N], D::Error>
where
    D: serde::Deserializer<'de>,
{
    let v = Vec::<f64>::deserialize(d)?;
    let n = v.len();
    v.try_into()
        .map_err(|_| serde::de::Error::invalid_length(n, &format!("exactly {N} numbers").as_str()))
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = "seed = 1\n\n[domain]\nmin_m = [0, 0, 0]\n\n[[targets]]\nkind = \"plate\"\nsize_m = [1,\n  2]\n\n[[targets]]\nname = \"b\"\n";

    #[test]
    fn keys_are_found_at_their_lines() {
        assert_eq!(key_line(TEXT, "seed"), Some(1));
        assert_eq!(key_line(TEXT, "domain.min_m"), Some(4));
        assert_eq!(key_line(TEXT, "targets[0].size_m[1]"), Some(9));
        assert_eq!(key_line(TEXT, "targets[1].name"), Some(12));
        // A missing key: the deepest part that exists.
        assert_eq!(key_line(TEXT, "targets[0].cell_mm"), key_line(TEXT, "targets[0]"));
        assert_eq!(key_line(TEXT, "nothing"), None);
    }

    #[test]
    fn crossings_name_the_limit_and_the_key_that_sets_it() {
        let aabb = Aabb { min: Vec3::new(-3.0, -3.0, 0.0), max: Vec3::new(3.0, 3.0, 1.5) };
        let p = Vec3::new(0.0, 4.0, -1e-12);
        let domain = Bounds { aabb, set_by: SetBy::Domain };
        assert_eq!(
            domain.crossed(&Aabb { min: p, max: p }),
            "y = 4 m is above domain.max_m[1] = 3 m and z = -0.000000000001 m is below domain.min_m[2] = 0 m (the domain spans [-3, -3, 0] to [3, 3, 1.5] m)"
        );
        let field = Bounds { aabb, set_by: SetBy::Field };
        assert!(field.crossed(&Aabb { min: p, max: p }).contains("highest y of the field's"));
        assert_eq!(field.widen(), None);
        assert_eq!(point(Vec3::new(-0.0, 1.0 / 3.0, 2e9)), "[0, 0.333333, 2000000000]");
        let choices = ["a", "b", "c"].map(String::from);
        assert_eq!(either(&choices[..1]), "a");
        assert_eq!(either(&choices), "a, b or c");
    }

    #[test]
    fn offsets_become_lines_and_columns() {
        assert_eq!(line_column("ab\ncd", 4), (2, 2));
        assert_eq!(line_column("ab", 0), (1, 1));
    }
}
