//! The grasp objective: a black box of the incremental contact locator and the quality measure,
//! over the wrist pose (a local translation and rotation vector in the seed palm frame) and the
//! selected non-closing DOFs.

use super::{minimise_with_progress, Outcome, Progress, Settings};
use crate::contact::locate::{Configuration, ContactSearch, LocatorState};
use crate::evaluate::{evaluate, Evaluation, ROUNDING_GAIN};
use crate::model::grasp::{GraspFile, ObjectiveKind};
use crate::quality::QualityOptions;
use crate::text::signed_fixed;
use nalgebra::{Isometry3, Vector3};
use std::cell::Cell;
use std::time::Duration;

/// The cost of an infeasible pose (penetration in the open configuration, or a DOF outside its
/// range) or of one where nothing touches, plus the distance from the seed in initial steps so
/// the search has a way back. Any touching grasp costs less: its cost is −ε, −v or −(signed
/// distance) ≤ about 2. (Without contact the signed distance is 0, which would rank a hand that
/// touches nothing above a touching one whose wrenches miss the origin.)
pub const INFEASIBLE_COST: f64 = 10.0;

/// A grasp problem: the seed and which variables the optimiser moves.
pub struct GraspProblem<'a> {
    /// The grasp file (hand, object, seed configuration, settings).
    pub grasp: &'a GraspFile,
    /// The variable names (x, y, z, rx, ry, rz, or DOF names).
    pub variables: Vec<String>,
    /// What is maximised.
    pub objective: ObjectiveKind,
    /// Warm or cold contact search.
    pub search: ContactSearch,
}

/// The result of [`GraspProblem::optimise`].
pub struct GraspOptimum {
    /// The seed's evaluation.
    pub initial: Evaluation,
    /// The seed's configuration.
    pub initial_config: Configuration,
    /// The optimum's evaluation (re-evaluated with a full quality report).
    pub optimum: Evaluation,
    /// The optimum's configuration.
    pub optimum_config: Configuration,
    /// The optimiser's outcome.
    pub outcome: Outcome,
    /// Clearance queries over the whole run.
    pub clearance_queries: usize,
    /// Time spent closing the fingers, over every evaluation (seed and optimum included).
    pub locate_time: Duration,
    /// Time spent analysing contacts and measuring quality, over every evaluation.
    pub quality_time: Duration,
}

impl<'a> GraspProblem<'a> {
    /// The problem `grasp` describes: its `[optimise]` section's variables and objective.
    pub fn from_file(grasp: &'a GraspFile, search: ContactSearch) -> Self {
        GraspProblem {
            grasp,
            variables: grasp.optimise.variables.clone(),
            objective: grasp.optimise.objective,
            search,
        }
    }

    /// The optimiser settings of the grasp file's `[optimise]` section (method, evaluation
    /// budget, tolerance, seed), with this problem's initial steps.
    pub fn file_settings(&self) -> Settings {
        let o = &self.grasp.optimise;
        Settings {
            method: o.method,
            max_evaluations: o.max_evaluations,
            tolerance: o.tolerance,
            initial_step: self.steps(),
            seed: o.seed,
        }
    }
}

