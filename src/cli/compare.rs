//! `grasp-opt compare`: optimise each hand from the same reproducible seeds around one object
//! and tabulate how well each does.

use crate::cli::eval::dofs_by_name;
use crate::cli::start::{toml_path, write_grasp};
use crate::contact::analyse::DEFAULT_MERGE_DISTANCE;
use crate::contact::locate::{Configuration, ContactSearch, LocatorState, DEFAULT_THRESHOLD};
use crate::contact::overlap::LinkOverlap;
use crate::contact_set::DEFAULT_CONE_EDGES;
use crate::evaluate::{best_grasp, evaluate, Evaluation, Ranked};
use crate::model::grasp::{
    missing_friction_pair, GraspFile, ObjectiveKind, OptimiseSection, MAX_LOCAL_REACH,
};
use crate::model::material::used_materials;
use crate::model::{Hand, MaterialTable, Object};
use crate::optimise::objective::GraspProblem;
use crate::optimise::seed::{grasp_frame, hand_seed_poses, SeedOptions};
use crate::optimise::Method;
use crate::quality::QualityOptions;
use crate::text::{count, quality_value};
use crate::{Error, Result};
use nalgebra::{Isometry3, Translation3, Unit, Vector3};
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The step of a seed's search along its approach for where the open hand clears the object (m),
/// for an object of up to [`BACK_OFF_PER_RADIUS`] × this in radius; a larger object's step is
/// its radius / [`BACK_OFF_PER_RADIUS`], so the search takes a few hundred steps at most.
pub const BACK_OFF: f64 = 0.01;
/// See [`BACK_OFF`].
pub const BACK_OFF_PER_RADIUS: f64 = 100.0;
/// The most steps a seed's search for where the open hand clears the object takes.
pub const MAX_BACK_OFF_STEPS: usize = 1000;
/// How many times a seed moves in (when nothing touches) before it is used as is. The search
/// for where the open hand clears the object takes as many steps as crossing the object needs.
pub const SETTLE_STEPS: usize = 10;
/// How many halvings refine the last back-off step.
pub const REFINE_STEPS: usize = 4;

/// Arguments of `grasp-opt compare`.
#[derive(Debug, clap::Args)]
pub struct CompareArgs {
    /// The object file.
    #[arg(long, value_name = "FILE")]
    pub object: PathBuf,
    /// The hand files to compare. Each hand is optimised over the wrist pose (and with
    /// --with-dofs its non-closing DOFs) from its default pre-shape: each DOF at the `default`
    /// its file gives, or where it gives none at 0 (or the nearer end of the DOF's range when 0
    /// lies outside it).
    #[arg(long, value_name = "FILE", num_args = 1.., required = true)]
    pub hands: Vec<PathBuf>,
    /// Also optimise each hand's non-closing DOFs (the Barrett's spread, the DLR hand's
    /// abductions and flexions), starting from the default pre-shape.
    #[arg(long)]
    pub with_dofs: bool,
    /// Seeds per hand (the same approach directions for every hand), 1 to 1000.
    #[arg(long, default_value_t = 8, value_parser = starts_count, allow_negative_numbers = true)]
    pub starts: usize,
    /// Optimisation method.
    #[arg(long, value_enum, default_value_t = Method::NelderMead)]
    pub method: Method,
    /// What to maximise.
    #[arg(long, value_enum, default_value_t = ObjectiveKind::Epsilon)]
    pub objective: ObjectiveKind,
    /// Evaluation budget of each optimisation (1 to 10 000 000), beyond the few that settle its seed against the
    /// object (all are counted in `evaluations`). Each stops earlier at the start files'
    /// default tolerance, 1e-5.
    #[arg(
        long,
        value_name = "N",
        default_value_t = 200,
        value_parser = super::evaluation_budget,
        allow_negative_numbers = true
    )]
    pub max_evaluations: usize,
    /// Contact search of the optimisations: warm reuses the clearance samples of the last
    /// poses; cold starts afresh (the same results, more clearance queries).
    #[arg(long, value_enum, default_value_t = ContactSearch::Warm)]
    pub contact_search: ContactSearch,
    /// Random seed of the seed poses (and of CMA-ES).
    #[arg(long, default_value_t = 1, value_parser = super::seed_value, allow_negative_numbers = true)]
    pub seed: u64,
    /// Extra stand-off along the approach once the open hand is clear of the object (mm), 0 to
    /// 10 000.
    #[arg(long, default_value_t = 10.0, allow_negative_numbers = true)]
    pub standoff_mm: f64,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Write each hand's best grasp (its force-closure optimum with the largest ε, then v) into
    /// this directory, created if missing, as a grasp file named after the hand file
    /// (`barrett.toml`) that `grasp-opt eval` and `render` read. A hand that reached force
    /// closure from no seed gets none.
    #[arg(long, value_name = "DIR")]
    pub out_dir: Option<PathBuf>,
    /// A friction-table override (TOML with [[pair]] a, b, mu entries) merged over the built-in
    /// table, as a grasp file's `materials`.
    #[arg(long, value_name = "FILE")]
    pub materials: Option<PathBuf>,
}

