//! Contact location: close each finger's closing DOF from its open limit until a link touches.
//!
//! # The search
//! A finger's closing DOF `t` moves from its open limit toward its closed limit; we write
//! `t = t_open + direction · u` with `u ≥ 0`. For each moving link L the clearance d_L(u) (parry's
//! distance between the link's convex pieces and the object mesh) is Lipschitz in `u` with constant
//! B_L, a bound on how fast any point of L moves per unit of `u` (the sum over the moving joints
//! before L of |ratio| times the largest distance of a point of L from that joint's origin). So a
//! clearance sample with margin m_L = d_L − threshold certifies that nothing touches for
//! |Δu| ≤ m_L / B_L, on both sides of the sample.
//!
//! 1. **Conservative advancement**: step by [`ADVANCE_FRACTION`] of the certified radius. This can
//!    never step through any part of the object, however thin.
//! 2. **Near contact** (the smallest margin below [`NEAR_MARGIN`]): a secant step on the margin,
//!    going at most [`MAX_UNCERTIFIED_MOTION`] (0.5 mm of link motion) beyond the certified
//!    radius, until a sample brackets the threshold; then regula falsi (Illinois) with bisection
//!    as the fallback, until the separation lies within `tolerance` of the threshold. Only a part
//!    of the object thinner than 0.5 mm across the sweep could be crossed unseen, and only in this
//!    last approach (GraspIt!'s fixed 0.01 rad steps move a Barrett fingertip about 1.5 mm).
//!
//! The stop is the first `u` where the separation reaches the threshold, to within `tolerance`
//! metres of separation (about `tolerance / 0.07` rad for a Barrett finger).
//!
//! # Breakaway
//! When a link stops a finger whose closing DOF is marked breakaway and later joints are still
//! driven by that DOF, the joints up to the stopped link freeze and a second stage closes the later
//! joints alone until they touch (the Barrett distal link after its proximal link is blocked).
//!
//! # Warm start
//! With [`ContactSearch::Warm`], each stage keeps its clearance samples, each with the
//! configuration it was measured in, for the last [`HISTORY`] calls. On the next call every
//! sample's margin is lowered by how far any point of each link can have moved since it was
//! measured: the wrist's translation plus its rotation angle times the link's own distance from
//! the palm origin at the sample, plus what the fixed DOFs and the joints frozen by breakaway can
//! have moved it. The samples whose lowered certificates still overlap certify the start of the
//! sweep without a query (only the samples that extend the certified part are kept). The search
//! resumes where the certificates end, probing first where the nearest earlier search stopped,
//! with its slope as the first secant guess: at most [`MAX_UNCERTIFIED_MOTION`] beyond the
//! certified part, or straight there when no hand point has moved more than that since (the
//! sweep up to that stop was certified free in its own pose).
//! The certified part is free of contact in the new pose, so the result is the cold search's
//! result: the first crossing of the threshold.

use super::clearance::Clearance;
use crate::kinematics;
use crate::model::{Chain, Hand, JointKind, Link, Object};
use nalgebra::Isometry3;
use std::sync::Arc;

/// The default contact threshold: a link touches when its separation is at most this (m).
pub const DEFAULT_THRESHOLD: f64 = 1e-4;
/// The default tolerance on the separation at the stop: it lies within this of the threshold (m).
pub const DEFAULT_TOLERANCE: f64 = 1e-8;
/// Conservative advancement steps by this fraction of the certified radius, so that consecutive
/// samples' certificates overlap and remain usable after a small pose change.
pub const ADVANCE_FRACTION: f64 = 0.9;
/// Below this clearance margin (m) the search switches from advancement to secant steps.
pub const NEAR_MARGIN: f64 = 5e-3;
/// A secant step goes at most this far (m, for any point of a moving link) beyond what the last
/// sample certifies. It bounds the thickness of an object part that a step could cross unseen.
pub const MAX_UNCERTIFIED_MOTION: f64 = 5e-4;
/// A converged stop is moved to a multiple of this (2⁻²⁰ ≈ 9.5e-7 rad or m of closing travel):
/// the first grid point at which the separation reaches the threshold. Searches that converge
/// within their tolerance of each other (warm and cold) then give identical joint values, so
/// everything downstream (contacts, ε, an optimiser's path) is identical too.
pub const STOP_GRID: f64 = 1.0 / 1_048_576.0;
/// The most grid steps the snap to [`STOP_GRID`] may take (it normally takes one or two).
const MAX_SNAP_STEPS: usize = 16;
/// The most clearance evaluations one stage of one finger may take before it gives up.
pub const MAX_STAGE_SAMPLES: usize = 200;

