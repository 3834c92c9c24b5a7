//! Local optimisation of a black-box cost, independent of grasps.
//!
//! Two derivative-free methods run through argmin's [`Executor`](argmin::core::Executor), so they
//! share one cost wrapper, one evaluation budget and one way of reporting:
//!
//! - **Nelder–Mead** ([`Method::NelderMead`]) is argmin's own [`argmin::solver::neldermead::NelderMead`]
//!   (reflection 1, expansion 2, contraction ½, shrink ½). The initial simplex is `x0` plus
//!   `x0 + initial_step[i]·e_i` for every coordinate `i`. It uses no randomness.
//! - **CMA-ES** ([`Method::CmaEs`]) is the standard (μ/μ_w, λ)-CMA-ES of Hansen's tutorial
//!   ("The CMA Evolution Strategy: A Tutorial", 2016), written here as an argmin
//!   [`Solver`](argmin::core::Solver): see [`cmaes::CmaEs`]. The variables are scaled so that the
//!   initial step is 1 in every coordinate (`u_i = (x_i − x0_i) / |initial_step_i|`), the search
//!   starts at `u = 0` with σ = 1 and C = I, so the first generation samples
//!   `x ~ N(x0, diag(initial_step²))`. Its random numbers come from a `ChaCha8Rng` seeded with
//!   [`Settings::seed`].
//!
//! # Stopping rules
//!
//! Every run stops at the first of:
//!
//! - **Budget**: [`Settings::max_evaluations`] calls of the cost. The bound is exact: the cost
//!   wrapper counts every call of the user's cost and, once the budget is spent, refuses further
//!   calls (the solver sees `+∞` for them, the user's cost is *not* called) and the solver stops at
//!   the end of that iteration. So `Outcome::evaluations <= max_evaluations` always, with no
//!   overshoot. A budget of 0 is treated as 1: the seed `x0` is always evaluated.
//! - **Tolerance** ([`Settings::tolerance`]), whose meaning depends on the method:
//!   - Nelder–Mead stops when the sample standard deviation of the costs at the n+1 simplex
//!     vertices is below `tolerance` (argmin's `sd_tolerance`; a *cost* spread, in cost units).
//!     argmin keeps the simplex private, so there is no separate test on the simplex size: on an
//!     exactly flat region (a constant penalty) the spread is 0 and the search stops there. Give
//!     penalties a slope (e.g. a constant plus the distance to the seed) if the search must leave
//!     them.
//!   - CMA-ES stops when `σ·max_i sqrt(C_ii) < tolerance`, the widest standard deviation of the
//!     search distribution, measured in the scaled coordinates, i.e. **in units of the initial
//!     step** (`tolerance = 1e-6` means a millionth of the initial step). It also stops if the
//!     covariance matrix becomes numerically degenerate (condition number above 1e14, or a
//!     non-finite σ or C).
//!
//! A negative or non-finite tolerance is treated as 0 (stop on the budget only).
//!
//! # Costs
//!
//! The cost is minimised. A non-finite cost (NaN, ±∞) is recorded as `+∞`: it never propagates,
//! it loses every ranking, and it never becomes the best point. Large finite penalties are fine:
//! Nelder–Mead only compares costs and CMA-ES only ranks them.
//!
//! The wrapper evaluates `x0` first (before the solver starts; the solver's own request for `x0`
//! is then served from that value, not counted twice) and keeps the best point ever evaluated,
//! so [`Outcome::best_cost`] `<=` [`Outcome::initial_cost`] always holds.
//!
//! # Determinism
//!
//! Evaluation is sequential, ranking uses a stable sort on `f64::total_cmp`, and the only
//! randomness is the seeded `ChaCha8Rng`, so the same cost, `x0` and [`Settings`] give the same
//! [`Outcome`], bit for bit (Nelder–Mead ignores the seed). Different seeds give different
//! CMA-ES paths.
//!
//! # Stateful costs
//!
//! [`minimise`] takes any `FnMut(&[f64]) -> f64`, so the cost may own `&mut` state (a warm-start
//! cache, counters). It is wrapped in a `RefCell` inside an argmin `CostFunction`, whose `cost`
//! takes `&self`. A shared, `Sync` cost can implement [`Objective`] and use [`minimise_objective`].

pub mod cmaes;
pub mod nelder_mead;
pub mod objective;
mod runner;
pub mod seed;

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

