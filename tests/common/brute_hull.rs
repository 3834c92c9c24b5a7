//! Brute-force oracle for the facets of a small 6-D point set (≤ ~16 points).
//!
//! Independent of the library: every 6-point subset defines a candidate hyperplane whose normal
//! is the generalised cross product of the five edge vectors (cofactors = 5×5 determinants by
//! LU); it is a facet when all points lie on one side within `tol`. The affine rank comes from
//! an SVD of the centred points.

use nalgebra::{DMatrix, Matrix5, Vector6};

pub type V6 = Vector6<f64>;

/// One supporting hyperplane: outward unit normal and offset (n·x ≤ offset on the set).
#[derive(Debug, Clone, Copy)]
pub struct Plane {
    pub normal: V6,
    pub offset: f64,
}

/// The oracle's view of a set.
#[derive(Debug, Clone)]
pub struct Brute {
    /// Affine rank of the set (singular values above 1e-9 × the largest distance from the mean).
    pub rank: usize,
    /// All supporting hyperplanes through 6 affinely independent points.
    pub facets: Vec<Plane>,
    /// min over facets of the offset (ε when positive); +∞ when there are no facets.
    pub min_offset: f64,
}

/// Affine rank by SVD of the centred points.
pub fn affine_rank(w: &[V6]) -> usize {
    let n = w.len();
    if n == 0 {
        return 0;
    }
    let mean: V6 = w.iter().sum::<V6>() / n as f64;
    let spread = w.iter().map(|x| (x - mean).norm()).fold(0.0, f64::max);
    if spread == 0.0 {
        return 0;
    }
    let m = DMatrix::from_fn(6, n, |r, c| w[c][r] - mean[r]);
    let sv = m.svd(false, false).singular_values;
    sv.iter().filter(|&&s| s > 1e-9 * spread).count()
}

/// Generalised cross product of five 6-vectors, or `None` when (nearly) dependent.
fn cross5(e: &[V6; 5]) -> Option<V6> {
    let mut n = V6::zeros();
    for skip in 0..6 {
        let m = Matrix5::from_fn(|r, c| {
            let col = if c < skip { c } else { c + 1 };
            e[r][col]
        });
        let sign = if skip % 2 == 0 { 1.0 } else { -1.0 };
        n[skip] = sign * m.determinant();
    }
    let scale: f64 = e.iter().map(|v| v.norm()).product();
    if n.norm().is_nan() || n.norm() <= 1e-11 * scale {
        return None;
    }
    Some(n.normalize())
}

/// Enumerates all facets. `tol` is the one-sidedness tolerance (absolute).
pub fn brute(w: &[V6], tol: f64) -> Brute {
    let n = w.len();
    let rank = affine_rank(w);
    let mut facets = Vec::new();
    if n >= 6 {
        let mut idx = [0usize, 1, 2, 3, 4, 5];
        loop {
            let p0 = w[idx[0]];
            let e: [V6; 5] = std::array::from_fn(|j| w[idx[j + 1]] - p0);
            if let Some(nrm) = cross5(&e) {
                let c = nrm.dot(&p0);
                let (mut lo, mut hi) = (0.0f64, 0.0f64);
                for x in w {
                    let s = nrm.dot(x) - c;
                    lo = lo.min(s);
                    hi = hi.max(s);
                }
                if hi <= tol {
                    facets.push(Plane { normal: nrm, offset: c });
                } else if lo >= -tol {
                    facets.push(Plane { normal: -nrm, offset: -c });
                }
            }
            // Next combination: advance the rightmost index that can move.
            let mut i = 6;
            while i > 0 && idx[i - 1] == n - 6 + i - 1 {
                i -= 1;
            }
            if i == 0 {
                break;
            }
            idx[i - 1] += 1;
            for j in i..6 {
                idx[j] = idx[j - 1] + 1;
            }
        }
    }
    let min_offset = facets.iter().map(|f| f.offset).fold(f64::INFINITY, f64::min);
    Brute { rank, facets, min_offset }
}
