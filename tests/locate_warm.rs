//! Warm against cold contact search on the Barrett + phone (grasp 1's seed) over a sequence of
//! small seeded random wrist steps: the same joint values (1e-6 rad) and contacts, and fewer
//! clearance queries warm.
//!
//! Grasp 1's palm lies 0.05 mm from the face, so half of all steps would push it in; the walk
//! starts from the seed backed off by [`LIFT_M`] along the approach and stays within
//! [`MAX_OFFSET_M`] and [`MAX_OFFSET_RAD`] of it, like an optimiser's steps around a seed.

use grasp_opt::contact::analyse::ContactKind;
use grasp_opt::contact::locate::{Configuration, ContactSearch, LocatorState};
use grasp_opt::evaluate::evaluate;
use grasp_opt::model::grasp::GraspFile;
use grasp_opt::quality::QualityOptions;
use nalgebra::{Isometry3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::Path;

const STEPS: usize = 50;
const MAX_STEP_M: f64 = 0.5e-3;
const MAX_STEP_RAD: f64 = 0.005;
const LIFT_M: f64 = 3e-3;
const MAX_OFFSET_M: f64 = 2e-3;
const MAX_OFFSET_RAD: f64 = 0.01;

fn contacts(e: &grasp_opt::evaluate::Evaluation) -> Vec<(String, ContactKind)> {
    e.analysis.contacts.iter().map(|c| (c.link.clone(), c.kind)).collect()
}

#[test]
fn warm_matches_cold_with_fewer_queries() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("starts/paper-barrett-1.toml");
    let grasp = GraspFile::load(&path).unwrap();
    let quality = QualityOptions { compute_volume: false };
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut warm = LocatorState::default();
    let seed = grasp.config.wrist * Isometry3::translation(0.0, 0.0, -LIFT_M);
    let (mut t, mut w) = (Vector3::zeros(), Vector3::<f64>::zeros());
    let (mut warm_queries, mut cold_queries) = (0, 0);
    let mut feasible = 0;
    for step in 0..STEPS {
        let mut r = || rng.random_range(-1.0..1.0);
        t += Vector3::new(r(), r(), r()) * MAX_STEP_M;
        w += Vector3::new(r(), r(), r()) * MAX_STEP_RAD;
        t = t.map(|v| v.clamp(-MAX_OFFSET_M, MAX_OFFSET_M));
        w = w.map(|v| v.clamp(-MAX_OFFSET_RAD, MAX_OFFSET_RAD));
        let config =
            Configuration { wrist: seed * Isometry3::new(t, w), dofs: grasp.config.dofs.clone() };
        let ew = evaluate(&grasp, &config, ContactSearch::Warm, &quality, &mut warm);
        let ec =
            evaluate(&grasp, &config, ContactSearch::Cold, &quality, &mut LocatorState::default());
        warm_queries += ew.located.queries;
        cold_queries += ec.located.queries;
        assert_eq!(ew.located.infeasible, ec.located.infeasible, "step {step}");
        if let Some(reason) = &ec.located.infeasible {
            eprintln!("step {step}: {reason}");
            continue;
        }
        feasible += 1;
        for (c, (jw, jc)) in ew.located.joints.iter().zip(&ec.located.joints).enumerate() {
            for (j, (a, b)) in jw.iter().zip(jc).enumerate() {
                assert!(
                    (a - b).abs() <= 1e-6,
                    "step {step} chain {c} joint {j}: warm {a} cold {b}"
                );
            }
        }
        assert_eq!(contacts(&ew), contacts(&ec), "step {step}");
    }
    eprintln!(
        "{STEPS} steps ({feasible} feasible): warm {warm_queries} clearance queries \
         ({:.1}/call), cold {cold_queries} ({:.1}/call), ratio {:.2}",
        warm_queries as f64 / STEPS as f64,
        cold_queries as f64 / STEPS as f64,
        cold_queries as f64 / warm_queries.max(1) as f64
    );
    assert!(feasible > STEPS / 2, "only {feasible} feasible steps");
    assert!(warm_queries < cold_queries, "warm {warm_queries} ≥ cold {cold_queries}");
}

/// Clearances far from the object carry an error that grows with their size (GJK stops at a
/// relative tolerance: about 0.1 m at 1e9 m). An optimiser with a huge initial step visits such
/// poses and then comes back; the far samples, lowered by the long motion back, must not certify
/// the way to a contact near the object. (Found with `step_mm = 1e12` on the box: warm then put
/// the palm through it.)
#[test]
fn samples_far_from_the_object_certify_nothing_near_it() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("starts/barrett-box.toml");
    let grasp = GraspFile::load(&path).unwrap();
    let seed = grasp.config.wrist;
    let far = 1e9;
    let turned = Isometry3::rotation(Vector3::x() * 5f64.to_radians());
    let poses = [
        seed,
        Isometry3::translation(far, 0.0, 0.0) * seed,
        Isometry3::translation(0.0, -far, 0.0) * seed,
        Isometry3::translation(0.0, 0.0, -far) * seed,
        seed * turned,
    ];
    let quality = QualityOptions { compute_volume: false };
    let mut warm = LocatorState::default();
    for (step, wrist) in poses.into_iter().enumerate() {
        let config = Configuration { wrist, dofs: grasp.config.dofs.clone() };
        let ew = evaluate(&grasp, &config, ContactSearch::Warm, &quality, &mut warm);
        let ec =
            evaluate(&grasp, &config, ContactSearch::Cold, &quality, &mut LocatorState::default());
        assert_eq!(ew.located.infeasible, ec.located.infeasible, "pose {step}");
        assert_eq!(ew.located.dofs, ec.located.dofs, "pose {step}");
        assert_eq!(contacts(&ew), contacts(&ec), "pose {step}");
    }
}
