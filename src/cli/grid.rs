//! `grasp-opt grid`: the quality over a grid of pose coordinates around a seed (the paper's
//! section 4.1.1). Each grid point is evaluated in full (ε and v from the 6-D hull); points where
//! a link starts inside the object are skipped (reported as infeasible); the best is the point with
//! force closure and the largest ε (then v).

use crate::contact::locate::{Configuration, ContactSearch, LocatorState};
use crate::evaluate::{best_grasp, evaluate, Ranked};
use crate::model::grasp::{GraspFile, MAX_GRID_RANGE, MIN_GRID_STEP, POSE_COORDINATES};
use crate::optimise::objective::{
    is_rotation, offset_text, seed_distance, shown_decimals, shown_unit, shown_value, GraspProblem,
};
use crate::quality::QualityOptions;
use crate::text::{count, csv_field, fixed, quality_value, sci};
use crate::{Error, Result};
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The most grid points one run evaluates.
pub const MAX_GRID_POINTS: usize = 100_000;

/// Arguments of `grasp-opt grid`.
#[derive(Debug, clap::Args)]
pub struct GridArgs {
    /// Start or grasp file: the seed pose at the grid's centre.
    #[arg(long, value_name = "FILE")]
    pub start: PathBuf,
    /// The pose coordinates to vary, comma-separated: x, y, z (palm frame, m), rx, ry, rz
    /// (palm-frame rotation vector, rad).
    #[arg(long, value_delimiter = ',', required = true, value_parser = trimmed_name)]
    pub vary: Vec<String>,
    /// Grid spacing, in the coordinates' SI units: metres for x, y, z and radians for rx, ry,
    /// rz; one value for every varied coordinate, or one per coordinate in --vary's order
    /// (--vary x,rz --step 0.01,0.05 steps 10 mm and 2.9°); at least 1e-9.
    #[arg(long, value_delimiter = ',', default_value = "0.015", allow_negative_numbers = true)]
    pub step: Vec<f64>,
    /// Half-width of the grid along each varied coordinate, in its units [default: 6 steps];
    /// one value for every coordinate, or one per coordinate: at least one step (or 0, the seed
    /// alone), at most 10 m along x, y, z and one turn along rx, ry, rz; the grid may have at
    /// most 100 000 points.
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
    pub range: Vec<f64>,
    /// Contact search of the workers. Cold (the default) gives every point the result it has
    /// alone, whichever worker takes it in whatever order; warm (each worker reuses its own last
    /// points) takes fewer clearance queries and gives the same joints except, rarely, at a
    /// tangential graze (README, Known limitations).
    #[arg(long, value_enum, default_value_t = ContactSearch::Cold)]
    pub contact_search: ContactSearch,
    /// Write every grid point as CSV: the varied coordinates (m / rad), feasible,
    /// force_closure, epsilon, volume, contacts (patches) and reason (why it is not force
    /// closure; empty where it is).
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Write the best grid point as a grasp file that `grasp-opt eval` reads.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    pub json: bool,
}

/// A `--vary` name without the spaces around it (`--vary "y, z"`).
fn trimmed_name(name: &str) -> std::result::Result<String, String> {
    Ok(name.trim().to_string())
}

/// One evaluated grid point.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct GridPoint {
    /// The offsets of the varied coordinates from the seed (m / rad), in `--vary` order.
    pub offset: Vec<f64>,
    /// Whether the open hand is clear of the object (false: skipped, quality zero).
    pub feasible: bool,
    /// Force closure.
    pub force_closure: bool,
    /// ε (0 without force closure).
    pub epsilon: f64,
    /// Hull volume v.
    pub volume: f64,
    /// Contact patches found.
    pub contacts: usize,
    /// Why the point is not force closure (skipped: the link that starts inside the object),
    /// `None` for a force-closure point.
    pub reason: Option<String>,
    /// Links that overlap each other there (`eval --json`'s `link_overlaps`).
    pub link_overlaps: Vec<crate::contact::overlap::LinkOverlap>,
}

/// The result of a grid run.
#[derive(Debug, Clone)]
pub struct Grid {
    /// The varied coordinates.
    pub vary: Vec<String>,
    /// Every grid point, in row-major order (the last coordinate fastest).
    pub points: Vec<GridPoint>,
    /// The index of the best point ([`best_grasp`]: force closure with the largest ε, then v,
    /// then the nearest the seed); `None` if no point reaches force closure.
    pub best: Option<usize>,
}

