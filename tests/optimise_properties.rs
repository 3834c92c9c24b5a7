//! Budget, best-point, determinism and robustness properties of the optimiser.

use grasp_opt::optimise::{
    minimise, minimise_objective, minimise_with_progress, CmaEs, Method, Objective, Outcome,
    Settings, MAX_EVALUATIONS_REACHED,
};
use proptest::prelude::*;

fn sphere(x: &[f64]) -> f64 {
    x.iter().map(|v| v * v).sum()
}

fn settings(method: Method, max_evaluations: usize, tolerance: f64, seed: u64) -> Settings {
    Settings { method, max_evaluations, tolerance, initial_step: vec![0.5], seed }
}

/// The sanitised cost the optimiser records for `c`.
fn recorded(c: f64) -> f64 {
    if c.is_finite() {
        c
    } else {
        f64::INFINITY
    }
}

/// A bumpy random objective with NaN and penalty regions, from proptest's coefficients.
fn random_objective(coeffs: &[f64], x: &[f64]) -> f64 {
    let mut f = 0.0;
    for (i, v) in x.iter().enumerate() {
        let a = coeffs[i % coeffs.len()];
        let b = coeffs[(i + 1) % coeffs.len()];
        f += a * (3.0 * b * v).sin() + 0.1 * v * v + a * b * v;
    }
    if x[0] > 2.0 {
        f64::NAN
    } else if x[0] < -2.0 {
        1e6
    } else {
        f
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn best_is_never_worse_than_the_seed_and_budget_holds(
        coeffs in prop::collection::vec(-2.0..2.0f64, 1..5),
        x0 in prop::collection::vec(-3.0..3.0f64, 1..6),
        step in 0.01..2.0f64,
        budget in 0usize..300,
        cma in any::<bool>(),
        seed in any::<u64>(),
    ) {
        let method = if cma { Method::CmaEs } else { Method::NelderMead };
        let s = Settings { method, max_evaluations: budget, tolerance: 1e-9, initial_step: vec![step], seed };
        let mut calls = 0usize;
        let out = minimise(|x| { calls += 1; random_objective(&coeffs, x) }, &x0, &s);
        prop_assert!(!out.best_cost.is_nan());
        prop_assert!(out.best_cost <= out.initial_cost);
        prop_assert_eq!(out.initial_cost.to_bits(), recorded(random_objective(&coeffs, &x0)).to_bits());
        prop_assert_eq!(out.best_cost.to_bits(), recorded(random_objective(&coeffs, &out.best_x)).to_bits());
        prop_assert_eq!(out.evaluations, calls);
        prop_assert!(out.evaluations <= budget.max(1));
        prop_assert!(out.evaluations >= 1);
        prop_assert_eq!(out.best_x.len(), x0.len());
    }
}

#[test]
fn the_budget_is_exact() {
    for method in Method::ALL {
        for budget in [1, 2, 3, 4, 7, 10, 57, 100, 333] {
            let mut calls = 0usize;
            let out = minimise(
                |x| {
                    calls += 1;
                    sphere(x) + 1.0
                },
                &[1.0, -2.0, 0.5],
                &settings(method, budget, 0.0, 7),
            );
            assert_eq!(out.evaluations, budget, "{method} {out:?}");
            assert_eq!(calls, budget, "{method}");
            assert_eq!(out.termination, MAX_EVALUATIONS_REACHED, "{method}");
            assert!(!out.converged);
        }
    }
}

#[test]
fn a_zero_budget_still_evaluates_the_seed() {
    for method in Method::ALL {
        let out = minimise(sphere, &[3.0, 4.0], &settings(method, 0, 1e-6, 0));
        assert_eq!(out.evaluations, 1);
        assert_eq!(out.iterations, 0);
        assert_eq!(out.best_x, vec![3.0, 4.0]);
        assert_eq!(out.best_cost, 25.0);
        assert_eq!(out.initial_cost, 25.0);
    }
}

#[test]
fn no_variables() {
    for method in Method::ALL {
        let out = minimise(|_| 2.5, &[], &settings(method, 100, 1e-6, 0));
        assert_eq!(out.evaluations, 1);
        assert_eq!(out.best_cost, 2.5);
        assert!(out.best_x.is_empty());
    }
}

/// Runs a traced optimisation: the outcome and every evaluated point, in order.
fn traced(method: Method, seed: u64, budget: usize) -> (Outcome, Vec<Vec<u64>>) {
    let mut trace = Vec::new();
    let rosenbrock = |x: &[f64]| {
        x.windows(2).map(|w| 100.0 * (w[1] - w[0] * w[0]).powi(2) + (1.0 - w[0]).powi(2)).sum()
    };
    let out = minimise(
        |x| {
            trace.push(x.iter().map(|v| v.to_bits()).collect());
            rosenbrock(x)
        },
        &[-1.2, 1.0, 0.3, -0.4],
        &settings(method, budget, 1e-10, seed),
    );
    (out, trace)
}

#[test]
fn same_seed_same_result_bit_for_bit() {
    for method in Method::ALL {
        let (a, ta) = traced(method, 1234, 3000);
        let (b, tb) = traced(method, 1234, 3000);
        assert_eq!(a, b, "{method}");
        assert_eq!(ta, tb, "{method}");
        let bits = |o: &Outcome| o.best_x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&a), bits(&b));
        assert_eq!(a.best_cost.to_bits(), b.best_cost.to_bits());
    }
}

