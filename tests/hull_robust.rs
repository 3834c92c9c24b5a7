//! The hull on degenerate "real grasp" wrench sets (coplanar, co-normal contacts, line-contact
//! pairs, a phone-like box), on 3-D solids with known volumes, and against brute force.

use grasp_opt::contact_set::{ContactSet, PointContact};
use grasp_opt::quality::hull::rank;
use grasp_opt::quality::metrics::evaluate_wrenches_with;
use grasp_opt::quality::{evaluate, primitive_wrenches, Hull, HullOptions, QualityOptions};
use nalgebra::{Point3, SVector, Vector3, Vector6};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::HashSet;

/// Checks a hull's validity against its input: every point inside every facet, facet vertices
/// on their hyperplane, symmetric neighbours sharing ridges, Euler characteristic of a sphere.
fn check_hull<const D: usize>(points: &[SVector<f64, D>], hull: &Hull<D>) {
    check_hull_euler(points, hull, true)
}

fn check_hull_euler<const D: usize>(points: &[SVector<f64, D>], hull: &Hull<D>, euler: bool) {
    let scale = points.iter().map(|p| p.amax()).fold(0.0, f64::max).max(1e-300);
    let tol = 1e-9 * scale;
    assert_eq!(hull.facets().len(), hull.simplices().len());
    assert_eq!(hull.facets().len(), hull.neighbors().len());
    for (fi, f) in hull.facets().iter().enumerate() {
        assert!((f.normal.norm() - 1.0).abs() < 1e-9, "normal not unit");
        for (i, p) in points.iter().enumerate() {
            assert!(f.normal.dot(p) <= f.offset + tol, "point {i} outside facet {fi}");
        }
        for &v in &hull.simplices()[fi] {
            let d = f.normal.dot(&points[v]) - f.offset;
            assert!(d.abs() <= 1e-7 * scale, "vertex {v} off facet {fi} by {d}");
        }
        for (slot, &g) in hull.neighbors()[fi].iter().enumerate() {
            let back = hull.neighbors()[g].iter().filter(|&&x| x == fi).count();
            assert_eq!(back, 1, "neighbour {g} of {fi} does not point back once");
            let fs = &hull.simplices()[fi];
            let gs = &hull.simplices()[g];
            let shared =
                fs.iter().enumerate().filter(|&(j, v)| j != slot && gs.contains(v)).count();
            assert_eq!(shared, D - 1, "facets {fi} and {g} do not share a ridge");
            assert!(!gs.contains(&fs[slot]));
        }
    }
    // Euler characteristic of the simplicial (D-1)-sphere: Σ (−1)^k f_k = 1 + (−1)^(D−1).
    let mut chi: i64 = 0;
    for k in 1..=D {
        if !euler {
            chi = if D % 2 == 1 { 2 } else { 0 };
            break;
        }
        let mut faces: HashSet<Vec<usize>> = HashSet::new();
        for s in hull.simplices() {
            let mut s = s.to_vec();
            s.sort_unstable();
            subsets(&s, k, &mut Vec::new(), 0, &mut faces);
        }
        let sign = if (k - 1) % 2 == 0 { 1 } else { -1 };
        chi += sign * faces.len() as i64;
    }
    let expect = if D % 2 == 1 { 2 } else { 0 };
    assert_eq!(chi, expect, "Euler characteristic");
    assert!(hull.volume() > 0.0);
    let vset: HashSet<usize> = hull.simplices().iter().flatten().copied().collect();
    assert_eq!(vset.len(), hull.vertices().len());
}

fn subsets(
    s: &[usize],
    k: usize,
    cur: &mut Vec<usize>,
    start: usize,
    out: &mut HashSet<Vec<usize>>,
) {
    if cur.len() == k {
        out.insert(cur.clone());
        return;
    }
    for i in start..s.len() {
        cur.push(s[i]);
        subsets(s, k, cur, i + 1, out);
        cur.pop();
    }
}

