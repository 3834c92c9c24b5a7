//! The fast boundary distance (GJK / EPA, `quality::fast`) against the full hull
//! (`quality::evaluate_wrenches`) on 10 000+ random seeded wrench sets (issue #6).
//!
//! For every set both methods must give
//! - the same signed distance to `1e-9` relative, plus an absolute floor of `1e-12 × scale`
//!   (scale = the largest wrench norm). The floor is the hull's own resolution: it treats a point
//!   within `coplanar_tol = 1e-12` × its scale of a facet as coplanar, and the fast method stops
//!   EPA within `1e-13 × scale`; a relative bound alone would demand more than either method
//!   resolves for sets whose ε (or distance) is ~0, such as flat sets and origin-on-boundary
//!   grasps;
//! - the same force-closure verdict;
//! - the same worst-case direction: `|u_fast − u_hull| < 1e-6`, or, when several facets tie (or
//!   the set is flat, where any normal of the span is a minimiser), `h(u_fast)` equal to the
//!   signed distance within the same tolerance, i.e. `u_fast` is a minimiser of
//!   h(u) = max_i u·w_i too.
//!
//! Any disagreement is settled by the support function (both answers are upper bounds of
//! min_u h(u) on the hull side, so the smaller certified one wins) and, for small sets, by the
//! brute-force facet oracle; the failure message says which side is wrong.
//!
//! Run with `--nocapture` to see the per-category counts and the worst relative errors.

// `!(x <= tol)` is deliberate: it also fails on NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

mod common;

use common::brute_hull::brute;
use common::wrench_sets::{grasp, random_kind_set, wrench_set, SetKind, V6};
use grasp_opt::quality::fast::boundary_distance;
use grasp_opt::quality::{evaluate_wrenches, Hull, QualityOptions};
use std::collections::BTreeMap;

/// Relative tolerance on the signed distance (issue #6).
const REL: f64 = 1e-9;
/// Absolute floor, × scale (see the module doc).
const ABS: f64 = 1e-12;
/// Worst-direction tolerance.
const DIR: f64 = 1e-6;

fn h(w: &[V6], u: &V6) -> f64 {
    w.iter().map(|x| u.dot(x)).fold(f64::NEG_INFINITY, f64::max)
}

fn scale(w: &[V6]) -> f64 {
    w.iter().map(|x| x.norm()).fold(0.0, f64::max)
}

/// What one comparison measured.
#[derive(Debug, Default, Clone, Copy)]
struct Errors {
    /// |s_fast − s_hull| / |s_hull|, where |s_hull| ≥ (ABS/REL)·scale = 1e-3·scale.
    rel: f64,
    /// |s_fast − s_hull| / scale.
    abs: f64,
    /// |u_fast − u_hull| where the directions were compared directly.
    dir: f64,
    /// Sets where the direction was accepted as a tied minimiser instead.
    tied: bool,
    /// |s_fast − s_hull| / scale where the hull's nearest point failed its certificate (the
    /// hull's error: the fast answer is certified by the facets there).
    hull_err: f64,
}

#[derive(Default)]
struct Stats {
    counts: BTreeMap<String, usize>,
    worst_rel: (f64, String),
    worst_abs: (f64, String),
    worst_dir: (f64, String),
    tied: usize,
    total: usize,
    hull_point_wrong: Vec<String>,
    worst_hull_err: (f64, String),
    failures: Vec<String>,
}

impl Stats {
    fn add(&mut self, label: String, w: &[V6], volume: bool) {
        self.total += 1;
        match compare(w, volume) {
            Ok((tag, e)) => {
                *self.counts.entry(tag.to_string()).or_insert(0) += 1;
                if e.rel > self.worst_rel.0 {
                    self.worst_rel = (e.rel, label.clone());
                }
                if e.abs > self.worst_abs.0 {
                    self.worst_abs = (e.abs, label.clone());
                }
                if e.dir > self.worst_dir.0 {
                    self.worst_dir = (e.dir, label.clone());
                }
                self.tied += e.tied as usize;
                if e.hull_err > self.worst_hull_err.0 {
                    self.worst_hull_err = (e.hull_err, label.clone());
                }
                if tag.contains("hull point wrong") {
                    self.hull_point_wrong.push(label);
                }
            }
            Err(msg) => self.failures.push(format!("{label} (n = {}): {msg}", w.len())),
        }
    }

    fn report(&self, name: &str) {
        eprintln!(
            "{name}: {} sets {:?}; worst relative error {:.3e} ({}), worst absolute error \
             {:.3e}·scale ({}), worst direction difference {:.3e} ({}), {} tied directions",
            self.total,
            self.counts,
            self.worst_rel.0,
            self.worst_rel.1,
            self.worst_abs.0,
            self.worst_abs.1,
            self.worst_dir.0,
            self.worst_dir.1,
            self.tied
        );
        if !self.hull_point_wrong.is_empty() {
            eprintln!(
                "{name}: {} sets where the hull's nearest point fails its certificate (its error \
                 up to {:.3e}·scale, {}) and the fast answer is certified by the hull's facets: {}",
                self.hull_point_wrong.len(),
                self.worst_hull_err.0,
                self.worst_hull_err.1,
                self.hull_point_wrong.join(", ")
            );
        }
        assert!(
            self.failures.is_empty(),
            "{name}: {} of {} sets disagree:\n{}",
            self.failures.len(),
            self.total,
            self.failures.join("\n")
        );
    }
}

