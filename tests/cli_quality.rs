//! `grasp-opt quality`: JSON and table output, --cone-edges, and the user errors (status 2).

use std::path::{Path, PathBuf};

mod common;

fn run(args: &[&str]) -> (i32, String, String) {
    let out = common::cli::grasp_opt(args);
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// Writes `text` as `name` into a temporary directory and runs `quality --contacts` on it with
/// `args`; the code, stdout and the warnings on stderr.
fn quality_of(name: &str, text: &str, args: &[&str]) -> (i32, String, Vec<String>) {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), name, text);
    let out =
        common::cli::grasp_opt(&[&["quality", "--contacts", p.to_str().unwrap()], args].concat());
    let code = out.status.code().unwrap_or(-1);
    (code, String::from_utf8_lossy(&out.stdout).into_owned(), common::cli::warnings(&out))
}

fn example() -> String {
    format!("{}/examples/contacts-equator.json", env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn json_output() {
    let (code, out, err) = run(&["quality", "--contacts", &example(), "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("one JSON object");
    assert_eq!(v["force_closure"], true);
    assert!((v["epsilon"].as_f64().unwrap() - 0.275925).abs() < 1e-6);
    assert!((v["volume"].as_f64().unwrap() - 0.078880).abs() < 1e-6);
    assert!((v["signed_distance"].as_f64().unwrap() - 0.275925).abs() < 1e-6);
    assert_eq!(v["worst_wrench"].as_array().unwrap().len(), 6);
    assert!(v["facets"].as_u64().unwrap() > 0);
    assert_eq!(v["wrenches"], 24);
}

#[test]
fn table_output() {
    let (code, out, err) = run(&["quality", "--contacts", &example()]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("force closure    yes"), "{out}");
    assert!(out.contains("epsilon          0.275925"), "{out}");
    assert!(out.contains("volume           0.078880"), "{out}");
}

#[test]
fn cone_edges_override() {
    let (code, out, _) =
        run(&["quality", "--contacts", &example(), "--json", "--cone-edges", "16"]);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["wrenches"], 48);
    assert!(v["epsilon"].as_f64().unwrap() >= 0.275925 - 1e-9);
    let (code, _, err) = run(&["quality", "--contacts", &example(), "--cone-edges", "2"]);
    assert_eq!(code, 2, "{err}");
}

#[test]
fn not_force_closure() {
    let (code, out, _) = quality_of(
        "two.json",
        r#"{"contacts": [{"position": [1,0,0], "normal": [-1,0,0], "mu": 0.5},
                         {"position": [-1,0,0], "normal": [1,0,0], "mu": 0.5}]}"#,
        &["--json"],
    );
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["force_closure"], false);
    assert_eq!(v["epsilon"], 0.0);
    assert_eq!(v["volume"], 0.0);
    assert!(v["reason"].as_str().unwrap().contains("hull has only 5 of 6 dimensions"));
}

