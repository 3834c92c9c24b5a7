//! Reading TOML tables field by field, so that every error names the file and the dotted field.

use std::path::Path;

use toml::{Table, Value};

use crate::{Error, Result};

/// Parses a whole TOML file into a table (syntax errors carry the parser's line and column).
pub(crate) fn parse_file(path: &Path) -> Result<Table> {
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    if matches!(ext.as_str(), "obj" | "stl" | "off") {
        return Err(Error::syntax(
            path,
            "a mesh file, where a TOML file is expected: give the object file (.toml) that \
             names the mesh",
        ));
    }
    let text = crate::error::read_text(path)?;
    text.parse::<Table>().map_err(|e| Error::syntax(path, e.to_string().trim_end().to_string()))
}

/// A length unit and its size in metres.
pub(crate) fn unit_scale(name: &str) -> Option<f64> {
    match name {
        "m" => Some(1.0),
        "cm" => Some(0.01),
        "mm" => Some(0.001),
        "in" => Some(0.0254),
        _ => None,
    }
}

/// The units accepted by `length_unit`.
pub(crate) const UNITS: &str = "\"m\", \"cm\", \"mm\" or \"in\"";

/// A TOML table being read, with its position in the file.
#[derive(Clone, Copy)]
pub(crate) struct Tab<'a> {
    /// The table.
    pub t: &'a Table,
    /// Its dotted path ("" for the root).
    pub at: &'a str,
    /// The file.
    pub path: &'a Path,
}

/// Owned dotted path plus a borrowed table (for nested tables whose path is built at run time).
pub(crate) struct OwnedTab<'a> {
    pub t: &'a Table,
    pub at: String,
    pub path: &'a Path,
}

impl<'a> OwnedTab<'a> {
    /// Borrows as a [`Tab`].
    pub fn tab(&self) -> Tab<'_> {
        Tab { t: self.t, at: &self.at, path: self.path }
    }
}

fn type_name(v: &Value) -> &'static str {
    match v {
        Value::String(_) => "a string",
        Value::Integer(_) => "an integer",
        Value::Float(_) => "a number",
        Value::Boolean(_) => "a boolean",
        Value::Datetime(_) => "a date",
        Value::Array(_) => "an array",
        Value::Table(_) => "a table",
    }
}

/// The largest magnitude a number in a model, grasp or contact-set file (or a mesh coordinate)
/// may have, in the file's units: far beyond any hand or object (1000 km in mm), and far below
/// where squared distances, volumes and the geometry queries overflow (about 1e150).
pub const MAX_MAGNITUDE: f64 = 1e9;

/// `x` if it is finite and its magnitude is at most [`MAX_MAGNITUDE`], else what was expected:
/// the one check of every number read from a file (models, grasps, contact sets, mesh
/// coordinates), whose caller names the file and the field or line.
pub(crate) fn finite_magnitude(x: f64) -> std::result::Result<f64, String> {
    if !x.is_finite() {
        Err(format!("expected a finite number, found {x}"))
    } else if x.abs() > MAX_MAGNITUDE {
        Err(format!("expected a magnitude of at most {MAX_MAGNITUDE:e}, found {x:e}"))
    } else {
        Ok(x)
    }
}

/// Whether an angle in radians is more than a turn (2π): in radians most likely degrees.
pub(crate) fn beyond_a_turn(angle: f64) -> bool {
    angle.abs() > 2.0 * std::f64::consts::PI
}

/// What to say of an angle of `angle` rad that is [`beyond_a_turn`]: most likely degrees, for
/// which `degrees_key` is the key.
pub(crate) fn radians_beyond_a_turn(angle: f64, degrees_key: &str) -> String {
    format!(
        "an angle of {} rad ({:.0}°) is more than a turn: angles here are radians; for degrees \
         use `{degrees_key}`",
        crate::error::shown(angle),
        angle.to_degrees()
    )
}

/// Checks an angle (`angle`, in radians; its size counts) given in radians, then `degrees_key`
/// names the key for degrees, or given in degrees (`None`). A pose's rotation, a DH angle or a
/// joint's limit or offset of more than a turn (2π) is a slip: in radians most likely degrees,
/// in degrees a typo (1e9°; the same angle within ±360° says it). Joint limits more than a turn
/// apart load with a warning, and so does a DOF's `min`, `max` or `default` in radians beyond a
/// turn, as a geared DOF's range is the joint's divided by its ratio.
pub(crate) fn within_a_turn(
    path: &Path,
    field: &str,
    angle: f64,
    degrees_key: Option<&str>,
) -> Result<()> {
    if !beyond_a_turn(angle) {
        return Ok(());
    }
    let message = match degrees_key {
        Some(key) => radians_beyond_a_turn(angle, key),
        None => format!(
            "an angle of {}° is more than a turn; give it within ±360°",
            crate::error::shown(angle.to_degrees())
        ),
    };
    Err(Error::invalid(path, field, message))
}

/// The kinds of TOML file, each with the top-level keys that tell it from the others.
pub(crate) const FILE_KINDS: [(&str, &[&str]); 4] = [
    ("a grasp or start file", &["hand", "object"]),
    ("a hand file", &["chains"]),
    ("an object file", &["mesh"]),
    ("a materials file", &["pair"]),
];

