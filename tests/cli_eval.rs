//! `grasp-opt eval` and the main job from the command line: their JSON, the contact set that
//! `quality` reads back, and clear errors (exit status 2) for bad grasp files.

use std::path::{Path, PathBuf};

mod common;

use common::cli::{grasp_opt, success_json as json, success_text};
use std::process::Output;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// `quality` reads `eval --json`'s `contact_set`, and the whole `eval --json` output too, and
/// reports what `eval` did, to the bit: the same wrenches give the same ε, v, signed distance,
/// facets and joggle (reading had renormalised the unit normals and tangents, whose last bits
/// changed the triangulation of coplanar facets: grasp 2's 4672 facets read back as 4529, the
/// unstable grasp's 1184 as 1174; found by a review). A grasp without contacts (the hand far
/// above the phone) is "no contacts" in both (`quality` had refused its empty list).
#[test]
fn eval_json_contact_set_is_what_quality_reads() {
    let grasps = [
        ("starts/paper-barrett-1.toml", true),
        ("starts/paper-barrett-2.toml", true),
        ("starts/paper-barrett-unstable.toml", false),
        ("tests/data/barrett-phone-far.toml", false),
    ];
    for (start, closure) in grasps {
        let e = json(&grasp_opt(&["eval", start, "--json"]));
        assert_eq!(e["force_closure"], closure, "{start}");
        let contacts = e["contacts"].as_array().expect("contacts");
        assert!(contacts.iter().all(|c| c["link"].is_string() && c["kind"].is_string()));
        let dir = tempfile::tempdir().expect("temp dir");
        let set: PathBuf = dir.path().join("set.json");
        std::fs::write(&set, e["contact_set"].to_string()).expect("write");
        let whole: PathBuf = dir.path().join("eval.json");
        std::fs::write(&whole, e.to_string()).expect("write");
        // A contact set with a stray `contact_set` key is told that key is unknown.
        let mut stray = e["contact_set"].clone();
        stray["contact_set"] = serde_json::json!({});
        let stray_file = dir.path().join("stray.json");
        std::fs::write(&stray_file, stray.to_string()).expect("write");
        let out = grasp_opt(&["quality", "--contacts", stray_file.to_str().expect("path")]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            out.status.code() == Some(2) && err.contains("`contact_set`: unknown field"),
            "{err}"
        );
        for file in [&set, &whole] {
            let q = json(&grasp_opt(&[
                "quality",
                "--contacts",
                file.to_str().expect("path"),
                "--json",
            ]));
            let keys = [
                "force_closure",
                "epsilon",
                "volume",
                "signed_distance",
                "facets",
                "joggle",
                "reason",
            ];
            for key in keys {
                assert_eq!(e[key], q[key], "{start} {}: {key}", file.display());
            }
        }
    }
}

#[test]
fn start_json_has_the_report_fields() {
    let s = json(&grasp_opt(&[
        "--start",
        "starts/paper-barrett-2.toml",
        "--max-evaluations",
        "15",
        "--json",
    ]));
    for key in ["evaluations", "clearance_queries", "elapsed_s", "locate_s", "quality_s"] {
        assert!(s[key].is_number(), "{key}");
    }
    // The evaluations' own times lie within the run's.
    let part = |k: &str| s[k].as_f64().expect("seconds");
    assert!(part("locate_s") > 0.0 && part("quality_s") > 0.0);
    assert!(part("locate_s") + part("quality_s") <= part("elapsed_s"));
    assert!(s["evaluations"].as_u64().expect("n") <= 15);
    for part in ["initial", "optimum"] {
        assert!(s[part]["epsilon"].is_number() && s[part]["volume"].is_number(), "{part}");
    }
    assert_eq!(s["optimum"]["pose"]["translation"].as_array().map(|a| a.len()), Some(3));
    assert!(s["optimum"]["contact_set"]["contacts"].is_array());
    assert!(s["optimum"]["epsilon"].as_f64() >= s["initial"]["epsilon"].as_f64());
}