pub use cmaes::CmaEs;

/// The default [`Settings::max_evaluations`] of [`minimise`] on any cost. (A grasp search takes
/// its start file's settings, whose defaults are [`crate::model::grasp::OptimiseSection`]'s:
/// 400 evaluations, tolerance 1e-5.)
pub const DEFAULT_MAX_EVALUATIONS: usize = 1000;
/// The default [`Settings::tolerance`] of [`minimise`] on any cost (see
/// [`DEFAULT_MAX_EVALUATIONS`] for a grasp search's).
pub const DEFAULT_TOLERANCE: f64 = 1e-6;
/// The step used for a coordinate whose [`Settings::initial_step`] is missing, zero or not finite.
pub const DEFAULT_STEP: f64 = 1.0;
/// The termination text of a run stopped by the evaluation budget.
pub const MAX_EVALUATIONS_REACHED: &str = "Maximum number of evaluations reached";

/// The optimisation method.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize, clap::ValueEnum,
)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// argmin's Nelder–Mead simplex method (`nelder-mead`).
    #[default]
    NelderMead,
    /// CMA-ES, the covariance matrix adaptation evolution strategy (`cma-es`).
    CmaEs,
}

impl Method {
    /// Every method, in the order they are listed in help texts.
    pub const ALL: [Method; 2] = [Method::NelderMead, Method::CmaEs];

    /// The method's name as written on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            Method::NelderMead => "nelder-mead",
            Method::CmaEs => "cma-es",
        }
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The error of parsing a [`Method`] from a string.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ParseMethodError(pub String);

impl fmt::Display for ParseMethodError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "unknown method `{}`: expected `nelder-mead` or `cma-es`", self.0)
    }
}

impl std::error::Error for ParseMethodError {}

impl FromStr for Method {
    type Err = ParseMethodError;

    /// Parses `nelder-mead` or `cma-es` (ASCII case-insensitive).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Method::ALL
            .into_iter()
            .find(|m| m.name().eq_ignore_ascii_case(s.trim()))
            .ok_or_else(|| ParseMethodError(s.to_string()))
    }
}

/// Optimiser settings. See the [module documentation](self) for the stopping rules.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Settings {
    /// The method.
    pub method: Method,
    /// The most calls of the cost, `x0` included (exact; 0 is treated as 1).
    pub max_evaluations: usize,
    /// Nelder–Mead: the cost spread (sample standard deviation over the simplex vertices) below
    /// which it stops, in cost units. CMA-ES: the widest standard deviation of the search
    /// distribution below which it stops, in units of the initial step.
    pub tolerance: f64,
    /// The initial step per coordinate: the simplex edge along `e_i` for Nelder–Mead, the initial
    /// standard deviation (and the coordinate scaling) for CMA-ES. Empty means
    /// [`DEFAULT_STEP`] everywhere; one value is used for every coordinate; otherwise it must
    /// have one value per coordinate (missing values are [`DEFAULT_STEP`], extra ones ignored).
    /// A zero or non-finite value is replaced by [`DEFAULT_STEP`]; CMA-ES uses the absolute value.
    pub initial_step: Vec<f64>,
    /// The seed of CMA-ES's random numbers (Nelder–Mead is deterministic and ignores it).
    pub seed: u64,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            method: Method::default(),
            max_evaluations: DEFAULT_MAX_EVALUATIONS,
            tolerance: DEFAULT_TOLERANCE,
            initial_step: Vec::new(),
            seed: 0,
        }
    }
}

impl Settings {
    /// Default settings for `method`.
    pub fn new(method: Method) -> Self {
        Settings { method, ..Settings::default() }
    }

    /// The initial step actually used for an `n`-dimensional problem (see [`Settings::initial_step`]).
    pub fn steps_for(&self, n: usize) -> Vec<f64> {
        let raw = |i: usize| match self.initial_step.len() {
            0 => DEFAULT_STEP,
            1 => self.initial_step[0],
            _ => self.initial_step.get(i).copied().unwrap_or(DEFAULT_STEP),
        };
        (0..n)
            .map(|i| {
                let s = raw(i);
                if s.is_finite() && s != 0.0 {
                    s
                } else {
                    DEFAULT_STEP
                }
            })
            .collect()
    }

