//! Grasp and start files (`starts/*.toml`): a hand, an object, a wrist pose, the non-closing DOF
//! values, and the contact and optimiser settings. `grasp-opt eval` reads the grasp part;
//! `grasp-opt --start` reads all of it.
//!
//! ```toml
//! hand = "../hands/barrett.toml"      # relative to this file
//! object = "../objects/phone.toml"
//! length_unit = "mm"                  # of the wrist translation and `_mm`-less lengths (default m)
//! # materials = "my-friction.toml"    # optional friction-table override
//!
//! [wrist]                             # the palm pose in the object frame
//! translation = [0, 0, 80]
//! rotate_deg = [[180, 0, 0]]          # or rpy_deg = [r, p, y]
//!
//! [dofs]                              # non-closing DOFs: NAME_deg, NAME_mm, or NAME (rad; length_unit)
//! spread_deg = 0
//!
//! [contact]
//! threshold_mm = 0.1                  # contact when the separation is at most this
//! cone_edges = 8
//! merge_mm = 1.0
//!
//! [optimise]                          # read only by --start
//! method = "nelder-mead"              # or "cma-es"
//! objective = "epsilon"               # or "volume"
//! variables = ["x", "y", "z", "rx", "ry", "rz", "spread"]
//! step_mm = 5.0                       # initial step of x, y, z and of prismatic DOFs
//! step_deg = 5.0                      # initial step of rx, ry, rz and of revolute DOFs
//! max_evaluations = 400
//! tolerance = 1e-5
//! seed = 1
//! ```

use super::fields::{self, Tab};
use super::geometry::read_pose;
use super::{Hand, JointKind, MaterialTable, Object};
use crate::contact::analyse::DEFAULT_MERGE_DISTANCE;
use crate::contact::locate::{Configuration, DEFAULT_THRESHOLD};
use crate::contact_set::{check_cone_edges, cone_edges_error, DEFAULT_CONE_EDGES};
use crate::optimise::Method;
use crate::text::trimmed;
use crate::{Error, Result};
use std::path::{Path, PathBuf};

/// The wrist pose coordinates the optimiser and the grid can vary: the palm-frame translation
/// (m) and rotation vector (rad).
pub const POSE_COORDINATES: [&str; 6] = ["x", "y", "z", "rx", "ry", "rz"];

/// The farthest (m) a local search's first step, a grid's half-width or `compare`'s stand-off
/// may reach: a hand's neighbourhood.
pub const MAX_LOCAL_REACH: f64 = 10.0;

/// The smallest grid step (m or rad): finer steps than a nanometre give points that the
/// locator's stops (about 1e-7 m) and the output cannot tell apart.
pub const MIN_GRID_STEP: f64 = 1e-9;

/// The largest half-width of a grid (`grasp-opt grid`) along a translation (m) and along a
/// rotation (rad, one full turn): a hand's neighbourhood, not a continent.
pub const MAX_GRID_RANGE: (f64, f64) = (MAX_LOCAL_REACH, std::f64::consts::TAU);

/// The largest evaluation budget (`max_evaluations`, `--max-evaluations`): a local search
/// needs hundreds, and ten million takes about an hour at 0.3 ms an evaluation, so a larger
/// one is a slip (a run of 2⁶⁴ − 1 with tolerance 0 went on silently).
pub const MAX_EVALUATIONS: u64 = 10_000_000;

/// The message of an evaluation budget above [`MAX_EVALUATIONS`] or below 1.
pub fn evaluation_budget_error(found: impl std::fmt::Display) -> String {
    format!("expected a whole number from 1 to {MAX_EVALUATIONS}, found {found}")
}

/// `tab`'s whole number `key`, at least `min`, where any error of it is `message` of the value
/// found, so a fraction is told the whole range (not `whole_opt`'s "a whole number ≥ 0").
fn whole_or(tab: &Tab, key: &str, min: u64, message: fn(String) -> String) -> Result<Option<u64>> {
    tab.whole_opt(key, min).map_err(|_| {
        let found = tab.t.get(key).map_or(String::new(), |v| v.to_string());
        tab.err(key, message(found))
    })
}