/// A friction coefficient far outside the physical range (μ > 10) is measured as given, with a
/// warning on stderr that names the file and the contact; a plausible one warns of nothing.
/// An empty list is an ordinary result, as `eval` reports a grasp that touches nothing.
#[test]
fn no_contacts_is_not_force_closure_with_its_reason() {
    let (code, out, warnings) = quality_of("none.json", r#"{"contacts": []}"#, &["--json"]);
    assert_eq!((code, warnings), (0, Vec::<String>::new()), "{out}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("one JSON object");
    assert_eq!(v["force_closure"], false);
    assert_eq!(v["reason"], "no contacts");
    assert_eq!((v["epsilon"].as_f64(), v["volume"].as_f64()), (Some(0.0), Some(0.0)));
    assert_eq!(v["wrenches"], 0);
}

#[test]
fn an_implausible_mu_warns_and_is_still_measured() {
    let (code, out, warnings) = quality_of(
        "sticky.json",
        r#"{"contacts": [{"position": [1, 0, 0], "normal": [-1, 0, 0], "mu": 0.5},
            {"position": [-0.5, 0.8660254037844386, 0], "normal": [0.5, -0.8660254037844386, 0], "mu": 1e6},
            {"position": [-0.5, -0.8660254037844387, 0], "normal": [0.5, 0.8660254037844387, 0], "mu": 10}]}"#,
        &["--json"],
    );
    assert_eq!(code, 0, "{warnings:?}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("one JSON object");
    assert_eq!(v["force_closure"], true, "{v}");
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    for needle in ["sticky.json", "contacts[1].mu", "1e6", "physical range"] {
        assert!(warnings[0].contains(needle), "{needle:?} missing from {warnings:?}");
    }
    let (code, _, err) = run(&["quality", "--contacts", &example()]);
    assert_eq!(code, 0);
    assert!(!err.contains("warning"), "{err}");
}

/// A torque radius far above the contacts' reach (torques next to nothing) is measured as given,
/// with a warning that names the file and the field; one of the object's size warns of nothing.
#[test]
fn a_huge_torque_radius_warns_and_is_still_measured() {
    let set = |rho: &str| {
        format!(
            r#"{{"torque_radius": {rho}, "contacts": [{{"position": [1, 0, 0], "normal": [-1, 0, 0], "mu": 0.5}},
            {{"position": [-1, 0, 0], "normal": [1, 0, 0], "mu": 0.5}}]}}"#
        )
    };
    let (code, out, warnings) = quality_of("rho.json", &set("1e4"), &["--json"]);
    assert_eq!(code, 0, "{warnings:?}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("one JSON object");
    assert_eq!(v["wrenches"], 16, "{v}");
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    for needle in ["rho.json", "torque_radius", "10000", "forces alone"] {
        assert!(warnings[0].contains(needle), "{needle:?} missing from {warnings:?}");
    }
    let (code, _, warnings) = quality_of("rho.json", &set("1000"), &["--json"]);
    assert_eq!((code, warnings.len()), (0, 0), "{warnings:?}");
    // Far below the reach, the torques dwarf the forces: measured, with a warning.
    let (code, _, warnings) = quality_of("rho.json", &set("1e-7"), &["--json"]);
    assert_eq!((code, warnings.len()), (0, 1), "{warnings:?}");
    for needle in ["rho.json", "torque_radius", "under 1e-6", "dwarf the forces"] {
        assert!(warnings[0].contains(needle), "{needle:?} missing from {warnings:?}");
    }
    let (code, _, warnings) = quality_of("rho.json", &set("1e-6"), &["--json"]);
    assert_eq!((code, warnings.len()), (0, 0), "{warnings:?}");
}

/// A torque origin far from every contact (ε then measures the grasp about that point) is
/// measured as given, with a warning; one inside the contacts' extent warns of nothing.
#[test]
fn a_far_torque_origin_warns_and_is_still_measured() {
    let set = |origin: &str| {
        format!(
            r#"{{"torque_origin": {origin}, "torque_radius": 1, "contacts": [{{"position": [1, 0, 0], "normal": [-1, 0, 0], "mu": 0.5}},
            {{"position": [-1, 0, 0], "normal": [1, 0, 0], "mu": 0.5}}]}}"#
        )
    };
    let (code, _, warnings) = quality_of("far.json", &set("[0, 0, 100]"), &["--json"]);
    assert_eq!((code, warnings.len()), (0, 1), "{warnings:?}");
    for needle in ["far.json", "torque_origin", "is 100 from", "over 10 times", "centre of mass"] {
        assert!(warnings[0].contains(needle), "{needle:?} missing from {warnings:?}");
    }
    let (code, _, warnings) = quality_of("far.json", &set("[0, 0, 5]"), &["--json"]);
    assert_eq!((code, warnings.len()), (0, 0), "{warnings:?}");
}

/// Contacts a whole 1e-200 from the torque origin: their distance is not squared to 0 (which
/// made the default torque radius an error that said "which is 0").
#[test]
fn a_tiny_but_nonzero_reach_is_not_zero() {
    let text = r#"{"contacts": [{"position": [1e-200, 0, 0], "normal": [-1, 0, 0], "mu": 0.5},
        {"position": [-1e-200, 0, 0], "normal": [1, 0, 0], "mu": 0.5}]}"#;
    let (code, out, warnings) = quality_of("tiny.json", text, &["--json"]);
    assert_eq!(code, 0, "{warnings:?}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("one JSON object");
    // Two antipodal contacts, as at any scale: a flat set.
    assert_eq!(v["reason"], "the wrenches' hull has only 5 of 6 dimensions", "{v}");
}

fn expect_error(name: &str, text: &str, needles: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), name, text);
    let (code, out, err) = run(&["quality", "--contacts", p.to_str().unwrap()]);
    assert_eq!(code, 2, "stdout {out} stderr {err}");
    assert!(err.contains(name), "no file name in {err}");
    for n in needles {
        assert!(err.contains(n), "{n:?} missing from {err}");
    }
}

