//! A d-dimensional Quickhull (Barber, Dobkin & Huhdanpaa 1996), written for grasp wrench spaces.
//!
//! The hull is generic over the dimension `D` (2 ≤ D ≤ 8; the grasp wrench space uses 6) and
//! returns simplicial facets: a facet of the true hull that holds more than `D` points is
//! returned as several simplices sharing one hyperplane (as Qhull's `Qt`). ε and the volume do
//! not depend on how a flat facet is triangulated.
//!
//! # Robustness
//!
//! Grasp wrench sets are highly degenerate: a palm lying flat on a face gives many contacts with
//! one normal, whose wrenches lie on common flats and hyperplanes. The construction handles this
//! in layers, all with tolerances relative to the point set's scale `s` (the largest coordinate
//! distance from the centroid):
//!
//! 1. **Centering and merging.** Points are shifted to their centroid; points within
//!    [`HullOptions::merge_tol`]·s (max-norm) of an earlier point are merged into it.
//! 2. **Rank first.** The affine rank is measured by greedy Gram–Schmidt with
//!    [`HullOptions::rank_tol`]·s; a rank below `D` is [`HullError::RankDeficient`] (with the
//!    rank), never a flat "hull" with a tiny volume. The same greedy pass picks the initial
//!    simplex (the points that span the most).
//! 3. **Coplanar points count as inside.** A point is outside a facet only when it lies more
//!    than `coplanar_tol`·s beyond it, and a facet is visible from a new apex only by the same
//!    margin. Points within the margin are dropped, so no sliver facets are ever built on
//!    near-coplanar points; neighbouring facets may then meet at a dihedral angle that is flat
//!    up to the margin, which is harmless (they are triangles of one flat facet).
//! 4. **Validation.** After the construction every facet's neighbours are checked to point back
//!    across a shared ridge (the boundary is a closed pseudo-manifold), every ridge is convex
//!    within `valid_tol`·s, every input point satisfies every facet within `valid_tol`·s, and
//!    the facets' area vectors sum to zero (a closed surface, covered once).
//! 5. **Joggle as a last resort.** If a construction fails or does not validate, it is retried
//!    on a copy of the points joggled by a tiny deterministic uniform perturbation of
//!    `joggle`·s (then ×10, up to four retries). The facets of a joggled hull are then
//!    re-measured on the *original* points: each facet's offset is the support value
//!    max_i n·x_i of the original points (so every facet supports the original set exactly),
//!    and the volume is the sum of the simplices' signed volumes in original coordinates.
//!    [`Hull::joggle`] reports the joggle used (0 almost always).
//!
//! A new facet's plane is the combination of the two facet planes that meet at its horizon
//! ridge (`rotated_plane`), not a Gram–Schmidt of its vertices, whenever that combination
//! holds the vertices as closely as a plane computed from them would. It is cheaper (the
//! hull of grasp 2's 96 wrenches builds in 5.1 ms instead of 8.4 ms) and stays defined on
//! sliver facets whose vertices are too nearly dependent for Gram–Schmidt.
//!
//! Whatever the route, the returned offsets are support values of the input points, so every
//! input point x satisfies `normal·x <= offset` up to rounding.
//!
//! Every loop is bounded: at most one insertion per input point, and the facet count is capped.
// `!(x > t)` is deliberate: it is also true for NaN.
// Index loops are the clearest form of the small dense linear algebra here.
#![allow(clippy::neg_cmp_op_on_partial_ord, clippy::needless_range_loop)]

use nalgebra::SVector;
use rand::{Rng, SeedableRng};

/// Why a hull could not be built. A value, never a panic.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum HullError {
    /// Fewer than `D + 1` distinct points.
    #[error("too few points: {got} distinct, a {dim}-D hull needs at least {need}")]
    TooFewPoints {
        /// Distinct points given.
        got: usize,
        /// Points needed (`D + 1`).
        need: usize,
        /// The dimension.
        dim: usize,
    },
    /// The points span an affine subspace of dimension `rank < D`.
    #[error("points span only {rank} of {dim} dimensions")]
    RankDeficient {
        /// The affine rank found.
        rank: usize,
        /// The dimension.
        dim: usize,
    },
    /// A coordinate is NaN or infinite.
    #[error("point {0} has a non-finite coordinate")]
    NonFinite(usize),
    /// The dimension is outside 2..=8.
    #[error("unsupported hull dimension {0} (2 to 8 supported)")]
    Dimension(usize),
    /// The hull would have more than `limit` facets ([`HullOptions::max_facets`]): the build
    /// stops at once (a joggled retry would be no smaller).
    #[error("the hull exceeds the facet budget of {limit} facets")]
    TooManyFacets {
        /// The facet budget.
        limit: usize,
    },
    /// The construction failed even after joggling (should not happen; reported, not hidden).
    #[error("numerical failure: {0}")]
    Numerical(String),
}

