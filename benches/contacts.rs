//! Contact location for the Barrett on the phone (grasp 1's seed, backed off 3 mm) over a
//! sequence of small seeded random wrist steps (≤ 0.5 mm, ≤ 0.005 rad per step): warm against
//! cold search, time per `locate` call and clearance queries per call.
//!
//! The sequence is walked forward and back (ping-pong), so every call, wrap-around included, is
//! one small step from the previous one.
//!
//! `locate_optimiser_poses`: the same comparison over the optimiser's own pose sequence (the
//! 259 configurations Nelder–Mead evaluates from starts/paper-barrett-2.toml, in its order).
//!
//! Further groups (figures in docs/readme-bench-clearance.md):
//! - `clearance_query_phone`: one clearance query (a Barrett link near the phone, by a fresh
//!   counter: no memory of nearby triangles), parry's mesh query against the hull-certified GJK
//!   the phone gets by default;
//! - `locate_barrett_phone_methods`: the locator, cold and warm, with each clearance method;
//! - `scan_baseline`: the classic fixed-step scan (0.01 rad steps, then bisection) closing the
//!   Barrett's fingers, against the locator;
//! - `eval_barrett_phone`: a full evaluation (contacts, analysis, quality) of grasp 1;
//! - `sphere_scaling`: the same hand closing on UV spheres of ≈1k, 10k and 100k triangles
//!   (50 mm radius, in front of the palm): time per clearance query and per located grasp,
//!   parry's mesh query against the tight-bound BVH traversal.
//!
//! `cargo bench --bench contacts`

use criterion::{criterion_group, criterion_main, Criterion};
use grasp_opt::contact::clearance::{Clearance, Method};
use grasp_opt::contact::locate::{
    locate, Configuration, ContactSearch, LocateOptions, LocatorState,
};
use grasp_opt::evaluate::evaluate;
use grasp_opt::kinematics;
use grasp_opt::model::grasp::GraspFile;
use grasp_opt::model::{Hand, Link, Object};
use grasp_opt::optimise::minimise;
use grasp_opt::optimise::objective::GraspProblem;
use grasp_opt::quality::QualityOptions;
use nalgebra::{Isometry3, Point3, Vector3};
use parry3d_f64::shape::{TriMesh, TriMeshFlags};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;
use std::path::Path;
use std::time::{Duration, Instant};

const STEPS: usize = 50;

fn load() -> GraspFile {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("starts/paper-barrett-1.toml");
    GraspFile::load(&path).expect("grasp 1")
}

/// The ping-pong pose sequence (forward then back, without repeating the ends).
fn poses(grasp: &GraspFile) -> Vec<Configuration> {
    let seed = grasp.config.wrist * Isometry3::translation(0.0, 0.0, -3e-3);
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let (mut t, mut w) = (Vector3::<f64>::zeros(), Vector3::<f64>::zeros());
    let mut forward = Vec::with_capacity(STEPS);
    for _ in 0..STEPS {
        let mut r = || rng.random_range(-1.0..1.0);
        t += Vector3::new(r(), r(), r()) * 0.5e-3;
        w += Vector3::new(r(), r(), r()) * 0.005;
        t = t.map(|v| v.clamp(-2e-3, 2e-3));
        w = w.map(|v| v.clamp(-0.01, 0.01));
        forward.push(Configuration {
            wrist: seed * Isometry3::new(t, w),
            dofs: grasp.config.dofs.clone(),
        });
    }
    let back: Vec<_> = forward[1..STEPS - 1].iter().rev().cloned().collect();
    forward.extend(back);
    forward
}

fn options(grasp: &GraspFile, search: ContactSearch) -> LocateOptions {
    LocateOptions { threshold: grasp.threshold, search, ..LocateOptions::default() }
}

/// Clearance queries per call over `laps` laps of the sequence from a fresh state (the first
/// call of a warm run is cold; later laps are all warm).
fn queries_per_call(
    grasp: &GraspFile,
    seq: &[Configuration],
    search: ContactSearch,
    laps: usize,
) -> f64 {
    let o = options(grasp, search);
    let mut state = LocatorState::default();
    let total: usize = (0..laps)
        .flat_map(|_| seq)
        .map(|c| locate(&grasp.hand, &grasp.object, c, &o, &mut state).queries)
        .sum();
    total as f64 / (laps * seq.len()) as f64
}

