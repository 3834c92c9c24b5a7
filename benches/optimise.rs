//! A full Nelder–Mead run (`GraspProblem::optimise`) from `starts/paper-barrett-2.toml`, with warm
//! and with cold contact search. Both must reach the same optimum; it is printed once, with the
//! run's time split into locating contacts (what the search mode changes) and the rest.
//!
//! `cargo bench --bench optimise`

use criterion::{criterion_group, criterion_main, Criterion};
use grasp_opt::contact::locate::ContactSearch;
use grasp_opt::model::grasp::GraspFile;
use grasp_opt::optimise::objective::{GraspOptimum, GraspProblem};
use std::hint::black_box;
use std::path::Path;
use std::time::{Duration, Instant};

fn run(grasp: &GraspFile, search: ContactSearch) -> GraspOptimum {
    let p = GraspProblem::from_file(grasp, search);
    p.optimise(&p.file_settings(), |_| {})
}

fn bench(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("starts/paper-barrett-2.toml");
    let grasp = GraspFile::load(&path).expect("grasp 2");
    let mut times = Vec::new();
    let mut optima = Vec::new();
    for (name, search) in [("warm", ContactSearch::Warm), ("cold", ContactSearch::Cold)] {
        let start = Instant::now();
        let o = run(&grasp, search);
        times.push(start.elapsed().as_secs_f64());
        let q = &o.optimum.quality;
        println!(
            "{name}: seed ε {:.4} → optimum ε {:.6} v {:.4}, {} evaluations, {} clearance \
             queries, {:.3} s (locating {:.1} ms, analysis and quality {:.1} ms), x = {:?}",
            o.initial.quality.epsilon,
            q.epsilon,
            q.volume,
            o.outcome.evaluations,
            o.clearance_queries,
            times.last().unwrap(),
            o.locate_time.as_secs_f64() * 1e3,
            o.quality_time.as_secs_f64() * 1e3,
            o.outcome.best_x.iter().map(|v| format!("{v:.6}")).collect::<Vec<_>>()
        );
        optima.push(o);
    }
    let (w, c0) = (&optima[0], &optima[1]);
    let same_x = w.outcome.best_x.iter().zip(&c0.outcome.best_x).all(|(a, b)| (a - b).abs() < 1e-6);
    println!(
        "same optimum: {} (|Δε| = {:.2e}); one run cold/warm time {:.2}, queries {:.2}, \
         locating alone {:.2}",
        same_x,
        (w.optimum.quality.epsilon - c0.optimum.quality.epsilon).abs(),
        times[1] / times[0],
        c0.clearance_queries as f64 / w.clearance_queries as f64,
        c0.locate_time.as_secs_f64() / w.locate_time.as_secs_f64()
    );
    assert!(same_x, "warm and cold reach different optima");

    let mut group = c.benchmark_group("optimise_barrett2_nelder_mead");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(5))
        .warm_up_time(Duration::from_secs(1));
    for (name, search) in [("warm", ContactSearch::Warm), ("cold", ContactSearch::Cold)] {
        group.bench_function(name, |b| b.iter(|| black_box(run(&grasp, search).outcome.best_cost)));
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