/// `--out` writes the optimum so that `eval` of the file reproduces it: the same ε to 1e-12
/// (its numbers are written in full; with 6 decimals the DLR on the sphere was off by 5e-9),
/// also for a start file with its own friction table and contact settings, which the written
/// file carries (without them the same pose measures differently), with paths relative to it.
#[test]
fn the_written_optimum_evaluates_to_the_same_epsilon() {
    let dir = tempfile::tempdir_in(root().join("starts")).expect("dir");
    let shipped = std::fs::read_to_string(root().join("starts/dlr-sphere.toml")).expect("read");
    std::fs::write(
        dir.path().join("mu.toml"),
        "[[pair]]\na = \"rubber\"\nb = \"plastic\"\nmu = 0.8\n",
    )
    .expect("write");
    let own = format!(
        "materials = \"mu.toml\"\n{}\n[contact]\ncone_edges = 6\nthreshold_mm = 0.12\n",
        shipped.replace("\"../", "\"../../")
    );
    let start = dir.path().join("own.toml");
    std::fs::write(&start, own).expect("write");
    for (k, start) in ["starts/dlr-sphere.toml", start.to_str().expect("utf-8")].iter().enumerate()
    {
        let out = dir.path().join(format!("optimum{k}.toml"));
        let args = ["--start", start, "--max-evaluations", "50", "--json", "--out"];
        let run = json(&grasp_opt(&[&args[..], &[out.to_str().expect("utf-8")]].concat()));
        let again = json(&grasp_opt(&["eval", out.to_str().expect("utf-8"), "--json"]));
        let (a, b) = (run["optimum"]["epsilon"].as_f64(), again["epsilon"].as_f64());
        let (a, b) = (a.expect("run ε"), b.expect("eval ε"));
        assert!(a > 0.0 && (a - b).abs() <= 1e-12, "{start}: run {a}, eval of the file {b}");
        if k == 1 {
            let written = std::fs::read_to_string(&out).expect("written");
            assert!(written.contains("cone_edges = 6"), "{written}");
            // Paths are relative to the written file (which moves with its inputs), and the
            // threshold reads back to the same bits (0.12 mm, not 0.12000000000000001).
            for line in [
                "hand = \"../../hands/dlr.toml\"",
                "materials = \"mu.toml\"",
                "threshold_mm = 0.12\n",
            ] {
                assert!(written.contains(line), "{line:?} not in {written}");
            }
            let bare: String = written
                .lines()
                .filter(|l| !l.starts_with("materials") && !l.starts_with("cone_edges"))
                .map(|l| format!("{l}\n"))
                .collect();
            let plain = dir.path().join("plain.toml");
            std::fs::write(&plain, bare).expect("write");
            let other = json(&grasp_opt(&["eval", plain.to_str().expect("utf-8"), "--json"]));
            assert_ne!(other["epsilon"].as_f64(), Some(b), "the settings change the measure");
        }
    }
}

/// Writes a grasp file next to the shipped hands and objects and evaluates it.
fn eval_text(body: &str) -> Output {
    let dir = tempfile::tempdir_in(root().join("starts")).expect("temp dir");
    let file = dir.path().join("bad.toml");
    std::fs::write(&file, body).expect("write");
    let out = grasp_opt(&["eval", file.to_str().expect("path")]);
    drop(dir);
    out
}

fn assert_error(out: &Output, needles: &[&str]) {
    assert_eq!(out.status.code(), Some(2), "stdout {}", String::from_utf8_lossy(&out.stdout));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("bad.toml") || needles.iter().any(|n| n.ends_with(".toml")), "{err}");
    for n in needles {
        assert!(err.contains(n), "`{n}` not in: {err}");
    }
    assert!(!err.contains("panicked"), "{err}");
}

const HEAD: &str = "hand = \"../../hands/barrett.toml\"\nobject = \"../../objects/phone.toml\"\nlength_unit = \"mm\"\n[wrist]\n";

#[test]
fn bad_grasp_files_are_clear_errors() {
    assert_error(
        &eval_text(&format!("{HEAD}[dofs]\nthumb_deg = 3\n")),
        &["dofs.thumb_deg", "no DOF `thumb`"],
    );
    assert_error(
        &eval_text(&format!("{HEAD}[dofs]\nspread_deg = 400\n")),
        &["dofs.spread_deg", "outside"],
    );
    assert_error(&eval_text(&format!("{HEAD}wrist_pose = 1\n")), &["wrist_pose", "unknown key"]);
    assert_error(
        &eval_text(&format!("{HEAD}[optimise]\nvariables = [\"x\", \"f1\"]\n")),
        &["optimise.variables[1]", "`f1` is a closing DOF", "not a variable"],
    );
    assert_error(
        &eval_text(&format!("{HEAD}[optimise]\nvariables = [\"x\", \"f9\"]\n")),
        &["optimise.variables[1]", "`f9` is neither a pose coordinate"],
    );
    for key in ["step_mm", "step_deg"] {
        assert_error(
            &eval_text(&format!("{HEAD}[optimise]\n{key} = 1e-300\n")),
            &[&format!("optimise.{key}"), "expected at least 1e-6", "1e-300"],
        );
    }
    assert_error(
        &eval_text(&format!("{HEAD}[optimise]\nvariables = []\n")),
        &["optimise.variables", "at least one variable"],
    );
    // A budget past ten million is a slip too: 2⁶³ − 1 with tolerance 0 had run on silently.
    for budget in ["0", "-5", "2.5", "10000001", "9223372036854775807"] {
        assert_error(
            &eval_text(&format!("{HEAD}[optimise]\nmax_evaluations = {budget}\n")),
            &["optimise.max_evaluations", "expected a whole number from 1 to 10000000", budget],
        );
    }
    assert_error(
        &eval_text(&format!("{HEAD}[contact]\nthreshold_mm = 1e8\n")),
        &["contact.threshold_mm", "at most 10 mm", "count as touching"],
    );
    assert_error(
        &eval_text(&format!("{HEAD}[contact]\nmerge_mm = 1e8\n")),
        &["contact.merge_mm", "at most 100 mm", "merge into one"],
    );
    assert_error(
        &eval_text(&format!("{HEAD}[contact]\nthreshold_mm = -1\n")),
        &["contact.threshold_mm", "positive"],
    );
    assert_error(
        &eval_text("hand = \"../../hands/none.toml\"\nobject = \"../../objects/phone.toml\"\n"),
        &["none.toml"],
    );
    assert_error(&eval_text(&format!("{HEAD}[wrist\n")), &["bad.toml"]);
}

