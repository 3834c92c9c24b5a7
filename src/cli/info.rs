//! `grasp-opt info`: prints what a hand or object file contains.

use std::fmt::Write as _;
use std::path::PathBuf;

use nalgebra::{Isometry3, Point3};
use serde_json::{json, Value};

use crate::kinematics;
use crate::model::{self, Hand, JointKind, Link, ModelKind, Object};
use crate::text::{fixed, trimmed};
use crate::Result;

/// Arguments of `grasp-opt info`.
///
/// Loads FILE (a hand file such as hands/barrett.toml, or an object file such as
/// objects/phone.toml; the kind is told from its keys) and prints a summary. Hands: DOFs with
/// their ranges (degrees for revolute DOFs, mm for prismatic ones), chains with their joints,
/// links with their materials, each chain's tip (its last joint frame) open and closed in the
/// palm frame, and the hand's warnings (a skipped line of a link mesh, joint limits wider than
/// a turn). Objects: volume, mass, centre of mass, ρ (largest distance from
/// the centre of mass to a vertex), triangle count and any warnings about the mesh.
/// With --json all values are in SI units (m, rad, kg, m³).
#[derive(Debug, clap::Args)]
#[command(
    after_help = "FILE is a hand file (with `chains`, `dofs`, `palm`, e.g. hands/barrett.toml) or an \
object file (with `mesh`, e.g. objects/phone.toml).\n\
Hands: DOFs with ranges (degrees for revolute, mm for prismatic), chains with their joints, links \
with their materials, each chain's tip (its last joint frame, in the palm frame, with the DOFs at \
their defaults: closing DOFs open, then closed as if nothing were in the way; a check of the DH \
frames), and warnings (a skipped line of a link mesh, limits wider than a turn).\n\
Objects: volume, mass, centre of mass, max radius (rho: largest distance from the centre of mass \
to a vertex), triangle count, and warnings about the mesh.\n\
--json prints SI units (m, rad, kg, m^3); keys include `dofs` and `chains` (hands) or `volume`, \
`mass`, `center_of_mass`, `max_radius`, `triangles` (objects). Errors exit with status 2."
)]
pub struct InfoArgs {
    /// The hand or object file (TOML).
    pub file: PathBuf,
    /// Print machine-readable JSON (SI units) instead of a readable summary.
    #[arg(long)]
    pub json: bool,
    /// A friction-table override (TOML with [[pair]] a, b, mu entries) to check materials against.
    #[arg(long, value_name = "FILE")]
    pub materials: Option<PathBuf>,
}

/// Runs `grasp-opt info`.
pub fn run(args: &InfoArgs) -> Result<()> {
    let materials = super::load_materials(args.materials.as_deref())?;
    let out = match model::detect(&args.file)? {
        ModelKind::Hand => {
            let h = Hand::load_with(&args.file, &materials)?;
            let used: Vec<String> = h.links().map(|(_, _, l)| l.material.clone()).collect();
            super::warn(&materials.unused_overrides(&used));
            if args.json {
                super::json_text(&hand_json(&h))
            } else {
                hand_text(&h)
            }
        }
        ModelKind::Object => {
            let o = Object::load_with(&args.file, &materials)?;
            super::warn(&materials.unused_overrides(std::slice::from_ref(&o.material)));
            if args.json {
                super::json_text(&object_json(&o))
            } else {
                object_text(&o)
            }
        }
    };
    super::print_out(&out)
}

fn link_json(hand: &Hand, chain: Option<usize>, l: &Link) -> Value {
    let joint = match (chain, l.joint) {
        (Some(c), Some(j)) => Value::String(hand.chains[c].joints[j].name.clone()),
        _ => Value::Null,
    };
    json!({
        "name": l.name,
        "joint": joint,
        "material": l.material,
        "pieces": l.pieces.len(),
        "vertices": l.pieces.iter().map(|p| p.shape.points().len()).sum::<usize>(),
    })
}

