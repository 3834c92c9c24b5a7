//! Tests of the contact locator on synthetic hands with known answers.

use super::locate::*;
use super::test_fixtures::*;
use nalgebra::{Isometry3, Vector3};
use rand::{Rng, SeedableRng};

fn config(wrist: Isometry3<f64>, dofs: usize) -> Configuration {
    Configuration { wrist, dofs: vec![0.0; dofs] }
}

/// Closes `hand` on `object` from the identity wrist pose with a fresh state.
fn locate_once(hand: &crate::model::Hand, object: &crate::model::Object) -> Located {
    locate(
        hand,
        object,
        &config(Isometry3::identity(), 1),
        &LocateOptions::default(),
        &mut LocatorState::default(),
    )
}

/// The bar's far upper corner (0.1, 0.005) reaches the plane y = 0.05 − threshold at
/// 0.1 sin q + 0.005 cos q = 0.0499: q = asin(0.0499 / r) − atan2(0.005, 0.1), r = |(0.1, 0.005)|.
#[test]
fn one_link_stops_at_the_analytic_angle() {
    let hand = one_link_hand();
    let object = box_object([-0.5, 0.05, -0.5], [0.5, 0.3, 0.5]);
    let located = locate_once(&hand, &object);
    let r = (0.1f64 * 0.1 + 0.005 * 0.005).sqrt();
    let expected = (0.0499 / r).asin() - 0.005f64.atan2(0.1);
    assert!(located.infeasible.is_none());
    assert!((located.dofs[0] - expected).abs() < 1e-6, "{} vs {expected}", located.dofs[0]);
    assert_eq!(located.fingers[0].stopped_by, vec![0]);
    assert!(located.queries < 40, "{} queries", located.queries);
}

/// A plate 0.2 mm thick across the sweep stops the finger: it is never stepped through.
#[test]
fn a_thin_plate_is_not_stepped_through() {
    let hand = one_link_hand();
    let object = box_object([0.02, 0.0499, -0.5], [0.5, 0.0501, 0.5]);
    let located = locate_once(&hand, &object);
    assert!(located.infeasible.is_none(), "{:?}", located.infeasible);
    assert_eq!(located.fingers[0].stopped_by, vec![0]);
    assert!(located.dofs[0] < 0.5, "{}", located.dofs[0]);
}

#[test]
fn a_finger_that_misses_reaches_its_limit() {
    let hand = one_link_hand();
    let object = box_object([0.3, 0.3, 0.3], [0.5, 0.5, 0.5]);
    let located = locate_once(&hand, &object);
    assert!(located.fingers[0].reached_limit);
    assert!(located.fingers[0].stopped_by.is_empty());
    assert!((located.dofs[0] - 2.0).abs() < 1e-12);
}

#[test]
fn a_palm_inside_the_object_is_infeasible() {
    let hand = one_link_hand();
    let object = box_object([-0.5, -0.5, -0.5], [0.5, 0.5, 0.5]);
    let located = locate_once(&hand, &object);
    let reason = located.infeasible.expect("infeasible");
    assert!(reason.contains("palm"), "{reason}");
}

#[test]
fn a_link_through_the_object_is_infeasible() {
    let hand = one_link_hand();
    let object = box_object([0.05, -0.02, -0.02], [0.08, 0.02, 0.02]);
    let located = locate_once(&hand, &object);
    let reason = located.infeasible.expect("infeasible");
    assert!(reason.contains("bar"), "{reason}");
}

/// A box over the proximal link's path: the proximal link stops, and with breakaway the distal
/// link closes on until it touches too; without breakaway it stays at the coupled value.
#[test]
fn breakaway_lets_the_distal_link_close_on() {
    let object = box_object([0.0, 0.03, -0.5], [0.04, 0.3, 0.5]);
    let with = locate_once(&two_link_hand(true), &object);
    let without = locate_once(&two_link_hand(false), &object);
    assert_eq!(without.fingers[0].stopped_by, vec![0]);
    assert_eq!(with.fingers[0].stopped_by[0], 0);
    assert!(
        (with.joints[0][0] - without.joints[0][0]).abs() < 1e-9,
        "proximal joint stops at the same angle"
    );
    assert!(
        with.joints[0][1] > without.joints[0][1] + 0.1,
        "distal closes on: {:?} vs {:?}",
        with.joints,
        without.joints
    );
    assert!(
        (without.joints[0][1] - without.joints[0][0] / 3.0).abs() < 1e-12,
        "coupled without breakaway"
    );
}

/// Warm search over a random walk of small wrist steps gives the cold answer with fewer queries,
/// including steps that bring the object closer so the contact comes earlier.
#[test]
fn warm_search_matches_cold_with_fewer_queries() {
    let hand = two_link_hand(true);
    let object = box_object([-0.02, 0.06, -0.5], [0.2, 0.3, 0.5]);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let mut warm_state = LocatorState::default();
    let mut wrist = Isometry3::identity();
    let warm = LocateOptions::default();
    let cold = LocateOptions { search: ContactSearch::Cold, ..warm };
    let (mut warm_queries, mut cold_queries) = (0, 0);
    for step in 0..60 {
        let t = Vector3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        ) * 1e-4;
        let r = Vector3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        ) * 1e-3;
        wrist = Isometry3::new(t, r) * wrist;
        let c = config(wrist, 1);
        let a = locate(&hand, &object, &c, &warm, &mut warm_state);
        let b = locate(&hand, &object, &c, &cold, &mut LocatorState::default());
        for (ja, jb) in a.joints[0].iter().zip(&b.joints[0]) {
            assert!((ja - jb).abs() < 1e-6, "step {step}: warm {:?} cold {:?}", a.joints, b.joints);
        }
        assert_eq!(a.fingers, b.fingers, "step {step}");
        if step > 0 {
            warm_queries += a.queries;
            cold_queries += b.queries;
        }
    }
    eprintln!("warm {warm_queries} cold {cold_queries}");
    // On this flat box the cold search converges in about four probes per stage, so warm (about
    // two) saves less than on the phone: measured 258 against 489.
    assert!(warm_queries * 3 < cold_queries * 2, "warm {warm_queries} cold {cold_queries}");
}

