//! `grasp-opt render`: pictures of a grasp, its hull slices and a grid's quality surface, and
//! the scene as .glb / .obj.

use crate::contact::locate::{ContactSearch, LocatorState};
use crate::evaluate::evaluate_with;
use crate::model::grasp::GraspFile;
use crate::quality::metrics::measure_wrenches;
use crate::quality::projection::{projections_of, SliceKind};
use crate::quality::{primitive_wrenches, HullOptions, QualityOptions};
use crate::render::scene::View;
use crate::render::surface::{render_surface, render_surface_3d, GridTable};
use crate::render::{export, grasp as grasp_pic, parse_size, slices, Drawing, Format};
use crate::text::count;
use crate::{Error, Result};
use std::path::{Path, PathBuf};

/// Arguments of `grasp-opt render`.
#[derive(Debug, clap::Args)]
#[command(after_help = "Writes into DIR (each name after --prefix, if given; .svg for .png \
with --format svg):\n  \
grasp-front.png grasp-side.png grasp-top.png grasp-oblique.png grasp-views.png (2x2)\n  \
slice-tau0.png slice-f0.png slice-tau-wmin.png slice-f-wmin.png slices.png (2x2)\n  \
slice-*.obj (the slice polytopes), scene.glb, scene.obj + scene.mtl\n  \
surface.png (with --grid-csv: ε over the grid of `grasp-opt grid --csv`), surface-3d.png (over \
two coordinates)\n\
--composites writes only grasp-views.png, slices.png and the surface pictures.")]
pub struct RenderArgs {
    /// A grasp or start file (TOML). Optional when only --grid-csv is drawn.
    pub grasp: Option<PathBuf>,
    /// The output directory (created if missing).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Picture size in pixels, WIDTHxHEIGHT (an SVG's width and height). Text shrinks with it down
    /// to 400x300; below that a caption that would cover its panel is left out.
    #[arg(long, default_value = "800x600")]
    pub size: String,
    /// Picture format: png (pixels) or svg (vectors with text, for papers and editing).
    #[arg(long, value_enum, default_value_t = Format::Png)]
    pub format: Format,
    /// Also draw the quality surface from this grid CSV (`grasp-opt grid --csv FILE`).
    #[arg(long, value_name = "FILE")]
    pub grid_csv: Option<PathBuf>,
    /// Write only the composite pictures (2x2 views, 2x2 slices, surface): no single views,
    /// no exports.
    #[arg(long)]
    pub composites: bool,
    /// Prefix of every file name written (`PREFIX-grasp-views.png`).
    #[arg(long)]
    pub prefix: Option<String>,
}

fn drawn(path: &Path) -> impl Fn(String) -> Error + '_ {
    move |m| Error::write(path, std::io::Error::other(m))
}

/// Runs `grasp-opt render`; returns the files written.
pub fn render(args: &RenderArgs) -> Result<Vec<PathBuf>> {
    let size = parse_size(&args.size)?;
    if args.grasp.is_none() && args.grid_csv.is_none() {
        return Err(Error::Flag("render: give a grasp file, --grid-csv FILE, or both".into()));
    }
    // Read every input before writing anything.
    let table = match &args.grid_csv {
        Some(p) => Some((GridTable::load(p)?, p)),
        None => None,
    };
    let grasp = match &args.grasp {
        Some(p) => Some(super::load_grasp(p)?),
        None => None,
    };
    if let Some(p) = args.prefix.as_deref().filter(|p| p.contains(['/', '\\'])) {
        return Err(Error::Flag(format!(
            "--prefix `{p}` names a path; it only prefixes the file names inside --out"
        )));
    }
    if args.prefix.as_deref().is_some_and(|p| p.trim().is_empty()) {
        return Err(Error::Flag("--prefix is empty; give a name or leave it out".into()));
    }
    super::check_output_dir("--out", &args.out)?;
    // No file written may replace an input (a grasp file or a grid CSV inside --out, say).
    let mut inputs =
        grasp.as_ref().map(|g| super::grasp_inputs(g, "grasp file")).unwrap_or_default();
    inputs.extend(table.as_ref().map(|(_, csv)| ("grid CSV", csv.as_path())));
    let planned = planned_files(args, grasp.is_some(), table.as_ref().map(|(t, _)| t));
    for path in &planned {
        if let Some(what) = super::replaced_input(path, &inputs) {
            return Err(Error::Flag(format!(
                "render would write {}, which is the {what}; choose another --out or --prefix",
                path.display()
            )));
        }
    }
    std::fs::create_dir_all(&args.out).map_err(|e| Error::write(&args.out, e))?;
    let mut written = Vec::new();
    if let Some(grasp) = &grasp {
        write_grasp_files(args, grasp, size, &mut written)?;
    }
    if let Some((table, csv)) = &table {
        write_surface_files(args, table, csv, size, &mut written)?;
    }
    remove_stale_files(&planned, &written)?;
    if grasp.is_some() {
        warn_of_other_pictures(args);
    }
    Ok(written)
}

