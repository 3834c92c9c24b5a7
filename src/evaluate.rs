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

/// A difference of ε or v below this fraction of it is rounding (the fast ε is good to about
/// 1e-12 of it): the optimiser keeps a seed that no pose beats by more, and [`best_grasp`] takes
/// grasps this close as tied.
pub const ROUNDING_GAIN: f64 = 1e-9;

/// One evaluated grasp as [`best_grasp`] ranks it.
#[derive(Debug, Clone, Copy)]
pub struct Ranked {
    /// Whether it is force closure (only those are ranked).
    pub force_closure: bool,
    /// ε.
    pub epsilon: f64,
    /// v.
    pub volume: f64,
    /// How far it is from the seed (any measure that is 0 at the seed; 0 for all where there is
    /// no seed), the last tie-break.
    pub distance: f64,
}

/// The index of the best of some evaluated grasps: the force-closure one with the largest ε, then
/// the largest v, then the nearest the seed, then the first, where ε and v within
/// [`ROUNDING_GAIN`] of the largest count as tied (a grid point 10 mm from the seed must not win
/// on 3e-15 of ε); `None` when none is force closure. `grid`, `compare` and the quality surface
/// `render` draws from `grid`'s CSV share it.
pub fn best_grasp(grasps: impl IntoIterator<Item = Ranked>) -> Option<usize> {
    let mut left: Vec<(usize, Ranked)> =
        grasps.into_iter().enumerate().filter(|(_, g)| g.force_closure).collect();
    let tied = |x: f64, top: f64| top - x <= ROUNDING_GAIN * top.abs();
    let top = left.iter().map(|(_, g)| g.epsilon).fold(f64::NEG_INFINITY, f64::max);
    left.retain(|(_, g)| tied(g.epsilon, top));
    let top = left.iter().map(|(_, g)| g.volume).fold(f64::NEG_INFINITY, f64::max);
    left.retain(|(_, g)| tied(g.volume, top));
    left.iter().min_by(|a, b| a.1.distance.total_cmp(&b.1.distance)).map(|(i, _)| *i)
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

#[cfg(test)]
mod tests {
    use super::*;

    fn ranked(force_closure: bool, epsilon: f64, volume: f64, distance: f64) -> Ranked {
        Ranked { force_closure, epsilon, volume, distance }
    }

    /// ε first, v next, each with rounding-level differences tied, then the nearest the seed,
    /// then the first; only force closure counts.
    #[test]
    fn the_best_grasp_ranks_eps_then_v_then_nearness() {
        let seed = ranked(true, 0.339, 1.5, 0.0);
        assert_eq!(best_grasp([]), None);
        assert_eq!(best_grasp([ranked(false, 0.0, 0.0, 0.0)]), None);
        // Not force closure: its (invalid) ε does not count.
        assert_eq!(best_grasp([ranked(false, 0.9, 9.0, 0.0), seed]), Some(1));
        // A lead of 3e-15 in ε is rounding: the seed, nearer, wins; 1e-8 of it is not.
        assert_eq!(best_grasp([ranked(true, 0.339 + 3e-15, 1.5, 100.0), seed]), Some(1));
        assert_eq!(best_grasp([ranked(true, 0.339 * (1.0 + 1e-8), 1.0, 100.0), seed]), Some(0));
        // Tied ε: the larger v wins, however far; tied v too: the nearer; equal: the first.
        assert_eq!(best_grasp([seed, ranked(true, 0.339, 1.6, 100.0)]), Some(1));
        assert_eq!(best_grasp([ranked(true, 0.339, 1.5 + 1e-12, 4.0), seed]), Some(1));
        assert_eq!(
            best_grasp([ranked(true, 0.339, 1.5, 1.0), ranked(true, 0.339, 1.5, 1.0)]),
            Some(0)
        );
    }
}