/// Tolerances of the hull construction, all relative to the scale of the point set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HullOptions {
    /// Points closer than this (max-norm) are merged. Default 1e-13.
    pub merge_tol: f64,
    /// A point farther than this from the affine span of the others raises the rank. Default 1e-10.
    pub rank_tol: f64,
    /// A point is outside a facet (and a facet visible) only beyond this margin. Default 1e-12.
    pub coplanar_tol: f64,
    /// Tolerance of the final validation (points inside, convex ridges). Default 1e-9.
    pub valid_tol: f64,
    /// First joggle tried when the plain construction fails. Default 1e-10.
    pub joggle: f64,
    /// Allow joggled retries at all. Default true.
    pub allow_joggle: bool,
    /// Skip the plain attempt and start with the joggled ones (for testing the fallback).
    /// Default false.
    pub always_joggle: bool,
    /// The most facets (working ones included) a construction may create before it stops with
    /// [`HullError::TooManyFacets`]. Default [`DEFAULT_MAX_FACETS`].
    pub max_facets: usize,
}

/// The default facet budget, counting every facet a construction creates: 1 to 1.2 GB. A
/// 20-contact set with 64-edge pyramids fits (1.3 million facets in its hull, 15 s); a 50-contact
/// one (3.3 GB, 80 s without the budget) stops after about 15 s. The paper's grasps have about
/// ten thousand.
pub const DEFAULT_MAX_FACETS: usize = 8_000_000;

impl Default for HullOptions {
    fn default() -> Self {
        HullOptions {
            merge_tol: 1e-13,
            rank_tol: 1e-10,
            coplanar_tol: 1e-12,
            valid_tol: 1e-9,
            joggle: 1e-10,
            allow_joggle: true,
            always_joggle: false,
            max_facets: DEFAULT_MAX_FACETS,
        }
    }
}

/// A facet's hyperplane: points x on the hull satisfy `normal·x <= offset`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Facet<const D: usize> {
    /// Unit outward normal.
    pub normal: SVector<f64, D>,
    /// Offset: the support value of the hull in the direction `normal`.
    pub offset: f64,
}

/// The convex hull of a point set in D dimensions. `Send + Sync`; building one allocates only
/// its own buffers, so many can be built in parallel.
#[derive(Debug, Clone)]
pub struct Hull<const D: usize> {
    facets: Vec<Facet<D>>,
    simplices: Vec<[usize; D]>,
    neighbors: Vec<[usize; D]>,
    vertices: Vec<usize>,
    volume: f64,
    joggle: f64,
    attempts: usize,
}

const NONE: u32 = u32::MAX;

/// How closely (× scale) a plane built from its neighbours must hold a new facet's vertices to
/// be kept ([`rotated_plane`]): as close as a plane computed from the vertices gets them.
pub(crate) const PLANE_TOLERANCE: f64 = 1e-15;

/// Affine rank of a point set: the dimension of the smallest affine subspace that holds every
/// point within `tol` (absolute distance), found by greedy Gram–Schmidt (each step adds the
/// point farthest from the span of the points chosen so far). 0 for one point or none.
pub fn rank<const D: usize>(points: &[SVector<f64, D>], tol: f64) -> usize {
    greedy_simplex(points, tol).0.len().saturating_sub(1)
}

/// The affine span of `points` as [`rank`] measures it with `tol`: one of the points and an
/// orthonormal basis of the span's directions (`rank` vectors); `None` when there are no points.
pub fn affine_span<const D: usize>(
    points: &[SVector<f64, D>],
    tol: f64,
) -> Option<(SVector<f64, D>, Vec<SVector<f64, D>>)> {
    let (chosen, basis) = greedy_simplex(points, tol);
    Some((points[*chosen.first()?], basis))
}

/// A unit vector orthogonal to the affine span of `points` (span measured as in [`rank`] with
/// `tol`), or `None` when the points span all D dimensions (or there are none).
pub fn complement_normal<const D: usize>(
    points: &[SVector<f64, D>],
    tol: f64,
) -> Option<SVector<f64, D>> {
    let (chosen, basis) = greedy_simplex(points, tol);
    if chosen.is_empty() || basis.len() >= D {
        return None;
    }
    orthogonal_to(&basis)
}

/// A unit vector orthogonal to the orthonormal vectors `basis` (fewer than D): the coordinate
/// axis least represented in it, orthogonalised twice.
pub(crate) fn orthogonal_to<const D: usize>(basis: &[SVector<f64, D>]) -> Option<SVector<f64, D>> {
    let mut best = SVector::<f64, D>::zeros();
    let mut best_n = -1.0;
    for k in 0..D {
        let mut r = SVector::<f64, D>::zeros();
        r[k] = 1.0;
        for _ in 0..2 {
            for q in basis {
                r -= q * q.dot(&r);
            }
        }
        let n = r.norm_squared();
        if n > best_n {
            best_n = n;
            best = r;
        }
    }
    let n = best.norm();
    (n > 0.0).then(|| best / n)
}

