//! `grasp-opt compare --json`: one row per hand with the table's fields.

mod common;

use common::cli::{grasp_opt, success_json};
use std::path::Path;
use std::process::Output;

/// Runs `grasp-opt compare` with `args` from the crate root.
fn compare(args: &[&str]) -> Output {
    grasp_opt(&[&["compare"], args].concat())
}

/// Runs `grasp-opt compare` with `args` (which include `--json`), checks it succeeds, and
/// parses its output.
fn compare_json(args: &[&str]) -> serde_json::Value {
    success_json(&compare(args))
}

/// An object file in `dir` for the shipped box's mesh made of `material`.
fn box_of(dir: &Path, material: &str) -> std::path::PathBuf {
    let object = dir.join(format!("{material}-box.toml"));
    let mesh = Path::new(env!("CARGO_MANIFEST_DIR")).join("objects/box.obj");
    let text = format!(
        "mesh = {:?}\nlength_unit = \"mm\"\nmaterial = {material:?}\ndensity = 700.0\n",
        mesh.display().to_string()
    );
    std::fs::write(&object, text).expect("object file");
    object
}

#[test]
fn compare_json_has_the_table_fields() {
    let j = compare_json(&[
        "--object",
        "objects/box.toml",
        "--hands",
        "hands/gripper.toml",
        "hands/barrett.toml",
        "--starts",
        "2",
        "--max-evaluations",
        "30",
        "--json",
    ]);
    let hands = j["hands"].as_array().expect("hands");
    assert_eq!(hands.len(), 2);
    for h in hands {
        for f in ["best_epsilon", "median_epsilon", "best_volume", "closure_fraction", "time_s"] {
            assert!(h[f].as_f64().is_some(), "{f} missing in {h}");
        }
        assert!(h["hand"].as_str().is_some());
        assert!(h["evaluations"].as_u64().expect("evaluations") >= 2);
        assert_eq!(h["runs"].as_array().expect("runs").len(), 2);
        assert!(h["best_epsilon"].as_f64() >= h["median_epsilon"].as_f64());
    }
}

/// `best v` is over the optima that are force closure: the DLR hand on the phone reaches none
/// in 4 short runs, though its optima's hulls have a volume (the row read 0.0367).
#[test]
fn best_volume_counts_only_force_closure_optima() {
    let j = compare_json(&[
        "--object",
        "objects/phone.toml",
        "--hands",
        "hands/dlr.toml",
        "hands/barrett.toml",
        "--starts",
        "4",
        "--max-evaluations",
        "60",
        "--json",
    ]);
    let hands = j["hands"].as_array().expect("hands");
    let mut some_open_volume = false;
    for h in hands {
        let runs = h["runs"].as_array().expect("runs");
        let closure = |r: &&serde_json::Value| r["force_closure"] == true;
        let volume = |r: &serde_json::Value| r["volume"].as_f64().expect("volume");
        let best = runs.iter().filter(closure).map(volume).fold(0.0, f64::max);
        assert_eq!(h["best_volume"].as_f64(), Some(best), "{h}");
        some_open_volume |= runs.iter().any(|r| !closure(&r) && volume(r) > best);
    }
    assert!(some_open_volume, "no run without force closure had a larger volume: {j}");
}

