//! ε + v for 3, 5, 10 and 20 contacts × 8 pyramid edges on random seeded contact sets (contacts
//! on the unit sphere, inward normals tilted up to ~20°, μ = 0.5): the native hull, the full
//! `evaluate` (adds the signed distance when the origin is outside), and with `--features qhull`
//! the same wrench sets through Qhull (`Qt`).
//!
//! Group `fast_vs_hull` (issue #6) times, on the same primitive wrenches, the fast boundary
//! search (`fast::boundary_distance`: GJK / EPA on the support function, no hull) against the
//! full hull path `evaluate_wrenches` with ε only (`compute_volume: false`) and with ε + v.
//!
//! Group `fast_barrett_phone` times `fast::evaluate` (primitive wrenches, then GJK / EPA) on the
//! contact sets the optimiser really measures: the Barrett hand on the phone at the poses of
//! starts/paper-barrett-1.toml (16 contacts, 128 wrenches) and paper-barrett-2.toml (12 contacts,
//! 96 wrenches), located and analysed once by `grasp_opt::evaluate::evaluate`; and, as
//! `hull_evaluate`, the full `evaluate` (6-D hull, ε + v) the optimiser runs on them at its seed
//! and its optimum.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use grasp_opt::contact::locate::{ContactSearch, LocatorState};
use grasp_opt::contact_set::{ContactSet, PointContact};
use grasp_opt::model::grasp::GraspFile;
use grasp_opt::quality::fast::{self, boundary_distance_with, FastWorkspace};
use grasp_opt::quality::{evaluate, evaluate_wrenches, primitive_wrenches, Hull, QualityOptions};
use nalgebra::{Point3, Vector3, Vector6};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;
use std::path::Path;
use std::time::Duration;

fn unit(rng: &mut ChaCha8Rng) -> Vector3<f64> {
    loop {
        let v = Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0));
        if v.norm() > 0.1 && v.norm() < 1.0 {
            return v.normalize();
        }
    }
}

fn sets(contacts: usize, count: usize) -> Vec<ContactSet> {
    let mut rng = ChaCha8Rng::seed_from_u64(1999 + contacts as u64);
    (0..count)
        .map(|_| ContactSet {
            cone_edges: 8,
            torque_origin: Point3::origin(),
            torque_radius: 1.0,
            contacts: (0..contacts)
                .map(|_| {
                    let p = unit(&mut rng);
                    PointContact {
                        position: Point3::from(p),
                        normal: (-p + 0.35 * unit(&mut rng)).normalize(),
                        mu: 0.5,
                        tangent: None,
                    }
                })
                .collect(),
        })
        .collect()
}

fn native_eps_v(w: &[Vector6<f64>]) -> (f64, f64) {
    match Hull::<6>::new(w) {
        Ok(h) => (h.nearest_facet(&Vector6::zeros()).map_or(0.0, |f| f.1.max(0.0)), h.volume()),
        Err(_) => (0.0, 0.0),
    }
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("quality");
    g.sample_size(20)
        .measurement_time(Duration::from_secs(3))
        .warm_up_time(Duration::from_millis(500));
    for n in [3usize, 5, 10, 20] {
        let s = sets(n, 8);
        let ws: Vec<Vec<Vector6<f64>>> = s.iter().map(primitive_wrenches).collect();
        let mut k = 0;
        g.bench_with_input(BenchmarkId::new("native_hull_eps_v", n), &ws, |b, ws| {
            b.iter(|| {
                k = (k + 1) % ws.len();
                black_box(native_eps_v(&ws[k]))
            })
        });
        let mut k = 0;
        g.bench_with_input(BenchmarkId::new("native_evaluate", n), &s, |b, s| {
            b.iter(|| {
                k = (k + 1) % s.len();
                black_box(evaluate(&s[k], &QualityOptions::default()))
            })
        });
        #[cfg(feature = "qhull")]
        {
            let mut k = 0;
            g.bench_with_input(BenchmarkId::new("qhull_eps_v", n), &ws, |b, ws| {
                b.iter(|| {
                    k = (k + 1) % ws.len();
                    black_box(
                        grasp_opt::quality::qhull_backend::hull6(&ws[k])
                            .map(|h| (h.min_facet_distance, h.volume)),
                    )
                })
            });
        }
    }
    g.finish();
}

fn bench_fast_vs_hull(c: &mut Criterion) {
    let mut g = c.benchmark_group("fast_vs_hull");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(2))
        .warm_up_time(Duration::from_millis(300));
    for n in [3usize, 5, 10, 20] {
        let ws: Vec<Vec<Vector6<f64>>> = sets(n, 8).iter().map(primitive_wrenches).collect();
        let mut k = 0;
        let mut fws = FastWorkspace::default();
        g.bench_with_input(BenchmarkId::new("fast_eps", n), &ws, |b, ws| {
            b.iter(|| {
                k = (k + 1) % ws.len();
                black_box(boundary_distance_with(&ws[k], &mut fws).signed_distance)
            })
        });
        let eps_only = QualityOptions { compute_volume: false };
        let mut k = 0;
        g.bench_with_input(BenchmarkId::new("hull_eps", n), &ws, |b, ws| {
            b.iter(|| {
                k = (k + 1) % ws.len();
                black_box(evaluate_wrenches(&ws[k], &eps_only).signed_distance)
            })
        });
        let mut k = 0;
        g.bench_with_input(BenchmarkId::new("hull_eps_v", n), &ws, |b, ws| {
            b.iter(|| {
                k = (k + 1) % ws.len();
                let q = evaluate_wrenches(&ws[k], &QualityOptions::default());
                black_box((q.signed_distance, q.volume))
            })
        });
    }
    g.finish();
}

/// The contact set the optimiser measures at the start pose of `starts/{name}.toml`.
fn barrett_phone_set(name: &str) -> ContactSet {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("starts/{name}.toml"));
    let grasp = GraspFile::load(&path).expect("grasp file");
    let eps_only = QualityOptions { compute_volume: false };
    let mut state = LocatorState::default();
    let e = grasp_opt::evaluate::evaluate(
        &grasp,
        &grasp.config,
        ContactSearch::Cold,
        &eps_only,
        &mut state,
    );
    e.contact_set
}

fn bench_fast_barrett_phone(c: &mut Criterion) {
    let mut g = c.benchmark_group("fast_barrett_phone");
    g.sample_size(20)
        .measurement_time(Duration::from_secs(3))
        .warm_up_time(Duration::from_millis(500));
    for name in ["paper-barrett-1", "paper-barrett-2"] {
        let set = barrett_phone_set(name);
        g.bench_with_input(BenchmarkId::new("fast_evaluate", name), &set, |b, set| {
            b.iter(|| black_box(fast::evaluate(set).epsilon))
        });
        g.bench_with_input(BenchmarkId::new("hull_evaluate", name), &set, |b, set| {
            b.iter(|| {
                let q = evaluate(set, &QualityOptions::default());
                black_box((q.epsilon, q.volume))
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench, bench_fast_vs_hull, bench_fast_barrett_phone);
criterion_main!(benches);