impl GraspProblem<'_> {
    /// The configuration at variable vector `x` (the seed at `x = 0`).
    pub fn configuration(&self, x: &[f64]) -> Configuration {
        let seed = &self.grasp.config;
        let (mut t, mut r) = (Vector3::zeros(), Vector3::zeros());
        let mut dofs = seed.dofs.clone();
        for (name, value) in self.variables.iter().zip(x) {
            match name.as_str() {
                "x" => t.x = *value,
                "y" => t.y = *value,
                "z" => t.z = *value,
                "rx" => r.x = *value,
                "ry" => r.y = *value,
                "rz" => r.z = *value,
                dof => {
                    if let Some(i) = self.grasp.hand.dof_index(dof) {
                        dofs[i] += value;
                    }
                }
            }
        }
        Configuration { wrist: seed.wrist * Isometry3::new(t, r), dofs }
    }

    /// The initial step of each variable: the start file's step length or angle. A DOF's step
    /// points toward the farther end of its range, so Nelder–Mead's first simplex stays in range
    /// when the seed sits at one end (the DLR hand's default flexion is its maximum) and the
    /// step fits in the range.
    pub fn steps(&self) -> Vec<f64> {
        let o = &self.grasp.optimise;
        let hand = &self.grasp.hand;
        self.variables
            .iter()
            .map(|v| match v.as_str() {
                "x" | "y" | "z" => o.step_length,
                "rx" | "ry" | "rz" => o.step_angle,
                dof => match hand.dof_index(dof) {
                    Some(i) => {
                        let step = match hand.dof_kind(i) {
                            crate::model::JointKind::Prismatic => o.step_length,
                            crate::model::JointKind::Revolute => o.step_angle,
                        };
                        let (range, at) = (&hand.dofs[i], self.grasp.config.dofs[i]);
                        if range.max - at < at - range.min {
                            -step
                        } else {
                            step
                        }
                    }
                    None => o.step_angle,
                },
            })
            .collect()
    }

    /// The cost of an evaluation: −ε (or −v) with force closure, −(signed distance) before it,
    /// [`INFEASIBLE_COST`] plus the distance from the seed for an infeasible pose or one without
    /// contact. Never NaN.
    pub fn cost_of(&self, e: &Evaluation, x: &[f64]) -> f64 {
        let q = &e.quality;
        let cost = if e.located.infeasible.is_some() || e.contact_set.contacts.is_empty() {
            f64::NAN
        } else if q.force_closure {
            match self.objective {
                ObjectiveKind::Epsilon => -q.epsilon,
                ObjectiveKind::Volume => -q.volume,
            }
        } else {
            -q.signed_distance
        };
        if cost.is_finite() {
            cost
        } else {
            INFEASIBLE_COST + self.seed_distance(x)
        }
    }

    /// The distance of `x` from the seed, in initial steps.
    fn seed_distance(&self, x: &[f64]) -> f64 {
        x.iter().zip(self.steps()).map(|(v, s)| (v / s).powi(2)).sum::<f64>().sqrt()
    }

    /// Whether every DOF of `config` lies in its range.
    fn in_range(&self, config: &Configuration) -> bool {
        self.grasp.hand.dofs.iter().zip(&config.dofs).all(|(d, v)| *v >= d.min && *v <= d.max)
    }

    /// Quality options of the search: the volume only when it is the objective.
    fn search_quality(&self) -> QualityOptions {
        QualityOptions { compute_volume: self.objective == ObjectiveKind::Volume }
    }

    /// Runs the optimiser from the seed; `progress` is called after every evaluation.
    pub fn optimise(&self, settings: &Settings, progress: impl FnMut(&Progress)) -> GraspOptimum {
        let mut state = LocatorState::default();
        let full = QualityOptions::default();
        let initial_config = self.grasp.config.clone();
        let times = Cell::new((Duration::ZERO, Duration::ZERO));
        let timed = |e: Evaluation| {
            let (l, q) = times.get();
            times.set((l + e.locate_time, q + e.quality_time));
            e
        };
        let initial = timed(evaluate(self.grasp, &initial_config, self.search, &full, &mut state));
        let search_quality = self.search_quality();
        let cost = |x: &[f64]| {
            let config = self.configuration(x);
            if !self.in_range(&config) {
                return INFEASIBLE_COST + self.seed_distance(x);
            }
            let e = timed(evaluate(self.grasp, &config, self.search, &search_quality, &mut state));
            self.cost_of(&e, x)
        };
        let x0 = vec![0.0; self.variables.len()];
        let mut outcome = minimise_with_progress(cost, &x0, settings, progress);
        if !gains_beyond_rounding(outcome.initial_cost, outcome.best_cost) {
            // A pose that beats the seed by rounding alone is no better: the seed is the optimum
            // (Nelder–Mead from grasp 3 moved 2.5 mm for a gain of 1.3e-15 in ε, and v fell 5 %).
            outcome.best_x = x0;
            outcome.best_cost = outcome.initial_cost;
        }
        let optimum_config = self.configuration(&outcome.best_x);
        let optimum = if outcome.best_x.iter().all(|&v| v == 0.0) {
            initial.clone()
        } else {
            timed(evaluate(self.grasp, &optimum_config, self.search, &full, &mut state))
        };
        let (locate_time, quality_time) = times.get();
        GraspOptimum {
            initial,
            initial_config,
            optimum,
            optimum_config,
            outcome,
            clearance_queries: state.total_queries,
            locate_time,
            quality_time,
        }
    }
}

/// Whether a search from a seed of cost `initial` to `best` gained more than rounding
/// ([`ROUNDING_GAIN`]); if not, the optimiser keeps the seed and the report says no pose beat it.
pub fn gains_beyond_rounding(initial: f64, best: f64) -> bool {
    if initial.is_finite() {
        initial - best > ROUNDING_GAIN * initial.abs()
    } else {
        best.is_finite()
    }
}

/// Whether `name` is a rotation coordinate of the pose (`rx`, `ry`, `rz`), not a translation.
pub fn is_rotation(name: &str) -> bool {
    matches!(name, "rx" | "ry" | "rz")
}

/// How far a point `offset` (m / rad along the pose coordinates `names`) is from the seed, for
/// ranking tied grid points: the squared length of its offset in mm and degrees.
pub fn seed_distance(names: &[String], offset: &[f64]) -> f64 {
    names.iter().zip(offset).map(|(n, &v)| shown_value(n, v).powi(2)).sum()
}

/// A variable's value for people: mm for translations (`x`, `y`, `z`), degrees for rotations
/// (`rx`, `ry`, `rz`).
pub fn shown_value(name: &str, v: f64) -> f64 {
    if is_rotation(name) {
        v.to_degrees()
    } else {
        v * 1e3
    }
}

/// The decimals that show offsets along a coordinate stepped by `step` (m or rad) in mm or
/// degrees: 2, or as many as keep the step at 10 units of the last digit or more (a 1 µm step
/// shows as 0.0010 mm, not 0.00). A zero step (a coordinate held at one value) gets 2.
pub fn shown_decimals(name: &str, step: f64) -> usize {
    let shown = shown_value(name, step).abs();
    if shown == 0.0 {
        return 2;
    }
    (2..=9).find(|&d| shown * 10f64.powi(d as i32) >= 10.0 - 1e-9).unwrap_or(9)
}

/// A grid point's offset for people: "x = +30.00 mm, y = +0.00 mm", with the decimals the
/// `steps` need ([`shown_decimals`]).
pub fn offset_text(names: &[String], offset: &[f64], steps: &[f64]) -> String {
    let at: Vec<String> = names
        .iter()
        .zip(offset)
        .zip(steps)
        .map(|((n, &v), &s)| {
            let shown = signed_fixed(shown_value(n, v), shown_decimals(n, s));
            format!("{n} = {shown} {}", shown_unit(n))
        })
        .collect();
    at.join(", ")
}

/// The unit of [`shown_value`].
pub fn shown_unit(name: &str) -> &'static str {
    if is_rotation(name) {
        "deg"
    } else {
        "mm"
    }
}