/// `eval --json` of grasp 1 with a materials file `name` of `pairs` (a, b, μ).
fn eval_grasp1_with_materials(name: &str, pairs: &[(&str, &str, f64)]) -> Output {
    let dir = tempfile::tempdir_in(root().join("starts")).expect("temp dir");
    let text: String = pairs
        .iter()
        .map(|(a, b, mu)| format!("[[pair]]\na = \"{a}\"\nb = \"{b}\"\nmu = {mu}\n"))
        .collect();
    std::fs::write(dir.path().join(name), text).expect("write");
    let grasp = dir.path().join("grasp.toml");
    let text = std::fs::read_to_string(root().join("starts/paper-barrett-1.toml")).expect("read");
    let text = text.replace("\"../", "\"../../");
    std::fs::write(&grasp, format!("materials = \"{name}\"\n{text}")).expect("write");
    grasp_opt(&["eval", grasp.to_str().expect("path"), "--json"])
}

/// A friction-table override with μ far outside the physical range (> 10) is used as given, with
/// a warning on stderr naming the materials file and the pair's field.
#[test]
fn an_implausible_mu_in_the_materials_file_warns() {
    let pairs = [("rubber", "wood", 1.5), ("rubber", "plastic", 50.0)];
    let out = eval_grasp1_with_materials("sticky.toml", &pairs);
    let j = json(&out);
    assert!(j["contacts"].as_array().expect("contacts").iter().all(|c| c["mu"] == 50.0), "{j}");
    let warnings = common::cli::warnings(&out);
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    for needle in ["sticky.toml", "pair[1].mu", "50", "physical range"] {
        assert!(warnings[0].contains(needle), "{needle:?} missing from {warnings:?}");
    }
}

/// A pair of the materials file that names an unknown material close to a known one (a
/// misspelling; names are case-sensitive) changes nothing, and says so; a pair of built-in
/// materials this grasp does not use (rubber on wood, for the Barrett on the plastic phone) and
/// a new material (ice) do not warn.
#[test]
fn a_misspelt_material_in_the_materials_file_warns() {
    let pairs = [
        ("rubber", "wood", 0.4),
        ("Rubber", "plastic", 0.1),
        ("rubber", "plastik", 0.2),
        ("rubber", "ice", 0.05),
    ];
    let out = eval_grasp1_with_materials("typo.toml", &pairs);
    let j = json(&out);
    let mu_as_built_in = j["contacts"].as_array().expect("contacts").iter().all(|c| c["mu"] == 1.0);
    assert!(mu_as_built_in, "rubber on plastic keeps its built-in μ: {j}");
    let warnings = common::cli::warnings(&out);
    assert_eq!(warnings.len(), 2, "{warnings:?}");
    let expected = [("pair[1]", "`Rubber`", "`rubber`?"), ("pair[2]", "`plastik`", "`plastic`?")];
    for (w, (field, name, meant)) in warnings.iter().zip(expected) {
        for needle in ["typo.toml", field, name, "did you mean", meant, "changes nothing"] {
            assert!(w.contains(needle), "{needle:?} missing from {w:?}");
        }
        // The case remark only where the names differ by case alone.
        assert_eq!(w.contains("case-sensitive"), name == "`Rubber`", "{w}");
    }
}