/// What the optimiser maximises.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ObjectiveKind {
    /// The Ferrari–Canny ε (the signed distance before force closure).
    #[default]
    Epsilon,
    /// The hull volume v (the signed distance before force closure).
    Volume,
}

/// The optimiser settings of a start file.
#[derive(Debug, Clone, PartialEq)]
pub struct OptimiseSection {
    /// Nelder–Mead or CMA-ES.
    pub method: Method,
    /// ε or v.
    pub objective: ObjectiveKind,
    /// The variables: `x`, `y`, `z` (palm-frame translation), `rx`, `ry`, `rz` (palm-frame
    /// rotation vector), and DOF names.
    pub variables: Vec<String>,
    /// Initial step of the translations (m).
    pub step_length: f64,
    /// Initial step of the rotations and revolute DOFs (rad).
    pub step_angle: f64,
    /// Evaluation budget.
    pub max_evaluations: usize,
    /// Stopping tolerance (see `optimise::Settings`).
    pub tolerance: f64,
    /// Random seed.
    pub seed: u64,
}

impl Default for OptimiseSection {
    fn default() -> Self {
        OptimiseSection {
            method: Method::NelderMead,
            objective: ObjectiveKind::Epsilon,
            variables: POSE_COORDINATES.map(String::from).to_vec(),
            step_length: 0.005,
            step_angle: 5f64.to_radians(),
            max_evaluations: 400,
            tolerance: 1e-5,
            seed: 1,
        }
    }
}

/// The smallest first step of the optimiser a start file may set (in mm for `step_mm`, in
/// degrees for `step_deg`).
pub const MIN_STEP: f64 = 1e-6;

/// The largest contact threshold a grasp file may set (mm).
pub const MAX_THRESHOLD_MM: f64 = 10.0;

/// The largest contact merge distance a grasp file may set (mm).
pub const MAX_MERGE_MM: f64 = 100.0;

/// A loaded grasp or start file, with its hand and object.
#[derive(Debug)]
pub struct GraspFile {
    /// The file.
    pub path: PathBuf,
    /// The hand.
    pub hand: Hand,
    /// The object.
    pub object: Object,
    /// The friction table in force.
    pub materials: MaterialTable,
    /// Wrist pose and DOF values (closing DOFs at their defaults; the locator sets them).
    pub config: Configuration,
    /// Contact threshold (m).
    pub threshold: f64,
    /// Friction pyramid edges.
    pub cone_edges: usize,
    /// Merge distance of contact points (m).
    pub merge_distance: f64,
    /// The optimiser settings (defaults when the file has no `[optimise]`).
    pub optimise: OptimiseSection,
}

/// Why `materials` cannot give a friction coefficient for every link of `hand` on `object` (the
/// first link–object material pair it lacks), or `None` when it can.
pub fn missing_friction_pair(
    materials: &MaterialTable,
    hand: &Hand,
    object: &Object,
) -> Option<String> {
    let (table, add_to) = match materials.source() {
        Some(file) => (
            format!("the friction table (the built-in one with {})", file.display()),
            file.display().to_string(),
        ),
        None => (
            "the built-in friction table".to_string(),
            "a materials file (`materials` in a start or grasp file, --materials for compare)"
                .to_string(),
        ),
    };
    let link = hand
        .links()
        .map(|(_, _, link)| link)
        .find(|link| materials.mu(&link.material, &object.material).is_none())?;
    Some(format!(
        "{table} has no μ for `{}` (link `{}` of {}) on `{}` ({}); add a [[pair]] for them to \
         {add_to}",
        link.material,
        link.name,
        hand.path.display(),
        object.material,
        object.path.display()
    ))
}

/// A seed wrist farther than this (m) from the object's centre of mass gets a warning: no hand
/// reaches that far, so it is most likely a translation in mm without `length_unit = "mm"`.
pub const FAR_WRIST: f64 = 10.0;

impl GraspFile {
    /// The warning for a wrist farther than [`FAR_WRIST`] from the object's centre of mass
    /// (nothing can touch, and the search would start from a pose it cannot leave), or `None`.
    pub fn far_wrist_warning(&self) -> Option<String> {
        let d = (self.config.wrist.translation.vector - self.object.center_of_mass.coords).norm();
        (d > FAR_WRIST).then(|| {
            format!(
                "wrist.translation: the wrist is {} m from the object's centre of mass, farther \
                 than a hand reaches (is `length_unit` right?)",
                crate::text::sci(d)
            )
        })
    }