/// Times one located grasp: the poses of `seq` in order, cyclically, with one locator state.
fn locate_cyclically(
    b: &mut criterion::Bencher,
    grasp: &GraspFile,
    seq: &[Configuration],
    o: &LocateOptions,
) {
    let mut state = LocatorState::default();
    let mut i = 0;
    b.iter(|| {
        let l = locate(&grasp.hand, &grasp.object, &seq[i], o, &mut state);
        i = (i + 1) % seq.len();
        black_box(l.queries)
    })
}

/// Warm against cold over `seq`, located in order and cyclically: prints the clearance queries
/// per call (`laps` laps) and times one located grasp in the criterion group `name`.
fn bench_sequence(
    c: &mut Criterion,
    name: &str,
    grasp: &GraspFile,
    seq: &[Configuration],
    laps: usize,
) {
    let warm_q = queries_per_call(grasp, seq, ContactSearch::Warm, laps);
    let cold_q = queries_per_call(grasp, seq, ContactSearch::Cold, laps);
    println!(
        "{name} ({} poses): clearance queries per locate call: warm {warm_q:.1}, cold \
         {cold_q:.1}, cold/warm {:.2}",
        seq.len(),
        cold_q / warm_q
    );
    let mut g = group(c, name);
    for (label, search) in [("warm", ContactSearch::Warm), ("cold", ContactSearch::Cold)] {
        let o = options(grasp, search);
        g.bench_function(label, |b| locate_cyclically(b, grasp, seq, &o));
    }
    g.finish();
}

fn bench(c: &mut Criterion) {
    let grasp = load();
    bench_sequence(c, "locate_barrett_phone", &grasp, &poses(&grasp), 2);
}

/// The configurations the optimiser evaluates from `starts/paper-barrett-2.toml`, in order.
fn optimiser_poses() -> (GraspFile, Vec<Configuration>) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("starts/paper-barrett-2.toml");
    let grasp = GraspFile::load(&path).expect("grasp 2");
    let problem = GraspProblem::from_file(&grasp, ContactSearch::Warm);
    let settings = problem.file_settings();
    let mut seq = Vec::new();
    let mut state = LocatorState::default();
    let quality = QualityOptions { compute_volume: false };
    let x0 = vec![0.0; problem.variables.len()];
    minimise(
        |x: &[f64]| {
            let config = problem.configuration(x);
            let e = evaluate(&grasp, &config, ContactSearch::Warm, &quality, &mut state);
            seq.push(config);
            problem.cost_of(&e, x)
        },
        &x0,
        &settings,
    );
    (grasp, seq)
}

/// Warm against cold over the optimiser's pose sequence (one lap: its end is no small step from
/// its start).
fn bench_optimiser_poses(c: &mut Criterion) {
    let (grasp, seq) = optimiser_poses();
    bench_sequence(c, "locate_optimiser_poses", &grasp, &seq, 1);
}