/// All supporting hyperplanes through D affinely independent input points (brute force over
/// D-subsets), deduplicated. Each as (normal, offset).
fn brute_facets<const D: usize>(points: &[SVector<f64, D>]) -> Vec<(SVector<f64, D>, f64)> {
    let n = points.len();
    let mut out: Vec<(SVector<f64, D>, f64)> = Vec::new();
    let mut idx: Vec<usize> = (0..D).collect();
    loop {
        // Hyperplane through points[idx]: null vector of the edge matrix via SVD.
        let e =
            nalgebra::DMatrix::from_fn(D - 1, D, |r, c| points[idx[r + 1]][c] - points[idx[0]][c]);
        let svd = e.transpose().svd(true, false);
        let u = svd.u.unwrap();
        let sv = &svd.singular_values;
        let smax = sv.iter().copied().fold(0.0, f64::max);
        if sv.iter().all(|&s| s > 1e-9 * smax.max(1e-300)) {
            // The normal is orthogonal to all columns of U (rank D−1): take the full SVD of the
            // D×(D−1) matrix's complement by projecting a random-free axis.
            let mut best = SVector::<f64, D>::zeros();
            let mut bn = -1.0;
            for k in 0..D {
                let mut r = SVector::<f64, D>::zeros();
                r[k] = 1.0;
                for c in 0..u.ncols() {
                    let q = SVector::<f64, D>::from_fn(|i, _| u[(i, c)]);
                    r -= q * q.dot(&r);
                }
                if r.norm() > bn {
                    bn = r.norm();
                    best = r;
                }
            }
            let nrm = best / best.norm();
            let off = nrm.dot(&points[idx[0]]);
            let (mut above, mut below) = (false, false);
            for p in points {
                let d = nrm.dot(p) - off;
                if d > 1e-9 {
                    above = true;
                }
                if d < -1e-9 {
                    below = true;
                }
            }
            let cand = if !above {
                Some((nrm, off))
            } else if !below {
                Some((-nrm, -off))
            } else {
                None
            };
            if let Some((c, o)) = cand {
                if !out.iter().any(|(m, p)| (m - c).norm() < 1e-7 && (p - o).abs() < 1e-7) {
                    out.push((c, o));
                }
            }
        }
        // Next combination.
        let mut i = D;
        loop {
            if i == 0 {
                return out;
            }
            i -= 1;
            if idx[i] < n - D + i {
                idx[i] += 1;
                for j in i + 1..D {
                    idx[j] = idx[j - 1] + 1;
                }
                break;
            }
        }
    }
}

/// The hull's distinct hyperplanes equal the brute-force supporting hyperplanes.
fn check_against_brute<const D: usize>(points: &[SVector<f64, D>], hull: &Hull<D>) {
    let brute = brute_facets(points);
    let mut mine: Vec<(SVector<f64, D>, f64)> = Vec::new();
    for f in hull.facets() {
        if !mine.iter().any(|(m, o)| (m - f.normal).norm() < 1e-7 && (o - f.offset).abs() < 1e-7) {
            mine.push((f.normal, f.offset));
        }
    }
    for (m, o) in &mine {
        assert!(
            brute.iter().any(|(b, p)| (b - m).norm() < 1e-6 && (p - o).abs() < 1e-6),
            "hull facet not supporting"
        );
    }
    for (b, p) in &brute {
        assert!(
            mine.iter().any(|(m, o)| (b - m).norm() < 1e-6 && (p - o).abs() < 1e-6),
            "a true facet is missing"
        );
    }
}

/// Monte Carlo volume of the intersection of halfspaces, within the points' bounding box.
fn monte_carlo_volume<const D: usize>(
    points: &[SVector<f64, D>],
    hull: &Hull<D>,
    n: usize,
    seed: u64,
) -> (f64, f64) {
    let lo = points.iter().fold(SVector::<f64, D>::repeat(f64::INFINITY), |a, p| a.inf(p));
    let hi = points.iter().fold(SVector::<f64, D>::repeat(f64::NEG_INFINITY), |a, p| a.sup(p));
    let boxv: f64 = (hi - lo).iter().product();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut hits = 0usize;
    for _ in 0..n {
        let x = SVector::<f64, D>::from_fn(|i, _| rng.random_range(lo[i]..=hi[i]));
        if hull.contains(&x, 0.0) {
            hits += 1;
        }
    }
    let p = hits as f64 / n as f64;
    (boxv * p, boxv * (p * (1.0 - p) / n as f64).sqrt())
}