/// Which side is wrong, for a failure message: the smaller support value is the better
/// minimiser (min_u h(u) is the signed distance on both sides), and for ≤ 16 points the
/// brute-force oracle gives ε outright.
fn diagnose(w: &[V6], s_fast: f64, u_fast: &V6, s_hull: f64, u_hull: &V6) -> String {
    let sc = scale(w);
    let (hf, hh) = (h(w, u_fast), h(w, u_hull));
    let mut msg = format!(
        "fast {s_fast:.15e} (h(u_fast) = {hf:.15e}), hull {s_hull:.15e} (h(u_hull) = {hh:.15e})"
    );
    if w.len() <= 16 {
        let b = brute(w, 1e-10 * sc);
        msg.push_str(&format!("; oracle rank {} min facet offset {:.15e}", b.rank, b.min_offset));
    }
    msg
}

/// Compares the two methods on one set.
fn compare(w: &[V6], volume: bool) -> Result<(&'static str, Errors), String> {
    let sc = scale(w);
    let fast = boundary_distance(w);
    let hull = evaluate_wrenches(w, &QualityOptions { compute_volume: volume });
    let (s_f, s_h) = (fast.signed_distance, hull.signed_distance);
    let u_f = fast.worst_wrench;
    let u_h = V6::from_column_slice(&hull.worst_wrench);
    if !s_f.is_finite() || !u_f.iter().all(|c| c.is_finite()) {
        return Err(format!("fast result not finite: {fast:?}"));
    }
    if (u_f.norm() - 1.0).abs() > 1e-9 {
        return Err(format!("fast worst wrench not a unit vector: {fast:?}"));
    }
    if let Some(r) = &hull.reason {
        if r.starts_with("hull failed") {
            return Err(format!("hull failed: {hull:?}"));
        }
    }
    let tol = REL * s_h.abs() + ABS * sc;
    let diff = (s_f - s_h).abs();
    let mut e = Errors { abs: diff / sc, ..Errors::default() };
    // The relative error where the relative term dominates the tolerance.
    if REL * s_h.abs() >= ABS * sc {
        e.rel = diff / s_h.abs();
    }
    if !hull.force_closure && s_h <= 0.0 && !((h(w, &u_h) - s_h).abs() <= tol) {
        // The hull's outside answer fails its own optimality certificate: for the nearest point
        // p the direction u = −p/|p| has h(u) = −|p|. (metrics::nearest_point is inaccurate on
        // 1e-6-thin sets, and it reports distances ≤ FORCE_CLOSURE_TOLERANCE as 0.) Certify the
        // fast answer by the full hull's facets instead: q = s_f·u_f is the claimed nearest
        // point, h(u_f) = s_f says no hull point is nearer, and q must satisfy every facet;
        // where the origin's projection onto the most violated facet lies in the hull, that
        // facet's offset is the exact signed distance and s_f must equal it.
        let err = certify_by_facets(w, &fast, tol, diff)?;
        let e = Errors { abs: err / sc, hull_err: diff / sc, ..Errors::default() };
        return Ok(("outside (hull point wrong)", e));
    }
    if !(diff <= tol) {
        return Err(format!(
            "signed distance differs by {diff:.3e} (allowed {tol:.3e}): {}",
            diagnose(w, s_f, &u_f, s_h, &u_h)
        ));
    }
    if fast.force_closure != hull.force_closure {
        return Err(format!(
            "force closure: fast {} hull {}: {}",
            fast.force_closure,
            hull.force_closure,
            diagnose(w, s_f, &u_f, s_h, &u_h)
        ));
    }
    let d = (u_f - u_h).norm();
    if d < DIR {
        e.dir = d;
    } else {
        // Tied facets (or a flat set): u_fast must be a minimiser as well.
        let hf = h(w, &u_f);
        if !((hf - s_h).abs() <= tol) {
            return Err(format!(
                "worst direction differs by {d:.3e} and u_fast is no minimiser: {}",
                diagnose(w, s_f, &u_f, s_h, &u_h)
            ));
        }
        e.tied = true;
    }
    let tag = if hull.force_closure {
        "inside"
    } else if s_h < -ABS * sc {
        "outside"
    } else {
        "boundary/flat"
    };
    Ok((tag, e))
}

