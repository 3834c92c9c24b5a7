//! The paper's four 3-D projections (slices) of the 6-D grasp wrench space.
//!
//! A slice fixes three of the six wrench coordinates and keeps the set of the other three that
//! lie in the hull: with the hull's halfspaces `n·w ≤ b` split as `n = (n_f, n_τ)`, fixing the
//! torque at `τ₀` leaves the 3-D halfspaces `n_f·f ≤ b − n_τ·τ₀`, and fixing the force at `f₀`
//! leaves `n_τ·τ ≤ b − n_f·f₀`. The four slices (Miller & Allen 1999, section 3):
//!
//! - [`SliceKind::TorqueZero`]: τ = 0 (the forces the grasp resists without torque);
//! - [`SliceKind::ForceZero`]: f = 0 (the pure torques);
//! - [`SliceKind::TorqueAtWorst`]: τ = the torque part of `w_min`;
//! - [`SliceKind::ForceAtWorst`]: f = the force part of `w_min`;
//!
//! where `w_min` is the closest boundary point: with force closure, the origin projected onto
//! the nearest facet (ε·n); without, the hull point nearest to the origin.
//!
//! The 3-D halfspaces are intersected by duality ([`intersect_halfspaces`]) around an interior
//! point: the origin when it is strictly inside, otherwise a Chebyshev centre found with
//! clarabel. An empty or flat slice is a result with a reason ([`Slice::reason`]), not an error.
// `!(x > t)` is deliberate: it is also true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::hull::{Hull, HullError};
use super::metrics::nearest_point;
use super::FORCE_CLOSURE_TOLERANCE;
use nalgebra::{Vector3, Vector6};
use std::fmt::Write;

/// Which three coordinates a slice fixes, and at what.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SliceKind {
    /// τ = 0: the slice lives in force space (fx, fy, fz).
    TorqueZero,
    /// f = 0: the slice lives in torque space (τx, τy, τz).
    ForceZero,
    /// τ = the torque part of `w_min`: force space.
    TorqueAtWorst,
    /// f = the force part of `w_min`: torque space.
    ForceAtWorst,
}

impl SliceKind {
    /// The four slices in the paper's order.
    pub const ALL: [SliceKind; 4] = [
        SliceKind::TorqueZero,
        SliceKind::ForceZero,
        SliceKind::TorqueAtWorst,
        SliceKind::ForceAtWorst,
    ];

    /// Whether the slice's free coordinates are the force (fx, fy, fz); else the torque.
    pub fn free_is_force(self) -> bool {
        matches!(self, SliceKind::TorqueZero | SliceKind::TorqueAtWorst)
    }

    /// A short file-name-friendly name (`tau0`, `f0`, `tau-wmin`, `f-wmin`).
    pub fn file_stem(self) -> &'static str {
        match self {
            SliceKind::TorqueZero => "tau0",
            SliceKind::ForceZero => "f0",
            SliceKind::TorqueAtWorst => "tau-wmin",
            SliceKind::ForceAtWorst => "f-wmin",
        }
    }

    /// A readable title (`τ = 0`, …).
    pub fn title(self) -> &'static str {
        match self {
            SliceKind::TorqueZero => "τ = 0",
            SliceKind::ForceZero => "f = 0",
            SliceKind::TorqueAtWorst => "τ = τ(w_min)",
            SliceKind::ForceAtWorst => "f = f(w_min)",
        }
    }

    /// Axis labels of the free coordinates.
    pub fn axis_labels(self) -> [&'static str; 3] {
        if self.free_is_force() {
            ["fx", "fy", "fz"]
        } else {
            ["τx", "τy", "τz"]
        }
    }
}

/// A bounded 3-D convex polytope: vertices and faces (vertex index polygons, counter-clockwise
/// seen from outside).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Polytope3 {
    /// The vertices.
    pub vertices: Vec<Vector3<f64>>,
    /// The faces, each a convex polygon of vertex indices, outward counter-clockwise.
    pub faces: Vec<Vec<usize>>,
}

impl Polytope3 {
    /// The polytope as Wavefront OBJ text (1-based indices, one `f` line per face).
    pub fn to_obj(&self, name: &str) -> String {
        let mut out = String::new();
        let _ = writeln!(out, "# grasp-opt hull slice\no {name}");
        for v in &self.vertices {
            let _ = writeln!(out, "v {:.9} {:.9} {:.9}", v.x, v.y, v.z);
        }
        for f in &self.faces {
            let idx: Vec<String> = f.iter().map(|i| (i + 1).to_string()).collect();
            let _ = writeln!(out, "f {}", idx.join(" "));
        }
        out
    }

    /// Whether `x` is inside every face plane within `tol`.
    pub fn contains(&self, x: &Vector3<f64>, tol: f64) -> bool {
        self.faces.iter().all(|f| match self.face_plane(f) {
            Some((n, b)) => n.dot(x) <= b + tol,
            None => true,
        })
    }

    /// The unit outward normal and offset of a face (`None` for a degenerate face).
    pub fn face_plane(&self, face: &[usize]) -> Option<(Vector3<f64>, f64)> {
        if face.len() < 3 {
            return None;
        }
        let p0 = self.vertices[face[0]];
        let mut n = Vector3::zeros();
        for k in 1..face.len() - 1 {
            n += (self.vertices[face[k]] - p0).cross(&(self.vertices[face[k + 1]] - p0));
        }
        let len = n.norm();
        (len > 0.0).then(|| {
            let n = n / len;
            (n, n.dot(&p0))
        })
    }

    /// The polytope with the vertices no face uses left out (a primal vertex that the hull of
    /// the vertices found inside, or on, its surface), and the faces renumbered.
    fn without_unused_vertices(self) -> Polytope3 {
        let mut index = vec![usize::MAX; self.vertices.len()];
        let mut vertices = Vec::new();
        for &i in self.faces.iter().flatten() {
            if index[i] == usize::MAX {
                index[i] = vertices.len();
                vertices.push(self.vertices[i]);
            }
        }
        let faces = self.faces.iter().map(|f| f.iter().map(|&i| index[i]).collect()).collect();
        Polytope3 { vertices, faces }
    }