    /// Loads a grasp or start file and the hand and object it names.
    pub fn load(path: &Path) -> Result<GraspFile> {
        let root = fields::parse_file(path)?;
        let tab = Tab { t: &root, at: "", path };
        tab.check_file_keys(
            &["hand", "object", "materials", "length_unit", "wrist", "dofs", "contact", "optimise"],
            "a grasp or start file",
        )?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let materials = match tab.str_opt("materials")? {
            Some(m) => {
                MaterialTable::load(&dir.join(m)).map_err(|e| e.referred_from(path, "materials"))?
            }
            None => MaterialTable::builtin(),
        };
        let hand = Hand::load_with(&dir.join(tab.str_req("hand")?), &materials)
            .map_err(|e| e.referred_from(path, "hand"))?;
        let object = Object::load_with(&dir.join(tab.str_req("object")?), &materials)
            .map_err(|e| e.referred_from(path, "object"))?;
        if let Some(missing) = missing_friction_pair(&materials, &hand, &object) {
            let key = if tab.has("materials") { "materials" } else { "hand" };
            return Err(tab.err(key, missing));
        }
        let (unit_name, scale) = tab.length_unit()?;
        let wrist =
            match tab.table_opt("wrist")? {
                Some(t) => {
                    let w = Tab { t, at: "wrist", path };
                    w.check_keys(super::geometry::POSE_KEYS)?;
                    read_pose(&w, scale)?
                }
                None => return Err(tab.err(
                    "wrist",
                    "missing; expected the palm's pose in the object frame (a `[wrist]` table; \
                     an empty one is the identity pose)",
                )),
            };
        let dofs = match tab.table_opt("dofs")? {
            Some(t) => read_dofs(&Tab { t, at: "dofs", path }, &hand, unit_name, scale)?,
            None => hand.default_dofs(),
        };
        let (threshold, cone_edges, merge_distance) = match tab.table_opt("contact")? {
            Some(t) => read_contact(&Tab { t, at: "contact", path })?,
            None => (DEFAULT_THRESHOLD, DEFAULT_CONE_EDGES, DEFAULT_MERGE_DISTANCE),
        };
        let optimise = match tab.table_opt("optimise")? {
            Some(t) => read_optimise(&Tab { t, at: "optimise", path }, &hand)?,
            None => OptimiseSection::default(),
        };
        Ok(GraspFile {
            path: path.to_path_buf(),
            hand,
            object,
            materials,
            config: Configuration { wrist, dofs },
            threshold,
            cone_edges,
            merge_distance,
            optimise,
        })
    }
}