/// One optimisation of a comparison.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Run {
    /// Which seed (0-based).
    pub seed_index: usize,
    /// Whether the optimum is a feasible pose.
    pub feasible: bool,
    /// Force closure at the optimum.
    pub force_closure: bool,
    /// ε at the optimum.
    pub epsilon: f64,
    /// v at the optimum.
    pub volume: f64,
    /// Every DOF's value at the optimum (rad or m, as `eval --json` gives them), by name: the
    /// pre-shape `--with-dofs` chose, and where the closing DOFs stopped.
    pub dofs: BTreeMap<String, f64>,
    /// Why the optimum is not force closure, in the evaluator's words without its measures
    /// ([`no_closure_reason`]); `None` with force closure.
    pub reason: Option<String>,
    /// Links that overlap each other at the optimum (`eval --json`'s `link_overlaps`).
    pub link_overlaps: Vec<LinkOverlap>,
    /// Cost evaluations, seed settling included.
    pub evaluations: usize,
    /// Wall time of this run (s).
    pub elapsed_s: f64,
    /// The optimum's configuration (for `--out-dir`), given as its wrist `pose`, as `--start
    /// --json` gives it: `translation` (m) and `rotation_vector` (rad).
    #[serde(rename = "pose", serialize_with = "wrist_pose")]
    pub config: Configuration,
}

impl Run {
    /// The run as [`best_grasp`] ranks it: runs start from different seeds, so no distance.
    fn ranked(&self) -> Ranked {
        let (force_closure, epsilon, volume) = (self.force_closure, self.epsilon, self.volume);
        Ranked { force_closure, epsilon, volume, distance: 0.0 }
    }
}

/// Serialises a configuration as its wrist pose ([`super::pose_json`]).
fn wrist_pose<S: serde::Serializer>(
    config: &Configuration,
    s: S,
) -> std::result::Result<S::Ok, S::Error> {
    serde::Serialize::serialize(&super::pose_json(&config.wrist), s)
}

/// One hand's row of the table.
#[derive(Debug, Clone, serde::Serialize)]
pub struct HandRow {
    /// The hand's name.
    pub hand: String,
    /// The hand file.
    pub file: PathBuf,
    /// The variables it was optimised over.
    pub variables: Vec<String>,
    /// The best ε over the seeds.
    pub best_epsilon: f64,
    /// The median ε over the seeds.
    pub median_epsilon: f64,
    /// The best v over the seeds whose optimum is force closure (0 when none is): the grasps
    /// the hand can hold, as `best ε` and `--out-dir` count them.
    pub best_volume: f64,
    /// The fraction of seeds whose optimum is force closure.
    pub closure_fraction: f64,
    /// Cost evaluations over all seeds.
    pub evaluations: usize,
    /// Summed run time over all seeds (s).
    pub time_s: f64,
    /// When no seed reached force closure: the most common reason among the optima.
    pub no_closure: Option<NoClosure>,
    /// The grasp file `--out-dir` wrote for the hand's best grasp.
    pub grasp_file: Option<PathBuf>,
    /// Every run.
    pub runs: Vec<Run>,
}

