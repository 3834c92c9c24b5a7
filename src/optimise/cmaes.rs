//! CMA-ES as an argmin [`Solver`].
//!
//! The standard (μ/μ_w, λ)-CMA-ES of N. Hansen, "The CMA Evolution Strategy: A Tutorial"
//! (arXiv:1604.00772), with the default strategy parameters of its table 1 / `purecmaes.m`:
//!
//! - λ = 4 + ⌊3 ln n⌋, μ = ⌊λ/2⌋, weights w_i ∝ ln(μ + ½) − ln i (i = 1..μ, summing to 1),
//!   μ_eff = 1 / Σ w_i²;
//! - c_σ = (μ_eff + 2)/(n + μ_eff + 5), d_σ = 1 + 2 max(0, √((μ_eff − 1)/(n + 1)) − 1) + c_σ;
//! - c_c = (4 + μ_eff/n)/(n + 4 + 2μ_eff/n), c_1 = 2/((n + 1.3)² + μ_eff),
//!   c_μ = min(1 − c_1, 2(μ_eff − 2 + 1/μ_eff)/((n + 2)² + μ_eff));
//! - cumulative step-size adaptation with the conjugate path p_σ, the stall indicator h_σ,
//!   the evolution path p_c, and the rank-one plus rank-μ covariance update;
//! - the eigendecomposition C = B D² Bᵀ (nalgebra `SymmetricEigen`) is recomputed every
//!   generation: the problems here are small (n ≲ 10) and the cost dominates.
//!
//! The search runs in scaled coordinates `u = (x − x0) / |initial_step|` (element-wise), so the
//! initial step is 1 in every coordinate; it starts at m = 0, σ = 1, C = I. The state's
//! parameter is reported in the original coordinates.
//!
//! Costs are ranked, never used as values, so large finite penalties do no harm; non-finite
//! costs are ranked as `+∞`. Ties keep the sampling order (a stable sort on `f64::total_cmp`),
//! and the random numbers come from a `ChaCha8Rng` stored in the solver, so a run is
//! reproducible bit for bit from its seed.

use argmin::core::{
    CostFunction, Error, IterState, Problem, Solver, TerminationReason, TerminationStatus, KV,
};
use nalgebra::{DMatrix, DVector, SymmetricEigen};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use super::runner::sanitise;

/// Above this condition number of C the search stops (its eigenvectors are no longer reliable).
pub const MAX_CONDITION: f64 = 1e14;

/// The argmin state used by [`CmaEs`].
pub type CmaState = IterState<Vec<f64>, (), (), (), (), f64>;

/// The (μ/μ_w, λ)-CMA-ES solver. See the [module documentation](self).
#[derive(Debug, Clone)]
pub struct CmaEs {
    n: usize,
    lambda: usize,
    weights: Vec<f64>,
    mueff: f64,
    cc: f64,
    cs: f64,
    c1: f64,
    cmu: f64,
    damps: f64,
    chi_n: f64,
    tolerance: f64,
    origin: DVector<f64>,
    scale: DVector<f64>,
    mean: DVector<f64>,
    sigma: f64,
    c: DMatrix<f64>,
    b: DMatrix<f64>,
    d: DVector<f64>,
    pc: DVector<f64>,
    ps: DVector<f64>,
    generation: u64,
    rng: ChaCha8Rng,
}

