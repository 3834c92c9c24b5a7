//! Fast ε: the signed distance from the origin to the wrench-space boundary without building
//! the whole hull (issue #6).
//!
//! Everything here works through the support mapping of the primitive wrenches,
//! `s(u) = argmax_i u·w_i`, one O(n) scan per query; `support_queries` counts them.
//!
//! # Algorithm
//!
//! 1. **Checks.** No wrenches, or a non-finite one, gives a "not force closure" result with a
//!    reason. All lengths are scaled by `scale = max_i |w_i|`.
//! 2. **GJK (origin outside?).** The distance from the origin to conv{w_i} is found by GJK with
//!    Wolfe's minimum-norm-point sub-algorithm (the "recursive barycentric projection"): the
//!    *corral* is an affinely independent simplex (≤ 7 points) with positive barycentric weights;
//!    each major step adds `s(−x)` for the current nearest point `x`, each minor step projects the
//!    origin onto the corral's affine hull (modified Gram–Schmidt QR of the edge vectors, done
//!    twice) and, if that projection leaves the simplex, walks back to the simplex boundary and
//!    drops the vertices whose weight reached zero. It stops on the duality gap
//!    `|x|² − x·s(−x) ≤ |x|·max(1e-12·|x|, 1e-14·scale)`, which bounds the distance error by the
//!    right-hand side over `|x|`. When the support point along `−x` is already in the corral
//!    but the gap is open, `x` (whose rounding error is ~1e-16·scale in every direction, large
//!    against a small `|x|`) is distrusted and the query is repeated along the corral's
//!    recomputed normal (below); only if that too returns a corral point does GJK stop (no
//!    progress is possible in floating point). On 1e-6-thin sets with the origin ~1e-7 away
//!    the plain rule used to stop on the wrong face, up to 30 % off (found by
//!    tests/fast_vs_hull.rs). If `|x| > 1e-13·scale` the origin may be outside: the worst
//!    direction `u` is the better (smaller support value) of `−x/|x|` and the corral's normal
//!    direction recomputed in the orthogonal complement of its edges, and the signed distance
//!    is reported as `h(u)`, which is certified: `−h(u) ≤ dist ≤ |x|`. Only `h(u) < 0` (a
//!    separating direction) proves the origin outside; otherwise GJK's small `x` was rounding
//!    of a corral that holds the origin, and steps 3–4 decide.
//! 3. **Rank.** Otherwise the origin is in the hull (or within 1e-13·scale of it). A pivoted
//!    Gram–Schmidt of the wrenches about their farthest-from-the-mean point gives the dimension
//!    of their affine span: a new direction counts when its residual exceeds
//!    [`RANK_TOLERANCE`] × the spread (largest distance from the mean). A flat set (< 6
//!    dimensions) has signed distance 0 and, as worst direction, a unit normal of the span.
//!    (The rank is taken right after GJK, so an outside answer for a flat set names the flat
//!    first too, as the hull's does.)
//! 4. **EPA (origin inside).** Starting from the 7 pivots of step 3 (the simplex of wrenches
//!    that spans the most; it need not hold the origin, as a facet with a negative offset is
//!    simply the first to be pushed out), the inner polytope is grown toward its closest
//!    facet: take the facet with the smallest offset `d`, query `h = n·s(n)` along its outward
//!    normal `n`; if `h − d ≤ max(1e-12·|d|, 1e-13·scale)` the
//!    facet lies on the hull and the answer is `h` with worst direction `n`. Otherwise the support
//!    point is added: the facets visible from it (`n·p − d` above the same tolerance, so
//!    coplanar points are *not* visible) are found by a breadth-first walk from the closest
//!    facet, and new facets join the point to the horizon ridges (5-vertex ridges between a
//!    visible and a hidden facet). Facets are 6-vertex simplices with neighbour links; normals
//!    are oriented away from the starting simplex's centroid, which stays inside.
//!
//!    A new facet's plane is not rebuilt from its six vertices. The ridge it stands on is shared
//!    by a visible facet f and a hidden facet g, and the planes through that ridge are exactly
//!    the combinations of theirs, so the new normal is `b·n_g − a·n_f` normalised, with
//!    `b = n_f·p − d_f > 0` and `a = n_g·p − d_g ≤ ~0` (a positive combination of two outward
//!    normals: no cancellation), some 150 flops against some 1 000 for a plane computed from the
//!    vertices (`hull::rotated_plane`, which the full hull's Quickhull uses too). It is kept
//!    only when all six vertices lie within `1e-15·scale` of it (as close as a plane computed
//!    from the vertices gets them) and it faces away from the centroid;
//!    otherwise (under 0.1 % of the facets on the tests' sets) the plane is computed from the
//!    vertices: a modified Gram–Schmidt of the five edges (done twice) completed by the
//!    coordinate axis with the largest residual, picked from the rows of the edge basis
//!    (`complement`). New facets are linked to each other across their shared 4-vertex
//!    sub-ridges through a hash table (facet vertices are kept ascending, so the keys come out
//!    sorted); a sub-ridge met once or more than twice means the horizon did not close.
//!
//! Without a retry (step 5), the result is certified: the inner polytope lies inside the hull
//! and contains the origin, so its smallest facet offset `d` is a lower bound of ε, and
//! `h = max_i n·w_i ≥ ε` is an upper bound; the stop rule makes them agree to the tolerance.
//! The reported value is `h`, so `h(worst_wrench) = signed_distance` exactly. Only facets
//! toward the closest part of the hull are ever built, and each EPA step adds a wrench not yet
//! in the polytope, so EPA takes at most `n` steps.
//! 5. **Joggled retries.** EPA gives up on numerical trouble: a horizon that does not close, or
//!    a closest facet whose support point is already a vertex of the polytope (the polytope has
//!    folded). Both come from exact coplanarities, which grasp wrench sets are full of (a plane
//!    contact's corners share their force directions): rounding splits a point lying on a
//!    ridge's flat between a facet that sees it and one that does not. EPA is then run again on
//!    a copy of the wrenches in general position, joggled by a deterministic uniform
//!    perturbation of [`EPA_JOGGLE`]·scale (then ×10, [`EPA_JOGGLE_RETRIES`] tries; not after
//!    the facet budget, which a copy would exhaust too). Its answer is measured on the original
//!    wrenches: of the copy's worst direction and the normal of the plane through the original
//!    wrenches of the copy's closest facet, the one with the smaller support value `h`. It is a
//!    support value, so an upper bound of ε, but only the copy is certified from below: the
//!    original set's ε lies within √6·joggle·scale (plus EPA's tolerance) below `h`, about
//!    2.4e-10·scale after the first joggle, not EPA's 1e-12. So an answer that exceeds the
//!    force-closure tolerance by no more than twice that bound (`joggle_margin`, which covers
//!    the remeasurement too) is reported as not certainly force closure.
//!    [`BoundaryDistance::joggle`] says which joggle was used. Only if every retry fails are the
//!    first run's bounds returned, with the reason.
//!    Measured (when [`RANK_TOLERANCE`] was still 1e-9, so sets between 1e-10 and 1e-9 thin
//!    were called flat before EPA; not measured again since) on every set met by
//!    `grasp-opt compare` on the four shipped objects (three hands, 8 seeds, both methods) and
//!    by both methods from every shipped start: EPA gave up
//!    on 108 sets, the first joggle settled 107 and the second the other one. Against the full
//!    hull's ε: 90 agree within 1e-12 (relative), one is 9.7e-11 above, and 17 are 1.8e-9 to
//!    3.3e-7 *below*, where the hull is the one that is off (a support value is never below ε).
//!
//! Everything lives on the stack or in one [`FastWorkspace`], which may be reused across calls
//! ([`boundary_distance_with`]; [`boundary_distance`] keeps one per thread); the types are
//! `Send`, so many calls run in parallel.

