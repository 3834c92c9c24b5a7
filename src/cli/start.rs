//! The main job: `grasp-opt --start starts/NAME.toml` optimises a grasp from its seed.

use crate::cli::eval::{to_json, to_text};
use crate::contact::analyse::ContactKind;
use crate::contact::locate::{Configuration, ContactSearch};
use crate::model::grasp::{GraspFile, ObjectiveKind};
use crate::optimise::objective::{
    gains_beyond_rounding, GraspOptimum, GraspProblem, INFEASIBLE_COST,
};
use crate::optimise::{Method, Settings, MAX_EVALUATIONS_REACHED};
use crate::text::{count, fixed, quality_change, sci};
use crate::{Error, Result};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Options of the main job (all override the start file's `[optimise]` section).
#[derive(Debug, Clone, clap::Args)]
pub struct StartArgs {
    /// Start file: hand, object, seed wrist pose and DOFs, optimiser settings.
    #[arg(long, value_name = "FILE")]
    pub start: Option<PathBuf>,
    /// Optimisation method [default: the start file's, else nelder-mead].
    #[arg(long, value_enum)]
    pub method: Option<Method>,
    /// What to maximise [default: the start file's, else epsilon]. Before force closure the
    /// search follows the signed distance to the wrench-space boundary.
    #[arg(long, value_enum)]
    pub objective: Option<ObjectiveKind>,
    /// Contact search: warm reuses the clearance samples of the last poses; cold starts afresh.
    #[arg(long, value_enum, default_value_t = ContactSearch::Warm)]
    pub contact_search: ContactSearch,
    /// Evaluation budget, 1 to 10 000 000 [default: the start file's, else 400].
    #[arg(long, value_name = "N", value_parser = super::evaluation_budget, allow_negative_numbers = true)]
    pub max_evaluations: Option<usize>,
    /// Stopping tolerance: Nelder–Mead's spread of simplex costs; CMA-ES's search width in
    /// initial steps; 0 to 1e9, 0 stopping on the budget alone [default: the start file's, else
    /// 1e-5].
    #[arg(long, allow_hyphen_values = true)]
    pub tolerance: Option<f64>,
    /// Random seed (CMA-ES) [default: the start file's, else 1].
    #[arg(long, value_parser = super::seed_value, allow_negative_numbers = true)]
    pub seed: Option<u64>,
    /// Print one JSON object instead of the report.
    #[arg(long)]
    pub json: bool,
    /// Write the optimum as a grasp file that `grasp-opt eval` reads.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
}

/// Runs the main job.
pub fn run(args: &StartArgs, path: &Path) -> Result<()> {
    // The bounds of the start file's `optimise.tolerance`.
    let max = crate::model::fields::MAX_MAGNITUDE;
    if let Some(t) = args.tolerance.filter(|t| !(t.is_finite() && *t >= 0.0 && *t <= max)) {
        return Err(Error::Flag(format!(
            "--tolerance must be from 0 (the budget only) to {max:e}, found {}",
            crate::error::shown(t)
        )));
    }
    let grasp = super::load_grasp(path)?;
    super::check_outputs(&[("--out", args.out.as_deref())], &grasp)?;
    check_grasp_out(&grasp, args.out.as_deref())?;
    let section = &grasp.optimise;
    let problem = GraspProblem {
        grasp: &grasp,
        variables: section.variables.clone(),
        objective: args.objective.unwrap_or(section.objective),
        search: args.contact_search,
    };
    let settings = Settings {
        method: args.method.unwrap_or(section.method),
        max_evaluations: args.max_evaluations.unwrap_or(section.max_evaluations),
        tolerance: args.tolerance.unwrap_or(section.tolerance),
        initial_step: problem.steps(),
        seed: args.seed.unwrap_or(section.seed),
    };
    settings.validate(problem.variables.len())?;
    let bar = super::progress_bar(
        settings.max_evaluations,
        "{bar:40} {pos}/{len} evaluations, best cost {msg}",
    );
    let start = Instant::now();
    let result = problem.optimise(&settings, |p| {
        bar.set_position(p.evaluations as u64);
        bar.set_message(format!("{:.5}", p.best_cost));
    });
    let elapsed = start.elapsed().as_secs_f64();
    bar.finish_and_clear();
    if let Some(out) = &args.out {
        let what = format!("the optimum of {}", grasp.path.display());
        write_grasp(&grasp, &result.optimum_config, &what, out)?;
    }
    if args.json {
        let json = serde_json::json!({
            "start": path,
            "method": settings.method,
            "objective": problem.objective,
            "contact_search": args.contact_search,
            "variables": problem.variables,
            "settings": {
                "max_evaluations": settings.max_evaluations,
                "tolerance": settings.tolerance,
                "seed": settings.seed,
                "initial_step": settings.initial_step,
            },
            "initial": report_json(&grasp, &result.initial, &result.initial_config),
            "optimum": report_json(&grasp, &result.optimum, &result.optimum_config),
            "optimum_x": result.outcome.best_x,
            "evaluations": result.outcome.evaluations,
            "iterations": result.outcome.iterations,
            "termination": result.outcome.termination,
            "clearance_queries": result.clearance_queries,
            "elapsed_s": elapsed,
            "locate_s": result.locate_time.as_secs_f64(),
            "quality_s": result.quality_time.as_secs_f64(),
            "note": ending_note(&grasp, &result, &settings),
        });
        super::print_out(&super::json_text(&json))
    } else {
        super::print_out(&report_text(&grasp, &result, &settings, elapsed))
    }
}

/// An evaluation as `eval --json` gives it, with the wrist `pose` it was made at.
fn report_json(
    grasp: &GraspFile,
    e: &crate::evaluate::Evaluation,
    config: &Configuration,
) -> serde_json::Value {
    let mut v = to_json(grasp, config, e);
    v["pose"] = super::pose_json(&config.wrist);
    v
}

fn report_text(grasp: &GraspFile, r: &GraspOptimum, settings: &Settings, elapsed: f64) -> String {
    use std::fmt::Write;
    let mut out = String::new();
    for (title, e, c) in
        [("seed", &r.initial, &r.initial_config), ("optimum", &r.optimum, &r.optimum_config)]
    {
        let t = c.wrist.translation.vector * 1e3;
        let rv = c.wrist.rotation.scaled_axis().map(f64::to_degrees);
        let _ = writeln!(out, "== {title} ==");
        let _ = writeln!(
            out,
            "wrist: translation ({}, {}, {}) mm, rotation vector ({}, {}, {})°",
            fixed(t.x, 2),
            fixed(t.y, 2),
            fixed(t.z, 2),
            fixed(rv.x, 2),
            fixed(rv.y, 2),
            fixed(rv.z, 2)
        );
        out.push_str(&to_text(grasp, c, e));
    }
    let _ = writeln!(out, "== search ==");
    let _ = writeln!(
        out,
        "{} over {}: {}, {} ({}), {} clearance queries, {:.2} s",
        settings.method,
        grasp.optimise.variables.join(", "),
        count(r.outcome.evaluations, "evaluation", "evaluations"),
        count(r.outcome.iterations as usize, "iteration", "iterations"),
        r.outcome.termination,
        r.clearance_queries,
        elapsed
    );
    let _ = writeln!(
        out,
        "time in evaluations: locating contacts {:.3} s, contact analysis and quality {:.3} s",
        r.locate_time.as_secs_f64(),
        r.quality_time.as_secs_f64()
    );
    let _ = writeln!(
        out,
        "epsilon {}, volume {}",
        quality_change(r.initial.quality.epsilon, r.optimum.quality.epsilon),
        quality_change(r.initial.quality.volume, r.optimum.quality.volume)
    );
    if let Some(note) = ending_note(grasp, r, settings) {
        let _ = writeln!(out, "{note}");
    }
    out
}

/// When the optimum is not a force-closure grasp, why the search ended there and what to try.
/// - Still infeasible or touching nothing (so it is the seed: the optimum is never worse): such
///   poses cost [`INFEASIBLE_COST`] plus their distance from the seed, least at the seed itself.
/// - Touching but not force closure: the cost is minus the signed distance. Where that is 0 (the
///   origin on the hull's boundary, or inside a set that spans fewer than 6 dimensions) it is
///   flat and the search has no slope to follow; elsewhere the search converged short of force
///   closure. A search that used its whole budget says so first (and whether it ended on a flat).
/// - What to try names the other method for Nelder–Mead, and another `--seed` for CMA-ES.
fn ending_note(grasp: &GraspFile, r: &GraspOptimum, settings: &Settings) -> Option<String> {
    let e = &r.optimum;
    let stuck = if e.located.infeasible.is_some() {
        Some("move the seed out of the object")
    } else if e.contact_set.contacts.is_empty() && !grasp.object.closed {
        // An open mesh has no inside: a hand wholly within it touches nothing.
        Some(
            "move the seed closer to the object, or out of it: its mesh is not closed, so a hand \
             inside it is not found to be inside",
        )
    } else if e.contact_set.contacts.is_empty() {
        Some("move the seed closer to the object")
    } else {
        None
    };
    if let Some(advice) = stuck {
        let why = r.initial.quality.reason.as_deref().unwrap_or("no contacts");
        return Some(format!(
            "no pose the search tried was feasible with contact, so it stayed at the seed ({why}): \
             such poses cost {INFEASIBLE_COST} plus their distance from the seed; {advice}"
        ));
    }
    let q = &e.quality;
    if q.force_closure {
        return unimproved_seed_note(r, settings);
    }
    let why = q.reason.as_deref().unwrap_or("not force closure");
    let flat = "before force closure the cost is minus the signed distance, which is 0 where the \
                search ended, so it had no slope to follow there";
    let on_flat = q.signed_distance.abs() <= FLAT_SIGNED_DISTANCE;
    let (ended, more) = if r.outcome.termination == MAX_EVALUATIONS_REACHED {
        let budget = "it stopped at its evaluation budget";
        let ended = if on_flat { format!("{budget}; {flat}") } else { budget.to_string() };
        (ended, "more evaluations (--max-evaluations), ")
    } else if on_flat {
        (flat.to_string(), "")
    } else if r.outcome.converged {
        let local = format!(
            "it converged where the origin is nearest the hull, to its tolerance ({}): a local \
             optimum of the signed distance, unless a smaller --tolerance goes on",
            sci(settings.tolerance)
        );
        (local, "")
    } else {
        (format!("the solver stopped ({})", r.outcome.termination), "")
    };
    let other = match settings.method {
        Method::NelderMead => "--method cma-es (it samples a wider neighbourhood) or another seed",
        Method::CmaEs => "another --seed (CMA-ES draws other samples) or another seed pose",
    };
    Some(format!("the search ended without force closure ({why}): {ended}; try {more}{other}"))
}

/// A note when no pose the search tried beat a force-closure seed by more than
/// [`ROUNDING_GAIN`](crate::evaluate::ROUNDING_GAIN) (the optimum is then the seed):
/// - one evaluation, or a first simplex or generation and no step (a budget or tolerance that
///   small), says the search tells nothing of a local optimum;
/// - a budget that ended the search says so, and to give more;
/// - otherwise the seed is a local optimum, or, where it touches in lines or planes, one that only
///   exact alignments improve on. A flat link face or edge touches a face in a plane or a line
///   only at exact alignment, and any tilt makes it a point, so CMA-ES, which moves every
///   coordinate at once, never keeps one (from `starts/paper-barrett-2.toml` it stays at the
///   seed's ε 0.1504, where Nelder–Mead, whose first steps move one coordinate at a time,
///   reaches 0.1552); for those it suggests Nelder–Mead, the translations alone (CMA-ES from
///   grasp 2: 0.1559) and a smaller rotation step (CMA-ES from `starts/gripper-box.toml` with
///   `step_deg = 0.01`: ε 0.4190 → 0.4957).
fn unimproved_seed_note(r: &GraspOptimum, settings: &Settings) -> Option<String> {
    if gains_beyond_rounding(r.outcome.initial_cost, r.outcome.best_cost) {
        return None;
    }
    let n = r.outcome.evaluations;
    let termination = &r.outcome.termination;
    if n <= 1 {
        return Some(format!(
            "the search measured only the seed ({termination}): its budget or tolerance ended it \
             before any step; try more evaluations (--max-evaluations) or a smaller --tolerance"
        ));
    }
    let budget = termination == MAX_EVALUATIONS_REACHED;
    if r.outcome.iterations == 0 && !budget {
        return Some(format!(
            "the search stopped ({termination}) after its first {}, {}, before any step: its \
             tolerance ({}) ended it, so it tells nothing of a local optimum; try a smaller \
             --tolerance",
            match settings.method {
                Method::NelderMead => "simplex",
                Method::CmaEs => "generation",
            },
            count(n, "evaluation", "evaluations"),
            sci(settings.tolerance)
        ));
    }
    let aligned = r.initial.analysis.contacts.iter().any(|c| c.kind != ContactKind::Point);
    let mut remedies = Vec::new();
    if budget {
        remedies.push("more evaluations (--max-evaluations)");
    }
    if settings.method == Method::CmaEs {
        remedies.push("--method nelder-mead (its first steps change one coordinate at a time)");
    }
    if aligned {
        remedies.push(
            "optimising the translations alone (variables = [\"x\", \"y\", \"z\"] in the start \
             file's [optimise], which keeps the alignment)",
        );
        remedies.push("a smaller step_deg there");
    } else if !budget {
        remedies.push("another seed pose");
    }
    let what = if budget {
        format!(
            "no pose the search tried in its {n} evaluations (its budget) beat the seed by more \
             than rounding: the budget ended it before it could tell whether the seed is a local \
             optimum"
        )
    } else if aligned {
        "no pose the search tried beat the seed by more than rounding: it is a local optimum, or \
         one that only poses in exact alignment improve on (a flat link touches a face in a line \
         or a plane only at exact alignment, and any tilt makes it a point)"
            .to_string()
    } else {
        "no pose the search tried beat the seed by more than rounding: it is a local optimum"
            .to_string()
    };
    Some(format!("{what}; try {}", listed(&remedies)))
}

/// `items` as a list for a sentence: "a", "a or b", "a, b or c".
fn listed(items: &[&str]) -> String {
    match items.split_last() {
        None => String::new(),
        Some((last, [])) => last.to_string(),
        Some((last, rest)) => format!("{} or {last}", rest.join(", ")),
    }
}

/// A signed distance this small (in the wrench space's units, where each primitive wrench has a
/// unit normal force) counts as 0 for [`ending_note`]: the quality reports a set whose origin
/// lies within rounding of the hull's boundary with such values (6.6e-17 for the optimum of
/// `tests/data/dlr-box-straight.toml`, the DLR hand on the box from straight fingers).
const FLAT_SIGNED_DISTANCE: f64 = 1e-12;

/// Writes `config` as a grasp file for `grasp`'s hand and object, with its materials file and
/// contact settings, so `eval` of it measures what the run measured; `what` says what it is
/// (its first comment line).
///
/// Numbers are written in full (Rust's shortest form that reads back as the same `f64`), so
/// `eval` of the file reproduces the run's pose to the last bit of its millimetres and degrees.
pub(crate) fn write_grasp(
    grasp: &GraspFile,
    config: &Configuration,
    what: &str,
    out: &Path,
) -> Result<()> {
    let t = config.wrist.translation.vector.map(exact_mm);
    let r = config.wrist.rotation.scaled_axis().map(f64::to_degrees);
    let materials = match grasp.materials.source() {
        Some(m) => format!("materials = {}\n", toml_path(out, m)?),
        None => String::new(),
    };
    let what = crate::error::escape_control(what);
    let mut text = format!(
        "# Written by grasp-opt: {what}\nhand = {}\nobject = {}\n{materials}length_unit = \"mm\"\n\n[wrist]\ntranslation = [{}, {}, {}]\nrotate_deg = [[{}, {}, {}]]\n\n[contact]\nthreshold_mm = {}\ncone_edges = {}\nmerge_mm = {}\n\n[dofs]\n",
        toml_path(out, &grasp.hand.path)?,
        toml_path(out, &grasp.object.path)?,
        t.x, t.y, t.z, r.x, r.y, r.z,
        exact_mm(grasp.threshold),
        grasp.cone_edges,
        exact_mm(grasp.merge_distance),
    );
    let closing = grasp.hand.closing_dofs();
    for (i, (d, v)) in grasp.hand.dofs.iter().zip(&config.dofs).enumerate() {
        if closing.contains(&i) {
            continue;
        }
        match grasp.hand.dof_kind(i) {
            crate::model::JointKind::Revolute => {
                // In radians (SI), which read back to the same bits (not every angle in radians
                // is some double in degrees times π/180); the degrees for people.
                text.push_str(&format!("{} = {v}  # {}°\n", toml_key(&d.name), v.to_degrees()))
            }
            crate::model::JointKind::Prismatic => text.push_str(&format!(
                "{} = {}\n",
                toml_key(&format!("{}_mm", d.name)),
                exact_mm(*v)
            )),
        }
    }
    std::fs::write(out, text).map_err(|e| Error::write(out, e))
}

/// `name` as a TOML key: bare where TOML allows (letters, digits, `_`, `-`), else a basic
/// string with `"`, `\` and control characters escaped, so a DOF named `finger 1`, `f1.spread`
/// or `f"1 'a` reads back as that one key (the toml crate writes a name holding both quotes as a
/// multi-line literal, which is no key).
fn toml_key(name: &str) -> String {
    let bare = name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
    if bare && !name.is_empty() {
        return name.to_string();
    }
    let mut key = String::from('"');
    for c in name.chars() {
        match c {
            '"' => key.push_str("\\\""),
            '\\' => key.push_str("\\\\"),
            c if c.is_control() => key.push_str(&format!("\\u{:04X}", c as u32)),
            c => key.push(c),
        }
    }
    key.push('"');
    key
}

/// Refuses, before a run, a grasp file at `out` (if any) that could not name `grasp`'s hand,
/// object and materials files ([`toml_path`]).
pub(crate) fn check_grasp_out(grasp: &GraspFile, out: Option<&Path>) -> Result<()> {
    let Some(out) = out else { return Ok(()) };
    let mut files = vec![grasp.hand.path.as_path(), grasp.object.path.as_path()];
    files.extend(grasp.materials.source());
    files.iter().try_for_each(|f| toml_path(out, f).map(drop))
}

/// `file` as a grasp file written at `out` names it ([`path_from`]): a TOML string. An error
/// when that path is not UTF-8 text, which a TOML file cannot hold (a lossy copy would name a
/// file that does not exist); the commands that write grasp files ask before their run.
pub(crate) fn toml_path(out: &Path, file: &Path) -> Result<String> {
    let named = path_from(super::directory_of(out), file);
    match named.to_str() {
        Some(text) => Ok(toml::Value::String(text.to_string()).to_string()),
        None => Err(Error::Usage(format!(
            "{}: a grasp file there would name {} by a path that is not UTF-8 text, which a TOML \
             file cannot hold: give the file a UTF-8 path",
            out.display(),
            named.display()
        ))),
    }
}

/// `file` as a path from the directory `dir`, as a file written in `dir` names it (its paths are
/// read relative to its own directory): relative (`../hands/barrett.toml`), so a written grasp
/// file and the files it names can move together; absolute when either path cannot be resolved.
fn path_from(dir: &Path, file: &Path) -> PathBuf {
    let (Ok(dir), Ok(file)) = (std::fs::canonicalize(dir), std::fs::canonicalize(file)) else {
        return std::path::absolute(file).unwrap_or_else(|_| file.to_path_buf());
    };
    let common = dir.components().zip(file.components()).take_while(|(a, b)| a == b).count();
    if common == 0 {
        // No common root (another drive): only the absolute path names the file.
        return file;
    }
    let up = dir.components().skip(common).map(|_| std::path::Component::ParentDir);
    up.chain(file.components().skip(common)).collect()
}

/// A length in metres as the mm value that a file in mm reads back (× 0.001) as exactly that
/// length, where one of the doubles next to `metres × 1000` does (the plain product may be one
/// unit in the last place off: a start file's `threshold_mm = 0.12` would not round-trip).
fn exact_mm(metres: f64) -> f64 {
    let mm = metres * 1e3;
    let bits = mm.to_bits();
    let neighbours = [bits, bits.wrapping_add(1), bits.wrapping_sub(1)].map(f64::from_bits);
    neighbours.into_iter().find(|c| c * 0.001 == metres).unwrap_or(mm)
}
