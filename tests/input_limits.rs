//! Input that is well-formed but out of any sensible range, contradictory or incomplete: each is an
//! error that names the file and field (or the flag), with exit status 2 and no panic. Found by a
//! black-box review that fed the CLI huge numbers, duplicates and missing friction pairs.

mod common;

use common::cli::{grasp_opt, success_json};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A grasp file in `dir` for the Barrett on the box, with `extra` appended and `[dofs]` lines
/// `dofs`.
fn grasp_file(dir: &Path, name: &str, wrist: &str, dofs: &str, extra: &str) -> PathBuf {
    let text = format!(
        "hand = {:?}\nobject = {:?}\nlength_unit = \"mm\"\n{extra}\n[wrist]\n{wrist}\n\n[dofs]\n{dofs}\n",
        root().join("hands/barrett.toml"),
        root().join("objects/box.toml"),
    );
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

const WRIST: &str = "translation = [0, 0, 52]\nrotate_deg = [[180, 0, 0]]";

/// Runs `args`, expects exit status 2 with every one of `words` on stderr and no panic.
fn fails(args: &[&str], words: &[&str]) {
    let out = grasp_opt(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: stderr {err}");
    assert!(!err.contains("panicked"), "{args:?}: {err}");
    for w in words {
        assert!(err.contains(w), "{args:?}: stderr lacks `{w}`: {err}");
    }
}

#[test]
fn huge_numbers_in_files_are_errors_not_panics() {
    let dir = tempfile::tempdir().unwrap();
    let far = grasp_file(dir.path(), "far.toml", "translation = [1e158, 0, 0]", "", "");
    fails(&["eval", far.to_str().unwrap()], &["far.toml", "wrist.translation[0]", "at most 1e9"]);

    let phone = std::fs::read_to_string(root().join("objects/phone.off")).unwrap();
    let mut lines: Vec<String> = phone.lines().map(str::to_string).collect();
    let first_vertex = lines.iter().position(|l| l.split_whitespace().count() == 3).unwrap() + 1;
    lines[first_vertex] = "1e200 0 0".into();
    std::fs::write(dir.path().join("huge.off"), lines.join("\n")).unwrap();
    let object = dir.path().join("huge.toml");
    std::fs::write(&object, "mesh = \"huge.off\"\nmaterial = \"plastic\"\nmass = 0.5\n").unwrap();
    fails(&["info", object.to_str().unwrap()], &["huge.off", "line 4", "at most 1e9", "1e200"]);

    let contacts = dir.path().join("c.json");
    std::fs::write(
        &contacts,
        r#"{"torque_origin": [1e300, 0, 0], "contacts": [{"position": [0,0,0], "normal": [1,0,0], "mu": 1}]}"#,
    )
    .unwrap();
    fails(&["quality", "--contacts", contacts.to_str().unwrap()], &["torque_origin", "1e9"]);
}

#[test]
fn a_grid_beyond_a_hands_neighbourhood_is_refused() {
    let start = "starts/paper-barrett-1.toml";
    fails(&["grid", "--start", start, "--vary", "x", "--step", "1e155"], &["--range", "10 m"]);
    fails(&["grid", "--start", start, "--vary", "rx", "--step", "1e300"], &["--range", "one turn"]);
    fails(&["grid", "--start", start, "--vary", "x", "--step", "1", "--range", "11"], &["10 m"]);
}

#[test]
fn cone_edges_have_one_limit_everywhere() {
    let dir = tempfile::tempdir().unwrap();
    let contacts = dir.path().join("c.json");
    let set = |edges: usize| {
        format!(
            r#"{{"cone_edges": {edges}, "contacts": [{{"position": [0,0,0], "normal": [1,0,0], "mu": 1}}]}}"#
        )
    };
    std::fs::write(&contacts, set(65)).unwrap();
    fails(
        &["quality", "--contacts", contacts.to_str().unwrap()],
        &["cone_edges", "from 3 to 64, found 65"],
    );
    // 8.0 is read as 8 (some JSON writers give every number a fraction); 8.5 is not whole.
    let quality = |edges: &str| {
        let text = set(8)
            .replace("\"cone_edges\": 8", &format!("\"cone_edges\": {edges}"))
            .replace("[0,0,0]", "[1,0,0]");
        std::fs::write(&contacts, text).unwrap();
        grasp_opt(&["quality", "--contacts", contacts.to_str().unwrap(), "--json"])
    };
    assert_eq!(success_json(&quality("8.0"))["wrenches"], 8);
    let out = quality("8.5");
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("from 3 to 64, found 8.5"));
    std::fs::write(&contacts, set(8)).unwrap();
    fails(
        &["quality", "--contacts", contacts.to_str().unwrap(), "--cone-edges", "65"],
        &["from 3 to 64, found 65", "Usage: grasp-opt quality"],
    );
    let grasp = grasp_file(dir.path(), "g.toml", WRIST, "", "[contact]\ncone_edges = 65\n");
    fails(&["eval", grasp.to_str().unwrap()], &["contact.cone_edges", "3 to 64"]);
    // A fraction is told the range too (it had read "a whole number ≥ 0, found 8.5").
    let grasp = grasp_file(dir.path(), "g.toml", WRIST, "", "[contact]\ncone_edges = 8.5\n");
    fails(&["eval", grasp.to_str().unwrap()], &["contact.cone_edges", "from 3 to 64, found 8.5"]);
}

#[test]
fn compare_and_the_main_job_refuse_runaway_settings() {
    let (object, hand) = ("objects/box.toml", "hands/gripper.toml");
    for budget in ["10000001", "18446744073709551615"] {
        let start = ["--start", "starts/gripper-box.toml", "--max-evaluations", budget];
        fails(&start, &["--max-evaluations", "from 1 to 10000000"]);
        let compare = ["compare", "--object", object, "--hands", hand, "--max-evaluations", budget];
        fails(&compare, &["--max-evaluations", "from 1 to 10000000"]);
    }
    fails(&["compare", "--object", object, "--hands", hand, "--starts", "1001"], &["--starts"]);
    fails(
        &["compare", "--object", object, "--hands", hand, "--max-evaluations", "0"],
        &["--max-evaluations"],
    );
    let start = "starts/barrett-box.toml";
    fails(&["--start", start, "--max-evaluations", "0"], &["--max-evaluations"]);
    fails(&["--start", start, "--tolerance", "-0.5"], &["--tolerance", "from 0"]);
    // A tolerance of 0 is allowed: the run stops on its budget alone.
    let budget_only =
        grasp_opt(&["--start", start, "--tolerance", "0", "--max-evaluations", "30", "--json"]);
    assert_eq!(success_json(&budget_only)["evaluations"], 30);
    let dir = tempfile::tempdir().unwrap();
    let huge_step = grasp_file(dir.path(), "s.toml", WRIST, "", "[optimise]\nstep_mm = 1e6\n");
    fails(&["--start", huge_step.to_str().unwrap()], &["optimise.step_mm", "at most 10000"]);
    fails(
        &["compare", "--object", object, "--hands", hand, "--standoff-mm", "20000"],
        &["--standoff-mm", "0 to 10000"],
    );
    // A seed counts, it does not measure: the 1e9 limit on numbers does not apply to it.
    let big_seed =
        grasp_file(dir.path(), "seed.toml", WRIST, "", "[optimise]\nseed = 4000000000\n");
    let out = grasp_opt(&["eval", big_seed.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    // A float too large to be exact says so, not that it is no whole number.
    let float_seed = grasp_file(dir.path(), "f.toml", WRIST, "", "[optimise]\nseed = 1e20\n");
    fails(
        &["eval", float_seed.to_str().unwrap()],
        &["optimise.seed", "1e20", "not exact", "write it as an integer"],
    );
}

#[test]
fn dofs_variables_and_names_are_given_once() {
    let dir = tempfile::tempdir().unwrap();
    let g = grasp_file(dir.path(), "a.toml", WRIST, "spread_deg = 0\nspread = 0.1", "");
    fails(
        &["eval", g.to_str().unwrap()],
        &["dofs.spread", "set twice, by `spread` and `spread_deg`", "give it once"],
    );
    let g = grasp_file(dir.path(), "b.toml", WRIST, "f1_deg = 30", "");
    fails(&["eval", g.to_str().unwrap()], &["dofs.f1_deg", "closing DOF"]);
    let g = grasp_file(dir.path(), "c.toml", WRIST, "", "[optimise]\nvariables = [\"x\", \"x\"]\n");
    fails(&["eval", g.to_str().unwrap()], &["optimise.variables[1]", "twice"]);
    let g = grasp_file(dir.path(), "d.toml", WRIST, "spread_deg = 500", "");
    fails(&["eval", g.to_str().unwrap()], &["dofs.spread_deg", "500°", "[0, 180]°"]);

    let barrett = std::fs::read_to_string(root().join("hands/barrett.toml")).unwrap();
    for (from, to, words) in [
        ("name = \"F2\"", "name = \"F1\"", ["chains[1].name", "chain `F1` is defined twice"]),
        (
            "name = \"F2 distal link\"",
            "name = \"F1 distal link\"",
            ["chains[1].links[1].name", "link `F1 distal link` is defined twice"],
        ),
        // A DOF a start file's `variables` could not name apart from the wrist's coordinate.
        ("name = \"spread\"", "name = \"rz\"", ["dofs[0].name", "`rz` is a wrist pose coordinate"]),
        // A DOF a grasp file's [dofs] could not name apart from another in degrees.
        ("name = \"spread\"", "name = \"spread_deg\"", ["dofs[0].name", "ends in `_deg`"]),
        // Joints that allow their DOF no common range: the message says which allows what.
        (
            "name = \"F1 spread\"",
            "name = \"F1 spread\"\noffset_deg = -200",
            [
                "joint `F1 spread` of chain `F1` allows 200.0000° to 380.0000°",
                "joint `F2 spread` of chain `F2` allows 0.0000° to 180.0000°",
            ],
        ),
    ] {
        assert_eq!(barrett.matches(from).count(), 1, "{from}");
        let hand = dir.path().join("hand.toml");
        std::fs::write(&hand, barrett.replacen(from, to, 1)).unwrap();
        fails(&["info", hand.to_str().unwrap()], &words);
    }
}

#[test]
fn friction_pairs_are_complete_and_set_once() {
    let dir = tempfile::tempdir().unwrap();
    let barrett = std::fs::read_to_string(root().join("hands/barrett.toml")).unwrap();
    // The palm of ice: the materials file knows ice only against rubber, the box is wood.
    let palm = barrett.find("[palm]").unwrap();
    let ice = format!("{}[palm]\nmaterial = \"ice\"{}", &barrett[..palm], &barrett[palm + 6..]);
    std::fs::write(dir.path().join("ice.toml"), ice).unwrap();
    let pair =
        |a: &str, b: &str, mu: f64| format!("[[pair]]\na = \"{a}\"\nb = \"{b}\"\nmu = {mu}\n");
    std::fs::write(dir.path().join("m.toml"), pair("rubber", "ice", 0.1)).unwrap();
    let g = dir.path().join("g.toml");
    let text = format!(
        "hand = \"ice.toml\"\nobject = {:?}\nmaterials = \"m.toml\"\nlength_unit = \"mm\"\n[wrist]\n{WRIST}\n",
        root().join("objects/box.toml")
    );
    std::fs::write(&g, text).unwrap();
    fails(&["eval", g.to_str().unwrap()], &["g.toml", "`materials`", "`ice`", "`wood`"]);

    let twice = pair("rubber", "wood", 0.3) + &pair("wood", "rubber", 0.9);
    std::fs::write(dir.path().join("m.toml"), twice).unwrap();
    fails(
        &["info", "--materials", dir.path().join("m.toml").to_str().unwrap(), "hands/barrett.toml"],
        &["pair[1]", "already set"],
    );
}

#[test]
fn missing_files_name_the_field_that_refers_to_them() {
    let dir = tempfile::tempdir().unwrap();
    let g = dir.path().join("g.toml");
    std::fs::write(&g, "hand = \"nosuch.toml\"\nobject = \"nosuch-object.toml\"\n").unwrap();
    fails(
        &["eval", g.to_str().unwrap()],
        &["g.toml", "field `hand`", "nosuch.toml", "cannot read"],
    );
    fails(&["info", "starts/barrett-box.toml"], &["grasp or start file", "grasp-opt eval"]);
}

#[test]
fn render_writes_only_inside_its_directory() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("pictures");
    let out_s = out.to_str().unwrap();
    let grasp = "starts/paper-barrett-1.toml";
    fails(&["render", grasp, "--out", out_s, "--prefix", "../escape"], &["--prefix"]);
    fails(&["render", grasp, "--out", out_s, "--prefix", ""], &["--prefix is empty"]);
    let file = dir.path().join("a-file");
    std::fs::write(&file, "").unwrap();
    fails(&["render", grasp, "--out", file.to_str().unwrap()], &["is a file"]);
}

/// A file `render` would write that is one of its inputs (the grasp file, the object's mesh, the
/// grid CSV) is refused before anything is written, and the input is left as it was.
#[test]
fn render_does_not_replace_its_inputs() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let out = d.to_str().unwrap();
    let unchanged = |p: &Path, before: &[u8]| {
        assert_eq!(std::fs::read(p).unwrap(), before, "{} was changed", p.display());
        assert!(!d.join("grasp-views.png").exists(), "pictures written before the refusal");
    };
    // A grasp file named like an export.
    let grasp = grasp_file(d, "scene.mtl", WRIST, "", "");
    let before = std::fs::read(&grasp).unwrap();
    fails(&["render", grasp.to_str().unwrap(), "--out", out], &["scene.mtl", "grasp file"]);
    unchanged(&grasp, &before);
    // An object whose mesh is `scene.obj` in the output directory.
    std::fs::copy(root().join("objects/box.obj"), d.join("scene.obj")).unwrap();
    let object = d.join("box.toml");
    std::fs::write(&object, "mesh = \"scene.obj\"\nmaterial = \"wood\"\nmass = 0.2\n").unwrap();
    let text = std::fs::read_to_string(&grasp).unwrap();
    let other = d.join("g.toml");
    let object_line = format!("object = {:?}", root().join("objects/box.toml"));
    std::fs::write(&other, text.replace(&object_line, &format!("object = {object:?}"))).unwrap();
    let mesh = std::fs::read(d.join("scene.obj")).unwrap();
    fails(&["render", other.to_str().unwrap(), "--out", out], &["scene.obj", "mesh file"]);
    unchanged(&d.join("scene.obj"), &mesh);
    // A grid CSV named like the surface picture; with --prefix the names differ and it renders.
    let grid = d.join("surface.png");
    let header = "x,feasible,force_closure,epsilon,volume,contacts";
    std::fs::write(&grid, format!("{header}\n0,true,true,0.1,0.2,3\n0.01,true,true,0.2,0.3,3\n"))
        .unwrap();
    let csv = std::fs::read(&grid).unwrap();
    fails(&["render", "--grid-csv", grid.to_str().unwrap(), "--out", out], &["grid CSV"]);
    unchanged(&grid, &csv);
    let ok =
        grasp_opt(&["render", "--grid-csv", grid.to_str().unwrap(), "--out", out, "--prefix", "p"]);
    assert!(ok.status.success(), "{}", String::from_utf8_lossy(&ok.stderr));
    assert_eq!(std::fs::read(&grid).unwrap(), csv);
}

#[test]
fn grid_csv_for_render_has_pose_coordinates_and_counts() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("g.csv");
    let header = "feasible,force_closure,epsilon,volume,contacts";
    let out = dir.path().join("pictures");
    for (text, words) in [
        (format!("foo,{header}\n0,true,true,0.1,0.2,3\n"), ["line 1", "`foo`"]),
        (format!("x,{header}\n0,true,true,0.1,0.2,abc\n"), ["line 2", "`abc`"]),
        (format!("x,x,{header}\n0,0,true,true,0.1,0.2,3\n"), ["line 1", "`x` is given twice"]),
        (format!("x,y,z,{header}\n0,0,0,true,true,0.1,0.2,3\n"), ["line 1", "needs 1 or 2"]),
    ] {
        std::fs::write(&csv, text).unwrap();
        // With a grasp too: the CSV is refused before any picture of the grasp is written.
        let args = ["render", "starts/paper-barrett-1.toml", "--grid-csv", csv.to_str().unwrap()];
        fails(&[&args[..], &["--out", out.to_str().unwrap()]].concat(), &words);
        assert!(!out.exists(), "{words:?}: pictures written before the CSV was refused");
    }
}