    /// The largest distance of a vertex from the origin (0 for an empty polytope).
    pub fn radius(&self) -> f64 {
        self.vertices.iter().map(|v| v.norm()).fold(0.0, f64::max)
    }
}

/// One slice of the wrench space.
#[derive(Debug, Clone)]
pub struct Slice {
    /// Which slice.
    pub kind: SliceKind,
    /// The fixed coordinates' values (the torque for τ slices, the force for f slices).
    pub fixed: Vector3<f64>,
    /// The slice polytope, in the free coordinates; `None` when the slice is empty or flat.
    pub polytope: Option<Polytope3>,
    /// Radius of the slice of the 6-D ε ball (centred at the 3-D origin): ε for τ = 0 and
    /// f = 0, `sqrt(ε² − |fixed|²)` for the offset slices, 0 without force closure.
    pub ball_radius: f64,
    /// The interior point the intersection was built around.
    pub interior: Vector3<f64>,
    /// Why `polytope` is `None`.
    pub reason: Option<String>,
}

/// The four slices of one wrench set.
#[derive(Debug, Clone)]
pub struct Projections {
    /// ε (0 without force closure).
    pub epsilon: f64,
    /// Whether the origin is strictly inside the hull.
    pub force_closure: bool,
    /// The closest boundary point (see the module documentation); zero when unknown.
    pub w_min: Vector6<f64>,
    /// The four slices, in [`SliceKind::ALL`] order.
    pub slices: Vec<Slice>,
    /// Why no slice could be built at all (the 6-D hull is flat, failed or exceeds its facet
    /// budget), if so.
    pub reason: Option<String>,
}

/// Computes the four slices of the hull of `wrenches` (torques already divided by ρ).
pub fn projections(wrenches: &[Vector6<f64>]) -> Projections {
    projections_of(wrenches, &Hull::<6>::new(wrenches))
}

/// The four slices of `wrenches` from their 6-D hull as already built (for example by
/// [`super::metrics::measure_wrenches`], so a grasp's hull is built once), or from why it could
/// not be built: then every slice carries that reason (for a hull past its facet budget, the
/// budget).
pub fn projections_of(wrenches: &[Vector6<f64>], hull: &Result<Hull<6>, HullError>) -> Projections {
    let empty = |reason: String| Projections {
        epsilon: 0.0,
        force_closure: false,
        w_min: Vector6::zeros(),
        slices: SliceKind::ALL
            .iter()
            .map(|&kind| Slice {
                kind,
                fixed: Vector3::zeros(),
                polytope: None,
                ball_radius: 0.0,
                interior: Vector3::zeros(),
                reason: Some(reason.clone()),
            })
            .collect(),
        reason: Some(reason),
    };
    if wrenches.is_empty() {
        return empty("no wrenches (no contacts)".into());
    }
    match hull {
        Ok(hull) => projections_of_hull(hull, wrenches),
        Err(e @ (HullError::RankDeficient { .. } | HullError::TooFewPoints { .. })) => {
            match WrenchSpace::of_flat(wrenches) {
                Ok(space) => projections_of_flat(&space, wrenches),
                Err(why) => empty(format!(
                    "the wrench space is not 6-D ({e}), and its hull within its span failed: {why}"
                )),
            }
        }
        Err(e @ HullError::TooManyFacets { .. }) => empty(e.to_string()),
        Err(e) => empty(format!("hull failed: {e}")),
    }
}

/// The closest boundary point `w_min` of a hull and ε: with force closure ε·n of the nearest
/// facet; else the hull point nearest to the origin (ε = 0).
pub fn closest_boundary_point(
    hull: &Hull<6>,
    wrenches: &[Vector6<f64>],
) -> (Vector6<f64>, f64, bool) {
    match hull.nearest_facet(&Vector6::zeros()) {
        Some((i, d)) if d > FORCE_CLOSURE_TOLERANCE => (hull.facets()[i].normal * d, d, true),
        Some((_, d)) if d >= 0.0 => (Vector6::zeros(), 0.0, false),
        _ => (nearest_point(wrenches).unwrap_or_else(Vector6::zeros), 0.0, false),
    }
}

/// The wrench space as halfspaces `n·w ≤ b` (unit n), and, when it spans fewer than 6
/// dimensions, the equations `u·w = c` (unit u) of its span.
#[derive(Debug, Clone, Default)]
pub struct WrenchSpace {
    /// The halfspaces: the hull's facets (within the span, for a flat set).
    pub halfspaces: Vec<(Vector6<f64>, f64)>,
    /// The equations of the span (none for a 6-D hull).
    pub equations: Vec<(Vector6<f64>, f64)>,
}

impl WrenchSpace {
    /// The space of a 6-D hull.
    pub fn of_hull(hull: &Hull<6>) -> WrenchSpace {
        let halfspaces = hull.facets().iter().map(|f| (f.normal, f.offset)).collect();
        WrenchSpace { halfspaces, equations: Vec::new() }
    }

