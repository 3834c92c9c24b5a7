//! Contact location: close each finger's closing DOF from its open limit until a link touches.
//!
//! # The search
//! A finger's closing DOF `t` moves from its open limit toward its closed limit; we write
//! `t = t_open + direction · u` with `u ≥ 0`. For each moving link L the clearance d_L(u) (parry's
//! distance between the link's convex pieces and the object mesh) is Lipschitz in `u` with constant
//! B_L, a bound on how fast any point of L moves per unit of `u`: the sum over the moving joints
//! before L of |ratio| times a bound on the distance of L's points from that joint's origin (the
//! distances between the joint origins up to L's own joint, plus L's exact largest distance from
//! its own joint's origin, which no value of a revolute joint changes). So a clearance sample with
//! margin m_L = d_L − threshold certifies that nothing touches for |Δu| ≤ m_L / B_L, on both sides
//! of the sample.
//!
//! 1. **Conservative advancement**: step by [`ADVANCE_FRACTION`] of the certified radius. This can
//!    never step through any part of the object, however thin.
//! 2. **Near contact** (the smallest margin below [`NEAR_MARGIN`]): a secant step on the margin
//!    (its slope from this call's last two samples, or the earlier stop's slope after a warm start)
//!    to the [`STOP_GRID`] point at or after the predicted crossing (so that a touching sample
//!    there already is a grid probe), going at most [`MAX_UNCERTIFIED_MOTION`] (0.5 mm of link
//!    motion, each link by its own speed bound) beyond where the sample certifies each moving link
//!    free; where the margin is not falling (a link passing close by an edge) the step goes that
//!    far, not the certified radius alone, which shrinks with the margin and would crawl past a
//!    near miss (hundreds of samples). Only a part of the object thinner than 0.5 mm across the
//!    sweep could be crossed unseen, and only near it (GraspIt!'s fixed 0.01 rad steps move a
//!    Barrett fingertip about 1.5 mm).
//! 3. **Grid**: once a sample brackets the threshold, or the secant step predicts the crossing
//!    within [`GRID_WINDOW`] steps of the [`STOP_GRID`] (or the margin is within `tolerance`),
//!    every further probe is a grid point: the first one at or after the regula falsi (Illinois)
//!    or secant estimate, kept inside the bracket and moved off the points already probed. The
//!    stage ends at the grid point `k·q` whose min margin is ≤ 0 while it is > 0 at `(k − 1)·q`
//!    (or the stage starts between them), normally two probes after the switch.
//!
//! The stop is thus the first grid point at which the separation reaches the threshold (the
//! separation there lies within one grid step's motion, about 1e-7 m for a Barrett finger, of the
//! threshold). Warm and cold searches that bracket the same crossing give identical joint values,
//! so everything downstream (contacts, ε, an optimiser's path) is identical too.
//!
//! **Lazy links.** A sample queries the moving links in order of their lower bounds (from this
//! call's earlier samples, `m − B_L·|Δu|`, and from the warm start's lowered old samples) and
//! stops as soon as the next link's bound exceeds the smallest margin found: that link cannot be
//! the closest, so the minimum is exact, and its bound is stored as its margin (a valid
//! certificate). A Barrett finger's distal link is seldom queried while its proximal link closes.
//!
//! # Breakaway
//! When a link stops a finger whose closing DOF is marked breakaway and later joints are still
//! driven by that DOF, the joints up to the stopped link freeze and a second stage closes the later
//! joints alone until they touch (the Barrett distal link after its proximal link is blocked).
//!
//! # Warm start
//! With [`ContactSearch::Warm`], each stage keeps its clearance samples, each with the
//! configuration it was measured in, for the last [`HISTORY`] calls. The next call draws on the
//! stage's trace measured nearest its pose (by how far the stage's links can have moved since that
//! trace's stop): the older ones' samples would be lowered by more, and sorting them in costs more
//! than the few queries they save. Each of that trace's samples has its margin lowered by how far
//! any point of each link can have moved since it was measured. A stage's links hang from its frame
//! (the one its first moving joint turns in) through joints that only `u` drives, so at equal `u`
//! they move as that frame moves: the wrist, the fixed DOFs before it (the Barrett spread) and the
//! joints breakaway froze (where the proximal link stopped) together, with no sum of separate
//! bounds. A point p of the frame moves by `ΔR·p + Δt` (the difference of the frame's two poses
//! applied to it), whose length is convex in p, so no point of the link's bounding box (held in
//! the frame where the sample was measured) moves farther than one of its eight corners: the
//! bound is the largest corner motion, plus what fixed DOFs after the frame can have moved it
//! (none in the shipped hands). It is exact for a link that is one box, as the Barrett's are; the
//! frame's change is computed once per earlier call and stage. Each link's lowered margins then
//! certify the start of its sweep without a query, where consecutive certificates overlap
//! (`extend_coverage`; a link not queried at a sample holds only a bound carried from other
//! samples, so each link's part is chained on its own, and only the samples that extend some
//! link's part are kept). The lowered margins that stay positive serve as lazy-link bounds.
//! The search resumes where the links' parts end, probing first where the nearest earlier search
//! stopped, with its slope as the first secant guess, but at most [`MAX_UNCERTIFIED_MOTION`] beyond
//! the certified part (per link, from the lowered bounds there), as a cold search's secant step
//! goes. A probe there that is free but does not certify the way back to the certified part sends
//! the search back to its end: the new pose may touch in between where the earlier one only came
//! near, and a cold search would stop there. (A gap in the earlier search's own samples, where
//! its secant steps went beyond a certificate, is not bridged either: such gaps lie where the
//! earlier pose came nearest, exactly where a small motion makes a new contact.) The search goes
//! on from the probe, without measuring it again, once a sample there certifies the gap up to
//! the probe's own certificate, or when a step would reach or pass it: no step jumps over the
//! probe, whose margin may be small (a near miss that the new pose turns into a graze).
//! The certified part is free of contact in the new pose, so the result is the cold search's
//! result: the first crossing of the threshold.
//!
//! The clearance queries' own memory ([`super::clearance::Memory`]: the triangles near each
//! link piece and its last GJK simplex) is kept between warm calls as well; a cold call starts
//! it afresh. It changes what a query costs, not what it answers.

use super::clearance::{Clearance, Memory};
use crate::kinematics;
use crate::model::{Chain, Closing, Hand, Joint, JointKind, Link, Object};
use nalgebra::{Isometry3, Matrix3, Point3, Vector3};
use std::sync::Arc;

/// The default contact threshold: a link touches when its separation is at most this (m).
pub const DEFAULT_THRESHOLD: f64 = 1e-4;
/// The default tolerance (m): a sample whose separation lies within this of the threshold moves
/// the search to the [`STOP_GRID`] at once.
pub const DEFAULT_TOLERANCE: f64 = 1e-8;
/// Conservative advancement steps by this fraction of the certified radius, so that consecutive
/// samples' certificates overlap and remain usable after a small pose change.
pub const ADVANCE_FRACTION: f64 = 0.9;
/// Below this clearance margin (m) the search switches from advancement to secant steps.
pub const NEAR_MARGIN: f64 = 5e-3;
/// A secant step goes at most this far (m, for any point of a moving link) beyond what the last
/// sample certifies. It bounds the thickness of an object part that a step could cross unseen.
pub const MAX_UNCERTIFIED_MOTION: f64 = 5e-4;
/// The stop is a multiple of this (2⁻²⁰ ≈ 9.5e-7 rad or m of closing travel): the first grid
/// point at which the separation reaches the threshold. Searches that bracket the same crossing
/// (warm and cold) then give identical joint values.
pub const STOP_GRID: f64 = 1.0 / 1_048_576.0;
/// The search moves to the grid once the secant step predicts the crossing within this many
/// [`STOP_GRID`] steps: from there each probe is a grid point, and two adjacent ones (free,
/// touching) end the stage.
pub const GRID_WINDOW: f64 = 64.0;
/// The most clearance evaluations one stage of one finger may take before it gives up.
pub const MAX_STAGE_SAMPLES: usize = 200;
/// Margins are kept at most this (m). A clearance query's error grows with the distance (GJK
/// stops at a relative tolerance: about 5e-9 of it, 0.1 m at 1e9 m), and a far sample's margin
/// lowered by the long motion back to the object would be mostly that error. Capped, a margin
/// still certifies a hand-sized finger's whole sweep, and its error stays below 1e-8 m.
pub const MAX_MARGIN: f64 = 1.0;

