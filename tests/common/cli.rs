//! Running the `grasp-opt` binary from the crate root, and reading its JSON output.

use std::process::{Command, Output};

/// Runs `grasp-opt` with `args` from the crate root (where the shipped `hands/`, `objects/` and
/// `starts/` are).
pub fn grasp_opt(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_grasp-opt"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(args)
        .output()
        .expect("runs grasp-opt")
}

/// The stdout of a run that must have succeeded, parsed as one JSON value.
pub fn success_json(out: &Output) -> serde_json::Value {
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("one JSON value")
}

/// The stdout of a run that must have succeeded, as text.
pub fn success_text(out: &Output) -> String {
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// The warnings a run printed on stderr (its `warning: …` lines).
pub fn warnings(out: &Output) -> Vec<String> {
    let err = String::from_utf8_lossy(&out.stderr);
    err.lines().filter(|l| l.starts_with("warning: ")).map(str::to_string).collect()
}

/// A 5 × 5 grid over x, y around grasp 1 (0.03 m steps, ±0.06 m), written as CSV to `csv`, with
/// `extra` arguments; the run must succeed.
pub fn grasp1_grid(csv: &str, extra: &[&str]) -> Output {
    let mut args = vec![
        "grid",
        "--start",
        "starts/paper-barrett-1.toml",
        "--vary",
        "x,y",
        "--step",
        "0.03",
        "--range",
        "0.06",
        "--csv",
        csv,
    ];
    args.extend_from_slice(extra);
    let out = grasp_opt(&args);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    out
}
