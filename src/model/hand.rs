//! Hands: a palm plus kinematic chains (fingers) in Denavit–Hartenberg form, driven by DOFs
//! through linear couplings. The file format is described in docs/readme-models.md.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use nalgebra::Isometry3;
use parry3d_f64::shape::ConvexPolyhedron;
use toml::Value;

use super::fields::{self, OwnedTab, Tab};
use super::geometry::{self, PieceSource, POSE_KEYS, SHAPE_KEYS};
use super::material::MaterialTable;
use crate::contact::overlap;
use crate::text::fixed;
use crate::Result;

/// A hand: immutable once loaded (joint values and poses live elsewhere).
#[derive(Debug, Clone)]
pub struct Hand {
    /// Display name.
    pub name: String,
    /// The file it was loaded from.
    pub path: PathBuf,
    /// The degrees of freedom a user sets.
    pub dofs: Vec<Dof>,
    /// The palm link (its frame is the hand frame; approach direction +z).
    pub palm: Link,
    /// The fingers.
    pub chains: Vec<Chain>,
    /// What the user should know about the file that did not stop it loading (a line its link
    /// meshes' reader skipped, joint limits wider than a turn), each naming the field.
    pub warnings: Vec<String>,
    /// The link mesh files it read (`mesh = "…"` pieces), so no command writes over them.
    pub mesh_files: Vec<PathBuf>,
}

/// A degree of freedom: one value that drives one or more joints.
#[derive(Debug, Clone, PartialEq)]
pub struct Dof {
    /// Its name, as joints refer to it.
    pub name: String,
    /// Lower end of its range (radians or metres): the intersection of what its joints allow.
    pub min: f64,
    /// Upper end of its range.
    pub max: f64,
    /// The value used when none is given.
    pub default: f64,
    /// Breakaway: when a proximal link is blocked, the joints after it keep closing.
    pub breakaway: bool,
}

/// The kind of a joint (and of the DOF driving it).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about the z axis of the joint's frame; the variable adds to θ.
    Revolute,
    /// Translation along the z axis of the joint's frame; the variable adds to d.
    Prismatic,
}

/// One joint in standard DH form: T = Rz(θ)·Tz(d)·Tx(a)·Rx(α).
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// Its name.
    pub name: String,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// DH θ constant (radians); the joint value is added to it for a revolute joint.
    pub theta: f64,
    /// DH d constant (metres); the joint value is added to it for a prismatic joint.
    pub d: f64,
    /// DH a (metres).
    pub a: f64,
    /// DH α (radians).
    pub alpha: f64,
    /// Index of the driving DOF in [`Hand::dofs`].
    pub dof: usize,
    /// Coupling: q = ratio · dof_value + offset.
    pub ratio: f64,
    /// Coupling offset (radians or metres).
    pub offset: f64,
    /// Lower limit on the joint value q.
    pub min: f64,
    /// Upper limit on the joint value q.
    pub max: f64,
}

impl Joint {
    /// The joint value for a DOF value: ratio · dof_value + offset.
    pub fn value(&self, dof_value: f64) -> f64 {
        self.ratio * dof_value + self.offset
    }
}

/// A rigid link: a union of convex pieces with one material.
#[derive(Debug, Clone)]
pub struct Link {
    /// Its name.
    pub name: String,
    /// Index (in its chain) of the joint after which the link is attached; `None` for the palm.
    pub joint: Option<usize>,
    /// The convex pieces, in metres in the link frame.
    pub pieces: Vec<ConvexPiece>,
    /// Material name (a key of the [`MaterialTable`]).
    pub material: String,
}

/// A convex piece of a link.
#[derive(Debug, Clone)]
pub struct ConvexPiece {
    /// Its pose in the link frame.
    pub local: Isometry3<f64>,
    /// The shape, in metres, in its own frame.
    pub shape: ConvexPolyhedron,
}

/// A finger: a base pose in the palm frame, joints, and links attached after them.
#[derive(Debug, Clone)]
pub struct Chain {
    /// Its name.
    pub name: String,
    /// Pose of the chain base (frame 0) in the palm frame.
    pub base: Isometry3<f64>,
    /// Joints from the base outward.
    pub joints: Vec<Joint>,
    /// Links.
    pub links: Vec<Link>,
    /// How the finger closes, if it does.
    pub closing: Option<Closing>,
}

/// A finger's closing DOF and direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Closing {
    /// Index of the closing DOF (the finger's last active joint's DOF).
    pub dof: usize,
    /// +1.0: closes from its min toward its max; −1.0: from max toward min.
    pub direction: f64,
}