/// Greedy simplex: indices of up to D+1 points, each the farthest from the affine span of the
/// previous ones, stopping when the farthest is within `tol`; and the orthonormal basis of the
/// span (one vector per point after the first). Each point's residual against the span is kept
/// and reduced by each new basis vector (modified Gram–Schmidt), so a step costs one projection
/// per point.
#[allow(clippy::type_complexity)]
fn greedy_simplex<const D: usize>(
    points: &[SVector<f64, D>],
    tol: f64,
) -> (Vec<usize>, Vec<SVector<f64, D>>) {
    if points.is_empty() {
        return (Vec::new(), Vec::new());
    }
    let centroid =
        points.iter().fold(SVector::<f64, D>::zeros(), |a, p| a + p) / points.len() as f64;
    // Start with the point farthest from the centroid.
    let mut first = 0;
    let mut best = -1.0;
    for (i, p) in points.iter().enumerate() {
        let d = (p - centroid).norm_squared();
        if d > best {
            best = d;
            first = i;
        }
    }
    let mut residual: Vec<SVector<f64, D>> = points.iter().map(|p| p - points[first]).collect();
    let mut chosen = vec![first];
    let mut basis: Vec<SVector<f64, D>> = Vec::with_capacity(D);
    while chosen.len() < D + 1 {
        let mut best_i = usize::MAX;
        let mut best_n = -1.0;
        for (i, r) in residual.iter().enumerate() {
            let n = r.norm_squared();
            if n > best_n {
                best_n = n;
                best_i = i;
            }
        }
        if best_i == usize::MAX || best_n.sqrt() <= tol {
            break;
        }
        // Re-orthogonalise once against the whole basis for accuracy.
        let mut r = residual[best_i];
        for q in &basis {
            r -= q * q.dot(&r);
        }
        let n = r.norm();
        if n <= tol || !n.is_finite() {
            break;
        }
        let q = r / n;
        for r in &mut residual {
            *r -= q * q.dot(r);
        }
        basis.push(q);
        chosen.push(best_i);
    }
    (chosen, basis)
}

/// Unit normal and offset of the hyperplane through `verts`, oriented so that `interior` is on
/// the negative side. `None` when the vertices are (numerically) degenerate.
fn hyperplane<const D: usize>(
    verts: &[SVector<f64, D>; D],
    interior: &SVector<f64, D>,
) -> Option<(SVector<f64, D>, f64)> {
    let base = verts[0];
    let mut basis: [SVector<f64, D>; D] = [SVector::zeros(); D];
    let mut nb = 0;
    for v in verts.iter().skip(1) {
        let e = v - base;
        let en = e.norm();
        let mut r = e;
        for q in basis.iter().take(nb) {
            r -= q * q.dot(&r);
        }
        let mut rn = r.norm();
        // "Twice is enough": re-orthogonalise when the first pass cancelled a lot.
        if rn < 0.7 * en {
            for q in basis.iter().take(nb) {
                r -= q * q.dot(&r);
            }
            rn = r.norm();
        }
        if !(rn > 1e-14 * en) || !(rn > 0.0) {
            return None;
        }
        basis[nb] = r / rn;
        nb += 1;
    }
    // The normal: the coordinate axis least represented in the basis (largest 1 − Σ q_k²),
    // orthogonalised twice.
    let mut k_best = 0;
    let mut w_best = f64::INFINITY;
    for k in 0..D {
        let w: f64 = basis.iter().take(nb).map(|q| q[k] * q[k]).sum();
        if w < w_best {
            w_best = w;
            k_best = k;
        }
    }
    let mut best = SVector::<f64, D>::zeros();
    best[k_best] = 1.0;
    for _ in 0..2 {
        for q in basis.iter().take(nb) {
            best -= q * q.dot(&best);
        }
    }
    let n = best.norm();
    if !(n > 1e-3) {
        return None;
    }
    let mut normal = best / n;
    let mut offset = verts.iter().map(|v| normal.dot(v)).sum::<f64>() / D as f64;
    if normal.dot(interior) > offset {
        normal = -normal;
        offset = -offset;
    }
    if !(offset - normal.dot(interior) > 0.0) {
        return None;
    }
    Some((normal, offset))
}

/// The hyperplane through a horizon ridge and the new apex `p`, as the combination of the two
/// planes that meet at the ridge: `visible` (a facet `p` lies beyond) and `hidden` (one it does
/// not), each an outward unit normal and offset. Every plane through the ridge is a combination
/// of those two, and n = b·n_hidden − a·n_visible with a = n_hidden·p − d_hidden (≤ about 0)
/// and b = n_visible·p − d_visible > 0 is the one through `p`: a positive combination of two
/// outward normals, so nothing cancels. In 6-D it costs some 150 flops with the check below,
/// against some 1 000 for [`hyperplane`]'s Gram–Schmidt, and it stays well defined when the new
/// facet's vertices are nearly dependent (a sliver), where [`hyperplane`] gives up.
///
/// `None` unless the plane holds every vertex of `verts` to within `tol` and has `interior` on
/// its negative side: then the caller computes the plane from the vertices.
#[inline]
pub(crate) fn rotated_plane<const D: usize>(
    visible: (&SVector<f64, D>, f64),
    hidden: (&SVector<f64, D>, f64),
    p: &SVector<f64, D>,
    verts: [&SVector<f64, D>; D],
    interior: &SVector<f64, D>,
    tol: f64,
) -> Option<(SVector<f64, D>, f64)> {
    let a = hidden.0.dot(p) - hidden.1;
    let b = visible.0.dot(p) - visible.1;
    let m = hidden.0 * b - visible.0 * a;
    let nm = m.norm();
    if !(nm > 0.0) {
        return None;
    }
    let n = m / nm;
    let t: [f64; D] = verts.map(|v| n.dot(v));
    let d = t.iter().sum::<f64>() / D as f64;
    let fits = t.iter().all(|ti| (ti - d).abs() <= tol);
    (fits && n.dot(interior) < d).then_some((n, d))
}

