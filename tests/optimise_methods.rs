//! Convergence of both methods on standard test functions.

use grasp_opt::optimise::{minimise, Method, Outcome, Settings};

fn sphere(x: &[f64]) -> f64 {
    x.iter().map(|v| (v - 1.0) * (v - 1.0)).sum()
}

fn rosenbrock(x: &[f64]) -> f64 {
    x.windows(2).map(|w| 100.0 * (w[1] - w[0] * w[0]).powi(2) + (1.0 - w[0]).powi(2)).sum()
}

fn settings(method: Method, max_evaluations: usize, tolerance: f64, step: f64) -> Settings {
    Settings { method, max_evaluations, tolerance, initial_step: vec![step], seed: 42 }
}

fn max_error(outcome: &Outcome, optimum: f64) -> f64 {
    outcome.best_x.iter().map(|v| (v - optimum).abs()).fold(0.0, f64::max)
}

fn check(outcome: &Outcome, optimum: f64, x_tol: f64, cost_tol: f64, max_evaluations: usize) {
    assert!(outcome.best_cost < cost_tol, "{outcome:?}");
    assert!(max_error(outcome, optimum) < x_tol, "{outcome:?}");
    assert!(outcome.evaluations <= max_evaluations);
    assert!(outcome.best_cost <= outcome.initial_cost);
}

#[test]
fn nelder_mead_sphere_2_and_7() {
    for n in [2, 7] {
        let s = settings(Method::NelderMead, 5_000, 1e-14, 0.5);
        let out = minimise(sphere, &vec![-1.0; n], &s);
        assert!(out.converged, "{out:?}");
        check(&out, 1.0, 1e-4, 1e-8, 5_000);
    }
}

#[test]
fn cma_es_sphere_2_and_7() {
    for n in [2, 7] {
        let s = settings(Method::CmaEs, 5_000, 1e-8, 0.5);
        let out = minimise(sphere, &vec![-1.0; n], &s);
        assert!(out.converged, "{out:?}");
        check(&out, 1.0, 1e-6, 1e-12, 5_000);
    }
}

#[test]
fn nelder_mead_rosenbrock_2() {
    let s = settings(Method::NelderMead, 5_000, 1e-14, 0.5);
    let out = minimise(rosenbrock, &[-1.2, 1.0], &s);
    check(&out, 1.0, 1e-3, 1e-8, 5_000);
}

#[test]
fn nelder_mead_rosenbrock_7() {
    let s = settings(Method::NelderMead, 5_000, 1e-14, 0.5);
    let out = minimise(rosenbrock, &[0.0; 7], &s);
    check(&out, 1.0, 1e-3, 1e-8, 5_000);
}

#[test]
fn cma_es_rosenbrock_2_and_7() {
    let s = settings(Method::CmaEs, 5_000, 1e-9, 0.5);
    let out = minimise(rosenbrock, &[-1.2, 1.0], &s);
    check(&out, 1.0, 1e-5, 1e-10, 5_000);
    let s = settings(Method::CmaEs, 10_000, 1e-9, 0.5);
    let out = minimise(rosenbrock, &[0.0; 7], &s);
    check(&out, 1.0, 1e-5, 1e-10, 10_000);
}

const OPTIMUM: f64 = 0.3;

/// f(x) = Σ 10^(6 i/(n−1)) (R (x − 0.3))_i², condition number 1e6, R a fixed random rotation.
fn rotated_ellipsoid(n: usize) -> impl Fn(&[f64]) -> f64 {
    use nalgebra::{DMatrix, DVector};
    // A deterministic rotation: QR of a fixed pseudo-random matrix (simple LCG).
    let mut state: u64 = 12345;
    let mut next = || {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((state >> 11) as f64 / (1u64 << 53) as f64) - 0.5
    };
    let m = DMatrix::from_fn(n, n, |_, _| next());
    let r = m.qr().q();
    let scales: Vec<f64> = (0..n).map(|i| 10f64.powf(6.0 * i as f64 / (n - 1) as f64)).collect();
    move |x: &[f64]| {
        let shifted: Vec<f64> = x.iter().map(|v| v - OPTIMUM).collect();
        let y = &r * DVector::from_column_slice(&shifted);
        y.iter().zip(&scales).map(|(v, s)| s * v * v).sum()
    }
}

#[test]
fn cma_es_rotated_ellipsoid_7() {
    let f = rotated_ellipsoid(7);
    let x0 = [-1.0; 7];
    let s = settings(Method::CmaEs, 10_000, 1e-9, 0.5);
    let out = minimise(&f, &x0, &s);
    assert!(out.converged, "{out:?}");
    assert!(out.best_cost < 1e-10, "{out:?}");
    assert!(max_error(&out, OPTIMUM) < 1e-4, "{out:?}");
    assert!(out.evaluations <= 10_000);
}