    /// The space of wrenches that span fewer than 6 dimensions (rank measured as the quality
    /// measures it): the hull of their coordinates in an orthonormal basis of the span, its
    /// facets lifted back to 6-D, and one equation per direction the span lacks. In a span of
    /// one dimension the hull is a segment, its facets its two ends; a set of rank 0 (one
    /// wrench, however often repeated) is its equations alone. Why not, when the hull within the
    /// span cannot be built.
    pub fn of_flat(wrenches: &[Vector6<f64>]) -> Result<WrenchSpace, String> {
        let (origin, mut basis) =
            super::hull::affine_span(wrenches, super::metrics::rank_tol(wrenches))
                .ok_or("no wrenches")?;
        let halfspaces = loop {
            let hull = match basis.len() {
                0 => Ok(Vec::new()),
                1 => Ok(segment_in_span(wrenches, &origin, &basis[0])),
                2 => hull_in_span::<2>(wrenches, &origin, &basis),
                3 => hull_in_span::<3>(wrenches, &origin, &basis),
                4 => hull_in_span::<4>(wrenches, &origin, &basis),
                5 => hull_in_span::<5>(wrenches, &origin, &basis),
                _ => return Err("the wrenches span 6 dimensions".into()),
            };
            match hull {
                // The hull measures rank against the scale of the span's own coordinates, up to
                // √6 × the wrenches' (a rank-2 set 1e-10 thick read as rank 1 there): the
                // span's leading directions (the greedy basis spreads most along the first)
                // then hold it.
                Err(HullError::RankDeficient { rank, .. }) if rank < basis.len() => {
                    basis.truncate(rank)
                }
                other => break other.map_err(|e| e.to_string())?,
            }
        };
        // The missing directions, one at a time.
        let mut span = basis;
        let mut equations = Vec::new();
        while span.len() < 6 {
            let u = super::hull::orthogonal_to(&span).ok_or("no direction is left")?;
            equations.push((u, u.dot(&origin)));
            span.push(u);
        }
        Ok(WrenchSpace { halfspaces, equations })
    }

    /// The dimension of the space's span.
    pub fn dimensions(&self) -> usize {
        6 - self.equations.len()
    }
}

/// The facets of the K-D hull of `wrenches` in the coordinates of `basis` (K orthonormal
/// vectors) from `origin`, as 6-D halfspaces `n·w ≤ b`, or why the hull failed.
fn hull_in_span<const K: usize>(
    wrenches: &[Vector6<f64>],
    origin: &Vector6<f64>,
    basis: &[Vector6<f64>],
) -> Result<Vec<(Vector6<f64>, f64)>, HullError> {
    let coordinates: Vec<nalgebra::SVector<f64, K>> = wrenches
        .iter()
        .map(|w| nalgebra::SVector::<f64, K>::from_fn(|j, _| basis[j].dot(&(w - origin))))
        .collect();
    let hull = Hull::<K>::new(&coordinates)?;
    let lifted = hull.facets().iter().map(|f| {
        let n: Vector6<f64> = basis.iter().zip(f.normal.iter()).map(|(q, m)| q * *m).sum();
        (n, f.offset + n.dot(origin))
    });
    Ok(lifted.collect())
}

/// The two ends of the segment that `wrenches` span along the unit `direction` from `origin`,
/// as 6-D halfspaces `n·w ≤ b` (n = ±direction).
fn segment_in_span(
    wrenches: &[Vector6<f64>],
    origin: &Vector6<f64>,
    direction: &Vector6<f64>,
) -> Vec<(Vector6<f64>, f64)> {
    let along = wrenches.iter().map(|w| direction.dot(&(w - origin)));
    let (lo, hi) =
        along.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), t| (lo.min(t), hi.max(t)));
    let at = direction.dot(origin);
    vec![(*direction, hi + at), (-direction, -(lo + at))]
}

/// The four slices of a built hull (`wrenches` are its input points, for `w_min`).
pub fn projections_of_hull(hull: &Hull<6>, wrenches: &[Vector6<f64>]) -> Projections {
    let (w_min, epsilon, force_closure) = closest_boundary_point(hull, wrenches);
    let slices = slices_at(&WrenchSpace::of_hull(hull), wrenches, &w_min, epsilon);
    Projections { epsilon, force_closure, w_min, slices, reason: None }
}

/// The four slices of wrenches that span fewer than 6 dimensions (no force closure; `w_min` is
/// the origin when the hull holds it, else the hull point nearest to it). The projections'
/// reason says so when no slice is a polytope.
fn projections_of_flat(space: &WrenchSpace, wrenches: &[Vector6<f64>]) -> Projections {
    let w_min = nearest_point(wrenches)
        .filter(|p| p.norm() > FORCE_CLOSURE_TOLERANCE)
        .unwrap_or_else(Vector6::zeros);
    let slices = slices_at(space, wrenches, &w_min, 0.0);
    let none = slices.iter().all(|s| s.polytope.is_none());
    let reason = none.then(|| spans_only(space.dimensions()));
    Projections { epsilon: 0.0, force_closure: false, w_min, slices, reason }
}

/// "the wrenches' hull has only k of 6 dimensions" (its affine dimension).
fn spans_only(dimensions: usize) -> String {
    format!("the wrenches' hull has only {dimensions} of 6 dimensions")
}

/// The four slices of `space` (of `wrenches`), the offset ones through `w_min`.
fn slices_at(
    space: &WrenchSpace,
    wrenches: &[Vector6<f64>],
    w_min: &Vector6<f64>,
    epsilon: f64,
) -> Vec<Slice> {
    let radius = wrenches.iter().map(|w| w.norm()).fold(0.0, f64::max);
    let f_min = Vector3::new(w_min[0], w_min[1], w_min[2]);
    let t_min = Vector3::new(w_min[3], w_min[4], w_min[5]);
    SliceKind::ALL
        .iter()
        .map(|&kind| {
            let fixed = match kind {
                SliceKind::TorqueZero | SliceKind::ForceZero => Vector3::zeros(),
                SliceKind::TorqueAtWorst => t_min,
                SliceKind::ForceAtWorst => f_min,
            };
            slice(space, kind, fixed, epsilon, radius)
        })
        .collect()
}

