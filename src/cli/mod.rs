//! The command line: argument parsing and dispatch. Thin: each subcommand calls the library.

mod compare;
mod eval;
mod grid;
mod info;
mod quality;
mod render;
mod start;

use crate::Error;
use clap::{Parser, Subcommand};
use std::io::Write;
use std::path::{Path, PathBuf};

/// grasp-opt: grasp analysis and local-optimisation grasp synthesis.
#[derive(Debug, Parser)]
#[command(name = "grasp-opt", version, about, long_about = None, args_conflicts_with_subcommands = true)]
pub struct Cli {
    /// The main job's options (`grasp-opt --start FILE`).
    #[command(flatten)]
    pub start: start::StartArgs,
    /// The subcommand.
    #[command(subcommand)]
    pub command: Option<Command>,
}

/// The subcommands, one per pipeline stage.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Print what a hand or object file contains.
    Info(info::InfoArgs),
    /// Evaluate one grasp: close the fingers, find the contacts, measure the quality.
    Eval(eval::EvalArgs),
    /// Measure a contact set: force closure, ε, v, worst wrench.
    Quality(quality::QualityArgs),
    /// Evaluate the quality over a grid of pose coordinates around a seed.
    Grid(grid::GridArgs),
    /// Compare hands on one object: optimise each from reproducible seeds around it.
    Compare(compare::CompareArgs),
    /// Draw a grasp (views, hull slices) and a grid's quality surface, as PNG or SVG; export the
    /// scene (.glb, .obj).
    Render(render::RenderArgs),
}

/// Parses the command line, runs it, and returns the process exit status
/// (0 on success, 2 on a user error, which is printed on stderr).
pub fn main() -> i32 {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        // A parser error goes to stderr (exit 2), with the usage line where the parser leaves it
        // out (a bad flag value); --help and --version go to stdout (exit 0), unless it cannot
        // be written.
        Err(e) if e.use_stderr() => {
            let _ = write!(std::io::stderr(), "{}", with_usage(&e.render().to_string()));
            return e.exit_code();
        }
        Err(e) => {
            let code = e.exit_code();
            return match e.print() {
                Err(w) if w.kind() != std::io::ErrorKind::BrokenPipe => {
                    let _ =
                        writeln!(std::io::stderr(), "error: cannot write to standard output: {w}");
                    2
                }
                _ => code,
            };
        }
    };
    let subcommand = cli.command.as_ref().map(Command::name);
    let result = match cli.command {
        Some(Command::Info(args)) => info::run(&args),
        Some(Command::Eval(args)) => eval::run(&args),
        Some(Command::Quality(args)) => quality::run(&args),
        Some(Command::Grid(args)) => grid::run(&args),
        Some(Command::Compare(args)) => compare::run(&args),
        Some(Command::Render(args)) => render::run(&args),
        None => match &cli.start.start {
            Some(path) => start::run(&cli.start, path),
            None => Err(Error::Flag(
                "nothing to do: give a subcommand or --start FILE (see --help)".into(),
            )),
        },
    };
    match result {
        Ok(()) => 0,
        Err(e) => {
            // Not eprintln!: that panics when stderr cannot be written.
            let _ = match e {
                Error::Flag(_) => writeln!(
                    std::io::stderr(),
                    "error: {e}\n\n{}\n\nFor more information, try '--help'.",
                    usage(subcommand)
                ),
                _ => writeln!(std::io::stderr(), "error: {e}"),
            };
            2
        }
    }
}

impl Command {
    /// The subcommand's name on the command line.
    fn name(&self) -> &'static str {
        match self {
            Command::Info(_) => "info",
            Command::Eval(_) => "eval",
            Command::Quality(_) => "quality",
            Command::Grid(_) => "grid",
            Command::Compare(_) => "compare",
            Command::Render(_) => "render",
        }
    }
}

/// A parser error's text with the usage line of the subcommand on the command line put before
/// its last line, where the parser did not print one.
fn with_usage(message: &str) -> String {
    if message.contains("Usage:") {
        return message.to_string();
    }
    let cli = <Cli as clap::CommandFactory>::command();
    let subcommand = std::env::args().skip(1).find_map(|a| {
        cli.get_subcommands().find(|s| s.get_name() == a).map(|s| s.get_name().to_string())
    });
    let usage = usage(subcommand.as_deref());
    match message.trim_end().rsplit_once("\n\n") {
        Some((error, last)) => format!("{error}\n\n{usage}\n\n{last}\n"),
        None => format!("{}\n\n{usage}\n", message.trim_end()),
    }
}

/// The usage line of `subcommand`, or of the main job, as the argument parser prints it.
fn usage(subcommand: Option<&str>) -> String {
    let mut cli = <Cli as clap::CommandFactory>::command();
    match subcommand.and_then(|s| cli.find_subcommand_mut(s)) {
        Some(sub) => {
            // A subcommand's usage names its parent, as `grasp-opt grid --help` shows it.
            let mut sub = sub.clone().bin_name(format!("grasp-opt {}", sub.get_name()));
            sub.render_usage().to_string()
        }
        None => cli.render_usage().to_string(),
    }
}