use std::cell::RefCell;
use std::cmp::Ordering;
use std::collections::BinaryHeap;

use nalgebra::Vector6;

use super::hull::{rotated_plane, PLANE_TOLERANCE};
use super::FORCE_CLOSURE_TOLERANCE;

type V6 = Vector6<f64>;

/// A new affine direction counts toward the rank when its Gram–Schmidt residual exceeds this
/// fraction of the spread (the largest distance of a wrench from the wrenches' mean): the
/// fraction of the full hull's [`super::HullOptions::rank_tol`], so the two methods call the
/// same sets flat (with 1e-9, six cube contacts with ε 8.16e-9 were flat here and not there).
pub const RANK_TOLERANCE: f64 = 1e-10;

/// EPA stops when the support value along the closest facet's normal exceeds the facet's offset
/// by no more than this fraction of the offset (or [`ABSOLUTE_TOLERANCE`] × scale).
pub const EPA_RELATIVE_TOLERANCE: f64 = 1e-12;

/// Absolute floor of the tolerances, as a fraction of the largest wrench norm.
pub const ABSOLUTE_TOLERANCE: f64 = 1e-13;

/// When EPA gives up, it is run again on a copy of the wrenches joggled by a uniform perturbation
/// of up to this × scale in each coordinate (then ×10, [`EPA_JOGGLE_RETRIES`] times in all).
pub const EPA_JOGGLE: f64 = 1e-10;
/// Most joggled EPA retries.
pub const EPA_JOGGLE_RETRIES: u32 = 3;

/// GJK's nearest point counts as the origin when its norm is at most this × scale.
const ZERO_TOLERANCE: f64 = 1e-13;
/// GJK duality-gap tolerance, relative to |x|.
const GJK_RELATIVE_GAP: f64 = 1e-12;
/// GJK duality-gap floor, relative to scale.
const GJK_ABSOLUTE_GAP: f64 = 1e-14;
/// [`boundary_distance`]'s per-thread workspace is dropped after a call that needed more facets
/// than this (about 7 MB of facets), so one huge set does not pin its memory.
pub const RETAINED_FACETS: usize = 1 << 16;
/// Most facets the EPA polytope may create before it gives up (memory bound).
const MAX_FACETS: usize = 2_000_000;

/// The signed distance from the origin to the boundary of conv{w_i}, and where it is attained.
#[derive(Debug, Clone, PartialEq)]
pub struct BoundaryDistance {
    /// ε (> 0) when the origin is inside the hull; minus the Euclidean distance from the origin to
    /// the hull when it is outside; 0 on the boundary and for a flat set containing the origin.
    /// It is the support value h(worst_wrench) (clamped to ≥ 0 when the origin was found inside,
    /// ≤ 0 when outside), hence never below the true minimum of h.
    pub signed_distance: f64,
    /// The unit u minimising h(u) = max_i u·w_i: the closest facet's outward normal when the
    /// origin is inside, −p/|p| (p the hull's nearest point) when outside. The wrench hardest to
    /// resist is −u.
    pub worst_wrench: V6,
    /// `signed_distance > FORCE_CLOSURE_TOLERANCE`.
    pub force_closure: bool,
    /// Number of support-mapping evaluations (each one O(n) scan of the wrenches).
    pub support_queries: usize,
    /// Why there is no force closure, or what numerical trouble was met; `None` for an ordinary
    /// force-closure result.
    pub reason: Option<String>,
    /// The joggle (× scale) of the copy whose EPA gave this result, when EPA gave up on the
    /// wrenches themselves (module doc, step 5); 0 almost always. The result is then still a
    /// support value of the original wrenches along `worst_wrench`.
    pub joggle: f64,
}

