//! A real grasp on which 6-D EPA gives up (its horizon does not close on near-coplanar facets):
//! `quality::fast::evaluate` must still report the full hull's ε, never EPA's upper bound.
//! Found by the optimiser from `starts/paper-barrett-1.toml`, where the upper bound (0.422 against
//! the hull's 0.328) once made a worse grasp look better than the seed.

use grasp_opt::contact::locate::{ContactSearch, LocatorState};
use grasp_opt::evaluate::evaluate;
use grasp_opt::model::grasp::GraspFile;
use grasp_opt::optimise::objective::GraspProblem;
use grasp_opt::quality::{self, fast, QualityOptions};
use std::path::Path;

#[test]
fn fast_quality_falls_back_to_the_hull_when_epa_gives_up() {
    let grasp = GraspFile::load(Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/starts/paper-barrett-1.toml"
    )))
    .expect("start file");
    let problem = GraspProblem::from_file(&grasp, ContactSearch::Cold);
    // 2.5 mm along the handset from grasp 1 (the optimiser's point, to full precision).
    let x = [
        0.0024990127523224436,
        6.945115872866669e-08,
        -1.7653094676081992e-07,
        3.5536775124526536e-07,
        7.453888842877824e-06,
        5.392672852178903e-06,
    ];
    let config = problem.configuration(&x);
    let e = evaluate(
        &grasp,
        &config,
        ContactSearch::Cold,
        &QualityOptions::default(),
        &mut LocatorState::default(),
    );
    let wrenches = quality::primitive_wrenches(&e.contact_set);
    let raw = fast::boundary_distance(&wrenches);
    let hull = quality::evaluate(&e.contact_set, &QualityOptions { compute_volume: false });
    let fast_q = fast::evaluate(&e.contact_set);
    assert!(hull.force_closure);
    assert!(
        (fast_q.epsilon - hull.epsilon).abs() <= 1e-9 * hull.epsilon,
        "fast {} hull {} (raw EPA {} {:?})",
        fast_q.epsilon,
        hull.epsilon,
        raw.signed_distance,
        raw.reason
    );
    // Whatever EPA says, its value is never below the true ε (it is a support value).
    assert!(raw.signed_distance >= hull.epsilon - 1e-9);
}
