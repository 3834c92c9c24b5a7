//! The contact set: the first-class value between contact analysis and quality.
//!
//! Positions and normals are in the object (world) frame; the normal is the unit direction along
//! which the finger pushes the object (into the object). Its JSON form is what
//! `grasp-opt quality --contacts` reads and `grasp-opt eval --json` writes.
// `!(x > t)` is deliberate: it is also true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use nalgebra::{Point3, Vector3};

/// The default number of friction pyramid edges.
pub const DEFAULT_CONE_EDGES: usize = 8;

/// The most friction pyramid edges a contact may have, wherever they are set (contact sets, grasp
/// files, `--cone-edges`): the pyramid is then within 0.12 % of the cone (1 − cos(π/64)), while
/// the 6-D hull's cost grows steeply with the wrench count (256 edges take about 25 s).
pub const MAX_CONE_EDGES: usize = 64;

/// Checks a number of friction pyramid edges (3 to [`MAX_CONE_EDGES`]).
pub fn check_cone_edges(m: u64) -> std::result::Result<usize, String> {
    match usize::try_from(m) {
        Ok(m) if (3..=MAX_CONE_EDGES).contains(&m) => Ok(m),
        _ => Err(cone_edges_error(m)),
    }
}

/// The one message every place that sets the number of pyramid edges gives for a bad one.
pub fn cone_edges_error(found: impl std::fmt::Display) -> String {
    format!("expected a whole number from 3 to {MAX_CONE_EDGES}, found {found}")
}

/// One point contact with Coulomb friction.
#[derive(Debug, Clone, PartialEq)]
pub struct PointContact {
    /// Contact position in the object frame (m).
    pub position: Point3<f64>,
    /// Unit normal, pointing into the object.
    pub normal: Vector3<f64>,
    /// Static friction coefficient.
    pub mu: f64,
    /// First tangent of the friction pyramid; `None` uses [`crate::quality::wrench::default_tangent`].
    pub tangent: Option<Vector3<f64>>,
}

/// A grasp's contacts plus what the wrench space needs to scale torques.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactSet {
    /// Number of friction pyramid edges per contact.
    pub cone_edges: usize,
    /// Torque origin c (the object's centre of mass).
    pub torque_origin: Point3<f64>,
    /// Torque radius ρ (largest distance from c to an object vertex).
    pub torque_radius: f64,
    /// The point contacts.
    pub contacts: Vec<PointContact>,
}

use crate::model::fields::finite_magnitude;
use crate::model::material::implausible_mu;
use crate::text::sci;
use crate::{Error, Result};
use serde_json::{json, Map, Value};
use std::path::Path;

const TOP_KEYS: [&str; 4] = ["cone_edges", "torque_origin", "torque_radius", "contacts"];
const CONTACT_KEYS: [&str; 4] = ["position", "normal", "mu", "tangent"];

/// The smallest `torque_radius` accepted, as a fraction of the largest contact distance from the
/// torque origin.
pub const MIN_TORQUE_RADIUS_RATIO: f64 = 1e-9;
/// A `torque_radius` above this multiple of the largest contact distance from the torque origin
/// gets a warning: torques divided by it are next to nothing, and ε measures forces alone.
pub const MAX_PLAUSIBLE_TORQUE_RADIUS_RATIO: f64 = 1e3;
/// A `torque_radius` below this fraction of the largest contact distance from the torque origin
/// gets a warning: the torques, divided by it, dwarf the forces, and the wrenches' extent along
/// the forces falls to the hull's and the fast method's tolerances (at 3e-9, ε came out 4.6 %
/// off in a cross-check against Qhull; at 1e-6 every set checked agreed).
pub const MIN_PLAUSIBLE_TORQUE_RADIUS_RATIO: f64 = 1e-6;

/// A torque origin farther from every contact than this multiple of the contacts' extent (their
/// largest distance from their centroid) gets a warning: the torques are then mostly the lever
/// to that far point, and ε measures the grasp about it, not about the object.
pub const FAR_TORQUE_ORIGIN_RATIO: f64 = 10.0;