fn kind_name(k: JointKind) -> &'static str {
    match k {
        JointKind::Revolute => "revolute",
        JointKind::Prismatic => "prismatic",
    }
}

/// Where each chain's last joint frame (the fingertip of the shipped hands) lies in the palm
/// frame with every DOF at its default and the closing DOFs open, and with them closed (at the
/// other end of their ranges, as if nothing were in the way): a check of the DH frames without
/// an object. `None` for a chain that does not close.
fn chain_tips(h: &Hand) -> Vec<(Point3<f64>, Option<Point3<f64>>)> {
    let at = |dofs: &[f64]| -> Vec<Point3<f64>> {
        let poses =
            kinematics::forward(h, &Isometry3::identity(), &kinematics::joint_values(h, dofs));
        poses
            .chains
            .iter()
            .map(|c| Point3::from(c.frames[c.frames.len() - 1].translation.vector))
            .collect()
    };
    let opened = h.opened(&h.default_dofs());
    // Closed: each closing DOF at the other end of its range from the open one.
    let mut closed = opened.clone();
    for cl in h.chains.iter().filter_map(|c| c.closing) {
        let (min, max) = (h.dofs[cl.dof].min, h.dofs[cl.dof].max);
        closed[cl.dof] = min + max - opened[cl.dof];
    }
    let (open, closed) = (at(&opened), at(&closed));
    h.chains
        .iter()
        .zip(open.into_iter().zip(closed))
        .map(|(c, (o, cl))| (o, c.closing.map(|_| cl)))
        .collect()
}

/// The JSON form of a hand (SI units: m, rad).
pub fn hand_json(h: &Hand) -> Value {
    let tips = chain_tips(h);
    let dofs: Vec<Value> = h
        .dofs
        .iter()
        .enumerate()
        .map(|(i, d)| {
            json!({
                "name": d.name, "kind": kind_name(h.dof_kind(i)),
                "min": d.min, "max": d.max, "default": d.default, "breakaway": d.breakaway,
            })
        })
        .collect();
    let chains: Vec<Value> = h
        .chains
        .iter()
        .enumerate()
        .map(|(ci, c)| {
            let joints: Vec<Value> = c
                .joints
                .iter()
                .map(|j| {
                    json!({
                        "name": j.name, "kind": kind_name(j.kind), "dof": h.dofs[j.dof].name,
                        "ratio": j.ratio, "offset": j.offset,
                        "theta": j.theta, "d": j.d, "a": j.a, "alpha": j.alpha,
                        "min": j.min, "max": j.max,
                    })
                })
                .collect();
            let closing = c.closing.map_or(Value::Null, |cl| {
                json!({ "dof": h.dofs[cl.dof].name, "direction": cl.direction,
                        "joints": c.closing_joints().iter().map(|&j| c.joints[j].name.clone()).collect::<Vec<_>>() })
            });
            let (open, closed) = tips[ci];
            let point = |p: Point3<f64>| json!([p.x, p.y, p.z]);
            json!({
                "name": c.name,
                "base": super::pose_json(&c.base),
                "joints": joints,
                "links": c.links.iter().map(|l| link_json(h, Some(ci), l)).collect::<Vec<_>>(),
                "closing": closing,
                "tip": { "open": point(open), "closed": closed.map(point) },
            })
        })
        .collect();
    json!({
        "kind": "hand",
        "name": h.name,
        "path": h.path.display().to_string(),
        "dofs": dofs,
        "palm": link_json(h, None, &h.palm),
        "chains": chains,
        "warnings": h.warnings,
    })
}

/// A joint value for people: degrees or mm, by [`fixed`] (a value that rounds to zero reads
/// "0.0°", not "-0.0°").
fn fmt_value(k: JointKind, x: f64) -> String {
    match k {
        JointKind::Revolute => format!("{}°", fixed(x.to_degrees(), 1)),
        JointKind::Prismatic => format!("{} mm", fixed(x * 1000.0, 1)),
    }
}