/// The margin (separation − threshold, at most [`MAX_MARGIN`]) of a clearance `separation`.
fn margin(separation: f64, threshold: f64) -> f64 {
    (separation - threshold).min(MAX_MARGIN)
}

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
    /// A sample whose separation lies within this of `threshold` (m) ends the approach: the
    /// search moves to the stop grid ([`STOP_GRID`]).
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
    /// The closing DOF's value where this chain stopped (rad or m). A DOF that closes several
    /// chains reports one value in [`Located::dofs`]: without breakaway every chain is held where
    /// the first stopped, so this is that value; with breakaway each chain keeps its own stop,
    /// and the DOF reports the most closed.
    pub stop: f64,
}

impl FingerOutcome {
    /// A finger of chain `chain` left open, its closing DOF at `open` (that of an infeasible
    /// pose, which is not analysed).
    fn open(chain: usize, open: f64) -> FingerOutcome {
        FingerOutcome {
            chain,
            stopped_by: Vec::new(),
            reached_limit: false,
            unconverged: false,
            stop: open,
        }
    }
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
    /// open configuration. The pose is then not analysed: `dofs`, `joints` and `fingers` give
    /// the open configuration (the search stops at the first such link).
    pub infeasible: Option<String>,
    /// One outcome per chain that has a closing DOF.
    pub fingers: Vec<FingerOutcome>,
    /// Clearance (distance) queries made by this call.
    pub queries: usize,
}

/// How many previous calls' samples a warm search draws on (an optimiser's next point is often
/// nearer an older point than the last one: Nelder–Mead alternates around its simplex).
pub const HISTORY: usize = 4;

/// The locator's own state between calls: the warm-start samples of the last [`HISTORY`]
/// feasible calls, what the clearance queries remember of each link piece, and a query counter.
/// A state serves one hand and one object, which stay immutable; parallel searches each own a
/// state.
#[derive(Debug, Clone, Default)]
pub struct LocatorState {
    pub(crate) history: std::collections::VecDeque<Previous>,
    /// Clearance queries made over all calls with this state.
    pub total_queries: usize,
    /// What the clearance queries of the last call remember (warm searches start from it).
    pub(crate) memory: Memory,
    /// The motion bounds of the hand's chains, with the address of the hand they were computed
    /// for: they depend on the hand alone, so they are computed once.
    reaches: Option<(usize, Arc<[ChainReach]>)>,
}

#[derive(Debug, Clone)]
pub(crate) struct Previous {
    /// Clearance margins of the links that do not move while closing (palm first), each with the
    /// link's box placed in the palm frame and the configuration it was measured in.
    static_margins: Vec<(f64, PlacedBox, Arc<Pose>)>,
    /// Per chain with a closing DOF, the traces of its stages.
    pub(crate) fingers: Vec<Vec<StageTrace>>,
}

/// The configuration of one `locate` call: the wrist pose and the DOF values.
#[derive(Debug, Clone, PartialEq)]
struct Pose {
    wrist: Isometry3<f64>,
    dofs: Vec<f64>,
}

/// Where a clearance sample was measured: the call's pose, and the world pose of its stage's
/// frame (the frame about whose axis the stage's first moving joint turns). Everything the stage
/// moves hangs from that frame through joints that only `u` drives, so a change of the wrist, of
/// the DOFs before the frame or of the joints breakaway froze moves the stage's links exactly as
/// it moves the frame.
#[derive(Debug, Clone, PartialEq)]
struct Origin {
    pose: Arc<Pose>,
    frame: Isometry3<f64>,
}

/// One clearance sample of a stage: the closing parameter, a lower bound on the margin
/// (separation − threshold) of each moving link (exact for the links queried), and where it was
/// measured. Shared: a warm start keeps the old samples that certify its start in its own trace,
/// one reference count each.
pub(crate) type Sample = Arc<SampleData>;

/// What a [`Sample`] holds.
#[derive(Debug)]
pub(crate) struct SampleData {
    pub(crate) u: f64,
    pub(crate) margins: Box<[f64]>,
    /// Per moving link, its box placed in the stage's frame: what a motion of that frame moves
    /// ([`MotionBound::of_box`]).
    placed: Box<[PlacedBox]>,
    origin: Arc<Origin>,
}

#[derive(Debug, Clone)]
pub(crate) struct StageTrace {
    /// The stage's first moving joint: it fixes the stage's frame and its moving joints and
    /// links (the closing joints from it on), so only a trace with the same one can warm-start a
    /// stage.
    first_moving: usize,
    /// Samples in increasing `u`.
    pub(crate) samples: Vec<Sample>,
    /// The stop, the margin's slope d(min margin)/du there, and where they were measured, for a
    /// later call's first guess.
    stop: Option<(f64, f64, Arc<Origin>)>,
}

/// Precomputed motion bounds of one chain.
#[derive(Debug)]
struct ChainReach {
    /// `reach[j][k]`: an upper bound on the distance from joint j's frame origin to any point of
    /// link k (for joints at or before the link's joint), else 0: the distances between the
    /// joint origins from j to the link's own joint, plus the link's exact largest distance from
    /// its own joint's origin.
    reach: Vec<Vec<f64>>,
    /// Per link, the box in its own frame that holds all its points.
    boxes: Vec<LinkBox>,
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
        // The largest distance of a point of each link from the origin of its own joint's frame
        // (about whose z axis that joint turns): the same at every value of a revolute joint,
        // largest at a limit of a prismatic one.
        let own: Vec<f64> = chain
            .links
            .iter()
            .map(|link| {
                link.joint.map_or(0.0, |k| {
                    let joint = &chain.joints[k];
                    let at = |q| link_radius_about(link, &kinematics::dh_transform(joint, q));
                    match joint.kind {
                        JointKind::Revolute => at(0.0),
                        JointKind::Prismatic => at(joint.min).max(at(joint.max)),
                    }
                })
            })
            .collect();
        let reach = (0..chain.joints.len())
            .map(|j| {
                chain
                    .links
                    .iter()
                    .zip(&own)
                    .map(|(link, own)| match link.joint {
                        Some(k) if k >= j => step[j..k].iter().sum::<f64>() + own,
                        _ => 0.0,
                    })
                    .collect()
            })
            .collect();
        ChainReach { reach, boxes: chain.links.iter().map(LinkBox::of).collect() }
    }

    /// How far any point of the `links` can move when each joint j changes by `change(j, joint)`.
    fn displacement(
        &self,
        chain: &Chain,
        links: impl Iterator<Item = usize>,
        change: impl Fn(usize, &Joint) -> f64,
    ) -> f64 {
        let rates: Vec<f64> = chain.joints.iter().enumerate().map(|(j, x)| change(j, x)).collect();
        links.map(|k| self.speed(chain, k, &rates)).fold(0.0, f64::max)
    }

    /// How far any point of the `links` can move relative to the frame of joint `first_moving`
    /// (`frames[first_moving]`) when the DOFs other than `closing` change from `old` to `new`:
    /// through the joints after that frame that those DOFs drive (none in the shipped hands,
    /// whose fixed DOFs all come before the closing joints).
    fn displacement_after(
        &self,
        chain: &Chain,
        first_moving: usize,
        closing: usize,
        links: &[usize],
        old: &[f64],
        new: &[f64],
    ) -> f64 {
        let changed = |joint: &Joint| joint.dof != closing && new[joint.dof] != old[joint.dof];
        if !chain.joints.iter().skip(first_moving + 1).any(changed) {
            return 0.0;
        }
        self.displacement(chain, links.iter().copied(), |j, joint| {
            if j <= first_moving || joint.dof == closing {
                0.0
            } else {
                joint.ratio * (new[joint.dof] - old[joint.dof])
            }
        })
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

/// A box holding every point of a link, in the link's own frame: its points' bounding box.
#[derive(Debug, Clone, Copy)]
pub(crate) struct LinkBox {
    centre: Point3<f64>,
    half: Vector3<f64>,
}

impl LinkBox {
    pub(crate) fn of(link: &Link) -> LinkBox {
        let frame = Isometry3::identity();
        let (mut lo, mut hi) = (Point3::origin(), Point3::origin());
        for (i, v) in link_points(link, &frame).enumerate() {
            (lo, hi) = if i == 0 { (v, v) } else { (lo.inf(&v), hi.sup(&v)) };
        }
        LinkBox { centre: nalgebra::center(&lo, &hi), half: (hi - lo) / 2.0 }
    }

    /// The box with its link placed at `pose` in some frame.
    pub(crate) fn placed(&self, pose: &Isometry3<f64>) -> PlacedBox {
        let axes = pose.rotation.to_rotation_matrix().into_inner();
        PlacedBox {
            centre: pose * self.centre,
            half_axes: std::array::from_fn(|i| axes.column(i) * self.half[i]),
        }
    }
}

/// A link's box ([`LinkBox`]) placed in some frame: its centre, and its three half-axes (its
/// corners are the centre plus or minus each half-axis).
#[derive(Debug, Clone, Copy)]
pub(crate) struct PlacedBox {
    centre: Point3<f64>,
    half_axes: [Vector3<f64>; 3],
}

impl PlacedBox {
    /// Half the box's diagonal: no point of the box lies farther from its centre.
    fn radius(&self) -> f64 {
        self.half_axes.iter().map(|a| a.norm_squared()).sum::<f64>().sqrt()
    }

    /// Whether the two boxes are apart: their balls about the centres are, or some axis among
    /// the boxes' own three each and the nine cross products of one of each separates their
    /// projections (the separating-axis test).
    pub(crate) fn apart(&self, other: &PlacedBox) -> bool {
        let between = other.centre - self.centre;
        // Their balls first: most boxes are far apart.
        if between.norm() > self.radius() + other.radius() {
            return true;
        }
        let reach = |axes: &[Vector3<f64>; 3], l: &Vector3<f64>| -> f64 {
            axes.iter().map(|a| a.dot(l).abs()).sum()
        };
        let separates = |l: Vector3<f64>| {
            between.dot(&l).abs() > reach(&self.half_axes, &l) + reach(&other.half_axes, &l)
        };
        let crosses =
            self.half_axes.iter().flat_map(|a| other.half_axes.iter().map(|b| a.cross(b)));
        self.half_axes.iter().chain(&other.half_axes).copied().chain(crosses).any(separates)
    }
}

/// The vertices of `link`'s pieces, placed at `pose` in some frame.
fn link_points<'l>(
    link: &'l Link,
    pose: &'l Isometry3<f64>,
) -> impl Iterator<Item = Point3<f64>> + 'l {
    link.pieces.iter().flat_map(move |p| {
        let to_frame = pose * p.local;
        p.shape.points().iter().map(move |v| to_frame * v)
    })
}