/// Parses JSON text like `serde_json::from_str::<Value>`, except that an object giving one key
/// twice is an error (serde_json keeps the last, so `"mu": 0.5, "mu": 0` silently measured with
/// μ = 0); the error gives the line and column.
fn parse_without_duplicate_keys(text: &str) -> serde_json::Result<Value> {
    use serde::de::{self, Deserialize, Deserializer, MapAccess, SeqAccess, Visitor};

    /// A JSON value whose objects have distinct keys.
    struct Strict(Value);

    impl<'de> Deserialize<'de> for Strict {
        fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
            d.deserialize_any(StrictVisitor)
        }
    }

    struct StrictVisitor;

    impl<'de> Visitor<'de> for StrictVisitor {
        type Value = Strict;

        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str("a JSON value")
        }
        fn visit_bool<E>(self, b: bool) -> std::result::Result<Strict, E> {
            Ok(Strict(Value::Bool(b)))
        }
        fn visit_i64<E>(self, i: i64) -> std::result::Result<Strict, E> {
            Ok(Strict(Value::from(i)))
        }
        fn visit_u64<E>(self, u: u64) -> std::result::Result<Strict, E> {
            Ok(Strict(Value::from(u)))
        }
        fn visit_f64<E>(self, x: f64) -> std::result::Result<Strict, E> {
            Ok(Strict(Value::from(x)))
        }
        fn visit_str<E>(self, s: &str) -> std::result::Result<Strict, E> {
            Ok(Strict(Value::String(s.to_string())))
        }
        fn visit_unit<E>(self) -> std::result::Result<Strict, E> {
            Ok(Strict(Value::Null))
        }
        fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> std::result::Result<Strict, A::Error> {
            let mut items = Vec::new();
            while let Some(Strict(v)) = seq.next_element()? {
                items.push(v);
            }
            Ok(Strict(Value::Array(items)))
        }
        fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> std::result::Result<Strict, A::Error> {
            let mut object = Map::new();
            while let Some(key) = map.next_key::<String>()? {
                // Checked before the value is read, so the error's position is the key's.
                if object.contains_key(&key) {
                    let key = crate::error::quoted(&key);
                    return Err(de::Error::custom(format!("the key `{key}` is given twice")));
                }
                let Strict(v) = map.next_value()?;
                object.insert(key, v);
            }
            Ok(Strict(Value::Object(object)))
        }
    }

    let mut d = serde_json::Deserializer::from_str(text);
    let Strict(v) = Strict::deserialize(&mut d)?;
    d.end()?;
    Ok(v)
}

fn number(path: &Path, field: &str, v: &Value) -> Result<f64> {
    let x = v
        .as_f64()
        .ok_or_else(|| Error::invalid(path, field, format!("expected a number, found {v}")))?;
    finite_magnitude(x).map_err(|m| Error::invalid(path, field, m))
}

fn vec3(path: &Path, field: &str, v: &Value) -> Result<Vector3<f64>> {
    let a = v.as_array().filter(|a| a.len() == 3).ok_or_else(|| {
        Error::invalid(path, field, format!("expected an array of 3 numbers, found {v}"))
    })?;
    let mut out = Vector3::zeros();
    for (i, x) in a.iter().enumerate() {
        out[i] = number(path, &format!("{field}[{i}]"), x)?;
    }
    Ok(out)
}

/// The largest distance of a contact from the torque origin (0 without contacts), scaled before
/// squaring so that a distance of 1e-200 is not squared to 0.
fn reach(contacts: &[PointContact], torque_origin: &Point3<f64>) -> f64 {
    let distance = |d: Vector3<f64>| {
        let m = d.amax();
        if m > 0.0 {
            m * (d / m).norm()
        } else {
            0.0
        }
    };
    contacts.iter().map(|c| distance(c.position - torque_origin)).fold(0.0, f64::max)
}