    /// Checks the settings for an `n`-dimensional problem, for callers that take them from a
    /// user: [`minimise`] itself never fails and repairs bad values as documented on each field.
    pub fn validate(&self, n: usize) -> crate::Result<()> {
        let usage = |m: String| Err(crate::Error::Usage(m));
        if self.max_evaluations == 0 {
            return usage("optimiser: max_evaluations must be at least 1".into());
        }
        if !(self.tolerance.is_finite() && self.tolerance >= 0.0) {
            return usage(format!(
                "optimiser: tolerance must be a finite number >= 0, not {}",
                self.tolerance
            ));
        }
        let len = self.initial_step.len();
        if len > 1 && len != n {
            return usage(format!(
                "optimiser: initial_step has {len} values but there are {n} variables \
                 (give one value, or one per variable)"
            ));
        }
        if let Some(s) = self.initial_step.iter().find(|s| !(s.is_finite() && **s != 0.0)) {
            return usage(format!(
                "optimiser: initial_step values must be finite and non-zero, not {s}"
            ));
        }
        Ok(())
    }
}

/// The result of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Outcome {
    /// The best point ever evaluated (`x0` if nothing was better).
    pub best_x: Vec<f64>,
    /// Its cost (`+∞` if every cost was non-finite). Never NaN, never above `initial_cost`.
    pub best_cost: f64,
    /// The cost of `x0` (`+∞` if it was not finite).
    pub initial_cost: f64,
    /// The number of calls of the cost, `x0` included. Never above `max_evaluations` (or 1).
    pub evaluations: usize,
    /// The number of solver iterations (Nelder–Mead steps or CMA-ES generations).
    pub iterations: u64,
    /// Why the run stopped, in words (argmin's termination text, or [`MAX_EVALUATIONS_REACHED`]).
    pub termination: String,
    /// Whether the run stopped on its tolerance (rather than the budget or a breakdown).
    pub converged: bool,
}

/// What a progress callback sees after every call of the cost.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// Calls of the cost so far.
    pub evaluations: usize,
    /// The budget.
    pub max_evaluations: usize,
    /// The cost just computed (`+∞` if it was not finite).
    pub cost: f64,
    /// The best cost so far.
    pub best_cost: f64,
}

/// A shared, thread-safe cost to minimise. Stateful costs can instead be passed to [`minimise`]
/// as an `FnMut` closure that owns its state.
pub trait Objective: Sync {
    /// The cost of `x` (minimised). Non-finite values are treated as `+∞`.
    fn cost(&self, x: &[f64]) -> f64;
}

impl<F: Fn(&[f64]) -> f64 + Sync> Objective for F {
    fn cost(&self, x: &[f64]) -> f64 {
        self(x)
    }
}

/// Minimises `cost` from `x0` with `settings`. Never fails and never panics on bad settings
/// (see [`Settings`] for how they are repaired; [`Settings::validate`] reports them instead).
///
/// ```
/// use grasp_opt::optimise::{minimise, Method, Settings};
///
/// let settings = Settings { method: Method::CmaEs, tolerance: 1e-8, ..Settings::default() };
/// let mut calls = 0; // the cost may own mutable state
/// let out = minimise(|x| { calls += 1; (x[0] - 1.0).powi(2) + (x[1] + 2.0).powi(2) }, &[0.0, 0.0], &settings);
/// assert!(out.best_cost <= out.initial_cost && out.best_cost < 1e-10);
/// assert_eq!(out.evaluations, calls);
/// assert!(out.evaluations <= settings.max_evaluations);
/// ```
pub fn minimise<F: FnMut(&[f64]) -> f64>(cost: F, x0: &[f64], settings: &Settings) -> Outcome {
    runner::run(cost, x0, settings, |_: &Progress| {})
}

/// [`minimise`], calling `progress` after every call of the cost (for a progress bar).
pub fn minimise_with_progress<F, P>(
    cost: F,
    x0: &[f64],
    settings: &Settings,
    progress: P,
) -> Outcome
where
    F: FnMut(&[f64]) -> f64,
    P: FnMut(&Progress),
{
    runner::run(cost, x0, settings, progress)
}

/// [`minimise`] for a shared [`Objective`].
pub fn minimise_objective<O: Objective + ?Sized>(
    objective: &O,
    x0: &[f64],
    settings: &Settings,
) -> Outcome {
    minimise(|x| objective.cost(x), x0, settings)
}