/// Reads a grasp file's `[dofs]` table `d`: each key a non-closing DOF of `hand`, set once, by
/// its name (radians, or the file's `length_unit`, `unit_name` of `scale` m) or with a `_deg` or
/// `_mm` suffix, within the DOF's range. The hand's defaults for the DOFs it does not set.
fn read_dofs(d: &Tab, hand: &Hand, unit_name: &str, scale: f64) -> Result<Vec<f64>> {
    let mut dofs = hand.default_dofs();
    let closing = hand.closing_dofs();
    let mut given: Vec<(usize, &str)> = Vec::new();
    for key in d.t.keys() {
        let (name, unit) = split_unit(key);
        let index = hand.dof_index(name).ok_or_else(|| {
            let names: Vec<&str> = hand.dofs.iter().map(|d| d.name.as_str()).collect();
            d.err(key, format!("no DOF `{name}` in the hand; its DOFs are: {}", names.join(", ")))
        })?;
        if closing.contains(&index) {
            return Err(d.err(
                key,
                format!("`{name}` is a closing DOF: the contact locator finds its value, so a grasp file does not set it"),
            ));
        }
        if let Some((_, first)) = given.iter().find(|(i, _)| *i == index) {
            return Err(d.err(
                key,
                format!("DOF `{name}` is set twice, by `{first}` and `{key}`; give it once"),
            ));
        }
        given.push((index, key));
        let raw = d.num_req(key)?;
        // What one unit of the value is in SI, its symbol, and a hint for a plain value.
        let (per_unit, symbol, hint) = match (unit, hand.dof_kind(index)) {
            (Unit::Degrees, JointKind::Revolute) => (1f64.to_radians(), "°".to_string(), None),
            (Unit::Millimetres, JointKind::Prismatic) => (1e-3, " mm".to_string(), None),
            (Unit::Plain, JointKind::Revolute) => (
                1.0,
                " rad".to_string(),
                Some(format!("a plain value is in radians; `{name}_deg` gives degrees")),
            ),
            (Unit::Plain, JointKind::Prismatic) => (
                scale,
                format!(" {unit_name}"),
                Some(format!(
                    "a plain value is in the file's length_unit ({unit_name}); \
                     `{name}_mm` gives millimetres"
                )),
            ),
            _ => return Err(d.err(key, "this unit suffix does not fit the DOF's kind (`_deg` for revolute, `_mm` for prismatic)")),
        };
        let value = raw * per_unit;
        let dof = &hand.dofs[index];
        if value < dof.min - 1e-12 || value > dof.max + 1e-12 {
            let hint = hint.map(|h| format!(" ({h})")).unwrap_or_default();
            return Err(d.err(
                key,
                format!(
                    "{raw}{symbol} is outside the DOF's range [{}, {}]{symbol}{hint}",
                    trimmed(dof.min / per_unit, 6),
                    trimmed(dof.max / per_unit, 6)
                ),
            ));
        }
        dofs[index] = value;
    }
    Ok(dofs)
}

/// Reads a grasp file's `[contact]` table `c`: the contact threshold and merge distance (mm in
/// the file, m returned) and the pyramids' edge count, each defaulted when not given.
fn read_contact(c: &Tab) -> Result<(f64, usize, f64)> {
    let (mut threshold, mut cone_edges, mut merge_distance) =
        (DEFAULT_THRESHOLD, DEFAULT_CONE_EDGES, DEFAULT_MERGE_DISTANCE);
    c.check_keys(&["threshold_mm", "cone_edges", "merge_mm"])?;
    let at_most = |key: &str, v: f64, max: f64, what: &str| {
        if v > max {
            Err(c.err(key, format!("expected at most {max} mm ({what}), found {v}")))
        } else {
            Ok(v * 1e-3)
        }
    };
    if let Some(v) = c.num_opt("threshold_mm")? {
        let what = "a link that far from the object would count as touching it";
        threshold =
            at_most("threshold_mm", positive(c, "threshold_mm", v)?, MAX_THRESHOLD_MM, what)?;
    }
    if let Some(v) = c.num_opt("merge_mm")? {
        let what = "contacts that far apart would merge into one";
        merge_distance = at_most("merge_mm", positive(c, "merge_mm", v)?, MAX_MERGE_MM, what)?;
    }
    if let Some(v) = whole_or(c, "cone_edges", 0, cone_edges_error)? {
        cone_edges = check_cone_edges(v).map_err(|e| c.err("cone_edges", e))?;
    }
    Ok((threshold, cone_edges, merge_distance))
}

/// The unit a `[dofs]` key's suffix names.
#[derive(Clone, Copy)]
enum Unit {
    /// `NAME_deg`.
    Degrees,
    /// `NAME_mm`.
    Millimetres,
    /// `NAME`: radians for a revolute DOF, the file's `length_unit` for a prismatic one.
    Plain,
}

fn split_unit(key: &str) -> (&str, Unit) {
    if let Some(name) = key.strip_suffix("_deg") {
        (name, Unit::Degrees)
    } else if let Some(name) = key.strip_suffix("_mm") {
        (name, Unit::Millimetres)
    } else {
        (key, Unit::Plain)
    }
}

fn positive(tab: &Tab, key: &str, v: f64) -> Result<f64> {
    if v > 0.0 {
        Ok(v)
    } else {
        Err(tab.err(key, format!("expected a positive number, found {v}")))
    }
}