/// A JSON key as an error names it: as it is when it is a plain name, else as a JSON string
/// (quotes show its spaces, control characters come escaped), cut as a quoted line is.
fn shown_key(key: &str) -> String {
    let plain = key.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
    if plain && !key.is_empty() && key.len() <= crate::error::QUOTED_CHARS {
        key.to_string()
    } else {
        crate::error::quoted(&Value::from(key).to_string())
    }
}

fn check_keys(path: &Path, prefix: &str, obj: &Map<String, Value>, allowed: &[&str]) -> Result<()> {
    for k in obj.keys() {
        if !allowed.contains(&k.as_str()) {
            return Err(Error::invalid(
                path,
                format!("{prefix}{}", shown_key(k)),
                format!("unknown field (expected one of: {})", allowed.join(", ")),
            ));
        }
    }
    Ok(())
}

impl ContactSet {
    /// Parses a contact set from its JSON text; `path` names the file in errors.
    ///
    /// Format: `{"cone_edges": 8, "torque_origin": [x, y, z], "torque_radius": ρ, "contacts":
    /// [{"position": [x, y, z], "normal": [nx, ny, nz], "mu": μ, "tangent": [tx, ty, tz]}]}`.
    /// Optional, with defaults: `cone_edges` ([`DEFAULT_CONE_EDGES`]), `torque_origin` (the
    /// origin), `torque_radius` (the largest distance from the torque origin to a contact),
    /// `tangent` ([`crate::quality::wrench::default_tangent`]). Normals are normalised; a given
    /// tangent is projected onto the contact plane and normalised. Unknown fields are errors (they are usually typos).
    /// `grasp-opt eval --json` output, which holds the set under `contact_set`, is read too.
    pub fn from_json_str(text: &str, path: &Path) -> Result<ContactSet> {
        let root = parse_without_duplicate_keys(text).map_err(|e| {
            Error::syntax(
                path,
                // serde_json's message ends with the position, which comes first here.
                format!(
                    "invalid JSON at line {}, column {}: {}",
                    e.line(),
                    e.column(),
                    e.to_string().trim_end_matches(&format!(
                        " at line {} column {}",
                        e.line(),
                        e.column()
                    ))
                ),
            )
        })?;
        // `eval --json` output: a `contact_set` among keys no contact set has (a contact set
        // with a stray `contact_set` key is told that key is unknown).
        let wrapped = root.as_object().is_some_and(|o| {
            o.contains_key("contact_set")
                && o.keys().any(|k| !TOP_KEYS.contains(&k.as_str()) && k != "contact_set")
        });
        match root.get("contact_set") {
            Some(set) if wrapped => {
                Self::from_value(set, path).map_err(|e| e.within("contact_set"))
            }
            _ => Self::from_value(&root, path),
        }
    }

