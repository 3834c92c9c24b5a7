//! docs/REFERENCE.md's "Values for tests" through the fast boundary distance.

mod common;

use common::wrench_sets::{cross_polytope, hypercube, pyramid_wrenches, Contact, V6};
use grasp_opt::quality::fast::boundary_distance;
use nalgebra::Vector3;

fn h(w: &[V6], u: &V6) -> f64 {
    w.iter().map(|x| u.dot(x)).fold(f64::NEG_INFINITY, f64::max)
}

#[test]
fn fast_cross_polytope_epsilon() {
    let w = cross_polytope();
    let r = boundary_distance(&w);
    assert!((r.signed_distance - 1.0 / 6f64.sqrt()).abs() < 1e-12, "{r:?}");
    assert!(r.force_closure && r.reason.is_none());
    for c in r.worst_wrench.iter() {
        assert!((c.abs() - 1.0 / 6f64.sqrt()).abs() < 1e-9, "{r:?}");
    }
}

#[test]
fn fast_hypercube_epsilon() {
    let w = hypercube();
    let r = boundary_distance(&w);
    assert!((r.signed_distance - 1.0).abs() < 1e-12, "{r:?}");
    assert!(r.force_closure);
    // The worst direction is a coordinate axis.
    let max = r.worst_wrench.iter().map(|c| c.abs()).fold(0.0, f64::max);
    assert!((max - 1.0).abs() < 1e-9, "{r:?}");
}

#[test]
fn fast_three_equator_contacts() {
    let contacts: Vec<Contact> = [0.0f64, 120.0, 240.0]
        .iter()
        .map(|deg| {
            let a = deg.to_radians();
            let p = Vector3::new(a.cos(), a.sin(), 0.0);
            Contact { p, n: -p, mu: 0.5 }
        })
        .collect();
    let w = pyramid_wrenches(&contacts, 8, Vector3::zeros(), 1.0);
    let r = boundary_distance(&w);
    assert!((r.signed_distance - 0.275925).abs() < 1e-6, "{r:?}");
    assert!(r.force_closure);
    assert!((h(&w, &r.worst_wrench) - r.signed_distance).abs() < 1e-12);
}

#[test]
fn fast_six_cube_face_contacts() {
    let mut contacts = Vec::new();
    for axis in 0..3 {
        for sign in [1.0, -1.0] {
            let mut p = Vector3::zeros();
            p[axis] = 0.05 * sign;
            contacts.push(Contact { p, n: -p.normalize(), mu: 0.5 });
        }
    }
    let w = pyramid_wrenches(&contacts, 8, Vector3::zeros(), 0.05);
    let r = boundary_distance(&w);
    assert!((r.signed_distance - 0.408248).abs() < 1e-6, "{r:?}");
    assert!(r.force_closure);
}

#[test]
fn fast_two_antipodal_contacts_not_force_closure() {
    let contacts = [
        Contact { p: Vector3::new(1.0, 0.0, 0.0), n: Vector3::new(-1.0, 0.0, 0.0), mu: 0.5 },
        Contact { p: Vector3::new(-1.0, 0.0, 0.0), n: Vector3::new(1.0, 0.0, 0.0), mu: 0.5 },
    ];
    let w = pyramid_wrenches(&contacts, 8, Vector3::zeros(), 1.0);
    let r = boundary_distance(&w);
    assert!(!r.force_closure, "{r:?}");
    assert_eq!(r.signed_distance, 0.0, "{r:?}");
    let reason = r.reason.as_deref().unwrap_or("");
    assert!(reason.contains("5 of 6"), "{r:?}");
    // The worst direction is the missing one: torque about the contact axis.
    assert!((r.worst_wrench[3].abs() - 1.0).abs() < 1e-9, "{r:?}");
    assert!(h(&w, &r.worst_wrench).abs() < 1e-12);
}

#[test]
fn fast_empty_input() {
    let r = boundary_distance(&[]);
    assert!(!r.force_closure);
    assert_eq!(r.reason.as_deref(), Some("no wrenches"));
    assert!(r.signed_distance.is_finite());
}
