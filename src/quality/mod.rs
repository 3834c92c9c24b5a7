//! Grasp quality: friction pyramids, wrenches, the 6-D hull, force closure, ε and v.
//!
//! Both ways of measuring a grasp (the full hull, and the fast boundary search that skips it)
//! share one definition: with the support function h(u) = max_i u·w_i over the primitive
//! wrenches w_i, the signed distance is min over unit u of h(u). It equals ε (the distance from
//! the origin to the nearest facet) when the origin is inside the hull, and minus the Euclidean
//! distance from the origin to the hull otherwise. The worst-case wrench direction is the
//! minimising u: the closest facet's outward normal; the wrench hardest to resist is −u.

/// The origin is strictly inside the hull (force closure) when the signed distance exceeds this.
/// Wrenches are normalised (unit normal force, torques divided by ρ), so this is an absolute
/// distance in wrench space.
pub const FORCE_CLOSURE_TOLERANCE: f64 = 1e-9;

pub mod fast;
pub mod hull;
pub mod metrics;
mod pairing;
pub mod projection;
pub mod wrench;

pub use hull::{Facet, Hull, HullError, HullOptions};
pub use metrics::{evaluate, evaluate_wrenches, nearest_point, Quality, QualityOptions};
pub use wrench::{default_tangent, primitive_wrenches};

#[cfg(feature = "qhull")]
pub mod qhull_backend;