/// Determinant of a small square matrix by LU with partial pivoting.
fn det<const D: usize>(mut m: [[f64; D]; D]) -> f64 {
    let mut d = 1.0;
    for c in 0..D {
        let mut p = c;
        for r in c + 1..D {
            if m[r][c].abs() > m[p][c].abs() {
                p = r;
            }
        }
        if m[p][c] == 0.0 {
            return 0.0;
        }
        if p != c {
            m.swap(p, c);
            d = -d;
        }
        d *= m[c][c];
        for r in c + 1..D {
            let f = m[r][c] / m[c][c];
            for k in c..D {
                m[r][k] -= f * m[c][k];
            }
        }
    }
    d
}

/// Signed volume × D! of the simplex (apex, verts).
fn simplex_det<const D: usize>(verts: &[SVector<f64, D>; D], apex: &SVector<f64, D>) -> f64 {
    let mut m = [[0.0; D]; D];
    for (j, v) in verts.iter().enumerate() {
        for i in 0..D {
            m[i][j] = v[i] - apex[i];
        }
    }
    det(m)
}

fn factorial(d: usize) -> f64 {
    (1..=d).map(|k| k as f64).product()
}

struct WorkFacet<const D: usize> {
    verts: [u32; D],
    nbr: [u32; D],
    normal: SVector<f64, D>,
    offset: f64,
    outside: Vec<u32>,
    furthest: u32,
    furthest_dist: f64,
    alive: bool,
    mark: u32,
}

impl<const D: usize> WorkFacet<D> {
    /// A live facet with no outside points yet.
    fn new(verts: [u32; D], nbr: [u32; D], normal: SVector<f64, D>, offset: f64) -> Self {
        WorkFacet {
            verts,
            nbr,
            normal,
            offset,
            outside: Vec::new(),
            furthest: NONE,
            furthest_dist: 0.0,
            alive: true,
            mark: 0,
        }
    }
}

/// A failed construction attempt (the reason is reported if every retry fails).
struct Failure(String);

/// A copy of `points` with every coordinate moved by a deterministic uniform perturbation in
/// `[-amplitude, amplitude]` (seeded by `attempt`, so a retry is reproducible): points in
/// general position for a construction that failed on exact coplanarities.
pub(crate) fn joggled<const D: usize>(
    points: &[SVector<f64, D>],
    amplitude: f64,
    attempt: u32,
) -> Vec<SVector<f64, D>> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0x6a09e667 + u64::from(attempt));
    points.iter().map(|p| p.map(|c| c + amplitude * rng.random_range(-1.0..=1.0))).collect()
}

/// Why a construction stopped: a numerical failure (a joggled retry may succeed), or the facet
/// budget (no retry helps).
enum Stop {
    Failed(Failure),
    TooManyFacets,
}

impl From<Failure> for Stop {
    fn from(f: Failure) -> Stop {
        Stop::Failed(f)
    }
}

impl<const D: usize> Hull<D> {
    /// Builds the hull of `points` with the default [`HullOptions`].
    pub fn new(points: &[SVector<f64, D>]) -> Result<Hull<D>, HullError> {
        Self::with_options(points, &HullOptions::default())
    }