/// How the locator starts its search.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ContactSearch {
    /// Reuse the clearance samples of the last calls (same answer, fewer queries).
    #[default]
    Warm,
    /// Search every finger from its open limit.
    Cold,
}

/// Settings of the contact locator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocateOptions {
    /// A link touches when its separation is at most this (m).
    pub threshold: f64,
    /// The separation at the stop lies within this of `threshold` (m).
    pub tolerance: f64,
    /// Warm or cold search.
    pub search: ContactSearch,
}

impl Default for LocateOptions {
    fn default() -> Self {
        LocateOptions {
            threshold: DEFAULT_THRESHOLD,
            tolerance: DEFAULT_TOLERANCE,
            search: ContactSearch::Warm,
        }
    }
}

/// What a hand configuration fixes before the fingers close.
#[derive(Debug, Clone, PartialEq)]
pub struct Configuration {
    /// The palm's pose in the object (world) frame.
    pub wrist: Isometry3<f64>,
    /// A value for every DOF of the hand; the closing DOFs' values are ignored.
    pub dofs: Vec<f64>,
}

/// How one finger's closing ended.
#[derive(Debug, Clone, PartialEq)]
pub struct FingerOutcome {
    /// The chain index.
    pub chain: usize,
    /// Indices (in the chain) of the links that stopped a stage, in order.
    pub stopped_by: Vec<usize>,
    /// The closing DOF reached its closed limit without a contact on the last stage.
    pub reached_limit: bool,
    /// The last stage ran out of samples ([`MAX_STAGE_SAMPLES`]) before converging.
    pub unconverged: bool,
}

/// The result of [`locate`].
#[derive(Debug, Clone, PartialEq)]
pub struct Located {
    /// The final DOF values (closing DOFs at their stop).
    pub dofs: Vec<f64>,
    /// The final joint values, per chain and joint (they differ from the DOFs' coupling after a
    /// breakaway).
    pub joints: Vec<Vec<f64>>,
    /// `Some(reason)` when the pose is infeasible: a link or the palm penetrates the object in the
    /// open configuration.
    pub infeasible: Option<String>,
    /// One outcome per chain that has a closing DOF.
    pub fingers: Vec<FingerOutcome>,
    /// Clearance (distance) queries made by this call.
    pub queries: usize,
}

/// How many previous calls' samples a warm search draws on (an optimiser's next point is often
/// nearer an older point than the last one: Nelder–Mead alternates around its simplex).
pub const HISTORY: usize = 8;

/// The locator's own state between calls: the warm-start samples of the last [`HISTORY`]
/// feasible calls and a query counter.
/// The hand and object stay immutable; parallel searches each own a state.
#[derive(Debug, Clone, Default)]
pub struct LocatorState {
    pub(crate) history: std::collections::VecDeque<Previous>,
    /// Clearance queries made over all calls with this state.
    pub total_queries: usize,
}

#[derive(Debug, Clone)]
pub(crate) struct Previous {
    /// Clearance margins of the links that do not move while closing (palm first), each with the
    /// configuration it was measured in.
    static_margins: Vec<(f64, Arc<Origin>)>,
    /// Per chain with a closing DOF, the traces of its stages.
    pub(crate) fingers: Vec<Vec<StageTrace>>,
}

/// Where a clearance sample was measured: the wrist pose, the DOF values, and the `u` at which
/// each stage of its finger started (where breakaway froze joints).
#[derive(Debug, Clone, PartialEq)]
struct Origin {
    wrist: Isometry3<f64>,
    dofs: Vec<f64>,
    starts: Vec<f64>,
}

/// One clearance sample of a stage: the closing parameter, the margin (separation − threshold)
/// of each moving link, and where it was measured.
#[derive(Debug, Clone)]
pub(crate) struct Sample {
    pub(crate) u: f64,
    pub(crate) margins: Vec<f64>,
    /// Per moving link, the largest distance of its points from the palm origin: how far a
    /// wrist rotation can move them.
    radii: Vec<f64>,
    origin: Arc<Origin>,
}

#[derive(Debug, Clone)]
pub(crate) struct StageTrace {
    /// Samples in increasing `u`.
    pub(crate) samples: Vec<Sample>,
    /// The stop, the margin's slope d(min margin)/du there, and where they were measured, for a
    /// later call's first guess.
    stop: Option<(f64, f64, Arc<Origin>)>,
}