fn pc(p: Vector3<f64>, n: Vector3<f64>, mu: f64) -> PointContact {
    PointContact { position: Point3::from(p), normal: n.normalize(), mu, tangent: None }
}

/// A box of half-sizes `h`: palm contacts on the −x face (normal +x, coplanar, co-normal),
/// finger contacts on the +x face and optionally the ±y faces, some as line-contact pairs.
fn grasp_on_box(rng: &mut ChaCha8Rng, h: Vector3<f64>, edges: usize) -> ContactSet {
    let mu = [0.2, 0.3, 0.5, 1.0][rng.random_range(0..4)];
    let mut contacts = Vec::new();
    // Palm: 4 corners of a rectangle (or a grid of 4–9) on the −x face.
    let (py, pz) = (rng.random_range(0.2..0.9) * h.y, rng.random_range(0.2..0.9) * h.z);
    let (cy, cz) = (rng.random_range(-0.1..0.1) * h.y, rng.random_range(-0.1..0.1) * h.z);
    let grid = rng.random_range(2..=3);
    for a in 0..grid {
        for b in 0..grid {
            let y = cy + py * (2.0 * a as f64 / (grid - 1) as f64 - 1.0) * 0.9;
            let z = cz + pz * (2.0 * b as f64 / (grid - 1) as f64 - 1.0) * 0.9;
            contacts.push(pc(Vector3::new(-h.x, y, z), Vector3::x(), mu));
        }
    }
    // Fingers: 2–3 on the +x face, each a point or a line pair along z.
    let fingers = rng.random_range(2..=3);
    for k in 0..fingers {
        let y = (k as f64 - (fingers - 1) as f64 / 2.0) * 0.6 * h.y;
        let z = rng.random_range(-0.5..0.5) * h.z;
        contacts.push(pc(Vector3::new(h.x, y, z), -Vector3::x(), mu));
        if rng.random_bool(0.5) {
            contacts.push(pc(Vector3::new(h.x, y, z + 0.3 * h.z), -Vector3::x(), mu));
        }
    }
    // Sometimes a wrapping finger on a side face (line contact).
    if rng.random_bool(0.4) {
        let x = rng.random_range(-0.5..0.5) * h.x;
        contacts.push(pc(Vector3::new(x, h.y, 0.0), -Vector3::y(), mu));
        contacts.push(pc(Vector3::new(x + 0.3 * h.x, h.y, 0.0), -Vector3::y(), mu));
    }
    let rho = h.norm();
    ContactSet { cone_edges: edges, torque_origin: Point3::origin(), torque_radius: rho, contacts }
}

/// The phone-like box: 57 × 203 × 52 mm, palm flat on a side face with 4 contacts, 2–3 fingers.
#[test]
fn phone_box_palm_grasps() {
    let h = Vector3::new(0.0285, 0.1015, 0.026);
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut joggled = 0;
    for trial in 0..150 {
        let set = grasp_on_box(&mut rng, h, 8);
        let w = primitive_wrenches(&set);
        let hull = Hull::<6>::new(&w).unwrap_or_else(|e| panic!("trial {trial}: {e}"));
        check_hull_euler(&w, &hull, trial < 15);
        if hull.joggle() > 0.0 {
            joggled += 1;
        }
        // Permuting the input builds through a different path: same volume, same ε.
        let mut p = w.clone();
        p.reverse();
        let h2 = Hull::<6>::new(&p).unwrap();
        assert!((h2.volume() - hull.volume()).abs() <= 1e-9 * hull.volume(), "trial {trial}");
        let e1 = hull.nearest_facet(&Vector6::zeros()).unwrap().1;
        let e2 = h2.nearest_facet(&Vector6::zeros()).unwrap().1;
        assert!((e1 - e2).abs() < 1e-9, "trial {trial}: {e1} vs {e2}");
        let q = evaluate(&set, &QualityOptions::default());
        assert!(q.reason.as_deref().is_none_or(|r| !r.contains("hull failed")), "{q:?}");
    }
    eprintln!("phone box: {joggled} of 150 needed a joggle");
}