/// Warm and cold contact search give the same optimiser runs: every located grasp along each
/// run is the same, or the Nelder–Mead paths part. The DLR hand's fingertips pass close by the
/// box's and the phone's edges on these paths: a warm start once jumped over such a near miss
/// that the new pose turned into a contact (a finger closed through to its limit), a link
/// crawling past an edge ran out of samples at a point that depended on the search, and (the
/// DLR hand's 6 seeds on the box) a warm step from the certified part jumped over its own first
/// probe, a near miss ahead that the new pose turned into a graze of the thumb.
#[test]
fn warm_and_cold_contact_search_give_the_same_runs() {
    let dlr_and_barrett = ["hands/dlr.toml", "hands/barrett.toml"];
    let cases = [
        ("objects/box.toml", &dlr_and_barrett[..], 8),
        ("objects/phone.toml", &dlr_and_barrett[..], 8),
        ("objects/can.toml", &dlr_and_barrett[..], 8),
        ("objects/sphere.toml", &dlr_and_barrett[..], 8),
        ("objects/box.toml", &dlr_and_barrett[..1], 6),
    ];
    for (object, hands, starts) in cases {
        let runs = |search: &str| {
            let starts = starts.to_string();
            let mut args = vec!["--object", object, "--hands"];
            args.extend(hands);
            args.extend([
                "--starts",
                &starts,
                "--max-evaluations",
                "200",
                "--contact-search",
                search,
                "--json",
            ]);
            let j = compare_json(&args);
            assert_eq!(j["contact_search"], search);
            let hands = j["hands"].as_array().expect("hands").clone();
            hands
                .iter()
                .flat_map(|h| h["runs"].as_array().expect("runs").clone())
                .map(|r| (r["epsilon"].as_f64(), r["volume"].as_f64(), r["evaluations"].as_u64()))
                .collect::<Vec<_>>()
        };
        let (warm, cold) = (runs("warm"), runs("cold"));
        assert_eq!(warm.len(), hands.len() * starts);
        assert_eq!(warm, cold, "{object}, {starts} seeds");
    }
}

#[test]
fn compare_rejects_zero_and_negative_starts() {
    for (starts, words) in
        [("0", "from 1 to 1000, found `0`"), ("-1", "from 1 to 1000, found `-1`")]
    {
        let out = compare(&[
            "--object",
            "objects/box.toml",
            "--hands",
            "hands/gripper.toml",
            "--starts",
            starts,
        ]);
        assert_eq!(out.status.code(), Some(2));
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("--starts") && err.contains(words), "{err}");
    }
}

/// Two hand files of the same name (variants of one design) are told apart in the table by
/// their files, and the columns stay aligned.
#[test]
fn hands_of_the_same_name_show_their_files() {
    let dir = tempfile::tempdir().unwrap();
    let copy = dir.path().join("barrett-variant.toml");
    std::fs::copy("hands/barrett.toml", &copy).unwrap();
    let copy_s = copy.to_str().unwrap();
    let args = ["--object", "objects/box.toml", "--starts", "1", "--max-evaluations", "5"];
    let out = compare(
        &[&args[..], &["--hands", "hands/barrett.toml", "hands/gripper.toml", copy_s]].concat(),
    );
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    let lines: Vec<&str> = text.lines().collect();
    assert!(lines[1].starts_with("Barrett BH8 (hands/barrett.toml) "), "{text}");
    assert!(lines[2].starts_with("parallel gripper "), "{text}");
    assert!(lines[3].starts_with(&format!("Barrett BH8 ({copy_s}) ")), "{text}");
    let ends: Vec<usize> = lines[..4].iter().map(|l| l.chars().count()).collect();
    assert!(ends.windows(2).all(|w| w[0] == w[1]), "aligned columns: {text}");
}

/// `--out-dir` says so when no hand reached force closure, so nothing was written.
#[test]
fn out_dir_warns_when_nothing_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("best");
    let out = compare(&[
        "--object",
        "objects/phone.toml",
        "--hands",
        "hands/dlr.toml",
        "--starts",
        "1",
        "--max-evaluations",
        "1",
        "--out-dir",
        out_dir.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("no hand reached force closure: no grasp written to"), "{err}");
    assert_eq!(std::fs::read_dir(&out_dir).unwrap().count(), 0);
}