#[test]
fn a_grid_without_force_closure_has_no_best_point() {
    // 300 mm above the box: no finger reaches it anywhere on this small grid.
    let dir = tempfile::tempdir().unwrap();
    let g = grasp_file(
        dir.path(),
        "g.toml",
        "translation = [0, 0, 352]\nrotate_deg = [[180, 0, 0]]",
        "",
        "",
    );
    let args = [
        "grid",
        "--start",
        g.to_str().unwrap(),
        "--vary",
        "x",
        "--step",
        "0.01",
        "--range",
        "0.02",
    ];
    let out = grasp_opt(&args);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("best: none (no grid point reaches force closure)"), "{text}");
    // With --out the table is printed and no grasp file written, with a warning: valid input,
    // exit status 0.
    let to = dir.path().join("best.toml");
    let out = grasp_opt(&[&args[..], &["--out", to.to_str().unwrap()]].concat());
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stderr).contains("warning: no grid point"));
    assert!(String::from_utf8_lossy(&out.stdout).contains("best: none"));
    assert!(String::from_utf8_lossy(&out.stderr).contains("nothing written"));
    assert!(!to.exists());
}

#[test]
fn broken_mesh_files_say_what_is_wrong() {
    let dir = tempfile::tempdir().unwrap();
    let object = |mesh: &str| {
        let p = dir.path().join(format!("{mesh}.toml"));
        std::fs::write(&p, format!("mesh = {mesh:?}\nmaterial = \"metal\"\nmass = 1\n")).unwrap();
        p
    };
    // A binary STL whose header declares 1000 triangles but holds one.
    let mut stl = vec![0u8; 80];
    stl.extend_from_slice(&1000u32.to_le_bytes());
    stl.extend_from_slice(&[0u8; 50]);
    std::fs::write(dir.path().join("short.stl"), &stl).unwrap();
    let p = object("short.stl");
    fails(&["info", p.to_str().unwrap()], &["short.stl", "declares 1000 triangles", "134 bytes"]);
    std::fs::write(dir.path().join("empty.stl"), b"").unwrap();
    let p = object("empty.stl");
    fails(&["info", p.to_str().unwrap()], &["empty.stl", "empty file"]);
    std::fs::write(dir.path().join("mesh"), b"").unwrap();
    let p = object("mesh");
    fails(&["info", p.to_str().unwrap()], &["no extension", ".obj, .stl or .off"]);
}