/// Converts a TOML value to a finite number of magnitude at most [`MAX_MAGNITUDE`].
pub(crate) fn finite(path: &Path, field: &str, v: &Value) -> Result<f64> {
    let x = match v {
        Value::Integer(i) => *i as f64,
        Value::Float(f) => *f,
        other => {
            return Err(Error::invalid(
                path,
                field,
                format!("expected a number, found {}", type_name(other)),
            ))
        }
    };
    finite_magnitude(x).map_err(|m| Error::invalid(path, field, m))
}

impl<'a> Tab<'a> {
    /// The dotted path of `key` in this table.
    pub fn field(&self, key: &str) -> String {
        if self.at.is_empty() {
            key.to_string()
        } else {
            format!("{}.{}", self.at, key)
        }
    }

    /// An error about `key`.
    pub fn err(&self, key: &str, message: impl Into<String>) -> Error {
        Error::invalid(self.path, self.field(key), message)
    }

    /// Rejects keys not in `allowed` (catches typos such as `min_degs`).
    pub fn check_keys(&self, allowed: &[&str]) -> Result<()> {
        for k in self.t.keys() {
            if !allowed.contains(&k.as_str()) {
                return Err(
                    self.err(k, format!("unknown key; expected one of: {}", allowed.join(", ")))
                );
            }
        }
        Ok(())
    }

    /// [`Tab::check_keys`] for a whole file that should be `expected` (one of [`FILE_KINDS`]'
    /// names): where a key is unknown because the file is of another kind (an object file given
    /// as the hand), the error says so.
    pub fn check_file_keys(&self, allowed: &[&str], expected: &str) -> Result<()> {
        self.check_keys(allowed).map_err(|e| {
            let kind = FILE_KINDS.iter().find(|(_, keys)| keys.iter().all(|k| self.has(k)));
            match kind {
                Some((found, keys)) if *found != expected => {
                    let keys: Vec<String> = keys.iter().map(|k| format!("`{k}`")).collect();
                    Error::invalid(
                        self.path,
                        keys[0].trim_matches('`'),
                        format!(
                            "this is {found} (it has {}); expected {expected}",
                            keys.join(" and ")
                        ),
                    )
                }
                _ => e,
            }
        })
    }

    /// Whether `key` is present.
    pub fn has(&self, key: &str) -> bool {
        self.t.contains_key(key)
    }

    /// The table's `length_unit` (default `"m"`) and its size in metres; an unknown unit is an
    /// error that lists the accepted ones.
    pub fn length_unit(&self) -> Result<(&'a str, f64)> {
        let unit = self.str_opt("length_unit")?.unwrap_or("m");
        let scale = unit_scale(unit).ok_or_else(|| {
            self.err("length_unit", format!("unknown unit `{unit}`; expected {UNITS}"))
        })?;
        Ok((unit, scale))
    }