/// One slice of `space`: the free coordinates of `kind` with the others fixed at `fixed`;
/// `epsilon` sizes the ball. `radius` bounds the norm of every point of the space: the slice
/// lies in that ball, so a halfspace farther than `radius` from the origin cannot bind and is
/// dropped (a facet whose normal barely has free components would otherwise give a huge offset
/// that swamps the relative tolerances of the intersection). An equation of a flat space that
/// involves a free coordinate (beyond 1e-9) makes the slice flat, or empty where a linear
/// program finds no point; one that does not is met by the fixed coordinates (within 1e-9 of
/// `radius`) or the slice is empty.
pub fn slice(
    space: &WrenchSpace,
    kind: SliceKind,
    fixed: Vector3<f64>,
    epsilon: f64,
    radius: f64,
) -> Slice {
    let (free, fix) = if kind.free_is_force() { (0, 3) } else { (3, 0) };
    let part = |n: &Vector6<f64>, at: usize| Vector3::new(n[at], n[at + 1], n[at + 2]);
    let r2 = epsilon * epsilon - fixed.norm_squared();
    let ball_radius = if epsilon > 0.0 && r2 > 0.0 { r2.sqrt() } else { 0.0 };
    let none = |reason: String| Slice {
        kind,
        fixed,
        polytope: None,
        ball_radius,
        interior: Vector3::zeros(),
        reason: Some(reason),
    };
    let mut normals = Vec::with_capacity(space.halfspaces.len());
    let mut offsets = Vec::with_capacity(space.halfspaces.len());
    for (normal, offset) in &space.halfspaces {
        let n = part(normal, free);
        let b = offset - part(normal, fix).dot(&fixed);
        if b > radius * n.norm() {
            continue;
        }
        normals.push(n);
        offsets.push(b);
    }
    let misses = || {
        let dims = spans_only(space.dimensions());
        format!("the slice is empty: {dims}, and the slice misses it")
    };
    // The equations in the free coordinates, `g·x = e`: one with g = 0 holds or empties the slice.
    let mut across = Vec::new();
    for (u, c) in &space.equations {
        let (g, e) = (part(u, free), c - part(u, fix).dot(&fixed));
        if g.norm() > 1e-9 {
            across.push((g / g.norm(), e / g.norm()));
        } else if e.abs() > 1e-9 * radius {
            return none(misses());
        }
    }
    if !across.is_empty() {
        // Flat: empty exactly when the halfspaces, the equations (each as two halfspaces) and
        // the box |x_i| ≤ radius (where the dropped halfspaces hold) leave no point, where the
        // largest ball they admit has a negative radius. (A set of rank 0 has no halfspaces: its
        // equations are the whole set.)
        let Ok(mut hs) = unit_halfspaces(&normals, &offsets) else { return none(misses()) };
        hs.extend(across.iter().flat_map(|&(g, e)| [(g, e), (-g, -e)]));
        hs.extend((0..3).flat_map(|i| {
            let axis = Vector3::ith(i, 1.0);
            [(axis, radius), (-axis, radius)]
        }));
        let empty = chebyshev_centre(&hs).map(|(_, r)| r < -1e-7 * radius.max(1e-300));
        let dims = spans_only(space.dimensions());
        return none(match empty {
            Some(true) => misses(),
            Some(false) => format!("the slice is flat: {dims}, and the slice cuts across it"),
            None => format!(
                "the slice is flat or empty: {dims}, and the slice cuts across it (the linear \
                 program that tells which failed)"
            ),
        });
    }
    match intersect_halfspaces(&normals, &offsets) {
        Ok((polytope, interior)) => {
            Slice { kind, fixed, polytope: Some(polytope), ball_radius, interior, reason: None }
        }
        Err(reason) => none(reason),
    }
}

/// The halfspaces `normals[i]·x ≤ offsets[i]` with unit normals, or why they are none. One
/// with a (numerically) zero normal, `0 ≤ b`, is always true, and left out, or makes the set
/// empty.
fn unit_halfspaces(
    normals: &[Vector3<f64>],
    offsets: &[f64],
) -> Result<Vec<(Vector3<f64>, f64)>, String> {
    if normals.len() != offsets.len() {
        return Err("normals and offsets differ in length".into());
    }
    if normals.iter().any(|n| !n.iter().all(|c| c.is_finite()))
        || offsets.iter().any(|b| !b.is_finite())
    {
        return Err("a halfspace is not finite".into());
    }
    let zero = 1e-12 * normals.iter().map(|n| n.norm()).fold(0.0, f64::max);
    let mut hs = Vec::with_capacity(normals.len());
    for (n, &b) in normals.iter().zip(offsets) {
        let len = n.norm();
        if len <= zero {
            if b < -1e-12 {
                return Err("the slice is empty (a constraint 0 ≤ b fails)".into());
            }
            continue;
        }
        hs.push((n / len, b / len));
    }
    Ok(hs)
}