/// `values` of `flag`, one per varied coordinate: a single value stands for every coordinate.
pub fn per_coordinate(flag: &str, values: &[f64], vary: &[String]) -> Result<Vec<f64>> {
    match values.len() {
        1 => Ok(vec![values[0]; vary.len()]),
        n if n == vary.len() => Ok(values.to_vec()),
        n => Err(Error::Flag(format!(
            "{flag} has {}, and --vary names {}: give one value for all, or one per coordinate",
            count(n, "value", "values"),
            count(vary.len(), "coordinate", "coordinates")
        ))),
    }
}

/// Checks the coordinate names, each coordinate's step and half-width (`steps[i]`, `ranges[i]`
/// along `vary[i]`), and returns the offsets of every grid point.
pub fn grid_offsets(vary: &[String], steps: &[f64], ranges: &[f64]) -> Result<Vec<Vec<f64>>> {
    if vary.is_empty() {
        return Err(Error::Flag("--vary needs at least one coordinate".into()));
    }
    for (i, v) in vary.iter().enumerate() {
        if !POSE_COORDINATES.contains(&v.as_str()) {
            return Err(Error::Flag(format!(
                "--vary: `{v}` is not a pose coordinate; expected some of {}",
                POSE_COORDINATES.join(", ")
            )));
        }
        if vary[..i].contains(v) {
            return Err(Error::Flag(format!("--vary: `{v}` is given twice")));
        }
    }
    let shown = crate::error::shown;
    let (max_length, max_angle) = MAX_GRID_RANGE;
    // Steps from the seed along each coordinate, counted before any point is made.
    let mut half_counts: Vec<i64> = Vec::new();
    for ((v, &step), &range) in vary.iter().zip(steps).zip(ranges) {
        if !(step.is_finite() && step >= MIN_GRID_STEP) {
            return Err(Error::Flag(format!(
                "--step along {v} must be a number of at least {MIN_GRID_STEP:e} (1 nm or 1 \
                 nrad), found {}",
                shown(step)
            )));
        }
        if !(range.is_finite() && range >= 0.0) {
            return Err(Error::Flag(format!(
                "--range along {v} must be a non-negative number, found {}",
                shown(range)
            )));
        }
        if range > 0.0 && range < step * (1.0 - 1e-9) {
            return Err(Error::Flag(format!(
                "--range along {v} ({}) is less than one --step ({}), so the grid would not move \
                 along it: give a smaller --step, or --range 0 for the seed's value alone",
                shown(range),
                shown(step)
            )));
        }
        let (limit, unit) =
            if is_rotation(v) { (max_angle, "rad (one turn)") } else { (max_length, "m") };
        if range > limit {
            return Err(Error::Flag(format!(
                "the grid's half-width along {v} (--range, default 6 steps) is {}: at most \
                 {} {unit} (--step and --range are in metres and radians)",
                shown(range),
                sci(limit)
            )));
        }
        half_counts.push((range / step + 1e-9).floor() as i64);
    }
    let sizes: Vec<f64> = half_counts.iter().map(|&n| (2 * n + 1) as f64).collect();
    let points: f64 = sizes.iter().product();
    if points > MAX_GRID_POINTS as f64 {
        let product = if sizes.len() > 1 {
            let each: Vec<String> = sizes.iter().map(|n| n.to_string()).collect();
            format!("{} = ", each.join(" × "))
        } else {
            String::new()
        };
        return Err(Error::Flag(format!(
            "the grid has {product}{points} points, more than {MAX_GRID_POINTS}: use a larger \
             --step or a smaller --range"
        )));
    }
    let mut offsets = vec![Vec::new()];
    for (&n, &step) in half_counts.iter().zip(steps) {
        offsets = offsets
            .into_iter()
            .flat_map(|prefix: Vec<f64>| {
                (-n..=n).map(move |k| {
                    let mut p = prefix.clone();
                    p.push(k as f64 * step);
                    p
                })
            })
            .collect();
    }
    Ok(offsets)
}

/// Evaluates `grasp` at every offset (in parallel; each worker owns its locator state), calling
/// `done` after each point (for a progress bar).
pub fn run_grid(
    grasp: &GraspFile,
    vary: &[String],
    offsets: &[Vec<f64>],
    search: ContactSearch,
    done: &(dyn Fn() + Sync),
) -> Grid {
    let problem = GraspProblem {
        grasp,
        variables: vary.to_vec(),
        objective: grasp.optimise.objective,
        search,
    };
    let full = QualityOptions::default();
    let points: Vec<GridPoint> = offsets
        .par_iter()
        .map_init(LocatorState::default, |state, x| {
            let config = problem.configuration(x);
            let e = evaluate(grasp, &config, search, &full, state);
            done();
            let feasible = e.located.infeasible.is_none();
            GridPoint {
                offset: x.clone(),
                feasible,
                force_closure: feasible && e.quality.force_closure,
                epsilon: if feasible { e.quality.epsilon } else { 0.0 },
                volume: if feasible { e.quality.volume } else { 0.0 },
                contacts: e.analysis.contacts.len(),
                link_overlaps: e.link_overlaps(&grasp.hand, &config.wrist),
                reason: e.quality.reason,
            }
        })
        .collect();
    let best = best_grasp(points.iter().map(|p| Ranked {
        force_closure: p.feasible && p.force_closure,
        epsilon: p.epsilon,
        volume: p.volume,
        distance: seed_distance(vary, &p.offset),
    }));
    Grid { vary: vary.to_vec(), points, best }
}