/// `x` by `show` with `decimals`, or more (up to 9) where that would read 0 or ±1 and `x` is
/// not, or be off by more than 1e-3 of `x`: a ratio of 0.99999 read "1·f2" and an offset of
/// 0.04° "0.0°".
fn closely(x: f64, decimals: usize, show: fn(f64, usize) -> String) -> String {
    let fits = |d: usize| {
        let read = show(x, d).parse::<f64>().unwrap_or(f64::NAN);
        let special = [0.0, 1.0, -1.0].iter().any(|&s| read == s && x != s);
        !special && (read - x).abs() <= 1e-3 * x.abs()
    };
    show(x, (decimals..=9).find(|&d| fits(d)).unwrap_or(9))
}

fn pieces(l: &Link) -> String {
    let n = l.pieces.len();
    format!("{n} convex piece{}", if n == 1 { "" } else { "s" })
}

/// The readable summary of a hand.
pub fn hand_text(h: &Hand) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "hand: {} ({})", h.name, h.path.display());
    let _ = writeln!(s, "DOFs ({}):", h.dofs.len());
    for (i, d) in h.dofs.iter().enumerate() {
        let k = h.dof_kind(i);
        let _ = writeln!(
            s,
            "  {:<12} {:>9} … {:<9} default {}{}",
            d.name,
            fmt_value(k, d.min),
            fmt_value(k, d.max),
            fmt_value(k, d.default),
            if d.breakaway { "  breakaway" } else { "" }
        );
    }
    let _ = writeln!(s, "palm: {}, {}, {}", h.palm.name, h.palm.material, pieces(&h.palm));
    let _ = writeln!(s, "chains ({}):", h.chains.len());
    let tips = chain_tips(h);
    for (c, (open, closed)) in h.chains.iter().zip(&tips) {
        let t = c.base.translation.vector * 1000.0;
        let closing = c.closing.map_or("does not close".to_string(), |cl| {
            format!(
                "closes with {} ({})",
                h.dofs[cl.dof].name,
                if cl.direction > 0.0 { "+" } else { "−" }
            )
        });
        let turned = match c.base.rotation.axis_angle() {
            Some((axis, angle)) => format!(
                ", turned {:.1}° about ({:.3}, {:.3}, {:.3})",
                angle.to_degrees(),
                axis.x,
                axis.y,
                axis.z
            ),
            None => String::new(),
        };
        let _ = writeln!(
            s,
            "  {}: base at ({:.1}, {:.1}, {:.1}) mm{turned}; {}",
            c.name, t.x, t.y, t.z, closing
        );
        for j in &c.joints {
            // "f1", "-grip + 45.0 mm", "0.3333·f1": no ratio of ±1, no offset of 0, and one
            // minus sign (ASCII, as in every number here).
            let name = &h.dofs[j.dof].name;
            let term = match j.ratio {
                1.0 => name.clone(),
                -1.0 => format!("-{name}"),
                r => format!("{}·{name}", closely(r, 4, trimmed)),
            };
            let coupling = if j.offset == 0.0 {
                term
            } else {
                let sign = if j.offset < 0.0 { "-" } else { "+" };
                let size = j.offset.abs();
                let shown = match j.kind {
                    JointKind::Revolute => format!("{}°", closely(size.to_degrees(), 1, fixed)),
                    JointKind::Prismatic => format!("{} mm", closely(size * 1e3, 1, fixed)),
                };
                format!("{term} {sign} {shown}")
            };
            let _ = writeln!(
                s,
                "    joint {:<16} {:<9} q = {:<20} θ {:.1}°, d {:.1} mm, a {:.1} mm, α {:.1}°; q in [{}, {}]",
                j.name,
                kind_name(j.kind),
                coupling,
                j.theta.to_degrees(),
                j.d * 1000.0,
                j.a * 1000.0,
                j.alpha.to_degrees(),
                fmt_value(j.kind, j.min),
                fmt_value(j.kind, j.max)
            );
        }
        for l in &c.links {
            let after = l.joint.map_or("-".to_string(), |j| c.joints[j].name.clone());
            let _ = writeln!(
                s,
                "    link  {:<22} after {:<16} {:<8} {}",
                l.name,
                after,
                l.material,
                pieces(l)
            );
        }
        let mm = |p: &Point3<f64>| {
            let v = p.coords * 1e3;
            format!("({}, {}, {}) mm", fixed(v.x, 1), fixed(v.y, 1), fixed(v.z, 1))
        };
        let last = c.joints.last().map_or("the base".to_string(), |j| format!("`{}`", j.name));
        let reach = match closed {
            Some(closed) => format!("{} open, {} closed", mm(open), mm(closed)),
            None => mm(open),
        };
        let _ = writeln!(s, "    tip   (frame after {last}, palm frame) at {reach}");
    }
    for w in &h.warnings {
        let _ = writeln!(s, "warning: {w}");
    }
    s
}