impl Closing {
    /// The end of the closing DOF's range `[min, max]` the finger closes from: `min` when it
    /// closes toward the max, else `max`.
    pub fn open_end(&self, min: f64, max: f64) -> f64 {
        if self.direction >= 0.0 {
            min
        } else {
            max
        }
    }
}

impl Chain {
    /// Indices of the joints of this chain driven by the closing DOF (for the Barrett hand the
    /// proximal joint and its coupled distal joint), in order from the base.
    pub fn closing_joints(&self) -> Vec<usize> {
        let Some(c) = self.closing else { return Vec::new() };
        (0..self.joints.len()).filter(|&i| self.joints[i].dof == c.dof).collect()
    }

    /// Index of the last joint driven by the closing DOF (the most distal joint it moves).
    pub fn closing_joint(&self) -> Option<usize> {
        let c = self.closing?;
        self.joints.iter().rposition(|j| j.dof == c.dof)
    }
}

impl Hand {
    /// The closing DOFs (indices into `dofs`), one per chain that closes, in chain order.
    pub fn closing_dofs(&self) -> Vec<usize> {
        self.chains.iter().filter_map(|c| c.closing.map(|x| x.dof)).collect()
    }

    /// Loads a hand file with the built-in material table.
    pub fn load(path: &Path) -> Result<Hand> {
        Hand::load_with(path, &MaterialTable::builtin())
    }

    /// Loads a hand file, checking link materials against `materials`.
    pub fn load_with(path: &Path, materials: &MaterialTable) -> Result<Hand> {
        let root = fields::parse_file(path)?;
        parse_hand(path, &root, materials)
    }

    /// The index of the DOF called `name`.
    pub fn dof_index(&self, name: &str) -> Option<usize> {
        self.dofs.iter().position(|d| d.name == name)
    }

    /// `dofs` (a value for every DOF) with every closing DOF at its open limit: where the
    /// locator starts closing.
    pub fn opened(&self, dofs: &[f64]) -> Vec<f64> {
        let mut dofs = dofs.to_vec();
        for closing in self.chains.iter().filter_map(|c| c.closing.as_ref()) {
            let dof = &self.dofs[closing.dof];
            dofs[closing.dof] = closing.open_end(dof.min, dof.max);
        }
        dofs
    }

    /// The kind of DOF `i` (that of the joints it drives).
    pub fn dof_kind(&self, i: usize) -> JointKind {
        self.chains
            .iter()
            .flat_map(|c| c.joints.iter())
            .find(|j| j.dof == i)
            .map_or(JointKind::Revolute, |j| j.kind)
    }

    /// The default value of every DOF.
    pub fn default_dofs(&self) -> Vec<f64> {
        self.dofs.iter().map(|d| d.default).collect()
    }

    /// Every link with its chain index (`None` for the palm) and its index in the chain.
    pub fn links(&self) -> impl Iterator<Item = (Option<usize>, usize, &Link)> {
        std::iter::once((None, 0, &self.palm)).chain(
            self.chains
                .iter()
                .enumerate()
                .flat_map(|(c, ch)| ch.links.iter().enumerate().map(move |(k, l)| (Some(c), k, l))),
        )
    }
}

/// The smallest size of a coupling ratio (a joint that barely follows its DOF would give the DOF
/// a range thousands of times the joint's; 1e-300 made it a 300-digit number of mm).
pub const MIN_RATIO: f64 = 1e-4;
/// The largest size of a coupling ratio.
pub const MAX_RATIO: f64 = 1e4;

const LINK_KEYS: &[&str] = &["name", "joint", "material", "pieces"];