#[test]
fn a_closing_dof_shared_by_chains_closes_them_all_the_same_way() {
    let dir = tempfile::tempdir().unwrap();
    let gripper = std::fs::read_to_string(root().join("hands/gripper.toml")).unwrap();
    let closing = "closing = { dof = \"grip\", direction = \"+\" }";
    assert_eq!(gripper.matches(closing).count(), 2);
    let right = gripper.rfind(closing).unwrap();
    let write = |name: &str, text: String| {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    let flipped = format!(
        "{}closing = {{ dof = \"grip\", direction = \"-\" }}{}",
        &gripper[..right],
        &gripper[right + closing.len()..]
    );
    let p = write("flipped.toml", flipped);
    fails(&["info", p.to_str().unwrap()], &["chains[1].closing", "`left jaw`", "the same way"]);
    let unclosed = format!("{}{}", &gripper[..right], &gripper[right + closing.len()..]);
    let p = write("unclosed.toml", unclosed);
    fails(&["info", p.to_str().unwrap()], &["chains[1].joints", "`right slide`", "`grip`"]);
}

/// Every command reports a standard output it cannot write (a full disk: Linux's `/dev/full`)
/// as an error with exit status 2, not a panic; a closed pipe (`| head`) ends it quietly.
#[cfg(target_os = "linux")]
#[test]
fn an_unwritable_standard_output_is_an_error_and_a_closed_pipe_is_not() {
    use std::process::{Command, Stdio};
    let dir = tempfile::tempdir().unwrap();
    let pics = dir.path().join("pics");
    let commands: [&[&str]; 9] = [
        &["--help"],
        &["grid", "--help"],
        &["info", "hands/gripper.toml"],
        &["eval", "starts/gripper-box.toml"],
        &["eval", "--json", "starts/gripper-box.toml"],
        &[
            "grid",
            "--start",
            "starts/gripper-box.toml",
            "--vary",
            "x",
            "--step",
            "0.005",
            "--range",
            "0.005",
        ],
        &["--start", "starts/gripper-box.toml", "--max-evaluations", "5"],
        &[
            "compare",
            "--object",
            "objects/box.toml",
            "--hands",
            "hands/gripper.toml",
            "--starts",
            "1",
            "--max-evaluations",
            "5",
        ],
        &[
            "render",
            "starts/gripper-box.toml",
            "--composites",
            "--size",
            "64x64",
            "--out",
            pics.to_str().unwrap(),
        ],
    ];
    let run = |args: &[&str], stdout: Stdio| {
        Command::new(env!("CARGO_BIN_EXE_grasp-opt"))
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .args(args)
            .stdout(stdout)
            .stderr(Stdio::piped())
            .output()
            .expect("runs grasp-opt")
    };
    for args in commands {
        let full = std::fs::OpenOptions::new().write(true).open("/dev/full").unwrap();
        let out = run(args, Stdio::from(full));
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.starts_with("error: cannot write to standard output"), "{args:?}: {err}");
        // A pipe whose reader has gone: the write fails with a broken pipe.
        let mut child = Command::new(env!("CARGO_BIN_EXE_grasp-opt"))
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("runs grasp-opt");
        drop(child.stdout.take());
        let out = child.wait_with_output().expect("waits");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "{args:?}: {err}");
        assert!(err.is_empty(), "{args:?}: {err}");
    }
}

