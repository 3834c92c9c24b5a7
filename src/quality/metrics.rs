//! Force closure, ε, v, signed distance and the worst-case wrench of a wrench set.
// `!(x > t)` is deliberate: it is also true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::hull::{complement_normal, Hull, HullError, HullOptions};
use super::wrench::primitive_wrenches;
use super::FORCE_CLOSURE_TOLERANCE;
use crate::contact_set::ContactSet;
use nalgebra::{DMatrix, DVector, Vector6};
use serde::Serialize;

/// What to compute besides force closure and ε.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QualityOptions {
    /// Report the hull volume v (default true). When false, `volume` is reported as 0.
    pub compute_volume: bool,
}

impl Default for QualityOptions {
    fn default() -> Self {
        QualityOptions { compute_volume: true }
    }
}

/// The quality of a grasp (see the module documentation of [`crate::quality`] for the shared
/// definitions).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Quality {
    /// The origin is strictly inside the 6-D hull: `signed_distance > FORCE_CLOSURE_TOLERANCE`.
    pub force_closure: bool,
    /// Ferrari–Canny ε: `signed_distance` with force closure, else 0.
    pub epsilon: f64,
    /// Hull volume v (0 when the hull is not 6-D, or when not computed).
    pub volume: f64,
    /// min over unit u of max_i u·w_i: ε inside, −(distance from the origin to the hull) outside.
    pub signed_distance: f64,
    /// The minimising unit direction u (the closest facet's outward normal when inside); the
    /// wrench hardest to resist is −u.
    pub worst_wrench: [f64; 6],
    /// Number of (simplicial) hull facets; 0 when the hull is not 6-D.
    pub facets: usize,
    /// Number of primitive wrenches.
    pub wrenches: usize,
    /// Why the grasp is not force closure, or what could not be computed (v past the hull's
    /// facet budget); `None` for an ordinary force-closure result.
    pub reason: Option<String>,
    /// The joggle, as a fraction of the wrench set's scale, of the perturbed copy the answer
    /// was built on, when the exact construction gave up on rounding (the hull's
    /// [`Hull::joggle`], or the fast method's [`super::fast::BoundaryDistance::joggle`]; the
    /// larger of the two where ε is the fast method's and v the hull's); the answer is then
    /// re-measured on the original wrenches, but an ε that came from the joggled copy is
    /// certified only to within a small multiple of joggle × scale (√6 × for the fast method),
    /// not to rounding, and a v that did can fall short by about as much relative (a wrench on
    /// the true hull that the joggled copy's hides). 0 almost always.
    pub joggle: f64,
}

/// Measures a contact set: its primitive wrenches, then [`evaluate_wrenches`].
pub fn evaluate(set: &ContactSet, options: &QualityOptions) -> Quality {
    evaluate_wrenches(&primitive_wrenches(set), options)
}

fn not_closure(wrenches: usize, reason: String, signed_distance: f64, worst: [f64; 6]) -> Quality {
    Quality {
        force_closure: false,
        epsilon: 0.0,
        volume: 0.0,
        signed_distance,
        worst_wrench: worst,
        facets: 0,
        wrenches,
        reason: Some(reason),
        joggle: 0.0,
    }
}

fn arr(v: &Vector6<f64>) -> [f64; 6] {
    [v[0], v[1], v[2], v[3], v[4], v[5]]
}

/// The worst direction and signed distance when the origin is outside (or on the boundary of)
/// the hull: −p/|p| and −|p| with p the nearest hull point; `None` when p is (numerically) the
/// origin.
fn outside(wrenches: &[Vector6<f64>]) -> Option<(f64, Vector6<f64>)> {
    let p = nearest_point(wrenches)?;
    let d = p.norm();
    (d > FORCE_CLOSURE_TOLERANCE).then(|| (-d, -p / d))
}

/// Measures a set of primitive wrenches (torques already divided by ρ).
pub fn evaluate_wrenches(wrenches: &[Vector6<f64>], options: &QualityOptions) -> Quality {
    evaluate_wrenches_with(wrenches, options, &HullOptions::default())
}

/// [`evaluate_wrenches`] with the hull's tolerances and facet budget `hull`. A set whose hull
/// exceeds the budget gets ε, force closure and the worst wrench from the fast boundary search
/// ([`super::fast`]) and no v, with the reason.
pub fn evaluate_wrenches_with(
    wrenches: &[Vector6<f64>],
    options: &QualityOptions,
    hull: &HullOptions,
) -> Quality {
    measure_wrenches(wrenches, options, hull).0
}