/// Reusable buffers for [`boundary_distance_with`]. Reusing one per thread avoids the few
/// allocations a call makes.
#[derive(Debug, Default, Clone)]
pub struct FastWorkspace {
    residuals: Vec<V6>,
    in_polytope: Vec<bool>,
    vertices: Vec<V6>,
    vertex_ids: Vec<usize>,
    facets: Vec<Facet>,
    heap: BinaryHeap<HeapItem>,
    visit_mark: Vec<u32>,
    queue: Vec<u32>,
    visible: Vec<u32>,
    horizon: Vec<(u32, u8, u32)>,
    subridges: Vec<([u32; 4], u32, u8)>,
    subridge_table: Vec<u32>,
}

/// The most support queries one call makes for `n` wrenches: at most two per GJK major iteration
/// (the second along the corral's recomputed normal), two for the outside answer, and per EPA
/// run one per step (each adds a wrench not yet in the polytope) plus one, for the first run and
/// each joggled retry, and two to measure a retry's answer on the original wrenches.
pub fn max_support_queries(n: usize) -> usize {
    let retries = EPA_JOGGLE_RETRIES as usize;
    2 * (64 + 8 * n) + 2 + (n + 2) * (1 + retries) + 2
}

/// Computes the signed boundary distance (see the module doc). Never panics, never loops
/// forever and never returns NaN; an empty input gives "not force closure" with reason
/// "no wrenches".
///
/// The buffers are a per-thread [`FastWorkspace`], kept between calls unless a call grew it past
/// [`RETAINED_FACETS`] facets.
pub fn boundary_distance(wrenches: &[V6]) -> BoundaryDistance {
    thread_local! {
        static WORKSPACE: RefCell<FastWorkspace> = RefCell::default();
    }
    WORKSPACE.with(|cell| match cell.try_borrow_mut() {
        Ok(mut ws) => {
            let b = boundary_distance_with(wrenches, &mut ws);
            if ws.facets.capacity() > RETAINED_FACETS {
                *ws = FastWorkspace::default();
            }
            b
        }
        Err(_) => boundary_distance_with(wrenches, &mut FastWorkspace::default()),
    })
}

/// [`boundary_distance`] with caller-owned buffers.
pub fn boundary_distance_with(wrenches: &[V6], ws: &mut FastWorkspace) -> BoundaryDistance {
    let e0 = V6::x();
    if wrenches.is_empty() {
        return result(0.0, e0, 0, Some("no wrenches".to_string()));
    }
    if wrenches.iter().any(|w| w.iter().any(|c| !c.is_finite())) {
        return result(0.0, e0, 0, Some("a wrench has a non-finite component".to_string()));
    }
    let scale = wrenches.iter().map(|w| w.norm()).fold(0.0, f64::max);
    if scale == 0.0 {
        return result(0.0, e0, 0, Some("all wrenches are zero".to_string()));
    }
    let mut sup = Support { w: wrenches, queries: 0 };

    // GJK: distance from the origin to the hull.
    let gjk = gjk(&mut sup, scale);
    let dist = gjk.x.norm();
    // Rank of the affine span: a flat set says so whether the origin is on it or off it.
    let basis = affine_basis(wrenches, scale, &mut ws.residuals);
    if !gjk.inside {
        // Report the support value along the worst direction (a certified lower bound of the
        // distance, −h(u) ≤ dist ≤ |x|), so that h(worst_wrench) = signed_distance.
        // Of the corral's recomputed normal direction and −x/|x|, the one with the smaller
        // support value (both are valid bounds; the recomputed one is nearly always better).
        let mut worst = nearest_direction(&sup.w_at(&gjk.idx[..gjk.k]), &gjk.x);
        let (_, mut h) = sup.query(&worst);
        let plain = -gjk.x / dist;
        let (_, h_plain) = sup.query(&plain);
        if h_plain < h {
            (worst, h) = (plain, h_plain);
        }
        // Only a separating direction (h(u) < 0) proves the origin outside. On thin sets GJK can
        // stop on rounding with a full 7-point corral whose computed combination x is not quite
        // the origin although the origin is inside; then h(u) ≥ 0 and EPA decides below.
        if h < 0.0 {
            let mut reason = super::outside_reason(-h);
            if gjk.stalled {
                reason.push_str("; GJK reached its iteration limit");
            }
            // A flat set says so first, as the hull's reason does ([`super::is_flat`]).
            if basis.rank < 6 {
                reason = format!("{}; {reason}", super::flat_reason(basis.rank));
            }
            return result(h, worst, sup.queries, Some(reason));
        }
    }

    if basis.rank < 6 {
        let normal = complement(&basis.q[..basis.rank]);
        let reason = format!("{} (origin on the flat hull)", super::flat_reason(basis.rank));
        return result(0.0, normal, sup.queries, Some(reason));
    }

    // EPA from the pivots: the simplex that spans the most.
    let start = basis.pivots;
    let first = match epa(&mut sup, scale, &start, ws) {
        Ok((answer, _)) => return answer,
        Err(EpaStop::Budget(gave_up)) => return gave_up,
        Err(EpaStop::Numerical(gave_up)) => gave_up,
    };
    // Grasp wrench sets are full of exact coplanarities (a plane contact's corners share their
    // force directions). Rounding can then split a point lying on a ridge's flat between a facet
    // that sees it and one that does not, and the polytope folds. A joggled copy is in general
    // position; its answer is measured on the original wrenches.
    for attempt in 1..=EPA_JOGGLE_RETRIES {
        let joggle = EPA_JOGGLE * 10f64.powi(attempt as i32 - 1);
        let joggled = super::hull::joggled(wrenches, joggle * scale, attempt);
        let mut joggled_support = Support { w: &joggled, queries: 0 };
        let retry = epa(&mut joggled_support, scale, &start, ws);
        sup.queries += joggled_support.queries;
        match retry {
            Ok((answer, facet)) => {
                let remeasured = remeasure(&mut sup, &answer.worst_wrench, &facet, &start);
                let mut answer = BoundaryDistance { joggle, ..remeasured };
                let margin = super::joggle_margin(joggle, scale);
                if let Some(why) = super::uncertain_closure(answer.signed_distance, margin) {
                    answer.force_closure = false;
                    answer.reason = Some(why);
                }
                return answer;
            }
            Err(EpaStop::Budget(_)) => break,
            Err(EpaStop::Numerical(_)) => {}
        }
    }
    BoundaryDistance { support_queries: sup.queries, ..first }
}