/// Why none of a hand's seeds reached force closure: the reason most of its optima share.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct NoClosure {
    /// The most common [`Run::reason`] (the earliest seed's among equally common ones).
    pub reason: String,
    /// How many of the hand's seeds ended with it.
    pub seeds: usize,
}

/// Why an optimum is not force closure, in the evaluator's words without the measures that
/// would make every seed's differ, so runs that fail alike count together: the locator's reason
/// for an infeasible pose, "no contacts", "the wrenches' hull has fewer than 6 dimensions" (a flat
/// wrench set, [`crate::quality::is_flat`]),
/// "origin outside the hull" (negative signed distance) or "origin on the hull boundary".
/// `None` for a feasible force-closure optimum.
pub fn no_closure_reason(e: &Evaluation) -> Option<String> {
    let q = &e.quality;
    Some(match &e.located.infeasible {
        Some(why) => format!("infeasible pose: {why}"),
        None if q.force_closure => return None,
        None if e.contact_set.contacts.is_empty() => "no contacts".into(),
        None if crate::quality::is_flat(q) => {
            "the wrenches' hull has fewer than 6 dimensions".into()
        }
        None if q.signed_distance < 0.0 => "origin outside the hull".into(),
        None => "origin on the hull boundary".into(),
    })
}

/// The most common reason among `runs` when none is force closure (`None` otherwise).
fn most_common_reason(runs: &[Run]) -> Option<NoClosure> {
    if runs.iter().any(|r| r.force_closure) {
        return None;
    }
    let reasons: Vec<&str> = runs.iter().filter_map(|r| r.reason.as_deref()).collect();
    let count = |a: &str| reasons.iter().filter(|&&b| b == a).count();
    // The first of the most common: `max_by_key` keeps the last maximum, so search reversed.
    let reason = reasons.iter().rev().max_by_key(|&&a| count(a))?;
    Some(NoClosure { reason: reason.to_string(), seeds: count(reason) })
}

/// The median of `v` (0 when empty).
fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(|a, b| a.total_cmp(b));
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// A grasp file for `hand` on `object` at `wrist`, with the comparison's friction table and
/// optimiser settings.
fn grasp_file(
    path: &std::path::Path,
    hand: &Hand,
    object: &Object,
    materials: &MaterialTable,
    wrist: Isometry3<f64>,
    args: &CompareArgs,
) -> GraspFile {
    GraspFile {
        path: path.to_path_buf(),
        hand: hand.clone(),
        object: object.clone(),
        materials: materials.clone(),
        config: Configuration { wrist, dofs: hand.default_dofs() },
        threshold: DEFAULT_THRESHOLD,
        cone_edges: DEFAULT_CONE_EDGES,
        merge_distance: DEFAULT_MERGE_DISTANCE,
        optimise: OptimiseSection {
            method: args.method,
            objective: args.objective,
            variables: variables(hand, args.with_dofs),
            max_evaluations: args.max_evaluations,
            seed: args.seed,
            ..OptimiseSection::default()
        },
    }
}

/// The variables `hand` is optimised over: the wrist pose, and with `with_dofs` its non-closing
/// DOFs in file order.
fn variables(hand: &Hand, with_dofs: bool) -> Vec<String> {
    let mut names = OptimiseSection::default().variables;
    if with_dofs {
        let closing = hand.closing_dofs();
        let free = hand.dofs.iter().enumerate().filter(|(i, _)| !closing.contains(i));
        names.extend(free.map(|(_, d)| d.name.clone()));
    }
    names
}