/// Output files are checked before the work: one that would replace the start file, its hand,
/// object or mesh file (also through a symbolic or a hard link), two outputs naming one file (however
/// spelled), a missing directory, a parent that is a file, a directory or a trailing separator
/// are errors (exit 2) that leave the inputs as they were.
#[cfg(unix)]
#[test]
fn outputs_that_would_replace_inputs_or_cannot_be_written_are_refused_first() {
    let dir = tempfile::tempdir_in(root().join("starts")).unwrap();
    let copy = |from: &str, to: &str, edit: &dyn Fn(String) -> String| {
        let text = std::fs::read_to_string(root().join(from)).unwrap();
        std::fs::write(dir.path().join(to), edit(text)).unwrap();
        dir.path().join(to)
    };
    // The start file, its object and its mesh are copies in `dir`: a check that failed could
    // only overwrite those.
    let mesh = copy("objects/box.obj", "box.obj", &|t| t);
    let object = copy("objects/box.toml", "box.toml", &|t| t);
    let start = copy("starts/gripper-box.toml", "copy.toml", &|t| {
        t.replace("\"../hands/", "\"../../hands/")
            .replace("\"../objects/box.toml\"", "\"box.toml\"")
    });
    let link = dir.path().join("link.toml");
    std::os::unix::fs::symlink(&start, &link).unwrap();
    let hard_link = dir.path().join("hard-link.toml");
    std::fs::hard_link(&object, &hard_link).unwrap();
    let inputs = [&start, &object, &mesh];
    let before: Vec<Vec<u8>> = inputs.iter().map(|p| std::fs::read(p).unwrap()).collect();
    let s = start.to_str().unwrap();
    let respelled = dir.path().join("../").join(dir.path().file_name().unwrap()).join("copy.toml");
    let csv = dir.path().join("g.csv");
    let missing = dir.path().join("no-such-dir/x.toml");
    let under_a_file = start.join("x.toml");
    let trailing = format!("{}/", dir.path().join("new-dir").display());
    let d = dir.path().to_str().unwrap();
    let cases: [(Vec<&str>, &[&str]); 12] = [
        (vec!["--start", s, "--out", s], &["--out", "is the start file", "choose another file"]),
        (vec!["--start", s, "--out", hard_link.to_str().unwrap()], &["is the object file"]),
        (vec!["--start", s, "--out", respelled.to_str().unwrap()], &["is the start file"]),
        (vec!["--start", s, "--out", link.to_str().unwrap()], &["is the start file"]),
        (vec!["--start", link.to_str().unwrap(), "--out", s], &["is the start file"]),
        (vec!["--start", s, "--out", "hands/gripper.toml"], &["is the hand file"]),
        (vec!["--start", s, "--out", mesh.to_str().unwrap()], &["is the object's mesh file"]),
        (
            vec![
                "grid",
                "--start",
                s,
                "--vary",
                "x",
                "--csv",
                csv.to_str().unwrap(),
                "--out",
                csv.to_str().unwrap(),
            ],
            &["--csv and --out both name"],
        ),
        (
            vec!["grid", "--start", s, "--vary", "x", "--csv", missing.to_str().unwrap()],
            &["does not exist"],
        ),
        (vec!["--start", s, "--out", under_a_file.to_str().unwrap()], &["is not a directory"]),
        (vec!["--start", s, "--out", d], &["is a directory"]),
        (vec!["--start", s, "--out", &trailing], &["ends in a path separator"]),
    ];
    for (args, words) in cases {
        fails(&args, words);
        for (p, b) in inputs.iter().zip(&before) {
            assert_eq!(&std::fs::read(p).unwrap(), b, "{args:?} changed {}", p.display());
        }
        assert!(!csv.exists(), "{args:?} wrote before refusing");
    }
}

