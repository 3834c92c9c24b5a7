//! MOCK
use crate::model::{Chain, Hand, Joint, JointKind};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
pub fn joint_values(hand: &Hand, dof_values: &[f64]) -> Vec<Vec<f64>> {
    hand.chains
        .iter()
        .map(|c| c.joints.iter().map(|j| j.ratio * dof_values[j.dof] + j.offset).collect())
        .collect()
}
pub struct ChainPoses {
    pub frames: Vec<Isometry3<f64>>,
    pub links: Vec<Isometry3<f64>>,
}
pub struct HandPoses {
    pub palm: Isometry3<f64>,
    pub chains: Vec<ChainPoses>,
}
pub fn dh_transform(joint: &Joint, q: f64) -> Isometry3<f64> {
    let (theta, d) = match joint.kind {
        JointKind::Revolute => (joint.theta + q, joint.d),
        JointKind::Prismatic => (joint.theta, joint.d + q),
    };
    Isometry3::from_parts(
        Translation3::identity(),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), theta),
    ) * Isometry3::translation(0.0, 0.0, d)
        * Isometry3::translation(joint.a, 0.0, 0.0)
        * Isometry3::from_parts(
            Translation3::identity(),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), joint.alpha),
        )
}
pub fn forward_chain(chain: &Chain, base: &Isometry3<f64>, joints: &[f64]) -> ChainPoses {
    let mut frames = vec![*base];
    for (j, q) in chain.joints.iter().zip(joints) {
        let last = frames[frames.len() - 1];
        frames.push(last * dh_transform(j, *q));
    }
    let links = chain.links.iter().map(|l| frames[l.joint.map_or(0, |k| k + 1)]).collect();
    ChainPoses { frames, links }
}
pub fn forward(hand: &Hand, wrist: &Isometry3<f64>, joints: &[Vec<f64>]) -> HandPoses {
    HandPoses {
        palm: *wrist,
        chains: hand
            .chains
            .iter()
            .zip(joints)
            .map(|(c, q)| forward_chain(c, &(wrist * c.base), q))
            .collect(),
    }
}
