//! Reproducible seed poses spread around an object, for hand comparison.
//!
//! Approach directions come from a Fibonacci sphere turned by a seeded random rotation; each
//! seed also gets a seeded random roll about its approach.
//!
//! [`hand_seed_poses`] is hand-aware: each hand gets a [`GraspFrame`] — a grasp centre and an
//! approach in the palm frame, computed from the hand's own kinematics — and each seed puts the
//! hand's grasp centre at the object's centre of mass with the hand's approach along the seed's
//! approach. The caller then backs the seed off along the approach until the open hand is clear
//! of the object (see `grasp-opt compare`).

use crate::kinematics;
use crate::model::{Hand, Object};
use nalgebra::{Isometry3, Point3, Rotation3, Translation3, Unit, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Settings of the seed generator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeedOptions {
    /// The palm's distance from the object's surface along the approach (m).
    pub standoff: f64,
    /// The random seed: the same seed gives the same poses.
    pub seed: u64,
}

impl Default for SeedOptions {
    fn default() -> Self {
        SeedOptions { standoff: 0.01, seed: 1 }
    }
}

/// `n` unit directions spread evenly over the sphere (the Fibonacci lattice).
pub fn fibonacci_sphere(n: usize) -> Vec<Vector3<f64>> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..n)
        .map(|i| {
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
            let r = (1.0 - z * z).max(0.0).sqrt();
            let phi = golden * i as f64;
            Vector3::new(r * phi.cos(), r * phi.sin(), z)
        })
        .collect()
}

/// A uniformly random rotation (Shoemake's method).
fn random_rotation(rng: &mut impl Rng) -> UnitQuaternion<f64> {
    let (u1, u2, u3): (f64, f64, f64) = (rng.random(), rng.random(), rng.random());
    let tau = std::f64::consts::TAU;
    let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
    UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
        b * (tau * u3).cos(),
        a * (tau * u2).sin(),
        a * (tau * u2).cos(),
        b * (tau * u3).sin(),
    ))
}

/// Where a hand grasps, in its palm frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GraspFrame {
    /// The grasp centre: the centroid of the fingertip (last link) geometry with the closing
    /// DOFs at mid-range and the other DOFs at their defaults.
    pub centre: Point3<f64>,
    /// The approach: the palm's +z, the hand files' convention. (The direction from the palm's
    /// centroid to the grasp centre was tried: it tilts the DLR hand's approach along its
    /// fingers, +y, and the DLR hand, then with straight fingers by default, never reached force
    /// closure on the box.)
    pub approach: Unit<Vector3<f64>>,
    /// The pinch axis of a hand whose fingertips all close along one line (a parallel-jaw
    /// gripper), perpendicular to the approach; `None` for other hands.
    pub pinch: Option<Unit<Vector3<f64>>>,
}

/// The vertex centroid of a link's convex pieces, in the frame `link_pose` is given in.
fn link_centroid(
    link: &crate::model::hand::Link,
    link_pose: &Isometry3<f64>,
) -> Option<Point3<f64>> {
    let mut sum = Vector3::zeros();
    let mut n = 0usize;
    for piece in &link.pieces {
        let pose = link_pose * piece.local;
        for p in piece.shape.points() {
            sum += (pose * p).coords;
            n += 1;
        }
    }
    (n > 0).then(|| Point3::from(sum / n as f64))
}

/// The grasp centre and approach of `hand` in its palm frame (an identity wrist).
///
/// Each finger with a closing DOF is set half-way through its closing range; every other DOF
/// keeps its default. The grasp centre is the centroid of the fingers' last-link centroids
/// (their geometry, not their frame origins: a parallel gripper's pad frames sit on the palm,
/// while its pads reach out along the approach). Fingers without links are skipped; a hand
/// without any falls back to the palm origin. A hand whose closing fingertips all move along
/// one line gets that line as its [`pinch`](GraspFrame::pinch) axis.
pub fn grasp_frame(hand: &Hand) -> GraspFrame {
    // Closing DOFs half-way through their range, and a little further along for the pinch test.
    let mut dofs = hand.default_dofs();
    let mut closed = dofs.clone();
    for chain in &hand.chains {
        if let Some(c) = chain.closing {
            let d = &hand.dofs[c.dof];
            dofs[c.dof] = 0.5 * (d.min + d.max);
            closed[c.dof] = dofs[c.dof] + 0.01 * c.direction * (d.max - d.min);
        }
    }
    let tips = |dofs: &[f64]| -> Vec<Option<Point3<f64>>> {
        let joints = kinematics::joint_values(hand, dofs);
        let poses = kinematics::forward(hand, &Isometry3::identity(), &joints);
        hand.chains
            .iter()
            .zip(&poses.chains)
            .map(|(chain, p)| {
                let (link, pose) = chain.links.iter().zip(&p.links).next_back()?;
                link_centroid(link, pose)
            })
            .collect()
    };
    let (mid, further) = (tips(&dofs), tips(&closed));
    let present: Vec<Point3<f64>> = mid.iter().flatten().copied().collect();
    if present.is_empty() {
        return GraspFrame { centre: Point3::origin(), approach: Vector3::z_axis(), pinch: None };
    }
    let centre =
        Point3::from(present.iter().map(|p| p.coords).sum::<Vector3<f64>>() / present.len() as f64);
    let approach = Vector3::z_axis();
    // The pinch axis: every closing fingertip moves along (±) one line, across the approach.
    let motions: Vec<Unit<Vector3<f64>>> = mid
        .iter()
        .zip(&further)
        .filter_map(|(a, b)| Unit::try_new(b.as_ref()? - a.as_ref()?, 1e-9))
        .collect();
    let pinch = match motions.first() {
        Some(first) if motions.len() >= 2 && motions.iter().all(|m| m.dot(first).abs() > 0.999) => {
            Unit::try_new(first.into_inner() - approach.into_inner() * first.dot(&approach), 1e-3)
        }
        _ => None,
    };
    GraspFrame { centre, approach, pinch }
}