/// Reads a link: `name`, `material`, `joint` (chains only) and either `pieces = [{…}, …]` or the
/// keys of a single piece inline.
fn read_link(
    tab: &Tab,
    default_name: &str,
    default_material: Option<&str>,
    joint: Option<usize>,
    source: &mut PieceSource,
    materials: &MaterialTable,
) -> Result<Link> {
    let mut allowed: Vec<&str> = LINK_KEYS.to_vec();
    allowed.extend_from_slice(SHAPE_KEYS);
    allowed.extend_from_slice(POSE_KEYS);
    allowed.push("segments");
    tab.check_keys(&allowed)?;
    let name = tab.name_opt("name")?.unwrap_or(default_name).to_string();
    let material = match (tab.str_opt("material")?, default_material) {
        (Some(m), _) | (None, Some(m)) => m.to_string(),
        (None, None) => return Err(tab.err("material", "missing; expected a material name")),
    };
    if !materials.contains(&material) {
        return Err(tab.err("material", materials.unknown_message(&material)));
    }
    let inline = SHAPE_KEYS.iter().any(|k| tab.has(k));
    let mut pieces = Vec::new();
    if tab.has("pieces") {
        if inline {
            return Err(tab.err("pieces", "give either `pieces` or one inline shape, not both"));
        }
        for p in tab.tables("pieces")? {
            pieces.push(geometry::read_piece(&p.tab(), source)?);
        }
        if pieces.is_empty() {
            return Err(tab.err("pieces", "expected at least one piece"));
        }
    } else {
        // Inline single piece: only the shape and pose keys belong to it.
        let mut piece = toml::Table::new();
        for (k, v) in tab.t {
            if !LINK_KEYS.contains(&k.as_str()) {
                piece.insert(k.clone(), v.clone());
            }
        }
        let ptab = Tab { t: &piece, at: tab.at, path: tab.path };
        pieces.push(geometry::read_piece(&ptab, source)?);
    }
    Ok(Link { name, joint, pieces, material })
}

/// [`read_limit`] for a joint: a revolute joint's limit or offset given in radians must lie
/// within a turn (a DOF's need not: its range is the joint's divided by the ratio).
fn read_joint_limit(tab: &Tab, key: &str, kind: JointKind, scale: f64) -> Result<Option<f64>> {
    match kind {
        JointKind::Revolute => tab.joint_angle_opt(key),
        JointKind::Prismatic => read_limit(tab, key, kind, scale),
    }
}

/// Reads a limit (or an offset or default) of a joint or DOF of the given kind: an angle
/// (`key` in radians or `key_deg`) or a length (`key`, in the file's unit).
fn read_limit(tab: &Tab, key: &str, kind: JointKind, scale: f64) -> Result<Option<f64>> {
    match kind {
        JointKind::Revolute => tab.angle_opt(key),
        JointKind::Prismatic => {
            let deg = format!("{key}_deg");
            if tab.has(&deg) {
                return Err(
                    tab.err(&deg, format!("a prismatic DOF or joint takes a length: use `{key}`"))
                );
            }
            Ok(tab.num_opt(key)?.map(|x| x * scale))
        }
    }
}

fn parse_hand(path: &Path, root: &toml::Table, materials: &MaterialTable) -> Result<Hand> {
    let top = Tab { t: root, at: "", path };
    top.check_file_keys(
        &["name", "length_unit", "material", "dofs", "palm", "chains"],
        "a hand file",
    )?;
    let (_, scale) = top.length_unit()?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let name = match top.name_opt("name")? {
        Some(n) => n.to_string(),
        None => path.file_stem().and_then(|s| s.to_str()).unwrap_or("hand").to_string(),
    };
    let default_material = top.str_opt("material")?;

    // DOF names first, so joints can refer to them.
    let dof_tabs = top.tables("dofs")?;
    if dof_tabs.is_empty() {
        return Err(top.err("dofs", "missing; expected at least one [[dofs]] entry"));
    }
    let dof_index = read_dof_names(&dof_tabs)?;
    let mut reader = HandReader {
        scale,
        default_material,
        materials,
        dof_index,
        kinds: vec![None; dof_tabs.len()],
        allowed: vec![Vec::new(); dof_tabs.len()],
        source: PieceSource { scale, dir, warnings: Vec::new(), mesh_files: Vec::new() },
        warnings: Vec::new(),
    };

    let palm_table = top
        .table_opt("palm")?
        .ok_or_else(|| top.err("palm", "missing; expected a [palm] table"))?;
    let palm_at = "palm".to_string();
    let palm_tab = Tab { t: palm_table, at: &palm_at, path };
    if palm_tab.has("joint") {
        return Err(palm_tab.err("joint", "the palm is not attached to a joint"));
    }
    let palm = reader.link(&palm_tab, "palm", None)?;

    let chain_tabs = top.tables("chains")?;
    if chain_tabs.is_empty() {
        return Err(top.err("chains", "missing; expected at least one [[chains]] entry"));
    }
    let mut chains = Vec::new();
    for (ci, c) in chain_tabs.iter().enumerate() {
        let chain = reader.chain(&c.tab(), ci, &chains, &palm)?;
        chains.push(chain);
    }
    check_closing_dofs(&top, &chains, &reader.dof_index)?;

    let mut dofs = Vec::new();
    for (i, d) in dof_tabs.iter().enumerate() {
        dofs.push(reader.dof(&d.tab(), i, &chains)?);
    }
    let mut warnings = reader.warnings;
    warnings.extend(reader.source.warnings);
    let mesh_files = reader.source.mesh_files;
    let mut hand =
        Hand { name, path: path.to_path_buf(), dofs, palm, chains, warnings, mesh_files };
    let closing = hand.closing_dofs();
    for (i, d) in hand.dofs.iter().enumerate() {
        if d.breakaway && !closing.contains(&i) {
            hand.warnings.push(format!(
                "dofs[{i}].breakaway: `{}` closes no chain, so it has no breakaway to do",
                d.name
            ));
        }
    }
    // Both checks look at the hand open, the other DOFs at their defaults.
    let open = crate::kinematics::joint_values(&hand, &hand.opened(&hand.default_dofs()));
    hand.warnings.extend(open_overlap_warning(&hand, &open));
    hand.warnings.extend(far_link_warning(&hand, &open));
    Ok(hand)
}

