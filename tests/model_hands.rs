//! The shipped hands' geometry: sizes, placement along the DH links, and convexity.

use std::path::PathBuf;

use grasp_opt::model::{Hand, JointKind, Link};
use nalgebra::Vector3;

fn hand(name: &str) -> Hand {
    Hand::load(&PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("hands").join(name))
        .unwrap_or_else(|e| panic!("{e}"))
}

/// Axis-aligned bounds of a link's pieces in the link frame (m).
fn bounds(l: &Link) -> (Vector3<f64>, Vector3<f64>) {
    let mut lo = Vector3::repeat(f64::INFINITY);
    let mut hi = Vector3::repeat(f64::NEG_INFINITY);
    for p in &l.pieces {
        for v in p.shape.points() {
            let w = (p.local * v).coords;
            lo = lo.inf(&w);
            hi = hi.sup(&w);
        }
    }
    (lo, hi)
}

#[test]
fn barrett_geometry() {
    let h = hand("barrett.toml");
    let (lo, hi) = bounds(&h.palm);
    assert!((hi.x - lo.x - 0.089).abs() < 1e-9, "palm 89 mm across");
    assert!(hi.z.abs() < 1e-9, "palm top face at z = 0");
    for c in &h.chains {
        for l in &c.links {
            let j = &c.joints[l.joint.unwrap()];
            let (lo, hi) = bounds(l);
            // The link lies along −x of its frame, from 0 back to −a.
            assert!(hi.x.abs() < 1e-9 && (lo.x + j.a).abs() < 1e-9, "{}: {lo:?} {hi:?}", l.name);
            assert!((hi.z - lo.z - 0.025).abs() < 0.004, "{} about 25 mm wide", l.name);
        }
    }
}

#[test]
fn dlr_geometry() {
    let h = hand("dlr.toml");
    // Curved (trough-shaped) faceted palm: the outer pieces rise above the inner ones.
    assert_eq!(h.palm.pieces.len(), 4);
    let tops: Vec<f64> = h
        .palm
        .pieces
        .iter()
        .map(|p| p.shape.points().iter().map(|v| (p.local * v).z).fold(f64::NEG_INFINITY, f64::max))
        .collect();
    assert!(tops[0] > tops[1] + 0.005 && tops[3] > tops[2] + 0.005, "{tops:?}");
    for c in &h.chains {
        let tip = c.links.last().unwrap();
        assert!(tip.pieces[0].shape.points().len() > 30, "rounded, faceted fingertip");
        let (lo, hi) = bounds(tip);
        assert!(hi.x.abs() < 1e-9 && (lo.x + 0.040).abs() < 1e-9, "{lo:?} {hi:?}");
    }
    // Fingers 39 mm apart.
    let xs: Vec<f64> = h.chains[1..].iter().map(|c| c.base.translation.x).collect();
    assert!((xs[1] - xs[0] - 0.039).abs() < 1e-12 && (xs[2] - xs[1] - 0.039).abs() < 1e-12);
}

#[test]
fn gripper_is_prismatic() {
    let h = hand("gripper.toml");
    assert_eq!(h.dof_kind(0), JointKind::Prismatic);
    let r: Vec<f64> = h.chains.iter().map(|c| c.joints[0].ratio).collect();
    assert_eq!(r, [1.0, -1.0]);
    // The jaw axis (z of each chain base) is the palm's x axis.
    for c in &h.chains {
        assert!((c.base.rotation * Vector3::z() - Vector3::x()).norm() < 1e-12);
        assert_eq!(c.links[0].material, "rubber");
    }
    assert_eq!(h.palm.material, "metal");
}