/// Writes `text` to standard output. A closed pipe (`| head`) ends the output quietly; any other
/// failure (a full disk) is an error with exit status 2, not a panic.
pub(crate) fn print_out(text: &str) -> crate::Result<()> {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => {
            Err(Error::Usage(format!("cannot write to standard output: {e}")))
        }
        _ => Ok(()),
    }
}

/// `v` as pretty-printed JSON text with a final newline.
pub(crate) fn json_text(v: &serde_json::Value) -> String {
    let mut s = serde_json::to_string_pretty(v).unwrap_or_else(|_| v.to_string());
    s.push('\n');
    s
}

/// Prints warnings on stderr, one `warning: …` line each (as errors are printed); the command
/// goes on.
fn warn(warnings: &[String]) {
    for w in warnings {
        let _ = writeln!(std::io::stderr(), "warning: {w}");
    }
}

/// The friction table of a `--materials` override file (merged over the built-in table), with
/// its warnings printed, or the built-in table.
fn load_materials(path: Option<&std::path::Path>) -> crate::Result<crate::model::MaterialTable> {
    match path {
        Some(p) => {
            let table = crate::model::MaterialTable::load(p)?;
            warn(table.warnings());
            Ok(table)
        }
        None => Ok(crate::model::MaterialTable::builtin()),
    }
}

/// Prints the warnings of the file at `path`, each naming it.
fn warn_file(path: &Path, warnings: &[String]) {
    let named: Vec<String> = warnings.iter().map(|w| format!("{}: {w}", path.display())).collect();
    warn(&named);
}

/// Prints an object's mesh warnings (an open or non-manifold mesh and the fallback used, …),
/// each naming the object file.
fn warn_object(object: &crate::model::Object) {
    warn_file(&object.path, &object.warnings);
}

/// Prints a hand's warnings ([`crate::model::Hand::warnings`]), each naming the hand file.
fn warn_hand(hand: &crate::model::Hand) {
    warn_file(&hand.path, &hand.warnings);
}

/// Loads a grasp or start file and prints its friction table's warnings (and its override pairs
/// that name an unknown material), its hand's and object's, and a wrist too far to touch.
fn load_grasp(path: &std::path::Path) -> crate::Result<crate::model::grasp::GraspFile> {
    let grasp = crate::model::grasp::GraspFile::load(path)?;
    warn(grasp.materials.warnings());
    let used = crate::model::material::used_materials([&grasp.hand], &grasp.object);
    warn(&grasp.materials.unused_overrides(&used));
    warn_hand(&grasp.hand);
    warn_object(&grasp.object);
    warn_file(&grasp.path, grasp.far_wrist_warning().as_slice());
    Ok(grasp)
}

/// The directory a path names its file in (`.` for a bare file name).
pub(crate) fn directory_of(p: &Path) -> &Path {
    p.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."))
}

/// A pose as the JSON outputs give it: `translation` (m) and `rotation_vector` (axis × angle,
/// rad).
pub(crate) fn pose_json(p: &nalgebra::Isometry3<f64>) -> serde_json::Value {
    let t = p.translation.vector;
    let r = p.rotation.scaled_axis();
    serde_json::json!({ "translation": [t.x, t.y, t.z], "rotation_vector": [r.x, r.y, r.z] })
}

/// A file's identity, for telling whether two paths name one file: the whole path resolved when
/// it exists (symbolic links, `..`), else its directory resolved and its name.
fn file_identity(p: &Path) -> Option<PathBuf> {
    if let Ok(full) = std::fs::canonicalize(p) {
        return Some(full);
    }
    Some(std::fs::canonicalize(directory_of(p)).ok()?.join(p.file_name()?))
}

/// Whether two existing paths are one file under two names that resolving cannot tell apart:
/// hard links (the same device and inode, on Unix).
fn hard_linked(a: &Path, b: &Path) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        if let (Ok(x), Ok(y)) = (std::fs::metadata(a), std::fs::metadata(b)) {
            return x.dev() == y.dev() && x.ino() == y.ino();
        }
    }
    #[cfg(not(unix))]
    let _ = (a, b);
    false
}

/// The input file among `inputs` (each with what it is) that `output` would replace, if any:
/// the same path once resolved (symbolic links, `..`), or a hard link to it.
pub(crate) fn replaced_input<'a>(output: &Path, inputs: &[(&'a str, &Path)]) -> Option<&'a str> {
    let key = file_identity(output)?;
    inputs
        .iter()
        .find(|(_, input)| {
            file_identity(input).as_ref() == Some(&key) || hard_linked(output, input)
        })
        .map(|(w, _)| *w)
}

/// The files a grasp or start file was read from, each with what it is: the file itself (`what`
/// it is to the command: "start file", "grasp file"), its hand, object and mesh files and its
/// materials file. No output may replace one.
pub(crate) fn grasp_inputs<'a>(
    grasp: &'a crate::model::grasp::GraspFile,
    what: &'static str,
) -> Vec<(&'static str, &'a Path)> {
    let mut inputs = vec![(what, grasp.path.as_path())];
    inputs.extend(hand_inputs(&grasp.hand));
    inputs.extend(object_inputs(&grasp.object, &grasp.materials));
    inputs
}