/// [`evaluate_wrenches_with`], also returning the 6-D hull it built, or why it could not build
/// one, so that the slices ([`super::projection::projections_of`]) can share it instead of
/// building it again. An empty or non-finite set builds no hull and gives the hull's own error
/// for it.
pub fn measure_wrenches(
    wrenches: &[Vector6<f64>],
    options: &QualityOptions,
    hull: &HullOptions,
) -> (Quality, Result<Hull<6>, HullError>) {
    let n = wrenches.len();
    if n == 0 {
        let none = HullError::TooFewPoints { got: 0, need: 7, dim: 6 };
        return (not_closure(0, "no contacts".into(), 0.0, [0.0; 6]), Err(none));
    }
    if let Some(i) = wrenches.iter().position(|w| w.iter().any(|c| !c.is_finite())) {
        let q = not_closure(n, "a wrench is not finite".into(), 0.0, [0.0; 6]);
        return (q, Err(HullError::NonFinite(i)));
    }
    let built = Hull::<6>::with_options(wrenches, hull);
    (quality_of_hull(wrenches, &built, options), built)
}

/// The scale the hull's joggle is relative to: the largest coordinate distance of a wrench
/// from the wrenches' centroid.
fn hull_scale(wrenches: &[Vector6<f64>]) -> f64 {
    let centroid = wrenches.iter().sum::<Vector6<f64>>() / wrenches.len().max(1) as f64;
    wrenches.iter().map(|w| (w - centroid).amax()).fold(0.0, f64::max)
}

/// The quality of a non-empty, finite wrench set from its 6-D hull (or why it has none).
fn quality_of_hull(
    wrenches: &[Vector6<f64>],
    built: &Result<Hull<6>, HullError>,
    options: &QualityOptions,
) -> Quality {
    let n = wrenches.len();
    match built {
        Ok(hull) => {
            let (fi, d) = hull.nearest_facet(&Vector6::zeros()).unwrap_or((0, 0.0));
            let volume = if options.compute_volume { hull.volume() } else { 0.0 };
            let facets = hull.facets().len();
            let normal = hull.facets().get(fi).map(|f| f.normal).unwrap_or_else(Vector6::zeros);
            // Only a joggled hull's verdict can be uncertain (the scale is not needed otherwise).
            let uncertain = if hull.joggle() > 0.0 {
                let margin = super::joggle_margin(hull.joggle(), hull_scale(wrenches));
                super::uncertain_closure(d, margin)
            } else {
                None
            };
            let certain_closure = uncertain.is_none() && d > FORCE_CLOSURE_TOLERANCE;
            if uncertain.is_some() || certain_closure {
                // The fast boundary search needs no hull. Its ε and the hull's are both support
                // values of the wrenches (the hull's facet offsets are measured on them), so
                // both are upper bounds of the true ε and the smaller is the nearer: the hull's
                // is the larger where a joggle or a very thin set moved its facets (up to 6 % on
                // two contacts per side 3e-8 apart). Where the fast search answers and is
                // smaller, or the hull's verdict is uncertain, its verdict and ε stand, with
                // the hull's v.
                let fast = super::fast::boundary_distance(wrenches);
                // Beyond rounding only, so that where the two agree the hull's facet stands.
                let smaller = uncertain.is_some() || fast.signed_distance < d * (1.0 - 1e-10);
                if smaller && !super::fast::is_epa_failure(&fast) {
                    // v is the hull's: its joggle is reported too, where it is the larger.
                    let q = fast.quality(n);
                    return Quality { volume, facets, joggle: q.joggle.max(hull.joggle()), ..q };
                }
            }
            if certain_closure {
                return Quality {
                    force_closure: true,
                    epsilon: d,
                    volume,
                    signed_distance: d,
                    worst_wrench: arr(&normal),
                    facets,
                    wrenches: n,
                    reason: None,
                    joggle: hull.joggle(),
                };
            }
            let (sd, worst, reason) = if let Some(reason) = uncertain {
                (d, normal, reason)
            } else if d > 0.0 {
                (d, normal, format!("origin within {d:.3e} of the hull boundary"))
            } else {
                match outside(wrenches) {
                    Some((sd, u)) => (sd, u, super::outside_reason(-sd)),
                    None => (0.0, normal, "origin on the hull boundary".into()),
                }
            };
            Quality {
                force_closure: false,
                epsilon: 0.0,
                volume,
                signed_distance: sd,
                worst_wrench: arr(&worst),
                facets,
                wrenches: n,
                reason: Some(reason),
                joggle: hull.joggle(),
            }
        }
        Err(HullError::RankDeficient { .. }) | Err(HullError::TooFewPoints { .. }) => {
            // A flat set: the origin is at best on it (signed distance 0), else outside.
            let rank = super::hull::rank(wrenches, rank_tol(wrenches)).min(5);
            let reason = super::flat_reason(rank);
            match outside(wrenches) {
                Some((sd, u)) => {
                    not_closure(n, format!("{reason}; {}", super::outside_reason(-sd)), sd, arr(&u))
                }
                None => {
                    let u = complement_normal(wrenches, rank_tol(wrenches))
                        .unwrap_or_else(Vector6::zeros);
                    // Orient u so that h(u) = u·w ≤ 0 (it is constant on the flat).
                    let u = if u.dot(&wrenches[0]) > 0.0 { -u } else { u };
                    not_closure(n, reason, 0.0, arr(&u))
                }
            }
        }
        Err(e @ HullError::TooManyFacets { .. }) => {
            // Too big to build: ε, force closure and the worst wrench come from the fast
            // boundary search, which needs no hull; v is not computed.
            let mut q = super::fast::boundary_distance(wrenches).quality(n);
            let skipped = format!("{e}: v is not computed (fewer cone edges make it smaller)");
            q.reason = Some(match q.reason.take() {
                Some(why) => format!("{why}; {skipped}"),
                None => skipped,
            });
            q
        }
        Err(e) => {
            let (sd, u) = outside(wrenches).unwrap_or((0.0, Vector6::zeros()));
            not_closure(n, format!("hull failed: {e}"), sd, arr(&u))
        }
    }
}

