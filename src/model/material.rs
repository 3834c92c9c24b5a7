//! Materials and their static friction coefficients.
//!
//! The built-in table ([`BUILTIN_FRICTION`]) is docs/REFERENCE.md's table; it is defined here and
//! nowhere else. A user TOML file can add materials and override pairs:
//!
//! ```toml
//! # materials.toml: each [[pair]] sets μ for two materials (symmetric)
//! [[pair]]
//! a = "rubber"
//! b = "ice"
//! mu = 0.05
//! ```
//!
//! `frictionless` is special: μ = 0 against every material.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::fields::{self, Tab};
use crate::{Error, Result};

/// The name of the material that has μ = 0 against everything.
pub const FRICTIONLESS: &str = "frictionless";

/// The built-in static friction coefficients (docs/REFERENCE.md), each unordered pair once.
pub const BUILTIN_FRICTION: &[(&str, &str, f64)] = &[
    ("glass", "glass", 0.2),
    ("glass", "metal", 0.2),
    ("glass", "plastic", 0.2),
    ("glass", "wood", 0.3),
    ("glass", "rubber", 1.0),
    ("glass", "stone", 0.3),
    ("metal", "metal", 0.2),
    ("metal", "plastic", 0.2),
    ("metal", "wood", 0.3),
    ("metal", "rubber", 1.0),
    ("metal", "stone", 0.4),
    ("plastic", "plastic", 0.3),
    ("plastic", "wood", 0.4),
    ("plastic", "rubber", 1.0),
    ("plastic", "stone", 0.4),
    ("wood", "wood", 0.4),
    ("wood", "rubber", 1.0),
    ("wood", "stone", 0.6),
    ("rubber", "rubber", 2.0),
    ("rubber", "stone", 1.5),
    ("stone", "stone", 0.7),
];

/// A friction coefficient above this is far outside the physical range (the built-in table's
/// largest is 2): a file that gives one loads with a warning, and the computation uses it as is.
pub const MAX_PLAUSIBLE_MU: f64 = 10.0;

/// The largest friction coefficient accepted. Above it a pyramid's edges are more than a million
/// times its normal force, and the hull of such wrenches loses its precision (μ = 1e9 made the
/// hull fail as flat while 1e8 gave force closure); μ = 1e6 already stands for a grasp that
/// cannot slip.
pub const MAX_MU: f64 = 1e6;

/// Why `mu` is no friction coefficient (below 0, or above [`MAX_MU`]); `None` when it is one.
pub fn mu_problem(mu: f64) -> Option<String> {
    (!(0.0..=MAX_MU).contains(&mu)).then(|| {
        format!(
            "expected a friction coefficient from 0 to {MAX_MU:e}, found {}",
            crate::error::shown(mu)
        )
    })
}

/// The warning for μ = `mu` given at `field` of `path` (naming both, as an error would), when it
/// is above [`MAX_PLAUSIBLE_MU`]; `None` otherwise.
pub fn implausible_mu(path: &Path, field: &str, mu: f64) -> Option<String> {
    (mu > MAX_PLAUSIBLE_MU).then(|| {
        let message = format!(
            "μ = {} is far outside the physical range (above {MAX_PLAUSIBLE_MU}); computing with it anyway",
            crate::error::shown(mu)
        );
        Error::invalid(path, field, message).to_string()
    })
}

/// The number of single-character insertions, deletions and substitutions that turn `a` into
/// `b` (Levenshtein), for telling a misspelt material name.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut diagonal = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let above = row[j + 1];
            row[j + 1] = (diagonal + usize::from(ca != *cb)).min(above + 1).min(row[j] + 1);
            diagonal = above;
        }
    }
    row[b.len()]
}

/// The materials of `hands`' links and of `object`, sorted, each once.
pub fn used_materials<'a>(
    hands: impl IntoIterator<Item = &'a super::Hand>,
    object: &super::Object,
) -> Vec<String> {
    let mut names: Vec<String> = hands
        .into_iter()
        .flat_map(|h| h.links().map(|(_, _, link)| link.material.clone()))
        .chain([object.material.clone()])
        .collect();
    names.sort();
    names.dedup();
    names
}