/// Moves a seed along `approach` (in the palm frame) to where the open hand just clears the
/// object (backing off while it penetrates, moving in while it is clear), backs it off
/// `standoff` further, and then moves it in while nothing touches. `max_travel` bounds the
/// search either way (m). Returns the settled wrist and the evaluations spent.
fn settle(
    grasp: &GraspFile,
    approach: &Unit<Vector3<f64>>,
    max_travel: f64,
    standoff: f64,
) -> (Isometry3<f64>, usize) {
    let mut state = LocatorState::default();
    let fast = QualityOptions { compute_volume: false };
    let mut wrist = grasp.config.wrist;
    let mut evaluations = 0;
    let at = |w: Isometry3<f64>, state: &mut LocatorState| {
        let config = Configuration { wrist: w, dofs: grasp.config.dofs.clone() };
        evaluate(grasp, &config, ContactSearch::Cold, &fast, state)
    };
    let along = |w: Isometry3<f64>, d: f64| w * Translation3::from(approach.into_inner() * d);
    let mut e = at(wrist, &mut state);
    evaluations += 1;
    // Find where along the approach the open hand starts to penetrate: back off while it does,
    // or (when it starts clear) move in until it does, at most `max_travel` either way.
    // A hand whose links reach far (a unit slip in a joint's `d`) makes `max_travel` long: the
    // step grows with it, so the search takes at most MAX_BACK_OFF_STEPS steps.
    let back_off = BACK_OFF
        .max(grasp.object.max_radius / BACK_OFF_PER_RADIUS)
        .max(max_travel / MAX_BACK_OFF_STEPS as f64);
    let steps = (max_travel / back_off).ceil().max(1.0) as usize;
    let clear_at_start = e.located.infeasible.is_none();
    let step = if clear_at_start { back_off } else { -back_off };
    let mut boundary = false;
    for _ in 0..steps {
        let next = along(wrist, step);
        let n = at(next, &mut state);
        evaluations += 1;
        if n.located.infeasible.is_none() != clear_at_start {
            boundary = true;
            if !clear_at_start {
                (wrist, e) = (next, n);
            }
            break;
        }
        (wrist, e) = (next, n);
    }
    if !boundary && clear_at_start {
        // Never touched the object on the way in: go back to the start.
        wrist = grasp.config.wrist;
        e = at(wrist, &mut state);
        evaluations += 1;
    }
    // Refine: `wrist` is clear and `back_off` further in penetrates; halve toward it, down to
    // BACK_OFF / 2^REFINE_STEPS whatever the object's size.
    if boundary {
        let mut step = back_off;
        let halvings = REFINE_STEPS + (back_off / BACK_OFF).log2().ceil() as usize;
        for _ in 0..halvings {
            step /= 2.0;
            let next = along(wrist, step);
            let n = at(next, &mut state);
            evaluations += 1;
            if n.located.infeasible.is_none() {
                (wrist, e) = (next, n);
            }
        }
    }
    if standoff > 0.0 && e.located.infeasible.is_none() {
        wrist = along(wrist, -standoff);
        e = at(wrist, &mut state);
        evaluations += 1;
    }
    if e.located.infeasible.is_none() && e.analysis.contacts.is_empty() {
        for _ in 0..SETTLE_STEPS {
            let next = along(wrist, BACK_OFF / 2.0);
            let n = at(next, &mut state);
            evaluations += 1;
            if n.located.infeasible.is_some() {
                break;
            }
            wrist = next;
            if !n.analysis.contacts.is_empty() {
                break;
            }
        }
    }
    (wrist, evaluations)
}

/// The most seeds per hand: a thousand optimisations per hand take minutes already.
pub const MAX_STARTS: usize = 1000;

/// The parser of `--starts`: a whole number from 1 to [`MAX_STARTS`] (clap's own said "invalid
/// digit found in string" for `-1`).
fn starts_count(text: &str) -> std::result::Result<usize, String> {
    match text.trim().parse::<usize>() {
        Ok(n) if (1..=MAX_STARTS).contains(&n) => Ok(n),
        _ => Err(format!("expected a whole number from 1 to {MAX_STARTS}, found `{text}`")),
    }
}

/// The largest extra stand-off (mm).
pub const MAX_STANDOFF_MM: f64 = MAX_LOCAL_REACH * 1e3;

