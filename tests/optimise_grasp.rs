//! The grasp optimiser from shipped start files: never worse than the seed, reaches force closure
//! from a non-closure seed with both methods, and is reproducible.

use grasp_opt::contact::locate::ContactSearch;
use grasp_opt::model::grasp::GraspFile;
use grasp_opt::optimise::objective::{GraspOptimum, GraspProblem};
use grasp_opt::optimise::{Method, Settings};
use std::path::Path;

fn run(file: &str, method: Method, budget: usize, seed: u64) -> GraspOptimum {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(file);
    let grasp = GraspFile::load(&path).expect("shipped start file loads");
    let problem = GraspProblem::from_file(&grasp, ContactSearch::Warm);
    let settings = Settings { method, max_evaluations: budget, seed, ..problem.file_settings() };
    problem.optimise(&settings, |_| {})
}

#[test]
fn the_optimum_is_never_worse_than_the_seed() {
    for file in ["starts/paper-barrett-1.toml", "starts/gripper-box.toml", "starts/dlr-box.toml"] {
        for method in [Method::NelderMead, Method::CmaEs] {
            let r = run(file, method, 80, 3);
            assert!(
                r.outcome.best_cost <= r.outcome.initial_cost,
                "{file} {method}: {} > {}",
                r.outcome.best_cost,
                r.outcome.initial_cost
            );
            assert!(r.optimum.located.infeasible.is_none(), "{file} {method}");
            assert!(
                r.optimum.quality.epsilon >= r.initial.quality.epsilon - 1e-9,
                "{file} {method}: ε {} < seed's {}",
                r.optimum.quality.epsilon,
                r.initial.quality.epsilon
            );
        }
    }
}

/// From the two shipped seeds that are not force closure (the Barrett on the phone, the DLR hand
/// on the box), both methods reach it; the DLR hand's thumb touches there.
#[test]
fn both_methods_reach_force_closure_from_the_nonclosure_seeds() {
    for file in ["starts/barrett-phone-nonclosure.toml", "starts/dlr-box.toml"] {
        for method in [Method::NelderMead, Method::CmaEs] {
            let r = run(file, method, 300, 1);
            assert!(!r.initial.quality.force_closure, "{file}: the seed must not be force closure");
            assert!(r.initial.located.infeasible.is_none(), "{file}");
            assert!(
                r.optimum.quality.force_closure,
                "{file}: {method} did not reach force closure"
            );
            assert!(r.optimum.quality.epsilon > 0.0, "{file}");
            let touching: Vec<&str> =
                r.optimum.analysis.contacts.iter().map(|c| c.link.as_str()).collect();
            if file.contains("dlr") {
                assert!(touching.contains(&"thumb distal link"), "{method}: {touching:?}");
            }
        }
    }
}

#[test]
fn a_fixed_seed_gives_the_same_optimum() {
    for method in [Method::NelderMead, Method::CmaEs] {
        let a = run("starts/barrett-box.toml", method, 60, 11);
        let b = run("starts/barrett-box.toml", method, 60, 11);
        assert_eq!(a.outcome.best_x, b.outcome.best_x, "{method}");
        assert_eq!(a.outcome.evaluations, b.outcome.evaluations);
        assert_eq!(a.optimum.quality.epsilon, b.optimum.quality.epsilon);
    }
}

#[test]
fn every_shipped_start_is_a_feasible_seed_that_touches() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("starts");
    for entry in std::fs::read_dir(dir).expect("starts/") {
        let path = entry.expect("entry").path();
        if path.extension().and_then(|e| e.to_str()) != Some("toml") {
            continue;
        }
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or_default().to_string();
        let r = run(&format!("starts/{name}"), Method::NelderMead, 1, 1);
        assert!(r.initial.located.infeasible.is_none(), "{name} is infeasible");
        assert!(!r.initial.analysis.contacts.is_empty(), "{name} touches nothing");
    }
}