/// Precomputed motion bounds of one chain.
struct ChainReach {
    /// `reach[j][k]`: an upper bound on the distance from joint j's frame origin to any point of
    /// link k (for joints at or before the link's joint), else 0.
    reach: Vec<Vec<f64>>,
}

impl ChainReach {
    fn new(chain: &Chain) -> ChainReach {
        let step: Vec<f64> = chain
            .joints
            .iter()
            .map(|j| {
                let d = match j.kind {
                    JointKind::Revolute => j.d.abs(),
                    JointKind::Prismatic => (j.d + j.min).abs().max((j.d + j.max).abs()),
                };
                (j.a * j.a + d * d).sqrt()
            })
            .collect();
        let reach = (0..chain.joints.len())
            .map(|j| {
                chain
                    .links
                    .iter()
                    .map(|link| match link.joint {
                        Some(k) if k >= j => step[j..=k].iter().sum::<f64>() + link_radius(link),
                        _ => 0.0,
                    })
                    .collect()
            })
            .collect();
        ChainReach { reach }
    }

    /// How far any point of link `k` can move per unit change of the joints in `joints`, each
    /// changing at `rates[j]` per unit.
    fn speed(&self, chain: &Chain, k: usize, rates: &[f64]) -> f64 {
        chain
            .joints
            .iter()
            .enumerate()
            .filter(|(j, _)| chain.links[k].joint.is_some_and(|lj| *j <= lj))
            .map(|(j, joint)| match joint.kind {
                JointKind::Revolute => rates[j].abs() * self.reach[j][k],
                JointKind::Prismatic => rates[j].abs(),
            })
            .sum()
    }
}

/// The largest distance of a point of `link` from its frame origin.
fn link_radius(link: &Link) -> f64 {
    link_radius_about(link, &Isometry3::identity())
}

/// The largest distance of a point of `link`, placed at `pose` in some frame, from that frame's
/// origin.
fn link_radius_about(link: &Link, pose: &Isometry3<f64>) -> f64 {
    link.pieces
        .iter()
        .flat_map(|p| p.shape.points().iter().map(move |v| (pose * p.local * v).coords.norm()))
        .fold(0.0, f64::max)
}

/// The largest distance of any hand point from the palm origin, in any configuration.
fn hand_radius(hand: &Hand, reaches: &[ChainReach]) -> f64 {
    let palm = link_radius(&hand.palm);
    hand.chains
        .iter()
        .zip(reaches)
        .map(|(chain, r)| {
            let base = chain.base.translation.vector.norm();
            let links = (0..chain.links.len())
                .map(|k| r.reach.first().map_or(link_radius(&chain.links[k]), |row| row[k]))
                .fold(0.0, f64::max);
            base + links
        })
        .fold(palm, f64::max)
}

