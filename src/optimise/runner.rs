//! The cost wrapper (counting, budget, best point, non-finite costs) and the Executor run.

use std::cell::{Cell, RefCell};

use argmin::core::{
    CostFunction, Error, Executor, IterState, Problem, Solver, State, TerminationReason,
    TerminationStatus, KV,
};

use super::{
    cmaes::CmaEs, nelder_mead, Method, Outcome, Progress, Settings, MAX_EVALUATIONS_REACHED,
};

/// The state of one run, shared (by reference) between the cost wrapper and the budget check.
struct Tracker<F, P> {
    cost: RefCell<F>,
    progress: RefCell<P>,
    max_evaluations: usize,
    evaluations: Cell<usize>,
    /// Set when a request was refused because the budget was spent.
    refused: Cell<bool>,
    /// `x0` and its cost, served once to the solver's first request for exactly `x0`.
    seed: RefCell<Option<(Vec<f64>, f64)>>,
    best: RefCell<(Vec<f64>, f64)>,
}

/// Maps a cost to the value the solvers see: non-finite becomes `+∞` (CMA-ES, an argmin
/// solver of its own, applies it too, since its ranking must not meet a NaN).
pub(super) fn sanitise(c: f64) -> f64 {
    if c.is_finite() {
        c
    } else {
        f64::INFINITY
    }
}

impl<F: FnMut(&[f64]) -> f64, P: FnMut(&Progress)> Tracker<F, P> {
    /// One real call of the user's cost, counted and tracked.
    fn call(&self, x: &[f64]) -> f64 {
        let c = sanitise((self.cost.borrow_mut())(x));
        let evaluations = self.evaluations.get() + 1;
        self.evaluations.set(evaluations);
        let best_cost = {
            let mut best = self.best.borrow_mut();
            // The first call always sets the best point (even at +∞), so `best_x` is `x0`.
            if evaluations == 1 || c < best.1 {
                best.0.clear();
                best.0.extend_from_slice(x);
                best.1 = c;
            }
            best.1
        };
        (self.progress.borrow_mut())(&Progress {
            evaluations,
            max_evaluations: self.max_evaluations,
            cost: c,
            best_cost,
        });
        c
    }

    /// A solver's request: served from the seed cache, refused when the budget is spent.
    fn request(&self, x: &[f64]) -> f64 {
        {
            let mut seed = self.seed.borrow_mut();
            if let Some((x0, c0)) = seed.as_ref() {
                let same = x0.len() == x.len()
                    && x0.iter().zip(x).all(|(a, b)| a.to_bits() == b.to_bits());
                if same {
                    let c0 = *c0;
                    *seed = None;
                    return c0;
                }
            }
        }
        if self.exhausted() {
            self.refused.set(true);
            return f64::INFINITY;
        }
        self.call(x)
    }

    fn exhausted(&self) -> bool {
        self.evaluations.get() >= self.max_evaluations
    }
}

/// The argmin cost function: a view of the tracker.
struct Cost<'a, F, P>(&'a Tracker<F, P>);

impl<F: FnMut(&[f64]) -> f64, P: FnMut(&Progress)> CostFunction for Cost<'_, F, P> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, param: &Vec<f64>) -> Result<f64, Error> {
        Ok(self.0.request(param))
    }
}

/// Wraps a solver and stops it when the evaluation budget is spent.
struct Budgeted<'a, S, F, P> {
    inner: S,
    tracker: &'a Tracker<F, P>,
}

type St = IterState<Vec<f64>, (), (), (), (), f64>;

impl<'a, O, S, F, P> Solver<O, St> for Budgeted<'a, S, F, P>
where
    S: Solver<O, St>,
    F: FnMut(&[f64]) -> f64,
    P: FnMut(&Progress),
{
    fn name(&self) -> &str {
        self.inner.name()
    }

    fn init(&mut self, problem: &mut Problem<O>, state: St) -> Result<(St, Option<KV>), Error> {
        self.inner.init(problem, state)
    }

    fn next_iter(
        &mut self,
        problem: &mut Problem<O>,
        state: St,
    ) -> Result<(St, Option<KV>), Error> {
        self.inner.next_iter(problem, state)
    }

    fn terminate(&mut self, state: &St) -> TerminationStatus {
        if self.tracker.exhausted() || self.tracker.refused.get() {
            return TerminationStatus::Terminated(TerminationReason::SolverExit(
                MAX_EVALUATIONS_REACHED.to_string(),
            ));
        }
        self.inner.terminate(state)
    }
}

/// Runs `solver` through argmin's Executor; returns (iterations, termination text, converged).
fn execute<'a, S, F, P>(solver: S, tracker: &'a Tracker<F, P>, x0: &[f64]) -> (u64, String, bool)
where
    S: Solver<Cost<'a, F, P>, St>,
    F: FnMut(&[f64]) -> f64,
    P: FnMut(&Progress),
{
    let solver = Budgeted { inner: solver, tracker };
    let result = Executor::new(Cost(tracker), solver)
        .configure(|state: St| state.param(x0.to_vec()))
        .ctrlc(false)
        .run();
    match result {
        Ok(result) => {
            let state = result.state();
            let (text, converged) = match state.get_termination_reason() {
                Some(TerminationReason::SolverConverged) => {
                    (TerminationReason::SolverConverged.text().to_string(), true)
                }
                Some(reason) => (reason.text().to_string(), false),
                None => ("Undefined".to_string(), false),
            };
            (state.get_iter(), text, converged)
        }
        // Our cost and solvers return no errors; should argmin ever fail, the best point so far
        // is still a valid outcome.
        Err(e) => (0, format!("solver error: {e}"), false),
    }
}

pub(super) fn run<F, P>(cost: F, x0: &[f64], settings: &Settings, progress: P) -> Outcome
where
    F: FnMut(&[f64]) -> f64,
    P: FnMut(&Progress),
{
    let n = x0.len();
    let steps = settings.steps_for(n);
    // Each solver reads a negative or non-finite tolerance as 0.
    let tolerance = settings.tolerance;
    let tracker = Tracker {
        cost: RefCell::new(cost),
        progress: RefCell::new(progress),
        max_evaluations: settings.max_evaluations.max(1),
        evaluations: Cell::new(0),
        refused: Cell::new(false),
        seed: RefCell::new(None),
        best: RefCell::new((x0.to_vec(), f64::INFINITY)),
    };
    let initial_cost = tracker.call(x0);
    *tracker.seed.borrow_mut() = Some((x0.to_vec(), initial_cost));

    let (iterations, termination, converged) = if n == 0 {
        (0, "No variables to optimise".to_string(), true)
    } else if tracker.exhausted() {
        (0, MAX_EVALUATIONS_REACHED.to_string(), false)
    } else {
        match settings.method {
            Method::NelderMead => execute(nelder_mead::solver(x0, &steps, tolerance), &tracker, x0),
            Method::CmaEs => execute(
                CmaEs::new(x0, &steps, settings.seed).with_tolerance(tolerance),
                &tracker,
                x0,
            ),
        }
    };

    let evaluations = tracker.evaluations.get();
    let (best_x, best_cost) = tracker.best.into_inner();
    Outcome { best_x, best_cost, initial_cost, evaluations, iterations, termination, converged }
}
