//! How many constructions the 6-D hull of each paper grasp's wrench set takes ([`Hull::attempts`]):
//! 1 when the plain construction validates, more when it is rebuilt on joggled points.
//!
//! Grasps 1, 3 and 4 (DLR) are known to need rebuilds: on grasps 1 and 3 the plain construction
//! stops at a pinched horizon and the first joggle (1e-10) fails too, so the hull is built three
//! times; the DLR's takes four (joggle 1e-8). It took two while a palm line's ends were listed
//! in the other order, which rounding in the 2-D hull's sort decides (the line runs across the
//! sort's first axis): the set is that close to degenerate. Their wrench sets are nearly
//! degenerate: two Barrett fingers on one edge of the phone stop one grid step apart, so their
//! distal normals differ by about 3e-7 rad, and many facets are thinner than 1e-7.

use grasp_opt::contact::locate::{ContactSearch, LocatorState};
use grasp_opt::evaluate::evaluate;
use grasp_opt::model::grasp::GraspFile;
use grasp_opt::quality::{primitive_wrenches, Hull, HullOptions, QualityOptions};
use std::path::Path;

/// The primitive wrenches of the contact set located at `starts/{name}.toml`.
fn wrenches(name: &str) -> Vec<nalgebra::Vector6<f64>> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("starts").join(format!("{name}.toml"));
    let grasp = GraspFile::load(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
    let mut state = LocatorState::default();
    let eps_only = QualityOptions { compute_volume: false };
    let e = evaluate(&grasp, &grasp.config, ContactSearch::Cold, &eps_only, &mut state);
    primitive_wrenches(&e.contact_set)
}

/// The hull of [`wrenches`].
fn hull(name: &str) -> Hull<6> {
    Hull::new(&wrenches(name)).unwrap_or_else(|err| panic!("{name}: {err}"))
}

fn assert_built_once(name: &str) {
    let h = hull(name);
    assert_eq!(h.attempts(), 1, "{name}: {} constructions (joggle {:e})", h.attempts(), h.joggle());
    assert_eq!(h.joggle(), 0.0, "{name}");
}

#[test]
fn grasp2_builds_without_joggling() {
    assert_built_once("paper-barrett-2");
}

#[test]
fn unstable_grasp_builds_without_joggling() {
    assert_built_once("paper-barrett-unstable");
}

/// Grasps 1, 3 and 4 are rebuilt today (see the module doc): each may take no more constructions
/// than it does now, so a regression fails and a fix passes (then tighten it to
/// [`assert_built_once`]).
fn assert_built_at_most(name: &str, known: usize) {
    let h = hull(name);
    assert!(h.attempts() <= known, "{name}: {} constructions, known {known}", h.attempts());
}

#[test]
fn rebuilt_grasps_take_no_more_constructions_than_known() {
    assert_built_at_most("paper-barrett-1", 3);
    assert_built_at_most("paper-barrett-3", 3);
    assert_built_at_most("paper-dlr-4", 4);
}

/// The counter counts constructions: a set that builds at once takes one, forcing the joggled
/// path skips the plain one, and refusing to joggle leaves only the plain one.
#[test]
fn attempts_count_constructions() {
    let w: Vec<nalgebra::Vector6<f64>> = (0..64)
        .map(|i| {
            let t = i as f64;
            nalgebra::Vector6::from_fn(|k, _| ((k as f64 + 1.0) * t * 0.7).sin())
        })
        .collect();
    let plain = Hull::new(&w).unwrap();
    assert_eq!(plain.attempts(), 1);
    let forced =
        Hull::with_options(&w, &HullOptions { always_joggle: true, ..Default::default() }).unwrap();
    assert!(forced.joggle() > 0.0);
    assert_eq!(forced.attempts(), 1);
    let plain_only = HullOptions { allow_joggle: false, ..Default::default() };
    assert_eq!(Hull::with_options(&w, &plain_only).unwrap().attempts(), 1);
    // Grasp 1 needs a joggle: without one, its plain construction is all there is, and fails.
    assert!(Hull::with_options(&wrenches("paper-barrett-1"), &plain_only).is_err());
}

/// The reported quality names the hull's joggle where ε is the fast method's and v the hull's:
/// grasp 4's hull is built on a copy joggled by 1e-10 (its second construction), and its
/// quality had said 0 (found by a review, whose Qhull `QJ` put the v of an earlier version of
/// the grasp's contacts, joggled by 1e-8, 1.6e-9 higher, relative).
#[test]
fn a_joggled_hulls_volume_reports_its_joggle() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("starts/paper-dlr-4.toml");
    let grasp = GraspFile::load(&path).expect("grasp 4");
    let mut state = LocatorState::default();
    let options = QualityOptions { compute_volume: true };
    let e = evaluate(&grasp, &grasp.config, ContactSearch::Cold, &options, &mut state);
    let h = hull("paper-dlr-4");
    assert!(h.joggle() > 0.0, "grasp 4's hull is built without a joggle now: tighten the tests");
    assert_eq!((e.quality.joggle, e.quality.volume), (h.joggle(), h.volume()));
}