/// A link reaching more than this (m) from the palm's origin with the fingers open loads with a
/// warning: a joint's `d` or `a`, a chain's base or a piece's pose in the wrong unit (as
/// [`geometry::LARGE_PIECE_SIZE`] is for a piece's size).
pub const LARGE_LINK_DISTANCE: f64 = 5.0;

/// A warning naming the link (the palm too) that reaches farthest from the palm's origin, at
/// joint values `open` (the fingers open, the other DOFs at their defaults), when that is beyond
/// [`LARGE_LINK_DISTANCE`].
fn far_link_warning(hand: &Hand, open: &[Vec<f64>]) -> Option<String> {
    let poses = crate::kinematics::forward(hand, &Isometry3::identity(), open);
    let links =
        hand.chains.iter().zip(&poses.chains).flat_map(|(c, p)| c.links.iter().zip(&p.links));
    let reach = |link: &Link, pose: &Isometry3<f64>| {
        let vertices = link.pieces.iter().flat_map(|piece| {
            let at = pose * piece.local;
            piece.shape.points().iter().map(move |v| (at * v).coords.norm())
        });
        vertices.fold(0.0, f64::max)
    };
    let (link, distance) = std::iter::once((&hand.palm, &Isometry3::identity()))
        .chain(links)
        .map(|(l, pose)| (l, reach(l, pose)))
        .max_by(|a, b| a.1.total_cmp(&b.1))?;
    (distance > LARGE_LINK_DISTANCE).then(|| {
        format!(
            "link `{}` reaches {} m from the palm with the fingers open, more than a hand \
             reaches (is `length_unit` right, or a joint's `d` or `a`, a chain's base or a \
             piece's pose?)",
            link.name,
            crate::text::sci(distance)
        )
    })
}

/// Checks each `[[dofs]]` entry's keys and name (unique, not a wrist pose coordinate, no unit
/// suffix) and returns each DOF's index by name.
fn read_dof_names(dof_tabs: &[OwnedTab]) -> Result<HashMap<String, usize>> {
    let mut dof_index: HashMap<String, usize> = HashMap::new();
    for (i, d) in dof_tabs.iter().enumerate() {
        let d = d.tab();
        d.check_keys(&[
            "name",
            "default",
            "default_deg",
            "breakaway",
            "min",
            "min_deg",
            "max",
            "max_deg",
        ])?;
        let n = d.name_req("name")?;
        if crate::model::grasp::POSE_COORDINATES.contains(&n) {
            // A start file's `variables` would name the wrist coordinate, never this DOF.
            return Err(d.err(
                "name",
                format!(
                    "`{n}` is a wrist pose coordinate ({}); give the DOF another name",
                    crate::model::grasp::POSE_COORDINATES.join(", ")
                ),
            ));
        }
        if let Some(unit) = ["_deg", "_mm"].into_iter().find(|u| n.ends_with(u)) {
            // `f1_deg = 30` in a grasp file's [dofs] is DOF `f1` in degrees.
            let stem = &n[..n.len() - unit.len()];
            return Err(d.err(
                "name",
                format!(
                    "`{n}` ends in `{unit}`, which grasp and start files read as a value's unit \
                     (`{stem}{unit} = …` sets DOF `{stem}`); give the DOF another name"
                ),
            ));
        }
        if dof_index.insert(n.to_string(), i).is_some() {
            return Err(d.err("name", format!("DOF `{n}` is defined twice")));
        }
    }
    Ok(dof_index)
}

