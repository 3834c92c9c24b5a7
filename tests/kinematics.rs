//! Forward kinematics against the Barrett fixtures of docs/REFERENCE.md and hand-computed DLR and
//! gripper values.

use std::path::PathBuf;

use grasp_opt::kinematics::{dh_transform, forward, forward_chain, joint_values};
use grasp_opt::model::Hand;
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use proptest::prelude::*;

fn hand(name: &str) -> Hand {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("hands").join(name);
    Hand::load(&p).unwrap_or_else(|e| panic!("{e}"))
}

/// Fingertip frame origins (frame after the last joint) in mm, palm at the identity, with every
/// DOF at 0 except those in `dofs`.
fn tips(hand: &Hand, dofs: &[(&str, f64)]) -> Vec<Point3<f64>> {
    let mut v = vec![0.0; hand.dofs.len()];
    for (n, x) in dofs {
        v[hand.dof_index(n).unwrap_or_else(|| panic!("no DOF {n}"))] = *x;
    }
    let q = joint_values(hand, &v);
    let poses = forward(hand, &Isometry3::identity(), &q);
    poses
        .chains
        .iter()
        .map(|c| Point3::from(c.frames.last().unwrap().translation.vector * 1000.0))
        .collect()
}

fn assert_near(got: &Point3<f64>, want: [f64; 3], tol_mm: f64, what: &str) {
    let d = (got - Point3::from(want)).norm();
    assert!(d <= tol_mm, "{what}: got {got:?}, want {want:?} (off by {d} mm)");
}

#[test]
fn barrett_fixtures_q0_s0() {
    let h = hand("barrett.toml");
    let t = tips(&h, &[("spread", 0.0), ("f1", 0.0), ("f2", 0.0), ("f3", 0.0)]);
    assert_near(&t[0], [25.0, 158.6, 44.0], 0.1, "F1");
    assert_near(&t[1], [-25.0, 158.6, 44.0], 0.1, "F2");
    assert_near(&t[2], [0.0, -158.6, 44.0], 0.1, "F3");
}

#[test]
fn barrett_fixtures_q72_s0() {
    let h = hand("barrett.toml");
    let q = 72f64.to_radians();
    let t = tips(&h, &[("spread", 0.0), ("f1", q), ("f2", q), ("f3", q)]);
    assert_near(&t[0], [25.0, 23.0, 101.8], 0.1, "F1");
    assert_near(&t[1], [-25.0, 23.0, 101.8], 0.1, "F2");
    assert_near(&t[2], [0.0, -23.0, 101.8], 0.1, "F3");
}

#[test]
fn barrett_fixtures_q0_s90() {
    let h = hand("barrett.toml");
    let t = tips(&h, &[("spread", 90f64.to_radians())]);
    assert_near(&t[0], [183.6, 0.0, 44.0], 0.1, "F1");
    assert_near(&t[1], [-183.6, 0.0, 44.0], 0.1, "F2");
    // F3 does not spread.
    assert_near(&t[2], [0.0, -158.6, 44.0], 0.1, "F3");
}

#[test]
fn barrett_couplings_and_ranges() {
    let h = hand("barrett.toml");
    assert_eq!(h.dofs.len(), 4);
    let f1 = &h.dofs[h.dof_index("f1").unwrap()];
    assert!(f1.breakaway);
    assert!((f1.max - 144f64.to_radians()).abs() < 1e-9 && f1.min == 0.0);
    let s = &h.dofs[h.dof_index("spread").unwrap()];
    assert!(!s.breakaway && (s.max - std::f64::consts::PI).abs() < 1e-9);
    let q = joint_values(&h, &[0.3, 0.9, 0.0, 0.0]);
    assert_eq!(q[0][0], 0.3); // spread drives F1 …
    assert_eq!(q[1][0], 0.3); // … and F2
    assert!((q[0][2] - 0.3).abs() < 1e-12); // distal = f1 / 3
    for c in &h.chains {
        let closing = c.closing.expect("each finger closes");
        assert_eq!(closing.direction, 1.0);
        assert_eq!(c.closing_joint(), Some(c.joints.len() - 1));
        assert!(c.links.iter().all(|l| l.material == "rubber"));
    }
}