    /// The contact set of the JSON value `root` (the format of [`ContactSet::from_json_str`]).
    fn from_value(root: &Value, path: &Path) -> Result<ContactSet> {
        let obj = root
            .as_object()
            .ok_or_else(|| Error::invalid(path, "(top level)", "expected a JSON object"))?;
        check_keys(path, "", obj, &TOP_KEYS)?;
        let cone_edges = match obj.get("cone_edges") {
            None => DEFAULT_CONE_EDGES,
            Some(v) => {
                // 8.0 is 8: some JSON writers give every number a fraction.
                let whole = v.as_f64().filter(|f| f.fract() == 0.0 && (0.0..1e9).contains(f));
                let m = v
                    .as_u64()
                    .or(whole.map(|f| f as u64))
                    .ok_or_else(|| Error::invalid(path, "cone_edges", cone_edges_error(v)))?;
                check_cone_edges(m).map_err(|e| Error::invalid(path, "cone_edges", e))?
            }
        };
        let torque_origin = match obj.get("torque_origin") {
            None => Point3::origin(),
            Some(v) => Point3::from(vec3(path, "torque_origin", v)?),
        };
        let list = obj
            .get("contacts")
            .ok_or_else(|| {
                Error::invalid(path, "contacts", "missing (a list of contacts is required)")
            })?
            .as_array()
            .ok_or_else(|| Error::invalid(path, "contacts", "expected an array of contacts"))?;
        let mut contacts = Vec::with_capacity(list.len());
        for (i, c) in list.iter().enumerate() {
            let field = |name: &str| format!("contacts[{i}].{name}");
            let co = c.as_object().ok_or_else(|| {
                Error::invalid(path, format!("contacts[{i}]"), "expected an object")
            })?;
            check_keys(path, &format!("contacts[{i}]."), co, &CONTACT_KEYS)?;
            let get = |name: &str| {
                co.get(name).ok_or_else(|| Error::invalid(path, field(name), "missing"))
            };
            let position = Point3::from(vec3(path, &field("position"), get("position")?)?);
            let normal = vec3(path, &field("normal"), get("normal")?)?;
            let len = normal.norm();
            if !(len > 1e-12) {
                return Err(Error::invalid(
                    path,
                    field("normal"),
                    format!(
                        "is too short to give a direction: its length is at most 1e-12 (its \
                         largest component is {})",
                        sci(normal[normal.iamax()])
                    ),
                ));
            }
            // A unit vector as written is kept bit for bit, so `eval --json`'s set gives
            // `eval`'s own wrenches (renormalised, their last bits changed, and so did the
            // triangulation of the hull's coplanar facets: 4529 facets for 4672 on grasp 2).
            let normal =
                if (len - 1.0).abs() <= 4.0 * f64::EPSILON { normal } else { normal / len };
            let mu = number(path, &field("mu"), get("mu")?)?;
            if let Some(problem) = crate::model::material::mu_problem(mu) {
                return Err(Error::invalid(path, field("mu"), problem));
            }
            let tangent = match co.get("tangent") {
                None | Some(Value::Null) => None,
                Some(v) => {
                    let given = vec3(path, &field("tangent"), v)?;
                    let t = crate::quality::plane_tangent(&given, &normal).ok_or_else(|| {
                        Error::invalid(
                            path,
                            field("tangent"),
                            "has zero length or is parallel to the normal",
                        )
                    })?;
                    Some(t)
                }
            };
            contacts.push(PointContact { position, normal, mu, tangent });
        }
        let reach = reach(&contacts, &torque_origin);
        let torque_radius = match obj.get("torque_radius") {
            Some(v) => {
                let r = number(path, "torque_radius", v)?;
                if !(r > 0.0) {
                    return Err(Error::invalid(
                        path,
                        "torque_radius",
                        format!("must be > 0, found {}", crate::error::shown(r)),
                    ));
                }
                // Torques are divided by ρ: a far smaller ρ than the contacts' reach makes them
                // overflow (a wrench of 1e300 squared is infinite).
                if r < MIN_TORQUE_RADIUS_RATIO * reach {
                    return Err(Error::invalid(
                        path,
                        "torque_radius",
                        format!(
                            "{} is below {MIN_TORQUE_RADIUS_RATIO:e} of the largest contact \
                             distance from the torque origin ({}); expected a length of the \
                             object's size",
                            crate::error::shown(r),
                            crate::error::shown(reach)
                        ),
                    ));
                }
                r
            }
            // No contact, no torque to scale (the set is not force closure: "no contacts").
            None if contacts.is_empty() => 1.0,
            None => {
                let r = reach;
                if !(r > 0.0) {
                    return Err(Error::invalid(
                        path,
                        "torque_radius",
                        "defaults to the largest contact distance from the torque origin, which is 0: give it",
                    ));
                }
                r
            }
        };
        Ok(ContactSet { cone_edges, torque_origin, torque_radius, contacts })
    }