/// The largest distance of a point of `link`, placed at `pose` in some frame, from that frame's
/// origin.
fn link_radius_about(link: &Link, pose: &Isometry3<f64>) -> f64 {
    link_points(link, pose).map(|v| v.coords.norm()).fold(0.0, f64::max)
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
    if options.search == ContactSearch::Warm {
        clearance.memory = std::mem::take(&mut state.memory);
    }
    let hand_address = std::ptr::from_ref(hand) as usize;
    let reaches = match &state.reaches {
        Some((address, reaches)) if *address == hand_address => reaches.clone(),
        _ => {
            let reaches: Arc<[ChainReach]> = hand.chains.iter().map(ChainReach::new).collect();
            state.reaches = Some((hand_address, reaches.clone()));
            reaches
        }
    };
    let previous: Vec<&Previous> = match options.search {
        ContactSearch::Warm => state.history.iter().collect(),
        ContactSearch::Cold => Vec::new(),
    };
    let here = Arc::new(Pose { wrist: config.wrist, dofs: config.dofs.clone() });
    let motion = Motion {
        hand,
        reaches: &reaches,
        pose: here.clone(),
        moved: std::cell::RefCell::new(Vec::new()),
    };

    let mut dofs = hand.opened(&config.dofs);
    let mut joints = kinematics::joint_values(hand, &dofs);
    let open_poses = kinematics::forward(hand, &config.wrist, &joints);

    // The palm and the links that the closing DOFs do not move: check them once.
    let statics = static_links(hand);
    let mut static_margins = Vec::with_capacity(statics.len() + 1);
    let mut infeasible = None;
    // Their boxes: the palm's, and the chain links' that the chains' bounds hold already.
    let palm = (&hand.palm, LinkBox::of(&hand.palm), open_poses.palm);
    let chain_links = statics.iter().map(|&(c, k)| {
        (&hand.chains[c].links[k], reaches[c].boxes[k], open_poses.chains[c].links[k])
    });
    for (index, (link, link_box, pose)) in std::iter::once(palm).chain(chain_links).enumerate() {
        let placed = link_box.placed(&(config.wrist.inverse() * pose));
        let certified = previous.iter().find_map(|p| {
            let (margin, placed, origin) = p.static_margins.get(index)?;
            (motion.since_pose(origin).lowered(*margin, placed) > 0.0)
                .then(|| (*margin, *placed, origin.clone()))
        });
        let sample = match certified {
            Some(s) => s,
            None => {
                let d = clearance.of_link(link, &pose);
                if infeasible.is_none() && clearance.penetrates(link, &pose, d) {
                    infeasible = Some(format!(
                        "link `{}` penetrates the object in the open configuration",
                        link.name
                    ));
                }
                (margin(d, options.threshold), placed, here.clone())
            }
        };
        static_margins.push(sample);
        if infeasible.is_some() {
            break;
        }
    }

    let mut fingers = Vec::new();
    let mut traces = Vec::new();
    // Per closing chain: (chain, closing DOF, closing direction ±1, the DOF's stop times it).
    let mut stops = Vec::new();
    for (c, chain) in hand.chains.iter().enumerate() {
        let Some(closing) = &chain.closing else { continue };
        if infeasible.is_some() {
            // An infeasible pose is not analysed: the fingers left stay open.
            fingers.push(FingerOutcome::open(c, dofs[closing.dof]));
            continue;
        }
        let old_traces: Vec<&Vec<StageTrace>> =
            previous.iter().filter_map(|p| p.fingers.get(traces.len())).collect();
        let context = FingerContext {
            hand,
            chain,
            reach: &reaches[c],
            motion: &motion,
            options,
            closing: *closing,
            direction: if closing.direction >= 0.0 { 1.0 } else { -1.0 },
        };
        let (outcome, chain_traces) = context.close(c, &mut joints[c], &old_traces, &mut clearance);
        if let Some(reason) = &outcome.1 {
            infeasible = Some(reason.clone());
        }
        stops.push((c, closing.dof, context.direction, context.direction * outcome.0.stop));
        fingers.push(outcome.0);
        traces.push(chain_traces);
    }
    if infeasible.is_some() {
        // Every finger open, those closed before a later one was found inside the object too.
        joints = kinematics::joint_values(hand, &dofs);
        for f in &mut fingers {
            if let Some(closing) = hand.chains[f.chain].closing {
                *f = FingerOutcome::open(f.chain, dofs[closing.dof]);
            }
        }
    } else {
        hold_shared_dofs(hand, &stops, &mut dofs, &mut joints, &mut fingers);
    }

    state.total_queries += clearance.queries;
    state.memory = std::mem::take(&mut clearance.memory);
    if infeasible.is_none() {
        if state.history.len() == HISTORY {
            state.history.pop_back();
        }
        state.history.push_front(Previous { static_margins, fingers: traces });
    }
    Located { dofs, joints, infeasible, fingers, queries: clearance.queries }
}

/// A closing DOF drives all its chains together. Without breakaway it has one value, where the
/// first of its chains stopped: rigidly coupled jaws stop when one touches, and the other stays
/// short of contact. Each chain was closed on its own (its search and warm-start traces are its
/// own); this moves the later ones back to that value and sets the DOF. With breakaway (the
/// shipped gripper's self-centring jaws) a blocked chain lets the others close on: each keeps
/// its own stop, and the DOF reports the most closed one.
fn hold_shared_dofs(
    hand: &Hand,
    stops: &[(usize, usize, f64, f64)],
    dofs: &mut [f64],
    joints: &mut [Vec<f64>],
    fingers: &mut [FingerOutcome],
) {
    for (i, &(c, dof, direction, own)) in stops.iter().enumerate() {
        let shared = stops.iter().filter(|s| s.1 == dof).map(|s| s.3);
        let (held, reported) = if hand.dofs[dof].breakaway {
            (own, shared.fold(own, f64::max))
        } else {
            let first = shared.fold(own, f64::min);
            (first, first)
        };
        if held < own {
            let value = direction * held;
            for (joint, q) in hand.chains[c].joints.iter().zip(joints[c].iter_mut()) {
                if joint.dof == dof && joint.ratio != 0.0 {
                    *q = joint.ratio * value + joint.offset;
                }
            }
            fingers[i].stopped_by.clear();
            fingers[i].reached_limit = false;
            fingers[i].unconverged = false;
            fingers[i].stop = value;
        }
        dofs[dof] = direction * reported;
    }
}

