//! Nelder–Mead: argmin's [`NelderMead`] with an axis-aligned initial simplex.

use argmin::solver::neldermead::NelderMead;

/// The initial simplex: `x0`, then `x0 + steps[i]·e_i` for every coordinate `i`.
pub fn initial_simplex(x0: &[f64], steps: &[f64]) -> Vec<Vec<f64>> {
    let mut simplex = Vec::with_capacity(x0.len() + 1);
    simplex.push(x0.to_vec());
    for (i, step) in steps.iter().enumerate().take(x0.len()) {
        let mut v = x0.to_vec();
        v[i] += step;
        simplex.push(v);
    }
    simplex
}

/// argmin's Nelder–Mead on [`initial_simplex`], stopping when the sample standard deviation of
/// the vertex costs is below `tolerance` (a negative or non-finite tolerance counts as 0).
pub fn solver(x0: &[f64], steps: &[f64], tolerance: f64) -> NelderMead<Vec<f64>, f64> {
    let tolerance = if tolerance.is_finite() && tolerance > 0.0 { tolerance } else { 0.0 };
    // `with_sd_tolerance` only rejects negative values, which were excluded above.
    NelderMead::new(initial_simplex(x0, steps))
        .with_sd_tolerance(tolerance)
        .unwrap_or_else(|_| NelderMead::new(initial_simplex(x0, steps)))
}
