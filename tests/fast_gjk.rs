//! The outside case: GJK's distance against a clarabel QP, min |Wλ|² s.t. λ ≥ 0, Σλ = 1.

mod common;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus, ZeroConeT,
};
use common::wrench_sets::{random_kind_set, wrench_set, SetKind, V6};
use grasp_opt::quality::fast::boundary_distance;

/// Nearest point of conv{w} to the origin by an interior-point QP in (λ, y): min ½|y|²,
/// y − Wλ = 0, Σλ = 1, λ ≥ 0.
fn qp_nearest(w: &[V6]) -> Option<V6> {
    let n = w.len();
    let nv = n + 6;
    // P = diag(0_n, I_6), upper triangular CSC.
    let mut colptr = vec![0usize; nv + 1];
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    for c in 0..nv {
        if c >= n {
            rowval.push(c);
            nzval.push(1.0);
        }
        colptr[c + 1] = rowval.len();
    }
    let p = CscMatrix::new(nv, nv, colptr, rowval, nzval);
    let q = vec![0.0; nv];
    // Rows 0..6: y − Wλ = 0; row 6: Σλ = 1; rows 7..7+n: −λ ≤ 0.
    let m = 7 + n;
    let mut a = vec![vec![0.0; nv]; m];
    for r in 0..6 {
        for (c, wc) in w.iter().enumerate() {
            a[r][c] = -wc[r];
        }
        a[r][n + r] = 1.0;
    }
    for c in 0..n {
        a[6][c] = 1.0;
        a[7 + c][c] = -1.0;
    }
    let a = CscMatrix::from(&a);
    let mut b = vec![0.0; m];
    b[6] = 1.0;
    let cones = [ZeroConeT(7), NonnegativeConeT(n)];
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .tol_gap_abs(1e-14)
        .tol_gap_rel(1e-14)
        .tol_feas(1e-13)
        .max_iter(500)
        .build()
        .ok()?;
    let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings).ok()?;
    solver.solve();
    // Only fully solved problems serve as a reference ("almost solved" ones can be far off).
    if solver.solution.status != SolverStatus::Solved {
        return None;
    }
    let x = &solver.solution.x;
    // Recompute the point from the (clipped, renormalised) weights.
    let lam: Vec<f64> = x[..n].iter().map(|l| l.max(0.0)).collect();
    let s: f64 = lam.iter().sum();
    Some(w.iter().zip(&lam).map(|(wi, l)| wi * (*l / s)).sum())
}

/// Ok(Some(true)) for a compared outside set, Ok(Some(false)) for inside / tiny distance,
/// Ok(None) when the reference QP did not solve although GJK found a distance ≥ 1e-4 (the QP
/// often stops at "almost solved" when the distance is 0, which is not counted).
fn check_outside(w: &[V6]) -> Result<Option<bool>, String> {
    let r = boundary_distance(w);
    let Some(y) = qp_nearest(w) else {
        return Ok(if r.signed_distance < -1e-4 { None } else { Some(false) });
    };
    let qp = y.norm();
    let d = -r.signed_distance;
    // −h(worst) is a lower bound of the distance (a separating hyperplane), and the QP's point
    // is in the hull: the bound must not exceed its norm.
    let lower = -w.iter().map(|x| r.worst_wrench.dot(x)).fold(f64::NEG_INFINITY, f64::max);
    if lower > qp + 1e-12 {
        return Err(format!("lower bound {lower:e} above the QP's distance {qp:e}"));
    }
    if qp < 1e-5 {
        // The interior-point QP is not accurate to 1e-8 relative here; GJK's point is in the
        // hull too, so it must not be farther than the QP's (within the QP's accuracy).
        if d > qp + 1e-10 {
            return Err(format!("QP distance {qp:e} but fast {r:?}"));
        }
        return Ok(Some(false));
    }
    if (d - qp).abs() > 1e-8 {
        return Err(format!("QP distance {qp:e}, GJK {d:e} (diff {:e})", d - qp));
    }
    let u = -y / qp;
    if (r.worst_wrench - u).norm() > 1e-5 {
        return Err(format!("worst direction {:?} vs QP {u:?}", r.worst_wrench));
    }
    if r.force_closure {
        return Err("outside but force closure".into());
    }
    Ok(Some(true))
}

#[test]
fn fast_gjk_distance_matches_qp() {
    let mut outside = 0;
    let mut unsolved = 0;
    let mut failures = Vec::new();
    for seed in 0..1500u64 {
        let (kind, w) = random_kind_set(seed, 3, 60);
        match check_outside(&w) {
            Ok(Some(true)) => outside += 1,
            Ok(Some(false)) => {}
            Ok(None) => unsolved += 1,
            Err(e) => failures.push(format!("seed {seed} {kind:?} n={}: {e}", w.len())),
        }
    }
    assert!(failures.is_empty(), "{} failures:\n{}", failures.len(), failures.join("\n"));
    eprintln!("compared {outside} outside sets, QP unsolved on {unsolved}");
    assert!(outside > 400, "only {outside} outside sets");
    assert!(unsolved < 30, "the reference QP failed on {unsolved} sets");
}

#[test]
fn fast_gjk_on_far_shifted_and_grasp_sets() {
    let mut failures = Vec::new();
    for seed in 0..200u64 {
        let kind =
            [SetKind::ShiftedPoints, SetKind::BoxGrasp, SetKind::SphereGrasp][seed as usize % 3];
        let w = wrench_set(kind, 8 + (seed as usize % 40), 50_000 + seed);
        if let Err(e) = check_outside(&w).and_then(|c| c.ok_or_else(|| "QP failed".to_string())) {
            failures.push(format!("seed {seed} {kind:?}: {e}"));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