    /// Builds the hull of `points` with the given tolerances.
    pub fn with_options(
        points: &[SVector<f64, D>],
        opt: &HullOptions,
    ) -> Result<Hull<D>, HullError> {
        if !(2..=8).contains(&D) {
            return Err(HullError::Dimension(D));
        }
        if let Some(i) = points.iter().position(|p| p.iter().any(|c| !c.is_finite())) {
            return Err(HullError::NonFinite(i));
        }
        if points.len() > (u32::MAX as usize) / 2 {
            return Err(HullError::Numerical("too many points".into()));
        }
        if points.len() < D + 1 {
            return Err(HullError::TooFewPoints { got: points.len(), need: D + 1, dim: D });
        }
        let centroid =
            points.iter().fold(SVector::<f64, D>::zeros(), |a, p| a + p) / points.len() as f64;
        let centered: Vec<SVector<f64, D>> = points.iter().map(|p| p - centroid).collect();
        let scale = centered.iter().map(|p| p.amax()).fold(0.0, f64::max);
        if !(scale > 0.0) {
            return Err(HullError::RankDeficient { rank: 0, dim: D });
        }
        // 1. Merge near-duplicates: sort by the first coordinate and sweep a window.
        let merge = opt.merge_tol * scale;
        let mut order: Vec<usize> = (0..centered.len()).collect();
        order.sort_by(|&a, &b| centered[a][0].total_cmp(&centered[b][0]));
        let mut keep = vec![true; centered.len()];
        for (k, &i) in order.iter().enumerate() {
            if !keep[i] {
                continue;
            }
            for &j in &order[k + 1..] {
                if centered[j][0] - centered[i][0] > merge {
                    break;
                }
                if keep[j] && (centered[j] - centered[i]).amax() <= merge {
                    keep[j] = false;
                }
            }
        }
        let index: Vec<usize> = (0..centered.len()).filter(|&i| keep[i]).collect();
        let pts: Vec<SVector<f64, D>> = index.iter().map(|&i| centered[i]).collect();
        if pts.len() < D + 1 {
            return Err(HullError::TooFewPoints { got: pts.len(), need: D + 1, dim: D });
        }
        // 2. Rank and initial simplex.
        let (simplex, _) = greedy_simplex(&pts, opt.rank_tol * scale);
        if simplex.len() < D + 1 {
            return Err(HullError::RankDeficient { rank: simplex.len().saturating_sub(1), dim: D });
        }
        // 3.–5. Construction, validation, joggled retries.
        let mut joggle = 0.0;
        let mut last = String::new();
        let attempts = if opt.allow_joggle { 5 } else { 1 };
        let start = usize::from(opt.always_joggle && opt.allow_joggle);
        for attempt in start..attempts {
            let work: Vec<SVector<f64, D>> = if attempt == 0 {
                pts.clone()
            } else {
                joggle = opt.joggle * 10f64.powi(attempt as i32 - 1);
                joggled(&pts, joggle * scale, attempt as u32)
            };
            match construct(
                &work,
                &simplex,
                opt.coplanar_tol * scale,
                PLANE_TOLERANCE * scale,
                opt.max_facets,
            ) {
                Ok(facets) => {
                    match finish(
                        points, &centroid, &index, &work, &pts, &simplex, facets, opt, scale,
                        joggle,
                    ) {
                        Ok(h) => return Ok(Hull { attempts: attempt + 1 - start, ..h }),
                        Err(Failure(m)) => last = m,
                    }
                }
                Err(Stop::Failed(Failure(m))) => last = m,
                Err(Stop::TooManyFacets) => {
                    return Err(HullError::TooManyFacets { limit: opt.max_facets })
                }
            }
        }
        Err(HullError::Numerical(last))
    }

    /// The facets (simplicial: a flat facet of the true hull appears as several simplices).
    pub fn facets(&self) -> &[Facet<D>] {
        &self.facets
    }

    /// The vertices of each facet, as indices into the input points (parallel to [`Self::facets`]).
    pub fn simplices(&self) -> &[[usize; D]] {
        &self.simplices
    }

    /// For each facet, the facet across the ridge opposite each of its vertices (indices into
    /// [`Self::facets`]; parallel to [`Self::simplices`]).
    pub fn neighbors(&self) -> &[[usize; D]] {
        &self.neighbors
    }

    /// The hull's D-dimensional volume.
    pub fn volume(&self) -> f64 {
        self.volume
    }

    /// The hull's vertices, as sorted indices into the input points.
    pub fn vertices(&self) -> &[usize] {
        &self.vertices
    }

    /// The relative joggle the construction needed (0 when the plain construction succeeded).
    pub fn joggle(&self) -> f64 {
        self.joggle
    }

    /// How many constructions the hull took: 1 when the first one validated, more when it was
    /// rebuilt on joggled points (each rebuild costs a full construction).
    pub fn attempts(&self) -> usize {
        self.attempts
    }

    /// Whether `x` satisfies every facet within `tol`: `normal·x <= offset + tol`.
    pub fn contains(&self, x: &SVector<f64, D>, tol: f64) -> bool {
        self.facets.iter().all(|f| f.normal.dot(x) <= f.offset + tol)
    }

    /// The facet nearest to `x` from inside (smallest `offset − normal·x`), with that distance.
    /// Negative when `x` is outside that facet.
    pub fn nearest_facet(&self, x: &SVector<f64, D>) -> Option<(usize, f64)> {
        let mut best: Option<(usize, f64)> = None;
        for (i, f) in self.facets.iter().enumerate() {
            let d = f.offset - f.normal.dot(x);
            if best.is_none_or(|(_, b)| d < b) {
                best = Some((i, d));
            }
        }
        best
    }
}