/// The first file of `files` that is given again (the same file however spelled, when it
/// exists), as its two spellings.
fn repeated_file(files: &[PathBuf]) -> Option<(&PathBuf, &PathBuf)> {
    let same = |p: &PathBuf| std::fs::canonicalize(p).unwrap_or_else(|_| p.clone());
    let keys: Vec<PathBuf> = files.iter().map(same).collect();
    (0..files.len())
        .find_map(|j| (0..j).find(|&i| keys[i] == keys[j]).map(|i| (&files[i], &files[j])))
}

/// Runs the comparison and returns one row per hand, in the order given.
pub fn compare(args: &CompareArgs) -> Result<Vec<HandRow>> {
    if !(1..=MAX_STARTS).contains(&args.starts) {
        return Err(Error::Flag(format!(
            "--starts must be from 1 to {MAX_STARTS}, found {}",
            args.starts
        )));
    }
    if !(args.standoff_mm.is_finite() && (0.0..=MAX_STANDOFF_MM).contains(&args.standoff_mm)) {
        return Err(Error::Flag(format!(
            "--standoff-mm must be a number from 0 to {MAX_STANDOFF_MM}, found {}",
            crate::error::shown(args.standoff_mm)
        )));
    }
    if let Some((first, again)) = repeated_file(&args.hands) {
        let spelled = if first == again {
            String::new()
        } else {
            format!(" (as {} and {})", first.display(), again.display())
        };
        return Err(Error::Flag(format!(
            "--hands names {} twice{spelled}; give each hand once",
            first.display()
        )));
    }
    let materials = super::load_materials(args.materials.as_deref())?;
    let object = Object::load_with(&args.object, &materials)?;
    super::warn_object(&object);
    let hands: Vec<Hand> =
        args.hands.iter().map(|p| Hand::load_with(p, &materials)).collect::<Result<_>>()?;
    hands.iter().for_each(super::warn_hand);
    if let Some(missing) = hands.iter().find_map(|h| missing_friction_pair(&materials, h, &object))
    {
        return Err(Error::Usage(missing));
    }
    super::warn(&materials.unused_overrides(&used_materials(&hands, &object)));
    let grasp_files = match &args.out_dir {
        Some(dir) => Some(prepare_out_dir(dir, &hands, &object, &materials)?),
        None => None,
    };
    let options = SeedOptions { standoff: args.standoff_mm * 1e-3, seed: args.seed };
    let poses: Vec<Vec<Isometry3<f64>>> =
        hands.iter().map(|hand| hand_seed_poses(&object, hand, args.starts, &options)).collect();
    let frames: Vec<_> = hands.iter().map(grasp_frame).collect();
    let tasks: Vec<(usize, usize)> =
        (0..hands.len()).flat_map(|h| (0..args.starts).map(move |s| (h, s))).collect();
    let bar = super::progress_bar(tasks.len(), "{bar:40} {pos}/{len} optimisations, {eta} left");
    let runs: Vec<(usize, Run)> = tasks
        .par_iter()
        .map(|&(h, s)| {
            let start = Instant::now();
            let seed =
                grasp_file(&args.hands[h], &hands[h], &object, &materials, poses[h][s], args);
            // From the grasp centre at the object's centre, far enough back to clear its
            // bounding sphere with the whole hand.
            let max_travel = frames[h].centre.coords.norm() + 2.0 * object.max_radius + BACK_OFF;
            let (wrist, settle_evaluations) =
                settle(&seed, &frames[h].approach, max_travel, options.standoff);
            let grasp = grasp_file(&args.hands[h], &hands[h], &object, &materials, wrist, args);
            // The grasp file carries the comparison's method, objective, budget and seed.
            let problem = GraspProblem::from_file(&grasp, args.contact_search);
            let r = problem.optimise(&problem.file_settings(), |_| {});
            bar.inc(1);
            let feasible = r.optimum.located.infeasible.is_none();
            let q = &r.optimum.quality;
            (
                h,
                Run {
                    seed_index: s,
                    feasible,
                    force_closure: feasible && q.force_closure,
                    epsilon: if feasible { q.epsilon } else { 0.0 },
                    volume: if feasible { q.volume } else { 0.0 },
                    dofs: dofs_by_name(&hands[h], &r.optimum.located.dofs),
                    reason: no_closure_reason(&r.optimum),
                    link_overlaps: r.optimum.link_overlaps(&hands[h], &r.optimum_config.wrist),
                    evaluations: r.outcome.evaluations + settle_evaluations,
                    elapsed_s: start.elapsed().as_secs_f64(),
                    config: r.optimum_config,
                },
            )
        })
        .collect();
    bar.finish_and_clear();
    hands
        .iter()
        .enumerate()
        .map(|(h, hand)| {
            let runs: Vec<Run> =
                runs.iter().filter(|(i, _)| *i == h).map(|(_, r)| r.clone()).collect();
            let eps: Vec<f64> = runs.iter().map(|r| r.epsilon).collect();
            let best = best_grasp(runs.iter().map(Run::ranked));
            let grasp_file = match (&grasp_files, best) {
                (Some(files), Some(b)) => {
                    let run = &runs[b];
                    let wrist = run.config.wrist;
                    let grasp = grasp_file(&args.hands[h], hand, &object, &materials, wrist, args);
                    let what = format!(
                        "the best grasp of {} on {} that `compare` found from {} \
                         (seed_index {}, {})",
                        args.hands[h].display(),
                        args.object.display(),
                        count(args.starts, "seed", "seeds"),
                        run.seed_index,
                        args.method
                    );
                    write_grasp(&grasp, &run.config, &what, &files[h])?;
                    Some(files[h].clone())
                }
                _ => None,
            };
            Ok(HandRow {
                hand: hand.name.clone(),
                file: args.hands[h].clone(),
                variables: variables(hand, args.with_dofs),
                best_epsilon: eps.iter().cloned().fold(0.0, f64::max),
                median_epsilon: median(eps),
                best_volume: runs
                    .iter()
                    .filter(|r| r.force_closure)
                    .map(|r| r.volume)
                    .fold(0.0, f64::max),
                closure_fraction: runs.iter().filter(|r| r.force_closure).count() as f64
                    / runs.len().max(1) as f64,
                evaluations: runs.iter().map(|r| r.evaluations).sum(),
                time_s: runs.iter().map(|r| r.elapsed_s).sum(),
                no_closure: most_common_reason(&runs),
                grasp_file,
                runs,
            })
        })
        .collect()
}

