//! Contact patches are the whole overlap, whatever the triangulation or the rounding.
//!
//! The shipped gripper's pads are 20 × 55 mm faces (palm y ±10 mm; 55 mm of their 60 mm length
//! reach over the box's top). Closed on the box, each lies flat on a box face that is split into
//! two triangles, so the patch must be that rectangle; on the can, each pad touches the cylinder
//! along a line over the can's height within the pad. A patch's corners come from the 2-D hull of
//! parry's per-triangle points, which once dropped a corner when rounding (1e-17 in one
//! coordinate) changed the sort order of the points on an edge: the box gave a pentagon and v
//! 2.2656, the can line stopped 36 mm short, and a turn of the wrist by 1e-7° gave the full
//! patches.

use grasp_opt::contact::analyse::ContactKind;
use grasp_opt::contact::locate::{ContactSearch, LocatorState};
use grasp_opt::evaluate::{evaluate, Evaluation};
use grasp_opt::model::grasp::GraspFile;
use grasp_opt::quality::QualityOptions;
use nalgebra::{Point3, UnitQuaternion, Vector3};
use std::path::Path;

/// Evaluates a start's seed with the wrist turned by `turn_deg` about `axis` (world frame).
fn eval_turned(name: &str, axis: Vector3<f64>, turn_deg: f64) -> Evaluation {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("starts").join(name);
    let grasp = GraspFile::load(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
    let mut config = grasp.config.clone();
    let turn = UnitQuaternion::from_scaled_axis(axis.normalize() * turn_deg.to_radians());
    config.wrist.rotation = turn * config.wrist.rotation;
    let mut state = LocatorState::default();
    evaluate(&grasp, &config, ContactSearch::Cold, &QualityOptions::default(), &mut state)
}

fn eval(name: &str) -> Evaluation {
    eval_turned(name, Vector3::x(), 0.0)
}

/// The kind and corners (mm) of `link`'s patch.
fn corners_mm(e: &Evaluation, link: &str) -> (ContactKind, Vec<Point3<f64>>) {
    let patch = e.analysis.contacts.iter().find(|c| c.link == link).expect(link);
    (patch.kind, patch.points.iter().map(|p| p * 1e3).collect())
}

/// As many corners as expected, each expected one within 1 µm of one of them.
fn assert_corners(actual: &[Point3<f64>], expected: &[[f64; 3]]) {
    assert_eq!(actual.len(), expected.len(), "corners {actual:?}, expected {expected:?}");
    for e in expected {
        let d = actual.iter().map(|a| (a - Point3::from(*e)).norm()).fold(f64::MAX, f64::min);
        assert!(d < 1e-3, "no corner near {e:?} mm (nearest {d} mm; all: {actual:?})");
    }
}

#[test]
fn gripper_pads_on_the_box_touch_over_their_whole_rectangle() {
    let e = eval("gripper-box.toml");
    for (link, x) in [("left pad", -30.0), ("right pad", 30.0)] {
        let (kind, corners) = corners_mm(&e, link);
        assert_eq!(kind, ContactKind::Plane, "{link}");
        let expected = [[x, -10.0, -5.0], [x, -10.0, 50.0], [x, 10.0, -5.0], [x, 10.0, 50.0]];
        assert_corners(&corners, &expected);
    }
}

#[test]
fn gripper_pads_on_the_can_touch_along_the_can_height_they_cover() {
    let e = eval("gripper-can.toml");
    for (link, x) in [("left pad", -33.0), ("right pad", 33.0)] {
        let (kind, corners) = corners_mm(&e, link);
        assert_eq!(kind, ContactKind::Line, "{link}");
        assert_corners(&corners, &[[x, 0.0, 60.0], [x, 0.0, 115.0]]);
    }
}

/// Every start's seed: ε and v change by at most 1e-5 (relative for v) when the wrist turns by
/// 1e-7° about any world axis. The turn itself moves the contacts by about 2e-10 m, but a finger
/// may stop one step of the locator's grid (2⁻²⁰ rad) earlier or later, about 1e-7 m of contact
/// motion on a 0.1 m finger, which moves ε by about 1e-6; a dropped patch corner moved v by 7 %.
#[test]
fn a_tiny_turn_of_the_wrist_changes_the_quality_only_slightly() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("starts");
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    for name in &names {
        let still = eval(name);
        for axis in [Vector3::x(), Vector3::y(), Vector3::z()] {
            let turned = eval_turned(name, axis, 1e-7);
            let (a, b) = (&still.quality, &turned.quality);
            assert!(
                (a.epsilon - b.epsilon).abs() < 1e-5,
                "{name}: ε {} vs {}",
                a.epsilon,
                b.epsilon
            );
            let dv = (a.volume - b.volume).abs();
            assert!(
                dv <= 1e-5 * a.volume.max(b.volume),
                "{name}: v {} vs {} turned by 1e-7° about {axis:?}",
                a.volume,
                b.volume
            );
        }
    }
}