#[test]
fn errors_exit_2_naming_file_and_field() {
    expect_error("bad.json", "{\"contacts\": [\n  {\"position\": [0,0,0],, }\n]}", &["line 2"]);
    expect_error(
        "zero.json",
        r#"{"contacts": [{"position": [1,0,0], "normal": [-1,0,0], "mu": 0.5}, {"position": [0,1,0], "normal": [0,0,0], "mu": 0.5}]}"#,
        &["contacts[1].normal", "too short to give a direction", "largest component is 0"],
    );
    expect_error(
        "tiny.json",
        r#"{"contacts": [{"position": [1,0,0], "normal": [-1e-300,0,0], "mu": 0.5}]}"#,
        &["contacts[0].normal", "too short", "largest component is -1e-300"],
    );
    expect_error(
        "mu.json",
        r#"{"contacts": [{"position": [1,0,0], "normal": [-1,0,0], "mu": -0.1}]}"#,
        &["contacts[0].mu"],
    );
    expect_error(
        "huge.json",
        r#"{"contacts": [{"position": [1,0,0], "normal": [-1,0,0], "mu": 1e7}]}"#,
        &["contacts[0].mu", "from 0 to 1e6"],
    );
    expect_error("missing.json", r#"{"torque_radius": 1}"#, &["contacts"]);
    expect_error(
        "edges.json",
        r#"{"cone_edges": 2, "contacts": [{"position": [1,0,0], "normal": [-1,0,0], "mu": 0.5}]}"#,
        &["cone_edges"],
    );
    expect_error(
        "rho.json",
        r#"{"torque_radius": 0, "contacts": [{"position": [1,0,0], "normal": [-1,0,0], "mu": 0.5}]}"#,
        &["torque_radius"],
    );
    expect_error(
        "typo.json",
        r#"{"contacts": [{"position": [1,0,0], "normal": [-1,0,0], "mu": 0.5, "tangnet": [0,1,0]}]}"#,
        &["contacts[0].tangnet", "unknown field"],
    );
    // A key that is not a plain name is shown as a JSON string: its space and control
    // character visible, not printed raw.
    expect_error(
        "odd-key.json",
        "{\"contacts\": [{\"position\": [1,0,0], \"normal\": [-1,0,0], \"mu\": 0.5, \" mu\\u001b[2J\": 1}]}",
        &["contacts[0].\" mu\\u001b[2J\"", "unknown field"],
    );
    let (code, _, err) = run(&["quality", "--contacts", "/nonexistent/contacts.json"]);
    assert_eq!(code, 2);
    assert!(err.contains("/nonexistent/contacts.json"));
}

#[test]
fn help_explains_options() {
    let (code, out, _) = run(&["quality", "--help"]);
    assert_eq!(code, 0);
    for s in ["--contacts", "--json", "--cone-edges", "default", "torque_radius"] {
        assert!(out.contains(s), "{s} missing from help");
    }
}

/// Torques are divided by ρ: a ρ far below the contacts' reach made the wrenches overflow (and
/// the set read as "0 dimensions"); it is an error naming the field.
#[test]
fn a_torque_radius_far_below_the_contacts_reach_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let contacts = r#""contacts": [{"position": [1,0,0], "normal": [-1,0,0], "mu": 0.5},
                      {"position": [-1,0,0], "normal": [1,0,0], "mu": 0.5}]"#;
    let tiny =
        write(dir.path(), "tiny.json", &format!(r#"{{"torque_radius": 1e-300, {contacts}}}"#));
    let (code, _, err) = run(&["quality", "--contacts", tiny.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("tiny.json") && err.contains("torque_radius"), "{err}");
    let small =
        write(dir.path(), "small.json", &format!(r#"{{"torque_radius": 1e-8, {contacts}}}"#));
    let (code, _, err) = run(&["quality", "--contacts", small.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
}

/// A key given twice in one object is an error at its line (serde_json alone keeps the last:
/// `"mu": 0.5, "mu": 0` measured with μ = 0); a byte-order mark before the JSON is not.
#[test]
fn a_key_given_twice_is_an_error() {
    let text = std::fs::read_to_string(example()).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let twice = text.replacen("\"mu\": 0.5", "\"mu\": 0.5, \"mu\": 0", 1);
    assert_ne!(twice, text, "the example has a μ of 0.5");
    let p = write(dir.path(), "twice.json", &twice);
    let (code, _, err) = run(&["quality", "--contacts", p.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    for w in ["twice.json", "invalid JSON at line", "the key `mu` is given twice"] {
        assert!(err.contains(w), "{w:?} missing from {err}");
    }
    let top = text.replacen('{', "{\"cone_edges\": 3, \"cone_edges\": 8,", 1);
    let p = write(dir.path(), "top.json", &top);
    let (code, _, err) = run(&["quality", "--contacts", p.to_str().unwrap()]);
    assert!(code == 2 && err.contains("`cone_edges` is given twice"), "{err}");
    let p = write(dir.path(), "bom.json", &format!("\u{feff}{text}"));
    let (code, out, err) = run(&["quality", "--contacts", p.to_str().unwrap()]);
    assert!(code == 0 && out.contains("epsilon          0.275925"), "{err}");
}