/// Closes every finger of `hand` around `object` from `config` and returns the final joint values.
///
/// See the module documentation for the search. `state` carries the warm-start samples between
/// calls; it is updated whatever the search mode, so a cold call can seed later warm ones.
pub fn locate(
    hand: &Hand,
    object: &Object,
    config: &Configuration,
    options: &LocateOptions,
    state: &mut LocatorState,
) -> Located {
    let mut clearance = Clearance::new(object);
    let reaches: Vec<ChainReach> = hand.chains.iter().map(ChainReach::new).collect();
    let previous: Vec<&Previous> = match options.search {
        ContactSearch::Warm => state.history.iter().collect(),
        ContactSearch::Cold => Vec::new(),
    };
    let motion = Motion { hand, reaches: &reaches, radius: hand_radius(hand, &reaches), config };

    let mut dofs = config.dofs.clone();
    // Put every closing DOF at its open limit.
    for chain in &hand.chains {
        if let Some(closing) = &chain.closing {
            let dof = &hand.dofs[closing.dof];
            dofs[closing.dof] = if closing.direction >= 0.0 { dof.min } else { dof.max };
        }
    }
    let mut joints = kinematics::joint_values(hand, &dofs);
    let open_poses = kinematics::forward(hand, &config.wrist, &joints);
    let here =
        Arc::new(Origin { wrist: config.wrist, dofs: config.dofs.clone(), starts: Vec::new() });

    // The palm and the links that the closing DOFs do not move: check them once.
    let statics = static_links(hand);
    let mut static_margins = Vec::with_capacity(statics.len() + 1);
    let mut infeasible = None;
    for (index, (link, pose)) in std::iter::once((&hand.palm, open_poses.palm))
        .chain(
            statics.iter().map(|&(c, k)| (&hand.chains[c].links[k], open_poses.chains[c].links[k])),
        )
        .enumerate()
    {
        let certified = previous.iter().find_map(|p| {
            let (margin, origin) = p.static_margins.get(index)?;
            (margin - motion.since(origin, &[], &[]).at(motion.radius) > 0.0)
                .then(|| (*margin, origin.clone()))
        });
        let sample = match certified {
            Some(s) => s,
            None => {
                let d = clearance.of_link(link, &pose);
                if infeasible.is_none() && (d <= 0.0 || clearance.link_inside(link, &pose)) {
                    infeasible = Some(format!(
                        "link `{}` penetrates the object in the open configuration",
                        link.name
                    ));
                }
                (d - options.threshold, here.clone())
            }
        };
        static_margins.push(sample);
    }

    let mut fingers = Vec::new();
    let mut traces = Vec::new();
    for (c, chain) in hand.chains.iter().enumerate() {
        let Some(closing) = &chain.closing else { continue };
        let old_traces: Vec<&Vec<StageTrace>> =
            previous.iter().filter_map(|p| p.fingers.get(traces.len())).collect();
        let context = FingerContext {
            hand,
            chain,
            reach: &reaches[c],
            motion: &motion,
            options,
            dof: closing.dof,
            direction: if closing.direction >= 0.0 { 1.0 } else { -1.0 },
        };
        let (outcome, chain_traces) =
            context.close(c, &mut joints[c], &old_traces, &mut clearance, infeasible.is_none());
        if let Some(reason) = &outcome.1 {
            infeasible.get_or_insert_with(|| reason.clone());
        }
        dofs[closing.dof] = outcome.2;
        fingers.push(outcome.0);
        traces.push(chain_traces);
    }

    state.total_queries += clearance.queries;
    if infeasible.is_none() {
        if state.history.len() == HISTORY {
            state.history.pop_back();
        }
        state.history.push_front(Previous { static_margins, fingers: traces });
    }
    Located { dofs, joints, infeasible, fingers, queries: clearance.queries }
}

/// Bounds on how far hand points can have moved between a sample's origin and this call.
struct Motion<'a> {
    hand: &'a Hand,
    reaches: &'a [ChainReach],
    /// The largest distance of any hand point from the palm origin.
    radius: f64,
    config: &'a Configuration,
}

impl Motion<'_> {
    /// How far hand points can have moved since `origin`, given this call's stage starts and
    /// the speed bound of the joints each stage froze: the wrist's rotation moves a point in
    /// proportion to its distance from the palm origin, everything else by at most a constant.
    fn since(&self, origin: &Origin, starts: &[f64], frozen_speeds: &[f64]) -> MotionBound {
        let shift = (self.config.wrist.translation.vector - origin.wrist.translation.vector).norm();
        let angle = (self.config.wrist.rotation * origin.wrist.rotation.inverse()).angle();
        let dofs = fixed_dof_displacement(self.hand, self.reaches, &origin.dofs, &self.config.dofs);
        let frozen: f64 = frozen_speeds
            .iter()
            .enumerate()
            .map(|(s, speed)| match (origin.starts.get(s + 1), starts.get(s + 1)) {
                (Some(a), Some(b)) if a == b => 0.0,
                (Some(a), Some(b)) => speed * (a - b).abs(),
                _ => f64::INFINITY,
            })
            .sum();
        MotionBound { shift: shift + dofs + frozen, turn: 2.0 * (angle / 2.0).sin() }
    }
}

/// How far a hand point at distance r from the palm origin can have moved: `shift + turn · r`.
#[derive(Debug, Clone, Copy)]
struct MotionBound {
    shift: f64,
    turn: f64,
}

impl MotionBound {
    /// The bound for a point at distance `r` from the palm origin.
    fn at(&self, r: f64) -> f64 {
        self.shift + self.turn * r
    }
}

/// The palm-relative static links: (chain, link) of links no closing DOF moves.
fn static_links(hand: &Hand) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    for (c, chain) in hand.chains.iter().enumerate() {
        let first_driven = chain.closing.as_ref().and_then(|closing| {
            chain.joints.iter().position(|j| j.dof == closing.dof && j.ratio != 0.0)
        });
        for (k, link) in chain.links.iter().enumerate() {
            let moves = match (first_driven, link.joint) {
                (Some(f), Some(lj)) => lj >= f,
                _ => false,
            };
            if !moves && !link.pieces.is_empty() {
                out.push((c, k));
            }
        }
    }
    out
}