/// The classic closing: the finger's closing DOF steps 0.01 rad from its open limit until a
/// moving link collides (clearance 0), then bisects between the last free and the colliding
/// angle until the clearance lies in (0, threshold]. Returns the DOF value reached and the
/// clearance queries made.
fn scan_finger(
    hand: &Hand,
    object: &Object,
    config: &Configuration,
    chain: usize,
    threshold: f64,
) -> (f64, usize) {
    const STEP: f64 = 0.01;
    let c = &hand.chains[chain];
    let closing = c.closing.expect("a closing finger");
    let dof = &hand.dofs[closing.dof];
    let (open, shut) =
        if closing.direction > 0.0 { (dof.min, dof.max) } else { (dof.max, dof.min) };
    let first = c.closing_joints()[0];
    let moving: Vec<&Link> =
        c.links.iter().filter(|l| l.joint.is_some_and(|j| j >= first)).collect();
    let base = config.wrist * c.base;
    let mut dofs = config.dofs.clone();
    let mut clearance = Clearance::new(object);
    let mut at = |v: f64, clearance: &mut Clearance| -> f64 {
        dofs[closing.dof] = v;
        let joints = &kinematics::joint_values(hand, &dofs)[chain];
        let poses = kinematics::forward_chain(c, &base, joints);
        moving
            .iter()
            .map(|l| {
                let k = c.links.iter().position(|m| std::ptr::eq(m, *l)).unwrap_or(0);
                clearance.of_link(l, &poses.links[k])
            })
            .fold(f64::INFINITY, f64::min)
    };
    let span = (shut - open).abs();
    let mut free = 0.0;
    loop {
        let u = (free + STEP).min(span);
        let d = at(open + closing.direction * u, &mut clearance);
        if d > 0.0 && d <= threshold {
            return (open + closing.direction * u, clearance.queries);
        }
        if d <= 0.0 {
            let (mut lo, mut hi) = (free, u);
            for _ in 0..60 {
                let mid = (lo + hi) / 2.0;
                let d = at(open + closing.direction * mid, &mut clearance);
                if d > 0.0 && d <= threshold {
                    return (open + closing.direction * mid, clearance.queries);
                }
                if d > threshold {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            return (open + closing.direction * lo, clearance.queries);
        }
        if u >= span {
            return (shut, clearance.queries);
        }
        free = u;
    }
}

/// Every link of the hand (palm first) at the located configuration of `config`.
fn located_links<'h>(
    hand: &'h Hand,
    object: &Object,
    config: &Configuration,
    threshold: f64,
) -> Vec<(&'h Link, Isometry3<f64>)> {
    let o = LocateOptions { threshold, search: ContactSearch::Cold, ..LocateOptions::default() };
    let l = locate(hand, object, config, &o, &mut LocatorState::default());
    let poses = kinematics::forward(hand, &config.wrist, &l.joints);
    let mut out = vec![(&hand.palm, poses.palm)];
    for (c, chain) in hand.chains.iter().enumerate() {
        for (k, link) in chain.links.iter().enumerate() {
            out.push((link, poses.chains[c].links[k]));
        }
    }
    out
}

/// One clearance query of `link` at `pose` with `method` by a fresh counter (with no memory of
/// nearby triangles from earlier queries: the queries of a contact search use it, see the
/// locate benches) and the number of pieces it queried.
fn fresh_query(object: &Object, method: Method, link: &Link, pose: &Isometry3<f64>) -> usize {
    let mut c = Clearance::with_method(object, method);
    black_box(c.of_link(link, pose));
    c.queries
}

/// Mean time of one fresh clearance query over `links` with `method` (ns), best of a few rounds.
fn query_ns(object: &Object, links: &[(&Link, Isometry3<f64>)], method: Method) -> f64 {
    let rounds = 5;
    let mut best = f64::INFINITY;
    for _ in 0..rounds {
        let start = Instant::now();
        let (mut reps, mut queries) = (0, 0);
        while start.elapsed() < Duration::from_millis(200) || reps == 0 {
            for (l, p) in links {
                queries += fresh_query(object, method, l, p);
            }
            reps += 1;
        }
        best = best.min(start.elapsed().as_secs_f64() * 1e9 / queries as f64);
    }
    best
}

/// The phone's convex hull as a (convex) object.
fn phone_hull(phone: &Object) -> Object {
    let shape = phone.hull.as_ref().expect("the phone's hull").shape.clone();
    let (v, t) = shape.to_trimesh();
    let volume = parry3d_f64::shape::Shape::mass_properties(&shape, 1.0).mass();
    let mesh = TriMesh::with_flags(v, t, TriMeshFlags::ORIENTED).expect("hull mesh");
    let hull = grasp_opt::model::object::hull_of(&mesh, volume);
    assert!(hull.as_ref().is_some_and(|h| h.convex));
    Object { name: "phone hull".into(), mesh, hull, volume, ..phone.clone() }
}

fn group<'a>(
    c: &'a mut Criterion,
    name: &str,
) -> criterion::BenchmarkGroup<'a, criterion::measurement::WallTime> {
    let mut g = c.benchmark_group(name);
    g.sample_size(10).measurement_time(Duration::from_secs(3)).warm_up_time(Duration::from_secs(1));
    g
}