/// The fast outside answer against the hull's facet description (see `compare`); returns the
/// fast method's certified error: the largest facet violation of its nearest point, or its
/// distance from the exact facet value where that exists (≤ `tol`).
fn certify_by_facets(
    w: &[V6],
    fast: &grasp_opt::quality::fast::BoundaryDistance,
    tol: f64,
    diff: f64,
) -> Result<f64, String> {
    let (s_f, u_f) = (fast.signed_distance, fast.worst_wrench);
    if fast.force_closure || !(s_f < 0.0) || !((h(w, &u_f) - s_f).abs() <= tol) {
        return Err(format!("hull uncertified (diff {diff:.3e}) and fast not outside: {fast:?}"));
    }
    let hull = Hull::<6>::new(w).map_err(|e| format!("hull uncertified and no facets: {e}"))?;
    let q = u_f * s_f;
    let worst = hull.facets().iter().map(|f| f.normal.dot(&q) - f.offset).fold(f64::MIN, f64::max);
    if !(worst <= tol) {
        return Err(format!(
            "hull uncertified (diff {diff:.3e}) and fast's nearest point violates a facet by \
             {worst:.3e}: {fast:?}"
        ));
    }
    let mut err = worst.max(0.0);
    let f = hull.facets().iter().min_by(|a, b| a.offset.total_cmp(&b.offset)).expect("facets");
    let p0 = f.normal * f.offset;
    let p0_out =
        hull.facets().iter().map(|g| g.normal.dot(&p0) - g.offset).fold(f64::MIN, f64::max);
    if f.offset < 0.0 && p0_out <= 1e-15 * scale(w) {
        let d = (s_f - f.offset).abs();
        if !(d <= tol) {
            return Err(format!(
                "fast {s_f:.15e} but the exact facet value is {:.15e} (diff {d:.3e})",
                f.offset
            ));
        }
        err = err.max(d);
    }
    Ok(err)
}

/// Every kind of tests/common (random points, symmetric, shifted, small sphere and box grasps,
/// near-degenerate, duplicated, hypercube subsets, flat), 7 to 40 points.
#[test]
fn fast_equals_hull_on_mixed_kinds() {
    let mut st = Stats::default();
    let mut kinds = BTreeMap::new();
    for seed in 0..4000u64 {
        let (kind, w) = random_kind_set(seed, 7, 40);
        *kinds.entry(format!("{kind:?}")).or_insert(0usize) += 1;
        st.add(format!("mixed seed {seed} {kind:?}"), &w, seed % 8 == 0);
    }
    eprintln!("mixed kinds: {kinds:?}");
    st.report("mixed kinds");
    for tag in ["inside", "outside", "boundary/flat"] {
        assert!(st.counts.contains_key(tag), "no {tag} sets: {:?}", st.counts);
    }
}

/// Friction-pyramid grasps with 2–10 contacts × 4–8 edges on a sphere and on a box (the box puts
/// several contacts on one face: coplanar, same-normal contacts).
#[test]
fn fast_equals_hull_on_sphere_grasps() {
    let mut st = Stats::default();
    for seed in 0..2200u64 {
        let contacts = 2 + (seed as usize % 9);
        let edges = [4, 6, 8][(seed as usize / 9) % 3];
        let w = grasp(20_000 + seed, contacts, edges, false);
        st.add(format!("sphere seed {seed} {contacts}×{edges}"), &w, seed % 8 == 0);
    }
    st.report("sphere grasps");
}

#[test]
fn fast_equals_hull_on_box_grasps() {
    let mut st = Stats::default();
    for seed in 0..2200u64 {
        let contacts = 2 + (seed as usize % 9);
        let edges = [4, 6, 8][(seed as usize / 9) % 3];
        let w = grasp(40_000 + seed, contacts, edges, true);
        st.add(format!("box seed {seed} {contacts}×{edges}"), &w, seed % 8 == 0);
    }
    st.report("box grasps");
}

/// The hard kinds on their own: near-degenerate (1e-6 thin), duplicated points, sets shifted off
/// the origin (mostly without force closure), flat sets, hypercube subsets (many coplanar
/// points), plus a few large grasps (15 and 20 contacts × 8 edges).
#[test]
fn fast_equals_hull_on_hard_kinds_and_large_grasps() {
    let kinds = [
        SetKind::NearDegenerate,
        SetKind::Duplicated,
        SetKind::ShiftedPoints,
        SetKind::Flat,
        SetKind::HypercubeSubset,
    ];
    let mut st = Stats::default();
    for seed in 0..1600u64 {
        let kind = kinds[seed as usize % kinds.len()];
        let size = 7 + (seed as usize * 7) % 34;
        let w = wrench_set(kind, size, 60_000 + seed);
        st.add(format!("hard seed {seed} {kind:?} size {size}"), &w, seed % 8 == 0);
    }
    for seed in 0..40u64 {
        let contacts = [15, 20][seed as usize % 2];
        let w = grasp(80_000 + seed, contacts, 8, seed % 4 >= 2);
        st.add(format!("large seed {seed} {contacts}×8 box={}", seed % 4 >= 2), &w, false);
    }
    st.report("hard kinds + large grasps");
}