impl CmaEs {
    /// A CMA-ES search starting at `x0` with per-coordinate initial standard deviation
    /// `|initial_step[i]|` (a missing, zero or non-finite value counts as 1) and seed `seed`.
    /// The default tolerance is 0 (stop on the evaluation budget only).
    pub fn new(x0: &[f64], initial_step: &[f64], seed: u64) -> Self {
        let n = x0.len();
        let nf = n.max(1) as f64;
        let lambda = 4 + (3.0 * nf.ln()).floor() as usize;
        let mu = lambda / 2;
        let raw: Vec<f64> = (1..=mu).map(|i| (mu as f64 + 0.5).ln() - (i as f64).ln()).collect();
        let sum: f64 = raw.iter().sum();
        let weights: Vec<f64> = raw.iter().map(|w| w / sum).collect();
        let mueff = 1.0 / weights.iter().map(|w| w * w).sum::<f64>();
        let cc = (4.0 + mueff / nf) / (nf + 4.0 + 2.0 * mueff / nf);
        let cs = (mueff + 2.0) / (nf + mueff + 5.0);
        let c1 = 2.0 / ((nf + 1.3).powi(2) + mueff);
        let cmu = (1.0 - c1).min(2.0 * (mueff - 2.0 + 1.0 / mueff) / ((nf + 2.0).powi(2) + mueff));
        let damps = 1.0 + 2.0 * (((mueff - 1.0) / (nf + 1.0)).sqrt() - 1.0).max(0.0) + cs;
        let chi_n = nf.sqrt() * (1.0 - 1.0 / (4.0 * nf) + 1.0 / (21.0 * nf * nf));
        let scale = DVector::from_iterator(
            n,
            (0..n).map(|i| match initial_step.get(i) {
                Some(s) if s.is_finite() && *s != 0.0 => s.abs(),
                _ => 1.0,
            }),
        );
        CmaEs {
            n,
            lambda,
            weights,
            mueff,
            cc,
            cs,
            c1,
            cmu,
            damps,
            chi_n,
            tolerance: 0.0,
            origin: DVector::from_column_slice(x0),
            scale,
            mean: DVector::zeros(n),
            sigma: 1.0,
            c: DMatrix::identity(n, n),
            b: DMatrix::identity(n, n),
            d: DVector::from_element(n, 1.0),
            pc: DVector::zeros(n),
            ps: DVector::zeros(n),
            generation: 0,
            rng: ChaCha8Rng::seed_from_u64(seed),
        }
    }

    /// Stop when `σ·max_i sqrt(C_ii) < tolerance` (scaled coordinates, i.e. in units of the
    /// initial step). A negative or non-finite value counts as 0.
    #[must_use]
    pub fn with_tolerance(mut self, tolerance: f64) -> Self {
        self.tolerance = if tolerance.is_finite() && tolerance > 0.0 { tolerance } else { 0.0 };
        self
    }

    /// The population size λ.
    pub fn lambda(&self) -> usize {
        self.lambda
    }

    /// The parent number μ.
    pub fn mu(&self) -> usize {
        self.weights.len()
    }

    /// The variance-effective selection mass μ_eff.
    pub fn mueff(&self) -> f64 {
        self.mueff
    }

    /// The current step size σ (scaled coordinates).
    pub fn sigma(&self) -> f64 {
        self.sigma
    }

    /// The current mean, in the original coordinates.
    pub fn mean(&self) -> Vec<f64> {
        self.to_original(&self.mean)
    }

    /// The widest standard deviation of the search distribution, `σ·max_i sqrt(C_ii)`, in units
    /// of the initial step: the quantity the tolerance is compared with.
    pub fn max_std(&self) -> f64 {
        self.sigma * self.c.diagonal().iter().fold(0.0_f64, |m, v| m.max(v.abs())).sqrt()
    }

    /// The condition number of C (ratio of its largest to smallest eigenvalue).
    pub fn condition(&self) -> f64 {
        let max = self.d.iter().fold(0.0_f64, |m, v| m.max(*v));
        let min = self.d.iter().fold(f64::INFINITY, |m, v| m.min(*v));
        (max / min).powi(2)
    }

    fn to_original(&self, u: &DVector<f64>) -> Vec<f64> {
        (0..self.n).map(|i| self.origin[i] + self.scale[i] * u[i]).collect()
    }

    fn healthy(&self) -> bool {
        self.sigma.is_finite()
            && self.sigma > 0.0
            && self.c.iter().all(|v| v.is_finite())
            && self.mean.iter().all(|v| v.is_finite())
    }

    /// Recomputes B and D from C (C = B diag(D²) Bᵀ), clamping tiny or negative eigenvalues.
    fn decompose(&mut self) {
        // Keep C exactly symmetric.
        let ct = self.c.transpose();
        self.c = (&self.c + ct) * 0.5;
        let eig = SymmetricEigen::new(self.c.clone());
        let max = eig.eigenvalues.iter().fold(0.0_f64, |m, v| m.max(*v));
        let floor = max / (MAX_CONDITION * 1e2);
        self.d = eig.eigenvalues.map(|v| v.max(floor).sqrt());
        self.b = eig.eigenvectors;
    }
}