/// This call's pose, and bounds on how far the palm and the static links can have moved since an
/// earlier call.
struct Motion<'a> {
    hand: &'a Hand,
    reaches: &'a [ChainReach],
    /// This call's pose.
    pose: Arc<Pose>,
    /// [`Motion::since_pose`] of the earlier poses asked about so far.
    moved: std::cell::RefCell<Vec<(Arc<Pose>, MotionBound)>>,
}

impl Motion<'_> {
    /// How far hand points can have moved since the call of `pose` through the wrist and the
    /// fixed DOFs: the wrist's rotation moves a point in proportion to its distance from the
    /// palm origin, everything else by at most a constant. Computed once per earlier pose.
    fn since_pose(&self, pose: &Arc<Pose>) -> MotionBound {
        let mut moved = self.moved.borrow_mut();
        if let Some((_, m)) = moved.iter().find(|(p, _)| Arc::ptr_eq(p, pose)) {
            return *m;
        }
        let now = &self.pose;
        let dofs = fixed_dof_displacement(self.hand, self.reaches, &pose.dofs, &now.dofs);
        let m = MotionBound::new(&pose.wrist, &now.wrist, dofs);
        moved.push((pose.clone(), m));
        m
    }
}

/// How far a hand point can have moved between two calls: through a frame it hangs from (the
/// palm, or a stage's frame [`Origin`]) going from pose `then` to `now` (translation `shift`,
/// rotation chord `turn` = 2 sin(angle / 2)), and by at most `extra` through the DOFs between
/// that frame and the point.
#[derive(Debug, Clone, Copy)]
struct MotionBound {
    shift: f64,
    extra: f64,
    turn: f64,
    /// A point `c` of the frame moves by `rotation · c + translation` (the difference of the two
    /// poses applied to it).
    rotation: Matrix3<f64>,
    translation: Vector3<f64>,
}

impl MotionBound {
    /// The bound for the frame's change from `then` to `now`, plus `extra` through the DOFs.
    fn new(then: &Isometry3<f64>, now: &Isometry3<f64>, extra: f64) -> MotionBound {
        let translation = now.translation.vector - then.translation.vector;
        let rotation = now.rotation.to_rotation_matrix().into_inner()
            - then.rotation.to_rotation_matrix().into_inner();
        // For the relative rotation D by angle θ, |R_now − R_then|² (Frobenius) = |D − I|² =
        // 6 − 2 tr D = 8 sin²(θ/2): the chord is that norm over √2.
        let turn = rotation.norm() / std::f64::consts::SQRT_2;
        MotionBound { shift: translation.norm(), extra, turn, rotation, translation }
    }

    /// The bound for any point at distance `r` from the frame's origin.
    fn at(&self, r: f64) -> f64 {
        self.shift + self.extra + self.turn * r
    }

    /// How far the frame's change moves its point `p`: `rotation · p + translation`.
    fn moves(&self, p: &Point3<f64>) -> Vector3<f64> {
        self.rotation * p.coords + self.translation
    }

    /// The bound for any point of the box `b`, placed in the frame, whose centre the frame's
    /// change moves by `c`. A point's motion ([`MotionBound::moves`]) has a length convex in the
    /// point, so no point of the box moves farther than one of its corners: the largest over the
    /// signs s of |c + Σ sᵢ hᵢ|² = |c|² + Σ |hᵢ|² + 2 Σ sᵢ c·hᵢ + 2 Σ_{i<j} sᵢ sⱼ hᵢ·hⱼ, with hᵢ
    /// the half-axes' images (flipping every sign flips only the linear part, so four sign
    /// choices with its absolute value cover all eight corners).
    fn of_box(&self, b: &PlacedBox, c: &Vector3<f64>) -> f64 {
        let h = b.half_axes.map(|a| self.rotation * a);
        let base = c.norm_squared() + h.iter().map(|a| a.norm_squared()).sum::<f64>();
        let ch = h.map(|a| 2.0 * c.dot(&a));
        let hh = [2.0 * h[0].dot(&h[1]), 2.0 * h[0].dot(&h[2]), 2.0 * h[1].dot(&h[2])];
        let corners = |s1: f64, s2: f64| {
            (ch[0] + s1 * ch[1] + s2 * ch[2]).abs() + s1 * hh[0] + s2 * hh[1] + s1 * s2 * hh[2]
        };
        let largest = [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)]
            .map(|(s1, s2)| corners(s1, s2))
            .into_iter()
            .fold(f64::NEG_INFINITY, f64::max);
        (base + largest).max(0.0).sqrt() + self.extra
    }

    /// The margin `m` of a sample lowered by the bound for its link's box `b`: a lower bound on
    /// the margin now. By the corners ([`MotionBound::of_box`]) where it may stay positive; where
    /// even the centre's motion uses the margin up, so that no bound can be positive, by the
    /// cheaper ball about the centre (its radius the half-diagonal, which the rotation moves by
    /// at most the chord times it): looser, but a lower bound all the same.
    fn lowered(&self, m: f64, b: &PlacedBox) -> f64 {
        let c = self.moves(&b.centre);
        let centre_motion = c.norm() + self.extra;
        if m <= centre_motion {
            m - centre_motion - self.turn * b.radius()
        } else {
            m - self.of_box(b, &c)
        }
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
    if old == new {
        return 0.0;
    }
    let closing = hand.closing_dofs();
    hand.chains
        .iter()
        .zip(reaches)
        .map(|(chain, reach)| {
            reach.displacement(chain, 0..chain.links.len(), |_, j| {
                if closing.contains(&j.dof) {
                    0.0
                } else {
                    j.ratio * (new[j.dof] - old[j.dof])
                }
            })
        })
        .fold(0.0, f64::max)
}

/// The links of `chain` moved by the `moving` joints.
fn moving_links(chain: &Chain, moving: &[bool]) -> Vec<usize> {
    chain
        .links
        .iter()
        .enumerate()
        .filter(|(_, l)| {
            !l.pieces.is_empty() && l.joint.is_some_and(|lj| moving[..=lj].iter().any(|m| *m))
        })
        .map(|(k, _)| k)
        .collect()
}

/// Everything one finger's closing needs that does not change between its stages.
struct FingerContext<'a> {
    hand: &'a Hand,
    chain: &'a Chain,
    reach: &'a ChainReach,
    motion: &'a Motion<'a>,
    options: &'a LocateOptions,
    /// The chain's closing DOF and the end of its range it closes from.
    closing: Closing,
    /// The closing direction as ±1 (the closing's direction, normalised).
    direction: f64,
}

