//! A palm put exactly on a face touches it: the pose is feasible and the palm is one plane
//! contact with the face's normal.
//! Pushed 1 µm into the face, the pose is infeasible. The box is 60 × 40 × 100 mm about the
//! origin; each hand's palm face is its frame's z = 0 plane (approach +z): the Barrett's 89 × 89
//! mm palm on the top, the gripper's 120 × 30 mm palm (jaws open at ±45 mm, clear of the box)
//! on the top and on a 60 × 100 mm side.

use grasp_opt::contact::analyse::ContactKind;
use grasp_opt::contact::locate::{ContactSearch, LocatorState};
use grasp_opt::evaluate::{evaluate, Evaluation};
use grasp_opt::model::grasp::GraspFile;
use grasp_opt::quality::QualityOptions;
use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use std::path::Path;

/// The start file's hand on the box with the palm frame at `wrist`.
fn eval_at(start: &str, wrist: Isometry3<f64>) -> Evaluation {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("starts").join(start);
    let grasp = GraspFile::load(&path).expect("start file");
    let mut config = grasp.config.clone();
    config.wrist = wrist;
    let mut state = LocatorState::default();
    evaluate(&grasp, &config, ContactSearch::Warm, &QualityOptions::default(), &mut state)
}

/// A face of the box: the palm frame's rotation that points the approach into it, the approach,
/// and the face's distance from the origin (m).
type Face = (UnitQuaternion<f64>, Vector3<f64>, f64);

/// Start files and the box faces their palm goes on: the top (z = 50 mm), a side (y = 20 mm).
fn cases() -> Vec<(&'static str, Face)> {
    let about_x = |deg: f64| UnitQuaternion::from_scaled_axis(Vector3::x() * deg.to_radians());
    let top = (about_x(180.0), -Vector3::z(), 0.05);
    let side = (about_x(90.0), -Vector3::y(), 0.02);
    vec![("barrett-box.toml", top), ("gripper-box.toml", top), ("gripper-box.toml", side)]
}

/// The palm frame on a face (see [`faces`]), `depth` (m) into it, turned by `yaw_deg` about the
/// face's normal.
fn palm_on_face(
    face: (UnitQuaternion<f64>, Vector3<f64>, f64),
    depth: f64,
    yaw_deg: f64,
) -> Isometry3<f64> {
    let (rotation, approach, offset) = face;
    let yaw = UnitQuaternion::from_scaled_axis(approach * yaw_deg.to_radians());
    Isometry3::from_parts((-approach * (offset - depth)).into(), yaw * rotation)
}

#[test]
fn a_palm_exactly_on_a_face_touches_it() {
    // The top (z = 50 mm) and a side (y = 20 mm), each at several turns about the face normal.
    for (start, face) in cases() {
        // Turns that keep the gripper's open jaws clear of the box.
        for yaw_deg in [0.0, 1.0, 3.0, 180.0] {
            let e = eval_at(start, palm_on_face(face, 0.0, yaw_deg));
            let at = format!("{start}, approach {:?}, turned {yaw_deg}°", face.1);
            assert!(e.located.infeasible.is_none(), "{at}: {:?}", e.located.infeasible);
            let palm: Vec<_> = e.analysis.contacts.iter().filter(|c| c.link == "palm").collect();
            assert_eq!(palm.len(), 1, "{at}: palm patches {palm:?}");
            assert_eq!(palm[0].kind, ContactKind::Plane, "{at}");
            assert!(palm[0].points.len() >= 4, "{at}: corners {:?}", palm[0].points);
            // The face's normal, into the box: the approach.
            let off = (palm[0].normal - face.1).norm();
            assert!(off < 1e-9, "{at}: normal {:?}", palm[0].normal);
        }
    }
}

#[test]
fn a_palm_a_micrometre_inside_a_face_penetrates() {
    for (start, face) in cases() {
        let e = eval_at(start, palm_on_face(face, 1e-6, 1.0));
        let reason = e.located.infeasible.unwrap_or_default();
        assert!(reason.contains("`palm` penetrates"), "{start}, {:?}: {reason:?}", face.1);
    }
}

/// The gripper's 120 × 30 mm palm on the box's 60 × 40 mm top, turned by 45° and by 135°: mirror
/// images, so their patches are mirror images too (x → −x), corner for corner within 1e-7 m;
/// and 5e-10 m into the top (within the touching depth) gives the same patch.
#[test]
fn a_turned_palm_on_a_face_has_the_overlap_as_its_patch() {
    let top = cases()[1].1;
    let corners = |yaw: f64, depth: f64| -> Vec<nalgebra::Point3<f64>> {
        let e = eval_at("gripper-box.toml", palm_on_face(top, depth, yaw));
        assert!(e.located.infeasible.is_none(), "turned {yaw}°: {:?}", e.located.infeasible);
        let palm: Vec<_> = e.analysis.contacts.iter().filter(|c| c.link == "palm").collect();
        assert_eq!(palm.len(), 1, "turned {yaw}°: {palm:?}");
        palm[0].points.clone()
    };
    let (a, b) = (corners(45.0, 0.0), corners(135.0, 0.0));
    assert_eq!(a.len(), b.len(), "{a:?} vs {b:?}");
    for p in &a {
        let mirrored = nalgebra::Point3::new(-p.x, p.y, p.z);
        let d = b.iter().map(|q| (q - mirrored).norm()).fold(f64::MAX, f64::min);
        assert!(d < 1e-7, "{p:?} has no mirror image in {b:?} ({d} m)");
    }
    let deeper = corners(45.0, 5e-10);
    assert_eq!(deeper.len(), a.len());
    for (p, q) in a.iter().zip(&deeper) {
        assert!((p - q).norm() < 1e-7, "{p:?} vs {q:?}");
    }
}

/// The gripper's open pads are at ±45 mm and the box's x faces at ±30 mm, so with the wrist
/// 15 mm along x one pad lies exactly on a face. It touches it on either side: a vertex of the
/// pad on the face once made the pad count as inside the box on one side only.
#[test]
fn an_open_pad_exactly_on_a_face_touches_it_on_either_side() {
    let upside_down = UnitQuaternion::from_scaled_axis(Vector3::x() * std::f64::consts::PI);
    let mut epsilons = Vec::new();
    for x in [-0.015, 0.015] {
        let wrist = Isometry3::from_parts(Vector3::new(x, 0.0, 0.065).into(), upside_down);
        let e = eval_at("gripper-box.toml", wrist);
        assert!(e.located.infeasible.is_none(), "x = {x}: {:?}", e.located.infeasible);
        assert!(e.quality.force_closure, "x = {x}: {:?}", e.quality.reason);
        epsilons.push(e.quality.epsilon);
    }
    assert!((epsilons[0] - epsilons[1]).abs() < 1e-9, "{epsilons:?}");
}
