//! The stop the locator reports is the first point of its grid (`STOP_GRID` of closing travel)
//! at which the separation reaches the threshold: at the reported joint values the link that
//! stopped the finger's last stage is within the threshold, and one grid step earlier every link
//! that stage moves is clear of it. Checked with direct clearance queries on the Barrett + phone
//! over seeded random wrist poses around grasp 1 and grasp 2, warm and cold.

use grasp_opt::contact::clearance::Clearance;
use grasp_opt::contact::locate::{
    locate, Configuration, ContactSearch, LocateOptions, LocatorState, STOP_GRID,
};
use grasp_opt::kinematics;
use grasp_opt::model::grasp::GraspFile;
use nalgebra::{Isometry3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::Path;

#[test]
fn the_stop_is_the_first_grid_point_at_the_threshold() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut checked = 0;
    for start in ["paper-barrett-1", "paper-barrett-2"] {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("starts/{start}.toml"));
        let grasp = GraspFile::load(&path).expect("start file");
        let (hand, object) = (&grasp.hand, &grasp.object);
        let seed = grasp.config.wrist * Isometry3::translation(0.0, 0.0, -2e-3);
        for search in [ContactSearch::Warm, ContactSearch::Cold] {
            let options =
                LocateOptions { threshold: grasp.threshold, search, ..Default::default() };
            let mut state = LocatorState::default();
            for _ in 0..15 {
                let mut r = || rng.random_range(-1.0..1.0);
                let t = Vector3::new(r(), r(), r()) * 1e-3;
                let w = Vector3::new(r(), r(), r()) * 0.01;
                let config = Configuration {
                    wrist: seed * Isometry3::new(t, w),
                    dofs: grasp.config.dofs.clone(),
                };
                let located = locate(hand, object, &config, &options, &mut state);
                if located.infeasible.is_some() {
                    continue;
                }
                let mut clearance = Clearance::new(object);
                for finger in &located.fingers {
                    let chain = &hand.chains[finger.chain];
                    let closing = chain.closing.expect("a closing finger");
                    // A last stage that ran to the closed limit has no stop to check.
                    let Some(&last) = finger.stopped_by.last() else { continue };
                    if finger.reached_limit || finger.unconverged {
                        continue;
                    }
                    // The joints the last stage moved: after the previous stage's stopping link.
                    let after =
                        finger.stopped_by.iter().rev().nth(1).and_then(|&k| chain.links[k].joint);
                    let moved: Vec<usize> = (0..chain.joints.len())
                        .filter(|&j| {
                            chain.joints[j].dof == closing.dof && after.is_none_or(|a| j > a)
                        })
                        .collect();
                    let u = {
                        let dof = &hand.dofs[closing.dof];
                        let open = if closing.direction > 0.0 { dof.min } else { dof.max };
                        (located.dofs[closing.dof] - open) * closing.direction
                    };
                    assert!(
                        ((u / STOP_GRID) - (u / STOP_GRID).round()).abs() < 1e-6,
                        "{start} {search:?}: stop u = {u} is not on the grid"
                    );
                    let mut joints = located.joints.clone();
                    let base = config.wrist * chain.base;
                    let at = kinematics::forward_chain(chain, &base, &joints[finger.chain]).links;
                    let sep = clearance.of_link(&chain.links[last], &at[last]);
                    assert!(sep <= grasp.threshold, "{start} {search:?}: stop separation {sep}");
                    for &j in &moved {
                        let joint = &chain.joints[j];
                        joints[finger.chain][j] -= joint.ratio * closing.direction * STOP_GRID;
                    }
                    let before =
                        kinematics::forward_chain(chain, &base, &joints[finger.chain]).links;
                    for (k, link) in chain.links.iter().enumerate() {
                        if link.pieces.is_empty()
                            || !link.joint.is_some_and(|lj| moved.iter().any(|&j| j <= lj))
                        {
                            continue;
                        }
                        let sep = clearance.of_link(link, &before[k]);
                        assert!(
                            sep > grasp.threshold,
                            "{start} {search:?}: link {} touches one grid step before the stop ({sep})",
                            link.name
                        );
                    }
                    checked += 1;
                }
            }
        }
    }
    assert!(checked >= 100, "only {checked} stops checked");
}