/// Quickhull on `pts` (already centered), starting from `simplex`, creating at most
/// `max_facets` facets. Points within `eps` of a facet are coplanar; a new facet's plane is
/// [`rotated_plane`]'s when it holds the vertices within `plane_tol`.
fn construct<const D: usize>(
    pts: &[SVector<f64, D>],
    simplex: &[usize],
    eps: f64,
    plane_tol: f64,
    max_facets: usize,
) -> Result<Vec<WorkFacet<D>>, Stop> {
    let interior =
        simplex.iter().fold(SVector::<f64, D>::zeros(), |a, &i| a + pts[i]) / (D + 1) as f64;
    let mut facets: Vec<WorkFacet<D>> = Vec::with_capacity(64);
    // Initial simplex: facet k omits simplex[k]; the ridge opposite simplex[j] in it is shared
    // with facet j.
    for k in 0..=D {
        let mut verts = [0u32; D];
        let mut nbr = [0u32; D];
        let mut n = 0;
        for j in 0..=D {
            if j != k {
                verts[n] = simplex[j] as u32;
                nbr[n] = j as u32;
                n += 1;
            }
        }
        let vs: [SVector<f64, D>; D] = std::array::from_fn(|i| pts[verts[i] as usize]);
        let (normal, offset) = hyperplane(&vs, &interior)
            .ok_or_else(|| Failure("degenerate initial simplex".into()))?;
        facets.push(WorkFacet::new(verts, nbr, normal, offset));
    }
    let mut is_simplex = vec![false; pts.len()];
    for &i in simplex {
        is_simplex[i] = true;
    }
    for (i, p) in pts.iter().enumerate() {
        if !is_simplex[i] {
            // A point within `eps` of every facet it is beyond is inside the hull to tolerance.
            assign(&mut facets, 0..D + 1, i as u32, p, eps);
        }
    }
    let mut stack: Vec<u32> =
        (0..=D as u32).filter(|&f| !facets[f as usize].outside.is_empty()).collect();
    let mut visible: Vec<u32> = Vec::new();
    let mut horizon: Vec<(u32, usize, u32)> = Vec::new();
    // The sub-ridges of the new facets: (sorted vertex indices, padded with NONE; facet; slot).
    let mut links: Vec<([u32; 8], u32, usize)> = Vec::new();
    let mut table: Vec<u32> = Vec::new();
    let mut moved: Vec<u32> = Vec::new();
    let mut mark = 0u32;
    let mut iterations = 0usize;
    while let Some(f) = stack.pop() {
        let fu = f as usize;
        if !facets[fu].alive || facets[fu].outside.is_empty() {
            continue;
        }
        iterations += 1;
        if iterations > pts.len() + 1 {
            return Err(Failure("too many insertions".into()).into());
        }
        let apex = facets[fu].furthest;
        let p = pts[apex as usize];
        // Visible set by breadth-first search; horizon ridges on the way.
        mark += 2;
        let (vis_mark, hid_mark) = (mark, mark + 1);
        visible.clear();
        horizon.clear();
        visible.push(f);
        facets[fu].mark = vis_mark;
        let mut k = 0;
        while k < visible.len() {
            let v = visible[k];
            k += 1;
            for i in 0..D {
                let nb = facets[v as usize].nbr[i];
                if nb == NONE {
                    return Err(Failure("unlinked facet".into()).into());
                }
                let nbf = &mut facets[nb as usize];
                if nbf.mark == vis_mark {
                    continue;
                }
                if nbf.mark != hid_mark {
                    if nbf.normal.dot(&p) - nbf.offset > eps {
                        nbf.mark = vis_mark;
                        visible.push(nb);
                        continue;
                    }
                    nbf.mark = hid_mark;
                }
                horizon.push((v, i, nb));
            }
        }
        // New facets: apex + each horizon ridge.
        let first_new = facets.len();
        if first_new + horizon.len() > max_facets {
            return Err(Stop::TooManyFacets);
        }
        links.clear();
        for &(v, i, nb) in &horizon {
            let old = &facets[v as usize];
            let mut verts = [0u32; D];
            verts[0] = apex;
            let mut n = 1;
            for (j, &x) in old.verts.iter().enumerate() {
                if j != i {
                    verts[n] = x;
                    n += 1;
                }
            }
            verts[1..].sort_unstable();
            let vs: [SVector<f64, D>; D] = std::array::from_fn(|j| pts[verts[j] as usize]);
            let (seen, behind) = (&facets[v as usize], &facets[nb as usize]);
            let (normal, offset) = rotated_plane(
                (&seen.normal, seen.offset),
                (&behind.normal, behind.offset),
                &p,
                vs.each_ref(),
                &interior,
                plane_tol,
            )
            .or_else(|| hyperplane(&vs, &interior))
            .ok_or_else(|| Failure("degenerate new facet".into()))?;
            let id = facets.len() as u32;
            // Re-link the horizon neighbour to the new facet.
            let nbf = &mut facets[nb as usize];
            let slot = nbf
                .nbr
                .iter()
                .position(|&x| x == v)
                .ok_or_else(|| Failure("broken ridge".into()))?;
            nbf.nbr[slot] = id;
            let mut nbr = [NONE; D];
            nbr[0] = nb;
            for j in 1..D {
                let mut key = [NONE; 8];
                let mut n = 0;
                for (jj, &x) in verts.iter().enumerate().skip(1) {
                    if jj != j {
                        key[n] = x;
                        n += 1;
                    }
                }
                links.push((key, id, j));
            }
            facets.push(WorkFacet::new(verts, nbr, normal, offset));
        }
        // Link the new facets with each other across their sub-ridges (each exactly twice).
        let closed = super::pairing::pair_equal(
            &links,
            |l| &l.0,
            &mut table,
            |a, b| {
                let ((_, fa, sa), (_, fb, sb)) = (links[a], links[b]);
                facets[fa as usize].nbr[sa] = fb;
                facets[fb as usize].nbr[sb] = fa;
            },
        );
        if !closed {
            return Err(Failure("the horizon is not a closed manifold".into()).into());
        }
        // Retire the visible facets and hand their outside points to the new facets.
        moved.clear();
        for &v in &visible {
            let vf = &mut facets[v as usize];
            vf.alive = false;
            moved.append(&mut vf.outside);
            vf.outside = Vec::new();
        }
        let last_new = facets.len();
        for &q in &moved {
            if q == apex {
                continue;
            }
            let qp = pts[q as usize];
            if !assign(&mut facets, first_new..last_new, q, &qp, eps) {
                // Not outside a new facet: check the horizon facets too before dropping it.
                for hi in 0..horizon.len() {
                    let nb = horizon[hi].2 as usize;
                    if assign(&mut facets, nb..nb + 1, q, &qp, eps) {
                        if facets[nb].outside.len() == 1 {
                            stack.push(nb as u32);
                        }
                        break;
                    }
                }
            }
        }
        for id in first_new..last_new {
            if !facets[id].outside.is_empty() {
                stack.push(id as u32);
            }
        }
    }
    Ok(facets)
}

