//! The paper's grasps on the phone (Miller & Allen 1999, docs/REFERENCE.md): their qualitative results.
//!
//! Paper: grasp 1 ε 0.258 v 0.849, grasp 2 ε 0.197 v 0.113, grasp 4 (DLR) ε 0.0966 v 0.0783; both
//! measures rank 1 > 2 > 4; the fig. 3 grasp is not force closure.
//!
//! Grasp 1 has the paper's palm plane contact and line contacts on the distal links (the
//! handset's middle section is a sheared prism, so a link lying along its sloping faces touches
//! them along an edge); grasp 4 the paper's two palm line contacts.

use grasp_opt::contact::analyse::ContactKind;
use grasp_opt::contact::locate::{ContactSearch, LocatorState};
use grasp_opt::evaluate::{evaluate, Evaluation};
use grasp_opt::model::grasp::GraspFile;
use grasp_opt::quality::QualityOptions;
use std::path::Path;

fn eval(name: &str) -> Evaluation {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("starts").join(name);
    let grasp = GraspFile::load(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
    let mut state = LocatorState::default();
    let e = evaluate(
        &grasp,
        &grasp.config,
        ContactSearch::Cold,
        &QualityOptions::default(),
        &mut state,
    );
    assert!(e.located.infeasible.is_none(), "{name}: {:?}", e.located.infeasible);
    eprintln!(
        "{name}: force closure {}, ε {:.4}, v {:.4}, contacts {:?}",
        e.quality.force_closure,
        e.quality.epsilon,
        e.quality.volume,
        e.analysis.contacts.iter().map(|c| (c.link.as_str(), c.kind)).collect::<Vec<_>>()
    );
    e
}

#[test]
fn grasps_rank_one_two_four_in_epsilon_and_volume() {
    let g1 = eval("paper-barrett-1.toml");
    let g2 = eval("paper-barrett-2.toml");
    let g4 = eval("paper-dlr-4.toml");
    for (name, g) in [("1", &g1), ("2", &g2), ("4", &g4)] {
        assert!(g.quality.force_closure, "grasp {name} is not force closure");
    }
    let (q1, q2, q4) = (&g1.quality, &g2.quality, &g4.quality);
    assert!(q1.epsilon > q2.epsilon, "ε: grasp 1 {} ≤ grasp 2 {}", q1.epsilon, q2.epsilon);
    assert!(q2.epsilon > q4.epsilon, "ε: grasp 2 {} ≤ grasp 4 {}", q2.epsilon, q4.epsilon);
    assert!(q1.volume > q2.volume, "v: grasp 1 {} ≤ grasp 2 {}", q1.volume, q2.volume);
    assert!(q2.volume > q4.volume, "v: grasp 2 {} ≤ grasp 4 {}", q2.volume, q4.volume);
}

#[test]
fn fig3_grasp_is_not_force_closure() {
    let g = eval("paper-barrett-unstable.toml");
    assert!(!g.quality.force_closure);
    assert_eq!(g.quality.epsilon, 0.0);
    assert!(!g.analysis.contacts.is_empty(), "the fingertips should touch");
}

#[test]
fn grasp1_has_a_palm_plane_contact_and_distal_line_contacts() {
    let g = eval("paper-barrett-1.toml");
    let palm: Vec<_> = g.analysis.contacts.iter().filter(|c| c.chain.is_none()).collect();
    assert_eq!(palm.len(), 1, "one palm patch");
    assert_eq!(palm[0].kind, ContactKind::Plane);
    assert!(palm[0].points.len() >= 3);
    // Every finger touches the handset, its distal link along a line.
    for chain in 0..3 {
        let distal: Vec<_> = g
            .analysis
            .contacts
            .iter()
            .filter(|c| c.chain == Some(chain) && c.link.contains("distal"))
            .collect();
        assert!(!distal.is_empty(), "finger {chain}'s distal link does not touch");
        assert!(
            distal.iter().all(|c| c.kind == ContactKind::Line),
            "finger {chain}: {:?}",
            distal.iter().map(|c| c.kind).collect::<Vec<_>>()
        );
    }
}

/// The paper's grasp 4: "curved palm: two narrow line contacts; rounded fingertips: point contacts
/// on the other side". The palm's two outer facets touch the handset's face 104 mm apart, across
/// the trough; they were one plane patch of four corners, spanning the gap, when a link's points
/// were grouped by normal alone.
#[test]
fn grasp4_palm_lines_on_one_face_fingertip_points_on_the_other() {
    let g = eval("paper-dlr-4.toml");
    let palm: Vec<_> = g.analysis.contacts.iter().filter(|c| c.chain.is_none()).collect();
    assert_eq!(palm.len(), 2, "two palm patches: {palm:?}");
    for line in &palm {
        assert_eq!(line.kind, ContactKind::Line, "{:?}", line.points);
        let cos = line.normal.dot(&palm[0].normal);
        assert!(cos > 1.0 - 1e-9, "one face: cos {cos}");
    }
    let apart = palm[0].points.iter().all(|p| palm[1].points.iter().all(|q| (p - q).norm() > 0.1));
    assert!(apart, "the lines lie over 100 mm apart: {:?}", palm);
    let tips: Vec<_> = g.analysis.contacts.iter().filter(|c| c.link.contains("distal")).collect();
    assert!(tips.len() >= 2, "at least two fingertip contacts");
    for t in &tips {
        assert_eq!(t.kind, ContactKind::Point, "{}: rounded fingertips give points", t.link);
        // Opposite sides: the palm pushes one way, the fingertips the other.
        assert!(t.normal.dot(&palm[0].normal) < -0.9, "{} not opposite the palm", t.link);
    }
}