fn bounds(o: &Object) -> ([f64; 3], [f64; 3]) {
    let aabb = o.mesh.local_aabb();
    (aabb.mins.coords.into(), aabb.maxs.coords.into())
}

/// The JSON form of an object (SI units: m, m³, kg).
pub fn object_json(o: &Object) -> Value {
    let c = o.center_of_mass;
    let (lo, hi) = bounds(o);
    json!({
        "kind": "object",
        "name": o.name,
        "path": o.path.display().to_string(),
        "material": o.material,
        "volume": o.volume,
        "mass": o.mass,
        "center_of_mass": [c.x, c.y, c.z],
        "max_radius": o.max_radius,
        "triangles": o.triangles(),
        "vertices": o.mesh.vertices().len(),
        "closed": o.closed,
        "bounds": { "min": lo, "max": hi },
        "warnings": o.warnings,
    })
}

/// The readable summary of an object.
pub fn object_text(o: &Object) -> String {
    let mut s = String::new();
    let c = o.center_of_mass;
    let (lo, hi) = bounds(o);
    let _ = writeln!(s, "object: {} ({})", o.name, o.path.display());
    let _ = writeln!(s, "  material        {}", o.material);
    let _ = writeln!(
        s,
        "  triangles       {} ({} vertices), {}",
        o.triangles(),
        o.mesh.vertices().len(),
        if o.closed { "closed" } else { "NOT closed" }
    );
    let _ = writeln!(s, "  volume          {:.6e} m³", o.volume);
    // Four decimals for everyday masses, four significant digits for small and huge ones (a 1 mm
    // cube, a mesh in millimetres read as metres).
    let mass = if (0.01..1e6).contains(&o.mass) {
        format!("{:.4}", o.mass)
    } else {
        format!("{:.4e}", o.mass)
    };
    let _ = writeln!(s, "  mass            {mass} kg");
    // Lengths in fixed decimals for objects of a millimetre to a kilometre, otherwise with four
    // significant digits (a 2 µm object would read 0.00000 throughout).
    let everyday = (1e-3..1e3).contains(&o.max_radius);
    let length = |x: f64, decimals: usize| {
        if everyday {
            fixed(x, decimals)
        } else if x.abs() < o.max_radius * 1e-9 {
            "0".to_string() // no "-1.2e-22" for a coordinate that is 0 to rounding
        } else {
            format!("{x:.3e}")
        }
    };
    let _ = writeln!(
        s,
        "  centre of mass  ({}, {}, {}) m",
        length(c.x, 5),
        length(c.y, 5),
        length(c.z, 5)
    );
    let _ = writeln!(s, "  max radius ρ    {} m", length(o.max_radius, 5));
    let _ = writeln!(
        s,
        "  bounds          x {}…{}, y {}…{}, z {}…{} m",
        length(lo[0], 4),
        length(hi[0], 4),
        length(lo[1], 4),
        length(hi[1], 4),
        length(lo[2], 4),
        length(hi[2], 4)
    );
    for w in &o.warnings {
        let _ = writeln!(s, "  warning: {w}");
    }
    s
}