#[test]
fn different_seeds_give_different_cma_es_paths() {
    let runs: Vec<_> = (0..6).map(|seed| traced(Method::CmaEs, seed, 500)).collect();
    for i in 0..runs.len() {
        for j in i + 1..runs.len() {
            // The seed is evaluated first by everyone; the samples after it differ.
            assert_eq!(runs[i].1[0], runs[j].1[0]);
            assert_ne!(runs[i].1[1], runs[j].1[1], "seeds {i} and {j}");
            assert_ne!(runs[i].0.best_x, runs[j].0.best_x, "seeds {i} and {j}");
        }
    }
    // Nelder–Mead has no randomness: the seed changes nothing.
    let (a, _) = traced(Method::NelderMead, 1, 500);
    let (b, _) = traced(Method::NelderMead, 2, 500);
    assert_eq!(a, b);
}

/// A quadratic bowl with minimum at (0.5, −0.3, 0.2) inside the unit ball, 1e3 outside it.
fn ball_with_plateau(x: &[f64]) -> f64 {
    if sphere(x) > 1.0 {
        1e3
    } else {
        (x[0] - 0.5).powi(2) + (x[1] + 0.3).powi(2) + (x[2] - 0.2).powi(2)
    }
}

#[test]
fn a_penalty_plateau_is_handled() {
    // From inside the ball, with a first simplex / first generation that reaches the plateau.
    for method in Method::ALL {
        let s = Settings { initial_step: vec![0.8], ..settings(method, 5000, 1e-12, 3) };
        let out = minimise(ball_with_plateau, &[-0.5, 0.3, 0.0], &s);
        assert!(out.best_cost < 1e-8, "{method} {out:?}");
        assert!((out.best_x[0] - 0.5).abs() < 1e-3, "{method} {out:?}");
    }
    // CMA-ES started on the plateau, with a step that sees the ball, finds the bowl.
    let s = Settings { initial_step: vec![1.0], ..settings(Method::CmaEs, 5000, 1e-9, 3) };
    let out = minimise(ball_with_plateau, &[1.2, 0.0, 0.0], &s);
    assert!(out.best_cost < 1e-8, "{out:?}");
    // Nelder–Mead started on the plateau sees no spread and stops at once, keeping the seed.
    let s = settings(Method::NelderMead, 5000, 1e-12, 3);
    let out = minimise(ball_with_plateau, &[1.2, 0.0, 0.0], &s);
    assert!(out.converged);
    assert_eq!(out.best_cost, 1e3);
    assert_eq!(out.best_x, vec![1.2, 0.0, 0.0]);
    assert_eq!(out.evaluations, 4);
}

#[test]
fn nan_costs_never_become_the_best() {
    // NaN on a half-space next to the optimum and at the seed itself.
    let f = |x: &[f64]| {
        if x[0] > 1.1 || x == [3.0, 3.0] {
            f64::NAN
        } else {
            (x[0] - 1.0).powi(2) + (x[1] - 1.0).powi(2)
        }
    };
    for method in Method::ALL {
        let out = minimise(f, &[-1.0, -1.0], &settings(method, 3000, 1e-12, 9));
        assert!(out.best_cost.is_finite() && out.best_cost < 1e-8, "{method} {out:?}");
        let out = minimise(f, &[3.0, 3.0], &settings(method, 3000, 1e-12, 9));
        assert_eq!(out.initial_cost, f64::INFINITY);
        assert!(!out.best_cost.is_nan(), "{method} {out:?}");
        assert!(out.best_x[0] <= 1.1 || out.best_cost == f64::INFINITY, "{method} {out:?}");
    }
    // Everything NaN: the best is the seed at +inf.
    for method in Method::ALL {
        let out = minimise(|_| f64::NAN, &[0.0, 1.0], &settings(method, 200, 1e-6, 1));
        assert_eq!(out.best_cost, f64::INFINITY);
        assert_eq!(out.best_x, vec![0.0, 1.0]);
        assert!(out.evaluations <= 200);
    }
}

