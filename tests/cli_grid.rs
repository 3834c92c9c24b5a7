//! `grasp-opt grid`: skips infeasible points, its best is at least every grid point, CSV rows
//! that hold the exact values (so a reader of the CSV finds the same best point).

mod common;

use common::cli::{grasp1_grid, grasp_opt};
use grasp_opt::render::surface::GridTable;
use std::process::Output;

/// Runs `grasp-opt grid` around grasp 1 (`starts/paper-barrett-1.toml`) with `args`.
fn grid_from_grasp1(args: &[&str]) -> Output {
    grasp_opt(&[&["grid", "--start", "starts/paper-barrett-1.toml"], args].concat())
}

#[test]
fn grid_skips_infeasible_points_and_its_best_is_the_largest() {
    let csv = tempfile::NamedTempFile::new().expect("temp file");
    let csv_path = csv.path().to_str().expect("utf-8").to_string();
    let out = grasp1_grid(&csv_path, &["--json"]);
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    let points = j["points"].as_array().expect("points");
    assert_eq!(points.len(), 25);
    let infeasible: Vec<_> = points.iter().filter(|p| p["feasible"] == false).collect();
    assert!(!infeasible.is_empty(), "the grid should reach into the phone");
    // The shipped hand's links overlap at no grid point.
    assert!(points.iter().all(|p| p["link_overlaps"] == serde_json::json!([])), "{j}");
    for p in &infeasible {
        assert_eq!(p["epsilon"], 0.0);
        assert_eq!(p["force_closure"], false);
    }
    let best = j["best"]["epsilon"].as_f64().expect("best ε");
    assert_eq!(j["best"]["feasible"], true);
    for p in points {
        assert!(best >= p["epsilon"].as_f64().expect("ε"), "{p}");
    }
    // The seed (offset 0, 0) is a grid point, so the best is at least the seed.
    let seed = points.iter().find(|p| p["offset"] == serde_json::json!([0.0, 0.0])).expect("seed");
    assert!(best >= seed["epsilon"].as_f64().expect("ε") && best > 0.0);
    let text = std::fs::read_to_string(csv.path()).expect("csv");
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("x,y,feasible,force_closure,epsilon,volume,contacts,reason"));
    // Each row ends with its point's reason (empty for force closure), as in the JSON.
    for (line, p) in lines.zip(points) {
        let fields = grasp_opt::text::csv_fields(line).expect("fields");
        assert_eq!(fields.len(), 8, "{line}");
        assert_eq!(fields[7], p["reason"].as_str().unwrap_or(""), "{line}");
    }
    // Every number round-trips: each row is its JSON point to the last bit.
    let table = GridTable::parse(&text, csv.path()).expect("the CSV parses as a grid");
    for (row, p) in table.rows.iter().zip(points) {
        let offset: Vec<f64> =
            p["offset"].as_array().expect("offset").iter().map(|v| v.as_f64().unwrap()).collect();
        assert_eq!(row.offset, offset, "{p}");
        assert_eq!(row.epsilon, p["epsilon"].as_f64().unwrap(), "{p}");
        assert_eq!(row.volume, p["volume"].as_f64().unwrap(), "{p}");
    }
    // So the CSV's best (what `render --grid-csv` marks) is the grid's: grasp 1's row of the
    // grid ties in ε to 6 decimals at x = −30, 0 and +30 mm, and only the full values rank them.
    let best_row = &table.rows[table.best().expect("a best row")];
    assert_eq!(serde_json::json!(best_row.offset), j["best"]["offset"]);
}

#[test]
fn grid_rejects_bad_coordinates_with_status_2() {
    let out = grid_from_grasp1(&["--vary", "q"]);
    assert_eq!(out.status.code(), Some(2));
    let out = grid_from_grasp1(&["--vary", "x", "--step", "-1"]);
    assert_eq!(out.status.code(), Some(2));
}

