//! `grasp-opt quality`.

use crate::contact_set::{check_cone_edges, cone_edges_error, ContactSet};
use crate::quality::{evaluate, Quality, QualityOptions};
use crate::text::{decimals_or_exponent, sci, wrench};
use crate::Result;
use std::path::PathBuf;

/// Arguments of `grasp-opt quality`: measure a contact set (force closure, ε, v, worst wrench).
///
/// The contact set is JSON: {"cone_edges": 8, "torque_origin": [0, 0, 0], "torque_radius": 0.11,
/// "contacts": [{"position": [x, y, z], "normal": [nx, ny, nz], "mu": 0.5, "tangent": [tx, ty,
/// tz]}]}. Normals point into the object. Optional: cone_edges (default 8), torque_origin
/// (default the origin), torque_radius (default the largest distance from the torque origin to a
/// contact), tangent (the first edge direction of the friction pyramid; default: the unit
/// vector along n × x, or along n × z when n is within 1e-6 of ±x).
#[derive(Debug, clap::Args)]
#[command(
    after_help = "Contact-set JSON: {\"cone_edges\": 8, \"torque_origin\": [0, 0, 0], \"torque_radius\": 0.11, \"contacts\": [{\"position\": [x, y, z], \"normal\": [nx, ny, nz], \"mu\": 0.5, \"tangent\": [tx, ty, tz]}]}\n\
Normals point into the object (they are normalised on load). Optional fields and defaults: cone_edges 8; torque_origin the origin; torque_radius the largest distance from the torque origin to a contact; tangent (the direction of the friction pyramid's first edge) the unit vector along n × x, or along n × z when n is within 1e-6 of ±x.\n\
An empty contact list is measured (not force closure: no contacts; torque_radius then defaults to 1), as `eval` reports a grasp that touches nothing.\n\
Errors (malformed JSON, a key given twice, zero normal, mu below 0 or above 1e6, a missing contact list, ...) name the file and field and exit with status 2."
)]
pub struct QualityArgs {
    /// The contact-set JSON file: the contact-set format, or `grasp-opt eval --json` output
    /// (whose `contact_set` it reads).
    #[arg(long, value_name = "FILE")]
    pub contacts: PathBuf,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Friction pyramid edges per contact, overriding the file's `cone_edges`
    /// [file default: 8; 3 to 64].
    #[arg(long, value_name = "M", value_parser = cone_edges, allow_negative_numbers = true)]
    pub cone_edges: Option<usize>,
    /// Skip the hull volume: the text says v is not computed, and --json gives 0.
    #[arg(long)]
    pub no_volume: bool,
}

/// Runs `grasp-opt quality`.
pub fn run(args: &QualityArgs) -> Result<()> {
    let mut set = ContactSet::load(&args.contacts)?;
    super::warn(&set.warnings(&args.contacts));
    if let Some(m) = args.cone_edges {
        set.cone_edges = m;
    }
    // Without the volume, the fast boundary search answers and the hull is not built.
    let q = if args.no_volume {
        crate::quality::fast::evaluate(&set)
    } else {
        evaluate(&set, &QualityOptions::default())
    };
    let text = if args.json {
        let mut t = serde_json::to_string_pretty(&q)
            .map_err(|e| crate::Error::Usage(format!("cannot format the result as JSON: {e}")))?;
        t.push('\n');
        t
    } else {
        table(&args.contacts, &set, &q, !args.no_volume)
    };
    super::print_out(&text)
}

/// The parser of `--cone-edges`: a whole number from 3 to [`crate::contact_set::MAX_CONE_EDGES`],
/// with the message a file's `cone_edges` gets.
fn cone_edges(text: &str) -> std::result::Result<usize, String> {
    let m = text.trim().parse::<u64>().map_err(|_| cone_edges_error(format!("`{text}`")))?;
    check_cone_edges(m)
}

/// `x` to six decimal places, or to six in exponent form when that would hide it (1.1e-8 is
/// not 0.000000) or print a long row of digits (a volume of 1.8e25).
fn six_digits(x: f64) -> String {
    decimals_or_exponent(x, 6, 6)
}

/// The readable form; without the hull (`hull_built` false, `--no-volume`) v and the facet count
/// say so rather than print a 0 that reads as measured.
fn table(path: &std::path::Path, set: &ContactSet, q: &Quality, hull_built: bool) -> String {
    let edges = set.cone_edges;
    let mut s = String::new();
    s += &format!("contact set      {}\n", path.display());
    s += &format!("contacts         {}\n", set.contacts.len());
    s += &format!("cone edges       {edges}\n");
    s += &format!("torque radius    {} m\n", sci(set.torque_radius));
    s += &format!("wrenches         {}\n", q.wrenches);
    s += &format!("force closure    {}\n", if q.force_closure { "yes" } else { "no" });
    s += &format!("epsilon          {}\n", six_digits(q.epsilon));
    let volume =
        if hull_built { six_digits(q.volume) } else { "not computed (--no-volume)".into() };
    s += &format!("volume           {volume}\n");
    s += &format!("signed distance  {}\n", six_digits(q.signed_distance));
    s += &format!(
        "worst wrench     {}  (force | torque/ρ; resisting −u is hardest)\n",
        wrench(&q.worst_wrench)
    );
    let facets = if hull_built { q.facets.to_string() } else { "none built (--no-volume)".into() };
    s += &format!("facets           {facets}\n");
    if let Some(r) = &q.reason {
        s += &format!("reason           {r}\n");
    }
    s
}
