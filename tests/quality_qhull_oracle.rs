//! With `--features qhull`: the native hull against real Qhull on 1000+ random seeded wrench
//! sets (ε and v agree to 1e-9 relative), plus the degenerate palm grasps.
#![cfg(feature = "qhull")]

use grasp_opt::quality::qhull_backend::hull6;
use grasp_opt::quality::Hull;
use nalgebra::Vector6;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(1e-300)
}

#[test]
fn native_matches_qhull_on_random_wrench_sets() {
    let mut worst_eps: f64 = 0.0;
    let mut worst_vol: f64 = 0.0;
    let mut compared = 0;
    for seed in 0..1100u64 {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        // Random grasps: 3–8 contacts on the unit sphere, 8-edge pyramids, or random points.
        let w: Vec<Vector6<f64>> = if seed % 4 == 3 {
            let n = rng.random_range(10..80);
            (0..n).map(|_| Vector6::from_fn(|_, _| rng.random_range(-1.0..1.0))).collect()
        } else {
            let k = rng.random_range(3..=8);
            let mut set = grasp_opt::contact_set::ContactSet {
                cone_edges: 8,
                torque_origin: nalgebra::Point3::origin(),
                torque_radius: 1.0,
                contacts: Vec::new(),
            };
            for _ in 0..k {
                let p = loop {
                    let v = nalgebra::Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0));
                    if v.norm() > 0.1 && v.norm() < 1.0 {
                        break v.normalize();
                    }
                };
                let t = nalgebra::Vector3::from_fn(|_, _| rng.random_range(-0.3..0.3));
                set.contacts.push(grasp_opt::contact_set::PointContact {
                    position: nalgebra::Point3::from(p),
                    normal: (-p + t).normalize(),
                    mu: rng.random_range(0.2..1.0),
                    tangent: None,
                });
            }
            grasp_opt::quality::primitive_wrenches(&set)
        };
        let mine = Hull::<6>::new(&w).expect("native hull");
        let theirs = hull6(&w).expect("qhull");
        let e1 = mine.nearest_facet(&Vector6::zeros()).unwrap().1;
        let e2 = theirs.min_facet_distance;
        let de = if e1.abs().max(e2.abs()) < 1e-9 { 0.0 } else { rel(e1, e2) };
        let dv = rel(mine.volume(), theirs.volume);
        worst_eps = worst_eps.max(de);
        worst_vol = worst_vol.max(dv);
        assert!(de <= 1e-9, "seed {seed}: eps {e1} vs {e2}");
        assert!(dv <= 1e-9, "seed {seed}: volume {} vs {}", mine.volume(), theirs.volume);
        compared += 1;
    }
    eprintln!("compared {compared}: worst relative eps {worst_eps:e}, volume {worst_vol:e}");
    assert!(compared >= 1000);
}

/// Palm-flat grasps of a phone-like box (4 coplanar co-normal palm contacts, 2–3 fingers, some
/// line pairs): the native hull must succeed on all; Qhull is compared where it succeeds and its
/// failures are counted (docs/REFERENCE.md: plain Qhull fails on many such sets).
#[test]
fn palm_grasps_against_qhull() {
    use nalgebra::{Point3, Vector3};
    let h = Vector3::new(0.0285, 0.1015, 0.026);
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let (mut qt_fail, mut qt_off, mut qj_fail, mut total) = (0, 0, 0, 0);
    for _ in 0..100 {
        let mu = [0.2, 0.3, 0.5, 1.0][rng.random_range(0..4)];
        let pc = |p: Vector3<f64>, n: Vector3<f64>| grasp_opt::contact_set::PointContact {
            position: Point3::from(p),
            normal: n,
            mu,
            tangent: None,
        };
        let mut contacts = Vec::new();
        let (py, pz) = (rng.random_range(0.2..0.9) * h.y, rng.random_range(0.2..0.9) * h.z);
        for (a, b) in [(-1.0, -1.0), (-1.0, 1.0), (1.0, -1.0), (1.0, 1.0)] {
            contacts.push(pc(Vector3::new(-h.x, a * py, b * pz), Vector3::x()));
        }
        for k in 0..rng.random_range(2..=3) {
            let y = (k as f64 - 1.0) * 0.5 * h.y;
            let z = rng.random_range(-0.5..0.5) * h.z;
            contacts.push(pc(Vector3::new(h.x, y, z), -Vector3::x()));
            if rng.random_bool(0.5) {
                contacts.push(pc(Vector3::new(h.x, y, z + 0.3 * h.z), -Vector3::x()));
            }
        }
        let set = grasp_opt::contact_set::ContactSet {
            cone_edges: 8,
            torque_origin: Point3::origin(),
            torque_radius: h.norm(),
            contacts,
        };
        let w = grasp_opt::quality::primitive_wrenches(&set);
        total += 1;
        let mine = Hull::<6>::new(&w).expect("native hull on a palm grasp");
        let e1 = mine.nearest_facet(&Vector6::zeros()).unwrap().1;
        // Qhull's default (merging, `Qt`) fails or merges non-flat facets on many of these;
        // joggled Qhull (`QJ`) is the oracle here.
        match hull6(&w) {
            Ok(t)
                if rel(e1, t.min_facet_distance) < 1e-9 && rel(mine.volume(), t.volume) < 1e-9 => {}
            Ok(_) => qt_off += 1,
            Err(_) => qt_fail += 1,
        }
        match grasp_opt::quality::qhull_backend::hull6_with(&w, true) {
            Ok(t) => {
                assert!(
                    rel(mine.volume(), t.volume) < 1e-9,
                    "vol {} vs QJ {}",
                    mine.volume(),
                    t.volume
                );
                // QJ's joggle moves its facets by ~1e-11 relative.
                assert!(
                    rel(e1, t.min_facet_distance) < 1e-8,
                    "eps {e1} vs QJ {}",
                    t.min_facet_distance
                );
            }
            Err(_) => qj_fail += 1,
        }
    }
    eprintln!(
        "palm grasps: native ok on {total}/{total}; Qhull Qt errors {qt_fail}, Qt ε or v off by > 1e-9: {qt_off}; QJ errors {qj_fail}"
    );
    assert!(qj_fail < total);
}
