//! `grasp-opt eval`: evaluate one grasp.

use crate::contact::locate::{Configuration, ContactSearch, LocatorState, MAX_STAGE_SAMPLES};
use crate::evaluate::{evaluate, Evaluation};
use crate::model::grasp::GraspFile;
use crate::quality::QualityOptions;
use crate::text::{count, fixed, quality_value, signed_fixed, wrench};
use crate::Result;
use std::collections::BTreeMap;
use std::path::PathBuf;

/// Arguments of `grasp-opt eval`.
#[derive(Debug, clap::Args)]
pub struct EvalArgs {
    /// A grasp or start file (TOML): hand, object, wrist pose and the non-closing DOF values.
    pub grasp: PathBuf,
    /// Print one JSON object (with `contact_set` in the format `grasp-opt quality --contacts` reads).
    #[arg(long)]
    pub json: bool,
    /// Contact search; warm and cold give the same result here (there is no previous pose).
    #[arg(long, value_enum, default_value_t = ContactSearch::Warm)]
    pub contact_search: ContactSearch,
}

/// Runs `grasp-opt eval`.
pub fn run(args: &EvalArgs) -> Result<()> {
    let grasp = super::load_grasp(&args.grasp)?;
    let e = evaluate(
        &grasp,
        &grasp.config,
        args.contact_search,
        &QualityOptions::default(),
        &mut LocatorState::default(),
    );
    let text = if args.json {
        super::json_text(&to_json(&grasp, &grasp.config, &e))
    } else {
        to_text(&grasp, &grasp.config, &e)
    };
    super::print_out(&text)
}

/// Each DOF's value (rad or m) by name: `values` are `hand`'s DOFs in file order.
pub fn dofs_by_name(hand: &crate::model::Hand, values: &[f64]) -> BTreeMap<String, f64> {
    hand.dofs.iter().zip(values).map(|(d, v)| (d.name.clone(), *v)).collect()
}

/// The JSON form of an evaluation at `config` (shared by `eval --json` and the optimiser's
/// report).
pub fn to_json(grasp: &GraspFile, config: &Configuration, e: &Evaluation) -> serde_json::Value {
    let dofs = dofs_by_name(&grasp.hand, &e.located.dofs);
    let contacts: Vec<serde_json::Value> = e
        .analysis
        .contacts
        .iter()
        .map(|c| {
            serde_json::json!({
                "link": c.link,
                "kind": c.kind,
                "points": c.points.iter().map(|p| [p.x, p.y, p.z]).collect::<Vec<_>>(),
                "normal": [c.normal.x, c.normal.y, c.normal.z],
                "mu": c.mu,
            })
        })
        .collect();
    let fingers: Vec<serde_json::Value> = e
        .located
        .fingers
        .iter()
        .map(|f| {
            let chain = &grasp.hand.chains[f.chain];
            serde_json::json!({
                "chain": chain.name,
                "stopped_by": f.stopped_by.iter().map(|&k| &chain.links[k].name).collect::<Vec<_>>(),
                "reached_limit": f.reached_limit,
                "unconverged": f.unconverged,
                "stop": f.stop,
            })
        })
        .collect();
    serde_json::json!({
        "hand": grasp.hand.name,
        "object": grasp.object.name,
        "feasible": e.located.infeasible.is_none(),
        "dofs": dofs,
        "joints": e.located.joints,
        "fingers": fingers,
        "link_overlaps": e.link_overlaps(&grasp.hand, &config.wrist),
        "contacts": contacts,
        "contact_set": e.contact_set.to_json(),
        "force_closure": e.quality.force_closure,
        "epsilon": e.quality.epsilon,
        "volume": e.quality.volume,
        "signed_distance": e.quality.signed_distance,
        "worst_wrench": e.quality.worst_wrench,
        "facets": e.quality.facets,
        "reason": e.quality.reason,
        "joggle": e.quality.joggle,
        "clearance_queries": e.located.queries,
        "locate_ms": e.locate_time.as_secs_f64() * 1e3,
        "quality_ms": e.quality_time.as_secs_f64() * 1e3,
    })
}