fn read_optimise(o: &Tab, hand: &Hand) -> Result<OptimiseSection> {
    o.check_keys(&[
        "method",
        "objective",
        "variables",
        "step_mm",
        "step_deg",
        "max_evaluations",
        "tolerance",
        "seed",
    ])?;
    let mut s = OptimiseSection::default();
    if let Some(m) = o.str_opt("method")? {
        s.method = m.parse().map_err(|_| {
            o.err("method", format!("unknown method `{m}`; expected \"nelder-mead\" or \"cma-es\""))
        })?;
    }
    if let Some(m) = o.str_opt("objective")? {
        s.objective = match m {
            "epsilon" => ObjectiveKind::Epsilon,
            "volume" => ObjectiveKind::Volume,
            _ => {
                return Err(o.err(
                    "objective",
                    format!("unknown objective `{m}`; expected \"epsilon\" or \"volume\""),
                ))
            }
        };
    }
    if let Some(v) = o.t.get("variables") {
        let field = o.field("variables");
        let list = v
            .as_array()
            .ok_or_else(|| Error::invalid(o.path, &field, "expected a list of names"))?;
        s.variables = Vec::new();
        for (i, item) in list.iter().enumerate() {
            let name = item.as_str().ok_or_else(|| {
                Error::invalid(o.path, format!("{field}[{i}]"), "expected a string")
            })?;
            let pose = POSE_COORDINATES.contains(&name);
            let closing = hand.closing_dofs().iter().any(|&d| hand.dofs[d].name == name);
            if closing {
                return Err(Error::invalid(
                    o.path,
                    format!("{field}[{i}]"),
                    format!("`{name}` is a closing DOF: the contact locator finds its value, so it is not a variable"),
                ));
            }
            if !pose && hand.dof_index(name).is_none() {
                return Err(Error::invalid(
                    o.path,
                    format!("{field}[{i}]"),
                    format!("`{name}` is neither a pose coordinate (x, y, z, rx, ry, rz) nor a non-closing DOF of the hand"),
                ));
            }
            if s.variables.iter().any(|v| v == name) {
                return Err(Error::invalid(
                    o.path,
                    format!("{field}[{i}]"),
                    format!("`{name}` is listed twice"),
                ));
            }
            s.variables.push(name.to_string());
        }
        if s.variables.is_empty() {
            return Err(Error::invalid(
                o.path,
                &field,
                "expected at least one variable (x, y, z, rx, ry, rz or a non-closing DOF)",
            ));
        }
    }
    // A local search's first steps: within a hand's neighbourhood and one turn, and at least a
    // nanometre or a microdegree (below that the first simplex's costs are all alike).
    let at_most = |key: &str, v: f64, max: f64, unit: &str| {
        if v > max {
            Err(o.err(
                key,
                format!("expected at most {max} {unit} (a local search's first step), found {v}"),
            ))
        } else if v < MIN_STEP {
            Err(o.err(
                key,
                format!(
                    "expected at least {MIN_STEP:e} {unit} (a smaller first step moves nothing \
                     the locator can tell), found {}",
                    crate::error::shown(v)
                ),
            ))
        } else {
            Ok(v)
        }
    };
    if let Some(v) = o.num_opt("step_mm")? {
        let max = MAX_LOCAL_REACH * 1e3;
        s.step_length = at_most("step_mm", positive(o, "step_mm", v)?, max, "mm")? * 1e-3;
    }
    if let Some(v) = o.num_opt("step_deg")? {
        s.step_angle =
            at_most("step_deg", positive(o, "step_deg", v)?, 360.0, "degrees")?.to_radians();
    }
    if let Some(v) = whole_or(o, "max_evaluations", 1, evaluation_budget_error)? {
        if v > MAX_EVALUATIONS {
            return Err(o.err("max_evaluations", evaluation_budget_error(v)));
        }
        s.max_evaluations = v as usize;
    }
    if let Some(v) = o.num_opt("tolerance")? {
        if v < 0.0 {
            return Err(
                o.err("tolerance", format!("expected 0 (the budget only) or more, found {v}"))
            );
        }
        s.tolerance = v;
    }
    if let Some(v) = o.whole_opt("seed", 0)? {
        s.seed = v;
    }
    Ok(s)
}