/// A hand file given twice to `--hands` would make two identical rows: an argument error
/// (status 2) that names the file, however it is spelled.
#[test]
fn compare_rejects_a_repeated_hand() {
    for again in ["hands/barrett.toml", "./hands/barrett.toml"] {
        let out = compare(&[
            "--object",
            "objects/box.toml",
            "--hands",
            "hands/barrett.toml",
            "hands/gripper.toml",
            again,
            "--starts",
            "1",
        ]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{again}: {err}");
        assert!(err.contains("hands/barrett.toml") && err.contains("twice"), "{again}: {err}");
        assert!(out.stdout.is_empty(), "{again}");
    }
}

/// A hand that reaches force closure from no seed says why, in the JSON row and under the
/// table: the most common reason among its optima. The gripper's two pads on a frictionless box
/// can push only along one axis, so it never closes.
#[test]
fn a_hand_without_force_closure_says_why() {
    let dir = tempfile::tempdir().expect("temp dir");
    let object = box_of(dir.path(), "frictionless");
    let object = object.to_str().expect("UTF-8 path");
    let args = ["--object", object, "--hands", "hands/gripper.toml", "--starts", "3"];
    let args = [&args[..], &["--max-evaluations", "20"]].concat();
    let j = compare_json(&[&args[..], &["--json"]].concat());
    let row = &j["hands"][0];
    assert_eq!(row["closure_fraction"].as_f64(), Some(0.0), "{row}");
    let reason = row["no_closure"]["reason"].as_str().expect("a reason");
    // Frictionless pads push along one axis only: a flat wrench set.
    assert_eq!(reason, "the wrenches' hull has fewer than 6 dimensions", "{row}");
    let seeds = row["no_closure"]["seeds"].as_u64().expect("a count");
    let runs = row["runs"].as_array().expect("runs");
    assert!(runs.iter().all(|r| r["reason"].as_str().is_some()), "{row}");
    let alike = runs.iter().filter(|r| r["reason"].as_str() == Some(reason)).count();
    assert!(seeds >= 1 && seeds as usize == alike, "{row}");
    assert!(runs
        .iter()
        .all(|r| runs.iter().filter(|o| o["reason"] == r["reason"]).count() <= alike));
    let out = compare(&args);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let note = format!(
        "no seed reached force closure; the most common reason ({seeds} of 3 optima): {reason}; \
         try --method cma-es"
    );
    assert!(text.contains(&note), "{text}");
    // A hand that closes has no such note.
    let j = compare_json(&[
        "--object",
        "objects/box.toml",
        "--hands",
        "hands/gripper.toml",
        "--starts",
        "2",
        "--max-evaluations",
        "20",
        "--json",
    ]);
    assert!(j["hands"][0]["no_closure"].is_null(), "{}", j["hands"][0]);
}

/// The hand-aware seeds: on the box, every shipped hand reaches force closure from at least one
/// of six seeds, even with a small evaluation budget.
#[test]
fn every_hand_reaches_force_closure_on_the_box() {
    let j = compare_json(&[
        "--object",
        "objects/box.toml",
        "--hands",
        "hands/barrett.toml",
        "hands/dlr.toml",
        "hands/gripper.toml",
        "--starts",
        "6",
        "--max-evaluations",
        "80",
        "--json",
    ]);
    let hands = j["hands"].as_array().expect("hands");
    assert_eq!(hands.len(), 3);
    for h in hands {
        let runs = h["runs"].as_array().expect("runs");
        assert!(
            runs.iter().any(|r| r["force_closure"].as_bool() == Some(true)),
            "{} never reaches force closure: {}",
            h["hand"],
            serde_json::to_string(runs).unwrap_or_default()
        );
        assert!(h["closure_fraction"].as_f64().expect("fraction") > 0.0);
    }
}

/// The DLR hand's default pre-shape (flexions at 70°, hands/dlr.toml) lets its thumb oppose its
/// fingers: on the box it reaches force closure from most of six seeds (with straight fingers it
/// reached it from one).
#[test]
fn dlr_preshape_closes_on_the_box_from_most_seeds() {
    let j = compare_json(&[
        "--object",
        "objects/box.toml",
        "--hands",
        "hands/dlr.toml",
        "--starts",
        "6",
        "--max-evaluations",
        "200",
        "--json",
    ]);
    let fraction = j["hands"][0]["closure_fraction"].as_f64().expect("fraction");
    assert!(fraction >= 4.0 / 6.0, "closure from {fraction} of the seeds");
    assert!(j["hands"][0]["median_epsilon"].as_f64().expect("median") > 0.0);
}

/// `--materials` replaces the built-in μ: the Barrett's rubber on wood at μ 0.3 instead of 1.0
/// gives a smaller best ε from the same seeds; a table without the pair a hand needs is an error.
#[test]
fn compare_takes_a_friction_table() {
    let dir = tempfile::tempdir().expect("temp dir");
    let table = dir.path().join("slip.toml");
    std::fs::write(&table, "[[pair]]\na = \"rubber\"\nb = \"wood\"\nmu = 0.3\n").expect("write");
    let table = table.to_str().expect("UTF-8 path");
    let args = ["--object", "objects/box.toml", "--hands", "hands/barrett.toml", "--starts", "2"];
    let args = [&args[..], &["--max-evaluations", "40", "--json"]].concat();
    let builtin = compare_json(&args);
    let slippery = compare_json(&[&args[..], &["--materials", table]].concat());
    assert_eq!(slippery["materials"].as_str(), Some(table));
    let best = |j: &serde_json::Value| j["hands"][0]["best_epsilon"].as_f64().expect("best ε");
    assert!(best(&slippery) < 0.5 * best(&builtin), "{} vs {}", best(&slippery), best(&builtin));

    // The gripper's pads are rubber and its palm metal: a table that makes the box a material
    // with no pair for metal fails before any optimisation.
    let object = box_of(dir.path(), "cork");
    let cork = dir.path().join("cork.toml");
    std::fs::write(&cork, "[[pair]]\na = \"rubber\"\nb = \"cork\"\nmu = 0.8\n").expect("write");
    let out = compare(&[
        "--object",
        object.to_str().expect("path"),
        "--hands",
        "hands/gripper.toml",
        "--materials",
        cork.to_str().expect("path"),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("no μ for `metal`") && err.contains("`cork`"), "{err}");
    // The error names the materials file, where the pair goes.
    let named = format!("the built-in one with {}", cork.display());
    assert!(err.contains(&named), "{err}");
    assert!(err.contains(&format!("add a [[pair]] for them to {}", cork.display())), "{err}");
}

/// A seed's walk to where the open hand clears the object takes steps scaled to the object, so
/// a 10 km object settles in a few hundred evaluations (with 10 mm steps it took a million, and
/// a 1000 km one over two minutes; found by fuzzing).
#[test]
fn seeds_settle_in_bounded_steps_on_a_huge_object() {
    let dir = tempfile::tempdir().expect("dir");
    let mesh = dir.path().join("tetra.obj");
    let km = 1e7; // 10 km in mm
    std::fs::write(
        &mesh,
        format!(
            "v 0 0 0\nv {km} 0 0\nv 0 {km} 0\nv 0 0 {km}\nf 1 3 2\nf 1 2 4\nf 2 3 4\nf 1 4 3\n"
        ),
    )
    .expect("mesh");
    let object = dir.path().join("tetra.toml");
    std::fs::write(
        &object,
        "mesh = \"tetra.obj\"\nlength_unit = \"mm\"\nmaterial = \"wood\"\nmass = 1\n",
    )
    .expect("object");
    let j = compare_json(&[
        "--object",
        object.to_str().expect("utf-8"),
        "--hands",
        "hands/gripper.toml",
        "--starts",
        "2",
        "--max-evaluations",
        "1",
        "--json",
    ]);
    let evaluations = j["hands"][0]["evaluations"].as_u64().expect("evaluations");
    assert!((2..=2 * 600).contains(&evaluations), "{evaluations} evaluations");
}

/// `--with-dofs` adds each hand's non-closing DOFs to the wrist pose: the Barrett's spread, the
/// DLR hand's abductions and flexions, none for the gripper (whose runs are then the same as
/// without it), and the Barrett's runs change.
#[test]
fn with_dofs_optimises_each_hands_non_closing_dofs() {
    let run = |extra: &[&str]| {
        let mut args = vec!["--object", "objects/box.toml", "--hands", "hands/barrett.toml"];
        args.extend(["hands/dlr.toml", "hands/gripper.toml", "--starts", "2"]);
        args.extend(["--max-evaluations", "40", "--json"]);
        args.extend_from_slice(extra);
        compare_json(&args)
    };
    let (plain, with) = (run(&[]), run(&["--with-dofs"]));
    assert_eq!(plain["with_dofs"], false);
    assert_eq!(with["with_dofs"], true);
    let pose = ["x", "y", "z", "rx", "ry", "rz"];
    let names = |j: &serde_json::Value, h: usize| -> Vec<String> {
        let v = j["hands"][h]["variables"].as_array().expect("variables");
        v.iter().map(|n| n.as_str().expect("name").to_string()).collect()
    };
    for h in 0..3 {
        assert_eq!(names(&plain, h), pose, "hand {h} without --with-dofs");
    }
    assert_eq!(names(&with, 0), [&pose[..], &["spread"]].concat());
    let dlr = names(&with, 1);
    assert_eq!(dlr.len(), 6 + 8, "{dlr:?}");
    assert!(dlr.iter().all(|n| !n.ends_with("_curl")), "closing DOFs are not variables: {dlr:?}");
    assert_eq!(names(&with, 2), pose, "the gripper's one DOF closes it");
    let runs = |j: &serde_json::Value, h: usize| {
        let mut r = j["hands"][h]["runs"].clone();
        for run in r.as_array_mut().expect("runs") {
            run.as_object_mut().expect("run").remove("elapsed_s");
        }
        r
    };
    assert_eq!(runs(&with, 2), runs(&plain, 2), "the gripper has nothing more to optimise");
    assert_ne!(runs(&with, 0), runs(&plain, 0), "the Barrett's spread is optimised too");
    // Each run gives its optimum's DOFs: the spread stays at its default 0 without --with-dofs.
    let spread =
        |j: &serde_json::Value, s: usize| j["hands"][0]["runs"][s]["dofs"]["spread"].as_f64();
    for s in 0..2 {
        assert_eq!(spread(&plain, s), Some(0.0));
        assert!(spread(&with, s).is_some_and(|v| (0.0..=std::f64::consts::PI).contains(&v)));
    }
    assert!((0..2).any(|s| spread(&with, s) != Some(0.0)), "the search moved the spread");
}

/// `--out-dir` writes each hand's best grasp as a grasp file that `eval` reads back to the same
/// ε, named after its hand file (a second hand file of that name gets `-2`), in a directory it
/// creates; every run reports its optimum's pose.
#[test]
fn out_dir_writes_each_hands_best_grasp() {
    let dir = tempfile::tempdir().unwrap();
    let copy = dir.path().join("copy");
    std::fs::create_dir(&copy).unwrap();
    let gripper_copy = copy.join("gripper.toml");
    std::fs::copy("hands/gripper.toml", &gripper_copy).unwrap();
    let out = dir.path().join("best/grasps");
    let out_text = out.to_str().unwrap();
    let j = compare_json(&[
        "--object",
        "objects/box.toml",
        "--hands",
        "hands/gripper.toml",
        gripper_copy.to_str().unwrap(),
        "--starts",
        "2",
        "--max-evaluations",
        "30",
        "--out-dir",
        out_text,
        "--json",
    ]);
    let hands = j["hands"].as_array().expect("hands");
    let names = ["gripper.toml", "gripper-2.toml"];
    for (h, name) in hands.iter().zip(names) {
        assert!(h["closure_fraction"].as_f64().unwrap() > 0.0, "{h}");
        let file = h["grasp_file"].as_str().expect("a grasp file");
        assert_eq!(Path::new(file), out.join(name));
        let eval = success_json(&grasp_opt(&["eval", file, "--json"]));
        assert_eq!(eval["force_closure"], true, "{eval}");
        let (got, best) = (eval["epsilon"].as_f64().unwrap(), h["best_epsilon"].as_f64().unwrap());
        assert!((got - best).abs() <= 1e-9 * best, "eval {got} against compare's best {best}");
        for run in h["runs"].as_array().unwrap() {
            for key in ["translation", "rotation_vector"] {
                assert_eq!(run["pose"][key].as_array().map(Vec::len), Some(3), "{run}");
            }
        }
    }
}

/// `--out-dir` that is a file, or that would put a best grasp over its hand file, is refused
/// before any work (exit 2), and nothing is written.
#[test]
fn out_dir_refuses_a_file_and_replacing_an_input() {
    let args = |dir: &str| {
        compare(&[
            "--object",
            "objects/box.toml",
            "--hands",
            "hands/gripper.toml",
            "--out-dir",
            dir,
        ])
    };
    let out = args("README.md");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("--out-dir README.md is a file"), "{err}");
    let before = std::fs::read("hands/gripper.toml").unwrap();
    let out = args("hands");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("the hand file") && err.contains("replace"), "{err}");
    assert_eq!(std::fs::read("hands/gripper.toml").unwrap(), before);
}