/// Small coplanar grasp sets (4 edges) checked against brute-force facet enumeration.
#[test]
fn coplanar_grasps_match_brute_force() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut done = 0;
    for trial in 0..400 {
        let h = Vector3::new(
            rng.random_range(0.02..0.06),
            rng.random_range(0.05..0.1),
            rng.random_range(0.02..0.06),
        );
        let mut set = grasp_on_box(&mut rng, h, 4);
        set.contacts.truncate(6);
        let w = primitive_wrenches(&set);
        if w.len() > 24 || rank(&w, 1e-9) < 6 {
            continue;
        }
        let hull = Hull::<6>::new(&w).unwrap_or_else(|e| panic!("trial {trial}: {e}"));
        check_hull(&w, &hull);
        check_against_brute(&w, &hull);
        done += 1;
        if done == 12 {
            break;
        }
    }
    assert!(done >= 6, "only {done} sets checked");
}

/// Many contacts on one plane with one normal, plus line pairs: monte-carlo volume check.
#[test]
fn many_coplanar_conormal_contacts() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for trial in 0..40 {
        let mut contacts = Vec::new();
        let k = rng.random_range(4..=9);
        for _ in 0..k {
            let p = Vector3::new(-1.0, rng.random_range(-0.6..0.6), rng.random_range(-0.6..0.6));
            contacts.push(pc(p, Vector3::x(), 0.5));
        }
        // Opposing line contacts (pairs along z).
        for y in [-0.4, 0.4] {
            contacts.push(pc(Vector3::new(1.0, y, -0.3), -Vector3::x(), 0.5));
            contacts.push(pc(Vector3::new(1.0, y, 0.3), -Vector3::x(), 0.5));
        }
        let set = ContactSet {
            cone_edges: 8,
            torque_origin: Point3::origin(),
            torque_radius: 1.5,
            contacts,
        };
        let w = primitive_wrenches(&set);
        let hull = Hull::<6>::new(&w).unwrap_or_else(|e| panic!("trial {trial}: {e}"));
        check_hull_euler(&w, &hull, trial < 5);
        if trial < 5 {
            let (v, s) = monte_carlo_volume(&w, &hull, 400_000, trial);
            assert!(
                (v - hull.volume()).abs() < 5.0 * s + 1e-12,
                "trial {trial}: MC {v} ± {s} vs {}",
                hull.volume()
            );
        }
    }
}

/// Exactly duplicated and nearly duplicated wrenches.
#[test]
fn near_duplicates() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let h = Vector3::new(0.03, 0.1, 0.026);
    for _ in 0..30 {
        let set = grasp_on_box(&mut rng, h, 8);
        let mut w = primitive_wrenches(&set);
        let base = Hull::<6>::new(&w).unwrap();
        let n = w.len();
        for i in 0..n {
            let d = w[i] + Vector6::from_fn(|_, _| rng.random_range(-1e-15..1e-15));
            w.push(d);
            w.push(w[i]);
        }
        let hull = Hull::<6>::new(&w).unwrap();
        check_hull_euler(&w, &hull, false);
        assert!((hull.volume() - base.volume()).abs() <= 1e-9 * base.volume());
    }
}

/// Plain construction without joggle also succeeds on the degenerate sets (joggle is only a
/// fallback), reported for information; the default must succeed always.
#[test]
fn plain_construction_on_degenerate_sets() {
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let h = Vector3::new(0.0285, 0.1015, 0.026);
    let opt = HullOptions { allow_joggle: false, ..HullOptions::default() };
    let mut fails = 0;
    for _ in 0..100 {
        let w = primitive_wrenches(&grasp_on_box(&mut rng, h, 8));
        if Hull::<6>::with_options(&w, &opt).is_err() {
            fails += 1;
        }
        Hull::<6>::new(&w).unwrap();
    }
    eprintln!("plain construction failed on {fails} of 100");
}

