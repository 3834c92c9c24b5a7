//! Property tests: invariances (docs/REFERENCE.md), the support-function check of ε and the worst
//! wrench, and the signed distance outside the hull against a second method.

use grasp_opt::contact_set::{ContactSet, PointContact};
use grasp_opt::quality::{
    default_tangent, evaluate, evaluate_wrenches, nearest_point, primitive_wrenches, Quality,
    QualityOptions,
};
use nalgebra::{Point3, Rotation3, Unit, Vector3, Vector6};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn unit(rng: &mut ChaCha8Rng) -> Vector3<f64> {
    loop {
        let v = Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0));
        if v.norm() > 0.1 && v.norm() < 1.0 {
            return v.normalize();
        }
    }
}

/// 3–6 contacts on the unit sphere, normals inward tilted up to ~25°, μ in [0.3, 1].
fn random_grasp(seed: u64) -> ContactSet {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let k = rng.random_range(3..=6);
    let contacts = (0..k)
        .map(|_| {
            let p = unit(&mut rng);
            let n = (-p + 0.4 * unit(&mut rng)).normalize();
            PointContact {
                position: Point3::from(p),
                normal: n,
                mu: rng.random_range(0.3..1.0),
                tangent: None,
            }
        })
        .collect();
    ContactSet { cone_edges: 8, torque_origin: Point3::origin(), torque_radius: 1.0, contacts }
}

fn q(set: &ContactSet) -> Quality {
    evaluate(set, &QualityOptions::default())
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs()) + 1e-12
}

fn h(w: &[Vector6<f64>], u: &Vector6<f64>) -> f64 {
    w.iter().map(|x| u.dot(x)).fold(f64::NEG_INFINITY, f64::max)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn rigid_motion_and_scale_invariance(seed in any::<u64>(), t in prop::array::uniform3(-5.0f64..5.0),
                                         axis in prop::array::uniform3(-1.0f64..1.0), angle in 0.0f64..6.0,
                                         s in 0.01f64..100.0) {
        let a = random_grasp(seed);
        let axis = Vector3::from(axis);
        prop_assume!(axis.norm() > 0.1);
        let r = Rotation3::from_axis_angle(&Unit::new_normalize(axis), angle);
        let t = Vector3::from(t);
        let mut b = a.clone();
        b.torque_origin = Point3::from(s * (r * a.torque_origin.coords) + t);
        b.torque_radius = s * a.torque_radius;
        for (cb, ca) in b.contacts.iter_mut().zip(&a.contacts) {
            cb.position = Point3::from(s * (r * ca.position.coords) + t);
            cb.normal = r * ca.normal;
            // The pyramid turns with the grasp.
            cb.tangent = Some(r * default_tangent(&ca.normal));
        }
        let (qa, qb) = (q(&a), q(&b));
        prop_assert_eq!(qa.force_closure, qb.force_closure);
        prop_assert!(close(qa.epsilon, qb.epsilon, 1e-9), "{} vs {}", qa.epsilon, qb.epsilon);
        prop_assert!(close(qa.volume, qb.volume, 1e-9), "{} vs {}", qa.volume, qb.volume);
        prop_assert!(close(qa.signed_distance, qb.signed_distance, 1e-6));
    }

    #[test]
    fn epsilon_never_decreases_with_mu(seed in any::<u64>(), k in 1.0f64..3.0) {
        let a = random_grasp(seed);
        let mut b = a.clone();
        for c in &mut b.contacts { c.mu *= k; }
        let (qa, qb) = (q(&a), q(&b));
        prop_assert!(qb.epsilon >= qa.epsilon - 1e-12, "{} then {}", qa.epsilon, qb.epsilon);
        prop_assert!(qb.signed_distance >= qa.signed_distance - 1e-7);
        prop_assert!(qb.volume >= qa.volume * (1.0 - 1e-12));
    }

    #[test]
    fn sixteen_edges_at_least_eight(seed in any::<u64>()) {
        let a = random_grasp(seed);
        let mut b = a.clone();
        b.cone_edges = 16;
        let (qa, qb) = (q(&a), q(&b));
        prop_assert!(qa.epsilon <= qb.epsilon + 1e-12, "{} vs {}", qa.epsilon, qb.epsilon);
    }

    #[test]
    fn duplicate_or_interior_wrench_changes_nothing(seed in any::<u64>(), i in 0usize..1000, wts in prop::array::uniform4(0.0f64..1.0)) {
        let w = primitive_wrenches(&random_grasp(seed));
        let base = evaluate_wrenches(&w, &QualityOptions::default());
        let mut dup = w.clone();
        dup.push(w[i % w.len()]);
        let mut inner = w.clone();
        let total: f64 = wts.iter().sum::<f64>() + 1e-3;
        let mut c = Vector6::zeros();
        for (k, wt) in wts.iter().enumerate() { c += w[(i + 7 * k) % w.len()] * (*wt / total); }
        c += w[(i + 3) % w.len()] * (1e-3 / total);
        inner.push(c);
        for other in [dup, inner] {
            let o = evaluate_wrenches(&other, &QualityOptions::default());
            prop_assert_eq!(o.force_closure, base.force_closure);
            prop_assert!(close(o.epsilon, base.epsilon, 1e-9));
            prop_assert!(close(o.volume, base.volume, 1e-9));
        }
    }

    /// max_i u·w_i ≥ ε (signed distance) for every sampled unit u, with equality along the
    /// worst wrench direction.
    #[test]
    fn support_function_check(seed in any::<u64>()) {
        let set = random_grasp(seed);
        let w = primitive_wrenches(&set);
        let r = q(&set);
        let u = Vector6::from(r.worst_wrench);
        prop_assert!((u.norm() - 1.0).abs() < 1e-9);
        prop_assert!((h(&w, &u) - r.signed_distance).abs() < 1e-7, "h(u*) {} sd {}", h(&w, &u), r.signed_distance);
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5eed);
        for _ in 0..3000 {
            let v = Vector6::from_fn(|_, _| rng.random_range(-1.0..1.0f64));
            if v.norm() < 1e-3 { continue; }
            let v = v.normalize();
            prop_assert!(h(&w, &v) >= r.signed_distance - 1e-9);
            // Small perturbations of u* never go below either (u* is a local minimum).
            let p = (u + 1e-3 * v).normalize();
            prop_assert!(h(&w, &p) >= r.signed_distance - 1e-9);
        }
        if r.force_closure {
            prop_assert!(close(r.epsilon, r.signed_distance, 0.0));
        } else {
            prop_assert_eq!(r.epsilon, 0.0);
        }
    }
}