/// Puts point `q` in the outside set of the first facet in `range` it lies beyond by more than
/// `eps`. Returns false if there is none.
fn assign<const D: usize>(
    facets: &mut [WorkFacet<D>],
    range: std::ops::Range<usize>,
    q: u32,
    p: &SVector<f64, D>,
    eps: f64,
) -> bool {
    for f in &mut facets[range] {
        if !f.alive {
            continue;
        }
        let d = f.normal.dot(p) - f.offset;
        if d > eps {
            f.outside.push(q);
            if d > f.furthest_dist || f.furthest == NONE {
                f.furthest_dist = d;
                f.furthest = q;
            }
            return true;
        }
    }
    false
}

/// After a joggle, a facet's normal is off the true facet's by about the joggle. The true facet
/// is the hyperplane through the original points that (nearly) attain the support `support` in
/// direction `n`: the points within `band` of it span it (greedy Gram–Schmidt, as [`rank`]
/// measures spans with `tol`). It is kept, with its support value, if those points span
/// exactly D−1 dimensions, lie on it within `tol`, it supports every point within `tol`, and it
/// is close to `n`. `near` is scratch space reused across facets.
fn refine_normal<const D: usize>(
    input: &[SVector<f64, D>],
    n: &SVector<f64, D>,
    support: f64,
    band: f64,
    tol: f64,
    near: &mut Vec<SVector<f64, D>>,
) -> Option<(SVector<f64, D>, f64)> {
    near.clear();
    near.extend(input.iter().filter(|x| n.dot(x) >= support - band));
    if near.len() < D {
        return None;
    }
    let (_, basis) = greedy_simplex(near, tol);
    if basis.len() != D - 1 {
        return None;
    }
    let mut m = orthogonal_to(&basis)?;
    if m.dot(n) < 0.0 {
        m = -m;
    }
    if m.dot(n) < 1.0 - 1e-6 {
        return None;
    }
    let (lo, hi) = near.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
        (lo.min(m.dot(x)), hi.max(m.dot(x)))
    });
    let top = input.iter().map(|x| m.dot(x)).fold(f64::NEG_INFINITY, f64::max);
    (hi - lo <= tol && top - hi <= tol).then_some((m, top))
}