/// `--step` and `--range` take one value for every varied coordinate or one per coordinate, so
/// a translation and a rotation can be stepped in their own units.
#[test]
fn grid_steps_each_coordinate_by_its_own_step() {
    let args = ["--vary", "x,rz", "--json"];
    let out =
        grid_from_grasp1(&[&args[..], &["--step", "0.01,0.05", "--range", "0.01,0.1"]].concat());
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    assert_eq!(j["step"], serde_json::json!([0.01, 0.05]), "{}", j["step"]);
    assert_eq!(j["range"], serde_json::json!([0.01, 0.1]), "{}", j["range"]);
    let points = j["points"].as_array().expect("points");
    assert_eq!(points.len(), 3 * 5);
    let xs: Vec<f64> = points.iter().map(|p| p["offset"][0].as_f64().expect("x")).collect();
    let rzs: Vec<f64> = points.iter().map(|p| p["offset"][1].as_f64().expect("rz")).collect();
    assert_eq!(xs.iter().cloned().fold(f64::MIN, f64::max), 0.01);
    assert_eq!(rzs.iter().cloned().fold(f64::MIN, f64::max), 0.1);
    assert!(rzs.contains(&0.05) && rzs.contains(&-0.05), "{rzs:?}");
    // One value stands for both; the default half-width is 6 steps of each coordinate.
    let out = grid_from_grasp1(&[&args[..], &["--step", "0.02,0.5", "--range", "0"]].concat());
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    assert_eq!(j["range"], serde_json::json!([0.0, 0.0]));
    assert_eq!(j["grid_points"], 1);
    // Three values for two coordinates is a usage error that says so.
    let out = grid_from_grasp1(&[&args[..], &["--step", "0.01,0.05,0.1"]].concat());
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--step has 3 values, and --vary names 2 coordinates"), "{err}");
    assert!(err.contains("Usage: grasp-opt grid"), "{err}");
    // A rotation step of a quarter turn or more is most likely degrees: a warning names the
    // radians that degree value means; the steps above give none.
    let out = grid_from_grasp1(&["--vary", "rz", "--step", "5", "--range", "5", "--json"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(err.contains("--step along rz is 5 rad (286°)") && err.contains("0.0873"), "{err}");
    let out = grid_from_grasp1(&[&args[..], &["--step", "0.01,0.05", "--range", "0"]].concat());
    assert!(out.stderr.is_empty(), "{}", String::from_utf8_lossy(&out.stderr));
    // With the default half-width (6 steps, 30 rad: past a turn) the range error follows the
    // warning, which says why.
    let out = grid_from_grasp1(&["--vary", "rz", "--step", "5"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    let (warning, error) = (err.find("rotation steps are in radians"), err.find("half-width"));
    assert!(warning.is_some() && warning < error, "{err}");
}

/// A hand whose fingers overlap (the Barrett's F2 moved onto F1's side of the palm): the grid's
/// best point says which links overlap there.
#[test]
fn grid_notes_links_that_overlap_at_its_best_point() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = tempfile::tempdir_in(root.join("starts")).expect("dir");
    let barrett = std::fs::read_to_string(root.join("hands/barrett.toml")).expect("read");
    let moved = barrett.replace(
        "base = { translation = [-25, 0, -1] }",
        "base = { translation = [15, 0, -1], rotate_deg = [[0, 180, 0]] }",
    );
    assert_ne!(moved, barrett);
    std::fs::write(dir.path().join("moved.toml"), moved).expect("write");
    let grasp1 = std::fs::read_to_string(root.join("starts/paper-barrett-1.toml")).expect("read");
    let start = grasp1
        .replace("\"../hands/barrett.toml\"", "\"moved.toml\"")
        .replace("\"../objects/", "\"../../objects/");
    let path = dir.path().join("start.toml");
    std::fs::write(&path, start).expect("write");
    let out = grasp_opt(&[
        "grid",
        "--start",
        path.to_str().expect("utf-8"),
        "--vary",
        "x",
        "--step",
        "0.01",
        "--range",
        "0",
    ]);
    let shown = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(shown.contains("note: links overlap at the best point"), "{shown}");
    assert!(shown.contains("`F1 proximal link` and `F2 proximal link`, by"), "{shown}");
}

/// Grid points whose ε differ only by rounding are tied: along x by 10 mm from grasp 1 the
/// point at −10 mm led the seed by 3e-15 in ε (v equal), and `grid` moved the grasp 10 mm for
/// nothing. Tied in ε and v, the point nearest the seed wins.
#[test]
fn grid_points_tied_to_rounding_go_to_the_nearest_the_seed() {
    let out = grid_from_grasp1(&["--vary", "x", "--step", "0.01", "--range", "0.02", "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    let points = j["points"].as_array().expect("points");
    let eps: Vec<f64> = points.iter().map(|p| p["epsilon"].as_f64().unwrap()).collect();
    let top = eps.iter().copied().fold(0.0, f64::max);
    let seed = points.iter().position(|p| p["offset"] == serde_json::json!([0.0])).unwrap();
    // The case this guards: another point within rounding of the seed, with no larger v.
    let tied: Vec<usize> = (0..eps.len()).filter(|&i| top - eps[i] <= 1e-9 * top).collect();
    assert!(tied.len() > 1 && tied.contains(&seed), "{eps:?}");
    assert_eq!(j["best"]["offset"], serde_json::json!([0.0]), "{}", j["best"]);
}

/// The table shows offsets with the decimals their step needs (a 1 µm step read "-0.00"
/// throughout), and `--vary` takes names with spaces around them.
#[test]
fn the_table_shows_fine_steps_and_vary_takes_spaces() {
    let out = grid_from_grasp1(&["--vary", "x, y", "--step", "1e-6,0.01", "--range", "2e-6,0.01"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    let rows: Vec<&str> = text.lines().skip(2).take(9).collect();
    let firsts: Vec<&str> = rows.iter().map(|r| r.split_whitespace().next().unwrap()).collect();
    assert_eq!(
        firsts,
        [
            "-0.0020", "-0.0020", "-0.0020", "-0.0010", "-0.0010", "-0.0010", "0.0000", "0.0000",
            "0.0000"
        ]
    );
    let seconds: Vec<&str> = rows.iter().map(|r| r.split_whitespace().nth(1).unwrap()).collect();
    assert_eq!(seconds[..3], ["-10.00", "0.00", "10.00"]);
}

/// `--out` writes the best point as a grasp file that says where it came from (the command and
/// the offset) and that `eval` measures as the grid did: grasp 3, 30 mm along x from grasp 1.
#[test]
fn out_writes_the_best_point_with_its_provenance() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("best.toml");
    let out = grid_from_grasp1(&[
        "--vary",
        "x",
        "--step",
        "0.03",
        "--range",
        "0.03",
        "--json",
        "--out",
        file.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(j["best"]["offset"], serde_json::json!([0.03]));
    let text = std::fs::read_to_string(&file).unwrap();
    let first = text.lines().next().unwrap();
    assert!(
        first.contains("--start starts/paper-barrett-1.toml --vary x --step 0.03 --range 0.03")
            && first.contains("at x = +30.00 mm from the seed"),
        "{first}"
    );
    let eval = grasp_opt(&["eval", file.to_str().unwrap(), "--json"]);
    let e: serde_json::Value = serde_json::from_slice(&eval.stdout).unwrap();
    let (grid_eps, eval_eps) = (j["best"]["epsilon"].as_f64(), e["epsilon"].as_f64());
    assert!((grid_eps.unwrap() - eval_eps.unwrap()).abs() < 1e-12, "{grid_eps:?} {eval_eps:?}");
}