/// Creates `dir` if missing and returns the grasp file each hand's best grasp goes to: named
/// after the hand file (`barrett.toml`; `barrett-2.toml` for a second hand file of that name).
/// Refuses a `dir` that is a file, and a grasp file that would replace an input (a hand file or
/// its link mesh, the object file, its mesh, the materials file).
fn prepare_out_dir(
    dir: &Path,
    hands: &[Hand],
    object: &Object,
    materials: &MaterialTable,
) -> Result<Vec<PathBuf>> {
    super::check_output_dir("--out-dir", dir)?;
    std::fs::create_dir_all(dir).map_err(|e| Error::write(dir, e))?;
    let mut inputs: Vec<(&str, &Path)> = hands.iter().flat_map(super::hand_inputs).collect();
    inputs.extend(super::object_inputs(object, materials));
    let mut files: Vec<PathBuf> = Vec::with_capacity(hands.len());
    for hand in hands.iter().map(|h| &h.path) {
        let stem = hand.file_stem().map_or("hand".into(), |s| s.to_string_lossy().into_owned());
        let mut file = dir.join(format!("{stem}.toml"));
        for k in 2.. {
            if !files.contains(&file) {
                break;
            }
            file = dir.join(format!("{stem}-{k}.toml"));
        }
        if let Some(what) = super::replaced_input(&file, &inputs) {
            return Err(Error::Flag(format!(
                "--out-dir {}: the best grasp of {} would go to {}, the {what}, and replace it: \
                 choose another directory",
                dir.display(),
                hand.display(),
                file.display()
            )));
        }
        let named = [hand.as_path(), object.path.as_path()].into_iter().chain(materials.source());
        named.into_iter().try_for_each(|f| toml_path(&file, f).map(drop))?;
        files.push(file);
    }
    Ok(files)
}