/// The readable form of an evaluation at `config`.
pub fn to_text(grasp: &GraspFile, config: &Configuration, e: &Evaluation) -> String {
    use std::fmt::Write;
    let mut out = String::new();
    let _ = writeln!(out, "{} on {}", grasp.hand.name, grasp.object.name);
    if let Some(reason) = &e.located.infeasible {
        let _ = writeln!(
            out,
            "infeasible: {reason} (the pose is not analysed: the fingers are left open and no \
             contact is sought)"
        );
    }
    let _ = writeln!(out, "DOF values (deg / mm):");
    for (i, (d, v)) in grasp.hand.dofs.iter().zip(&e.located.dofs).enumerate() {
        let shown = |v: f64| match grasp.hand.dof_kind(i) {
            crate::model::JointKind::Revolute => format!("{:>9}°", fixed(v.to_degrees(), 3)),
            crate::model::JointKind::Prismatic => format!("{:>9} mm", fixed(v * 1e3, 3)),
        };
        // A DOF that closes several chains shows one value; with breakaway each chain keeps its
        // own stop, so those are shown beside it where they differ.
        let chains: Vec<_> = e
            .located
            .fingers
            .iter()
            .filter(|f| grasp.hand.chains[f.chain].closing.is_some_and(|c| c.dof == i))
            .collect();
        let own = if chains.len() > 1 && chains.iter().any(|f| shown(f.stop) != shown(*v)) {
            let each: Vec<String> = chains
                .iter()
                .map(|f| format!("{} {}", grasp.hand.chains[f.chain].name, shown(f.stop).trim()))
                .collect();
            format!("  (stops: {})", each.join(", "))
        } else {
            String::new()
        };
        let _ = writeln!(out, "  {:<12} {}{own}", d.name, shown(*v));
    }
    // A finger that broke away holds its earlier joints where they touched, so its DOF value
    // (grasp 1's f1 139.970°) is not what they show (its proximal joint stopped at 111.8°).
    for f in &e.located.fingers {
        let chain = &grasp.hand.chains[f.chain];
        let Some(closing) = chain.closing else { continue };
        let mut dofs = e.located.dofs.clone();
        dofs[closing.dof] = f.stop;
        let coupled = &crate::kinematics::joint_values(&grasp.hand, &dofs)[f.chain];
        let held = &e.located.joints[f.chain];
        if coupled.iter().zip(held).all(|(a, b)| (a - b).abs() <= 1e-9) {
            continue;
        }
        let each: Vec<String> = chain
            .joints
            .iter()
            .zip(held)
            .map(|(j, &q)| match j.kind {
                crate::model::JointKind::Revolute => {
                    format!("{} {}°", j.name, fixed(q.to_degrees(), 1))
                }
                crate::model::JointKind::Prismatic => {
                    format!("{} {} mm", j.name, fixed(q * 1e3, 1))
                }
            })
            .collect();
        let _ = writeln!(out, "  {} broke away: joints {}", chain.name, each.join(", "));
    }
    for f in &e.located.fingers {
        let chain = &grasp.hand.chains[f.chain].name;
        if f.unconverged {
            let _ = writeln!(
                out,
                "  note: {chain}'s search took its {MAX_STAGE_SAMPLES} clearance samples without \
                 converging; its stop is where they ended"
            );
        } else if f.reached_limit && e.located.infeasible.is_none() {
            let links = &grasp.hand.chains[f.chain].links;
            let _ = match f.stopped_by.last() {
                None => writeln!(out, "  note: {chain} closed to its limit without touching"),
                Some(&k) => writeln!(
                    out,
                    "  note: {chain}'s later joints closed to their limit without touching, after \
                     `{}` touched",
                    links[k].name
                ),
            };
        }
    }
    let overlaps = e.link_overlaps(&grasp.hand, &config.wrist);
    if !overlaps.is_empty() {
        let _ = writeln!(
            out,
            "  note: links overlap (the hand is not checked against itself: each finger closes \
             against the object alone):"
        );
        for o in &overlaps {
            let _ = writeln!(out, "        {o}");
        }
    }
    let _ = writeln!(
        out,
        "contacts ({}, {}):",
        count(e.analysis.contacts.len(), "patch", "patches"),
        count(e.contact_set.contacts.len(), "point", "points")
    );
    for c in &e.analysis.contacts {
        let _ = writeln!(
            out,
            "  {:<14} {:<5} μ={:.2} normal=({}, {}, {})",
            c.link,
            format!("{:?}", c.kind).to_lowercase(),
            c.mu,
            signed_fixed(c.normal.x, 3),
            signed_fixed(c.normal.y, 3),
            signed_fixed(c.normal.z, 3)
        );
        for p in &c.points {
            let _ = writeln!(
                out,
                "      at ({:>8}, {:>8}, {:>8}) mm",
                fixed(p.x * 1e3, 2),
                fixed(p.y * 1e3, 2),
                fixed(p.z * 1e3, 2)
            );
        }
    }
    let q = &e.quality;
    let _ = writeln!(out, "force closure:    {}", if q.force_closure { "yes" } else { "no" });
    let _ = writeln!(out, "epsilon:          {}", quality_value(q.epsilon));
    let _ = writeln!(out, "volume:           {}", quality_value(q.volume));
    let _ = writeln!(out, "signed distance:  {}", quality_value(q.signed_distance));
    let _ = writeln!(
        out,
        "worst wrench:     {}  (force | torque/ρ; resisting −u is hardest)",
        wrench(&q.worst_wrench)
    );
    if let Some(r) = &q.reason {
        let _ = writeln!(out, "reason:           {r}");
    }
    let _ = writeln!(
        out,
        "time:             locate {:.2} ms ({}), quality {:.2} ms",
        e.locate_time.as_secs_f64() * 1e3,
        count(e.located.queries, "clearance query", "clearance queries"),
        e.quality_time.as_secs_f64() * 1e3
    );
    out
}