impl<O> Solver<O, CmaState> for CmaEs
where
    O: CostFunction<Param = Vec<f64>, Output = f64>,
{
    fn name(&self) -> &str {
        "CMA-ES"
    }

    fn init(
        &mut self,
        problem: &mut Problem<O>,
        state: CmaState,
    ) -> Result<(CmaState, Option<KV>), Error> {
        let x0 = self.mean();
        let c0 = sanitise(problem.cost(&x0)?);
        let kv = argmin::kv!(
            "lambda" => self.lambda as u64;
            "mu" => self.mu() as u64;
            "sigma" => self.sigma;
        );
        Ok((state.param(x0).cost(c0), Some(kv)))
    }

    fn next_iter(
        &mut self,
        problem: &mut Problem<O>,
        state: CmaState,
    ) -> Result<(CmaState, Option<KV>), Error> {
        let n = self.n;
        // Sample and evaluate the generation, in order.
        let mut ys: Vec<DVector<f64>> = Vec::with_capacity(self.lambda);
        let mut costs: Vec<f64> = Vec::with_capacity(self.lambda);
        let mut xs: Vec<Vec<f64>> = Vec::with_capacity(self.lambda);
        for _ in 0..self.lambda {
            let z = DVector::from_iterator(
                n,
                (0..n).map(|_| self.rng.sample::<f64, _>(StandardNormal)),
            );
            let y = &self.b * z.component_mul(&self.d);
            let u = &self.mean + &y * self.sigma;
            let x = self.to_original(&u);
            costs.push(sanitise(problem.cost(&x)?));
            xs.push(x);
            ys.push(y);
        }
        let mut order: Vec<usize> = (0..self.lambda).collect();
        order.sort_by(|&a, &b| costs[a].total_cmp(&costs[b]));

        // Recombination: y_w = Σ w_i y_{i:λ}, m ← m + σ y_w.
        let mut y_w = DVector::zeros(n);
        for (w, &k) in self.weights.iter().zip(&order) {
            y_w.axpy(*w, &ys[k], 1.0);
        }
        self.mean.axpy(self.sigma, &y_w, 1.0);

        // Step-size path with C^{-1/2} y_w = B D^{-1} Bᵀ y_w.
        let inv_sqrt_c_yw = &self.b * (self.b.tr_mul(&y_w).component_div(&self.d));
        self.ps *= 1.0 - self.cs;
        self.ps.axpy((self.cs * (2.0 - self.cs) * self.mueff).sqrt(), &inv_sqrt_c_yw, 1.0);
        let gen = self.generation as f64 + 1.0;
        let ps_norm = self.ps.norm();
        let h_sigma = ps_norm / (1.0 - (1.0 - self.cs).powf(2.0 * gen)).sqrt() / self.chi_n
            < 1.4 + 2.0 / (n as f64 + 1.0);
        let h = if h_sigma { 1.0 } else { 0.0 };

        // Covariance path and rank-one + rank-μ update.
        self.pc *= 1.0 - self.cc;
        self.pc.axpy(h * (self.cc * (2.0 - self.cc) * self.mueff).sqrt(), &y_w, 1.0);
        let delta_h = (1.0 - h) * self.cc * (2.0 - self.cc);
        let mut rank_mu = DMatrix::zeros(n, n);
        for (w, &k) in self.weights.iter().zip(&order) {
            rank_mu.ger(*w, &ys[k], &ys[k], 1.0);
        }
        let old_c = self.c.clone();
        self.c = old_c * (1.0 - self.c1 - self.cmu + self.c1 * delta_h)
            + (&self.pc * self.pc.transpose()) * self.c1
            + rank_mu * self.cmu;

        // Cumulative step-size adaptation.
        self.sigma *= ((self.cs / self.damps) * (ps_norm / self.chi_n - 1.0)).exp();
        self.generation += 1;
        if self.healthy() {
            self.decompose();
        }

        let best = order[0];
        let (best_x, best_cost) = (std::mem::take(&mut xs[best]), costs[best]);
        let kv = argmin::kv!(
            "sigma" => self.sigma;
            "max_std" => self.max_std();
            "condition" => self.condition();
            "h_sigma" => h_sigma;
        );
        Ok((state.param(best_x).cost(best_cost), Some(kv)))
    }

    fn terminate(&mut self, _state: &CmaState) -> TerminationStatus {
        if !self.healthy() {
            return TerminationStatus::Terminated(TerminationReason::SolverExit(
                "CMA-ES numerical breakdown (non-finite step size or covariance)".to_string(),
            ));
        }
        if self.max_std() < self.tolerance {
            return TerminationStatus::Terminated(TerminationReason::SolverConverged);
        }
        if self.condition() > MAX_CONDITION {
            return TerminationStatus::Terminated(TerminationReason::SolverExit(
                "CMA-ES covariance condition number above 1e14".to_string(),
            ));
        }
        TerminationStatus::NotTerminated
    }
}