/// Validates a construction and turns it into a [`Hull`] measured on the original points.
#[allow(clippy::too_many_arguments)]
fn finish<const D: usize>(
    input: &[SVector<f64, D>],
    centroid: &SVector<f64, D>,
    index: &[usize],
    work: &[SVector<f64, D>],
    pts: &[SVector<f64, D>],
    simplex: &[usize],
    facets: Vec<WorkFacet<D>>,
    opt: &HullOptions,
    scale: f64,
    joggle: f64,
) -> Result<Hull<D>, Failure> {
    let tol = opt.valid_tol * scale + 10.0 * joggle * scale;
    // Compact the live facets.
    let mut new_id = vec![NONE; facets.len()];
    let mut n_alive = 0u32;
    for (i, f) in facets.iter().enumerate() {
        if f.alive {
            new_id[i] = n_alive;
            n_alive += 1;
        }
    }
    let live: Vec<&WorkFacet<D>> = facets.iter().filter(|f| f.alive).collect();
    if live.len() < D + 1 {
        return Err(Failure("too few facets".into()));
    }
    // Topology and convexity.
    let mut nbrs: Vec<[usize; D]> = Vec::with_capacity(live.len());
    for (fi, f) in live.iter().enumerate() {
        let mut row = [0usize; D];
        for i in 0..D {
            let nb = f.nbr[i];
            if nb == NONE || !facets[nb as usize].alive {
                return Err(Failure("facet without a live neighbour".into()));
            }
            let g = &facets[nb as usize];
            let back =
                g.nbr.iter().filter(|&&x| x != NONE && new_id[x as usize] == fi as u32).count();
            if back != 1 {
                return Err(Failure("neighbour does not point back".into()));
            }
            // g shares all of f's vertices but f.verts[i], and has exactly one vertex not in f.
            let shared =
                f.verts.iter().enumerate().filter(|&(j, v)| j != i && g.verts.contains(v)).count();
            let mut extra = g.verts.iter().filter(|v| !f.verts.contains(v));
            let (Some(&apex), None) = (extra.next(), extra.next()) else {
                return Err(Failure("neighbours do not share a ridge".into()));
            };
            if shared != D - 1 || g.verts.contains(&f.verts[i]) {
                return Err(Failure("neighbours do not share a ridge".into()));
            }
            if f.normal.dot(&work[apex as usize]) - f.offset > tol {
                return Err(Failure("non-convex ridge".into()));
            }
            row[i] = new_id[nb as usize] as usize;
        }
        nbrs.push(row);
    }
    // Every point inside every facet; support offsets in original coordinates.
    let mut out_facets = Vec::with_capacity(live.len());
    let mut near = Vec::new();
    for f in &live {
        // One pass over the input: the support value, checked against the construction offset
        // (shifted back from centred coordinates).
        let hi = input.iter().map(|x| f.normal.dot(x)).fold(f64::NEG_INFINITY, f64::max);
        let built_offset = f.offset + f.normal.dot(centroid);
        if hi - built_offset > tol {
            return Err(Failure(format!("a point lies {:.3e} outside a facet", hi - built_offset)));
        }
        let refined = if joggle > 0.0 {
            refine_normal(input, &f.normal, hi, 100.0 * joggle * scale, tol, &mut near)
        } else {
            None
        };
        let (normal, offset) = refined.unwrap_or((f.normal, hi));
        out_facets.push(Facet { normal, offset });
    }
    // Volume from an interior point; closure of the surface.
    let interior_w =
        simplex.iter().fold(SVector::<f64, D>::zeros(), |a, &i| a + work[i]) / (D + 1) as f64;
    let interior_o =
        simplex.iter().fold(SVector::<f64, D>::zeros(), |a, &i| a + pts[i]) / (D + 1) as f64;
    let mut vol = 0.0;
    let mut area_sum = 0.0;
    let mut area_vec = SVector::<f64, D>::zeros();
    for f in &live {
        let vw: [SVector<f64, D>; D] = std::array::from_fn(|j| work[f.verts[j] as usize]);
        let dw = simplex_det(&vw, &interior_w);
        let h = f.offset - f.normal.dot(&interior_w);
        if !(h > 0.0) {
            return Err(Failure("interior point outside a facet".into()));
        }
        let area = dw.abs() / (h * factorial(D - 1));
        area_sum += area;
        area_vec += f.normal * area;
        if joggle == 0.0 {
            vol += dw.abs();
        } else {
            let vo: [SVector<f64, D>; D] = std::array::from_fn(|j| pts[f.verts[j] as usize]);
            vol += simplex_det(&vo, &interior_o) * dw.signum();
        }
    }
    if !(area_vec.norm() <= 1e-7 * area_sum) {
        return Err(Failure("facets do not close up".into()));
    }
    let volume = vol / factorial(D);
    if !(volume > 0.0) || !volume.is_finite() {
        return Err(Failure("non-positive volume".into()));
    }
    let simplices: Vec<[usize; D]> =
        live.iter().map(|f| std::array::from_fn(|j| index[f.verts[j] as usize])).collect();
    let mut vertices: Vec<usize> = simplices.iter().flatten().copied().collect();
    vertices.sort_unstable();
    vertices.dedup();
    Ok(Hull {
        facets: out_facets,
        simplices,
        neighbors: nbrs,
        vertices,
        volume,
        joggle,
        attempts: 1,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn determinant_and_rank() {
        let m = [[2.0, 0.0, 1.0], [1.0, 3.0, 0.0], [0.0, 1.0, 4.0]];
        assert!((det(m) - 25.0).abs() < 1e-12);
        let pts: Vec<SVector<f64, 3>> = vec![
            SVector::from([0.0, 0.0, 0.0]),
            SVector::from([1.0, 1.0, 1.0]),
            SVector::from([2.0, 2.0, 2.0]),
        ];
        assert_eq!(rank(&pts, 1e-12), 1);
        assert_eq!(rank::<3>(&[], 1e-12), 0);
        let n = complement_normal(&pts[..2], 1e-12).unwrap();
        assert!(n.dot(&SVector::from([1.0, 1.0, 1.0])).abs() < 1e-12);
    }

    #[test]
    fn hyperplane_orientation() {
        let verts = [
            SVector::from([1.0, 0.0, 0.0]),
            SVector::from([0.0, 1.0, 0.0]),
            SVector::from([0.0, 0.0, 1.0]),
        ];
        let (n, off) = hyperplane(&verts, &SVector::zeros()).unwrap();
        assert!((n - SVector::from([1.0, 1.0, 1.0]) / 3f64.sqrt()).norm() < 1e-12);
        assert!((off - 1.0 / 3f64.sqrt()).abs() < 1e-12);
        let flat = [
            SVector::from([0.0, 0.0, 0.0]),
            SVector::from([1.0, 0.0, 0.0]),
            SVector::from([2.0, 0.0, 0.0]),
        ];
        assert!(hyperplane(&flat, &SVector::from([0.0, 1.0, 0.0])).is_none());
    }
}