/// The joggle fallback, forced: same ε and volume as the plain construction, to the joggle's
/// order (1e-10 relative), measured on the original points.
#[test]
fn forced_joggle_agrees_with_plain() {
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    let h = Vector3::new(0.0285, 0.1015, 0.026);
    let opt = HullOptions { always_joggle: true, ..HullOptions::default() };
    for _ in 0..30 {
        let w = primitive_wrenches(&grasp_on_box(&mut rng, h, 8));
        let plain = Hull::<6>::new(&w).unwrap();
        let jog = Hull::<6>::with_options(&w, &opt).unwrap();
        assert!(jog.joggle() > 0.0);
        check_hull_euler(&w, &jog, false);
        assert!(
            (jog.volume() - plain.volume()).abs() <= 1e-12 * plain.volume(),
            "{} vs {}",
            jog.volume(),
            plain.volume()
        );
        let e1 = plain.nearest_facet(&Vector6::zeros()).unwrap().1;
        let e2 = jog.nearest_facet(&Vector6::zeros()).unwrap().1;
        assert!((e1 - e2).abs() < 1e-10, "{e1} vs {e2}");
        // The quality measured on that hull says it was joggled, and by how much.
        let measured = |o: &HullOptions| evaluate_wrenches_with(&w, &QualityOptions::default(), o);
        assert_eq!(measured(&opt).joggle, jog.joggle());
        assert_eq!(measured(&HullOptions::default()).joggle, plain.joggle());
    }
}

#[test]
fn rank_deficient_is_an_error_value() {
    let w: Vec<Vector6<f64>> =
        (0..20).map(|i| Vector6::new(i as f64, (i * i) as f64, 1.0, 0.0, 2.0, 3.0)).collect();
    match Hull::<6>::new(&w) {
        Err(grasp_opt::quality::HullError::RankDeficient { rank, .. }) => assert_eq!(rank, 2),
        other => panic!("{other:?}"),
    }
    assert!(matches!(
        Hull::<6>::new(&w[..3]),
        Err(grasp_opt::quality::HullError::TooFewPoints { .. })
    ));
    let nan = vec![Vector6::repeat(f64::NAN); 10];
    assert!(Hull::<6>::new(&nan).is_err());
    assert!(Hull::<6>::new(&[]).is_err());
}

#[test]
fn cube_3d() {
    let mut pts = Vec::new();
    for m in 0..8u32 {
        pts.push(SVector::<f64, 3>::from_fn(|i, _| (m >> i & 1) as f64));
    }
    // Interior points, face centres, edge midpoints (coplanar and collinear with facets).
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for _ in 0..50 {
        pts.push(SVector::<f64, 3>::from_fn(|_, _| rng.random_range(0.0..1.0)));
    }
    for i in 0..3 {
        for s in [0.0, 1.0] {
            let mut c = SVector::<f64, 3>::repeat(0.5);
            c[i] = s;
            pts.push(c);
            let mut e = SVector::<f64, 3>::repeat(s);
            e[i] = 0.5;
            pts.push(e);
        }
    }
    let hull = Hull::<3>::new(&pts).unwrap();
    check_hull(&pts, &hull);
    assert!((hull.volume() - 1.0).abs() < 1e-12, "{}", hull.volume());
    let mut v = hull.vertices().to_vec();
    v.sort();
    assert_eq!(v, (0..8).collect::<Vec<_>>());
}