/// A hand whose fingers overlap when open (the Barrett's F2 moved onto F1's side of the palm)
/// warns on loading, and `compare` names the links that overlap at each optimum (JSON) and at a
/// hand's best grasp (the table's note). The shipped hands' optima have none.
#[test]
fn compare_reports_links_that_overlap() {
    let dir = tempfile::tempdir().expect("dir");
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let barrett = std::fs::read_to_string(root.join("hands/barrett.toml")).expect("read");
    let moved = barrett.replace(
        "base = { translation = [-25, 0, -1] }",
        "base = { translation = [15, 0, -1], rotate_deg = [[0, 180, 0]] }",
    );
    assert_ne!(moved, barrett);
    let hand = dir.path().join("moved.toml");
    std::fs::write(&hand, moved).expect("write");
    let hand = hand.to_str().expect("utf-8");
    let args = ["--object", "objects/box.toml", "--starts", "2", "--max-evaluations", "30"];
    let out = compare(&[&args[..], &["--hands", hand]].concat());
    let (shown, warned) =
        (String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "{warned}");
    assert!(warned.contains("links overlap with the fingers open"), "{warned}");
    assert!(warned.contains("`F1 proximal link` and `F2 proximal link`, by 15.00 mm"), "{warned}");
    assert!(shown.contains("Barrett BH8: links overlap at its best grasp (seed_index"), "{shown}");
    assert!(shown.contains("`F1 proximal link` and `F2 proximal link`, by"), "{shown}");

    let j = compare_json(&[&args[..], &["--hands", hand, "hands/barrett.toml", "--json"]].concat());
    let overlaps = |h: usize| -> Vec<usize> {
        let runs = j["hands"][h]["runs"].as_array().expect("runs");
        runs.iter().map(|r| r["link_overlaps"].as_array().expect("link_overlaps").len()).collect()
    };
    assert!(overlaps(0).iter().all(|&n| n > 0), "{j}");
    assert_eq!(overlaps(1), vec![0, 0], "{j}");
}