/// A joggled copy's EPA answer measured on the original wrenches: of the copy's worst direction
/// `u` and the normal of the plane through the original wrenches of the copy's closest facet,
/// the one with the smaller support value. Both are upper bounds of ε; the second is exact
/// when those wrenches span a facet of the hull, as they do unless the facet is a sliver.
fn remeasure(
    sup: &mut Support<'_>,
    u: &V6,
    facet: &[usize; 6],
    start: &[usize; 7],
) -> BoundaryDistance {
    let interior = start.iter().map(|&i| sup.w[i]).sum::<V6>() / 7.0;
    let (plane, _) = facet_plane(sup.w, &facet.map(|i| i as u32), &interior);
    let (_, h_joggled) = sup.query(u);
    let (_, h_plane) = sup.query(&plane);
    let (worst, h) = if h_plane < h_joggled { (plane, h_plane) } else { (*u, h_joggled) };
    finish(h, worst, sup.queries, None)
}

fn result(signed: f64, worst: V6, queries: usize, reason: Option<String>) -> BoundaryDistance {
    BoundaryDistance {
        signed_distance: signed,
        worst_wrench: worst,
        force_closure: signed > FORCE_CLOSURE_TOLERANCE,
        support_queries: queries,
        reason,
        joggle: 0.0,
    }
}

/// The support mapping with a query counter.
struct Support<'a> {
    w: &'a [V6],
    queries: usize,
}

impl Support<'_> {
    /// The wrenches at the given indices (at most 7).
    fn w_at(&self, idx: &[usize]) -> ([V6; 7], usize) {
        let mut out = [V6::zeros(); 7];
        for (o, &i) in out.iter_mut().zip(idx) {
            *o = self.w[i];
        }
        (out, idx.len())
    }

    /// Index of a wrench maximising u·w (the first one on ties) and the maximum.
    fn query(&mut self, u: &V6) -> (usize, f64) {
        self.queries += 1;
        let mut best = 0;
        let mut best_v = f64::NEG_INFINITY;
        for (i, w) in self.w.iter().enumerate() {
            let v = u.dot(w);
            if v > best_v {
                best_v = v;
                best = i;
            }
        }
        (best, best_v)
    }
}

// ---------------------------------------------------------------------------------------------
// GJK with Wolfe's minimum-norm-point sub-algorithm
// ---------------------------------------------------------------------------------------------

struct GjkResult {
    x: V6,
    idx: [usize; 7],
    k: usize,
    inside: bool,
    stalled: bool,
}

/// Barycentric weights of the point of the corral's affine hull nearest the origin, or `None`
/// when the corral is (numerically) affinely dependent.
fn affine_minimizer(pts: &[V6], alpha: &mut [f64; 7], dep_tol: f64) -> Option<()> {
    let k = pts.len();
    let s0 = pts[0];
    if k == 1 {
        alpha[0] = 1.0;
        return Some(());
    }
    let m = k - 1;
    let mut q = [V6::zeros(); 6];
    let mut r = [[0.0f64; 6]; 6];
    for j in 0..m {
        let mut v = pts[j + 1] - s0;
        for _pass in 0..2 {
            for i in 0..j {
                let c = q[i].dot(&v);
                r[i][j] += c;
                v -= q[i] * c;
            }
        }
        let nv = v.norm();
        if nv <= dep_tol {
            return None;
        }
        r[j][j] = nv;
        q[j] = v / nv;
    }
    // Solve R a = −Qᵀ s0, then refine twice on the residual Qᵀ x (x = s0 + Σ a_j (s_j − s0)), so
    // that x is orthogonal to the corral's edges to working precision even when R is
    // ill-conditioned (thin corrals).
    let mut a = [0.0f64; 6];
    let mut rhs = [0.0f64; 6];
    for i in 0..m {
        rhs[i] = -q[i].dot(&s0);
    }
    for pass in 0..3 {
        let mut da = [0.0f64; 6];
        for i in (0..m).rev() {
            let mut acc = rhs[i];
            for j in i + 1..m {
                acc -= r[i][j] * da[j];
            }
            da[i] = acc / r[i][i];
        }
        for i in 0..m {
            a[i] += da[i];
        }
        if pass == 2 {
            break;
        }
        let mut x = s0;
        for j in 0..m {
            x += (pts[j + 1] - s0) * a[j];
        }
        for i in 0..m {
            rhs[i] = -q[i].dot(&x);
        }
    }
    let mut sum = 0.0;
    for j in 0..m {
        alpha[j + 1] = a[j];
        sum += a[j];
    }
    alpha[0] = 1.0 - sum;
    Some(())
}