/// Intersects the halfspaces `normals[i]·x ≤ offsets[i]` (a bounded intersection expected).
///
/// Around an interior point x0 (the origin if strictly inside, else the Chebyshev centre) each
/// halfspace `h·y ≤ c` (y = x − x0, c > 0) has the dual point `h / c`; the dual points' convex
/// hull has one facet per primal vertex (facet `m·d ≤ o` ↦ vertex `x0 + m/o`) and one vertex per
/// primal face. The vertices are welded (`WELD`) and cleared of corners the boundary passes straight through
/// (`STRAIGHT`), so the
/// polytope, for pictures and OBJ export, lies inside the exact one and within about 1e-5 of
/// its reach from it. Returns the polytope and x0, or why the intersection is empty, flat or
/// unbounded.
pub fn intersect_halfspaces(
    normals: &[Vector3<f64>],
    offsets: &[f64],
) -> Result<(Polytope3, Vector3<f64>), String> {
    let mut hs = unit_halfspaces(normals, offsets)?;
    // Simplicial facets of one flat 6-D facet give the same 3-D halfspace: keep one of each, the
    // tightest (sorting by offset first), so merging never loosens the slice.
    hs.sort_by(|a, c| a.1.total_cmp(&c.1));
    let mut seen = std::collections::HashSet::new();
    hs.retain(|(n, b)| {
        let q = |x: f64| (x * 1e8).round() as i64;
        seen.insert([q(n.x), q(n.y), q(n.z), q(*b)])
    });
    if hs.len() < 4 {
        return Err("fewer than 4 constraints: the slice is unbounded".into());
    }
    let extent = hs.iter().map(|(_, b)| b.abs()).fold(0.0, f64::max).max(1e-300);
    let origin_margin = hs.iter().map(|(_, b)| *b).fold(f64::INFINITY, f64::min);
    let x0 = if origin_margin > 1e-9 * extent {
        Vector3::zeros()
    } else {
        let (c, r) = chebyshev_centre(&hs).ok_or("the Chebyshev-centre solver failed")?;
        if !(r > 1e-9 * extent.max(c.norm())) {
            return Err(if r > -1e-9 {
                format!("the slice is flat or a single point (inscribed radius {:.2e})", r.max(0.0))
            } else {
                "the slice is empty".to_string()
            });
        }
        c
    };
    let mut dual = Vec::with_capacity(hs.len());
    for (n, b) in &hs {
        let c = b - n.dot(&x0);
        if !(c > 0.0) {
            return Err("the interior point is not strictly inside".into());
        }
        dual.push(n / c);
    }
    let dual_hull =
        Hull::<3>::new(&dual).map_err(|e| format!("the slice is unbounded or degenerate: {e}"))?;
    // Primal vertices, one per dual facet.
    let size = dual.iter().map(|d| d.norm()).fold(0.0, f64::max);
    let mut corners: Vec<Vector3<f64>> = Vec::with_capacity(dual_hull.facets().len());
    for f in dual_hull.facets() {
        if !(f.offset > 1e-12 * size) {
            return Err(
                "the slice is unbounded (the dual hull does not surround the origin)".into()
            );
        }
        corners.push(f.normal / f.offset);
    }
    let planes: Vec<(Vector3<f64>, f64)> = hs.iter().map(|(n, b)| (*n, b - n.dot(&x0))).collect();
    // The tolerances are of the reach, but at most a thousandth of the slice's narrowest width
    // across one of its planes, so a thin slice (a slab 1e-6 of its width thick) keeps its two
    // sides: at the reach's tolerances a corner's twin across it was a point on an edge.
    let reach = corners.iter().map(|y| y.norm()).fold(0.0, f64::max);
    let thinnest = planes
        .iter()
        .map(|(n, c)| c - corners.iter().map(|y| n.dot(y)).fold(f64::INFINITY, f64::min))
        .fold(f64::INFINITY, f64::min);
    let tolerance = |relative: f64| (relative * reach).min(1e-3 * thinnest);
    let vertices = without_straight_corners(welded(corners, tolerance(WELD)), tolerance(STRAIGHT));
    let faces = polygon_faces(&vertices, &planes)?;
    if vertices.len() < 4 || faces.len() < 4 {
        return Err("the slice is flat".into());
    }
    let vertices = vertices.iter().map(|v| v + x0).collect();
    Ok((Polytope3 { vertices, faces }.without_unused_vertices(), x0))
}

/// Vertices closer than this, relative to the slice's reach from its interior point, are one
/// ([`welded`]). Many simplicial facets of one flat 6-D facet (a line or plane contact's) give
/// nearly identical 3-D planes, whose corners lie from 1e-9 to 1e-7 apart: left apart, they
/// made needle faces (some facing inward) that a mesh tool's "merge by distance" re-knits.
const WELD: f64 = 1e-6;

/// A vertex closer than this to the segment between two of its neighbours, relative to the
/// slice's reach, is dropped ([`without_straight_corners`]): it made caps, triangles of height
/// 1e-10 to 1e-7 on long edges, left apart from the polygon they lie in.
const STRAIGHT: f64 = 1e-5;

/// `points` with each point within `distance` of an earlier kept one left out.
fn welded(points: Vec<Vector3<f64>>, distance: f64) -> Vec<Vector3<f64>> {
    let mut kept: Vec<Vector3<f64>> = Vec::with_capacity(points.len());
    for p in points {
        if !kept.iter().any(|k| (k - p).norm() <= distance) {
            kept.push(p);
        }
    }
    kept
}

/// `points` without the corners their hull passes nearly straight through: a point within
/// `height` of the segment between two of its neighbours on the hull (the apex of a cap, a
/// triangle of that height on its longest edge, or a point on an edge that its triangles fan
/// out from) is dropped, and the hull rebuilt until none is left. Each point dropped lies
/// within `height` of the hull of the rest, so the hull moves inward by about `height` at
/// most; a pass drops no two neighbours, so the two ends of a short edge do not both go.
/// Points that span no solid are returned as they are (for [`polygon_faces`] to say so).
fn without_straight_corners(mut points: Vec<Vector3<f64>>, height: f64) -> Vec<Vector3<f64>> {
    loop {
        let Ok(hull) = Hull::<3>::new(&points) else { return points };
        let mut neighbours: Vec<Vec<usize>> = vec![Vec::new(); points.len()];
        for &[a, b, c] in hull.simplices() {
            for (u, v) in [(a, b), (b, c), (c, a)] {
                if !neighbours[u].contains(&v) {
                    neighbours[u].push(v);
                    neighbours[v].push(u);
                }
            }
        }
        let on_segment = |v: usize, u: usize, w: usize| {
            let (p, a, b) = (points[v], points[u], points[w]);
            let along = (p - a).dot(&(b - a)) / (b - a).norm_squared().max(f64::MIN_POSITIVE);
            (0.0..=1.0).contains(&along) && (a + (b - a) * along - p).norm() <= height
        };
        let mut dropped = vec![false; points.len()];
        for v in 0..points.len() {
            let near = &neighbours[v];
            if near.iter().any(|&u| dropped[u]) {
                continue;
            }
            let straight = near
                .iter()
                .enumerate()
                .any(|(i, &u)| near[i + 1..].iter().any(|&w| on_segment(v, u, w)));
            dropped[v] = straight;
        }
        if !dropped.contains(&true) {
            return points;
        }
        let mut index = 0;
        points.retain(|_| {
            index += 1;
            !dropped[index - 1]
        });
    }
}