use super::analyse::{analyse, AnalyseOptions, ContactKind};

/// The contacts of `located` (from the identity wrist pose) with the built-in friction table.
fn analyse_located(
    hand: &crate::model::Hand,
    object: &crate::model::Object,
    located: &Located,
) -> super::analyse::Analysis {
    let wrist = Isometry3::identity();
    let materials = crate::model::MaterialTable::builtin();
    analyse(hand, object, &wrist, &located.joints, &materials, &analyse_options())
}

fn analyse_options() -> AnalyseOptions {
    AnalyseOptions {
        threshold: DEFAULT_THRESHOLD,
        prediction: DEFAULT_THRESHOLD + 1e-6,
        merge_distance: 1e-3,
    }
}

/// The bar closes onto the plane y = 0.05 and touches it with its far edge: a line contact
/// with the face normal +y (into the object), at x ≈ 0.1 along the bar.
#[test]
fn an_edge_on_a_face_is_a_line_contact_with_the_face_normal() {
    let hand = one_link_hand();
    let object = box_object([-0.5, 0.05, -0.5], [0.5, 0.3, 0.5]);
    let located = locate_once(&hand, &object);
    let analysis = analyse_located(&hand, &object, &located);
    assert_eq!(analysis.contacts.len(), 1, "{analysis:?}");
    let contact = &analysis.contacts[0];
    assert_eq!(contact.kind, ContactKind::Line);
    assert!((contact.normal - Vector3::y()).norm() < 1e-6, "{:?}", contact.normal);
    for p in &contact.points {
        assert!((p.y - 0.05).abs() < 1e-9 && (p.coords.xy().norm() - 0.1).abs() < 1e-3, "{p:?}");
    }
    assert!(
        (contact.points[0].z - contact.points[1].z).abs() > 9e-3,
        "the two ends of the 10 mm edge"
    );
}

/// The palm's lower face 50 µm above a box: a plane contact with four corners, normal −z.
#[test]
fn a_face_on_a_face_is_a_plane_contact() {
    let hand = one_link_hand();
    let object = box_object([-0.5, -0.5, -0.3], [0.5, 0.5, -0.01505]);
    let located = locate_once(&hand, &object);
    assert!(located.infeasible.is_none());
    let analysis = analyse_located(&hand, &object, &located);
    let palm: Vec<_> = analysis.contacts.iter().filter(|c| c.link == "palm").collect();
    assert_eq!(palm.len(), 1, "{analysis:?}");
    assert_eq!(palm[0].kind, ContactKind::Plane);
    assert_eq!(palm[0].points.len(), 4);
    assert!((palm[0].normal + Vector3::z()).norm() < 1e-6);
    assert!((palm[0].mu - 0.2).abs() < 1e-12, "metal on plastic");
}

/// A three-link finger with breakaway whose second stage moves different joints from call to
/// call: left of x ≈ 15 mm the medial link stops first (the second stage closes the distal
/// joint), right of it the proximal link does (the second stage closes the medial and distal
/// joints). A warm walk across that boundary matches the cold search at every step. The warm
/// start must use only traces of a stage with the same moving joints: without that filter the
/// walk gives the same answers here, but the debug build's check that an old sample has one
/// margin per current link fails.
#[test]
fn warm_search_matches_cold_when_the_stages_change() {
    let chain = crate::model::Chain {
        name: "finger".into(),
        base: Isometry3::identity(),
        joints: vec![
            revolute("proximal", 0.05, 0, 1.0, (0.0, 2.5)),
            revolute("medial", 0.04, 0, 0.5, (0.0, 2.5)),
            revolute("distal", 0.03, 0, 0.3, (0.0, 2.5)),
        ],
        links: vec![bar("proximal", 0, 0.05), bar("medial", 1, 0.04), bar("distal", 2, 0.03)],
        closing: Some(crate::model::Closing { dof: 0, direction: 1.0 }),
    };
    let hand = hand(vec![dof("q", 0.0, 2.5, true)], vec![chain]);
    let object = box_object([0.03, 0.02, -0.5], [0.06, 0.3, 0.5]);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let mut warm_state = LocatorState::default();
    let warm = LocateOptions::default();
    let cold = LocateOptions { search: ContactSearch::Cold, ..warm };
    let mut first_stoppers = std::collections::BTreeSet::new();
    let mut x: f64 = 0.015;
    for step in 0..80 {
        x = (x + rng.random_range(-2e-3..2e-3)).clamp(0.008, 0.022);
        let turn = Vector3::new(0.0, 0.0, rng.random_range(-5e-3..5e-3));
        let c = config(Isometry3::new(Vector3::new(x, 0.0, 0.0), turn), 1);
        let a = locate(&hand, &object, &c, &warm, &mut warm_state);
        let b = locate(&hand, &object, &c, &cold, &mut LocatorState::default());
        assert_eq!(a.joints, b.joints, "step {step}");
        assert_eq!(a.fingers, b.fingers, "step {step}");
        first_stoppers.insert(b.fingers[0].stopped_by[0]);
    }
    assert_eq!(first_stoppers.len(), 2, "both stage structures occur: {first_stoppers:?}");
}