/// A symmetric table of friction coefficients between named materials.
#[derive(Debug, Clone, PartialEq)]
pub struct MaterialTable {
    /// μ for each unordered pair, keyed with the smaller name first.
    pairs: BTreeMap<(String, String), f64>,
    /// Warnings from the override file (μ above [`MAX_PLAUSIBLE_MU`]).
    warnings: Vec<String>,
    /// The override file the table was merged from, if any.
    source: Option<PathBuf>,
    /// The override file's pairs, as written: each one's field (`pair[0]`) and its two names.
    overrides: Vec<(String, String, String)>,
}

fn key(a: &str, b: &str) -> (String, String) {
    if a <= b {
        (a.to_string(), b.to_string())
    } else {
        (b.to_string(), a.to_string())
    }
}

impl MaterialTable {
    /// The built-in table of docs/REFERENCE.md (plus `frictionless`).
    pub fn builtin() -> MaterialTable {
        let mut t = MaterialTable {
            pairs: BTreeMap::new(),
            warnings: Vec::new(),
            source: None,
            overrides: Vec::new(),
        };
        for &(a, b, mu) in BUILTIN_FRICTION {
            t.set(a, b, mu);
        }
        t
    }

    /// Sets μ for the pair (a, b) (and (b, a)).
    pub fn set(&mut self, a: &str, b: &str, mu: f64) {
        self.pairs.insert(key(a, b), mu);
    }

    /// Reads a user override file (`[[pair]]` entries with `a`, `b`, `mu`) and merges it over the
    /// built-in table.
    pub fn load(path: &Path) -> Result<MaterialTable> {
        let root = fields::parse_file(path)?;
        let tab = Tab { t: &root, at: "", path };
        tab.check_file_keys(&["pair"], "a materials file")?;
        let mut table = MaterialTable::builtin();
        table.source = Some(path.to_path_buf());
        for p in tab.tables("pair")? {
            let p = p.tab();
            p.check_keys(&["a", "b", "mu"])?;
            let a = p.name_req("a")?;
            let b = p.name_req("b")?;
            for (k, name) in [("a", a), ("b", b)] {
                if name == FRICTIONLESS {
                    return Err(
                        p.err(k, "`frictionless` has μ = 0 against everything and cannot be set")
                    );
                }
            }
            let mu = p.num_req("mu")?;
            if let Some(problem) = mu_problem(mu) {
                return Err(p.err("mu", problem));
            }
            if table.overrides.iter().any(|(_, x, y)| key(x, y) == key(a, b)) {
                return Err(Error::invalid(
                    p.path,
                    p.at,
                    format!(
                        "the pair ({a}, {b}) is already set by an earlier [[pair]]; set it once"
                    ),
                ));
            }
            table.overrides.push((p.at.to_string(), a.to_string(), b.to_string()));
            table.warnings.extend(implausible_mu(p.path, &p.field("mu"), mu));
            table.set(a, b, mu);
        }
        Ok(table)
    }

    /// Warnings for the user from the override file: each pair whose μ is above
    /// [`MAX_PLAUSIBLE_MU`], with the file and the field (none for the built-in table).
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// The override file the table was merged from (`None` for the built-in table).
    pub fn source(&self) -> Option<&Path> {
        self.source.as_deref()
    }

    /// A warning for each pair of the override file that names a material that is neither built
    /// in nor one of `used` (the materials of the links and objects at hand, from
    /// [`used_materials`]) but is close to one of those (the same but for case, or one or two
    /// letters apart): most likely a misspelling, which makes the pair change nothing. A new
    /// material (`ice`) or a known pair this grasp does not use is fine: one friction file may
    /// serve several hands and objects.
    pub fn unused_overrides(&self, used: &[String]) -> Vec<String> {
        let Some(path) = &self.source else { return Vec::new() };
        let mut known = MaterialTable::builtin().names();
        known.extend(used.iter().cloned());
        self.overrides
            .iter()
            .filter_map(|(field, a, b)| {
                let (name, meant) = [a, b].into_iter().find_map(|m| {
                    (!known.contains(m)).then(|| close_name(&known, m).map(|k| (m, k)))?
                })?;
                let message = format!(
                    "`{name}` is not a material here; {} The pair ({a}, {b}) changes nothing",
                    did_you_mean(name, meant)
                );
                Some(Error::invalid(path, field.as_str(), message).to_string())
            })
            .collect()
    }

    /// μ between materials `a` and `b` (symmetric); `None` if the pair is not in the table.
    /// `frictionless` gives 0 against every material in the table.
    pub fn mu(&self, a: &str, b: &str) -> Option<f64> {
        if (a == FRICTIONLESS && self.contains(b)) || (b == FRICTIONLESS && self.contains(a)) {
            return Some(0.0);
        }
        self.pairs.get(&key(a, b)).copied()
    }

