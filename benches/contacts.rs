//! Contact location for the Barrett on the phone (grasp 1's seed, backed off 3 mm) over a
//! sequence of small seeded random wrist steps (≤ 0.5 mm, ≤ 0.005 rad per step): warm against
//! cold search, time per `locate` call and clearance queries per call.
//!
//! The sequence is walked forward and back (ping-pong), so every call, wrap-around included, is
//! one small step from the previous one.
//!
//! `cargo bench --bench contacts`

use criterion::{criterion_group, criterion_main, Criterion};
use grasp_opt::contact::locate::{
    locate, Configuration, ContactSearch, LocateOptions, LocatorState,
};
use grasp_opt::model::grasp::GraspFile;
use nalgebra::{Isometry3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;
use std::path::Path;
use std::time::Duration;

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

/// Clearance queries per call over two laps of the sequence (the first call of a warm run is
/// cold; the second lap is all warm).
fn queries_per_call(grasp: &GraspFile, seq: &[Configuration], search: ContactSearch) -> f64 {
    let o = options(grasp, search);
    let mut state = LocatorState::default();
    let mut total = 0;
    for c in seq.iter().chain(seq) {
        total += locate(&grasp.hand, &grasp.object, c, &o, &mut state).queries;
    }
    total as f64 / (2 * seq.len()) as f64
}

fn bench(c: &mut Criterion) {
    let grasp = load();
    let seq = poses(&grasp);
    let warm_q = queries_per_call(&grasp, &seq, ContactSearch::Warm);
    let cold_q = queries_per_call(&grasp, &seq, ContactSearch::Cold);
    println!(
        "clearance queries per locate call: warm {warm_q:.1}, cold {cold_q:.1}, cold/warm {:.2}",
        cold_q / warm_q
    );
    let mut group = c.benchmark_group("locate_barrett_phone");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(3))
        .warm_up_time(Duration::from_secs(1));
    for (name, search) in [("warm", ContactSearch::Warm), ("cold", ContactSearch::Cold)] {
        let o = options(&grasp, search);
        group.bench_function(name, |b| {
            let mut state = LocatorState::default();
            let mut i = 0;
            b.iter(|| {
                let l = locate(&grasp.hand, &grasp.object, &seq[i], &o, &mut state);
                i = (i + 1) % seq.len();
                black_box(l.queries)
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