fn gjk(sup: &mut Support<'_>, scale: f64) -> GjkResult {
    let w = sup.w;
    let n = w.len();
    // Start from the wrench of smallest norm.
    let mut start = 0;
    for i in 1..n {
        if w[i].norm_squared() < w[start].norm_squared() {
            start = i;
        }
    }
    let mut idx = [0usize; 7];
    let mut pts = [V6::zeros(); 7];
    let mut lam = [0.0f64; 7];
    let mut alpha = [0.0f64; 7];
    idx[0] = start;
    pts[0] = w[start];
    lam[0] = 1.0;
    let mut k = 1;
    let mut x = pts[0];
    let zero2 = (ZERO_TOLERANCE * scale).powi(2);
    let dep_tol = 1e-14 * scale;
    let max_major = 64 + 8 * n;
    let mut converged = false;
    for _ in 0..max_major {
        let xx = x.norm_squared();
        if xx <= zero2 {
            converged = true;
            break;
        }
        let (mut ip, _) = sup.query(&-x);
        let mut p = w[ip];
        let mut gap = xx - x.dot(&p);
        let xn = xx.sqrt();
        let gap_tol = xn * (GJK_RELATIVE_GAP * xn).max(GJK_ABSOLUTE_GAP * scale);
        if gap > gap_tol && k < 7 && idx[..k].contains(&ip) {
            // x = Σ λ_j s_j carries a rounding error of ~1e-16·scale in every direction, which
            // for a small |x| on a thin set can make the support along −x a point of the corral
            // although the gap is not closed. Query again along the corral's accurately
            // computed normal direction (see `nearest_direction`).
            let u = nearest_direction(&(pts, k), &x);
            let (ip2, h2) = sup.query(&u);
            ip = ip2;
            p = w[ip2];
            gap = xn * (xn + h2);
        }
        if gap <= gap_tol {
            converged = true;
            break;
        }
        if k == 7 || idx[..k].contains(&ip) {
            // The support point is already in the corral: x is its minimiser to rounding.
            converged = true;
            break;
        }
        idx[k] = ip;
        pts[k] = p;
        lam[k] = 0.0;
        k += 1;
        // Minor cycles: at most one per corral vertex.
        let mut ok = true;
        for _ in 0..8 {
            if affine_minimizer(&pts[..k], &mut alpha, dep_tol).is_none() {
                ok = false;
                break;
            }
            if alpha[..k].iter().all(|&a| a > 0.0) {
                lam[..k].copy_from_slice(&alpha[..k]);
                break;
            }
            let mut theta = 1.0f64;
            let mut jmin = usize::MAX;
            for j in 0..k {
                if alpha[j] <= 0.0 {
                    let denom = lam[j] - alpha[j];
                    let t = if denom > 0.0 { lam[j] / denom } else { 0.0 };
                    if t < theta {
                        theta = t;
                        jmin = j;
                    }
                }
            }
            for j in 0..k {
                lam[j] = theta * alpha[j] + (1.0 - theta) * lam[j];
            }
            if jmin < k {
                lam[jmin] = 0.0;
            }
            // Drop vertices with non-positive weight.
            let mut kk = 0;
            for j in 0..k {
                if lam[j] > 0.0 {
                    idx[kk] = idx[j];
                    pts[kk] = pts[j];
                    lam[kk] = lam[j];
                    kk += 1;
                }
            }
            if kk == 0 {
                // Cannot happen (weights sum to one); keep the best vertex.
                kk = 1;
                lam[0] = 1.0;
            }
            k = kk;
        }
        if !ok {
            // The new point is in the corral's affine hull (to rounding): no progress possible.
            k -= 1;
            converged = true;
            break;
        }
        let sum: f64 = lam[..k].iter().sum();
        let mut nx = V6::zeros();
        for j in 0..k {
            lam[j] /= sum;
            nx += pts[j] * lam[j];
        }
        if nx.norm_squared() >= xx {
            // No decrease (rounding): keep the better point and stop.
            if nx.norm_squared() <= xx * (1.0 + 1e-12) {
                x = nx;
            }
            converged = true;
            break;
        }
        x = nx;
    }
    let inside = x.norm_squared() <= zero2 || k == 7;
    GjkResult { x, idx, k, inside, stalled: !converged }
}

/// The outward direction −x/|x| at the corral's nearest point, recomputed in the orthogonal
/// complement of the corral's edges: x = Σ_c c (c·s0) over an orthonormal basis {c} of that
/// complement. Rounding then only moves x within the complement, which changes h(−x/|x|) to
/// second order, whereas x = Σ λ_j s_j carries an absolute error ~1e-16·scale in every
/// direction (first order in h when the distance is tiny). Falls back to `x` itself.
fn nearest_direction(corral: &([V6; 7], usize), x: &V6) -> V6 {
    let (pts, k) = (&corral.0, corral.1);
    let fallback = -x / x.norm();
    if k == 0 {
        return fallback;
    }
    let s0 = pts[0];
    let mut q = [V6::zeros(); 6];
    let mut m = 0;
    for pj in &pts[1..k] {
        let mut e = pj - s0;
        orthogonalise(&mut e, &q[..m]);
        let ne = e.norm();
        if ne > 0.0 {
            q[m] = e / ne;
            m += 1;
        }
    }
    // Extend q by the complement directions (see `complement`).
    let mut basis = q;
    let mut y = V6::zeros();
    for c in m..6 {
        let cv = complement(&basis[..c]);
        basis[c] = cv;
        y += cv * cv.dot(&s0);
    }
    let ny = y.norm();
    if ny > 0.0 && y.dot(x) > 0.0 {
        -y / ny
    } else {
        fallback
    }
}