/// A pose with no contact costs more than any pose with contacts: [`INFEASIBLE_COST`] plus the
/// distance from the seed, as an infeasible one does. Before, it cost 0 (the empty set's signed
/// distance), less than a touching grasp whose wrench hull misses the origin, so the search was
/// drawn away from the object.
#[test]
fn a_pose_without_contact_costs_more_than_any_touching_one() {
    use grasp_opt::contact::locate::LocatorState;
    use grasp_opt::evaluate::evaluate;
    use grasp_opt::optimise::objective::INFEASIBLE_COST;
    use grasp_opt::quality::QualityOptions;
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("starts/barrett-phone-nonclosure.toml");
    let grasp = GraspFile::load(&path).expect("start file");
    let problem = GraspProblem::from_file(&grasp, ContactSearch::Cold);
    let cost = |x: &[f64]| {
        let config = problem.configuration(x);
        let e = evaluate(
            &grasp,
            &config,
            ContactSearch::Cold,
            &QualityOptions::default(),
            &mut LocatorState::default(),
        );
        (e.contact_set.contacts.len(), e.located.infeasible.is_some(), problem.cost_of(&e, x))
    };
    let (touching, infeasible, seed_cost) = cost(&[0.0; 6]);
    assert!(touching > 0 && !infeasible);
    assert!(seed_cost < INFEASIBLE_COST, "the seed costs {seed_cost}");
    // Backed off along the palm's −z (away from the handset), 0.3 m and 0.6 m.
    let (near_contacts, near_infeasible, near) = cost(&[0.0, 0.0, -0.3, 0.0, 0.0, 0.0]);
    let (far_contacts, _, far) = cost(&[0.0, 0.0, -0.6, 0.0, 0.0, 0.0]);
    assert_eq!((near_contacts, far_contacts, near_infeasible), (0, 0, false));
    assert!(near >= INFEASIBLE_COST && near > seed_cost, "no contact costs {near}");
    assert!(far > near, "farther from the seed must cost more: {far} vs {near}");
}

/// The spread is a variable like the pose coordinates: from `starts/barrett-can.toml` (spread
/// 0°, its minimum) the fingers open within their range, and the optimum is never worse than the
/// seed. With the spread alone as variable the wrist stays at the seed's.
#[test]
fn the_spread_is_optimised_with_the_pose() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("starts/barrett-can.toml");
    let mut grasp = GraspFile::load(&path).expect("shipped start file loads");
    assert!(grasp.optimise.variables.iter().any(|v| v == "spread"));
    let i = grasp.hand.dof_index("spread").expect("the Barrett has a spread");
    let range = (grasp.hand.dofs[i].min, grasp.hand.dofs[i].max);
    assert_eq!(grasp.config.dofs[i], range.0, "the seed's spread is 0°");
    for variables in [None, Some(vec!["spread".to_string()])] {
        if let Some(v) = variables.clone() {
            grasp.optimise.variables = v;
        }
        let problem = GraspProblem::from_file(&grasp, ContactSearch::Warm);
        let r = problem.optimise(&problem.file_settings(), |_| {});
        let spread = r.optimum_config.dofs[i];
        assert!(spread > range.0 && spread <= range.1, "{variables:?}: spread {spread}");
        assert_eq!(r.optimum.located.dofs[i], spread, "the spread is held, not closed");
        assert!(r.optimum.quality.epsilon >= r.initial.quality.epsilon, "{variables:?}");
        if variables.is_some() {
            assert_eq!(r.optimum_config.wrist, grasp.config.wrist, "only the spread moves");
        } else {
            assert_ne!(r.optimum_config.wrist, grasp.config.wrist);
        }
    }
}

/// A DOF's first step points toward the farther end of its range, so Nelder–Mead's first
/// simplex (the seed plus each step) stays in range from a seed at one end: the DLR hand's
/// flexion at its maximum of 70° steps down, at its minimum of −20° up; pose steps are positive.
#[test]
fn a_dofs_first_step_points_into_its_range() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("starts/dlr-can.toml");
    let mut grasp = GraspFile::load(&path).expect("shipped start file loads");
    grasp.optimise.variables = ["index_flex", "index_abd", "x"].map(String::from).to_vec();
    let flex = grasp.hand.dof_index("index_flex").expect("DOF");
    let (angle, length) = (grasp.optimise.step_angle, grasp.optimise.step_length);
    for (at, step) in [(grasp.hand.dofs[flex].max, -angle), (grasp.hand.dofs[flex].min, angle)] {
        grasp.config.dofs[flex] = at;
        let problem = GraspProblem::from_file(&grasp, ContactSearch::Warm);
        assert_eq!(problem.steps(), [step, angle, length], "flexion at {at}");
    }
}