#[test]
fn random_3d_points() {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    // Points inside the octahedron |x|+|y|+|z| <= 1 plus its 6 vertices: volume 4/3.
    let mut pts: Vec<SVector<f64, 3>> = Vec::new();
    for i in 0..3 {
        for s in [-1.0, 1.0] {
            let mut v = SVector::<f64, 3>::zeros();
            v[i] = s;
            pts.push(v);
        }
    }
    while pts.len() < 500 {
        let x = SVector::<f64, 3>::from_fn(|_, _| rng.random_range(-1.0..1.0));
        if x.abs().sum() <= 1.0 {
            pts.push(x);
        }
    }
    let hull = Hull::<3>::new(&pts).unwrap();
    check_hull(&pts, &hull);
    assert!((hull.volume() - 4.0 / 3.0).abs() < 1e-12);
    // Random points on the unit sphere: the volume approaches 4π/3 from below; Monte Carlo.
    let sphere: Vec<SVector<f64, 3>> = (0..300)
        .map(|_| loop {
            let x = SVector::<f64, 3>::from_fn(|_, _| rng.random_range(-1.0..1.0));
            if x.norm() > 0.1 && x.norm() <= 1.0 {
                break x / x.norm();
            }
        })
        .collect();
    let hull = Hull::<3>::new(&sphere).unwrap();
    check_hull(&sphere, &hull);
    assert_eq!(hull.vertices().len(), 300);
    assert!(hull.volume() < 4.0 / 3.0 * std::f64::consts::PI);
    let (v, s) = monte_carlo_volume(&sphere, &hull, 200_000, 4);
    assert!((v - hull.volume()).abs() < 5.0 * s);
}

#[test]
fn random_6d_against_brute_force() {
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    for _ in 0..10 {
        let n = rng.random_range(8..=14);
        let pts: Vec<SVector<f64, 6>> =
            (0..n).map(|_| SVector::from_fn(|_, _| rng.random_range(-1.0..1.0))).collect();
        let hull = Hull::<6>::new(&pts).unwrap();
        check_hull(&pts, &hull);
        check_against_brute(&pts, &hull);
    }
}

#[test]
fn dimensions_2_to_6() {
    fn cube<const D: usize>() {
        let pts: Vec<SVector<f64, D>> = (0..(1u32 << D))
            .map(|m| SVector::from_fn(|i, _| if m >> i & 1 == 1 { 1.0 } else { -1.0 }))
            .collect();
        let h = Hull::<D>::new(&pts).unwrap();
        check_hull(&pts, &h);
        assert!((h.volume() - 2f64.powi(D as i32)).abs() < 1e-9);
    }
    cube::<2>();
    cube::<3>();
    cube::<4>();
    cube::<5>();
    cube::<6>();
}

#[test]
fn hull_is_send_and_sync() {
    fn is<T: Send + Sync>() {}
    is::<Hull<6>>();
}

/// A hull past its facet budget stops at once with `TooManyFacets` (no joggled retries, which
/// would be no smaller), and the quality falls back to the fast ε without v, saying so.
#[test]
fn facet_budget_stops_the_hull_and_quality_keeps_epsilon() {
    use grasp_opt::quality::fast::boundary_distance;
    use grasp_opt::quality::metrics::evaluate_wrenches_with;
    use grasp_opt::quality::HullError;
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let contacts: Vec<PointContact> = (0..8)
        .map(|_| {
            // On a sphere of radius 5 cm, pushing inwards.
            let u = Vector3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            )
            .normalize();
            PointContact { position: Point3::from(u * 0.05), normal: -u, mu: 0.5, tangent: None }
        })
        .collect();
    let set = ContactSet {
        cone_edges: 16,
        torque_origin: Point3::origin(),
        torque_radius: 0.05,
        contacts,
    };
    let w = primitive_wrenches(&set);
    let full = Hull::new(&w).expect("within the default budget");
    let small = HullOptions { max_facets: full.facets().len() / 2, ..HullOptions::default() };
    assert_eq!(
        Hull::with_options(&w, &small).unwrap_err(),
        HullError::TooManyFacets { limit: small.max_facets }
    );

    let q = evaluate_wrenches_with(&w, &QualityOptions::default(), &small);
    let fast = boundary_distance(&w);
    assert!(fast.force_closure, "the set must grasp, so that ε is worth keeping");
    assert_eq!(q.force_closure, fast.force_closure);
    assert_eq!(q.signed_distance, fast.signed_distance);
    assert_eq!(q.volume, 0.0);
    assert!(q.reason.as_deref().is_some_and(|r| r.contains("v is not computed")), "{:?}", q.reason);
    // Within the budget the same set gets the hull's v.
    let q = evaluate_wrenches_with(&w, &QualityOptions::default(), &HullOptions::default());
    assert!(q.volume > 0.0 && q.reason.is_none(), "{q:?}");
}