/// Wrist pose moves everything rigidly: tip(wrist) = wrist · tip(identity).
#[test]
fn wrist_pose_is_applied() {
    let h = hand("barrett.toml");
    let q = joint_values(&h, &h.default_dofs());
    let w = Isometry3::from_parts(
        Translation3::new(0.1, -0.2, 0.3),
        UnitQuaternion::from_euler_angles(0.3, -0.4, 1.2),
    );
    let a = forward(&h, &Isometry3::identity(), &q);
    let b = forward(&h, &w, &q);
    assert_eq!(b.palm, w);
    for (ca, cb) in a.chains.iter().zip(&b.chains) {
        assert_eq!(ca.frames.len(), cb.frames.len());
        for (fa, fb) in ca.frames.iter().zip(&cb.frames) {
            assert!(((w * fa).to_homogeneous() - fb.to_homogeneous()).norm() < 1e-12);
        }
    }
}

// DLR Hand II, hand-computed. Finger DH (see hands/dlr.toml): abduction (a = 0, α = 90°),
// flexion (a = 75), medial (a = 40), distal (a = 40, θ = curl). With abduction 0 the finger
// moves in the plane spanned by x0 and z0 of its base; the tip in that plane is
//   (75 cos f + 40 cos(f + c) + 40 cos(f + 2c),  75 sin f + 40 sin(f + c) + 40 sin(f + 2c)).
// Index base: (−39, 60, 0) mm, x0 = palm +y, z0 = palm +z.
//   all zero: 75 + 40 + 40 = 155 along +y → (−39, 215, 0).
//   f = 30°, c = 30°: x = 75·0.866025 + 40·0.5 + 40·0 = 64.952 + 20 + 0 = 84.952;
//                    z = 75·0.5 + 40·0.866025 + 40·1 = 37.5 + 34.641 + 40 = 112.141
//                    → (−39, 60 + 84.952, 112.141) = (−39, 144.952, 112.141).
// Middle base (0, 60, 0), abduction 30°, rest 0: the straight finger turns about the palm
// normal: 155·(cos 30°, sin 30°) = (134.234, 77.5) in (x0, y0), y0 = palm −x
//   → (0 − 77.5, 60 + 134.234, 0) = (−77.5, 194.234, 0).
// Thumb base (−62, 0, 0), x0 = palm −x, flexion 70°, curl 10°:
//   x = 75 cos70 + 40 cos80 + 40 cos90 = 25.652 + 6.946 + 0 = 32.598 → palm x = −62 − 32.598 = −94.598
//   z = 75 sin70 + 40 sin80 + 40 sin90 = 70.477 + 39.392 + 40 = 149.869 → (−94.598, 0, 149.869).
#[test]
fn dlr_hand_computed_fingertips() {
    let h = hand("dlr.toml");
    assert_eq!(h.chains.len(), 4);
    assert_eq!(h.dofs.len(), 12);
    let t = tips(&h, &[]);
    assert_near(&t[1], [-39.0, 215.0, 0.0], 0.01, "index straight");
    let d = f64::to_radians;
    let t = tips(&h, &[("index_flex", d(30.0)), ("index_curl", d(30.0))]);
    assert_near(&t[1], [-39.0, 144.952, 112.141], 0.01, "index 30/30");
    let t = tips(&h, &[("middle_abd", d(30.0))]);
    assert_near(&t[2], [-77.5, 194.234, 0.0], 0.01, "middle abducted");
    let t = tips(&h, &[("thumb_flex", d(70.0)), ("thumb_curl", d(10.0))]);
    assert_near(&t[0], [-94.598, 0.0, 149.869], 0.01, "thumb");
    // Materials: metal palm, proximal, medial; rubber distal. Closing DOF = curl.
    assert_eq!(h.palm.material, "metal");
    assert!(h.palm.pieces.len() >= 3, "curved, faceted palm");
    for c in &h.chains {
        let m: Vec<&str> = c.links.iter().map(|l| l.material.as_str()).collect();
        assert_eq!(m, ["metal", "metal", "rubber"]);
        let closing = c.closing.unwrap();
        assert!(h.dofs[closing.dof].name.ends_with("_curl"));
        assert_eq!(c.closing_joint(), Some(3));
    }
    let flex = &h.dofs[h.dof_index("ring_flex").unwrap()];
    assert!((flex.min - d(-20.0)).abs() < 1e-12 && (flex.max - d(70.0)).abs() < 1e-12);
    // The default pre-shape: every flexion at 70°, everything else at 0.
    for (dof, default) in h.dofs.iter().zip(h.default_dofs()) {
        let want = if dof.name.ends_with("_flex") { d(70.0) } else { 0.0 };
        assert!((default - want).abs() < 1e-12, "{}: default {default}", dof.name);
    }
}