/// The configuration of grid point `point` of `grid`.
pub fn point_configuration(grasp: &GraspFile, grid: &Grid, point: &GridPoint) -> Configuration {
    GraspProblem {
        grasp,
        variables: grid.vary.clone(),
        objective: grasp.optimise.objective,
        search: ContactSearch::Cold,
    }
    .configuration(&point.offset)
}

/// The CSV form: a header, then one row per grid point. Numbers are written in full (the
/// shortest form that reads back to the same value), so a reader ranks the points as `grid`
/// does: ε of neighbouring points often agree to 6 decimals.
pub fn to_csv(grid: &Grid) -> String {
    let mut out = grid.vary.join(",");
    out.push_str(",feasible,force_closure,epsilon,volume,contacts,reason\n");
    for p in &grid.points {
        for v in &p.offset {
            out.push_str(&format!("{v},"));
        }
        out.push_str(&format!(
            "{},{},{},{},{},{}\n",
            p.feasible,
            p.force_closure,
            p.epsilon,
            p.volume,
            p.contacts,
            csv_field(p.reason.as_deref().unwrap_or(""))
        ));
    }
    out
}

/// A rotation step of a quarter turn or more: most likely degrees given for radians (`--step 5`
/// along rz is 286°, and the grid's points wrap round the seed).
pub const LARGE_ROTATION_STEP: f64 = std::f64::consts::FRAC_PI_2;

/// A warning for each rotation coordinate whose step is at least [`LARGE_ROTATION_STEP`].
fn large_rotation_steps(vary: &[String], steps: &[f64]) -> Vec<String> {
    vary.iter()
        .zip(steps)
        .filter(|(v, s)| is_rotation(v) && **s >= LARGE_ROTATION_STEP)
        .map(|(v, s)| {
            format!(
                "--step along {v} is {} rad ({:.0}°): rotation steps are in radians (for {} \
                 degrees give {:.4}); computing with it anyway",
                crate::error::shown(*s),
                s.to_degrees(),
                crate::error::shown(*s),
                s.to_radians()
            )
        })
        .collect()
}

/// Runs `grasp-opt grid`.
pub fn run(args: &GridArgs) -> Result<()> {
    let steps = per_coordinate("--step", &args.step, &args.vary)?;
    let ranges = if args.range.is_empty() {
        steps.iter().map(|s| 6.0 * s).collect()
    } else {
        per_coordinate("--range", &args.range, &args.vary)?
    };
    // Before the grid's checks: the default half-width of 6 such steps is past a turn, and
    // the warning says why.
    super::warn(&large_rotation_steps(&args.vary, &steps));
    let offsets = grid_offsets(&args.vary, &steps, &ranges)?;
    let grasp = super::load_grasp(&args.start)?;
    super::check_outputs(
        &[("--csv", args.csv.as_deref()), ("--out", args.out.as_deref())],
        &grasp,
    )?;
    crate::cli::start::check_grasp_out(&grasp, args.out.as_deref())?;
    let start = Instant::now();
    let bar = super::progress_bar(offsets.len(), "{bar:40} {pos}/{len} grid points, {eta} left");
    let grid = run_grid(&grasp, &args.vary, &offsets, args.contact_search, &|| bar.inc(1));
    bar.finish_and_clear();
    let elapsed = start.elapsed().as_secs_f64();
    if let Some(csv) = &args.csv {
        std::fs::write(csv, to_csv(&grid)).map_err(|e| Error::write(csv, e))?;
    }
    let best_config = grid.best.map(|b| point_configuration(&grasp, &grid, &grid.points[b]));
    if let (Some(out), Some(b), Some(config)) = (&args.out, grid.best, &best_config) {
        let list = |values: &[f64]| values.iter().map(f64::to_string).collect::<Vec<_>>().join(",");
        let what = format!(
            "the best grid point of `grasp-opt grid --start {} --vary {} --step {} --range {}`, \
             at {} from the seed (epsilon {}, volume {})",
            args.start.display(),
            grid.vary.join(","),
            list(&steps),
            list(&ranges),
            offset_text(&grid.vary, &grid.points[b].offset, &steps),
            quality_value(grid.points[b].epsilon),
            quality_value(grid.points[b].volume)
        );
        crate::cli::start::write_grasp(&grasp, config, &what, out)?;
    }
    let counts = GridCounts::of(&grid);
    if args.json {
        let best = grid.best.map(|b| {
            let p = &grid.points[b];
            let mut v = serde_json::to_value(p).unwrap_or_default();
            if let Some(c) = &best_config {
                v["pose"] = super::pose_json(&c.wrist);
            }
            v
        });
        let json = serde_json::json!({
            "start": args.start,
            "vary": grid.vary,
            "step": steps,
            "range": ranges,
            "points": grid.points,
            "grid_points": grid.points.len(),
            "feasible": counts.feasible,
            "with_contact": counts.touching,
            "skipped": grid.points.len() - counts.feasible,
            "force_closure": counts.closure,
            "best": best,
            "elapsed_s": elapsed,
        });
        super::print_out(&super::json_text(&json))?;
    } else {
        super::print_out(&to_text(&grasp, &grid, &steps, &args.start, elapsed))?;
    }
    // The table (and CSV) are complete; without a best point there is no grasp file to write
    // (as `compare --out-dir` writes none for a hand without force closure).
    if let (Some(out), None) = (&args.out, &best_config) {
        super::warn(&[format!(
            "no grid point reaches force closure: nothing written to {}",
            out.display()
        )]);
    }
    Ok(())
}