/// A hand whose jaw sits 1000 km off the palm (a joint's `d` of 1e9 in a file in mm) loads with
/// a warning naming the link, and compare's seeds settle in a bounded number of steps (the
/// back-off search had taken a step of 10 mm per evaluation, and ran for minutes).
#[test]
fn a_far_link_warns_and_its_seeds_settle_quickly() {
    let dir = tempfile::tempdir().expect("dir");
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let gripper = std::fs::read_to_string(root.join("hands/gripper.toml")).expect("gripper");
    let slide = "name = \"left slide\"\ntype = \"prismatic\"\n";
    assert_eq!(gripper.matches(slide).count(), 1);
    let hand = dir.path().join("far.toml");
    std::fs::write(&hand, gripper.replace(slide, &format!("{slide}d = 1e9\n"))).expect("write");
    let hand = hand.to_str().expect("utf-8");
    let args = ["--object", "objects/box.toml", "--hands", hand, "--starts", "1"];
    let out = compare(&[&args[..], &["--max-evaluations", "1", "--json"]].concat());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("link `left pad` reaches 1e6 m from the palm"), "{stderr}");
    let j = success_json(&out);
    let evaluations = j["hands"][0]["evaluations"].as_u64().expect("evaluations");
    assert!(evaluations <= 1100, "{evaluations} evaluations");
    // A piece placed far off in its link's frame warns too (its vertices are measured).
    let pad = "center = [-40, 0, -5]";
    assert_eq!(gripper.matches(pad).count(), 1);
    let hand = dir.path().join("far-piece.toml");
    std::fs::write(&hand, gripper.replace(pad, "center = [-400000000, 0, -5]")).expect("write");
    let out = grasp_opt(&["info", hand.to_str().expect("utf-8")]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("link `left pad` reaches 4e5 m from the palm"), "{stdout}");
}