#[test]
fn gripper_jaws_move_symmetrically() {
    let h = hand("gripper.toml");
    assert_eq!(h.dofs.len(), 1);
    let g = &h.dofs[0];
    assert!(g.min.abs() < 1e-12 && (g.max - 0.040).abs() < 1e-12, "{g:?}");
    for s in [0.0, 0.015, 0.040] {
        let t = tips(&h, &[("grip", s)]);
        // Jaw frames sit on the palm x axis at the pad faces: x = ∓(45 mm − s).
        assert_near(&t[0], [-(45.0 - s * 1000.0), 0.0, 0.0], 1e-9, "left");
        assert_near(&t[1], [45.0 - s * 1000.0, 0.0, 0.0], 1e-9, "right");
    }
}

fn is_rigid(t: &Isometry3<f64>) -> bool {
    let r = t.rotation.to_rotation_matrix();
    let m = r.matrix();
    (m.transpose() * m - nalgebra::Matrix3::identity()).norm() < 1e-9
        && (m.determinant() - 1.0).abs() < 1e-9
}

proptest! {
    /// Every frame is a proper rigid transform, the frame count is joints + 1, and consecutive
    /// frames are a DH step apart (|origin step| = sqrt(a² + d²) for revolute joints).
    #[test]
    fn frames_are_rigid(vals in proptest::collection::vec(-3.0f64..3.0, 12),
                        tx in -1.0f64..1.0, rx in -3.0f64..3.0, ry in -3.0f64..3.0) {
        for name in ["barrett.toml", "dlr.toml"] {
            let h = hand(name);
            let v: Vec<f64> = h.dofs.iter().zip(&vals).map(|(d, x)| x.clamp(d.min, d.max)).collect();
            let q = joint_values(&h, &v);
            let w = Isometry3::from_parts(Translation3::new(tx, -tx, 0.5), UnitQuaternion::from_euler_angles(rx, ry, 0.2));
            let poses = forward(&h, &w, &q);
            for (ci, (c, p)) in h.chains.iter().zip(&poses.chains).enumerate() {
                prop_assert_eq!(p.frames.len(), c.joints.len() + 1);
                prop_assert_eq!(p.links.len(), c.links.len());
                for (i, j) in c.joints.iter().enumerate() {
                    prop_assert!(is_rigid(&p.frames[i + 1]));
                    let step = (p.frames[i + 1].translation.vector - p.frames[i].translation.vector).norm();
                    prop_assert!((step - (j.a * j.a + j.d * j.d).sqrt()).abs() < 1e-9);
                    let single = forward_chain(c, &(w * c.base), &q[ci]);
                    prop_assert_eq!(&single.frames, &p.frames);
                    prop_assert!(((p.frames[i] * dh_transform(j, q[ci][i])).to_homogeneous() - p.frames[i+1].to_homogeneous()).norm() < 1e-12);
                }
                for (k, l) in c.links.iter().enumerate() {
                    prop_assert_eq!(p.links[k], p.frames[l.joint.unwrap() + 1]);
                }
            }
        }
    }
}

#[test]
fn dh_transform_matches_definition() {
    // T = Rz(θ)·Tz(d)·Tx(a)·Rx(α) built from homogeneous matrices.
    let h = hand("barrett.toml");
    let j = &h.chains[0].joints[0];
    let q = 0.4;
    let th = j.theta + q;
    let rz = nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), th).to_homogeneous();
    let tz = nalgebra::Translation3::new(0.0, 0.0, j.d).to_homogeneous();
    let tx = nalgebra::Translation3::new(j.a, 0.0, 0.0).to_homogeneous();
    let rx = nalgebra::Rotation3::from_axis_angle(&Vector3::x_axis(), j.alpha).to_homogeneous();
    let want = rz * tz * tx * rx;
    assert!((dh_transform(j, q).to_homogeneous() - want).norm() < 1e-12);
}

#[test]
fn closing_joints_follow_the_closing_dof() {
    let h = hand("barrett.toml");
    assert_eq!(h.chains[0].closing_joints(), vec![1, 2]); // F1: proximal + coupled distal
    assert_eq!(h.chains[2].closing_joints(), vec![0, 1]); // F3 has no spread joint
    let d = hand("dlr.toml");
    assert_eq!(d.chains[1].closing_joints(), vec![2, 3]); // medial + distal
}
