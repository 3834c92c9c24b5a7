//! Fast ε against the brute-force facet oracle on thousands of small seeded sets.

mod common;

use common::brute_hull::brute;
use common::wrench_sets::{cross_polytope, random_kind_set, wrench_set, SetKind, V6};
use grasp_opt::quality::fast::boundary_distance;

fn h(w: &[V6], u: &V6) -> f64 {
    w.iter().map(|x| u.dot(x)).fold(f64::NEG_INFINITY, f64::max)
}

/// Checks one set; returns a description of the failure, if any.
fn check(w: &[V6]) -> Result<&'static str, String> {
    let scale = w.iter().map(|x| x.norm()).fold(0.0, f64::max);
    let tol = 1e-10 * scale;
    let b = brute(w, tol);
    let r = boundary_distance(w);
    let s = r.signed_distance;
    if !s.is_finite() || !r.worst_wrench.iter().all(|c| c.is_finite()) {
        return Err(format!("non-finite result {r:?}"));
    }
    if (r.worst_wrench.norm() - 1.0).abs() > 1e-9 {
        return Err(format!("worst wrench not unit {r:?}"));
    }
    if b.rank < 6 {
        if r.force_closure || s > 1e-12 * scale {
            return Err(format!("flat set (rank {}) but {r:?}", b.rank));
        }
        return Ok("flat");
    }
    let o = b.min_offset;
    if o > tol {
        let allowed = 1e-9 * o + 2e-13 * scale;
        if (s - o).abs() > allowed {
            return Err(format!("inside: oracle ε {o:e}, fast {s:e} (diff {:e})", s - o));
        }
        // Same worst direction as one of the (tied) closest facets.
        let tie = o + 1e-9 * o + 2e-13 * scale;
        let best_dir = b
            .facets
            .iter()
            .filter(|f| f.offset <= tie)
            .map(|f| (f.normal - r.worst_wrench).norm())
            .fold(f64::INFINITY, f64::min);
        if best_dir > 1e-6 {
            return Err(format!("worst direction off by {best_dir:e}: {r:?}"));
        }
        Ok("inside")
    } else if o < -tol {
        // −distance = min over all unit u of h(u) ≤ min over the facet normals. (Sets 1e-6 thin
        // lose ~1e-10·scale to rounding in the edge vectors, in the oracle as here.)
        if r.force_closure || s > o + 1e-9 * scale || s >= 0.0 {
            return Err(format!("outside: oracle min offset {o:e}, fast {r:?}"));
        }
        Ok("outside")
    } else {
        if s.abs() > 1e-12 * scale || r.force_closure {
            return Err(format!("boundary: oracle {o:e}, fast {r:?}"));
        }
        Ok("boundary")
    }
}

#[test]
fn fast_matches_brute_force_oracle_on_random_small_sets() {
    let mut counts = std::collections::BTreeMap::new();
    let mut failures = Vec::new();
    for seed in 0..6000u64 {
        let (kind, w) = random_kind_set(seed, 7, 14);
        match check(&w) {
            Ok(tag) => *counts.entry((format!("{kind:?}"), tag)).or_insert(0) += 1,
            Err(e) => failures.push(format!("seed {seed} {kind:?} n={}: {e}", w.len())),
        }
    }
    eprintln!("{counts:?}");
    assert!(failures.is_empty(), "{} failures:\n{}", failures.len(), failures.join("\n"));
    // The mix must actually exercise every branch.
    for tag in ["inside", "outside", "flat"] {
        assert!(counts.iter().any(|((_, t), _)| *t == tag), "no {tag} sets: {counts:?}");
    }
}

#[test]
fn fast_matches_oracle_on_sixteen_point_sets() {
    let kinds = [
        SetKind::RandomPoints,
        SetKind::SphereGrasp,
        SetKind::BoxGrasp,
        SetKind::HypercubeSubset,
        SetKind::NearDegenerate,
    ];
    let mut failures = Vec::new();
    for seed in 0..150u64 {
        let kind = kinds[seed as usize % kinds.len()];
        let w = wrench_set(kind, 16, 10_000 + seed);
        if let Err(e) = check(&w) {
            failures.push(format!("seed {seed} {kind:?}: {e}"));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn fast_oracle_self_check_cross_polytope() {
    // The oracle itself must get a known value right (so a broken oracle cannot hide bugs).
    let w = cross_polytope();
    let b = brute(&w, 1e-12);
    assert_eq!(b.rank, 6);
    assert_eq!(b.facets.len(), 64);
    assert!((b.min_offset - 1.0 / 6f64.sqrt()).abs() < 1e-12);
    assert!((h(&w, &b.facets[0].normal) - b.facets[0].offset).abs() < 1e-12);
}