/// The faces of the convex hull of `points` as convex polygons, outward counter-clockwise, or
/// why not (the points span no solid). `planes` are the halfspaces `n·x ≤ c` the points are the
/// vertices of.
///
/// The faces come from the 3-D hull's triangles, each given to a plane ([`plane_of_triangles`]),
/// and the triangles of one plane joined into one polygon bounded by the edges they do not
/// share, where that polygon is convex; elsewhere they stay triangles. Every edge of the
/// triangulation is then an edge of exactly two faces, in opposite directions, so the surface
/// is closed however nearly coplanar the planes are.
fn polygon_faces(
    points: &[Vector3<f64>],
    planes: &[(Vector3<f64>, f64)],
) -> Result<Vec<Vec<usize>>, String> {
    let hull = Hull::<3>::new(points).map_err(|e| match e {
        HullError::RankDeficient { .. } | HullError::TooFewPoints { .. } => {
            "the slice is flat".to_string()
        }
        e => format!("the slice's faces failed: {e}"),
    })?;
    let triangles = outward_triangles(&hull, points)
        .ok_or("the slice's faces failed: its hull's triangles do not close")?;
    let size = points.iter().map(|p| p.norm()).fold(0.0, f64::max);
    let mut by_plane: std::collections::BTreeMap<usize, Vec<[usize; 3]>> = Default::default();
    let plane_of = plane_of_triangles(&triangles, hull.neighbors(), points, planes, size)
        .ok_or("the slice has no halfspaces")?;
    for (t, p) in triangles.iter().zip(plane_of) {
        by_plane.entry(p).or_default().push(*t);
    }
    let mut faces = Vec::new();
    for (&plane, triangles) in &by_plane {
        // The plane's boundary: its triangles' directed edges whose reverse it does not hold.
        let edges: Vec<(usize, usize)> =
            triangles.iter().flat_map(|&[a, b, c]| [(a, b), (b, c), (c, a)]).collect();
        let inside: std::collections::HashSet<(usize, usize)> = edges.iter().copied().collect();
        let boundary: Vec<(usize, usize)> =
            edges.iter().copied().filter(|&(a, b)| !inside.contains(&(b, a))).collect();
        match boundary_loop(&boundary)
            .filter(|p| is_convex(p, points, &planes[plane].0, 1e-9 * size))
        {
            Some(polygon) => faces.push(polygon),
            None => faces.extend(triangles.iter().map(|t| t.to_vec())),
        }
    }
    Ok(faces)
}