fn bench_methods(c: &mut Criterion) {
    let grasp = load();
    let seq = poses(&grasp);
    let mut links = Vec::new();
    for config in seq.iter().step_by(5) {
        links.extend(located_links(&grasp.hand, &grasp.object, config, grasp.threshold));
    }
    let hull = grasp.object.hull.as_ref().expect("the phone's hull");
    let certified = links
        .iter()
        .flat_map(|(l, p)| l.pieces.iter().map(move |pc| (p * pc.local, &pc.shape)))
        .filter(|(p, s)| grasp_opt::contact::clearance::hull_distance(hull, p, s).is_some())
        .count();
    println!(
        "phone: default clearance method {:?}; hull certifies {certified} of {} located link poses",
        Method::auto(&grasp.object),
        links.len()
    );
    let hull_object = phone_hull(&grasp.object);
    let convex_mesh_ns = query_ns(&hull_object, &links, Method::Mesh);
    let convex_ns = query_ns(&hull_object, &links, Method::Convex);
    println!(
        "phone's convex hull as the object: mesh (parry) {convex_mesh_ns:.0} ns, convex GJK {convex_ns:.0} ns per query; mesh/convex {:.2}",
        convex_mesh_ns / convex_ns
    );
    let mesh_ns = query_ns(&grasp.object, &links, Method::Mesh);
    let hull_ns = query_ns(&grasp.object, &links, Method::Hull);
    let bvh_ns = query_ns(&grasp.object, &links, Method::Bvh);
    println!(
        "phone clearance query: mesh (parry) {mesh_ns:.0} ns, hull {hull_ns:.0} ns, bvh {bvh_ns:.0} ns; mesh/hull {:.2}",
        mesh_ns / hull_ns
    );
    let mut g = group(c, "clearance_query_phone");
    for (name, method) in [("mesh", Method::Mesh), ("hull", Method::Hull), ("bvh", Method::Bvh)] {
        g.bench_function(name, |b| {
            let mut i = 0;
            b.iter(|| {
                let (l, p) = &links[i];
                i = (i + 1) % links.len();
                fresh_query(&grasp.object, method, l, p)
            })
        });
    }
    g.finish();

    let mut g = group(c, "locate_barrett_phone_methods");
    for (name, method) in [("mesh", Method::Mesh), ("hull", Method::Hull), ("bvh", Method::Bvh)] {
        for search in [ContactSearch::Warm, ContactSearch::Cold] {
            let o = options(&grasp, search);
            g.bench_function(format!("{name}_{search:?}").to_lowercase(), |b| {
                Method::force(Some(method));
                locate_cyclically(b, &grasp, &seq, &o);
                Method::force(None);
            });
        }
    }
    g.finish();
}

fn bench_scan(c: &mut Criterion) {
    let grasp = load();
    let seq = poses(&grasp);
    let closing: Vec<usize> =
        (0..grasp.hand.chains.len()).filter(|&k| grasp.hand.chains[k].closing.is_some()).collect();
    let (mut scan_q, mut worst) = (0, 0.0f64);
    let cold = options(&grasp, ContactSearch::Cold);
    for (i, config) in seq.iter().enumerate() {
        let l = locate(&grasp.hand, &grasp.object, config, &cold, &mut LocatorState::default());
        for &k in &closing {
            let (v, q) = scan_finger(&grasp.hand, &grasp.object, config, k, grasp.threshold);
            if i == 0 {
                let f = l.fingers.iter().find(|f| f.chain == k);
                let dof = grasp.hand.chains[k].closing.expect("closing").dof;
                println!(
                    "finger {k}: scan stops at {v:.4} rad after {q} queries; locator {:.4} rad, joints {:?}, {f:?}",
                    l.dofs[dof], l.joints[k]
                );
            }
            scan_q += q;
            // The scan has no breakaway: compare with the locator's first stop (where the
            // proximal joint stayed).
            let chain = &grasp.hand.chains[k];
            let j = &chain.joints[chain.closing_joints()[0]];
            let first_stop = (l.joints[k][chain.closing_joints()[0]] - j.offset) / j.ratio;
            worst = worst.max((v - first_stop).abs());
        }
    }
    let per_finger = scan_q as f64 / (seq.len() * closing.len()) as f64;
    let warm_q = queries_per_call(&grasp, &seq, ContactSearch::Warm, 2);
    let cold_q = queries_per_call(&grasp, &seq, ContactSearch::Cold, 2);
    println!(
        "fixed-step scan: {per_finger:.1} clearance queries per finger, {:.1} per hand ({} fingers, palm not checked); locator per hand (palm and all fingers, breakaway): cold {cold_q:.1}, warm {warm_q:.1}; scan/cold {:.1}, scan/warm {:.1}; largest |scan − locator's first stop| {worst:.2e} rad",
        per_finger * closing.len() as f64,
        closing.len(),
        per_finger * closing.len() as f64 / cold_q,
        per_finger * closing.len() as f64 / warm_q,
    );
    let mut g = group(c, "scan_baseline");
    g.bench_function("scan_one_finger", |b| {
        let mut i = 0;
        b.iter(|| {
            let r = scan_finger(&grasp.hand, &grasp.object, &seq[i], closing[0], grasp.threshold);
            i = (i + 1) % seq.len();
            black_box(r)
        })
    });
    g.bench_function("scan_all_fingers", |b| {
        let mut i = 0;
        b.iter(|| {
            for &k in &closing {
                black_box(scan_finger(&grasp.hand, &grasp.object, &seq[i], k, grasp.threshold));
            }
            i = (i + 1) % seq.len();
        })
    });
    g.finish();
}