    /// Whether `name` is a known material.
    pub fn contains(&self, name: &str) -> bool {
        name == FRICTIONLESS || self.pairs.keys().any(|(a, b)| a == name || b == name)
    }

    /// All material names, sorted (including `frictionless`).
    pub fn names(&self) -> Vec<String> {
        let mut v: Vec<String> =
            self.pairs.keys().flat_map(|(a, b)| [a.clone(), b.clone()]).collect();
        v.push(FRICTIONLESS.to_string());
        v.sort();
        v.dedup();
        v
    }

    /// An error message tail listing the known materials and where they come from: the
    /// built-in table, merged with the materials file where one is given.
    pub(crate) fn unknown_message(&self, name: &str) -> String {
        let from = match &self.source {
            Some(path) => format!("the built-in friction table with {}", path.display()),
            None => "the built-in friction table (a materials file adds pairs: `materials` in \
                     a start or grasp file, --materials for compare)"
                .into(),
        };
        let names = self.names();
        let meant = match close_name(&names, name) {
            Some(k) => format!("; {}", did_you_mean(name, k)),
            None => String::new(),
        };
        format!("unknown material `{name}`{meant}; {from} has: {}", names.join(", "))
    }
}

/// The one of `names` that `name` most likely misspells: the same but for case, else the
/// nearest one or two letters apart (the first of equally near ones).
fn close_name<'n>(names: &'n [String], name: &str) -> Option<&'n String> {
    let case = names.iter().find(|k| k.eq_ignore_ascii_case(name));
    let nearest = || {
        let near = names.iter().map(|k| (edit_distance(k, name), k)).filter(|(d, _)| *d <= 2);
        near.min_by_key(|(d, _)| *d).map(|(_, k)| k)
    };
    case.or_else(nearest)
}

/// "did you mean `meant`?" for a misspelt `name`, saying that names are case-sensitive where the
/// two differ by case alone.
fn did_you_mean(name: &str, meant: &str) -> String {
    let case = if meant.eq_ignore_ascii_case(name) { " (names are case-sensitive)" } else { "" };
    format!("did you mean `{meant}`?{case}")
}

impl Default for MaterialTable {
    fn default() -> Self {
        MaterialTable::builtin()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edit_distance_counts_single_character_edits() {
        for (a, b, d) in [
            ("rubber", "rubber", 0),
            ("rubbr", "rubber", 1),
            ("plastik", "plastic", 1),
            ("wodo", "wood", 2),
            ("ice", "wood", 4),
            ("", "metal", 5),
        ] {
            assert_eq!(edit_distance(a, b), d, "{a} → {b}");
            assert_eq!(edit_distance(b, a), d, "{b} → {a}");
        }
    }

    #[test]
    fn the_nearest_name_is_meant_and_case_is_named_only_when_it_is_the_difference() {
        let names = ["plaster".to_string(), "plastic".to_string()];
        // Two letters from `plaster`, one from `plastic` (the first match had been taken).
        assert_eq!(close_name(&names, "plastc"), Some(&names[1]));
        assert_eq!(close_name(&names, "PLASTER"), Some(&names[0]));
        assert_eq!(close_name(&names, "wood"), None);
        assert!(did_you_mean("Plastic", "plastic").ends_with("(names are case-sensitive)"));
        assert_eq!(did_you_mean("plastc", "plastic"), "did you mean `plastic`?");
    }

    #[test]
    fn builtin_is_symmetric_and_complete() {
        let t = MaterialTable::builtin();
        let names = ["glass", "metal", "plastic", "wood", "rubber", "stone"];
        for a in names {
            for b in names {
                assert_eq!(t.mu(a, b), t.mu(b, a));
                assert!(t.mu(a, b).is_some(), "{a}-{b}");
            }
            assert_eq!(t.mu(a, FRICTIONLESS), Some(0.0));
        }
        assert_eq!(t.mu("rubber", "plastic"), Some(1.0));
        assert_eq!(t.mu("stone", "rubber"), Some(1.5));
        assert_eq!(t.mu("rubber", "rubber"), Some(2.0));
        assert_eq!(t.mu("plastic", "unobtainium"), None);
        assert!(!t.contains("unobtainium"));
        assert_eq!(t.names().len(), 7);
    }
}