/// The face normals of `object` that come in antipodal pairs (one of each pair), grouped by
/// direction (cos > 0.999): the axes a parallel-jaw gripper can squeeze flat faces along.
pub fn antipodal_axes(object: &Object) -> Vec<Unit<Vector3<f64>>> {
    let mut groups: Vec<Unit<Vector3<f64>>> = Vec::new();
    for tri in object.mesh.triangles() {
        let Some(n) = tri.normal() else { continue };
        if !groups.iter().any(|g| g.dot(&n) > 0.999) {
            groups.push(n);
        }
    }
    let mut axes: Vec<Unit<Vector3<f64>>> = Vec::new();
    for g in &groups {
        let opposed = groups.iter().any(|h| h.dot(g) < -0.999);
        if opposed && !axes.iter().any(|a| a.dot(g).abs() > 0.999) {
            axes.push(*g);
        }
    }
    axes
}

/// The rotation that takes the palm's +z to `-direction`, rolled by `roll` about it.
fn approach_rotation(direction: &Vector3<f64>, roll: f64) -> UnitQuaternion<f64> {
    let z = -direction.normalize();
    let helper = if z.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() };
    let x = helper.cross(&z).normalize();
    let y = z.cross(&x);
    let base = Rotation3::from_basis_unchecked(&[x, y, z]);
    UnitQuaternion::from_rotation_matrix(&base)
        * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), roll)
}

/// The palm pose that puts `frame`'s grasp centre at `object`'s centre of mass with `frame`'s
/// approach along `-direction`, rolled by `roll` (rad) about the approach.
pub fn grasp_pose(
    object: &Object,
    frame: &GraspFrame,
    direction: &Vector3<f64>,
    roll: f64,
) -> Isometry3<f64> {
    // Palm approach → palm +z, then +z → −direction with the roll.
    let align =
        UnitQuaternion::rotation_between(&frame.approach, &Vector3::z()).unwrap_or_else(|| {
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
        });
    let rotation = approach_rotation(direction, roll) * align;
    let position = object.center_of_mass - rotation * frame.centre.coords;
    Isometry3::from_parts(Translation3::from(position.coords), rotation)
}

/// The palm orientation that takes `frame`'s approach to `-direction` and its pinch axis to
/// `axis` (both perpendicular to each other).
fn pinch_rotation(
    approach: &Unit<Vector3<f64>>,
    pinch: &Unit<Vector3<f64>>,
    direction: &Vector3<f64>,
    axis: &Vector3<f64>,
) -> UnitQuaternion<f64> {
    let palm = Rotation3::from_basis_unchecked(&[
        approach.into_inner(),
        pinch.into_inner(),
        approach.cross(pinch),
    ]);
    let z = -direction.normalize();
    let world = Rotation3::from_basis_unchecked(&[z, *axis, z.cross(axis)]);
    UnitQuaternion::from_rotation_matrix(&(world * palm.inverse()))
}

/// The seeds' approach directions and rolls.
fn directions(n: usize, seed: u64) -> Vec<(Vector3<f64>, f64)> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let turn = random_rotation(&mut rng);
    fibonacci_sphere(n)
        .into_iter()
        .map(|d| (turn * d, rng.random::<f64>() * std::f64::consts::TAU))
        .collect()
}