/// The plane (index into `planes`) of each triangle (of `points`, whose size is `size`; hull
/// neighbours `neighbors`): the plane its corners lie nearest (the largest distance of a corner
/// least). A sliver (its height under 1e-6 of the size: near-duplicate or nearly collinear
/// corners) has a normal of rounding and many planes through it; it takes, of its neighbours'
/// planes that hold its corners within that height, the nearest, once a neighbour has one (a
/// sliver along a face gets that face's), or else its own nearest plane. `None` when there are
/// no planes.
fn plane_of_triangles(
    triangles: &[[usize; 3]],
    neighbors: &[[usize; 3]],
    points: &[Vector3<f64>],
    planes: &[(Vector3<f64>, f64)],
    size: f64,
) -> Option<Vec<usize>> {
    let off = |t: &[usize; 3], (n, c): &(Vector3<f64>, f64)| {
        t.iter().map(|&v| (n.dot(&points[v]) - c).abs()).fold(0.0, f64::max)
    };
    let flat = 1e-6 * size;
    let sliver = |&[a, b, c]: &[usize; 3]| {
        let (p, q, r) = (points[a], points[b], points[c]);
        let longest = (q - p).norm().max((r - q).norm()).max((p - r).norm());
        (q - p).cross(&(r - p)).norm() <= flat * longest
    };
    let nearest_plane = |t: &[usize; 3]| {
        (0..planes.len()).min_by(|&i, &j| off(t, &planes[i]).total_cmp(&off(t, &planes[j])))
    };
    let mut plane_of: Vec<Option<usize>> =
        triangles.iter().map(|t| if sliver(t) { None } else { nearest_plane(t) }).collect();
    loop {
        let mut changed = false;
        for t in 0..triangles.len() {
            if plane_of[t].is_some() {
                continue;
            }
            let fits = neighbors[t]
                .iter()
                .filter_map(|&u| plane_of[u])
                .map(|p| (p, off(&triangles[t], &planes[p])))
                .filter(|&(_, d)| d <= flat)
                .min_by(|a, b| a.1.total_cmp(&b.1));
            if let Some((p, _)) = fits {
                plane_of[t] = Some(p);
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    plane_of.iter().zip(triangles).map(|(p, t)| p.or_else(|| nearest_plane(t))).collect()
}

/// Whether the loop `polygon` of `points` is a convex polygon counter-clockwise about the unit
/// normal `n`: each corner turns left, by less than π (a spike's tip turns by π), and the turns
/// sum to one full turn. A corner within `flat` of the segment between its neighbours is a point
/// on a straight edge whatever its turn (a sliver's fold, a corner of rounding), so it turns by
/// 0. (A plane's triangles fail when some of its face's went to a nearly identical plane.)
fn is_convex(polygon: &[usize], points: &[Vector3<f64>], n: &Vector3<f64>, flat: f64) -> bool {
    let m = polygon.len();
    let mut total = 0.0;
    for k in 0..m {
        let [a, b, c] = [k, k + 1, k + 2].map(|i| points[polygon[i % m]]);
        let along = (b - a).dot(&(c - a)) / (c - a).norm_squared().max(f64::MIN_POSITIVE);
        if (a + (c - a) * along.clamp(0.0, 1.0) - b).norm() <= flat {
            continue;
        }
        let (e1, e2) = (b - a, c - b);
        let turn = e1.cross(&e2).dot(n).atan2(e1.dot(&e2));
        if !(0.0..=std::f64::consts::PI - 1e-6).contains(&turn) {
            return false;
        }
        total += turn;
    }
    (total - std::f64::consts::TAU).abs() <= 1e-6 * m as f64
}

/// The hull's triangles, each ordered counter-clockwise seen from outside. The largest one is
/// ordered by its normal, and the rest by their neighbours (two neighbours run along their
/// shared edge in opposite directions), so a sliver triangle, whose own normal is rounding, is
/// ordered as its neighbours are. `None` if the neighbours do not agree (not a closed surface).
fn outward_triangles(hull: &Hull<3>, points: &[Vector3<f64>]) -> Option<Vec<[usize; 3]>> {
    let (simplices, neighbors) = (hull.simplices(), hull.neighbors());
    let normal = |&[a, b, c]: &[usize; 3]| (points[b] - points[a]).cross(&(points[c] - points[a]));
    let first = (0..simplices.len())
        .max_by(|&i, &j| normal(&simplices[i]).norm().total_cmp(&normal(&simplices[j]).norm()))?;
    let [a, b, c] = simplices[first];
    let mut ordered: Vec<Option<[usize; 3]>> = vec![None; simplices.len()];
    ordered[first] = Some(if normal(&simplices[first]).dot(&hull.facets()[first].normal) >= 0.0 {
        [a, b, c]
    } else {
        [a, c, b]
    });
    let mut stack = vec![first];
    while let Some(t) = stack.pop() {
        let tri = ordered[t]?;
        for (k, &u) in neighbors[t].iter().enumerate() {
            // The edge opposite vertex k of t's simplex, in t's order.
            let skip = simplices[t][k];
            let i = tri.iter().position(|&v| v == skip)?;
            let (x, y) = (tri[(i + 1) % 3], tri[(i + 2) % 3]);
            // u runs y → x: its third vertex follows x.
            let z = *simplices[u].iter().find(|&&v| v != x && v != y)?;
            let want = [y, x, z];
            match ordered[u] {
                None => {
                    ordered[u] = Some(want);
                    stack.push(u);
                }
                Some(have) => {
                    let rotated = (0..3).any(|r| (0..3).all(|j| have[(j + r) % 3] == want[j]));
                    if !rotated {
                        return None;
                    }
                }
            }
        }
    }
    ordered.into_iter().collect()
}

/// The directed edges `edges` chained into one loop of vertices, or `None` when they do not
/// form exactly one (a vertex starts two edges, or a loop ends before using them all).
fn boundary_loop(edges: &[(usize, usize)]) -> Option<Vec<usize>> {
    let mut next = std::collections::HashMap::with_capacity(edges.len());
    for &(a, b) in edges {
        if next.insert(a, b).is_some() {
            return None;
        }
    }
    let start = edges.first()?.0;
    let mut polygon = vec![start];
    let mut v = *next.get(&start)?;
    while v != start {
        if polygon.len() == edges.len() {
            return None;
        }
        polygon.push(v);
        v = *next.get(&v)?;
    }
    (polygon.len() == edges.len()).then_some(polygon)
}

/// The Chebyshev centre of `h·x ≤ b` (unit h): max r s.t. h·x + r ≤ b, by clarabel.
/// Returns the centre and the radius (negative when the set is empty).
fn chebyshev_centre(hs: &[(Vector3<f64>, f64)]) -> Option<(Vector3<f64>, f64)> {
    use clarabel::algebra::CscMatrix;
    use clarabel::solver::{
        DefaultSettings, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus,
    };
    let m = hs.len();
    // Solved in units of the largest offset, so that the solver's absolute tolerances mean the
    // same at every scale of the wrenches (at 1e-3 a non-empty slice once read as empty).
    let largest = hs.iter().map(|(_, b)| b.abs()).fold(0.0, f64::max);
    let scale = if largest > 0.0 && largest.is_finite() { largest } else { 1.0 };
    // Variables (x, y, z, r); rows: h·x + r ≤ b for each halfspace; r ≤ R (keeps it bounded).
    let bound = 11.0;
    let mut colptr = vec![0];
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    for k in 0..3 {
        for (i, (h, _)) in hs.iter().enumerate() {
            if h[k] != 0.0 {
                rowval.push(i);
                nzval.push(h[k]);
            }
        }
        colptr.push(rowval.len());
    }
    for i in 0..=m {
        rowval.push(i);
        nzval.push(1.0);
    }
    colptr.push(rowval.len());
    let a = CscMatrix::new(m + 1, 4, colptr, rowval, nzval);
    let p = CscMatrix::zeros((4, 4));
    let q = vec![0.0, 0.0, 0.0, -1.0];
    let mut b: Vec<f64> = hs.iter().map(|(_, b)| b / scale).collect();
    b.push(bound);
    let cones = [NonnegativeConeT(m + 1)];
    let settings = DefaultSettings { verbose: false, max_iter: 200, ..DefaultSettings::default() };
    let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings).ok()?;
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {
            let x = &solver.solution.x;
            let c = Vector3::new(x[0], x[1], x[2]) * scale;
            // Re-measure the radius exactly at the centre found, in the offsets' units.
            let r = hs.iter().map(|(h, b)| b - h.dot(&c)).fold(f64::INFINITY, f64::min);
            Some((c, r))
        }
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            Some((Vector3::zeros(), -scale))
        }
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cube_halfspaces(shift: Vector3<f64>) -> (Vec<Vector3<f64>>, Vec<f64>) {
        let mut n = Vec::new();
        let mut b = Vec::new();
        for k in 0..3 {
            for s in [-1.0, 1.0] {
                let mut e = Vector3::zeros();
                e[k] = s;
                n.push(e);
                b.push(1.0 + e.dot(&shift));
            }
        }
        (n, b)
    }

    #[test]
    fn cube_around_the_origin() {
        let (n, b) = cube_halfspaces(Vector3::zeros());
        let (p, x0) = intersect_halfspaces(&n, &b).expect("cube");
        assert_eq!(x0, Vector3::zeros());
        assert_eq!(p.vertices.len(), 8);
        assert_eq!(p.faces.len(), 6);
        assert!(p.faces.iter().all(|f| f.len() == 4));
        for v in &p.vertices {
            assert!(v.iter().all(|c| (c.abs() - 1.0).abs() < 1e-9), "{v}");
        }
    }

    #[test]
    fn shifted_cube_needs_the_chebyshev_centre() {
        let shift = Vector3::new(3.0, -2.0, 5.0);
        let (n, b) = cube_halfspaces(shift);
        let (p, x0) = intersect_halfspaces(&n, &b).expect("cube");
        assert!((x0 - shift).norm() < 1e-5, "{x0}");
        assert_eq!(p.vertices.len(), 8);
        for v in &p.vertices {
            assert!((v - shift).iter().all(|c| (c.abs() - 1.0).abs() < 1e-7), "{v}");
        }
        // Faces are outward.
        for f in &p.faces {
            let (nrm, off) = p.face_plane(f).expect("face");
            assert!(nrm.dot(&shift) < off);
        }
    }

    /// The volume `p`'s faces enclose (the divergence theorem, fans from each face's first
    /// corner).
    fn enclosed_volume(p: &Polytope3) -> f64 {
        p.faces
            .iter()
            .flat_map(|f| (1..f.len() - 1).map(move |k| (f[0], f[k], f[k + 1])))
            .map(|(a, b, c)| p.vertices[a].dot(&p.vertices[b].cross(&p.vertices[c])) / 6.0)
            .sum()
    }

    /// Welding and dropping straight corners keep the polytope inside the exact one and close
    /// to it: the cube's faces, each again three times tilted by 1e-7 (creases and corners
    /// 1e-7 apart), a corner cut 1e-8 deep (three corners 2e-8 apart, welded), and the face
    /// x = 1 tilted by 1e-7 over z > 0 (its corners (1, ±1, 0) lie 5e-8 from the edges beside
    /// them). Every vertex is inside every halfspace (within the 1e-8 to which near-identical
    /// halfspaces are merged first), each cube corner keeps a vertex within 1e-5, the surface
    /// is closed (each edge once each way) without a face under 1e-8 in area, and the volume is
    /// 8 within 1e-5. (The slivers of real slices: `tests/render_cli.rs`.)
    #[test]
    fn welding_keeps_the_polytope_inside_and_close_to_the_exact_one() {
        let (mut n, mut b) = cube_halfspaces(Vector3::zeros());
        for k in 0..6 {
            for (j, axis) in [
                Vector3::new(1.0, 2.0, 3.0),
                Vector3::new(-3.0, 1.0, 2.0),
                Vector3::new(2.0, -3.0, 1.0),
            ]
            .iter()
            .enumerate()
            {
                let tilt = axis.cross(&n[k]) * 1e-7;
                n.push((n[k] + tilt).normalize());
                b.push(1.0 + 1e-9 * j as f64);
            }
        }
        n.push(Vector3::new(1.0, 1.0, 1.0).normalize());
        b.push(3f64.sqrt() - 1e-8);
        n.push(Vector3::new(1.0, 0.0, 1e-7));
        b.push(1.0);
        let (p, _) = intersect_halfspaces(&n, &b).expect("a cube");
        for v in &p.vertices {
            assert!(n.iter().zip(&b).all(|(n, b)| n.dot(v) <= b + 1e-8), "{v} is outside");
        }
        for corner in
            (0..8).map(|i| Vector3::from_fn(|k, _| if i >> k & 1 == 1 { 1.0 } else { -1.0 }))
        {
            let nearest =
                p.vertices.iter().map(|v| (v - corner).norm()).fold(f64::INFINITY, f64::min);
            assert!(nearest < 1e-5, "corner {corner}: nearest vertex {nearest:e} away");
        }
        let mut edges = std::collections::HashMap::new();
        for f in &p.faces {
            let (a, rest) = (p.vertices[f[0]], &f[1..]);
            let area: Vector3<f64> = rest
                .windows(2)
                .map(|w| (p.vertices[w[0]] - a).cross(&(p.vertices[w[1]] - a)))
                .sum();
            assert!(area.norm() / 2.0 > 1e-8, "a sliver face {f:?}");
            for k in 0..f.len() {
                *edges.entry((f[k], f[(k + 1) % f.len()])).or_insert(0) += 1;
            }
        }
        assert!(edges.iter().all(|(&(a, b), &c)| c == 1 && edges.get(&(b, a)) == Some(&1)));
        let volume = enclosed_volume(&p);
        assert!((volume - 8.0).abs() < 1e-5, "volume {volume}");
    }

    /// A thin slab |x|, |y| ≤ 1, |z| ≤ t keeps its 8 corners however thin (the
    /// straight-corner rule had taken a corner's twin across the slab for a point on an edge:
    /// at t = 2e-6 a tetrahedron was left, at 1e-6 a flat triangle listed both ways round and
    /// returned as a polytope; found by a review), and its volume is 8t.
    #[test]
    fn thin_slabs_keep_their_two_sides() {
        for t in [1e-5, 5e-6, 2e-6, 1.5e-6, 1e-6, 6e-7, 1e-7] {
            let (n, mut b) = cube_halfspaces(Vector3::zeros());
            b[4] = t;
            b[5] = t;
            let (p, _) = intersect_halfspaces(&n, &b).unwrap_or_else(|e| panic!("t = {t}: {e}"));
            // Its faces squares, or below t = 1e-6 of the width some as their two triangles.
            assert_eq!(p.vertices.len(), 8, "t = {t}: {p:?}");
            assert!((6..=12).contains(&p.faces.len()), "t = {t}: {p:?}");
            let volume = enclosed_volume(&p);
            assert!((volume - 8.0 * t).abs() < 1e-6 * 8.0 * t, "t = {t}: volume {volume}");
        }
    }

    #[test]
    fn empty_and_unbounded_are_reasons() {
        let n = vec![Vector3::x(), -Vector3::x(), Vector3::y(), -Vector3::y(), Vector3::z()];
        let b = vec![1.0, -2.0, 1.0, 1.0, 1.0];
        assert!(intersect_halfspaces(&n, &b).is_err());
        let b = vec![1.0, 1.0, 1.0, 1.0, 1.0];
        assert!(intersect_halfspaces(&n, &b).is_err());
        assert!(intersect_halfspaces(&[], &[]).is_err());
    }

    #[test]
    fn obj_text_counts() {
        let (n, b) = cube_halfspaces(Vector3::zeros());
        let (p, _) = intersect_halfspaces(&n, &b).expect("cube");
        let obj = p.to_obj("cube");
        assert_eq!(obj.lines().filter(|l| l.starts_with("v ")).count(), 8);
        assert_eq!(obj.lines().filter(|l| l.starts_with("f ")).count(), 6);
    }
}
