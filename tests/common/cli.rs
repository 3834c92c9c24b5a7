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

/// The warnings a run printed on stderr (its `warning: …` lines).
pub fn warnings(out: &Output) -> Vec<String> {
    let err = String::from_utf8_lossy(&out.stderr);
    err.lines().filter(|l| l.starts_with("warning: ")).map(str::to_string).collect()
}