/// A hand's link mesh (`mesh = "pad.obj"`) is an input like the object's mesh: the main job's
/// `--out`, grid's `--csv` and `--out`, and render's exports that would write over it are
/// refused before any work, naming it, and it is left as it was (all four had overwritten it,
/// exit 0, so the hand no longer loaded; found by a review).
#[test]
fn no_output_replaces_a_hands_link_mesh() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cube =
        "v -5 -5 -5\nv 5 -5 -5\nv 5 5 -5\nv -5 5 -5\nv -5 -5 5\nv 5 -5 5\nv 5 5 5\nv -5 5 5\n\
                f 1 2 3\n";
    for mesh in ["pad.obj", "scene.obj"] {
        std::fs::write(d.join(mesh), cube).unwrap();
    }
    let gripper = std::fs::read_to_string(root().join("hands/gripper.toml")).unwrap();
    let pad = |mesh: &str| {
        let hand = gripper.replacen("box = [60, 20, 10]", &format!("mesh = {mesh:?}"), 1);
        assert_ne!(hand, gripper);
        hand
    };
    std::fs::write(d.join("hand.toml"), pad("pad.obj")).unwrap();
    std::fs::write(d.join("scene-hand.toml"), pad("scene.obj")).unwrap();
    let grasp = |name: &str, hand: &str| {
        let text = format!(
            "hand = {hand:?}\nobject = {:?}\nlength_unit = \"mm\"\n[wrist]\ntranslation = [0, 0, \
             65]\nrotate_deg = [[180, 0, 0]]\n",
            root().join("objects/box.toml")
        );
        std::fs::write(d.join(name), text).unwrap();
        d.join(name).to_str().unwrap().to_string()
    };
    let (g, scene_g) = (grasp("grasp.toml", "hand.toml"), grasp("scene.toml", "scene-hand.toml"));
    let ok = grasp_opt(&["eval", &g]);
    assert!(ok.status.success(), "the test hand loads: {}", String::from_utf8_lossy(&ok.stderr));
    let pad_obj = d.join("pad.obj");
    let p = pad_obj.to_str().unwrap();
    let cases: [Vec<&str>; 4] = [
        vec!["--start", &g, "--max-evaluations", "5", "--out", p],
        vec!["grid", "--start", &g, "--vary", "x", "--step", "0.01", "--range", "0.01", "--out", p],
        vec!["grid", "--start", &g, "--vary", "x", "--step", "0.01", "--range", "0.01", "--csv", p],
        vec!["render", &scene_g, "--out", d.to_str().unwrap(), "--size", "200x150"],
    ];
    for args in cases {
        fails(&args, &["hand's link mesh file"]);
        for mesh in ["pad.obj", "scene.obj"] {
            assert_eq!(std::fs::read_to_string(d.join(mesh)).unwrap(), cube, "{args:?}: {mesh}");
        }
    }
}