/// The rank tolerance the hull uses for this wrench set (relative 1e-10 of its scale).
pub(super) fn rank_tol(w: &[Vector6<f64>]) -> f64 {
    HullOptions::default().rank_tol * hull_scale(w).max(f64::MIN_POSITIVE)
}

/// The point of the convex hull of `wrenches` nearest to the origin.
///
/// Solved with clarabel as a second-order-cone program over the convex weights
/// (min t s.t. |Wλ| ≤ t, λ ≥ 0, Σλ = 1; equivalent to min |Wλ|² but accurate in the distance
/// itself), then polished by Wolfe's exact minimum-norm-point algorithm, whose answer replaces
/// the interior-point one when it carries the optimality certificate (p·w_i ≥ |p|² for all i)
/// and is no farther. `None` for an empty set or when the solver fails.
pub fn nearest_point(wrenches: &[Vector6<f64>]) -> Option<Vector6<f64>> {
    use clarabel::algebra::CscMatrix;
    use clarabel::solver::{
        DefaultSettings, DefaultSolver, IPSolver, NonnegativeConeT, SecondOrderConeT, SolverStatus,
        ZeroConeT,
    };
    let n = wrenches.len();
    if n == 0 {
        return None;
    }
    if n == 1 {
        return Some(wrenches[0]);
    }
    // Variables x = (λ_0..λ_{n-1}, y_0..y_5, t).
    let nv = n + 7;
    let it = n + 6;
    // Rows: 0..6 Wλ − y = 0; 6 Σλ = 1; 7..7+n −λ ≤ 0; then SOC rows (t, y): −t, −y.
    let m = 7 + n + 7;
    let mut colptr = Vec::with_capacity(nv + 1);
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    colptr.push(0);
    for (i, w) in wrenches.iter().enumerate() {
        for k in 0..6 {
            if w[k] != 0.0 {
                rowval.push(k);
                nzval.push(w[k]);
            }
        }
        rowval.push(6);
        nzval.push(1.0);
        rowval.push(7 + i);
        nzval.push(-1.0);
        colptr.push(rowval.len());
    }
    for k in 0..6 {
        rowval.push(k);
        nzval.push(-1.0);
        rowval.push(7 + n + 1 + k);
        nzval.push(-1.0);
        colptr.push(rowval.len());
    }
    rowval.push(7 + n);
    nzval.push(-1.0);
    colptr.push(rowval.len());
    let a = CscMatrix::new(m, nv, colptr, rowval, nzval);
    let p = CscMatrix::zeros((nv, nv));
    let mut q = vec![0.0; nv];
    q[it] = 1.0;
    let mut b = vec![0.0; m];
    b[6] = 1.0;
    let cones = [ZeroConeT(7), NonnegativeConeT(n), SecondOrderConeT(7)];
    let settings = DefaultSettings {
        verbose: false,
        tol_gap_abs: 1e-11,
        tol_gap_rel: 1e-11,
        tol_feas: 1e-11,
        max_iter: 200,
        ..DefaultSettings::default()
    };
    let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings).ok()?;
    solver.solve();
    let status = solver.solution.status;
    if !matches!(status, SolverStatus::Solved | SolverStatus::AlmostSolved) {
        return None;
    }
    let x = &solver.solution.x;
    let mut lambda: Vec<f64> = x[..n].iter().map(|&v| v.max(0.0)).collect();
    let s: f64 = lambda.iter().sum();
    if !(s > 0.0) || !s.is_finite() {
        return None;
    }
    lambda.iter_mut().for_each(|v| *v /= s);
    let mut best: Vector6<f64> =
        wrenches.iter().zip(&lambda).fold(Vector6::zeros(), |acc, (w, &l)| acc + w * l);
    if let Some(polished) = wolfe(wrenches) {
        if polished.norm() <= best.norm() + 1e-9 {
            best = polished;
        }
    }
    Some(best)
}