/// How many grid points are feasible, feasible and touching, and force closure.
struct GridCounts {
    feasible: usize,
    touching: usize,
    closure: usize,
}

impl GridCounts {
    fn of(grid: &Grid) -> GridCounts {
        let points = &grid.points;
        GridCounts {
            feasible: points.iter().filter(|p| p.feasible).count(),
            touching: points.iter().filter(|p| p.feasible && p.contacts > 0).count(),
            closure: points.iter().filter(|p| p.force_closure).count(),
        }
    }
}

/// The table, the counts and the best point, offsets in mm and degrees with the decimals
/// their `steps` need ([`shown_decimals`]).
fn to_text(grasp: &GraspFile, grid: &Grid, steps: &[f64], path: &Path, elapsed: f64) -> String {
    use std::fmt::Write;
    let decimals: Vec<usize> =
        grid.vary.iter().zip(steps).map(|(n, &s)| shown_decimals(n, s)).collect();
    let width = |d: usize| 9.max(d + 7);
    let mut out = String::new();
    let _ = writeln!(
        out,
        "grid around {} ({} on {})",
        path.display(),
        grasp.hand.name,
        grasp.object.name
    );
    for (v, &d) in grid.vary.iter().zip(&decimals) {
        let _ = write!(out, "{:>w$}", format!("{v} {}", shown_unit(v)), w = width(d));
    }
    let _ = writeln!(out, "  feasible  closure  epsilon   volume  patches");
    for p in &grid.points {
        for ((name, v), &d) in grid.vary.iter().zip(&p.offset).zip(&decimals) {
            let _ = write!(out, "{:>w$}", fixed(shown_value(name, *v), d), w = width(d));
        }
        if p.feasible {
            let _ = writeln!(
                out,
                "  {:<8}  {:<7}  {:<6}   {:<6}  {}",
                "yes",
                if p.force_closure { "yes" } else { "no" },
                quality_value(p.epsilon),
                quality_value(p.volume),
                p.contacts
            );
        } else {
            let _ = writeln!(out, "  {:<8}  (skipped: a link starts inside the object)", "no");
        }
    }
    let GridCounts { feasible, touching, closure } = GridCounts::of(grid);
    let _ = writeln!(
        out,
        "{}: {} feasible ({} with contact), {} skipped, {} force closure; {:.2} s",
        count(grid.points.len(), "grid point", "grid points"),
        feasible,
        touching,
        grid.points.len() - feasible,
        closure,
        elapsed
    );
    match grid.best {
        Some(b) => {
            let p = &grid.points[b];
            let _ = writeln!(
                out,
                "best: {} from the seed: epsilon {}, volume {}, {}",
                offset_text(&grid.vary, &p.offset, steps),
                quality_value(p.epsilon),
                quality_value(p.volume),
                count(p.contacts, "contact patch", "contact patches")
            );
            if !p.link_overlaps.is_empty() {
                let _ = writeln!(
                    out,
                    "note: links overlap at the best point (the hand is not checked against \
                     itself): {}",
                    crate::contact::overlap::listed(&p.link_overlaps)
                );
            }
        }
        None => {
            let _ = writeln!(out, "best: none (no grid point reaches force closure)");
        }
    }
    out
}