/// `n` reproducible hand-aware seed palm poses around `object`: the same approach directions
/// and rolls as the Fibonacci directions above, with `hand`'s grasp centre at the object's centre of mass.
pub fn hand_seed_poses(
    object: &Object,
    hand: &Hand,
    n: usize,
    options: &SeedOptions,
) -> Vec<Isometry3<f64>> {
    let frame = grasp_frame(hand);
    let axes = if frame.pinch.is_some() { antipodal_axes(object) } else { Vec::new() };
    directions(n, options.seed)
        .into_iter()
        .map(|(d, roll)| match (frame.pinch, pinch_axis(&axes, &d)) {
            // A parallel-jaw hand squeezes the antipodal faces most nearly across the seed's
            // approach: the approach is turned (the least) to lie across that axis, and the
            // roll only picks which jaw goes to which face.
            (Some(pinch), Some(axis)) => {
                let across = (d - axis.into_inner() * axis.dot(&d)).normalize();
                let axis = if roll < std::f64::consts::PI {
                    axis.into_inner()
                } else {
                    -axis.into_inner()
                };
                let rotation = pinch_rotation(&frame.approach, &pinch, &across, &axis);
                let position = object.center_of_mass - rotation * frame.centre.coords;
                Isometry3::from_parts(Translation3::from(position.coords), rotation)
            }
            _ => grasp_pose(object, &frame, &d, roll),
        })
        .collect()
}

/// Of `axes`, the one most nearly perpendicular to `d` (`None` when `d` lies along all of them).
fn pinch_axis(axes: &[Unit<Vector3<f64>>], d: &Vector3<f64>) -> Option<Unit<Vector3<f64>>> {
    axes.iter()
        .filter(|a| a.dot(d).abs() < 0.999)
        .min_by(|a, b| a.dot(d).abs().total_cmp(&b.dot(d).abs()))
        .copied()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fibonacci_directions_are_unit_and_spread() {
        let d = fibonacci_sphere(20);
        assert_eq!(d.len(), 20);
        assert!(d.iter().all(|v| (v.norm() - 1.0).abs() < 1e-12));
        let mean: Vector3<f64> = d.iter().sum::<Vector3<f64>>() / 20.0;
        assert!(mean.norm() < 0.05, "{mean}");
    }

    fn hand(name: &str) -> Hand {
        let path = format!("{}/hands/{name}.toml", env!("CARGO_MANIFEST_DIR"));
        Hand::load(std::path::Path::new(&path)).expect("hand")
    }

    fn object(name: &str) -> Object {
        let path = format!("{}/objects/{name}.toml", env!("CARGO_MANIFEST_DIR"));
        Object::load(std::path::Path::new(&path)).expect("object")
    }

    #[test]
    fn gripper_grasp_frame_is_between_the_pads_with_an_x_pinch() {
        let f = grasp_frame(&hand("gripper"));
        // Pads span palm z 10…70 mm, symmetric about x = 0 and y = 0.
        assert!((f.centre - Point3::new(0.0, 0.0, 0.04)).norm() < 1e-9, "{}", f.centre);
        assert!((f.approach.into_inner() - Vector3::z()).norm() < 1e-12);
        let pinch = f.pinch.expect("a parallel-jaw gripper pinches");
        assert!(pinch.x.abs() > 0.999, "{}", pinch.into_inner());
    }

    #[test]
    fn fingered_hands_have_a_grasp_centre_above_the_palm_and_no_pinch() {
        for name in ["barrett", "dlr"] {
            let f = grasp_frame(&hand(name));
            assert!(f.centre.z > 0.0, "{name}: {}", f.centre);
            assert!(f.pinch.is_none(), "{name}");
        }
    }

    #[test]
    fn box_has_three_antipodal_axes() {
        let axes = antipodal_axes(&object("box"));
        assert_eq!(axes.len(), 3);
        for (i, a) in axes.iter().enumerate() {
            for b in &axes[i + 1..] {
                assert!(a.dot(b).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn hand_seeds_put_the_grasp_centre_at_the_centre_of_mass() {
        let (o, h) = (object("can"), hand("dlr"));
        let f = grasp_frame(&h);
        let poses = hand_seed_poses(&o, &h, 5, &SeedOptions::default());
        assert_eq!(poses.len(), 5);
        for p in &poses {
            assert!((p * f.centre - o.center_of_mass).norm() < 1e-9);
        }
        assert_eq!(poses, hand_seed_poses(&o, &h, 5, &SeedOptions::default()));
    }

    #[test]
    fn gripper_seeds_pinch_across_an_antipodal_axis() {
        let (o, h) = (object("box"), hand("gripper"));
        let f = grasp_frame(&h);
        let axes = antipodal_axes(&o);
        for p in hand_seed_poses(&o, &h, 6, &SeedOptions::default()) {
            let pinch = p.rotation * f.pinch.expect("pinch").into_inner();
            assert!(axes.iter().any(|a| a.dot(&pinch).abs() > 1.0 - 1e-9), "{pinch}");
            let approach = p.rotation * f.approach.into_inner();
            assert!(approach.dot(&pinch).abs() < 1e-9);
        }
    }
}