/// One finger's result: outcome and infeasibility reason.
type FingerResult = (FingerOutcome, Option<String>);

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
        let dof = &self.hand.dofs[self.closing.dof];
        self.closing.open_end(dof.min, dof.max) + self.direction * u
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
    ) -> (FingerResult, Vec<StageTrace>) {
        let dof = &self.hand.dofs[self.closing.dof];
        let span = dof.max - dof.min;
        let base = self.motion.pose.wrist * self.chain.base;
        let mut moving: Vec<bool> =
            self.chain.joints.iter().map(|j| j.dof == self.closing.dof && j.ratio != 0.0).collect();
        let mut outcome = FingerOutcome {
            chain: c,
            stopped_by: Vec::new(),
            reached_limit: false,
            unconverged: false,
            stop: 0.0,
        };
        let mut traces = Vec::new();
        let mut u = 0.0;
        for stage in 0.. {
            let old: Vec<&StageTrace> =
                warm.iter().filter_map(|traces| traces.get(stage)).collect();
            let result = self.stage(joints, &moving, &base, u, span, &old, clearance, stage == 0);
            u = result.stop_u;
            self.set_moving(joints, &moving, u);
            traces.push(result.trace);
            outcome.unconverged = result.unconverged;
            if let Some(k) = result.penetrating {
                let reason = format!(
                    "link `{}` penetrates the object in the open configuration",
                    self.chain.links[k].name
                );
                outcome.stop = self.dof_value(u);
                return ((outcome, Some(reason)), traces);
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
            moving = later;
        }
        outcome.stop = self.dof_value(u);
        ((outcome, None), traces)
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
    /// One stage: the `moving` joints close together from the stage's start until a moving link
    /// touches or `u` reaches `span`.
    #[allow(clippy::too_many_arguments)]
    fn stage(
        &self,
        joints: &mut [f64],
        moving: &[bool],
        base: &Isometry3<f64>,
        start_u: f64,
        span: f64,
        old: &[&StageTrace],
        clearance: &mut Clearance,
        check_open: bool,
    ) -> StageResult {
        let links = moving_links(self.chain, moving);
        let first_moving = moving.iter().position(|m| *m).unwrap_or(0);
        let frame = kinematics::forward_chain(self.chain, base, joints).frames[first_moving];
        let rates: Vec<f64> = self
            .chain
            .joints
            .iter()
            .enumerate()
            .map(|(j, joint)| if moving[j] { joint.ratio } else { 0.0 })
            .collect();
        let speeds: Vec<f64> =
            links.iter().map(|&k| self.reach.speed(self.chain, k, &rates)).collect();
        let mut search = StageSearch {
            finger: self,
            moving,
            base,
            to_frame: frame.inverse(),
            first_moving,
            start_u,
            span,
            links,
            speeds,
            here: Arc::new(Origin { pose: self.motion.pose.clone(), frame }),
            lowered: Vec::new(),
            samples: Vec::with_capacity(16),
            own_from: 0,
            evaluations: 0,
        };
        if search.links.is_empty() {
            return search.finish(span, None, false, None, None);
        }
        let old: Vec<&StageTrace> =
            old.iter().copied().filter(|t| t.first_moving == first_moving).collect();
        let (u, first_slope, free, covered) = if old.is_empty() {
            (search.start_u, None, None, search.start_u)
        } else {
            search.warm_start(&old)
        };
        search.run(u, first_slope, free, covered, joints, clearance, check_open)
    }
}

/// The state of one stage's search: its moving links, their speed bounds and its samples.
struct StageSearch<'s, 'a> {
    finger: &'s FingerContext<'a>,
    moving: &'s [bool],
    base: &'s Isometry3<f64>,
    /// From the world to the stage's frame ([`Origin`]), and the joint that frame belongs to.
    to_frame: Isometry3<f64>,
    first_moving: usize,
    start_u: f64,
    span: f64,
    /// The moving links (chain indices), with per link the speed bound (how far any of its points
    /// moves per unit of `u`).
    links: Vec<usize>,
    speeds: Vec<f64>,
    here: Arc<Origin>,
    /// Old samples where some margin stays positive when lowered by the motion since, as
    /// `u` followed by the lowered margins (one per moving link): lower bounds in this call's
    /// pose.
    lowered: Vec<f64>,
    /// Samples in the order taken: the old ones that certify the start first, then this call's.
    samples: Vec<Sample>,
    /// Where this call's own samples begin in `samples`.
    own_from: usize,
    evaluations: usize,
}

/// What the coarse phase of a stage ended with.
enum Coarse {
    /// The stage is over (touching at its start, the closed limit, out of samples, penetration).
    Done(StageResult),
    /// A grid search follows, around the estimated crossing `estimate`, with the free sample
    /// `free` (u, min margin), the touching one `touching` when found, and the margin's slope.
    Near { estimate: f64, free: (f64, f64), touching: Option<(f64, f64)>, slope: Option<f64> },
}

impl StageSearch<'_, '_> {
    /// How far `u` may move from a sample with these margins without any link touching.
    fn radius_of(&self, margins: &[f64]) -> f64 {
        margins
            .iter()
            .zip(&self.speeds)
            .map(|(m, s)| certified_radius(*m, *s))
            .fold(f64::INFINITY, f64::min)
    }

    /// How far a step from a sample at `at` with these margins may go: until some moving link
    /// has moved [`MAX_UNCERTIFIED_MOTION`] beyond where the sample certifies it free (each link
    /// by its own speed bound), and no farther than the closed limit.
    fn uncertified_reach(&self, at: f64, margins: &[f64]) -> f64 {
        margins
            .iter()
            .zip(&self.speeds)
            .filter(|(_, s)| **s > 0.0)
            .map(|(m, s)| at + (m.max(0.0) + MAX_UNCERTIFIED_MOTION) / s)
            .fold(self.span, f64::min)
    }

    /// The moving link with the smallest margin.
    fn argmin(&self, margins: &[f64]) -> Option<usize> {
        margins.iter().enumerate().min_by(|a, b| a.1.total_cmp(b.1)).map(|(i, _)| self.links[i])
    }

    /// Packs up the stage's result; a negative finite `stop_slope` is kept for the next call.
    fn finish(
        &mut self,
        stop_u: f64,
        stopped_by: Option<usize>,
        unconverged: bool,
        penetrating: Option<usize>,
        stop_slope: Option<f64>,
    ) -> StageResult {
        let mut samples = std::mem::take(&mut self.samples);
        samples.sort_unstable_by(|a, b| a.u.total_cmp(&b.u));
        let stop = stop_slope
            .filter(|s| s.is_finite() && *s < 0.0)
            .map(|s| (stop_u, s, self.here.clone()));
        StageResult {
            stop_u,
            stopped_by,
            unconverged,
            penetrating,
            trace: StageTrace { first_moving: self.first_moving, samples, stop },
        }
    }

    /// Certifies the start of the sweep with the old samples, lowered by how far the hand can
    /// have moved since each was measured; returns where the search resumes, the slope of the
    /// nearest old stop (the first secant guess), the last certifying sample (u, its lowered
    /// min margin), the free side of a first bracket, and where the certified part ends.
    fn warm_start(&mut self, old: &[&StageTrace]) -> (f64, Option<f64>, Option<(f64, f64)>, f64) {
        let frame = self.here.frame;
        let mut moved_since: Vec<(Arc<Origin>, MotionBound)> = Vec::with_capacity(2 * HISTORY);
        let mut moved =
            |origin: &Arc<Origin>| match moved_since.iter().find(|(o, _)| Arc::ptr_eq(o, origin)) {
                Some((_, m)) => *m,
                None => {
                    let finger = self.finger;
                    let dofs = finger.reach.displacement_after(
                        finger.chain,
                        self.first_moving,
                        finger.closing.dof,
                        &self.links,
                        &origin.pose.dofs,
                        &finger.motion.pose.dofs,
                    );
                    let m = MotionBound::new(&origin.frame, &frame, dofs);
                    moved_since.push((origin.clone(), m));
                    m
                }
            };
        // Every point of the moving links lies within this of the stage frame's origin.
        let reach = &self.finger.reach.reach[self.first_moving];
        let links_radius = self.links.iter().map(|&k| reach[k]).fold(0.0, f64::max);
        let n = self.links.len();
        // The samples of the trace measured nearest this pose (by where it stopped, or its
        // last sample): the older traces' samples are lowered by more and seldom certify more.
        let nearest_trace = old
            .iter()
            .filter_map(|t| {
                let origin = t.stop.as_ref().map(|s| &s.2).or(t.samples.last().map(|s| &s.origin));
                origin.map(|o| (moved(o).at(links_radius), t))
            })
            .min_by(|a, b| a.0.total_cmp(&b.0));
        let candidates: &[Sample] = nearest_trace.map_or(&[], |(_, t)| &t.samples);
        self.lowered.reserve(candidates.len() * (n + 1));
        let mut covered_by = vec![self.start_u; n];
        let mut lowered = vec![0.0; n];
        for sample in candidates {
            // The traces come from stages with this one's first moving joint: the same links.
            debug_assert_eq!(sample.margins.len(), n, "an old sample of other links");
            let bound = moved(&sample.origin);
            let links = sample.margins.iter().zip(sample.placed.iter());
            for (l, (m, placed)) in lowered.iter_mut().zip(links) {
                *l = bound.lowered(*m, placed);
            }
            if lowered.iter().all(|l| *l <= 0.0) {
                continue;
            }
            self.lowered.push(sample.u);
            self.lowered.extend_from_slice(&lowered);
            // Keep only samples that extend some link's certified part: the chain stays short.
            if extend_coverage(&mut covered_by, sample.u, &lowered, &self.speeds, self.span) {
                self.samples.push(sample.clone());
            }
        }
        self.own_from = self.samples.len();
        let covered = min_of(&covered_by);
        // The bracket's free side: the last kept sample in the certified part (at the stage's
        // start if it lies before).
        let free = if covered > self.start_u {
            let kept = self.samples.iter().rev().map(|s| s.u);
            kept.filter(|u| *u <= covered).find_map(|u| {
                let u = u.max(self.start_u);
                let g = min_of(&self.bounds_at(u));
                (g > 0.0).then_some((u, g))
            })
        } else {
            None
        };
        let Some((last_u, _)) = free else {
            // The start is not certified: the stage searches (and checks the open
            // configuration) as a cold one does.
            self.lowered.clear();
            self.samples.clear();
            self.own_from = 0;
            return (self.start_u, None, None, self.start_u);
        };
        // Keep the bounds that can still be positive beyond the last kept sample (the stop
        // may lie in its certificate).
        let stride = n + 1;
        let mut kept = 0;
        for i in 0..self.lowered.len() / stride {
            let c = &self.lowered[i * stride..(i + 1) * stride];
            let behind = (last_u - c[0]).max(0.0);
            if c[1..].iter().zip(&self.speeds).any(|(m, speed)| m - speed * behind > 0.0) {
                self.lowered.copy_within(i * stride..(i + 1) * stride, kept * stride);
                kept += 1;
            }
        }
        self.lowered.truncate(kept * stride);
        // Probe first where the nearest old search stopped, if that is not far past the
        // certified part, with its slope for the secant step that follows.
        let nearest = old
            .iter()
            .filter_map(|t| t.stop.as_ref())
            .map(|(stop_u, slope, origin)| (moved(origin).at(links_radius), *stop_u, *slope))
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .map(|(_, stop_u, slope)| (stop_u, slope));
        match nearest {
            Some((stop_u, slope)) => {
                // Beyond the certified part, a probe may go MAX_UNCERTIFIED_MOTION further, as a
                // cold search's secant step may (not straight to an earlier stop farther on: the
                // new pose may touch where the earlier one only came near).
                let reach = self.uncertified_reach(covered, &self.bounds_at(covered));
                (stop_u.clamp(covered, reach), Some(slope), free, covered)
            }
            None => (covered, None, free, covered),
        }
    }

    /// The lower bound on each moving link's margin at `u` that this call's samples and the
    /// lowered old ones give (−∞ where they give none).
    fn bounds_at(&self, u: f64) -> Vec<f64> {
        let mut bounds = vec![f64::NEG_INFINITY; self.links.len()];
        let here = self.samples[self.own_from..].iter();
        let lowered = self.lowered.chunks_exact(self.links.len() + 1).map(|c| (c[0], &c[1..]));
        for (su, margins) in here.map(|s| (s.u, &s.margins[..])).chain(lowered) {
            for ((b, m), speed) in bounds.iter_mut().zip(margins).zip(&self.speeds) {
                *b = b.max(m - speed * (u - su).abs());
            }
        }
        bounds
    }

    /// Samples the moving links at `u`: a clearance query for each link that may have the
    /// smallest margin, and for the others the lower bound this call's samples certify (they
    /// cannot be the smallest, so the minimum is exact). Returns the sample (its margins exact
    /// or lower bounds, both valid certificates) and the link poses; records the sample.
    fn sample(
        &mut self,
        u: f64,
        joints: &mut [f64],
        clearance: &mut Clearance,
    ) -> (Sample, Vec<Isometry3<f64>>) {
        let bounds = self.bounds_at(u);
        self.sample_from(u, bounds, joints, clearance)
    }

    /// [`StageSearch::sample`], given the lower bounds at `u` ([`StageSearch::bounds_at`]).
    fn sample_from(
        &mut self,
        u: f64,
        bounds: Vec<f64>,
        joints: &mut [f64],
        clearance: &mut Clearance,
    ) -> (Sample, Vec<Isometry3<f64>>) {
        self.evaluations += 1;
        let finger = self.finger;
        finger.set_moving(joints, self.moving, u);
        let poses = kinematics::forward_chain(finger.chain, self.base, joints).links;
        let mut margins = bounds;
        let mut queried = vec![false; margins.len()];
        let mut smallest = f64::INFINITY;
        // The link not yet queried with the smallest bound, while it may be the closest.
        while let Some(i) = (0..margins.len())
            .filter(|&i| !queried[i] && margins[i] <= smallest)
            .min_by(|&a, &b| margins[a].total_cmp(&margins[b]))
        {
            let k = self.links[i];
            let separation = clearance.of_link(&finger.chain.links[k], &poses[k]);
            margins[i] = margin(separation, finger.options.threshold);
            queried[i] = true;
            smallest = smallest.min(margins[i]);
        }
        let boxes = &self.finger.reach.boxes;
        let placed = self.links.iter().map(|&k| boxes[k].placed(&(self.to_frame * poses[k])));
        let sample = Arc::new(SampleData {
            u,
            margins: margins.into_boxed_slice(),
            placed: placed.collect(),
            origin: self.here.clone(),
        });
        self.samples.push(sample.clone());
        (sample, poses)
    }

    /// Runs the stage from `u` (the sweep is certified free up to `covered`): the coarse phase,
    /// then the grid search.
    #[allow(clippy::too_many_arguments)]
    fn run(
        &mut self,
        u: f64,
        first_slope: Option<f64>,
        free: Option<(f64, f64)>,
        covered: f64,
        joints: &mut [f64],
        clearance: &mut Clearance,
        check_open: bool,
    ) -> StageResult {
        match self.coarse(u, first_slope, free, covered, joints, clearance, check_open) {
            Coarse::Done(result) => result,
            Coarse::Near { estimate, free, touching, slope } => {
                self.grid(estimate, free, touching, slope, joints, clearance)
            }
        }
    }

    /// Conservative advancement, then secant steps near contact (module doc), until the crossing
    /// is bracketed or predicted within [`GRID_WINDOW`] grid steps.
    #[allow(clippy::too_many_arguments)]
    fn coarse(
        &mut self,
        mut u: f64,
        mut first_slope: Option<f64>,
        // The last free sample (u, min margin): the free side of the bracket.
        mut free: Option<(f64, f64)>,
        // The sweep is certified free up to here (a warm start's first probe may lie beyond).
        covered: f64,
        joints: &mut [f64],
        clearance: &mut Clearance,
        check_open: bool,
    ) -> Coarse {
        let threshold = self.finger.options.threshold;
        let tolerance = self.finger.options.tolerance;
        let warm = !self.samples.is_empty();
        // This call's previous sample here (u, min margin), for the secant slope: a warm start's
        // free side is a lowered bound, too low for a slope.
        let mut measured: Option<(f64, f64)> = None;
        let mut gap = (u > covered).then_some(covered);
        // A warm start's first probe that did not certify the gap back to the certified part:
        // its u and margins, for the search to go on from once the gap is certified.
        let mut ahead: Option<Sample> = None;
        // The sample at `u` when it was measured already (the probe ahead).
        let mut known: Option<Sample> = None;
        loop {
            if self.evaluations >= MAX_STAGE_SAMPLES {
                let stop = free.map_or(u, |f| f.0);
                return Coarse::Done(self.finish(stop, None, true, None, None));
            }
            let first = self.evaluations == 0 && !warm;
            let sample = match known.take() {
                Some(sample) => sample,
                None => {
                    let (sample, poses) = self.sample(u, joints, clearance);
                    if check_open && first {
                        let chain = self.finger.chain;
                        let links = self.links.iter().zip(sample.margins.iter());
                        let penetrating = links.clone().find(|(&k, m)| {
                            clearance.penetrates(&chain.links[k], &poses[k], **m + threshold)
                        });
                        if let Some((&k, _)) = penetrating {
                            return Coarse::Done(self.finish(u, None, false, Some(k), None));
                        }
                    }
                    sample
                }
            };
            let margins = &sample.margins;
            let g = min_of(margins);
            if let Some(c) = gap.take() {
                if g > 0.0 && u - self.radius_of(margins) > c {
                    // A warm start's probe beyond the certified part, free but not certifying the
                    // gap back to it: the search goes on from there, as a cold one would (the
                    // gap may hold a contact the earlier pose did not have).
                    ahead = Some(sample);
                    u = c;
                    continue;
                }
            }
            let slope = measured.map(|(mu, mg)| (g - mg) / (u - mu)).filter(|s| s.is_finite());
            if g <= 0.0 {
                return match free {
                    Some(free) => {
                        let estimate = free.0 + free.1 * (u - free.0) / (free.1 - g);
                        Coarse::Near { estimate, free, touching: Some((u, g)), slope }
                    }
                    // Already touching where the stage starts (or where the warm start's
                    // certificates end).
                    None => {
                        let by = self.argmin(margins);
                        Coarse::Done(self.finish(u, by, false, None, slope.or(first_slope)))
                    }
                };
            }
            if u >= self.span {
                return Coarse::Done(self.finish(self.span, None, false, None, None));
            }
            let radius = self.radius_of(margins);
            let guess = slope.or(first_slope.take()).filter(|s| *s < 0.0);
            let step = match guess {
                Some(s) if g < NEAR_MARGIN => {
                    let predicted = -g / s;
                    if g <= tolerance || predicted <= GRID_WINDOW * STOP_GRID {
                        let (estimate, slope) = (u + predicted, Some(s));
                        return Coarse::Near { estimate, free: (u, g), touching: None, slope };
                    }
                    let reach = self.uncertified_reach(u, margins) - u;
                    // Aim at the grid point at or after the predicted crossing, so that a
                    // touching sample there is already the grid search's probe.
                    let aim = ((u + predicted) / STOP_GRID).ceil() * STOP_GRID - u;
                    aim.min(reach).max(radius * ADVANCE_FRACTION)
                }
                None if g < NEAR_MARGIN => {
                    (self.uncertified_reach(u, margins) - u).max(radius * ADVANCE_FRACTION)
                }
                _ => radius * ADVANCE_FRACTION,
            };
            free = Some((u, g));
            measured = free;
            let next = (u + step).min(self.span);
            // The search goes on from the probe ahead, without measuring it again, once this
            // sample certifies the gap up to the probe's own certificate, or when the step would
            // reach or pass it (a shorter step than the one allowed): a step does not jump over a
            // free sample whose margin may be small, say at a near miss the new pose turns into
            // a graze.
            let resumes = |probe: &Sample| {
                next >= probe.u || u + radius >= probe.u - self.radius_of(&probe.margins)
            };
            (u, known) = match ahead.take_if(|a| resumes(a)) {
                Some(probe) => (probe.u, Some(probe)),
                None => (next, None),
            };
        }
    }

    /// Finds the stop on the [`STOP_GRID`]: the grid point `k·q` where the min margin is ≤ 0
    /// while it is > 0 at `(k − 1)·q` (or at the stage's start, if that lies between). Every
    /// probe is a grid point: the first at or after the crossing `estimate`, the later ones by
    /// regula falsi on the tightest bracket, moved to a grid point not yet probed.
    fn grid(
        &mut self,
        mut estimate: f64,
        mut free: (f64, f64),
        mut touching: Option<(f64, f64)>,
        mut slope: Option<f64>,
        joints: &mut [f64],
        clearance: &mut Clearance,
    ) -> StageResult {
        let q = STOP_GRID;
        let first_grid = (self.start_u / q).floor() as i64;
        let last_grid = (self.span / q).ceil() as i64;
        // Probed grid points: (index, min margin, margins).
        let mut probed: Vec<(i64, f64, Vec<f64>)> = Vec::with_capacity(8);
        // The bracket's ends that this call sampled on the grid (a warm start's first probe, at
        // an earlier stop, is one) count as probes.
        for end in touching.iter().chain([&free]) {
            let k = (end.0 / q).round();
            let own = &self.samples[self.own_from..];
            let sampled = own.iter().rev().find(|s| s.u == end.0 && k * q == end.0);
            if let Some(s) = sampled {
                probed.push((k as i64, min_of(&s.margins), s.margins.to_vec()));
            }
        }
        let mut illinois = 0i8;
        // Probes certified free cost no query; they are bounded too.
        for _ in 0..4 * MAX_STAGE_SAMPLES {
            if self.evaluations >= MAX_STAGE_SAMPLES {
                return self.finish(free.0, None, true, None, None);
            }
            // The first grid point at or after the estimate, kept strictly inside the bracket.
            let mut k = (estimate / q).ceil() as i64;
            k = k.max((free.0 / q).floor() as i64 + 1).max(first_grid + 1);
            if let Some(t) = touching {
                k = k.min((t.0 / q).ceil() as i64);
            }
            k = k.min(last_grid);
            // Walk to a point still needed: below a probed touching point, above a probed free one.
            loop {
                match probed.iter().find(|p| p.0 == k).map(|p| p.1) {
                    Some(g) if g <= 0.0 => k -= 1,
                    Some(_) => k += 1,
                    None => break,
                }
            }
            let v = (k as f64 * q).clamp(self.start_u, self.span);
            // A grid point this call's samples certify free costs no query.
            let bounds = self.bounds_at(v);
            let margins = if min_of(&bounds) > 0.0 {
                bounds
            } else {
                self.sample_from(v, bounds, joints, clearance).0.margins.to_vec()
            };
            let g = min_of(&margins);
            probed.push((k, g, margins));
            if g > 0.0 {
                if v >= self.span {
                    return self.finish(self.span, None, false, None, None);
                }
                if v > free.0 {
                    slope = Some((g - free.1) / (v - free.0)).filter(|s| s.is_finite());
                    free = (v, g);
                }
                if illinois == 1 {
                    if let Some(t) = touching.as_mut() {
                        t.1 *= 0.5;
                    }
                }
                illinois = 1;
            } else {
                if touching.is_none_or(|t| v < t.0) {
                    touching = Some((v, g));
                }
                if illinois == -1 {
                    free.1 *= 0.5;
                }
                illinois = -1;
            }
            // Done when a touching grid point has a free one (or the stage start) just below.
            let stop = probed.iter().filter(|p| p.1 <= 0.0).find(|p| {
                (p.0 - 1) as f64 * q <= self.start_u
                    || probed.iter().any(|f| f.0 == p.0 - 1 && f.1 > 0.0)
            });
            if let Some((k, g, margins)) = stop {
                let below = probed.iter().find(|f| f.0 == k - 1).map(|f| f.1);
                let slope = below.map(|b| (g - b) / q);
                let by = self.argmin(margins);
                let u = (*k as f64 * q).clamp(self.start_u, self.span);
                return self.finish(u, by, false, None, slope);
            }
            estimate = match touching {
                Some((tu, tg)) => free.0 + free.1 * (tu - free.0) / (free.1 - tg),
                None => {
                    // Still free: a secant step, at most MAX_UNCERTIFIED_MOTION beyond what the
                    // free side certifies.
                    let reach = self.uncertified_reach(free.0, &self.bounds_at(free.0));
                    slope.filter(|s| *s < 0.0).map_or(reach, |s| (free.0 - free.1 / s).min(reach))
                }
            };
        }
        self.finish(free.0, None, true, None, None)
    }
}

/// Extends each moving link's certified part (`covered`: where it ends, from the stage's start)
/// with a warm start's old sample at `u` with these lowered margins, where the sample's
/// certificate overlaps it; returns whether it extended any. Each link has its own part: a link
/// not queried at a sample holds only a bound carried from other samples, which the lowering
/// soon makes useless, while the queried link's margin certifies on.
fn extend_coverage(
    covered: &mut [f64],
    u: f64,
    lowered: &[f64],
    speeds: &[f64],
    span: f64,
) -> bool {
    let mut extended = false;
    for ((end, &m), &speed) in covered.iter_mut().zip(lowered).zip(speeds) {
        let radius = certified_radius(m, speed);
        let reach = (u + radius).min(span);
        if radius > 0.0 && u - radius <= *end && reach > *end {
            *end = reach;
            extended = true;
        }
    }
    extended
}

/// How far `u` may move from a sample where a link has margin `m` and speed bound `speed`
/// without that link touching: none for a touching link, everywhere for one that does not move.
fn certified_radius(m: f64, speed: f64) -> f64 {
    if m <= 0.0 {
        0.0
    } else if speed > 0.0 {
        m / speed
    } else {
        f64::INFINITY
    }
}

/// The smallest of some margins.
fn min_of(margins: &[f64]) -> f64 {
    margins.iter().copied().fold(f64::INFINITY, f64::min)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use std::path::Path;

    /// The hands shipped in `hands/`, by file name.
    fn shipped_hands() -> impl Iterator<Item = (&'static str, Hand)> {
        ["barrett", "dlr", "gripper"].into_iter().map(|name| {
            let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("hands/{name}.toml"));
            (name, Hand::load(&path).expect("a shipped hand"))
        })
    }

    /// The stage-frame bound of the warm start holds for every link a stage moves: over random
    /// configurations of the shipped hands, random wrist motions and random changes of every DOF
    /// (which moves the joints before the stage's frame, breakaway's frozen ones included), with
    /// the joints the stage moves at the same values, no vertex moves farther than the bound.
    /// A DLR variant with a fixed DOF's joint after the first closing joint exercises the part
    /// the DOFs after the frame add: without it the bound fails there.
    #[test]
    fn stage_frame_bounds_hold_for_every_moving_link_point() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        let mut hands: Vec<(&str, Hand)> = shipped_hands().collect();
        let mut variant = hands[1].1.clone();
        for chain in &mut variant.chains {
            let (flex, curl) = (chain.joints[1].dof, chain.joints[2].dof);
            (chain.joints[1].dof, chain.joints[2].dof) = (curl, flex);
        }
        hands.push(("dlr, flex after curl", variant));
        let mut needed_after = 0;
        for (name, hand) in &hands {
            for chain in &hand.chains {
                let Some(closing) = &chain.closing else { continue };
                let reach = ChainReach::new(chain);
                let closing_joints: Vec<bool> =
                    chain.joints.iter().map(|j| j.dof == closing.dof && j.ratio != 0.0).collect();
                // The first stage, and every later stage breakaway could start.
                let mut stages = vec![closing_joints.clone()];
                for lj in 0..chain.joints.len() {
                    let later: Vec<bool> =
                        closing_joints.iter().enumerate().map(|(j, m)| *m && j > lj).collect();
                    if closing_joints[lj] && later.iter().any(|m| *m) {
                        stages.push(later);
                    }
                }
                for moving in &stages {
                    let first = moving.iter().position(|m| *m).expect("a moving joint");
                    let links = moving_links(chain, moving);
                    for _ in 0..40 {
                        let random_dofs = |rng: &mut rand_chacha::ChaCha8Rng| -> Vec<f64> {
                            hand.dofs.iter().map(|d| rng.random_range(d.min..=d.max)).collect()
                        };
                        let (old, new) = (random_dofs(&mut rng), random_dofs(&mut rng));
                        let c = hand.chains.iter().position(|x| std::ptr::eq(x, chain)).unwrap();
                        let q_old = kinematics::joint_values(hand, &old)[c].clone();
                        let mut q_new = kinematics::joint_values(hand, &new)[c].clone();
                        for (j, m) in moving.iter().enumerate() {
                            if *m {
                                q_new[j] = q_old[j];
                            }
                        }
                        let scale = if rng.random_bool(0.5) { 0.01 } else { 1.0 };
                        let mut r = || rng.random_range(-scale..scale);
                        let w_old = Isometry3::new(
                            Vector3::new(r(), r(), r()),
                            Vector3::new(r(), r(), r()),
                        );
                        let w_new = w_old
                            * Isometry3::new(
                                Vector3::new(r(), r(), r()),
                                Vector3::new(r(), r(), r()),
                            );
                        let a = kinematics::forward_chain(chain, &(w_old * chain.base), &q_old);
                        let b = kinematics::forward_chain(chain, &(w_new * chain.base), &q_new);
                        let after =
                            reach.displacement_after(chain, first, closing.dof, &links, &old, &new);
                        let bound = MotionBound::new(&a.frames[first], &b.frames[first], after);
                        let frame_only = MotionBound { extra: 0.0, ..bound };
                        // Every point of the links lies within this of the frame's origin.
                        let links_radius =
                            links.iter().map(|&k| reach.reach[first][k]).fold(0.0, f64::max);
                        for &k in &links {
                            let link = &chain.links[k];
                            let placed =
                                LinkBox::of(link).placed(&(a.frames[first].inverse() * a.links[k]));
                            let points = link_points(link, &a.links[k]);
                            for (p, q) in points.zip(link_points(link, &b.links[k])) {
                                let moved = (q - p).norm();
                                for limit in charged(&bound, &placed) {
                                    assert!(
                                        moved <= limit * (1.0 + 1e-9) + 1e-15,
                                        "{name} {}: moved {moved} > bound {limit}",
                                        link.name
                                    );
                                }
                                let far = bound.at(links_radius);
                                assert!(
                                    moved <= far * (1.0 + 1e-9) + 1e-15,
                                    "{name} {}: {moved} > {far}",
                                    link.name
                                );
                                needed_after += (moved > charged(&frame_only, &placed)[1]) as usize;
                            }
                        }
                    }
                }
            }
        }
        assert!(needed_after > 0, "the DOFs after the frame never mattered");
    }

    /// The motion that lowering a margin charges for a box ([`MotionBound::lowered`]): by the ball
    /// about its centre (a margin the centre's motion uses up) and by its corners (a large one).
    fn charged(bound: &MotionBound, b: &PlacedBox) -> [f64; 2] {
        [0.0, 1e3].map(|m| m - bound.lowered(m, b))
    }

    /// The wrist-motion bound of the warm start holds for every link, palm included: over random
    /// configurations of the shipped hands and random wrist motions (small and large), no vertex
    /// moves farther than the bound for the link's box, and a link that is one box moves that far.
    #[test]
    fn wrist_motion_bounds_hold_for_every_link_point() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let mut boxes = 0;
        for (name, hand) in shipped_hands() {
            for _ in 0..50 {
                let dofs: Vec<f64> =
                    hand.dofs.iter().map(|d| rng.random_range(d.min..=d.max)).collect();
                let joints = kinematics::joint_values(&hand, &dofs);
                let scale = if rng.random_bool(0.5) { 0.01 } else { 1.0 };
                let mut r = || rng.random_range(-scale..scale);
                let then = Isometry3::new(Vector3::new(r(), r(), r()), Vector3::new(r(), r(), r()));
                let now =
                    then * Isometry3::new(Vector3::new(r(), r(), r()), Vector3::new(r(), r(), r()));
                let bound = MotionBound::new(&then, &now, 0.0);
                // Link poses in the palm frame: the same before and after the wrist moves.
                let poses = kinematics::forward(&hand, &Isometry3::identity(), &joints);
                let links = std::iter::once((&hand.palm, poses.palm)).chain(
                    hand.chains
                        .iter()
                        .zip(&poses.chains)
                        .flat_map(|(c, p)| c.links.iter().zip(p.links.iter().copied())),
                );
                for (link, pose) in links {
                    let limits = charged(&bound, &LinkBox::of(link).placed(&pose));
                    let mut farthest: f64 = 0.0;
                    for p in link_points(link, &pose) {
                        let moved = (now * p - then * p).norm();
                        for limit in limits {
                            assert!(
                                moved <= limit * (1.0 + 1e-9) + 1e-15,
                                "{name} {}: moved {moved} > bound {limit}",
                                link.name
                            );
                        }
                        farthest = farthest.max(moved);
                    }
                    let limit = limits[1];
                    // A link that is one box has its box's corners as vertices: the bound is
                    // attained.
                    if link.pieces.len() == 1 && link.pieces[0].shape.points().len() == 8 {
                        boxes += 1;
                        assert!(
                            farthest >= limit * (1.0 - 1e-9),
                            "{name} {}: the bound {limit} is not attained ({farthest})",
                            link.name
                        );
                    }
                }
            }
        }
        assert!(boxes > 0, "no link was a single box");
    }

    /// The speed bound of every moving link holds: over random configurations of the shipped
    /// hands and small changes of the closing DOF, no vertex of a link moves farther than its
    /// bound times the change. Also checks the bound is tighter than the old one (the joint
    /// distances summed through the link's own frame plus its radius about that frame).
    #[test]
    fn link_speed_bounds_hold_and_are_tighter() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for (name, hand) in shipped_hands() {
            for chain in &hand.chains {
                let Some(closing) = &chain.closing else { continue };
                let reach = ChainReach::new(chain);
                let rates: Vec<f64> = chain
                    .joints
                    .iter()
                    .map(|j| if j.dof == closing.dof { j.ratio } else { 0.0 })
                    .collect();
                for _ in 0..200 {
                    let q0: Vec<f64> =
                        chain.joints.iter().map(|j| rng.random_range(j.min..=j.max)).collect();
                    let du = rng.random_range(1e-4..2e-2);
                    let q1: Vec<f64> = q0.iter().zip(&rates).map(|(q, r)| q + r * du).collect();
                    let base = Isometry3::identity();
                    let (a, b) = (
                        kinematics::forward_chain(chain, &base, &q0).links,
                        kinematics::forward_chain(chain, &base, &q1).links,
                    );
                    for (k, link) in chain.links.iter().enumerate() {
                        let bound = reach.speed(chain, k, &rates) * du;
                        for (p, q) in link_points(link, &a[k]).zip(link_points(link, &b[k])) {
                            let moved = (q - p).norm();
                            assert!(
                                moved <= bound * (1.0 + 1e-9) + 1e-15,
                                "{name} link {}: moved {moved} > bound {bound}",
                                link.name
                            );
                        }
                    }
                }
                for (k, link) in chain.links.iter().enumerate() {
                    let Some(lj) = link.joint else { continue };
                    let j = &chain.joints[lj];
                    let step = (j.a * j.a + j.d * j.d).sqrt();
                    if j.kind == JointKind::Revolute {
                        let radius = link_radius_about(link, &Isometry3::identity());
                        assert!(reach.reach[lj][k] <= step + radius + 1e-12);
                    }
                }
            }
        }
    }
}