/// How far any hand point can move when the non-closing DOFs change from `old` to `new`.
fn fixed_dof_displacement(hand: &Hand, reaches: &[ChainReach], old: &[f64], new: &[f64]) -> f64 {
    let closing: Vec<usize> =
        hand.chains.iter().filter_map(|c| c.closing.as_ref().map(|x| x.dof)).collect();
    hand.chains
        .iter()
        .zip(reaches)
        .map(|(chain, reach)| {
            let rates: Vec<f64> = chain
                .joints
                .iter()
                .map(|j| {
                    if closing.contains(&j.dof) {
                        0.0
                    } else {
                        j.ratio * (new[j.dof] - old[j.dof])
                    }
                })
                .collect();
            (0..chain.links.len()).map(|k| reach.speed(chain, k, &rates)).fold(0.0, f64::max)
        })
        .fold(0.0, f64::max)
}

/// Everything one finger's closing needs that does not change between its stages.
struct FingerContext<'a> {
    hand: &'a Hand,
    chain: &'a Chain,
    reach: &'a ChainReach,
    motion: &'a Motion<'a>,
    options: &'a LocateOptions,
    dof: usize,
    direction: f64,
}

/// One finger's result: outcome, infeasibility reason, final closing DOF value.
type FingerResult = (FingerOutcome, Option<String>, f64);

/// A stage's result: where it stopped (`u`), which link stopped it, and its new trace.
struct StageResult {
    stop_u: f64,
    stopped_by: Option<usize>,
    unconverged: bool,
    penetrating: Option<usize>,
    trace: StageTrace,
}