#[test]
fn stateful_objective_and_progress() {
    // An FnMut cost owning a cache of the last point, like a warm-start bracket.
    let mut cache: Option<Vec<f64>> = None;
    let mut warm_hits = 0usize;
    let mut seen = Vec::new();
    let s = settings(Method::CmaEs, 400, 0.0, 5);
    let out = minimise_with_progress(
        |x: &[f64]| {
            if cache.as_ref().is_some_and(|c| c.len() == x.len()) {
                warm_hits += 1;
            }
            cache = Some(x.to_vec());
            sphere(x)
        },
        &[1.0, 1.0],
        &s,
        |p| seen.push((p.evaluations, p.best_cost)),
    );
    assert_eq!(out.evaluations, 400);
    assert_eq!(warm_hits, 399);
    assert_eq!(seen.len(), 400);
    assert!(seen.iter().enumerate().all(|(i, (e, _))| *e == i + 1));
    assert!(seen.windows(2).all(|w| w[1].1 <= w[0].1));
    assert_eq!(seen.last().map(|p| p.1), Some(out.best_cost));
}

struct Shared;
impl Objective for Shared {
    fn cost(&self, x: &[f64]) -> f64 {
        (x[0] - 2.0).powi(2)
    }
}

#[test]
fn shared_objective() {
    let out = minimise_objective(&Shared, &[0.0], &settings(Method::NelderMead, 500, 1e-14, 0));
    assert!((out.best_x[0] - 2.0).abs() < 1e-5, "{out:?}");
    let closure = |x: &[f64]| x[0].abs();
    let out = minimise_objective(&closure, &[1.0], &settings(Method::CmaEs, 500, 1e-9, 0));
    assert!(out.best_cost < 1e-6, "{out:?}");
}

#[test]
fn method_names() {
    use clap::ValueEnum;
    for m in Method::ALL {
        assert_eq!(m.to_string().parse::<Method>(), Ok(m));
        assert_eq!(m.to_possible_value().map(|v| v.get_name().to_string()), Some(m.to_string()));
    }
    assert_eq!("nelder-mead".parse::<Method>(), Ok(Method::NelderMead));
    assert_eq!("CMA-ES".parse::<Method>(), Ok(Method::CmaEs));
    assert!("simplex".parse::<Method>().is_err());
    assert_eq!(serde_json::to_string(&Method::CmaEs).ok().as_deref(), Some("\"cma-es\""));
}

#[test]
fn settings_validation_and_repair() {
    let mut s = Settings::new(Method::CmaEs);
    assert!(s.validate(3).is_ok());
    assert_eq!(s.steps_for(2), vec![1.0, 1.0]);
    s.initial_step = vec![0.1, 0.0, f64::NAN];
    assert!(s.validate(3).is_err());
    assert_eq!(s.steps_for(4), vec![0.1, 1.0, 1.0, 1.0]);
    s.initial_step = vec![0.2, 0.3];
    assert!(s.validate(3).is_err());
    s.initial_step = vec![0.2];
    assert_eq!(s.steps_for(3), vec![0.2; 3]);
    s.tolerance = -1.0;
    assert!(s.validate(3).is_err());
    s.tolerance = 0.0;
    s.max_evaluations = 0;
    assert!(s.validate(3).is_err());
    // Bad settings are repaired, not fatal.
    let bad = Settings {
        method: Method::NelderMead,
        max_evaluations: 300,
        tolerance: f64::NAN,
        initial_step: vec![0.0, f64::INFINITY, 5.0, 6.0],
        seed: 0,
    };
    let out = minimise(sphere, &[1.0, 1.0], &bad);
    assert_eq!(out.evaluations, 300);
    assert!(out.best_cost < 1e-6);
}

#[test]
fn cma_es_strategy_parameters() {
    let es = CmaEs::new(&[0.0; 7], &[1.0; 7], 0);
    assert_eq!(es.lambda(), 9);
    assert_eq!(es.mu(), 4);
    let w: Vec<f64> = (1..=4).map(|i| 4.5f64.ln() - (i as f64).ln()).collect();
    let mueff = w.iter().sum::<f64>().powi(2) / w.iter().map(|v| v * v).sum::<f64>();
    assert!((es.mueff() - mueff).abs() < 1e-12, "{}", es.mueff());
    assert!((es.mueff() - 2.6).abs() < 0.01);
    assert_eq!(es.sigma(), 1.0);
    assert_eq!(es.max_std(), 1.0);
    let es = CmaEs::new(&[1.0, 2.0], &[0.5, -2.0], 0);
    assert_eq!(es.lambda(), 6);
    assert_eq!(es.mean(), vec![1.0, 2.0]);
}
