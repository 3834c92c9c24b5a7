//! Reproducible seed poses spread around an object, for hand comparison.
//!
//! Approach directions come from a Fibonacci sphere turned by a seeded random rotation; each
//! seed also gets a seeded random roll about its approach. The palm's +z (its approach) points
//! at the object's centre of mass, and the palm sits [`standoff`](SeedOptions::standoff) outside
//! the object's surface along that ray (outside its bounding sphere when the ray misses), so the
//! palm itself does not start inside the object.

use crate::model::Object;
use nalgebra::{Isometry3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use parry3d_f64::query::{Ray, RayCast};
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

/// The palm pose that approaches `object` along `-direction` (the palm stands on the side
/// `direction` points to), rolled by `roll` (rad) about the approach.
pub fn approach_pose(
    object: &Object,
    direction: &Vector3<f64>,
    roll: f64,
    standoff: f64,
) -> Isometry3<f64> {
    let c = object.center_of_mass;
    let d = direction.normalize();
    let far = 2.0 * object.max_radius + standoff + 0.01;
    let ray = Ray::new(c + d * far, -d);
    let surface = object
        .mesh
        .cast_local_ray(&ray, far, true)
        .map(|toi| far - toi)
        .unwrap_or(object.max_radius);
    let position: Point3<f64> = c + d * (surface.max(0.0) + standoff);
    // Palm +z = approach = -d; any x ⟂ z, then the roll about z.
    let z = -d;
    let helper = if z.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() };
    let x = helper.cross(&z).normalize();
    let y = z.cross(&x);
    let base = Rotation3::from_basis_unchecked(&[x, y, z]);
    let rotation = UnitQuaternion::from_rotation_matrix(&base)
        * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), roll);
    Isometry3::from_parts(Translation3::from(position.coords), rotation)
}

/// `n` reproducible seed palm poses around `object`.
pub fn seed_poses(object: &Object, n: usize, options: &SeedOptions) -> Vec<Isometry3<f64>> {
    let mut rng = ChaCha8Rng::seed_from_u64(options.seed);
    let turn = random_rotation(&mut rng);
    fibonacci_sphere(n)
        .into_iter()
        .map(|d| {
            let roll = rng.random::<f64>() * std::f64::consts::TAU;
            approach_pose(object, &(turn * d), roll, options.standoff)
        })
        .collect()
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
}