/// The hand's file and its link mesh files, each with what it is.
pub(crate) fn hand_inputs(hand: &crate::model::Hand) -> Vec<(&'static str, &Path)> {
    let mut inputs = vec![("hand file", hand.path.as_path())];
    inputs.extend(hand.mesh_files.iter().map(|m| ("hand's link mesh file", m.as_path())));
    inputs
}

/// The object's file and mesh file and the materials file (if any), each with what it is: the
/// inputs every command that reads an object has.
pub(crate) fn object_inputs<'a>(
    object: &'a crate::model::Object,
    materials: &'a crate::model::MaterialTable,
) -> Vec<(&'static str, &'a Path)> {
    let mut inputs = vec![
        ("object file", object.path.as_path()),
        ("object's mesh file", object.mesh_path.as_path()),
    ];
    inputs.extend(materials.source().map(|m| ("materials file", m)));
    inputs
}

/// Refuses an output directory (`flag`'s value) that exists as something other than a
/// directory; a missing one is created by the command.
pub(crate) fn check_output_dir(flag: &str, dir: &Path) -> crate::Result<()> {
    if dir.exists() && !dir.is_dir() {
        return Err(Error::Flag(format!(
            "{flag} {} is a file; expected a directory (it is created if missing)",
            dir.display()
        )));
    }
    Ok(())
}

/// Checks, before any work, the files a command will write (`--out`, `--csv`, each with its
/// flag): each names a file (not a directory, not ending in a separator) in a directory that
/// exists; it is none of the input files (the start file, its hand file and the hand's link
/// meshes, its object and mesh files, its materials file), which it would replace, even through a symbolic link; and no two name the
/// same file. So a long run does not end on an unwritable path, and a slip of the keyboard does
/// not overwrite a start file.
fn check_outputs(
    outputs: &[(&str, Option<&Path>)],
    grasp: &crate::model::grasp::GraspFile,
) -> crate::Result<()> {
    let inputs = grasp_inputs(grasp, "start file");
    let mut seen: Vec<(&str, PathBuf)> = Vec::new();
    for &(flag, path) in outputs {
        let Some(path) = path else { continue };
        let shown = path.display();
        let text = path.as_os_str().to_string_lossy();
        if path.is_dir() {
            return Err(Error::Flag(format!("{flag} {shown} is a directory; expected a file")));
        }
        if text.ends_with(std::path::is_separator) {
            return Err(Error::Flag(format!(
                "{flag} {shown} ends in a path separator; expected a file name"
            )));
        }
        let dir = directory_of(path);
        if !dir.is_dir() {
            let problem = if dir.exists() { "is not a directory" } else { "does not exist" };
            return Err(Error::Flag(format!(
                "{flag} {shown}: `{}` {problem} (the file's directory must exist)",
                dir.display()
            )));
        }
        let Some(key) = file_identity(path) else {
            return Err(Error::Flag(format!("{flag} {shown} names no file")));
        };
        if let Some(what) = replaced_input(path, &inputs) {
            return Err(Error::Flag(format!(
                "{flag} {shown} is the {what}; writing there would replace it: choose another file"
            )));
        }
        if let Some((other, _)) = seen.iter().find(|(_, seen)| *seen == key) {
            return Err(Error::Flag(format!(
                "{other} and {flag} both name {shown}; give them different files"
            )));
        }
        seen.push((flag, key));
    }
    Ok(())
}

/// A progress bar of `len` steps on stderr, drawn by indicatif's `template`, when stderr is a
/// terminal; a hidden one (that draws nothing) when it is a pipe or a file.
pub(crate) fn progress_bar(len: usize, template: &str) -> indicatif::ProgressBar {
    use std::io::IsTerminal;
    if !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(len as u64);
    let style = indicatif::ProgressStyle::with_template(template)
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar());
    bar.set_style(style);
    bar
}

/// The parser of an evaluation budget (`--max-evaluations`): a whole number from 1 to
/// [`crate::model::grasp::MAX_EVALUATIONS`].
fn evaluation_budget(text: &str) -> std::result::Result<usize, String> {
    use crate::model::grasp::{evaluation_budget_error, MAX_EVALUATIONS};
    match text.trim().parse::<u64>() {
        Ok(n) if (1..=MAX_EVALUATIONS).contains(&n) => Ok(n as usize),
        _ => Err(evaluation_budget_error(format!("`{text}`"))),
    }
}

/// The parser of `--seed`: a whole number from 0 to 2⁶⁴ − 1 (clap's own said "invalid digit
/// found in string" for `-1`).
fn seed_value(text: &str) -> std::result::Result<u64, String> {
    text.trim()
        .parse::<u64>()
        .map_err(|_| format!("expected a whole number from 0 to {}, found `{text}`", u64::MAX))
}