    /// Warnings for the user about the set as read from `path`, with the file and the field:
    /// each contact whose μ is above
    /// [`MAX_PLAUSIBLE_MU`](crate::model::material::MAX_PLAUSIBLE_MU), and a torque radius above
    /// [`MAX_PLAUSIBLE_TORQUE_RADIUS_RATIO`] times the contacts' reach or below
    /// [`MIN_PLAUSIBLE_TORQUE_RADIUS_RATIO`] of it, and a torque origin farther from every
    /// contact than [`FAR_TORQUE_ORIGIN_RATIO`] times their extent. The set is measured as it is.
    pub fn warnings(&self, path: &Path) -> Vec<String> {
        let mut out: Vec<String> = self
            .contacts
            .iter()
            .enumerate()
            .filter_map(|(i, c)| implausible_mu(path, &format!("contacts[{i}].mu"), c.mu))
            .collect();
        let origin_reach = reach(&self.contacts, &self.torque_origin);
        if origin_reach > 0.0
            && self.torque_radius > MAX_PLAUSIBLE_TORQUE_RADIUS_RATIO * origin_reach
        {
            let message = format!(
                "{} is over {MAX_PLAUSIBLE_TORQUE_RADIUS_RATIO} times the largest contact \
                 distance from the torque origin ({}): the torques, divided by it, are next to \
                 nothing and ε measures the forces alone; expected a length of the object's \
                 size; computing with it anyway",
                crate::error::shown(self.torque_radius),
                crate::error::shown(origin_reach)
            );
            out.push(Error::invalid(path, "torque_radius", message).to_string());
        }
        if self.torque_radius < MIN_PLAUSIBLE_TORQUE_RADIUS_RATIO * origin_reach {
            let message = format!(
                "{} is under {MIN_PLAUSIBLE_TORQUE_RADIUS_RATIO:e} of the largest contact distance \
                 from the torque origin ({}): the torques, divided by it, dwarf the forces, which \
                 fall to the quality's tolerances, so ε and v may lose digits; expected a length \
                 of the object's size; computing with it anyway",
                crate::error::shown(self.torque_radius),
                crate::error::shown(origin_reach)
            );
            out.push(Error::invalid(path, "torque_radius", message).to_string());
        }
        let n = self.contacts.len() as f64;
        let centroid =
            Point3::from(self.contacts.iter().map(|c| c.position.coords).sum::<Vector3<f64>>() / n);
        let extent = reach(&self.contacts, &centroid);
        let nearest = self
            .contacts
            .iter()
            .map(|c| (c.position - self.torque_origin).norm())
            .fold(f64::INFINITY, f64::min);
        if extent > 0.0 && nearest > FAR_TORQUE_ORIGIN_RATIO * extent {
            let message = format!(
                "is {} from the nearest contact, over {FAR_TORQUE_ORIGIN_RATIO} times the \
                 contacts' extent ({}, their largest distance from their centroid): the torques \
                 are then mostly the lever to that far point, and ε measures the grasp about it; \
                 expected a point in the object, usually its centre of mass; computing with it \
                 anyway",
                crate::text::sci(nearest),
                crate::text::sci(extent)
            );
            out.push(Error::invalid(path, "torque_origin", message).to_string());
        }
        out
    }

    /// Reads a contact set from a JSON file (see [`ContactSet::from_json_str`]).
    pub fn load(path: &Path) -> Result<ContactSet> {
        let text = crate::error::read_text(path)?;
        Self::from_json_str(&text, path)
    }

    /// The JSON form [`ContactSet::from_json_str`] reads, with every optional field written out
    /// (a contact without a tangent gets the default recipe's tangent, which gives the same
    /// wrenches).
    pub fn to_json(&self) -> Value {
        let v3 = |v: &Vector3<f64>| json!([v.x, v.y, v.z]);
        let contacts: Vec<Value> = self
            .contacts
            .iter()
            .map(|c| {
                let mut o = Map::new();
                o.insert("position".into(), v3(&c.position.coords));
                o.insert("normal".into(), v3(&c.normal));
                o.insert("mu".into(), json!(c.mu));
                let t = c.tangent.unwrap_or_else(|| crate::quality::default_tangent(&c.normal));
                o.insert("tangent".into(), v3(&t));
                Value::Object(o)
            })
            .collect();
        json!({
            "cone_edges": self.cone_edges,
            "torque_origin": v3(&self.torque_origin.coords),
            "torque_radius": self.torque_radius,
            "contacts": contacts,
        })
    }
}
