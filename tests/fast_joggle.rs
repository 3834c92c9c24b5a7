//! Real grasp wrench sets on which the fast method's first EPA run gives up, and its joggled
//! retry answers: the result must be the full hull's ε, a support value of the original
//! wrenches, obtained without building the hull, and the same for a shuffled copy.
//!
//! - `epa_folded_polytope.json` (48 wrenches): met by Nelder–Mead from `starts/barrett-box.toml`.
//!   EPA's polytope folded: the closest facet's support point was already one of its vertices.
//! - `epa_open_horizon.json` (88 wrenches): met by Nelder–Mead from `starts/paper-barrett-1.toml`
//!   (the main job of the README). A horizon did not close.
//!
//! Both were found with EPA starting from the pivots of the rank check, as it does now; the
//! earlier fixtures, met when it started from GJK's last corral, no longer make it give up.
//!
//! The files hold the wrenches as written by serde_json (round-trip exact), so the sets do not
//! move when the contact code changes.

use grasp_opt::quality::fast::{boundary_distance, evaluate_wrenches};
use grasp_opt::quality::{self, QualityOptions};
use nalgebra::Vector6;

type V6 = Vector6<f64>;

fn load(name: &str) -> Vec<V6> {
    let path = format!("{}/tests/data/{name}", env!("CARGO_MANIFEST_DIR"));
    let rows: Vec<[f64; 6]> =
        serde_json::from_str(&std::fs::read_to_string(&path).expect("fixture")).expect("json");
    rows.iter().map(|r| V6::from_column_slice(r)).collect()
}

fn support(w: &[V6], u: &V6) -> f64 {
    w.iter().map(|x| u.dot(x)).fold(f64::NEG_INFINITY, f64::max)
}

fn check(name: &str) {
    let w = load(name);
    let fast = boundary_distance(&w);
    let hull = quality::evaluate_wrenches(&w, &QualityOptions { compute_volume: false });
    assert!(hull.force_closure, "{name}: {hull:?}");
    assert!(fast.joggle > 0.0, "{name}: the first EPA run did not give up: {fast:?}");
    assert_eq!(fast.reason, None, "{name}");
    assert!(fast.force_closure, "{name}");
    // A support value of the original wrenches, hence an upper bound of the true ε.
    assert_eq!(fast.signed_distance, support(&w, &fast.worst_wrench), "{name}");
    assert!((fast.worst_wrench.norm() - 1.0).abs() < 1e-12, "{name}");
    let relative = (fast.signed_distance - hull.epsilon) / hull.epsilon;
    assert!(relative.abs() <= 1e-8, "{name}: fast {} hull {}", fast.signed_distance, hull.epsilon);

    // What the tool reports comes from the retry, not from a hull (which would count facets).
    let reported = evaluate_wrenches(&w);
    assert_eq!(reported.facets, 0, "{name}");
    assert_eq!(reported.epsilon, fast.signed_distance, "{name}");
    // And it says that a joggled copy answered.
    assert_eq!(reported.joggle, fast.joggle, "{name}");

    // A shuffled copy (reversed, then the even positions before the odd ones) gives the same ε.
    let reversed: Vec<V6> = w.iter().rev().copied().collect();
    let shuffled: Vec<V6> =
        reversed.iter().step_by(2).chain(reversed.iter().skip(1).step_by(2)).copied().collect();
    let again = evaluate_wrenches(&shuffled).epsilon;
    assert!((again - hull.epsilon).abs() <= 1e-8 * hull.epsilon, "{name}: shuffled {again}");
}

#[test]
fn a_folded_epa_polytope_is_settled_by_a_joggled_retry() {
    check("epa_folded_polytope.json");
}

#[test]
fn an_open_epa_horizon_is_settled_by_a_joggled_retry() {
    check("epa_open_horizon.json");
}

/// Four μ = 0.5 contacts pressing ±x at x = ±1, offset by 1.5e-9 along y or z (a review's set):
/// the support along τx is 7.5e-10, below the force-closure tolerance, so ε is too. The hull
/// needs a joggle of 1e-9 there and then reported force closure with ε 1.06e-9, above that
/// bound; a joggled answer within its margin of the tolerance is now not taken as force
/// closure, and the fast method's verdict (a flat set) stands for both.
#[test]
fn a_joggled_answer_near_the_tolerance_is_not_force_closure() {
    let d = 1.5e-9;
    let contact = |p: [f64; 3], n: [f64; 3]| grasp_opt::contact_set::PointContact {
        position: nalgebra::Point3::from(p),
        normal: nalgebra::Vector3::from(n),
        mu: 0.5,
        tangent: None,
    };
    let set = grasp_opt::contact_set::ContactSet {
        contacts: vec![
            contact([1.0, d, 0.0], [-1.0, 0.0, 0.0]),
            contact([-1.0, -d, 0.0], [1.0, 0.0, 0.0]),
            contact([1.0, 0.0, d], [-1.0, 0.0, 0.0]),
            contact([-1.0, 0.0, -d], [1.0, 0.0, 0.0]),
        ],
        cone_edges: 8,
        torque_origin: nalgebra::Point3::origin(),
        torque_radius: 1.0,
    };
    let w = quality::primitive_wrenches(&set);
    let tau_x = V6::new(0.0, 0.0, 0.0, 1.0, 0.0, 0.0);
    assert!(support(&w, &tau_x) < quality::FORCE_CLOSURE_TOLERANCE);
    let hull = quality::Hull::new(&w).expect("a 6-D hull");
    assert!(hull.joggle() > 0.0, "the set no longer needs a joggle");
    let full = quality::evaluate_wrenches(&w, &QualityOptions::default());
    let fast = evaluate_wrenches(&w);
    for q in [&full, &fast] {
        assert!(!q.force_closure, "{q:?}");
        assert_eq!(q.epsilon, 0.0);
    }
}