// ---------------------------------------------------------------------------------------------
// Rank check
// ---------------------------------------------------------------------------------------------

struct AffineBasis {
    rank: usize,
    pivots: [usize; 7],
    q: [V6; 6],
}

fn orthogonalise(v: &mut V6, q: &[V6]) {
    for _pass in 0..2 {
        for qi in q {
            let c = qi.dot(v);
            *v -= qi * c;
        }
    }
}

/// Pivoted Gram–Schmidt of the wrenches about the one farthest from their mean.
fn affine_basis(w: &[V6], scale: f64, res: &mut Vec<V6>) -> AffineBasis {
    let n = w.len();
    let mut mean = V6::zeros();
    for wi in w {
        mean += wi;
    }
    mean /= n as f64;
    let mut b0 = 0;
    let mut spread = -1.0;
    for (i, wi) in w.iter().enumerate() {
        let d = (wi - mean).norm();
        if d > spread {
            spread = d;
            b0 = i;
        }
    }
    let mut basis = AffineBasis { rank: 0, pivots: [b0; 7], q: [V6::zeros(); 6] };
    if spread <= 1e-15 * scale {
        return basis;
    }
    res.clear();
    res.extend(w.iter().map(|wi| wi - w[b0]));
    let tol = RANK_TOLERANCE * spread;
    for k in 0..6 {
        let mut best = 0;
        let mut best_n = -1.0;
        for (i, r) in res.iter().enumerate() {
            let nr = r.norm_squared();
            if nr > best_n {
                best_n = nr;
                best = i;
            }
        }
        let mut v = w[best] - w[b0];
        orthogonalise(&mut v, &basis.q[..k]);
        let nv = v.norm();
        if nv <= tol {
            break;
        }
        let qk = v / nv;
        basis.q[k] = qk;
        basis.pivots[k + 1] = best;
        basis.rank = k + 1;
        for r in res.iter_mut() {
            let c = qk.dot(r);
            *r -= qk * c;
        }
    }
    basis
}

/// A unit vector orthogonal to the orthonormal vectors `q` (fewer than 6): the coordinate axis
/// e_a with the largest residual, orthogonalised against `q` (twice). The residual's squared norm
/// is 1 − Σ_j q_j[a]², so the axis is picked from the rows of Q without orthogonalising all six.
fn complement(q: &[V6]) -> V6 {
    let mut best = 0;
    let mut best_r = f64::NEG_INFINITY;
    for a in 0..6 {
        let r = 1.0 - q.iter().map(|qj| qj[a] * qj[a]).sum::<f64>();
        if r > best_r {
            best_r = r;
            best = a;
        }
    }
    let mut e = V6::zeros();
    e[best] = 1.0;
    orthogonalise(&mut e, q);
    e / e.norm()
}

// ---------------------------------------------------------------------------------------------
// EPA
// ---------------------------------------------------------------------------------------------

#[derive(Debug, Clone)]
struct Facet {
    /// Vertex indices into the polytope's vertex list, ascending (a new facet keeps its ridge's
    /// order and ends with the new vertex), so the sub-ridge keys need no sorting.
    v: [u32; 6],
    /// `nb[s]` is the facet across the ridge opposite `v[s]`.
    nb: [u32; 6],
    /// Outward unit normal.
    n: V6,
    /// Offset: n·x = d on the facet.
    d: f64,
    alive: bool,
}

#[derive(Debug, Clone, Copy)]
struct HeapItem(f64, u32);