/// A negative number on the command line reaches its range check (not clap's "unexpected
/// argument"), which names the flag and the value.
#[test]
fn negative_numbers_on_the_command_line_meet_their_range_checks() {
    let start = "starts/gripper-box.toml";
    fails(&["grid", "--start", start, "--vary", "x", "--step", "-0.01"], &["--step", "-0.01"]);
    fails(&["grid", "--start", start, "--vary", "x", "--range", "-1"], &["--range", "found -1"]);
    fails(&["--start", start, "--tolerance", "-1"], &["--tolerance must be", "found -1"]);
    let compare = ["compare", "--object", "objects/box.toml", "--hands", "hands/gripper.toml"];
    fails(&[&compare[..], &["--standoff-mm", "-3"]].concat(), &["--standoff-mm", "found -3"]);
    // The file's bound holds on the command line too.
    fails(&["--start", start, "--tolerance", "1e300"], &["--tolerance", "to 1e9"]);
}

/// A flag value the command refuses after parsing gets the usage line and the pointer to
/// `--help`, as the parser's own refusals do.
#[test]
fn refused_flag_values_show_the_usage() {
    let start = "starts/gripper-box.toml";
    let compare = ["compare", "--object", "objects/box.toml", "--hands", "hands/gripper.toml"];
    for (args, usage) in [
        (vec!["--start", start, "--tolerance", "-1"], "Usage: grasp-opt [OPTIONS]"),
        (vec!["grid", "--start", start, "--vary", "w"], "Usage: grasp-opt grid [OPTIONS]"),
        (vec!["grid", "--start", start, "--vary", "x", "--step", "0"], "Usage: grasp-opt grid"),
        ([&compare[..], &["--starts", "0"]].concat(), "Usage: grasp-opt compare [OPTIONS]"),
        (
            vec!["render", "starts/gripper-box.toml", "--out", "x", "--size", "0x0"],
            "Usage: grasp-opt render",
        ),
    ] {
        fails(&args, &[usage, "For more information, try '--help'."]);
    }
    // A refused input file gets no usage line: the file, not the command line, is wrong.
    let out = common::cli::grasp_opt(&["eval", "nosuch.toml"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(!String::from_utf8_lossy(&out.stderr).contains("Usage:"));
}

/// Rotations: radians above one turn are most likely degrees (`rotate = [[180, 0, 0]]`), an
/// empty list of rotation vectors is no rotation given, and one vector without its brackets is
/// shown with them; all are errors naming the key to use.
/// A half turn in radians is fine.
#[test]
fn rotations_in_the_wrong_unit_or_empty_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    for (wrist, words) in [
        ("rotate = [[180, 0, 0]]", vec!["wrist.rotate[0]", "180 rad", "rotate_deg"]),
        ("rpy = [0, 0, 90]", vec!["wrist.rpy", "90 rad", "rpy_deg"]),
        ("rotate_deg = []", vec!["wrist.rotate_deg", "at least one rotation vector"]),
        ("rpy_deg = [1e9, 0, 0]", vec!["wrist.rpy_deg", "1e9°", "more than a turn"]),
        ("rotate_deg = [[0, 0, 720]]", vec!["wrist.rotate_deg[0]", "720°", "within ±360°"]),
        // One vector without its brackets had read "expected an array of numbers".
        ("rotate_deg = [180, 0, 90]", vec!["wrist.rotate_deg", "[[180, 0, 90]]", "`rpy_deg`"]),
    ] {
        let g =
            grasp_file(dir.path(), "r.toml", &format!("translation = [0, 0, 52]\n{wrist}"), "", "");
        fails(&["eval", g.to_str().unwrap()], &words);
    }
    let half = grasp_file(
        dir.path(),
        "h.toml",
        "translation = [0, 0, 52]\nrotate = [[3.14159, 0, 0]]",
        "",
        "",
    );
    let out = grasp_opt(&["eval", half.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
}

/// A grasp file without `[wrist]` is refused (it used to mean the identity pose, silently).
#[test]
fn a_grasp_file_needs_its_wrist() {
    let dir = tempfile::tempdir().unwrap();
    let g = grasp_file(dir.path(), "g.toml", WRIST, "", "");
    let text = std::fs::read_to_string(&g).unwrap().replace("[wrist]\n", "");
    let text = text.replace(WRIST, "");
    std::fs::write(&g, text).unwrap();
    fails(&["eval", g.to_str().unwrap()], &["field `wrist`: missing", "empty one is the identity"]);
}

/// A grid step finer than a nanometre, or a half-width under one step (a grid of the seed
/// alone), is refused; `--range 0` still gives the seed alone.
#[test]
fn grid_steps_that_cannot_make_a_grid_are_refused() {
    let start = "starts/gripper-box.toml";
    fails(
        &["grid", "--start", start, "--vary", "x", "--step", "1e-300"],
        &["--step", "at least 1e-9"],
    );
    fails(
        &["grid", "--start", start, "--vary", "x", "--step", "0.02", "--range", "0.01"],
        &["--range along x (0.01) is less than one --step (0.02)"],
    );
    // Within each coordinate's limits but far too many points: refused before any is made.
    fails(
        &["grid", "--start", start, "--vary", "x", "--step", "1e-9", "--range", "10"],
        &["the grid has 20000000001 points, more than 100000"],
    );
    fails(
        &["grid", "--start", start, "--vary", "x,rz", "--step", "1e-9,0.01", "--range", "10,0.01"],
        &["the grid has 20000000001 × 3 = 60000000003 points"],
    );
    let seed = grasp_opt(&["grid", "--start", start, "--vary", "x", "--range", "0", "--json"]);
    assert_eq!(success_json(&seed)["points"].as_array().map(Vec::len), Some(1));
}

/// A written grasp file names its inputs by TOML strings and escapes its comment: a directory
/// whose name holds a line break still gives a file that `eval` reads; one whose name is not
/// UTF-8 cannot be named in TOML, which is an error before the run.
#[cfg(unix)]
#[test]
fn written_grasp_files_name_odd_paths_or_refuse_them() {
    use std::os::unix::ffi::OsStrExt;
    let dir = tempfile::tempdir().unwrap();
    let odd = dir.path().join("new\nline \"dir\"");
    std::fs::create_dir(&odd).unwrap();
    let start = odd.join("s.toml");
    let text = std::fs::read_to_string(root().join("starts/gripper-box.toml")).unwrap();
    let hands = root().join("hands");
    let objects = root().join("objects");
    let text = text
        .replace("\"../hands/", &format!("\"{}/", hands.display()))
        .replace("\"../objects/", &format!("\"{}/", objects.display()));
    std::fs::write(&start, text).unwrap();
    let out = odd.join("out.toml");
    let run = grasp_opt(&[
        "--start",
        start.to_str().unwrap(),
        "--max-evaluations",
        "5",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let eval = grasp_opt(&["eval", out.to_str().unwrap()]);
    assert!(eval.status.success(), "{}", String::from_utf8_lossy(&eval.stderr));
    let written = std::fs::read_to_string(&out).unwrap();
    assert!(written.lines().next().unwrap().contains("new\\nline"), "{written}");

    // A hand file in a directory whose name is not UTF-8, named through a symbolic link: the
    // written file would name it by its resolved path, which TOML cannot hold.
    let bad = dir.path().join(std::ffi::OsStr::from_bytes(b"bad\xffdir"));
    std::fs::create_dir(&bad).unwrap();
    let hand = bad.join("gripper.toml");
    std::fs::copy(hands.join("gripper.toml"), &hand).unwrap();
    let link = dir.path().join("hand-link.toml");
    std::os::unix::fs::symlink(&hand, &link).unwrap();
    let text = std::fs::read_to_string(root().join("starts/gripper-box.toml")).unwrap();
    let text = text
        .replace("\"../hands/gripper.toml\"", &format!("{:?}", link.to_str().unwrap()))
        .replace("\"../objects/", &format!("\"{}/", objects.display()));
    let start = dir.path().join("s.toml");
    std::fs::write(&start, text).unwrap();
    let out = dir.path().join("out.toml");
    fails(
        &["--start", start.to_str().unwrap(), "--out", out.to_str().unwrap()],
        &["not UTF-8 text, which a TOML file cannot hold"],
    );
    assert!(!out.exists());
}

/// A file of one kind given where another is expected says what it is: an object file as the
/// hand, a hand file as a grasp file, a mesh where a TOML file goes.
#[test]
fn a_file_of_the_wrong_kind_says_what_it_is() {
    let dir = tempfile::tempdir().unwrap();
    let g = grasp_file(dir.path(), "g.toml", WRIST, "", "");
    let text = std::fs::read_to_string(&g).unwrap();
    let hand = format!("{:?}", root().join("hands/barrett.toml"));
    let object = format!("{:?}", root().join("objects/box.toml"));
    std::fs::write(&g, text.replacen(&hand, &object, 1)).unwrap();
    fails(
        &["eval", g.to_str().unwrap()],
        &["field `hand`", "this is an object file (it has `mesh`); expected a hand file"],
    );
    fails(
        &["eval", "hands/barrett.toml"],
        &["this is a hand file", "expected a grasp or start file"],
    );
    fails(&["info", "objects/box.obj"], &["box.obj: a mesh file", "give the object file (.toml)"]);
}

/// `info --materials` warns of an override pair that names a misspelt material, as the other
/// commands do.
#[test]
fn info_warns_of_a_misspelt_material_in_its_override_file() {
    let dir = tempfile::tempdir().unwrap();
    let table = dir.path().join("m.toml");
    std::fs::write(&table, "[[pair]]\na = \"Rubber\"\nb = \"wood\"\nmu = 0.9\n").unwrap();
    let out = grasp_opt(&["info", "--materials", table.to_str().unwrap(), "hands/gripper.toml"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(err.contains("`Rubber` is not a material here; did you mean `rubber`?"), "{err}");
}

/// A negative number for a flag that takes a count, a seed or a tolerance gets that flag's range,
/// not clap's "unexpected argument '-1' found" (which read `-1` as a flag).
#[test]
fn negative_flag_values_get_the_flags_range() {
    let start = ["--start", "starts/paper-barrett-1.toml"];
    let compare = ["compare", "--object", "objects/box.toml", "--hands", "hands/barrett.toml"];
    let budget = "expected a whole number from 1 to 10000000, found `-1`";
    let seed = "expected a whole number from 0 to 18446744073709551615, found `-1`";
    fails(&[&start[..], &["--max-evaluations", "-1"]].concat(), &[budget]);
    fails(&[&start[..], &["--seed", "-1"]].concat(), &[seed]);
    fails(&[&start[..], &["--tolerance", "-inf"]].concat(), &["--tolerance must be from 0"]);
    fails(&[&compare[..], &["--max-evaluations", "-1"]].concat(), &[budget]);
    fails(&[&compare[..], &["--seed", "-1"]].concat(), &[seed]);
    let quality =
        ["quality", "--contacts", "tests/data/epa_folded_polytope.json", "--cone-edges", "-1"];
    fails(&quality, &["expected a whole number from 3 to 64, found `-1`"]);
}