/// Saves `pic` at `path`, which joins `written`.
fn save(pic: Drawing, path: PathBuf, written: &mut Vec<PathBuf>) -> Result<()> {
    pic.save(&path)?;
    written.push(path);
    Ok(())
}

/// Writes `text` at `path`, which joins `written`.
fn write_text(path: PathBuf, text: impl AsRef<[u8]>, written: &mut Vec<PathBuf>) -> Result<()> {
    std::fs::write(&path, text).map_err(|e| Error::write(&path, e))?;
    written.push(path);
    Ok(())
}

/// The grasp's pictures (views and slices; without `--composites`, each view and slice on its
/// own, each slice's polytope as OBJ and the scene as glb and OBJ), added to `written`.
fn write_grasp_files(
    args: &RenderArgs,
    grasp: &GraspFile,
    size: (u32, u32),
    written: &mut Vec<PathBuf>,
) -> Result<()> {
    let format = args.format;
    let name = |n: &str| output_file(args, n);
    let picture = |stem: &str| picture_file(args, stem);
    // The quality and the slices share one 6-D hull (or the reason it was not built).
    let (e, (wrenches, hull)) = evaluate_with(
        grasp,
        &grasp.config,
        ContactSearch::Warm,
        &mut LocatorState::default(),
        |set| {
            let wrenches = primitive_wrenches(set);
            let (q, hull) =
                measure_wrenches(&wrenches, &QualityOptions::default(), &HullOptions::default());
            (q, (wrenches, hull))
        },
    );
    let scene = grasp_pic::grasp_scene(grasp, &grasp.config.wrist, &e);
    let caption = grasp_pic::grasp_caption(grasp, &e);
    let path = picture("grasp-views");
    let pic = grasp_pic::render_views(&scene, &caption, size, format).map_err(drawn(&path))?;
    save(pic, path, written)?;
    if !args.composites {
        for view in View::standard() {
            let path = picture(&format!("grasp-{}", view.name));
            let pic = grasp_pic::render_view(&scene, view, &caption, size, format)
                .map_err(drawn(&path))?;
            save(pic, path, written)?;
        }
    }
    let proj = projections_of(&wrenches, &hull);
    let path = picture("slices");
    let pic = slices::render_slices(&proj, size, format).map_err(drawn(&path))?;
    save(pic, path, written)?;
    if args.composites {
        return Ok(());
    }
    for s in &proj.slices {
        let stem = format!("slice-{}", s.kind.file_stem());
        let path = picture(&stem);
        let pic = slices::render_slice(s, size, format).map_err(drawn(&path))?;
        save(pic, path, written)?;
        if let Some(p) = &s.polytope {
            write_text(name(&format!("{stem}.obj")), p.to_obj(&stem), written)?;
        }
    }
    write_text(name("scene.glb"), export::to_glb(&scene), written)?;
    let mtl = name("scene.mtl");
    let mtl_name = mtl.file_name().and_then(|n| n.to_str()).unwrap_or("scene.mtl").to_string();
    write_text(name("scene.obj"), export::to_obj(&scene, Some(&mtl_name)), written)?;
    write_text(mtl, export::to_mtl(&scene), written)
}

/// The grid CSV's surfaces (the colour map, and for two coordinates the 3-D surface), added to
/// `written`.
fn write_surface_files(
    args: &RenderArgs,
    table: &GridTable,
    csv: &Path,
    size: (u32, u32),
    written: &mut Vec<PathBuf>,
) -> Result<()> {
    let title =
        format!("ε over the grid ({})", csv.file_name().and_then(|n| n.to_str()).unwrap_or("grid"));
    let pic = render_surface(table, &title, size, args.format)?;
    save(pic, picture_file(args, "surface"), written)?;
    if let Some(pic) = render_surface_3d(table, &title, size, args.format)? {
        save(pic, picture_file(args, "surface-3d"), written)?;
    }
    Ok(())
}

