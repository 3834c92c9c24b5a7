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

/// The start of the reason both quality methods give for a flat wrench set (affine span below 6
/// dimensions), as [`flat_reason`] writes it and [`is_flat`] reads it.
const FLAT_REASON: &str = "the wrenches' hull has only";

/// The reason for a wrench set whose affine span has `rank` < 6 dimensions. It names the hull,
/// not the span: one frictional point contact's 8 wrenches span 3 dimensions as vectors, but
/// their hull, a square, has 2.
pub fn flat_reason(rank: usize) -> String {
    format!("{FLAT_REASON} {rank} of 6 dimensions")
}

/// Whether `quality` reports a flat wrench set ([`flat_reason`]).
pub fn is_flat(quality: &Quality) -> bool {
    quality.reason.as_deref().is_some_and(|r| r.starts_with(FLAT_REASON))
}

/// The reason both quality methods give for an origin outside the hull by `distance`: to four
/// decimals, or in exponent form below 1e-4 (where four decimals would show 0).
pub fn outside_reason(distance: f64) -> String {
    if distance >= 1e-4 {
        format!("origin outside the hull by {distance:.4}")
    } else {
        format!("origin outside the hull by {distance:.3e}")
    }
}

/// How far below a joggled answer `signed` (a support value of the original wrenches, so an
/// upper bound of ε) the true ε may lie: every wrench moved by at most √6 × `joggle` × `scale`,
/// which moves every support value by as much, once from the copy's answer and once back.
pub(crate) fn joggle_margin(joggle: f64, scale: f64) -> f64 {
    2.0 * 6f64.sqrt() * joggle * scale
}

/// The reason a joggled answer `signed` is not force closure although it exceeds the tolerance:
/// it does not by more than [`joggle_margin`] `margin`, so the copy's general position may be
/// what put the origin inside. `None` when the answer is certain.
pub(crate) fn uncertain_closure(signed: f64, margin: f64) -> Option<String> {
    (signed > FORCE_CLOSURE_TOLERANCE && signed - margin <= FORCE_CLOSURE_TOLERANCE).then(|| {
        format!(
            "origin within {signed:.3e} of the hull boundary, inside the joggle's uncertainty \
             ({margin:.1e}): not certainly force closure"
        )
    })
}

pub mod fast;
pub mod hull;
pub mod metrics;
mod pairing;
pub mod projection;
pub mod wrench;

pub use hull::{Facet, Hull, HullError, HullOptions};
pub use metrics::{evaluate, evaluate_wrenches, nearest_point, Quality, QualityOptions};
pub use wrench::{default_tangent, plane_tangent, primitive_wrenches};

#[cfg(feature = "qhull")]
pub mod qhull_backend;

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector6;

    /// ± each axis: the origin well inside; with the last axis dropped, a flat set.
    fn cross_polytope(dims: usize) -> Vec<Vector6<f64>> {
        (0..dims)
            .flat_map(|k| {
                [1.0, -1.0].map(|s| Vector6::from_fn(|i, _| if i == k { s } else { 0.0 }))
            })
            .collect()
    }

    /// Half a unit along the sixth axis, off the flat of `cross_polytope(5)`.
    fn lift() -> Vector6<f64> {
        Vector6::from_fn(|i, _| if i == 5 { 0.5 } else { 0.0 })
    }

    #[test]
    fn both_methods_report_a_flat_set_as_flat() {
        let flat = cross_polytope(5);
        let hull = evaluate_wrenches(&flat, &QualityOptions::default());
        let quick = fast::evaluate_wrenches(&flat);
        for q in [&hull, &quick] {
            assert!(is_flat(q), "{q:?}");
            assert!(q.reason.as_deref().unwrap().starts_with(&flat_reason(5)), "{q:?}");
        }
        // Flat with the origin off the flat: both say it is flat (and that the origin is out).
        let shifted: Vec<Vector6<f64>> = flat.iter().map(|w| w + lift()).collect();
        let hull = evaluate_wrenches(&shifted, &QualityOptions::default());
        let quick = fast::evaluate_wrenches(&shifted);
        for q in [&hull, &quick] {
            assert!(is_flat(q) && q.signed_distance < 0.0, "{q:?}");
            assert!(q.reason.as_deref().unwrap().contains("outside"), "{q:?}");
        }
        let full = cross_polytope(6);
        assert!(!is_flat(&evaluate_wrenches(&full, &QualityOptions::default())));
        assert!(!is_flat(&fast::evaluate_wrenches(&full)));
    }
}