/// What reading a hand file carries from one part to the next: the file's unit, the links'
/// default material and the friction table, the DOFs' names, what the joints read so far say of
/// each DOF, the link pieces' source, and the warnings so far.
struct HandReader<'a> {
    /// Metres per unit of the file.
    scale: f64,
    default_material: Option<&'a str>,
    materials: &'a MaterialTable,
    /// Each DOF's index in `[[dofs]]`, by name.
    dof_index: HashMap<String, usize>,
    /// Per DOF: its kind, from the first joint that uses it.
    kinds: Vec<Option<JointKind>>,
    /// Per DOF: each of its joints so far (as messages name it, with its chain), with the
    /// range of DOF values that joint allows.
    allowed: Vec<Vec<(String, f64, f64)>>,
    source: PieceSource<'a>,
    warnings: Vec<String>,
}

impl HandReader<'_> {
    /// [`read_link`] with the file's defaults.
    fn link(&mut self, tab: &Tab, default_name: &str, joint: Option<usize>) -> Result<Link> {
        read_link(tab, default_name, self.default_material, joint, &mut self.source, self.materials)
    }

    /// Reads chain `ci` (`[[chains]]` entry `c`): its name (unique among `earlier`), base pose,
    /// joints, links (named apart from `palm`'s and every earlier link) and closing DOF.
    fn chain(&mut self, c: &Tab, ci: usize, earlier: &[Chain], palm: &Link) -> Result<Chain> {
        c.check_keys(&["name", "base", "joints", "links", "closing"])?;
        let cname = c.name_opt("name")?.map_or(format!("chain{ci}"), str::to_string);
        if earlier.iter().any(|other| other.name == cname) {
            return Err(c.err("name", format!("chain `{cname}` is defined twice")));
        }
        let base = match c.table_opt("base")? {
            None => Isometry3::identity(),
            Some(b) => {
                let at = c.field("base");
                let bt = Tab { t: b, at: &at, path: c.path };
                bt.check_keys(POSE_KEYS)?;
                geometry::read_pose(&bt, self.scale)?
            }
        };
        let mut joints = Vec::new();
        for (ji, j) in c.tables("joints")?.iter().enumerate() {
            let joint = self.joint(&j.tab(), &cname, ji, &joints)?;
            joints.push(joint);
        }
        if joints.is_empty() {
            return Err(c.err("joints", "missing; expected at least one [[chains.joints]] entry"));
        }
        let mut links = Vec::new();
        for (li, l) in c.tables("links")?.iter().enumerate() {
            let l = l.tab();
            let link = self.chain_link(&l, &cname, li, &joints)?;
            let mut others =
                std::iter::once(palm).chain(earlier.iter().flat_map(|c| &c.links)).chain(&links);
            if others.any(|other: &Link| other.name == link.name) {
                return Err(l.err(
                    "name",
                    format!(
                        "link `{}` is defined twice (contacts are reported by link name)",
                        link.name
                    ),
                ));
            }
            links.push(link);
        }
        if links.is_empty() {
            return Err(c.err(
                "links",
                "missing; expected at least one [[chains.links]] entry (a chain without links \
                 never touches the object)",
            ));
        }
        let closing = self.closing(c, &cname, &joints)?;
        Ok(Chain { name: cname, base, joints, links, closing })
    }

    /// Reads joint `ji` of chain `cname` (named apart from the chain's `earlier` joints), and
    /// records its DOF's kind and the range it allows the DOF.
    fn joint(&mut self, j: &Tab, cname: &str, ji: usize, earlier: &[Joint]) -> Result<Joint> {
        let kind = match j.str_opt("type")?.unwrap_or("revolute") {
            "revolute" => JointKind::Revolute,
            "prismatic" => JointKind::Prismatic,
            other => {
                return Err(j.err(
                    "type",
                    format!("unknown joint type `{other}`; expected \"revolute\" or \"prismatic\""),
                ))
            }
        };
        // A prismatic joint's `_deg` forms are read only to say that it takes lengths.
        let allowed = [
            "name",
            "type",
            "theta",
            "theta_deg",
            "d",
            "a",
            "alpha",
            "alpha_deg",
            "dof",
            "ratio",
            "offset",
            "offset_deg",
            "min",
            "min_deg",
            "max",
            "max_deg",
        ];
        j.check_keys(&allowed)?;
        let jname = j.name_opt("name")?.map_or(format!("{cname}.joint{ji}"), str::to_string);
        if earlier.iter().any(|x| x.name == jname) {
            return Err(j.err("name", format!("joint `{jname}` appears twice in chain `{cname}`")));
        }
        let dname = j.str_req("dof")?;
        let dof = *self.dof_index.get(dname).ok_or_else(|| {
            let mut known: Vec<&str> = self.dof_index.keys().map(String::as_str).collect();
            known.sort();
            j.err(
                "dof",
                format!("DOF `{dname}` is not defined in [[dofs]] (defined: {})", known.join(", ")),
            )
        })?;
        match self.kinds[dof] {
            None => self.kinds[dof] = Some(kind),
            Some(k) if k != kind => {
                return Err(j.err(
                    "dof",
                    format!("DOF `{dname}` drives both revolute and prismatic joints"),
                ))
            }
            _ => {}
        }
        let ratio = j.num_opt("ratio")?.unwrap_or(1.0);
        if !(MIN_RATIO..=MAX_RATIO).contains(&ratio.abs()) {
            return Err(j.err(
                "ratio",
                format!(
                    "expected a coupling ratio of size {MIN_RATIO} to {MAX_RATIO} (either \
                     sign), found {}: the DOF's range is the joint's divided by it",
                    crate::error::shown(ratio)
                ),
            ));
        }
        let scale = self.scale;
        let offset = read_joint_limit(j, "offset", kind, scale)?.unwrap_or(0.0);
        let missing = "missing; every joint needs limits (`min`/`max`, or `min_deg`/`max_deg`)";
        let min = read_joint_limit(j, "min", kind, scale)?.ok_or_else(|| j.err("min", missing))?;
        let max = read_joint_limit(j, "max", kind, scale)?.ok_or_else(|| j.err("max", missing))?;
        if min > max {
            let key = if j.has("min_deg") { "min_deg" } else { "min" };
            return Err(j.err(
                key,
                format!(
                    "min > max: {} > {} (the lower limit must not exceed the upper)",
                    num(j.t, key),
                    num(j.t, if key == "min" { "max" } else { "max_deg" })
                ),
            ));
        }
        if kind == JointKind::Revolute && max - min > 2.0 * std::f64::consts::PI {
            let key = if j.has("min_deg") { "min_deg" } else { "min" };
            self.warnings.push(format!(
                "{}: joint `{jname}` turns through {:.0}° (more than a turn; are the limits in \
                 the right unit?)",
                j.field(key),
                (max - min).to_degrees()
            ));
        }
        let (mut lo, mut hi) = ((min - offset) / ratio, (max - offset) / ratio);
        if lo > hi {
            std::mem::swap(&mut lo, &mut hi);
        }
        // Joint names are unique within a chain only: the message names both.
        self.allowed[dof].push((format!("joint `{jname}` of chain `{cname}`"), lo, hi));
        Ok(Joint {
            name: jname,
            kind,
            theta: j.dh_angle_opt("theta")?.unwrap_or(0.0),
            d: j.num_opt("d")?.unwrap_or(0.0) * scale,
            a: j.num_opt("a")?.unwrap_or(0.0) * scale,
            alpha: j.dh_angle_opt("alpha")?.unwrap_or(0.0),
            dof,
            ratio,
            offset,
            min,
            max,
        })
    }

    /// Reads link `li` of chain `cname`, attached after one of its `joints` (by name or index).
    fn chain_link(&mut self, l: &Tab, cname: &str, li: usize, joints: &[Joint]) -> Result<Link> {
        let joint = match l.t.get("joint") {
            Some(Value::String(s)) => {
                joints.iter().position(|j| &j.name == s).ok_or_else(|| {
                    l.err("joint", format!("no joint named `{s}` in chain `{cname}`"))
                })?
            }
            Some(Value::Integer(i)) if *i >= 0 && (*i as usize) < joints.len() => *i as usize,
            Some(v) => {
                return Err(l.err(
                    "joint",
                    format!("expected a joint name or an index 0…{}, found {v}", joints.len() - 1),
                ))
            }
            None => {
                return Err(
                    l.err("joint", "missing; expected the name of the joint the link follows")
                )
            }
        };
        self.link(l, &format!("{cname}.link{li}"), Some(joint))
    }

    /// Reads chain `cname`'s `closing` table, if any: a DOF that drives one of its `joints`, and
    /// the direction it closes in.
    fn closing(&self, c: &Tab, cname: &str, joints: &[Joint]) -> Result<Option<Closing>> {
        let Some(t) = c.table_opt("closing")? else { return Ok(None) };
        let at = c.field("closing");
        let ct = Tab { t, at: &at, path: c.path };
        ct.check_keys(&["dof", "direction"])?;
        let dname = ct.str_req("dof")?;
        let dof = *self
            .dof_index
            .get(dname)
            .ok_or_else(|| ct.err("dof", format!("DOF `{dname}` is not defined in [[dofs]]")))?;
        if !joints.iter().any(|j| j.dof == dof) {
            return Err(ct.err("dof", format!("DOF `{dname}` drives no joint of chain `{cname}`")));
        }
        let direction = match ct.t.get("direction") {
            None => 1.0,
            Some(Value::String(s)) if s == "+" || s == "+1" => 1.0,
            Some(Value::String(s)) if s == "-" || s == "-1" => -1.0,
            Some(Value::Integer(1)) => 1.0,
            Some(Value::Integer(-1)) => -1.0,
            Some(v) => {
                return Err(ct.err("direction", format!("expected \"+\" or \"-\", found {v}")))
            }
        };
        Ok(Some(Closing { dof, direction }))
    }

    /// Reads DOF `i` (`[[dofs]]` entry `d`) once every joint is read: its range (what its
    /// joints allow, narrowed by its own `min`/`max`), its default and its breakaway.
    fn dof(&mut self, d: &Tab, i: usize, chains: &[Chain]) -> Result<Dof> {
        let scale = self.scale;
        let name = d.name_req("name")?.to_string();
        let Some(kind) = self.kinds[i] else {
            return Err(d.err("name", format!("DOF `{name}` drives no joint")));
        };
        let allowed = &self.allowed[i];
        let mut min = allowed.iter().map(|a| a.1).fold(f64::NEG_INFINITY, f64::max);
        let mut max = allowed.iter().map(|a| a.2).fold(f64::INFINITY, f64::min);
        let umin = read_limit(d, "min", kind, scale)?;
        let umax = read_limit(d, "max", kind, scale)?;
        // A DOF's radians beyond a turn are likely degrees, but a geared DOF may span more than
        // its joints (its range is theirs divided by the ratio): a warning, not an error.
        if kind == JointKind::Revolute {
            for key in ["min", "max", "default"] {
                if let Some(v) = d.num_opt(key)?.filter(|v| fields::beyond_a_turn(*v)) {
                    self.warnings.push(format!(
                        "dofs[{i}].{key}: {} (loading it anyway: a geared DOF may span more)",
                        fields::radians_beyond_a_turn(v, &format!("{key}_deg"))
                    ));
                }
            }
        }
        if let (Some(a), Some(b)) = (umin, umax) {
            if a > b {
                return Err(d.err(
                    if d.has("min_deg") { "min_deg" } else { "min" },
                    format!("min > max for DOF `{name}`"),
                ));
            }
        }
        if let Some(a) = umin {
            min = min.max(a);
        }
        if let Some(b) = umax {
            max = max.min(b);
        }
        if !(min.is_finite() && max.is_finite()) {
            return Err(d.err(
                "name",
                format!("the range of DOF `{name}` is not finite ([{min}, {max}]); check its joints' limits and ratios"),
            ));
        }
        // Values in messages: degrees for a revolute DOF, millimetres for a prismatic one.
        let shown = |v: f64| match kind {
            JointKind::Revolute => format!("{}°", fixed(v.to_degrees(), 4)),
            JointKind::Prismatic => format!("{} mm", fixed(v * 1e3, 4)),
        };
        if min > max + 1e-12 {
            // Which joint (or the DOF's own `min`/`max`) allows what: the mistake is in one of
            // them (a limit, an `offset`, a `ratio`), not in the DOF's name.
            let mut each: Vec<String> = allowed
                .iter()
                .map(|(joint, lo, hi)| format!("{joint} allows {} to {}", shown(*lo), shown(*hi)))
                .collect();
            if umin.is_some() || umax.is_some() {
                let own = |v: Option<f64>, none: &str| v.map_or(none.to_string(), shown);
                each.push(format!("its own min/max {} to {}", own(umin, "-"), own(umax, "-")));
            }
            return Err(d.err(
                "name",
                format!(
                    "the limits of the joints driven by DOF `{name}` leave no common range ({} > \
                     {}): {}; check their limits, offsets and ratios",
                    shown(min),
                    shown(max),
                    each.join(", ")
                ),
            ));
        }
        let max = max.max(min);
        let given = read_limit(d, "default", kind, scale)?;
        let default = match given {
            Some(v) if v < min - 1e-12 || v > max + 1e-12 => {
                let key = if d.has("default_deg") { "default_deg" } else { "default" };
                let radians = kind == JointKind::Revolute && key == "default";
                let hint = if radians && fields::beyond_a_turn(v) {
                    format!("; {}", fields::radians_beyond_a_turn(v, "default_deg"))
                } else {
                    String::new()
                };
                return Err(d.err(
                    key,
                    format!(
                        "default {} is outside the DOF's range [{}, {}]{hint}",
                        shown(v),
                        shown(min),
                        shown(max)
                    ),
                ));
            }
            Some(v) => v.clamp(min, max),
            None => 0.0_f64.clamp(min, max),
        };
        // A closing DOF starts each search at the open end of its range, whatever its default.
        let closes = chains.iter().filter_map(|c| c.closing).find(|c| c.dof == i);
        if closes.is_some() && max - min <= 1e-12 {
            return Err(d.err(
                "name",
                format!(
                    "`{name}` is a closing DOF with no range to close through (its joints allow \
                     only {}); give it a range, or take `closing` off its chains to hold them fixed",
                    shown(min)
                ),
            ));
        }
        if let (Some(_), Some(c)) = (given, closes) {
            if (default - c.open_end(min, max)).abs() > 1e-12 {
                let key = if d.has("default_deg") { "default_deg" } else { "default" };
                self.warnings.push(format!(
                    "dofs[{i}].{key}: `{name}` is a closing DOF, which the contact locator \
                     closes from the open end of its range every time, so its default does nothing"
                ));
            }
        }
        Ok(Dof { name, min, max, default, breakaway: d.bool_opt("breakaway")?.unwrap_or(false) })
    }
}

