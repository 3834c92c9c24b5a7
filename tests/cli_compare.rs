//! `grasp-opt compare --json`: one row per hand with the table's fields.

mod common;

use common::cli::{grasp_opt, success_json};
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

#[test]
fn compare_rejects_zero_starts() {
    let out = compare(&[
        "--object",
        "objects/box.toml",
        "--hands",
        "hands/gripper.toml",
        "--starts",
        "0",
    ]);
    assert_eq!(out.status.code(), Some(2));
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