/// Removes each file of this run's `planned` set that it did not write: an earlier run's (of a
/// grasp whose slice was not flat, say), which left there would pass for this one's.
fn remove_stale_files(planned: &[PathBuf], written: &[PathBuf]) -> Result<()> {
    for path in planned.iter().filter(|p| !written.contains(p) && p.is_file()) {
        std::fs::remove_file(path).map_err(|e| Error::write(path, e))?;
        super::warn(&[format!(
            "removed {}, an earlier run's: this run has no such file (a flat or empty slice has \
             no OBJ, a grid under 2 × 2 no 3-D surface)",
            path.display()
        )]);
    }
    Ok(())
}

/// Names, in a warning, the grasp pictures an earlier run left that this one did not replace,
/// which may be of another grasp (they are not removed: they may be this grasp's at another size
/// or format): the grasp's pictures in the other format, composites too (an SVG run after a PNG
/// one left grasp-views.png beside the new grasp-views.svg), and with --composites, which writes
/// no single views or exports, those.
fn warn_of_other_pictures(args: &RenderArgs) {
    let other = match args.format {
        Format::Png => Format::Svg,
        Format::Svg => Format::Png,
    };
    let mut candidates = if args.composites { single_files(args) } else { Vec::new() };
    let stems = ["grasp-views".to_string(), "slices".to_string()].into_iter().chain(single_stems());
    candidates
        .extend(stems.map(|stem| output_file(args, &format!("{stem}.{}", other.extension()))));
    let left: Vec<String> = candidates
        .iter()
        .filter(|p| p.is_file())
        .filter_map(|p| p.file_name().and_then(|n| n.to_str()).map(String::from))
        .collect();
    if !left.is_empty() {
        let this_run = if args.composites { "this run (--composites)" } else { "this run" };
        super::warn(&[format!(
            "{} holds {} an earlier run wrote ({}): {this_run} wrote none of them, so they may \
             show another grasp",
            args.out.display(),
            count(left.len(), "file", "files"),
            left.join(", ")
        )]);
    }
}

/// The file `n` inside `--out`, after `--prefix` if given.
fn output_file(args: &RenderArgs, n: &str) -> PathBuf {
    match &args.prefix {
        Some(p) => args.out.join(format!("{p}-{n}")),
        None => args.out.join(n),
    }
}

/// A picture's file: `stem` with the format's extension.
fn picture_file(args: &RenderArgs, stem: &str) -> PathBuf {
    output_file(args, &format!("{stem}.{}", args.format.extension()))
}

/// Every file [`render`] may write (a slice's .obj only when the slice is not empty): the
/// grasp's pictures and exports when there is a grasp, the surfaces when there is a grid.
fn planned_files(args: &RenderArgs, grasp: bool, table: Option<&GridTable>) -> Vec<PathBuf> {
    let mut stems: Vec<String> = Vec::new();
    if grasp {
        stems.extend(["grasp-views".to_string(), "slices".to_string()]);
    }
    if let Some(table) = table {
        stems.push("surface".into());
        if table.coordinates.len() == 2 {
            stems.push("surface-3d".into());
        }
    }
    let mut planned: Vec<PathBuf> = stems.iter().map(|s| picture_file(args, s)).collect();
    if grasp && !args.composites {
        planned.extend(single_files(args));
    }
    planned
}

/// A grasp's files that `--composites` leaves out: the single views, the single slices, the
/// slice OBJs and the scene exports.
fn single_files(args: &RenderArgs) -> Vec<PathBuf> {
    let mut files: Vec<String> =
        SliceKind::ALL.iter().map(|kind| format!("slice-{}.obj", kind.file_stem())).collect();
    files.extend(["scene.glb", "scene.obj", "scene.mtl"].map(String::from));
    let pictures = single_stems().map(|s| picture_file(args, &s));
    pictures.chain(files.iter().map(|f| output_file(args, f))).collect()
}

/// The stems of the single pictures: each view, each slice.
fn single_stems() -> impl Iterator<Item = String> {
    let views = View::standard().into_iter().map(|v| format!("grasp-{}", v.name));
    views.chain(SliceKind::ALL.iter().map(|kind| format!("slice-{}", kind.file_stem())))
}

/// Runs `grasp-opt render` and prints the files written.
pub fn run(args: &RenderArgs) -> Result<()> {
    let written = render(args)?;
    let lines: String = written.iter().map(|p| format!("{}\n", p.display())).collect();
    super::print_out(&lines)
}
