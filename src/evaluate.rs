//! One grasp evaluation: close the fingers, analyse the contacts, measure the quality.
//! This is the optimiser's black-box objective and what `grasp-opt eval` prints.

use crate::contact::analyse::{self, AnalyseOptions, Analysis};
use crate::contact::locate::{self, Configuration, LocateOptions, Located, LocatorState};
use crate::contact::overlap::{self, LinkOverlap};
use crate::contact_set::ContactSet;
use crate::model::grasp::GraspFile;
use crate::model::Hand;
use crate::quality::{self, Quality, QualityOptions};
use nalgebra::Isometry3;
use std::time::{Duration, Instant};

/// Contact points up to this fraction beyond the contact threshold belong to a patch (1 µm at the
/// default 0.1 mm), so a patch's far corners do not flicker in and out with the last grid step
/// of the locator's stop (about 1e-7 m of separation).
pub const PREDICTION_SLACK: f64 = 0.01;

/// The index of the best of some evaluated grasps, each given as (force closure, ε, v): the
/// force-closure one with the largest ε, then the largest v (the first of equals); `None` when
/// none is force closure. `grid` and the quality surface `render` draws from its CSV share it.
pub fn best_grasp(grasps: impl IntoIterator<Item = (bool, f64, f64)>) -> Option<usize> {
    let mut best: Option<(usize, f64, f64)> = None;
    for (i, (closure, epsilon, volume)) in grasps.into_iter().enumerate() {
        if closure && best.is_none_or(|(_, e, v)| (epsilon, volume) > (e, v)) {
            best = Some((i, epsilon, volume));
        }
    }
    best.map(|(i, _, _)| i)
}

/// Everything one evaluation produces.
#[derive(Debug, Clone)]
pub struct Evaluation {
    /// The final joint and DOF values, and whether the pose is feasible.
    pub located: Located,
    /// The contact patches.
    pub analysis: Analysis,
    /// The contact set measured.
    pub contact_set: ContactSet,
    /// Force closure, ε, v, signed distance, worst wrench. For an infeasible pose, the reason.
    pub quality: Quality,
    /// Time spent closing the fingers.
    pub locate_time: Duration,
    /// Time spent analysing contacts and measuring quality.
    pub quality_time: Duration,
}

impl Evaluation {
    /// The links of `hand` that overlap each other in this evaluation, made with the palm at
    /// `wrist` ([`overlap::link_overlaps`]); none for an infeasible pose. Measured for the grasps
    /// a command reports, not inside the optimiser's loop.
    pub fn link_overlaps(&self, hand: &Hand, wrist: &Isometry3<f64>) -> Vec<LinkOverlap> {
        match self.located.infeasible {
            None => overlap::link_overlaps(hand, wrist, &self.located.joints),
            Some(_) => Vec::new(),
        }
    }
}

/// Evaluates the grasp of `grasp` at `config` (its own pose and DOFs, or an optimiser's).
pub fn evaluate(
    grasp: &GraspFile,
    config: &Configuration,
    search: locate::ContactSearch,
    quality_options: &QualityOptions,
    state: &mut LocatorState,
) -> Evaluation {
    let measure = |set: &ContactSet| {
        // ε alone comes from the fast boundary search; the volume needs the full hull.
        let q = if quality_options.compute_volume {
            quality::evaluate(set, quality_options)
        } else {
            quality::fast::evaluate(set)
        };
        (q, ())
    };
    evaluate_with(grasp, config, search, state, measure).0
}

/// [`evaluate`] with the quality measured by `measure`, which also returns what it built along
/// the way (`render` keeps the 6-D hull for the slices). `measure` is called once, on the
/// located contact set (empty for an infeasible pose, whose quality then carries the reason).
pub fn evaluate_with<T>(
    grasp: &GraspFile,
    config: &Configuration,
    search: locate::ContactSearch,
    state: &mut LocatorState,
    measure: impl FnOnce(&ContactSet) -> (Quality, T),
) -> (Evaluation, T) {
    let start = Instant::now();
    let options = LocateOptions { threshold: grasp.threshold, search, ..LocateOptions::default() };
    let located = locate::locate(&grasp.hand, &grasp.object, config, &options, state);
    let locate_time = start.elapsed();
    let start = Instant::now();
    let analysis = match &located.infeasible {
        Some(_) => Analysis::default(),
        None => analyse::analyse(
            &grasp.hand,
            &grasp.object,
            &config.wrist,
            &located.joints,
            &grasp.materials,
            &AnalyseOptions {
                threshold: grasp.threshold,
                prediction: grasp.threshold * (1.0 + PREDICTION_SLACK) + options.tolerance,
                merge_distance: grasp.merge_distance,
            },
        ),
    };
    let contact_set = analyse::contact_set(&analysis, &grasp.object, Some(grasp.cone_edges));
    let (mut quality, built) = measure(&contact_set);
    if let Some(reason) = &located.infeasible {
        quality.reason = Some(format!("infeasible pose: {reason}"));
    }
    let evaluation = Evaluation {
        located,
        analysis,
        contact_set,
        quality,
        locate_time,
        quality_time: start.elapsed(),
    };
    (evaluation, built)
}
