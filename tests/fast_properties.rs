//! Properties of the fast boundary distance: the support-function certificate, invariances
//! (proptest), the support-query bound, and parallel use.

mod common;

use common::wrench_sets::{grasp, random_kind_set, random_rotation, V6};
use grasp_opt::quality::fast::{
    boundary_distance, evaluate_wrenches, max_support_queries, BoundaryDistance,
};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

fn h(w: &[V6], u: &V6) -> f64 {
    w.iter().map(|x| u.dot(x)).fold(f64::NEG_INFINITY, f64::max)
}

fn scale(w: &[V6]) -> f64 {
    w.iter().map(|x| x.norm()).fold(0.0, f64::max)
}

/// Sampled directions, plus small perturbations of the worst one (where h is smallest).
fn support_certificate(w: &[V6], r: &BoundaryDistance, rng: &mut ChaCha8Rng) -> Result<(), String> {
    let s = r.signed_distance;
    let hw = h(w, &r.worst_wrench);
    if (hw - s).abs() > 1e-9 {
        return Err(format!("h(worst) = {hw:e} but signed distance {s:e}"));
    }
    for k in 0..300 {
        let g = V6::from_fn(|_, _| StandardNormal.sample(rng));
        let u = if k % 3 == 0 {
            (r.worst_wrench + g * 10f64.powi(-(k % 7) - 1)).normalize()
        } else {
            g.normalize()
        };
        let hu = h(w, &u);
        if hu < s - 1e-9 {
            return Err(format!("h(u) = {hu:e} below signed distance {s:e} at {u:?}"));
        }
    }
    Ok(())
}

#[test]
fn fast_support_function_certificate_on_grasps_and_random_sets() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut failures = Vec::new();
    let mut fc = 0;
    for seed in 0..400u64 {
        let w = if seed % 2 == 0 {
            grasp(seed, 2 + (seed as usize / 2) % 9, 8, seed % 4 == 0)
        } else {
            random_kind_set(seed, 7, 80).1
        };
        let r = boundary_distance(&w);
        fc += r.force_closure as usize;
        if let Err(e) = support_certificate(&w, &r, &mut rng) {
            failures.push(format!("seed {seed} n={}: {e}", w.len()));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    assert!(fc > 50, "only {fc} force-closure sets");
}

#[test]
fn fast_support_queries_within_bound_up_to_twenty_contacts() {
    for contacts in [3usize, 5, 10, 20] {
        let mut max_q = 0;
        for seed in 0..20u64 {
            for on_box in [false, true] {
                let w = grasp(seed, contacts, 8, on_box);
                let r = boundary_distance(&w);
                assert!(r.support_queries <= max_support_queries(w.len()), "{r:?}");
                assert!(r.signed_distance.is_finite());
                // A numerical fallback would say so; none is expected on these sets.
                if r.force_closure {
                    assert!(r.reason.is_none(), "{r:?}");
                }
                max_q = max_q.max(r.support_queries);
            }
        }
        // Far fewer queries than wrenches × a few: EPA only grows toward the closest facet.
        assert!(max_q <= 8 * contacts + 80, "{contacts} contacts: {max_q} queries");
    }
}

#[test]
fn fast_runs_in_parallel_with_rayon() {
    use rayon::prelude::*;
    let sets: Vec<Vec<V6>> = (0..64u64).map(|s| grasp(s, 6, 8, s % 2 == 0)).collect();
    let par: Vec<f64> = sets.par_iter().map(|w| boundary_distance(w).signed_distance).collect();
    let seq: Vec<f64> = sets.iter().map(|w| boundary_distance(w).signed_distance).collect();
    assert_eq!(par, seq);
}

fn close(a: f64, b: f64, scale: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs()) + 1e-12 * scale
}

fn set_for(seed: u64, grasp_set: bool) -> Vec<V6> {
    if grasp_set {
        grasp(seed, 2 + (seed % 7) as usize, 8, seed % 2 == 0)
    } else {
        random_kind_set(seed, 7, 40).1
    }
}

// The invariances are of what the tool reports ([`evaluate_wrenches`]: the boundary search, or
// the hull where EPA gives up). A bare `boundary_distance` that gives up returns only the top of
// its bracket, which moves with the input: seed 100466, p = 0 gave 1.3259 against 1.3256
// rotated, where ε is 0.1616 (kept in fast_properties.proptest-regressions).
proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn fast_invariant_under_permutation(seed in 0u64..1_000_000, g in any::<bool>(), p in any::<u64>()) {
        let w = set_for(seed, g);
        let mut v = w.clone();
        let mut rng = ChaCha8Rng::seed_from_u64(p);
        for i in (1..v.len()).rev() {
            let j = rng.random_range(0..=i);
            v.swap(i, j);
        }
        let a = evaluate_wrenches(&w).signed_distance;
        let b = evaluate_wrenches(&v).signed_distance;
        prop_assert!(close(a, b, scale(&w)), "{a:e} vs {b:e}");
    }

    #[test]
    fn fast_invariant_under_duplicate_and_interior_points(seed in 0u64..1_000_000, g in any::<bool>(), p in any::<u64>()) {
        let w = set_for(seed, g);
        let mut rng = ChaCha8Rng::seed_from_u64(p);
        let mut v = w.clone();
        // A duplicate and a random convex combination (a point of the hull).
        v.push(w[rng.random_range(0..w.len())]);
        let lam: Vec<f64> = (0..w.len()).map(|_| rng.random_range(0.0..1.0)).collect();
        let total: f64 = lam.iter().sum();
        let interior: V6 = w.iter().zip(&lam).map(|(x, l)| x * (l / total)).sum();
        let at = rng.random_range(0..=v.len());
        v.insert(at, interior);
        let a = evaluate_wrenches(&w).signed_distance;
        let b = evaluate_wrenches(&v).signed_distance;
        prop_assert!(close(a, b, scale(&w)), "{a:e} vs {b:e}");
    }

    #[test]
    fn fast_invariant_under_orthogonal_maps(seed in 0u64..1_000_000, g in any::<bool>(), p in any::<u64>()) {
        let w = set_for(seed, g);
        let mut rng = ChaCha8Rng::seed_from_u64(p);
        let q = random_rotation(&mut rng);
        let v: Vec<V6> = w.iter().map(|x| q * x).collect();
        let ra = evaluate_wrenches(&w);
        let rb = evaluate_wrenches(&v);
        prop_assert!(close(ra.signed_distance, rb.signed_distance, scale(&w)),
            "{:e} vs {:e}", ra.signed_distance, rb.signed_distance);
        prop_assert_eq!(ra.force_closure, rb.force_closure);
    }
}