#[test]
fn an_open_mesh_warns_on_eval_not_only_on_info() {
    let dir = tempfile::tempdir_in(root().join("starts")).expect("temp dir");
    // The shipped box without its last triangle: an open mesh, loaded with the fallback.
    let mesh = std::fs::read_to_string(root().join("objects/box.obj")).expect("read");
    let mut lines: Vec<&str> = mesh.lines().collect();
    let last_face = lines.iter().rposition(|l| l.starts_with("f ")).expect("a face");
    lines.remove(last_face);
    std::fs::write(dir.path().join("open.obj"), lines.join("\n")).expect("write");
    let object = dir.path().join("open.toml");
    std::fs::write(
        &object,
        "mesh = \"open.obj\"\nlength_unit = \"mm\"\nmaterial = \"wood\"\nmass = 0.1\n",
    )
    .expect("write");
    let text = std::fs::read_to_string(root().join("starts/gripper-box.toml")).expect("read");
    let text = text
        .replace("\"../hands/", "\"../../hands/")
        .replace("\"../objects/box.toml\"", "\"open.toml\"");
    let grasp = dir.path().join("grasp.toml");
    std::fs::write(&grasp, text).expect("write");
    let out = grasp_opt(&["eval", grasp.to_str().expect("path")]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let warnings = common::cli::warnings(&out);
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    for needle in ["open.toml", "not a closed manifold", "convex hull"] {
        assert!(warnings[0].contains(needle), "{needle:?} missing from {warnings:?}");
    }
}

/// A seed the search cannot leave (grasp 1 with the palm 7 mm into the phone, or 200 mm off it)
/// ends with a line saying so and what to do; a seed it leaves does not.
#[test]
fn a_seed_the_search_cannot_leave_is_explained() {
    let dir = tempfile::tempdir_in(root().join("starts")).expect("temp dir");
    let text = std::fs::read_to_string(root().join("starts/paper-barrett-1.toml")).expect("read");
    let text = text.replace("\"../", "\"../../");
    for (z, advice) in [("10.0", "out of the object"), ("200.0", "closer to the object")] {
        let grasp = dir.path().join(format!("z{z}.toml"));
        let moved = text.replace("17.1832]", &format!("{z}]"));
        assert_ne!(moved, text, "the seed's z is where the test expects it");
        std::fs::write(&grasp, moved).expect("write");
        let out = grasp_opt(&["--start", grasp.to_str().expect("path"), "--max-evaluations", "20"]);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let stdout = String::from_utf8_lossy(&out.stdout);
        let note = stdout.lines().last().expect("output");
        for needle in ["stayed at the seed", "plus their distance from the seed", advice] {
            assert!(note.contains(needle), "{needle:?} missing from {note:?}");
        }
    }
    let out = grasp_opt(&["--start", "starts/paper-barrett-2.toml", "--max-evaluations", "20"]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(!stdout.contains("stayed at the seed") && !stdout.contains("without force closure"));
    // In 20 evaluations its moves along the handset's prism gain only rounding, and the note
    // says that instead; with the default budget it gains and there is no note.
    let j = json(&grasp_opt(&[
        "--start",
        "starts/paper-barrett-2.toml",
        "--max-evaluations",
        "20",
        "--json",
    ]));
    let note = j["note"].as_str().unwrap_or_default();
    assert!(
        note.starts_with(
            "no pose the search tried in its 20 evaluations (its budget) beat the seed by more \
             than rounding"
        ),
        "{note}"
    );
    let j = json(&grasp_opt(&["--start", "starts/paper-barrett-2.toml", "--json"]));
    assert!(j["note"].is_null(), "{}", j["note"]);
}

/// A search that touches but ends short of force closure says why: a flat objective (the
/// gripper's two jaws on the sphere span only 5 of 6 wrench dimensions, so the signed distance
/// is 0), a local optimum of the signed distance, or the evaluation budget (the DLR hand on the
/// phone from straight fingers, `tests/data/dlr-phone-straight.toml`, which reaches force
/// closure with neither budget).
#[test]
fn a_search_that_ends_without_force_closure_says_why() {
    let flat =
        "hull has only 5 of 6 dimensions): before force closure the cost is minus the signed \
                distance, which is 0 where the search ended, so it had no slope to follow there; \
                try --method";
    let local = "): it converged where the origin is nearest the hull";
    let budget = "): it stopped at its evaluation budget; try more evaluations (--max-evaluations)";
    // CMA-ES is told to try another --seed, not itself; a budget spent on a flat says both.
    let cma = "another --seed (CMA-ES draws other samples)";
    let flat_budget = "): it stopped at its evaluation budget; before force closure the cost is \
                       minus the signed distance, which is 0 where the search ended";
    let cases = [
        ("starts/gripper-sphere.toml", "400", "nelder-mead", [flat, "or another seed"]),
        (
            "tests/data/dlr-phone-straight.toml",
            "3000",
            "nelder-mead",
            ["outside the hull by", local],
        ),
        (
            "tests/data/dlr-phone-straight.toml",
            "30",
            "nelder-mead",
            ["outside the hull by", budget],
        ),
        ("tests/data/dlr-box-straight.toml", "400", "cma-es", [flat_budget, cma]),
    ];
    for (start, budget, method, needles) in cases {
        let args = ["--start", start, "--max-evaluations", budget, "--method", method];
        let out = grasp_opt(&args);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let stdout = String::from_utf8_lossy(&out.stdout);
        let note = stdout.lines().last().expect("output");
        assert!(note.starts_with("the search ended without force closure ("), "{note}");
        assert!(method == "nelder-mead" || !note.contains("--method cma-es"), "{note}");
        let j = json(&grasp_opt(&[&args[..], &["--json"]].concat()));
        assert_eq!(j["note"].as_str(), Some(note), "--json carries the same note");
        for needle in needles {
            assert!(
                note.contains(needle),
                "{start}, {budget} evaluations: {note:?} lacks {needle:?}"
            );
        }
    }
}

/// A force-closure seed that no pose the search tried beats says so: CMA-ES from grasp 2 (its
/// Gaussian samples tilt every line contact into a point) stays at ε 0.1504; Nelder–Mead, whose
/// first steps move one coordinate at a time, improves on it and gets no note.
#[test]
fn a_search_that_cannot_beat_its_seed_says_so() {
    let args = ["--start", "starts/paper-barrett-2.toml", "--method", "cma-es", "--json"];
    let j = json(&grasp_opt(&args));
    assert_eq!(j["initial"]["epsilon"], j["optimum"]["epsilon"], "{j}");
    let note = j["note"].as_str().unwrap_or_default();
    assert!(note.starts_with("no pose the search tried in its 400 evaluations"), "{note}");
    assert!(note.contains("--method nelder-mead (its first steps"), "{note}");
    assert!(note.contains("variables = [\"x\", \"y\", \"z\"]"), "{note}");
    // CMA-ES runs to its budget, and the note says so rather than calling the seed optimal.
    assert!(note.contains("in its 400 evaluations (its budget)"), "{note}");
    assert!(!note.contains("it is a local optimum"), "{note}");
    // A budget too small for Nelder–Mead's first simplex: the note says to give more.
    let args = ["--start", "starts/barrett-box.toml", "--max-evaluations", "3", "--json"];
    let j = json(&grasp_opt(&args));
    let note = j["note"].as_str().unwrap_or_default();
    assert!(note.contains("in its 3 evaluations (its budget)"), "{note}");
    assert!(note.contains("could tell whether the seed is a local optimum"), "{note}");
    assert!(note.contains("try more evaluations (--max-evaluations)"), "{note}");
    assert!(!note.contains("--method"), "{note}");
    // A tolerance that ends Nelder–Mead after its first simplex tells nothing of an optimum.
    let args = ["--start", "starts/barrett-box.toml", "--tolerance", "1e9", "--json"];
    let j = json(&grasp_opt(&args));
    let note = j["note"].as_str().unwrap_or_default();
    let first = "the search stopped (Solver converged) after its first simplex, 7 evaluations, \
                 before any step: its tolerance (1e9) ended it";
    assert!(note.starts_with(first), "{note}");
    // A seed of point contacts only is not told about alignment (the DLR hand on the phone).
    let args = ["--start", "starts/dlr-phone.toml", "--max-evaluations", "4", "--json"];
    let j = json(&grasp_opt(&args));
    let note = j["note"].as_str().unwrap_or_default();
    let points =
        j["initial"]["contacts"].as_array().expect("contacts").iter().all(|c| c["kind"] == "point");
    assert!(points, "{j}");
    assert!(
        note.contains("in its 4 evaluations (its budget)") && !note.contains("alignment"),
        "{note}"
    );
    // A budget of one evaluation, or a tolerance that ends CMA-ES at once, measures the seed
    // alone, and the note says so.
    for extra in [&["--max-evaluations", "1"][..], &["--method", "cma-es", "--tolerance", "1e9"]] {
        let args = [&["--start", "starts/barrett-box.toml", "--json"][..], extra].concat();
        let j = json(&grasp_opt(&args));
        let note = j["note"].as_str().unwrap_or_default();
        assert!(note.starts_with("the search measured only the seed ("), "{extra:?}: {j}");
    }
    // The gripper on the box moved along its jaws: a pose 6e-15 from the seed's ε is no gain, so
    // the optimum is the seed; its first simplex (the seed and one probe) agreed within the
    // tolerance, which ended the search there.
    let dir = tempfile::tempdir_in(root().join("starts")).expect("dir");
    let gripper = std::fs::read_to_string(root().join("starts/gripper-box.toml")).expect("read");
    let along = gripper
        .replace("variables = [\"x\", \"y\", \"z\", \"rx\", \"ry\", \"rz\"]", "variables = [\"x\"]")
        .replace("\"../", "\"../../");
    assert!(along.contains("variables = [\"x\"]"), "{along}");
    let start = dir.path().join("along.toml");
    std::fs::write(&start, along).expect("write");
    let j = json(&grasp_opt(&["--start", start.to_str().expect("utf-8"), "--json"]));
    let note = j["note"].as_str().unwrap_or_default();
    let first = "the search stopped (Solver converged) after its first simplex, 2 evaluations";
    assert!(note.starts_with(first), "{note}");
    assert_eq!(j["optimum_x"], serde_json::json!([0.0]), "{j}");
    assert_eq!(j["optimum"]["epsilon"], j["initial"]["epsilon"], "{j}");
    // Nelder–Mead from grasp 3 found a pose 2.5 mm away better by 1.3e-15 in ε (v 5 % lower): a
    // gain within rounding keeps the seed.
    let args = ["--start", "starts/paper-barrett-3.toml", "--max-evaluations", "60", "--json"];
    let j = json(&grasp_opt(&args));
    assert_eq!(
        j["optimum_x"],
        serde_json::json!([0.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
        "{}",
        j["optimum_x"]
    );
    assert_eq!(j["optimum"]["volume"], j["initial"]["volume"], "{j}");
    let j = json(&grasp_opt(&["--start", "starts/paper-barrett-2.toml", "--json"]));
    assert!(j["optimum"]["epsilon"].as_f64() > j["initial"]["epsilon"].as_f64(), "{j}");
    assert_eq!(j["note"], serde_json::Value::Null, "{j}");
}

/// `eval --json` tells how each finger's closing ended (the links that stopped it, its limit,
/// an unconverged search), and the text notes a search that ran out of samples (a gripper whose
/// jaws travel ±1e9 mm cannot cross that travel in 200 samples) and a finger that closed to its
/// limit without touching.
#[test]
fn eval_reports_how_each_finger_ended() {
    let v = json(&grasp_opt(&["eval", "starts/paper-barrett-1.toml", "--json"]));
    let fingers = v["fingers"].as_array().expect("fingers");
    assert_eq!(fingers.len(), 3, "{v}");
    for f in fingers {
        assert_eq!(f["unconverged"], false, "{f}");
        assert!(f["stopped_by"][0].as_str().is_some_and(|l| l.starts_with('F')), "{f}");
    }

    let dir = tempfile::tempdir_in(root().join("starts")).expect("dir");
    let gripper = std::fs::read_to_string(root().join("hands/gripper.toml")).expect("read");
    let long = gripper.replace("min = -45\n", "min = -1e9\n").replace("max = 45\n", "max = 1e9\n");
    assert_ne!(long, gripper);
    std::fs::write(dir.path().join("long.toml"), long).expect("write");
    let start = dir.path().join("start.toml");
    let text = "hand = \"long.toml\"\nobject = \"../../objects/box.toml\"\nlength_unit = \"mm\"\n\
                [wrist]\ntranslation = [0, 0, 65]\nrotate_deg = [[180, 0, 0]]\n";
    std::fs::write(&start, text).expect("write");
    let out = grasp_opt(&["eval", start.to_str().expect("utf-8")]);
    let shown = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(shown.contains("note: left jaw's search took its 200 clearance samples"), "{shown}");
    let v = json(&grasp_opt(&["eval", start.to_str().expect("utf-8"), "--json"]));
    assert_eq!(v["fingers"][0]["unconverged"], true, "{v}");

    // With straight fingers the DLR hand's thumb misses the box: JSON and a note say so.
    let out = grasp_opt(&["eval", "tests/data/dlr-box-straight.toml"]);
    let shown = String::from_utf8_lossy(&out.stdout);
    assert!(shown.contains("note: thumb closed to its limit without touching"), "{shown}");
    let v = json(&grasp_opt(&["eval", "tests/data/dlr-box-straight.toml", "--json"]));
    let fingers = v["fingers"].as_array().expect("fingers");
    let thumb = fingers.iter().find(|f| f["chain"] == "thumb").expect("thumb");
    assert_eq!(
        (&thumb["reached_limit"], &thumb["stopped_by"]),
        (&true.into(), &serde_json::json!([]))
    );
    assert!(fingers.iter().any(|f| f["reached_limit"] == false), "{v}");
}

/// A written optimum's DOFs read back to the same bits: the spread `barrett-can` optimises is
/// written in radians (its degrees in a comment; not every angle in radians is some double in
/// degrees times π/180, 0.45732657007263744 is not).
#[test]
fn a_written_optimums_dofs_read_back_exactly() {
    let dir = tempfile::tempdir_in(root().join("starts")).expect("dir");
    let out = dir.path().join("optimum.toml");
    let args = ["--start", "starts/barrett-can.toml", "--max-evaluations", "40", "--json"];
    let run = json(&grasp_opt(&[&args[..], &["--out", out.to_str().expect("utf-8")]].concat()));
    let again = json(&grasp_opt(&["eval", out.to_str().expect("utf-8"), "--json"]));
    let spread = run["optimum"]["dofs"]["spread"].as_f64().expect("spread");
    assert_ne!(spread, 0.0, "the search moved the spread");
    assert_eq!(again["dofs"]["spread"].as_f64(), Some(spread), "{}", again["dofs"]);

    // A DOF whose name is no bare TOML key is written quoted: `spread angle.1 = …` had been
    // invalid TOML, a dotted name read back as a table, and one with both quotes had been
    // written as a multi-line literal, which is no key. (`{:?}` quotes it as TOML does.)
    let name = "spread \"angle\".1 'b' \\c";
    let quoted = format!("{name:?}");
    let hand = std::fs::read_to_string(root().join("hands/barrett.toml")).expect("hand");
    std::fs::write(dir.path().join("hand.toml"), hand.replace("\"spread\"", &quoted))
        .expect("write");
    let start = std::fs::read_to_string(root().join("starts/barrett-can.toml")).expect("start");
    let start = start
        .replace("\"../hands/barrett.toml\"", "\"hand.toml\"")
        .replace("\"../objects/", "\"../../objects/")
        .replace("spread_deg = 0", &format!("{quoted} = 0"))
        .replace("\"spread\"]", &format!("{quoted}]"));
    let renamed = dir.path().join("renamed.toml");
    std::fs::write(&renamed, start).expect("write");
    let args = ["--start", renamed.to_str().expect("utf-8"), "--max-evaluations", "40", "--json"];
    let run = json(&grasp_opt(&[&args[..], &["--out", out.to_str().expect("utf-8")]].concat()));
    let again = json(&grasp_opt(&["eval", out.to_str().expect("utf-8"), "--json"]));
    assert_eq!(run["optimum"]["dofs"][name].as_f64(), Some(spread), "{run}");
    assert_eq!(again["dofs"][name].as_f64(), Some(spread), "{}", again["dofs"]);
}

/// Links that overlap at the located joints are reported: the Barrett hand 300 mm above the
/// phone closes every finger to its limit, where the distal links reach into the palm. A
/// grasp on the object reports none.
#[test]
fn eval_reports_links_that_overlap() {
    let path = "tests/data/barrett-phone-far.toml";
    let shown = success_text(&grasp_opt(&["eval", path]));
    assert!(shown.contains("note: links overlap"), "{shown}");
    assert!(shown.contains("`palm` and `F3 distal link`, by 15.43 mm"), "{shown}");
    let v = json(&grasp_opt(&["eval", path, "--json"]));
    let overlaps = v["link_overlaps"].as_array().expect("link_overlaps");
    assert_eq!(overlaps.len(), 3, "{v}");
    assert_eq!(overlaps[0]["links"], serde_json::json!(["palm", "F1 distal link"]));
    let depth = overlaps[0]["depth"].as_f64().expect("depth");
    assert!((depth - 0.01543).abs() < 1e-5, "{depth}");

    let v = json(&grasp_opt(&["eval", "starts/paper-barrett-2.toml", "--json"]));
    assert_eq!(v["link_overlaps"], serde_json::json!([]), "{v}");
}

/// A closing DOF shared by two chains with breakaway (the gripper's self-centring jaws) shows
/// each chain's stop where they differ: 5 mm off the box's centre, the jaws stop 10 mm apart.
/// JSON gives every finger's `stop`; the DOF reports the most closed.
#[test]
fn eval_shows_each_jaws_stop_of_a_shared_closing_dof() {
    let path = "tests/data/gripper-box-off-centre.toml";
    let shown = success_text(&grasp_opt(&["eval", path]));
    assert!(
        shown
            .contains("grip            19.900 mm  (stops: left jaw 9.900 mm, right jaw 19.900 mm)"),
        "{shown}"
    );
    let v = json(&grasp_opt(&["eval", path, "--json"]));
    let stops: Vec<f64> = v["fingers"]
        .as_array()
        .expect("fingers")
        .iter()
        .map(|f| f["stop"].as_f64().expect("stop"))
        .collect();
    assert_eq!(stops.len(), 2, "{v}");
    assert!((stops[1] - stops[0] - 0.010).abs() < 2e-6, "{stops:?}");
    assert_eq!(v["dofs"]["grip"].as_f64(), Some(stops[1]), "{v}");
    // Centred, the two stops are the same and the line shows the one value.
    let centred = grasp_opt(&["eval", "starts/gripper-box.toml"]);
    let shown = String::from_utf8_lossy(&centred.stdout);
    assert!(shown.contains("grip            14.900 mm\n"), "{shown}");
}

/// `eval` of every shipped start file prints no negative zero (a coordinate of -1e-17 mm is
/// "0.00", a normal's component "+0.000"), and the counts agree with their nouns.
#[test]
fn eval_prints_no_negative_zeros() {
    for entry in std::fs::read_dir(root().join("starts")).expect("starts") {
        let path = entry.expect("entry").path();
        if path.extension().is_none_or(|e| e != "toml") {
            continue;
        }
        let text = success_text(&grasp_opt(&["eval", path.to_str().expect("utf-8")]));
        for line in text.lines() {
            let negative_zero =
                line.split(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-')).any(|w| {
                    w.starts_with('-')
                        && w.len() > 1
                        && w[1..].chars().all(|c| c == '0' || c == '.')
                });
            assert!(!negative_zero, "{}: {line}", path.display());
            assert!(!line.contains("1 patches") && !line.contains(" 1 points"), "{line}");
        }
    }
}

/// A pose whose palm starts inside the object says that no contact is analysed and what the
/// DOF values shown are.
#[test]
fn an_infeasible_pose_says_what_its_values_are() {
    let dir = tempfile::tempdir_in(root().join("starts")).expect("dir");
    let text = std::fs::read_to_string(root().join("starts/barrett-can.toml")).expect("read");
    let inside = text
        .replace("translation = [0, 0, 117]", "translation = [0, 0, 0]")
        .replace("\"../", "\"../../");
    assert_ne!(inside, text);
    let start = dir.path().join("inside.toml");
    std::fs::write(&start, inside).expect("write");
    let shown = success_text(&grasp_opt(&["eval", start.to_str().expect("utf-8")]));
    let first = shown.lines().nth(1).unwrap_or_default();
    assert!(first.starts_with("infeasible: link `"), "{shown}");
    assert!(first.contains("(the pose is not analysed: the fingers are left open"), "{shown}");
    assert!(shown.contains("contacts (0 patches, 0 points):"), "{shown}");
    // The Barrett's fingers open at 0°, and no finger reports a stop.
    for f in ["f1", "f2", "f3"] {
        assert!(shown.contains(&format!("  {f:<12}     0.000°\n")), "{shown}");
    }
    let j = json(&grasp_opt(&["eval", start.to_str().expect("utf-8"), "--json"]));
    for f in j["fingers"].as_array().expect("fingers") {
        assert_eq!(f["stopped_by"], serde_json::json!([]), "{j}");
        assert_eq!(f["reached_limit"], false, "{j}");
    }
}

/// A finger that broke away names its joints where they stopped, as `--json`'s `joints` gives
/// them: grasp 1's f1 reads 139.970°, but its proximal joint stopped at 111.8° (a review read
/// the DOF value as the proximal angle). A finger that did not break away has no such line.
#[test]
fn broken_away_fingers_show_their_joints() {
    let text = success_text(&grasp_opt(&["eval", "starts/paper-barrett-1.toml"]));
    let e = json(&grasp_opt(&["eval", "starts/paper-barrett-1.toml", "--json"]));
    let joints = e["joints"][0].as_array().expect("F1's joints");
    let deg = |k: usize| joints[k].as_f64().expect("joint").to_degrees();
    let line = format!(
        "  F1 broke away: joints F1 spread {:.1}°, F1 proximal {:.1}°, F1 distal {:.1}°",
        deg(0),
        deg(1),
        deg(2)
    );
    assert!(text.contains(&line), "{line}\n{text}");
    assert!((deg(1) - 111.8).abs() < 0.05 && text.contains("  f1             139.970°"), "{text}");
    let gripper = success_text(&grasp_opt(&["eval", "starts/gripper-box.toml"]));
    assert!(!gripper.contains("broke away"), "{gripper}");
}
