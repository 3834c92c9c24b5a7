// scratch: not committed
use grasp_opt::contact::locate::{
    locate, Configuration, ContactSearch, LocateOptions, LocatorState,
};
use grasp_opt::evaluate::evaluate;
use grasp_opt::model::grasp::GraspFile;
use grasp_opt::optimise::objective::GraspProblem;
use grasp_opt::optimise::{minimise_with_progress, Settings};
use grasp_opt::quality::QualityOptions;
use std::time::Instant;
fn main() {
    let grasp = GraspFile::load(std::path::Path::new("starts/paper-barrett-2.toml")).unwrap();
    let p = GraspProblem {
        grasp: &grasp,
        variables: grasp.optimise.variables.clone(),
        objective: grasp.optimise.objective,
        search: ContactSearch::Warm,
    };
    let o = &grasp.optimise;
    let s = Settings {
        method: o.method,
        max_evaluations: o.max_evaluations,
        tolerance: o.tolerance,
        initial_step: p.steps(),
        seed: o.seed,
    };
    let mut seq: Vec<Configuration> = Vec::new();
    let mut state = LocatorState::default();
    let q = QualityOptions { compute_volume: false };
    minimise_with_progress(
        |x: &[f64]| {
            let c = p.configuration(x);
            seq.push(c.clone());
            let e = evaluate(&grasp, &c, ContactSearch::Warm, &q, &mut state);
            p.cost_of(&e, x)
        },
        &[0.0; 6],
        &s,
        |_| {},
    );
    let reps: usize = std::env::args().nth(2).map(|s| s.parse().unwrap()).unwrap_or(20);
    for mode in [ContactSearch::Warm, ContactSearch::Cold] {
        if std::env::args().nth(1).as_deref()
            == Some(if mode == ContactSearch::Warm { "cold" } else { "warm" })
        {
            continue;
        }
        let lo =
            LocateOptions { threshold: grasp.threshold, search: mode, ..LocateOptions::default() };
        let mut st = LocatorState::default();
        let mut nq = 0;
        let t = Instant::now();
        for _ in 0..reps {
            for c in &seq {
                nq += locate(&grasp.hand, &grasp.object, c, &lo, &mut st).queries;
            }
        }
        let n = (reps * seq.len()) as f64;
        println!(
            "{mode:?}: {} poses, {:.1} q/call, {:.1} us/call",
            seq.len(),
            nq as f64 / n,
            t.elapsed().as_secs_f64() * 1e6 / n
        );
    }
}
