//! A closing DOF that drives several chains (the parallel gripper's `grip`, ratios +1 and −1).
//! Without breakaway it has one value: the jaws stop together where the first one touches. With
//! breakaway (the shipped gripper's self-centring jaws) a blocked jaw lets the other close on,
//! and the DOF reports the most closed one. Found by a review: the jaws used to close each on its
//! own whatever the DOF said, with joints off the DOF's coupling.

use grasp_opt::contact::locate::{
    locate, Configuration, ContactSearch, LocateOptions, Located, LocatorState,
};
use grasp_opt::kinematics;
use grasp_opt::model::grasp::GraspFile;
use nalgebra::Translation3;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The gripper on the box from above (starts/gripper-box.toml), with the shipped hand or, when
/// `rigid`, the same hand with `grip` not breakaway (written to `dir`).
fn gripper_on_box(dir: &Path, rigid: bool) -> GraspFile {
    let shipped = root().join("hands/gripper.toml");
    let hand = if rigid {
        let text = std::fs::read_to_string(&shipped).expect("gripper");
        let line = text.lines().find(|l| l.starts_with("breakaway = true")).expect("breakaway");
        let p = dir.join("rigid-gripper.toml");
        std::fs::write(&p, text.replacen(line, "", 1)).expect("write");
        p
    } else {
        shipped
    };
    let grasp = format!(
        "hand = {hand:?}\nobject = {:?}\nlength_unit = \"mm\"\n[wrist]\ntranslation = [0, 0, 65]\nrotate_deg = [[180, 0, 0]]\n",
        root().join("objects/box.toml")
    );
    let p = dir.join("grasp.toml");
    std::fs::write(&p, grasp).expect("write");
    GraspFile::load(&p).expect("grasp")
}

fn options(grasp: &GraspFile, search: ContactSearch) -> LocateOptions {
    LocateOptions { threshold: grasp.threshold, search, ..LocateOptions::default() }
}

/// Locates with the palm moved by each `dx` in turn along x (across the jaws): warm with one
/// state over the whole sequence, and cold afresh at each; asserts they agree, returns cold's.
fn walk(grasp: &GraspFile, dxs: &[f64]) -> Vec<Located> {
    let mut warm_state = LocatorState::default();
    dxs.iter()
        .map(|&dx| {
            let config = Configuration {
                wrist: Translation3::new(dx, 0.0, 0.0) * grasp.config.wrist,
                dofs: grasp.config.dofs.clone(),
            };
            let (hand, object) = (&grasp.hand, &grasp.object);
            let warm_options = options(grasp, ContactSearch::Warm);
            let warm = locate(hand, object, &config, &warm_options, &mut warm_state);
            let cold_options = options(grasp, ContactSearch::Cold);
            let cold = locate(hand, object, &config, &cold_options, &mut LocatorState::default());
            assert_eq!((&warm.dofs, &warm.joints), (&cold.dofs, &cold.joints), "dx {dx}");
            assert!(cold.infeasible.is_none(), "dx {dx}");
            cold
        })
        .collect()
}

fn touching(l: &Located) -> usize {
    l.fingers.iter().filter(|f| !f.stopped_by.is_empty()).count()
}

const DXS: [f64; 4] = [0.0, 0.01, -0.01, 0.0];

#[test]
fn rigid_jaws_stop_together_at_the_first_contact() {
    let dir = tempfile::tempdir().expect("dir");
    let grasp = gripper_on_box(dir.path(), true);
    let runs = walk(&grasp, &DXS);
    let centred = runs[0].dofs[0];
    assert_eq!(touching(&runs[0]), 2);
    for (l, dx) in runs.iter().zip(DXS) {
        // The joints are the coupling of the one `grip` value.
        assert_eq!(l.joints, kinematics::joint_values(&grasp.hand, &l.dofs), "dx {dx}");
        // Each jaw's own stop is that value too: both are held where the first stopped.
        assert!(l.fingers.iter().all(|f| f.stop == l.dofs[0]), "dx {dx}: {:?}", l.fingers);
        if dx != 0.0 {
            // One jaw touches, 10 mm before the centred grip; the other stays short of the box.
            assert_eq!(touching(l), 1, "dx {dx}: {:?}", l.fingers);
            assert!((centred - l.dofs[0] - 0.01).abs() < 1e-5, "dx {dx}: grip {}", l.dofs[0]);
        }
    }
}

#[test]
fn self_centring_jaws_both_touch_and_report_the_most_closed() {
    let dir = tempfile::tempdir().expect("dir");
    let grasp = gripper_on_box(dir.path(), false);
    let runs = walk(&grasp, &DXS);
    let centred = runs[0].dofs[0];
    for (l, dx) in runs.iter().zip(DXS) {
        assert_eq!(touching(l), 2, "dx {dx}: {:?}", l.fingers);
        if dx != 0.0 {
            // The far jaw travels 10 mm more; `grip` reports it.
            assert!((l.dofs[0] - centred - 0.01).abs() < 1e-5, "dx {dx}: grip {}", l.dofs[0]);
            // Each jaw keeps its own stop, twice the offset apart; the larger is `grip`.
            let (near, far) = (
                l.fingers[0].stop.min(l.fingers[1].stop),
                l.fingers[0].stop.max(l.fingers[1].stop),
            );
            assert!(
                (far - near - 2.0 * dx.abs()).abs() < 1e-5 && far == l.dofs[0],
                "dx {dx}: {:?}",
                l.fingers
            );
            assert_ne!(l.joints, kinematics::joint_values(&grasp.hand, &l.dofs), "dx {dx}");
        }
    }
}