impl FingerContext<'_> {
    /// The closing DOF value at parameter `u`.
    fn dof_value(&self, u: f64) -> f64 {
        let dof = &self.hand.dofs[self.dof];
        let open = if self.direction > 0.0 { dof.min } else { dof.max };
        open + self.direction * u
    }

    /// Closes the finger of chain `c` in stages; `joints` holds its joint values on entry (the
    /// closing joints at their open values) and its final values on return. `warm` holds the
    /// previous call's traces of this finger.
    fn close(
        &self,
        c: usize,
        joints: &mut [f64],
        warm: &[&Vec<StageTrace>],
        clearance: &mut Clearance,
        check_open: bool,
    ) -> (FingerResult, Vec<StageTrace>) {
        let dof = &self.hand.dofs[self.dof];
        let span = dof.max - dof.min;
        let base = self.motion.config.wrist * self.chain.base;
        let mut moving: Vec<bool> =
            self.chain.joints.iter().map(|j| j.dof == self.dof && j.ratio != 0.0).collect();
        let mut outcome = FingerOutcome {
            chain: c,
            stopped_by: Vec::new(),
            reached_limit: false,
            unconverged: false,
        };
        let mut traces = Vec::new();
        // Where each stage started, and how fast hand points move per unit change of the joints
        // frozen at the start of each later stage.
        let mut starts = vec![0.0];
        let mut frozen_speeds = Vec::new();
        let mut u = 0.0;
        for stage in 0.. {
            let old: Vec<&StageTrace> =
                warm.iter().filter_map(|traces| traces.get(stage)).collect();
            let result = self.stage(
                joints,
                &moving,
                &base,
                &starts,
                &frozen_speeds,
                span,
                &old,
                clearance,
                check_open && stage == 0,
            );
            u = result.stop_u;
            self.set_moving(joints, &moving, u);
            traces.push(result.trace);
            outcome.unconverged = result.unconverged;
            if let Some(k) = result.penetrating {
                let reason = format!(
                    "link `{}` penetrates the object in the open configuration",
                    self.chain.links[k].name
                );
                return ((outcome, Some(reason), self.dof_value(u)), traces);
            }
            let Some(k) = result.stopped_by else {
                outcome.reached_limit = !result.unconverged;
                break;
            };
            outcome.stopped_by.push(k);
            let link_joint = self.chain.links[k].joint.unwrap_or(0);
            let later: Vec<bool> =
                moving.iter().enumerate().map(|(j, m)| *m && j > link_joint).collect();
            if !dof.breakaway || !later.iter().any(|m| *m) {
                break;
            }
            // Breakaway: freeze the joints up to the stopped link; the later joints go on.
            let frozen_rates: Vec<f64> = self
                .chain
                .joints
                .iter()
                .enumerate()
                .map(|(j, joint)| if moving[j] && !later[j] { joint.ratio } else { 0.0 })
                .collect();
            frozen_speeds.push(
                (0..self.chain.links.len())
                    .map(|l| self.reach.speed(self.chain, l, &frozen_rates))
                    .fold(0.0, f64::max),
            );
            starts.push(u);
            moving = later;
        }
        ((outcome, None, self.dof_value(u)), traces)
    }

    /// Sets the moving joints to their coupled values at parameter `u`.
    fn set_moving(&self, joints: &mut [f64], moving: &[bool], u: f64) {
        let t = self.dof_value(u);
        for (j, joint) in self.chain.joints.iter().enumerate() {
            if moving[j] {
                joints[j] = joint.ratio * t + joint.offset;
            }
        }
    }

    /// The links moved by the `moving` joints.
    fn moving_links(&self, moving: &[bool]) -> Vec<usize> {
        self.chain
            .links
            .iter()
            .enumerate()
            .filter(|(_, l)| {
                !l.pieces.is_empty() && l.joint.is_some_and(|lj| moving[..=lj].iter().any(|m| *m))
            })
            .map(|(k, _)| k)
            .collect()
    }

    /// One stage: the `moving` joints close together from `start_u` until a moving link touches
    /// or `u` reaches `span`.
    #[allow(clippy::too_many_arguments)]
    fn stage(
        &self,
        joints: &mut [f64],
        moving: &[bool],
        base: &Isometry3<f64>,
        starts: &[f64],
        frozen_speeds: &[f64],
        span: f64,
        old: &[&StageTrace],
        clearance: &mut Clearance,
        check_open: bool,
    ) -> StageResult {
        let start_u = starts.last().copied().unwrap_or(0.0);
        let here = Arc::new(Origin {
            wrist: self.motion.config.wrist,
            dofs: self.motion.config.dofs.clone(),
            starts: starts.to_vec(),
        });
        let links = self.moving_links(moving);
        let rates: Vec<f64> = self
            .chain
            .joints
            .iter()
            .enumerate()
            .map(|(j, joint)| if moving[j] { joint.ratio } else { 0.0 })
            .collect();
        let speeds: Vec<f64> =
            links.iter().map(|&k| self.reach.speed(self.chain, k, &rates)).collect();
        let max_speed = speeds.iter().copied().fold(0.0, f64::max);
        let threshold = self.options.threshold;
        let tolerance = self.options.tolerance;
        // How far `u` may move from a sample with these margins without any link touching.
        let radius_of = |margins: &[f64]| -> f64 {
            margins
                .iter()
                .zip(&speeds)
                .map(|(m, s)| {
                    if *m <= 0.0 {
                        0.0
                    } else if *s > 0.0 {
                        m / s
                    } else {
                        f64::INFINITY
                    }
                })
                .fold(f64::INFINITY, f64::min)
        };
        let min_of = |margins: &[f64]| margins.iter().copied().fold(f64::INFINITY, f64::min);
        let argmin = |margins: &[f64]| {
            margins.iter().enumerate().min_by(|a, b| a.1.total_cmp(b.1)).map(|(i, _)| links[i])
        };
        let mut samples: Vec<Sample> = Vec::new();
        let finish = |stop_u: f64,
                      stopped_by: Option<usize>,
                      unconverged: bool,
                      penetrating: Option<usize>,
                      mut samples: Vec<Sample>,
                      stop_slope: Option<f64>| {
            samples.sort_by(|a, b| a.u.total_cmp(&b.u));
            let stop =
                stop_slope.filter(|s| s.is_finite() && *s < 0.0).map(|s| (stop_u, s, here.clone()));
            StageResult {
                stop_u,
                stopped_by,
                unconverged,
                penetrating,
                trace: StageTrace { samples, stop },
            }
        };
        if links.is_empty() {
            return finish(span, None, false, None, samples, None);
        }

        // The free side of the bracket: (u, a lower bound on the min margin there, > 0).
        let mut lo: Option<(f64, f64)> = None;
        let mut u = start_u;
        let mut first_slope = None;
        // Certify the start of the sweep with the old samples, lowered by the possible motion.
        if !old.is_empty() {
            let mut moved_since: Vec<(Arc<Origin>, MotionBound)> = Vec::new();
            let mut moved = |origin: &Arc<Origin>| match moved_since
                .iter()
                .find(|(o, _)| Arc::ptr_eq(o, origin))
            {
                Some((_, m)) => *m,
                None => {
                    let m = self.motion.since(origin, starts, frozen_speeds);
                    moved_since.push((origin.clone(), m));
                    m
                }
            };
            let mut candidates: Vec<&Sample> = old
                .iter()
                .flat_map(|t| &t.samples)
                .filter(|s| s.margins.len() == links.len())
                .collect();
            candidates.sort_by(|a, b| a.u.total_cmp(&b.u));
            let mut covered = start_u;
            for sample in candidates {
                let bound = moved(&sample.origin);
                let lowered: Vec<f64> = sample
                    .margins
                    .iter()
                    .zip(&sample.radii)
                    .map(|(m, r)| m - bound.at(*r))
                    .collect();
                let radius = radius_of(&lowered);
                // Keep only samples that extend the certified part: the chain stays short.
                let reach = (sample.u + radius).min(span);
                if radius <= 0.0 || sample.u - radius > covered || reach <= covered {
                    continue;
                }
                covered = reach;
                lo = Some((sample.u, min_of(&lowered)));
                samples.push(sample.clone());
            }
            if lo.is_some() {
                // Probe first where the nearest old search stopped, if that is not far past the
                // certified part, with its slope for the secant step that follows.
                u = covered;
                let nearest = old
                    .iter()
                    .filter_map(|t| t.stop.as_ref())
                    .map(|(stop_u, slope, origin)| {
                        (moved(origin).at(self.motion.radius), *stop_u, *slope)
                    })
                    .min_by(|a, b| a.0.total_cmp(&b.0));
                if let Some((moved, stop_u, slope)) = nearest {
                    // Beyond the certified part, a step may go MAX_UNCERTIFIED_MOTION further; or
                    // straight to the earlier stop when no hand point has moved more than that
                    // since: the sweep up to it was certified free in that pose.
                    let reach = if moved <= MAX_UNCERTIFIED_MOTION {
                        span
                    } else {
                        (covered + MAX_UNCERTIFIED_MOTION / max_speed).min(span)
                    };
                    u = stop_u.clamp(covered, reach);
                    first_slope = Some(slope);
                }
            }
        }

        let to_palm = self.motion.config.wrist.inverse();
        let evaluate = |u: f64, joints: &mut [f64], clearance: &mut Clearance| {
            self.set_moving(joints, moving, u);
            let poses = kinematics::forward_chain(self.chain, base, joints);
            let margins: Vec<f64> = links
                .iter()
                .map(|&k| clearance.of_link(&self.chain.links[k], &poses.links[k]) - threshold)
                .collect();
            let radii: Vec<f64> = links
                .iter()
                .map(|&k| link_radius_about(&self.chain.links[k], &(to_palm * poses.links[k])))
                .collect();
            (margins, radii, poses)
        };

        // Moves a converged stop `u` (min margin `g`) to the first point of the stop grid where
        // the min margin is ≤ 0 while it is > 0 one grid step earlier; returns it and its
        // margins, or `u` itself if the walk does not settle within MAX_SNAP_STEPS.
        let snap = |u: f64,
                    g: f64,
                    margins: Vec<f64>,
                    joints: &mut [f64],
                    clearance: &mut Clearance,
                    samples: &mut Vec<Sample>| {
            let q = STOP_GRID;
            let mut at = |k: f64, joints: &mut [f64], clearance: &mut Clearance| {
                let v = (k * q).clamp(start_u, span);
                if v == u {
                    return (v, margins.clone());
                }
                // A point this call's samples already certify free needs no query: its lower
                // bounds are positive, which is all the walk asks of a free point.
                let certified =
                    samples.iter().filter(|s| Arc::ptr_eq(&s.origin, &here)).find_map(|s| {
                        let bounds: Vec<f64> = s
                            .margins
                            .iter()
                            .zip(&speeds)
                            .map(|(m, sp)| m - sp * (v - s.u).abs())
                            .collect();
                        (min_of(&bounds) > 0.0).then_some(bounds)
                    });
                if let Some(bounds) = certified {
                    return (v, bounds);
                }
                let (m, radii, _) = evaluate(v, joints, clearance);
                samples.push(Sample { u: v, margins: m.clone(), radii, origin: here.clone() });
                (v, m)
            };
            let mut k = (u / q).ceil();
            let (mut p, mut mp) = at(k, joints, clearance);
            let _ = g;
            let mut up = min_of(&mp) > 0.0;
            for _ in 0..MAX_SNAP_STEPS {
                if up {
                    if min_of(&mp) <= 0.0 || p >= span {
                        return (p, mp);
                    }
                    k += 1.0;
                    (p, mp) = at(k, joints, clearance);
                } else {
                    let (b, mb) = at(k - 1.0, joints, clearance);
                    if min_of(&mb) > 0.0 || b <= start_u {
                        return (p, mp);
                    }
                    k -= 1.0;
                    (p, mp) = (b, mb);
                    up = false;
                }
            }
            (u, margins)
        };
        let mut previous: Option<(f64, f64)> = None;
        let mut evaluations = 0;
        loop {
            if evaluations >= MAX_STAGE_SAMPLES {
                return finish(lo.map_or(u, |l| l.0), None, true, None, samples, None);
            }
            evaluations += 1;
            let (margins, radii, poses) = evaluate(u, joints, clearance);
            let g = min_of(&margins);
            if check_open && lo.is_none() && samples.is_empty() {
                let penetrating = links.iter().zip(&margins).find(|(&k, m)| {
                    **m + threshold <= 0.0
                        || clearance.link_inside(&self.chain.links[k], &poses.links[k])
                });
                if let Some((&k, _)) = penetrating {
                    return finish(u, None, false, Some(k), samples, None);
                }
            }
            let slope = previous.map(|(pu, pg)| (g - pg) / (u - pu)).filter(|s| s.is_finite());
            samples.push(Sample { u, margins: margins.clone(), radii, origin: here.clone() });
            if g <= tolerance && lo.is_none() {
                // Already touching where the stage starts.
                return finish(u, argmin(&margins), false, None, samples, slope.or(first_slope));
            }
            if g.abs() <= tolerance {
                let (u, margins) = snap(u, g, margins, joints, clearance, &mut samples);
                return finish(u, argmin(&margins), false, None, samples, slope.or(first_slope));
            }
            if g > 0.0 {
                if u >= span {
                    return finish(span, None, false, None, samples, None);
                }
                let radius = radius_of(&margins);
                let guess = slope.or(first_slope.take()).filter(|s| *s < 0.0);
                let step = match guess {
                    Some(s) if g < NEAR_MARGIN => (-g / s).clamp(
                        radius * ADVANCE_FRACTION,
                        radius + MAX_UNCERTIFIED_MOTION / max_speed,
                    ),
                    _ => radius * ADVANCE_FRACTION,
                };
                previous = Some((u, g));
                lo = Some((u, g));
                u = (u + step).min(span);
                continue;
            }
            // Below the threshold by more than the tolerance: refine the bracket [lo, u].
            let Some((mut lu, mut lg)) = lo else {
                return finish(u, argmin(&margins), false, None, samples, None);
            };
            let (mut hu, mut hg) = (u, g);
            let mut side = 0i8;
            loop {
                if evaluations >= MAX_STAGE_SAMPLES || hu - lu <= f64::EPSILON * hu.abs().max(1.0) {
                    let (margins, _, _) = evaluate(lu, joints, clearance);
                    return finish(lu, argmin(&margins), true, None, samples, None);
                }
                evaluations += 1;
                // Illinois regula falsi; bisection when the interpolant is unusable.
                let mut m = lu + lg * (hu - lu) / (lg - hg);
                if !(m > lu && m < hu) {
                    m = 0.5 * (lu + hu);
                }
                let (margins, radii, _) = evaluate(m, joints, clearance);
                let gm = min_of(&margins);
                samples.push(Sample {
                    u: m,
                    margins: margins.clone(),
                    radii,
                    origin: here.clone(),
                });
                if gm.abs() <= tolerance {
                    let slope = (gm - lg) / (m - lu);
                    let (m, margins) = snap(m, gm, margins, joints, clearance, &mut samples);
                    return finish(m, argmin(&margins), false, None, samples, Some(slope));
                }
                if gm > 0.0 {
                    (lu, lg) = (m, gm);
                    if side == 1 {
                        hg *= 0.5;
                    }
                    side = 1;
                } else {
                    (hu, hg) = (m, gm);
                    if side == -1 {
                        lg *= 0.5;
                    }
                    side = -1;
                }
            }
        }
    }
}