impl PartialEq for HeapItem {
    fn eq(&self, o: &Self) -> bool {
        self.cmp(o) == Ordering::Equal
    }
}
impl Eq for HeapItem {}
impl PartialOrd for HeapItem {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for HeapItem {
    /// Reversed, so the max-heap pops the smallest offset.
    fn cmp(&self, o: &Self) -> Ordering {
        o.0.total_cmp(&self.0).then(o.1.cmp(&self.1))
    }
}

/// Hyperplane through six vertices, normal oriented away from `interior`.
fn facet_plane(verts: &[V6], v: &[u32; 6], interior: &V6) -> (V6, f64) {
    let p0 = verts[v[0] as usize];
    let mut q = [V6::zeros(); 5];
    for j in 0..5 {
        let mut e = verts[v[j + 1] as usize] - p0;
        orthogonalise(&mut e, &q[..j]);
        let ne = e.norm();
        q[j] = if ne > 0.0 { e / ne } else { V6::zeros() };
    }
    let mut n = complement(&q);
    if n.dot(&(interior - p0)) > 0.0 {
        n = -n;
    }
    let d = v.iter().map(|&i| n.dot(&verts[i as usize])).sum::<f64>() / 6.0;
    (n, d)
}

fn epa_tol(d: f64, scale: f64) -> f64 {
    (EPA_RELATIVE_TOLERANCE * d.abs()).max(ABSOLUTE_TOLERANCE * scale)
}

/// Why EPA stopped without an answer: the bounds reached, with the reason.
enum EpaStop {
    /// Rounding (a horizon that does not close, a folded polytope): a joggled copy may succeed.
    Numerical(BoundaryDistance),
    /// The facet budget: a joggled copy would need as many facets.
    Budget(BoundaryDistance),
}

/// Step 4 of the module doc. On success, the answer and the wrenches (indices) of the facet it
/// stopped on.
fn epa(
    sup: &mut Support<'_>,
    scale: f64,
    start: &[usize; 7],
    ws: &mut FastWorkspace,
) -> Result<(BoundaryDistance, [usize; 6]), EpaStop> {
    let w = sup.w;
    let n = w.len();
    ws.in_polytope.clear();
    ws.in_polytope.resize(n, false);
    ws.vertices.clear();
    ws.vertex_ids.clear();
    ws.facets.clear();
    ws.heap.clear();
    ws.visit_mark.clear();
    for &i in start {
        ws.in_polytope[i] = true;
        ws.vertices.push(w[i]);
        ws.vertex_ids.push(i);
    }
    let interior = ws.vertices.iter().sum::<V6>() / 7.0;
    for skip in 0..7u32 {
        let mut v = [0u32; 6];
        let mut nb = [0u32; 6];
        let mut c = 0;
        for i in 0..7u32 {
            if i != skip {
                v[c] = i;
                nb[c] = i; // facet i is the one without vertex i
                c += 1;
            }
        }
        let (nrm, d) = facet_plane(&ws.vertices, &v, &interior);
        ws.facets.push(Facet { v, nb, n: nrm, d, alive: true });
        ws.heap.push(HeapItem(d, skip));
    }
    ws.visit_mark.resize(7, 0);

    let mut stamp = 0u32;
    // Each expansion adds a wrench not yet in the polytope, so n steps suffice.
    for _ in 0..=n {
        let f0 = loop {
            match ws.heap.pop() {
                Some(HeapItem(_, id)) if ws.facets[id as usize].alive => break Some(id),
                Some(_) => continue,
                None => break None,
            }
        };
        let Some(f0) = f0 else {
            let why = Some("EPA lost all its facets".into());
            return Err(EpaStop::Numerical(result(0.0, V6::x(), sup.queries, why)));
        };
        let nrm = ws.facets[f0 as usize].n;
        let d = ws.facets[f0 as usize].d;
        let (ip, h) = sup.query(&nrm);
        let tol = epa_tol(d, scale);
        if h - d <= tol {
            let facet = ws.facets[f0 as usize].v.map(|k| ws.vertex_ids[k as usize]);
            return Ok((finish(h, nrm, sup.queries, None), facet));
        }
        if ws.in_polytope[ip] {
            let why = format!(
                "EPA: support point already in the polytope (ε between {d:.6e} and {h:.6e})"
            );
            return Err(EpaStop::Numerical(finish(h, nrm, sup.queries, Some(why))));
        }
        if ws.facets.len() > MAX_FACETS {
            let why = format!("EPA: facet limit reached (ε between {d:.6e} and {h:.6e})");
            return Err(EpaStop::Budget(finish(h, nrm, sup.queries, Some(why))));
        }
        let p = w[ip];
        ws.in_polytope[ip] = true;
        let pi = ws.vertices.len() as u32;
        ws.vertices.push(p);
        ws.vertex_ids.push(ip);

        // Visible facets: breadth-first from the closest one.
        stamp = stamp.wrapping_add(2);
        if stamp < 2 {
            ws.visit_mark.iter_mut().for_each(|m| *m = 0);
            stamp = 2;
        }
        let visible_mark = stamp;
        let hidden_mark = stamp + 1;
        ws.queue.clear();
        ws.visible.clear();
        ws.horizon.clear();
        ws.queue.push(f0);
        ws.visit_mark[f0 as usize] = visible_mark;
        let mut qi = 0;
        while qi < ws.queue.len() {
            let f = ws.queue[qi];
            qi += 1;
            ws.visible.push(f);
            for s in 0..6u8 {
                let g = ws.facets[f as usize].nb[s as usize];
                let gm = ws.visit_mark[g as usize];
                if gm == visible_mark {
                    continue;
                }
                if gm != hidden_mark {
                    let fg = &ws.facets[g as usize];
                    if fg.n.dot(&p) - fg.d > epa_tol(fg.d, scale) {
                        ws.visit_mark[g as usize] = visible_mark;
                        ws.queue.push(g);
                        continue;
                    }
                    ws.visit_mark[g as usize] = hidden_mark;
                }
                ws.horizon.push((f, s, g));
            }
        }

        // New facets on the horizon ridges.
        ws.subridges.clear();
        let first_new = ws.facets.len() as u32;
        let plane_tol = PLANE_TOLERANCE * scale;
        for hk in 0..ws.horizon.len() {
            let (f, s, g) = ws.horizon[hk];
            let nf = ws.facets.len() as u32;
            // The ridge's vertices (in order) then the new one, which has the largest index.
            let old = ws.facets[f as usize].v;
            let s = s as usize;
            let v: [u32; 6] = std::array::from_fn(|j| match j {
                5 => pi,
                _ if j < s => old[j],
                _ => old[j + 1],
            });
            let nb: [u32; 6] = std::array::from_fn(|j| if j == 5 { g } else { u32::MAX });
            let (fv, fg) = (&ws.facets[f as usize], &ws.facets[g as usize]);
            let corners = v.map(|k| &ws.vertices[k as usize]);
            let (fn_, fd) =
                rotated_plane((&fv.n, fv.d), (&fg.n, fg.d), &p, corners, &interior, plane_tol)
                    .unwrap_or_else(|| facet_plane(&ws.vertices, &v, &interior));
            // Re-link g to the new facet.
            if let Some(t) = ws.facets[g as usize].nb.iter().position(|&x| x == f) {
                ws.facets[g as usize].nb[t] = nf;
            }
            // The sub-ridge opposite v[t] and the new vertex: the ridge less v[t], still sorted.
            for t in 0..5u8 {
                let key: [u32; 4] =
                    std::array::from_fn(|j| if j < t as usize { v[j] } else { v[j + 1] });
                ws.subridges.push((key, nf, t));
            }
            ws.facets.push(Facet { v, nb, n: fn_, d: fd, alive: true });
            ws.visit_mark.push(0);
        }
        for &f in &ws.visible {
            ws.facets[f as usize].alive = false;
        }
        // Link the new facets with each other across their sub-ridges (each exactly twice).
        let (subridges, facets) = (&ws.subridges, &mut ws.facets);
        let closed = super::pairing::pair_equal(
            subridges,
            |s| &s.0,
            &mut ws.subridge_table,
            |a, b| {
                let ((_, fa, sa), (_, fb, sb)) = (subridges[a], subridges[b]);
                facets[fa as usize].nb[sa as usize] = fb;
                facets[fb as usize].nb[sb as usize] = fa;
            },
        );
        if !closed {
            let why = format!(
                "EPA: the horizon did not close (numerical trouble); ε between {d:.6e} and {h:.6e}"
            );
            return Err(EpaStop::Numerical(finish(h, nrm, sup.queries, Some(why))));
        }
        for f in first_new..ws.facets.len() as u32 {
            ws.heap.push(HeapItem(ws.facets[f as usize].d, f));
        }
    }
    // Unreachable in exact arithmetic (each step adds a new wrench); report the best bound.
    let (best_n, best_d) = ws
        .facets
        .iter()
        .filter(|f| f.alive)
        .map(|f| (f.n, f.d))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap_or((V6::x(), 0.0));
    let (_, h) = sup.query(&best_n);
    let why = format!("EPA: step limit reached (ε between {best_d:.6e} and {h:.6e})");
    Err(EpaStop::Numerical(finish(h, best_n, sup.queries, Some(why))))
}

/// EPA's answer: the origin is in the hull, so a tiny negative support value is rounding.
fn finish(h: f64, n: V6, queries: usize, reason: Option<String>) -> BoundaryDistance {
    let signed = h.max(0.0);
    let reason = match reason {
        Some(r) => Some(r),
        None if signed <= FORCE_CLOSURE_TOLERANCE => {
            Some("origin on the hull boundary".to_string())
        }
        None => None,
    };
    result(signed, n, queries, reason)
}

/// Whether EPA gave up on numerical trouble (its answer is then only an upper bound on ε).
pub fn is_epa_failure(b: &BoundaryDistance) -> bool {
    b.reason.as_deref().is_some_and(|r| r.starts_with("EPA"))
}

/// Measures a contact set by this method: force closure, ε, signed distance and the worst wrench,
/// without building the hull (so `volume` and `facets` are reported as 0). When EPA gives up on
/// numerical trouble even on its joggled copies (none of the 108 sets that needed a joggle in
/// the measurement of the module doc), the full hull answers instead.
pub fn evaluate(set: &crate::contact_set::ContactSet) -> super::Quality {
    if set.contacts.is_empty() {
        return super::evaluate(set, &super::QualityOptions { compute_volume: false });
    }
    evaluate_wrenches(&super::primitive_wrenches(set))
}

/// [`evaluate`] on primitive wrenches: the boundary search, or the full hull (without v) when
/// EPA gives up on the joggled copies too. Its signed distance is what the tool reports, so it
/// carries the invariances (rotations, permutations, interior points) that a bare
/// [`boundary_distance`] loses when it stops with only a bracket: exactly, or within the
/// joggle's bound (module doc, step 5) when a retry answered.
pub fn evaluate_wrenches(wrenches: &[V6]) -> super::Quality {
    let b = boundary_distance(wrenches);
    if is_epa_failure(&b) {
        return super::evaluate_wrenches(
            wrenches,
            &super::QualityOptions { compute_volume: false },
        );
    }
    b.quality(wrenches.len())
}

impl BoundaryDistance {
    /// This result as a [`super::Quality`] of `wrenches` primitive wrenches, without a hull
    /// (`volume` and `facets` 0).
    pub(crate) fn quality(self, wrenches: usize) -> super::Quality {
        super::Quality {
            force_closure: self.force_closure,
            epsilon: if self.force_closure { self.signed_distance } else { 0.0 },
            volume: 0.0,
            signed_distance: self.signed_distance,
            worst_wrench: self.worst_wrench.into(),
            facets: 0,
            wrenches,
            reason: self.reason,
            joggle: self.joggle,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cross_polytope() -> Vec<V6> {
        let mut w = Vec::new();
        for i in 0..6 {
            let mut e = V6::zeros();
            e[i] = 1.0;
            w.push(e);
            w.push(-e);
        }
        w
    }

    #[test]
    fn fast_cross_polytope() {
        let r = boundary_distance(&cross_polytope());
        assert!((r.signed_distance - 1.0 / 6f64.sqrt()).abs() < 1e-12, "{r:?}");
        assert!(r.force_closure);
    }

    #[test]
    fn fast_empty_and_nan() {
        let r = boundary_distance(&[]);
        assert!(!r.force_closure);
        assert_eq!(r.reason.as_deref(), Some("no wrenches"));
        let r = boundary_distance(&[V6::repeat(f64::NAN)]);
        assert!(!r.force_closure && r.signed_distance == 0.0);
    }

    #[test]
    fn fast_outside_single_point() {
        let r = boundary_distance(&[V6::new(3.0, 4.0, 0.0, 0.0, 0.0, 0.0)]);
        assert!((r.signed_distance + 5.0).abs() < 1e-12);
        assert!((r.worst_wrench - V6::new(-0.6, -0.8, 0.0, 0.0, 0.0, 0.0)).norm() < 1e-12);
    }

    #[test]
    fn fast_is_send() {
        fn send<T: Send>() {}
        send::<BoundaryDistance>();
        send::<FastWorkspace>();
    }
}