    /// An optional string.
    pub fn str_opt(&self, key: &str) -> Result<Option<&'a str>> {
        match self.t.get(key) {
            None => Ok(None),
            Some(Value::String(s)) => Ok(Some(s.as_str())),
            Some(v) => Err(self.err(key, format!("expected a string, found {}", type_name(v)))),
        }
    }

    /// A required string.
    pub fn str_req(&self, key: &str) -> Result<&'a str> {
        self.str_opt(key)?.ok_or_else(|| self.err(key, "missing; expected a string"))
    }

    /// An optional name: a string that is not empty or blank and has no control characters
    /// (names are how other fields and the output refer to a part, and the output must not
    /// carry a line break or a terminal's escape sequence).
    pub fn name_opt(&self, key: &str) -> Result<Option<&'a str>> {
        match self.str_opt(key)? {
            Some(s) if s.trim().is_empty() => {
                Err(self.err(key, format!("expected a non-empty name, found `{s}`")))
            }
            Some(s) if s.chars().any(char::is_control) => Err(self.err(
                key,
                format!(
                    "expected a name without control characters, found `{}`",
                    crate::error::escape_control(s)
                ),
            )),
            other => Ok(other),
        }
    }

    /// A required name (see [`Tab::name_opt`]).
    pub fn name_req(&self, key: &str) -> Result<&'a str> {
        self.name_opt(key)?.ok_or_else(|| self.err(key, "missing; expected a name"))
    }

    /// An optional boolean.
    pub fn bool_opt(&self, key: &str) -> Result<Option<bool>> {
        match self.t.get(key) {
            None => Ok(None),
            Some(Value::Boolean(b)) => Ok(Some(*b)),
            Some(v) => {
                Err(self.err(key, format!("expected true or false, found {}", type_name(v))))
            }
        }
    }

    /// An optional finite number.
    pub fn num_opt(&self, key: &str) -> Result<Option<f64>> {
        match self.t.get(key) {
            None => Ok(None),
            Some(v) => finite(self.path, &self.field(key), v).map(Some),
        }
    }

    /// A required finite number.
    pub fn num_req(&self, key: &str) -> Result<f64> {
        self.num_opt(key)?.ok_or_else(|| self.err(key, "missing; expected a number"))
    }

    /// An optional whole number ≥ `min` (an integer, or a float with no fraction below 2⁵³; not
    /// subject to [`MAX_MAGNITUDE`], as it counts or seeds rather than measures).
    pub fn whole_opt(&self, key: &str, min: u64) -> Result<Option<u64>> {
        let expected =
            |v: &Value| self.err(key, format!("expected a whole number ≥ {min}, found {v}"));
        let whole = match self.t.get(key) {
            None => return Ok(None),
            Some(Value::Integer(i)) => u64::try_from(*i).ok(),
            Some(Value::Float(f)) if *f >= 0.0 && f.fract() == 0.0 && *f < 9007199254740992.0 => {
                Some(*f as u64)
            }
            Some(Value::Float(f)) if *f >= 9007199254740992.0 && f.is_finite() => {
                return Err(self.err(
                    key,
                    format!(
                        "expected a whole number ≥ {min}, found {f:e}: a float beyond 2⁵³ is not \
                         exact; write it as an integer (at most {})",
                        i64::MAX
                    ),
                ))
            }
            Some(_) => None,
        };
        match whole {
            Some(w) if w >= min => Ok(Some(w)),
            _ => Err(expected(&self.t[key])),
        }
    }

    /// An optional angle given as `key` (radians) or `key_deg` (degrees), in radians.
    pub fn angle_opt(&self, key: &str) -> Result<Option<f64>> {
        let deg = format!("{key}_deg");
        match (self.num_opt(key)?, self.num_opt(&deg)?) {
            (Some(_), Some(_)) => Err(self
                .err(key, format!("give either `{key}` (radians) or `{deg}` (degrees), not both"))),
            (Some(r), None) => Ok(Some(r)),
            (None, Some(d)) => Ok(Some(d.to_radians())),
            (None, None) => Ok(None),
        }
    }

    /// [`Tab::angle_opt`] for a joint's angle (a DH angle, a limit, an offset): given in
    /// radians, it must lie within a turn ([`within_a_turn`]).
    pub fn joint_angle_opt(&self, key: &str) -> Result<Option<f64>> {
        let angle = self.angle_opt(key)?;
        if let (Some(r), true) = (angle, self.has(key)) {
            within_a_turn(self.path, &self.field(key), r, Some(&format!("{key}_deg")))?;
        }
        Ok(angle)
    }

    /// [`Tab::joint_angle_opt`] for a DH angle (θ, α), which must lie within a turn in degrees
    /// too (a joint's limits may be more than a turn apart, with a warning).
    pub fn dh_angle_opt(&self, key: &str) -> Result<Option<f64>> {
        let angle = self.joint_angle_opt(key)?;
        let degrees = format!("{key}_deg");
        if let (Some(r), true) = (angle, self.has(&degrees)) {
            within_a_turn(self.path, &self.field(&degrees), r, None)?;
        }
        Ok(angle)
    }

    /// An array of exactly `n` finite numbers.
    pub fn nums_opt(&self, key: &str, n: usize) -> Result<Option<Vec<f64>>> {
        match self.t.get(key) {
            None => Ok(None),
            Some(v) => numbers(self.path, &self.field(key), v, Some(n)).map(Some),
        }
    }

    /// An optional sub-table.
    pub fn table_opt(&self, key: &str) -> Result<Option<&'a Table>> {
        match self.t.get(key) {
            None => Ok(None),
            Some(Value::Table(t)) => Ok(Some(t)),
            Some(v) => Err(self.err(key, format!("expected a table, found {}", type_name(v)))),
        }
    }

    /// An optional array of tables (`[[key]]` or `key = [{..}, {..}]`), each with its dotted path.
    pub fn tables(&self, key: &str) -> Result<Vec<OwnedTab<'a>>> {
        match self.t.get(key) {
            None => Ok(Vec::new()),
            Some(Value::Array(items)) => items
                .iter()
                .enumerate()
                .map(|(i, v)| match v {
                    Value::Table(t) => {
                        Ok(OwnedTab { t, at: format!("{}[{i}]", self.field(key)), path: self.path })
                    }
                    other => Err(Error::invalid(
                        self.path,
                        format!("{}[{i}]", self.field(key)),
                        format!("expected a table, found {}", type_name(other)),
                    )),
                })
                .collect(),
            Some(v) => {
                Err(self.err(key, format!("expected an array of tables, found {}", type_name(v))))
            }
        }
    }
}

/// An array of finite numbers (of length `n` when given).
pub(crate) fn numbers(path: &Path, field: &str, v: &Value, n: Option<usize>) -> Result<Vec<f64>> {
    let Value::Array(items) = v else {
        return Err(Error::invalid(
            path,
            field,
            format!("expected an array of numbers, found {}", type_name(v)),
        ));
    };
    if let Some(n) = n {
        if items.len() != n {
            return Err(Error::invalid(
                path,
                field,
                format!("expected {n} numbers, found {}", items.len()),
            ));
        }
    }
    items.iter().enumerate().map(|(i, x)| finite(path, &format!("{field}[{i}]"), x)).collect()
}