/// Wolfe's minimum-norm-point algorithm (1976): exact up to rounding, finite. Used to polish
/// the interior-point solution; returns the point only with its optimality certificate
/// (p·w_i ≥ |p|² − tol for every wrench).
fn wolfe(w: &[Vector6<f64>]) -> Option<Vector6<f64>> {
    let scale = w.iter().map(|x| x.norm_squared()).fold(0.0, f64::max).max(f64::MIN_POSITIVE);
    let tol = 1e-12 * scale;
    let start =
        (0..w.len()).min_by(|&a, &b| w[a].norm_squared().total_cmp(&w[b].norm_squared()))?;
    let mut set: Vec<usize> = vec![start];
    let mut lam: Vec<f64> = vec![1.0];
    let mut x = w[start];
    for _major in 0..(50 + 10 * w.len()) {
        let xn = x.norm_squared();
        let (j, best) =
            w.iter().enumerate().map(|(i, y)| (i, x.dot(y))).min_by(|a, b| a.1.total_cmp(&b.1))?;
        if best >= xn - tol || set.contains(&j) {
            break;
        }
        set.push(j);
        lam.push(0.0);
        let mut done = false;
        for _minor in 0..20 {
            let alpha = affine_min_norm(w, &set)?;
            if alpha.iter().all(|&a| a > 1e-14) {
                lam = alpha;
                done = true;
                break;
            }
            let mut theta = 1.0f64;
            for (l, a) in lam.iter().zip(&alpha) {
                if *a <= 1e-14 && l - a > 0.0 {
                    theta = theta.min(l / (l - a));
                }
            }
            for (l, a) in lam.iter_mut().zip(&alpha) {
                *l = (1.0 - theta) * *l + theta * a;
            }
            let keep: Vec<bool> = lam.iter().map(|&l| l > 1e-14).collect();
            let mut k = 0;
            set.retain(|_| {
                k += 1;
                keep[k - 1]
            });
            lam.retain(|&l| l > 1e-14);
            if set.is_empty() {
                return None;
            }
        }
        if !done && lam.is_empty() {
            return None;
        }
        let s: f64 = lam.iter().sum();
        lam.iter_mut().for_each(|l| *l /= s);
        x = set.iter().zip(&lam).fold(Vector6::zeros(), |a, (&i, &l)| a + w[i] * l);
    }
    let xn = x.norm_squared();
    w.iter().all(|y| x.dot(y) >= xn - 1e-10 * scale).then_some(x)
}

/// Affine weights of the minimum-norm point of the affine hull of `w[set]`.
fn affine_min_norm(w: &[Vector6<f64>], set: &[usize]) -> Option<Vec<f64>> {
    let k = set.len();
    let mut m = DMatrix::<f64>::zeros(k + 1, k + 1);
    for a in 0..k {
        for b in 0..k {
            m[(a, b)] = w[set[a]].dot(&w[set[b]]);
        }
        m[(a, k)] = 1.0;
        m[(k, a)] = 1.0;
    }
    let mut rhs = DVector::<f64>::zeros(k + 1);
    rhs[k] = 1.0;
    let sol = m.lu().solve(&rhs)?;
    let alpha: Vec<f64> = sol.iter().take(k).copied().collect();
    alpha.iter().all(|a| a.is_finite()).then_some(alpha)
}
