//! A closing DOF without breakaway that drives several chains has one value: the parallel
//! gripper's jaws (one DOF `grip`, ratios +1 and −1) stop together where the first one touches.
//! Found by a review: off-centre on the box, each jaw used to close on its own, so both pads
//! touched while the joint values no longer matched any one `grip`.

use grasp_opt::contact::locate::{
    locate, Configuration, ContactSearch, LocateOptions, LocatorState,
};
use grasp_opt::kinematics;
use grasp_opt::model::grasp::GraspFile;
use nalgebra::Translation3;
use std::path::Path;

fn gripper_on_box() -> GraspFile {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("starts/gripper-box.toml");
    GraspFile::load(&path).expect("gripper-box")
}

/// Locates with the palm moved `dx` along the world x axis (across the jaws), warm and cold.
fn located(grasp: &GraspFile, dx: f64) -> [grasp_opt::contact::locate::Located; 2] {
    let config = Configuration {
        wrist: Translation3::new(dx, 0.0, 0.0) * grasp.config.wrist,
        dofs: grasp.config.dofs.clone(),
    };
    [ContactSearch::Warm, ContactSearch::Cold].map(|search| {
        let options =
            LocateOptions { threshold: grasp.threshold, search, ..LocateOptions::default() };
        locate(&grasp.hand, &grasp.object, &config, &options, &mut LocatorState::default())
    })
}

#[test]
fn jaws_on_one_dof_stop_together_at_the_first_contact() {
    let grasp = gripper_on_box();
    let centred = &located(&grasp, 0.0)[1];
    for dx in [-0.01, 0.01] {
        let [warm, cold] = located(&grasp, dx);
        assert_eq!(warm.dofs, cold.dofs);
        assert_eq!(warm.joints, cold.joints);
        assert!(cold.infeasible.is_none());
        // The joints are the coupling of the one `grip` value.
        let coupled = kinematics::joint_values(&grasp.hand, &cold.dofs);
        assert_eq!(cold.joints, coupled, "dx {dx}: joints off the DOF's coupling");
        // One jaw touches, 10 mm before the centred grip; the other stays open.
        let touching: Vec<usize> =
            cold.fingers.iter().filter(|f| !f.stopped_by.is_empty()).map(|f| f.chain).collect();
        assert_eq!(touching.len(), 1, "dx {dx}: {:?}", cold.fingers);
        let grip = cold.dofs[0];
        assert!((centred.dofs[0] - grip - 0.01).abs() < 1e-5, "dx {dx}: grip {grip}");
    }
    // Centred, both jaws touch at the same grip.
    assert_eq!(centred.fingers.iter().filter(|f| !f.stopped_by.is_empty()).count(), 2);
}