fn bench_eval(c: &mut Criterion) {
    let grasp = load();
    let q = QualityOptions::default();
    let e = evaluate(&grasp, &grasp.config, ContactSearch::Cold, &q, &mut LocatorState::default());
    println!(
        "eval grasp 1: {} contacts, force closure {}, ε {:.4}, v {:.4}; locate {:?}, quality {:?}",
        e.contact_set.contacts.len(),
        e.quality.force_closure,
        e.quality.epsilon,
        e.quality.volume,
        e.locate_time,
        e.quality_time
    );
    let mut g = group(c, "eval_barrett_phone");
    g.bench_function("cold", |b| {
        b.iter(|| {
            let mut state = LocatorState::default();
            black_box(evaluate(&grasp, &grasp.config, ContactSearch::Cold, &q, &mut state))
        })
    });
    g.finish();
}

/// A UV sphere mesh (see `grasp_opt::model::geometry::uv_sphere`).
fn uv_sphere(centre: Point3<f64>, radius: f64, lat: usize, lon: usize) -> TriMesh {
    let (v, t) = grasp_opt::model::geometry::uv_sphere(centre, radius, lat, lon);
    TriMesh::with_flags(v, t, TriMeshFlags::ORIENTED).expect("sphere mesh")
}

/// The sphere as an object in front of grasp 1's palm (its centre 53 mm along the approach
/// direction), with no hull: the mesh paths are what is measured.
fn sphere_object(grasp: &GraspFile, lat: usize, lon: usize) -> Object {
    let radius = 0.05;
    let centre = grasp.config.wrist * Point3::new(0.0, 0.0, radius + 0.003);
    let mesh = uv_sphere(centre, radius, lat, lon);
    Object {
        name: format!("sphere-{}", mesh.indices().len()),
        mesh,
        hull: None,
        volume: 4.0 / 3.0 * std::f64::consts::PI * radius.powi(3),
        center_of_mass: centre,
        max_radius: radius,
        ..grasp.object.clone()
    }
}

fn bench_spheres(c: &mut Criterion) {
    let grasp = load();
    let cold = options(&grasp, ContactSearch::Cold);
    let mut g = group(c, "sphere_scaling");
    for (lat, lon) in [(16, 32), (50, 100), (158, 316)] {
        let sphere = sphere_object(&grasp, lat, lon);
        let n = sphere.triangles();
        let links = located_links(&grasp.hand, &sphere, &grasp.config, grasp.threshold);
        let mesh_ns = query_ns(&sphere, &links, Method::Mesh);
        let bvh_ns = query_ns(&sphere, &links, Method::Bvh);
        let locate_cold =
            || locate(&grasp.hand, &sphere, &grasp.config, &cold, &mut LocatorState::default());
        let mut per_grasp = Vec::new();
        for method in [Method::Mesh, Method::Bvh] {
            Method::force(Some(method));
            let l = locate_cold();
            let start = Instant::now();
            let mut reps = 0;
            while start.elapsed() < Duration::from_millis(500) || reps < 3 {
                black_box(locate_cold());
                reps += 1;
            }
            per_grasp.push((
                start.elapsed().as_secs_f64() * 1e3 / reps as f64,
                l.queries,
                l.fingers.clone(),
            ));
        }
        Method::force(None);
        assert_eq!(per_grasp[0].2, per_grasp[1].2, "same outcome with either method");
        println!(
            "sphere {n} triangles ({:?} by default): clearance query mesh {:.1} µs, bvh {:.1} µs ({:.1}×); located grasp (cold, {} queries) mesh {:.2} ms, bvh {:.2} ms ({:.1}×)",
            Method::auto(&sphere),
            mesh_ns / 1e3,
            bvh_ns / 1e3,
            mesh_ns / bvh_ns,
            per_grasp[1].1,
            per_grasp[0].0,
            per_grasp[1].0,
            per_grasp[0].0 / per_grasp[1].0
        );
        for (name, method) in [("mesh", Method::Mesh), ("bvh", Method::Bvh)] {
            g.bench_function(format!("query_{name}_{n}"), |b| {
                let mut i = 0;
                b.iter(|| {
                    let (l, p) = &links[i];
                    i = (i + 1) % links.len();
                    fresh_query(&sphere, method, l, p)
                })
            });
        }
        g.bench_function(format!("locate_cold_{n}"), |b| b.iter(|| black_box(locate_cold())));
    }
    g.finish();
}

criterion_group!(
    benches,
    bench,
    bench_optimiser_poses,
    bench_methods,
    bench_scan,
    bench_eval,
    bench_spheres
);
criterion_main!(benches);