/// The locator holds a closing DOF's chains together: the DOF moves only chains that close with
/// it (a joint of another chain would be left where it opened), all in one direction.
fn check_closing_dofs(
    top: &Tab,
    chains: &[Chain],
    dof_index: &HashMap<String, usize>,
) -> Result<()> {
    for (ci, chain) in chains.iter().enumerate() {
        if let Some(mine) = chain.closing {
            let other = chains[..ci].iter().find(|o| {
                o.closing.is_some_and(|x| x.dof == mine.dof && x.direction != mine.direction)
            });
            if let Some(other) = other {
                return Err(top.err(
                    &format!("chains[{ci}].closing"),
                    format!(
                        "chain `{}` closes this DOF in the other direction; chains that share a closing DOF close it the same way",
                        other.name
                    ),
                ));
            }
        }
        for joint in &chain.joints {
            let closer = chains.iter().find(|c| c.closing.is_some_and(|x| x.dof == joint.dof));
            let mine = chain.closing.is_some_and(|x| x.dof == joint.dof);
            if let (Some(closer), false) = (closer, mine) {
                let dof = dof_index.iter().find(|(_, &i)| i == joint.dof).map_or("?", |(n, _)| n);
                let fix = match chain.closing {
                    None => format!(
                        "; chain `{}` has no `closing`: give it `closing = {{ dof = \"{dof}\", direction = \"+\" }}` (or \"-\") if `{dof}` closes it too",
                        chain.name
                    ),
                    Some(_) => String::new(),
                };
                return Err(top.err(
                    &format!("chains[{ci}].joints"),
                    format!(
                        "joint `{}` is driven by DOF `{dof}`, which closes chain `{}`; a closing DOF may drive only chains that close with it{fix}",
                        joint.name, closer.name
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// A warning when links of `hand` overlap at joint values `open` (the fingers open, the other
/// DOFs at their defaults): most grasps would report them, so the links' geometry or the chains'
/// bases are likely wrong.
fn open_overlap_warning(hand: &Hand, open: &[Vec<f64>]) -> Option<String> {
    let overlaps = overlap::link_overlaps(hand, &Isometry3::identity(), open);
    (!overlaps.is_empty()).then(|| {
        format!(
            "links overlap with the fingers open and the other DOFs at their defaults: {}; most \
             grasps would report them: check the links' geometry and the chains' bases",
            overlap::listed(&overlaps)
        )
    })
}

/// A number field rendered for messages ("?" when absent).
fn num(t: &toml::Table, key: &str) -> String {
    t.get(key).map_or("?".to_string(), |v| v.to_string())
}
