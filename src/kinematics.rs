//! Forward kinematics: joint values and a wrist pose to link poses.
//!
//! Standard Denavit–Hartenberg: joint i moves about (revolute) or along (prismatic) the z axis of
//! frame i, and frame i+1 = frame i · Rz(θ)·Tz(d)·Tx(a)·Rx(α), with the joint value added to θ
//! or d. Joint values are given per chain rather than recomputed from DOF values, because
//! breakaway lets a distal joint move on while the proximal joint is stopped.

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};

use crate::model::hand::Joint;
use crate::model::{Chain, Hand, JointKind};

/// Joint values (q = ratio · dof_value + offset) for every chain and joint. Missing DOF values
/// (a short slice) are taken as the DOF's default.
pub fn joint_values(hand: &Hand, dof_values: &[f64]) -> Vec<Vec<f64>> {
    hand.chains
        .iter()
        .map(|c| {
            c.joints
                .iter()
                .map(|j| {
                    let v =
                        dof_values.get(j.dof).copied().unwrap_or_else(|| hand.dofs[j.dof].default);
                    j.value(v)
                })
                .collect()
        })
        .collect()
}

/// World poses along one chain.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainPoses {
    /// `frames[0]` is the chain base; `frames[i + 1] = frames[i] · DH(joint i, qᵢ)`;
    /// `frames.len() == joints.len() + 1`.
    pub frames: Vec<Isometry3<f64>>,
    /// World pose of each link's frame: `links[k] = frames[link.joint + 1]`.
    pub links: Vec<Isometry3<f64>>,
}

/// World poses of a whole hand.
#[derive(Debug, Clone, PartialEq)]
pub struct HandPoses {
    /// The palm (= the wrist pose).
    pub palm: Isometry3<f64>,
    /// One entry per chain.
    pub chains: Vec<ChainPoses>,
}

/// The DH transform of `joint` at joint value `q`: Rz(θ)·Tz(d)·Tx(a)·Rx(α).
pub fn dh_transform(joint: &Joint, q: f64) -> Isometry3<f64> {
    let (theta, d) = match joint.kind {
        JointKind::Revolute => (joint.theta + q, joint.d),
        JointKind::Prismatic => (joint.theta, joint.d + q),
    };
    // Half angles: Rz(θ)·Rx(α) is the quaternion (cz·cx, cz·sx, sz·sx, sz·cx), already unit.
    let (sz, cz) = (theta / 2.0).sin_cos();
    let (sx, cx) = (joint.alpha / 2.0).sin_cos();
    let (s, c) = (2.0 * sz * cz, cz * cz - sz * sz);
    let t = Translation3::new(joint.a * c, joint.a * s, d);
    let r = UnitQuaternion::new_unchecked(Quaternion::new(cz * cx, cz * sx, sz * sx, sz * cx));
    Isometry3::from_parts(t, r)
}

/// Poses along `chain` with its base at `chain_base_world` (missing joint values count as 0).
pub fn forward_chain(
    chain: &Chain,
    chain_base_world: &Isometry3<f64>,
    joints: &[f64],
) -> ChainPoses {
    let mut frames = Vec::with_capacity(chain.joints.len() + 1);
    frames.push(*chain_base_world);
    for (i, j) in chain.joints.iter().enumerate() {
        let q = joints.get(i).copied().unwrap_or(0.0);
        let next = frames[i] * dh_transform(j, q);
        frames.push(next);
    }
    let links = chain.links.iter().map(|l| frames[l.joint.map_or(0, |j| j + 1)]).collect();
    ChainPoses { frames, links }
}

/// Poses of every frame and link of `hand` with the palm at `wrist` (in the object frame) and
/// joint values `joints[chain][joint]` (e.g. from [`joint_values`]).
pub fn forward(hand: &Hand, wrist: &Isometry3<f64>, joints: &[Vec<f64>]) -> HandPoses {
    let chains = hand
        .chains
        .iter()
        .enumerate()
        .map(|(i, c)| {
            forward_chain(c, &(wrist * c.base), joints.get(i).map_or(&[][..], |v| v.as_slice()))
        })
        .collect();
    HandPoses { palm: *wrist, chains }
}