/// Runs `grasp-opt compare`.
pub fn run(args: &CompareArgs) -> Result<()> {
    let start = Instant::now();
    let rows = compare(args)?;
    let elapsed = start.elapsed().as_secs_f64();
    let text = if args.json {
        super::json_text(&serde_json::json!({
            "object": args.object,
            "materials": args.materials,
            "starts": args.starts,
            "method": args.method,
            "with_dofs": args.with_dofs,
            "objective": args.objective,
            "max_evaluations": args.max_evaluations,
            "contact_search": args.contact_search,
            "seed": args.seed,
            "hands": rows,
            "elapsed_s": elapsed,
        }))
    } else {
        table(args, &rows, elapsed)
    };
    super::print_out(&text)?;
    if let Some(dir) = args.out_dir.as_ref().filter(|_| rows.iter().all(|r| r.grasp_file.is_none()))
    {
        super::warn(&[format!(
            "no hand reached force closure: no grasp written to {}",
            dir.display()
        )]);
    }
    Ok(())
}

/// Each row's name in the table: the hand's name, with its file's where two hands share a name
/// (variants of one design).
fn labels(rows: &[HandRow]) -> Vec<String> {
    rows.iter()
        .map(|r| {
            if rows.iter().filter(|o| o.hand == r.hand).count() > 1 {
                format!("{} ({})", r.hand, r.file.display())
            } else {
                r.hand.clone()
            }
        })
        .collect()
}

