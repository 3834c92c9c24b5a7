//! docs/REFERENCE.md "Values for tests", to 1e-6.

mod common;

use grasp_opt::contact_set::{ContactSet, PointContact};
use grasp_opt::quality::{evaluate, evaluate_wrenches, QualityOptions};
use nalgebra::{Point3, Vector3};

fn contact(p: [f64; 3], n: [f64; 3], mu: f64) -> PointContact {
    PointContact {
        position: Point3::from(p),
        normal: Vector3::from(n).normalize(),
        mu,
        tangent: None,
    }
}

fn set(contacts: Vec<PointContact>, rho: f64) -> ContactSet {
    ContactSet { cone_edges: 8, torque_origin: Point3::origin(), torque_radius: rho, contacts }
}

#[test]
fn cross_polytope() {
    let w = common::wrench_sets::cross_polytope();
    let q = evaluate_wrenches(&w, &QualityOptions::default());
    assert!(q.force_closure, "{q:?}");
    assert!((q.epsilon - 1.0 / 6f64.sqrt()).abs() < 1e-9, "{q:?}");
    assert!((q.volume - 64.0 / 720.0).abs() < 1e-12, "{q:?}");
    assert_eq!(q.facets, 64);
}

#[test]
fn hypercube() {
    let w = common::wrench_sets::hypercube();
    let q = evaluate_wrenches(&w, &QualityOptions::default());
    assert!(q.force_closure, "{q:?}");
    assert!((q.epsilon - 1.0).abs() < 1e-9, "{q:?}");
    assert!((q.volume - 64.0).abs() < 1e-9, "{q:?}");
}

#[test]
fn three_equator_contacts() {
    let cs: Vec<_> = (0..3)
        .map(|k| {
            let a = (k as f64) * 120f64.to_radians();
            let p = [a.cos(), a.sin(), 0.0];
            contact(p, [-p[0], -p[1], 0.0], 0.5)
        })
        .collect();
    let q = evaluate(&set(cs, 1.0), &QualityOptions::default());
    assert!(q.force_closure, "{q:?}");
    assert!((q.epsilon - 0.275925).abs() < 1e-6, "{q:?}");
    assert!((q.volume - 0.078880).abs() < 1e-6, "{q:?}");
}

/// One contact at the centre of each face of a cube of half-width 0.05 m centred at the origin,
/// pushing inward, all with friction `mu`.
fn cube_face_contacts(mu: f64) -> Vec<PointContact> {
    let mut cs = Vec::new();
    for i in 0..3 {
        for s in [-1.0, 1.0] {
            let mut p = [0.0; 3];
            p[i] = 0.05 * s;
            let mut n = [0.0; 3];
            n[i] = -s;
            cs.push(contact(p, n, mu));
        }
    }
    cs
}

#[test]
fn six_cube_contacts() {
    let q = evaluate(&set(cube_face_contacts(0.5), 0.05), &QualityOptions::default());
    assert!(q.force_closure, "{q:?}");
    assert!((q.epsilon - 0.408248).abs() < 1e-6, "{q:?}");
    assert!((q.volume - 0.598634).abs() < 1e-6, "{q:?}");
}

/// The six face-centre contacts with μ = 10 and a torque radius of 1e9 times the cube's
/// half-width: the torques shrink so much that ε is μ·√(2/3)/1e9 = 8.16e-9 (the support along a
/// torque diagonal, as the ρ = half-width set's 0.408248 with μ = 0.5 scaled by 20/1e9). Still
/// above the force-closure tolerance, and both methods must say so: the fast method used to count
/// a direction of the span only beyond 1e-9 of the spread (here about 14), so it called the set
/// flat.
#[test]
fn six_cube_contacts_with_tiny_torques_are_force_closure_by_both_methods() {
    let cs = set(cube_face_contacts(10.0), 0.05e9);
    let expected = 10.0 * (2.0f64 / 3.0).sqrt() / 1e9;
    let full = evaluate(&cs, &QualityOptions::default());
    let fast = grasp_opt::quality::fast::evaluate(&cs);
    for q in [&full, &fast] {
        assert!(q.force_closure, "{q:?}");
        assert!((q.epsilon - expected).abs() < 1e-6 * expected, "{} vs {expected}", q.epsilon);
    }
}

#[test]
fn two_antipodal_contacts() {
    let cs = vec![
        contact([1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], 0.5),
        contact([-1.0, 0.0, 0.0], [1.0, 0.0, 0.0], 0.5),
    ];
    let q = evaluate(&set(cs, 1.0), &QualityOptions::default());
    assert!(!q.force_closure);
    assert_eq!(q.epsilon, 0.0);
    assert_eq!(q.volume, 0.0);
    assert_eq!(q.signed_distance, 0.0);
    assert_eq!(q.reason.as_deref(), Some(grasp_opt::quality::flat_reason(5).as_str()), "{q:?}");
    // The worst direction is the torque about the axis through the contacts.
    assert!((q.worst_wrench[3].abs() - 1.0).abs() < 1e-9, "{q:?}");
}

#[test]
fn no_contacts() {
    let q = evaluate(&set(vec![], 1.0), &QualityOptions::default());
    assert!(!q.force_closure);
    assert_eq!(q.reason.as_deref(), Some("no contacts"));
}

/// Two contacts per side pressing ±x, the second of each pair 3e-8 from the first (μ = 0.7546):
/// a set so thin that the hull needs a joggle and its ε came out 1.1967e-8, 6.5 % above Qhull's
/// 1.1241181e-8 (a black-box cross-check with scipy, 2026-12-22), which the fast method
/// matches. Both are support values of the wrenches, so the full evaluation reports the smaller.
#[test]
fn a_thin_set_gets_the_smaller_of_the_two_support_values() {
    let mu = 0.7545976200622542;
    let cs = vec![
        contact([1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], mu),
        contact([1.0, 2.2859030613150246e-08, 1.9428451287404766e-08], [-1.0, 0.0, 0.0], mu),
        contact([-1.0, 0.0, 0.0], [1.0, 0.0, 0.0], mu),
        contact([-1.0, 4.329681370660751e-09, -2.9685920218658428e-08], [1.0, 0.0, 0.0], mu),
    ];
    let set = set(cs, 1.0);
    let qhull = 1.1241181348365132e-08;
    let full = evaluate(&set, &QualityOptions::default());
    let fast = grasp_opt::quality::fast::evaluate(&set);
    for q in [&full, &fast] {
        assert!(q.force_closure, "{q:?}");
        assert!((q.epsilon - qhull).abs() < 1e-6 * qhull, "{} vs Qhull's {qhull}", q.epsilon);
    }
}