/// Projected (accelerated) gradient on the simplex for min |Wλ|²: a second method for the
/// nearest point.
fn nearest_by_projected_gradient(w: &[Vector6<f64>]) -> Vector6<f64> {
    fn project(v: &mut [f64]) {
        let mut s: Vec<f64> = v.to_vec();
        s.sort_by(|a, b| b.total_cmp(a));
        let mut cum = 0.0;
        let mut theta = 0.0;
        for (k, x) in s.iter().enumerate() {
            cum += x;
            let t = (cum - 1.0) / (k + 1) as f64;
            if x - t > 0.0 {
                theta = t;
            }
        }
        v.iter_mut().for_each(|x| *x = (*x - theta).max(0.0));
    }
    let n = w.len();
    let lip = 2.0 * w.iter().map(|x| x.norm_squared()).sum::<f64>();
    let mut lam = vec![1.0 / n as f64; n];
    let mut y = lam.clone();
    let mut tk = 1.0f64;
    for _ in 0..60_000 {
        let p: Vector6<f64> = w.iter().zip(&y).fold(Vector6::zeros(), |a, (x, l)| a + x * *l);
        let mut next: Vec<f64> = y.iter().zip(w).map(|(l, x)| l - 2.0 * x.dot(&p) / lip).collect();
        project(&mut next);
        let tn = (1.0 + (1.0 + 4.0 * tk * tk).sqrt()) / 2.0;
        y = next.iter().zip(&lam).map(|(a, b)| a + (tk - 1.0) / tn * (a - b)).collect();
        lam = next;
        tk = tn;
    }
    w.iter().zip(&lam).fold(Vector6::zeros(), |a, (x, l)| a + x * *l)
}

/// Grasps whose origin is outside the hull: every contact pushes with a positive z component.
#[test]
fn signed_distance_outside() {
    let mut checked = 0;
    for seed in 0..40u64 {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let k = rng.random_range(1..=4);
        let contacts = (0..k)
            .map(|_| {
                let mut p = unit(&mut rng);
                p.z = -p.z.abs();
                let n = (Vector3::z() + 0.5 * unit(&mut rng)).normalize();
                PointContact {
                    position: Point3::from(p),
                    normal: n,
                    mu: rng.random_range(0.0..0.6),
                    tangent: None,
                }
            })
            .collect();
        let set = ContactSet {
            cone_edges: 8,
            torque_origin: Point3::origin(),
            torque_radius: 1.0,
            contacts,
        };
        let w = primitive_wrenches(&set);
        let r = q(&set);
        assert!(!r.force_closure);
        let p = nearest_point(&w).unwrap();
        assert!(r.signed_distance < 0.0, "{r:?}");
        assert!((r.signed_distance + p.norm()).abs() < 1e-12);
        // Optimality certificate: p·w_i ≥ |p|² for all i (p is the nearest point).
        for x in &w {
            assert!(p.dot(x) >= p.norm_squared() - 1e-8, "certificate");
        }
        let g = nearest_by_projected_gradient(&w);
        assert!(
            (g.norm() - p.norm()).abs() < 1e-5 * p.norm().max(1e-3),
            "seed {seed}: {} vs {}",
            g.norm(),
            p.norm()
        );
        // And the worst direction attains it: h(u) = signed distance.
        let u = Vector6::from(r.worst_wrench);
        assert!((h(&w, &u) - r.signed_distance).abs() < 1e-7);
        checked += 1;
    }
    assert_eq!(checked, 40);
}

#[test]
fn nearest_point_small_cases() {
    let a = Vector6::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    let b = Vector6::new(0.0, 1.0, 0.0, 0.0, 0.0, 0.0);
    let p = nearest_point(&[a, b]).unwrap();
    assert!((p - Vector6::new(0.5, 0.5, 0.0, 0.0, 0.0, 0.0)).norm() < 1e-10);
    assert_eq!(nearest_point(&[a]).unwrap(), a);
    assert!(nearest_point(&[]).is_none());
    // Origin inside: the nearest point is the origin.
    let p = nearest_point(&[a, -a, b, -b]).unwrap();
    assert!(p.norm() < 1e-9);
}