/// The comparison as a table, its footer and a note for each hand that never reached force
/// closure.
fn table(args: &CompareArgs, rows: &[HandRow], elapsed: f64) -> String {
    use std::fmt::Write;
    let labels = labels(rows);
    let w = labels.iter().map(|l| l.chars().count()).fold(22, usize::max);
    let mut out = format!(
        "{:<w$} {:>9} {:>9} {:>9} {:>8} {:>11} {:>8}\n",
        "hand", "best ε", "median ε", "best v", "closure", "evaluations", "time s"
    );
    for (r, label) in rows.iter().zip(&labels) {
        let _ = writeln!(
            out,
            "{:<w$} {:>9} {:>9} {:>9} {:>7.0}% {:>11} {:>8.2}",
            label,
            quality_value(r.best_epsilon),
            quality_value(r.median_epsilon),
            quality_value(r.best_volume),
            100.0 * r.closure_fraction,
            r.evaluations,
            r.time_s
        );
    }
    let friction = match &args.materials {
        Some(p) => format!(", friction from {}", p.display()),
        None => String::new(),
    };
    let dofs =
        if args.with_dofs { " over the wrist pose and each hand's non-closing DOFs" } else { "" };
    let _ = writeln!(
        out,
        "{} per hand on {}{friction} ({}{dofs}, ≤ {} per seed, plus those that settle the seeds, all counted in `evaluations`); `time s` sums the wall times of a hand's runs, which run in parallel (so it grows when other work shares the cores): wall time {:.2} s",
        count(args.starts, "seed", "seeds"),
        args.object.display(),
        args.method,
        count(args.max_evaluations, "evaluation", "evaluations"),
        elapsed
    );
    let written: Vec<String> = rows
        .iter()
        .filter_map(|r| r.grasp_file.as_ref())
        .map(|f| f.display().to_string())
        .collect();
    if !written.is_empty() {
        let _ = writeln!(out, "best grasps written to {}", written.join(", "));
    }
    for (r, label) in rows.iter().zip(&labels) {
        let best = best_grasp(r.runs.iter().map(Run::ranked));
        if let Some(run) = best.map(|b| &r.runs[b]).filter(|run| !run.link_overlaps.is_empty()) {
            let _ = writeln!(
                out,
                "{}: links overlap at its best grasp (seed_index {} in --json; the hand is not \
                 checked against itself): {}",
                label,
                run.seed_index,
                crate::contact::overlap::listed(&run.link_overlaps)
            );
        }
        if let Some(n) = &r.no_closure {
            // Nelder–Mead's simplex stays in the seed's neighbourhood, where a two-finger
            // pinch's wrenches are flat (ε 0 all round): CMA-ES's samples reach wider.
            let hint = if args.method == Method::NelderMead {
                "; try --method cma-es (it samples a wider neighbourhood)"
            } else {
                ""
            };
            let _ = writeln!(
                out,
                "{}: no seed reached force closure; the most common reason ({} of {} optima): \
                 {}{hint}",
                label,
                n.seeds,
                r.runs.len(),
                n.reason
            );
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A hand's small ε and v read as `eval` gives them, in exponent form below 1e-3: a best
    /// ε of 8.34e-5 and a median of 9.6e-6 had read "0.0001" and "0.0000" beside "closure 50%"
    /// (found by a review). A no-closure note under Nelder–Mead suggests CMA-ES.
    #[test]
    fn small_qualities_keep_their_digits_and_no_closure_suggests_cma_es() {
        let args = CompareArgs {
            object: PathBuf::from("objects/wedge.toml"),
            hands: vec![PathBuf::from("hands/two.toml")],
            with_dofs: false,
            starts: 2,
            method: Method::NelderMead,
            objective: ObjectiveKind::Epsilon,
            max_evaluations: 200,
            contact_search: ContactSearch::Warm,
            seed: 1,
            standoff_mm: 10.0,
            json: false,
            out_dir: None,
            materials: None,
        };
        let row = |best: f64, median: f64, no_closure: Option<NoClosure>| HandRow {
            hand: "two fingers".into(),
            file: PathBuf::from("hands/two.toml"),
            variables: Vec::new(),
            best_epsilon: best,
            median_epsilon: median,
            best_volume: 0.0123,
            closure_fraction: 0.5,
            evaluations: 100,
            time_s: 0.1,
            no_closure,
            grasp_file: None,
            runs: Vec::new(),
        };
        let rows = [row(8.34e-5, 9.6e-6, None), row(1.234e-10, 0.3, None)];
        let text = table(&args, &rows, 0.1);
        let lines: Vec<&str> = text.lines().take(3).collect();
        assert!(lines[1].contains("8.340e-5  9.600e-6    0.0123"), "{text}");
        // The columns hold the widest form, an exponent of two digits.
        assert!(lines[2].contains(" 1.234e-10    0.3000    0.0123"), "{text}");
        let closure = |l: &str| l.find('%').expect("a closure column");
        assert_eq!(closure(lines[1]), closure(lines[2]), "{text}");
        let run = |seed_index: usize| Run {
            seed_index,
            feasible: true,
            force_closure: false,
            epsilon: 0.0,
            volume: 0.0,
            dofs: BTreeMap::new(),
            reason: Some("no contacts".into()),
            link_overlaps: Vec::new(),
            evaluations: 50,
            elapsed_s: 0.05,
            config: Configuration { wrist: Isometry3::identity(), dofs: Vec::new() },
        };
        let flat = NoClosure { reason: "no contacts".into(), seeds: 2 };
        let runs = vec![run(0), run(1)];
        let never = HandRow { runs, closure_fraction: 0.0, ..row(0.0, 0.0, Some(flat)) };
        let text = table(&args, std::slice::from_ref(&never), 0.1);
        assert!(text.contains("(2 of 2 optima): no contacts; try --method cma-es"), "{text}");
        let cma = CompareArgs { method: Method::CmaEs, ..args };
        assert!(!table(&cma, &[never], 0.1).contains("try --method"));
    }

    #[test]
    fn median_of_odd_and_even() {
        assert_eq!(median(vec![3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(vec![4.0, 1.0, 2.0, 3.0]), 2.5);
        assert_eq!(median(vec![]), 0.0);
    }
}
