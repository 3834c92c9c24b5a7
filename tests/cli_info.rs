//! `grasp-opt info` run as a program: output for hands and objects, exit status 2 on errors.

use std::path::{Path, PathBuf};

mod common;

use common::cli::{grasp_opt as run, success_json};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn json(args: &[&str]) -> serde_json::Value {
    success_json(&run(args))
}

/// Runs `info FILE` and checks the exit status 2 and that stderr names the file and `words`.
fn fails(file: &Path, words: &[&str]) {
    let o = run(&["info", file.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "stderr: {err}");
    assert!(o.stdout.is_empty());
    assert!(err.contains(&file.display().to_string()), "stderr does not name the file: {err}");
    for w in words {
        assert!(err.contains(w), "stderr lacks `{w}`: {err}");
    }
    assert!(!err.contains("panicked"), "{err}");
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn hand_json_has_dofs_and_chains() {
    let v = json(&["info", "hands/barrett.toml", "--json"]);
    let dofs = v["dofs"].as_array().unwrap();
    assert_eq!(dofs.len(), 4);
    assert_eq!(dofs[0]["name"], "spread");
    assert!((dofs[0]["max"].as_f64().unwrap() - std::f64::consts::PI).abs() < 1e-12);
    assert!((dofs[1]["max"].as_f64().unwrap() - 144f64.to_radians()).abs() < 1e-12);
    assert_eq!(dofs[1]["min"].as_f64(), Some(0.0));
    let chains = v["chains"].as_array().unwrap();
    assert_eq!(chains.len(), 3);
    assert_eq!(chains[2]["joints"].as_array().unwrap().len(), 2);
    assert_eq!(chains[0]["links"][1]["material"], "rubber");
    assert_eq!(chains[0]["closing"]["dof"], "f1");
    let v = json(&["info", "hands/dlr.toml", "--json"]);
    assert_eq!(v["dofs"].as_array().unwrap().len(), 12);
    assert_eq!(v["palm"]["material"], "metal");
    let v = json(&["info", "hands/gripper.toml", "--json"]);
    assert_eq!(v["dofs"][0]["kind"], "prismatic");
}

/// Each chain's tip (its last joint frame) open and closed, in the palm frame: the Barrett's
/// open fingertips are REFERENCE.md's fixture for q = 0, s = 0, (±25, 158.6, 44) and
/// (0, −158.6, 44) mm; the gripper's jaws close from ∓45 to ∓5 mm along x.
#[test]
fn hand_tips_open_and_closed_check_the_dh_frames() {
    let mm = |p: &serde_json::Value| -> Vec<f64> {
        p.as_array().unwrap().iter().map(|x| x.as_f64().unwrap() * 1e3).collect()
    };
    let near = |a: &[f64], b: [f64; 3], tol: f64| a.iter().zip(b).all(|(x, y)| (x - y).abs() < tol);
    let v = json(&["info", "hands/barrett.toml", "--json"]);
    let expected = [[25.0, 158.6, 44.0], [-25.0, 158.6, 44.0], [0.0, -158.6, 44.0]];
    for (chain, open) in v["chains"].as_array().unwrap().iter().zip(expected) {
        let tip = &chain["tip"];
        assert!(near(&mm(&tip["open"]), open, 0.05), "{}: {tip}", chain["name"]);
        assert!(!near(&mm(&tip["closed"]), open, 10.0), "{}: {tip}", chain["name"]);
    }
    let v = json(&["info", "hands/gripper.toml", "--json"]);
    for (chain, x) in v["chains"].as_array().unwrap().iter().zip([-1.0, 1.0]) {
        let tip = &chain["tip"];
        assert!(near(&mm(&tip["open"]), [45.0 * x, 0.0, 0.0], 1e-9), "{tip}");
        assert!(near(&mm(&tip["closed"]), [5.0 * x, 0.0, 0.0], 1e-9), "{tip}");
    }
    let out = run(&["info", "hands/barrett.toml"]);
    let text = String::from_utf8_lossy(&out.stdout);
    let f1 = "tip   (frame after `F1 distal`, palm frame) at (25.0, 158.6, 44.0) mm open";
    assert!(text.contains(f1), "{text}");
}

#[test]
fn hand_text_lists_dofs_chains_links() {
    let o = run(&["info", "hands/barrett.toml"]);
    assert!(o.status.success());
    let s = String::from_utf8(o.stdout).unwrap();
    assert!(s.contains("hand: Barrett BH8"));
    assert!(s.contains("144.0°") && s.contains("180.0°") && s.contains("breakaway"), "{s}");
    assert!(s.contains("F3 distal link") && s.contains("rubber"));
    // Couplings without a ratio of ±1 or an offset of 0 (it read "0.3333·f1 + 0.0°",
    // "1·grip − 45.0 mm" and "-1·grip", two kinds of minus).
    assert!(s.contains("q = 0.3333·f1 ") && !s.contains("+ 0.0°"), "{s}");
    let o = run(&["info", "hands/gripper.toml"]);
    let s = String::from_utf8(o.stdout).unwrap();
    assert!(s.contains("q = grip - 45.0 mm ") && s.contains("q = -grip + 45.0 mm "), "{s}");
    // A ratio near 1 and a tiny offset get the digits that show them ("1·f1", "- 0.0 mm").
    let dir = tempfile::tempdir().unwrap();
    let root = env!("CARGO_MANIFEST_DIR");
    let barrett = std::fs::read_to_string(format!("{root}/hands/barrett.toml")).unwrap();
    let near_one = barrett.replacen("ratio = 0.3333333333333333", "ratio = 0.99999", 1);
    let tiny = barrett.replacen(
        "ratio = 0.3333333333333333",
        "ratio = 0.3333333333333333\noffset_deg = 0.04",
        1,
    );
    for (name, text, words) in
        [("b.toml", near_one, "q = 0.99999·f1 "), ("t.toml", tiny, "q = 0.3333·f1 + 0.04° ")]
    {
        let path = dir.path().join(name);
        std::fs::write(&path, text.replace("\"../", &format!("\"{root}/"))).unwrap();
        let o = run(&["info", path.to_str().unwrap()]);
        let s = String::from_utf8_lossy(&o.stdout);
        assert!(
            o.status.success() && s.contains(words),
            "{words}: {s}{}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    // A limit that rounds to zero reads "0.0°", not "-0.0°".
    let path = dir.path().join("z.toml");
    let nearly_zero = barrett.replacen("min_deg = 0", "min_deg = -0.01", 1);
    std::fs::write(&path, nearly_zero.replace("\"../", &format!("\"{root}/"))).unwrap();
    let o = run(&["info", path.to_str().unwrap()]);
    let s = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success() && s.contains("q in [0.0°, 180.0°]") && !s.contains("-0.0"), "{s}");
}

#[test]
fn object_json_has_mass_properties() {
    let v = json(&["info", "objects/bracket.toml", "--json"]);
    assert!((v["volume"].as_f64().unwrap() - 3e-5).abs() < 1e-15);
    assert!((v["mass"].as_f64().unwrap() - 0.081).abs() < 1e-12);
    let c: Vec<f64> =
        v["center_of_mass"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    assert!((c[0] - 0.02).abs() < 1e-12 && c[1].abs() < 1e-12 && (c[2] - 0.015).abs() < 1e-12);
    assert!(v["max_radius"].as_f64().unwrap() > 0.045);
    assert_eq!(v["triangles"], 20);
    assert_eq!(v["warnings"].as_array().unwrap().len(), 0);
    let v = json(&["info", "objects/phone.toml", "--json"]);
    assert_eq!(v["triangles"], 44);
    assert_eq!(v["mass"].as_f64(), Some(0.5));
}

#[test]
fn object_text_and_open_mesh_warning() {
    let dir = tempfile::tempdir().unwrap();
    // A cube with one face missing: open, so a warning and the documented fallback.
    write(
        dir.path(),
        "open.obj",
        "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n\
         f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\n",
    );
    let p = write(dir.path(), "open.toml", "mesh = \"open.obj\"\nmaterial = \"wood\"\nmass = 1\n");
    let o = run(&["info", p.to_str().unwrap()]);
    assert!(o.status.success());
    let s = String::from_utf8(o.stdout).unwrap();
    assert!(
        s.contains("NOT closed") && s.contains("warning:") && s.contains("surface centroid"),
        "{s}"
    );
    let o = run(&["info", "objects/phone.toml"]);
    let s = String::from_utf8(o.stdout).unwrap();
    assert!(s.contains("triangles       44") && s.contains("mass            0.5000 kg"), "{s}");
}

#[test]
fn errors_exit_2_and_name_file_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let barrett = std::fs::read_to_string(root().join("hands/barrett.toml")).unwrap();
    std::fs::copy(root().join("objects/box.obj"), d.join("box.obj")).unwrap();
    // Missing file.
    fails(&d.join("missing.toml"), &["cannot read"]);
    // Malformed TOML.
    fails(&write(d, "bad.toml", "mesh = \"box.obj\nmaterial = 1\n"), &["line 1"]);
    // Unknown material.
    fails(
        &write(d, "mat.toml", "mesh = \"box.obj\"\nmaterial = \"cheese\"\nmass = 1\n"),
        &["material", "cheese"],
    );
    // Undefined DOF.
    fails(
        &write(
            d,
            "dof.toml",
            &barrett.replacen("dof = \"f2\"\nmin_deg", "dof = \"f7\"\nmin_deg", 1),
        ),
        &["chains[1].joints[1].dof", "f7"],
    );
    // min > max.
    fails(
        &write(
            d,
            "minmax.toml",
            &barrett.replacen("min_deg = 0\nmax_deg = 48", "min_deg = 50\nmax_deg = 48", 1),
        ),
        &["chains[0].joints[2].min_deg", "min > max"],
    );
    // NaN / inf.
    fails(
        &write(d, "nan.toml", &barrett.replacen("a = 70", "a = nan", 1)),
        &["chains[0].joints[1].a", "finite"],
    );
    fails(
        &write(d, "inf.toml", "mesh = \"box.obj\"\nmaterial = \"wood\"\ndensity = inf\n"),
        &["density", "finite"],
    );
    // Empty and degenerate meshes.
    write(d, "empty.off", "OFF\n0 0 0\n");
    fails(
        &write(d, "empty.toml", "mesh = \"empty.off\"\nmaterial = \"wood\"\nmass = 1\n"),
        &["mesh", "no triangles"],
    );
    write(d, "flat.off", "OFF\n3 1 0\n0 0 0\n1 1 1\n2 2 2\n3 0 1 2\n");
    fails(
        &write(d, "flat.toml", "mesh = \"flat.off\"\nmaterial = \"wood\"\nmass = 1\n"),
        &["mesh", "degenerate"],
    );
    // Neither a hand nor an object.
    fails(&write(d, "what.toml", "colour = \"red\"\n"), &["cannot tell"]);
}

#[test]
fn help_explains_info() {
    let o = run(&["info", "--help"]);
    assert!(o.status.success());
    let s = String::from_utf8(o.stdout).unwrap();
    assert!(s.contains("--json") && s.contains("max radius") && s.contains("status 2"), "{s}");
}

#[test]
fn a_small_object_shows_its_mass() {
    let dir = tempfile::tempdir().unwrap();
    let mut obj = String::new();
    for i in 0..8 {
        let (x, y, z) = (i & 1, (i >> 1) & 1, (i >> 2) & 1);
        obj.push_str(&format!("v {x} {y} {z}\n"));
    }
    for f in [[1, 3, 4, 2], [5, 6, 8, 7], [1, 2, 6, 5], [3, 7, 8, 4], [1, 5, 7, 3], [2, 4, 8, 6]] {
        obj.push_str(&format!("f {} {} {} {}\n", f[0], f[1], f[2], f[3]));
    }
    std::fs::write(dir.path().join("cube.obj"), obj).unwrap();
    let p = dir.path().join("cube.toml");
    let text = "mesh = \"cube.obj\"\nlength_unit = \"mm\"\nmaterial = \"wood\"\ndensity = 1000\n";
    std::fs::write(&p, text).unwrap();
    let o = run(&["info", p.to_str().unwrap()]);
    let s = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // 1 mm³ of density 1000 kg/m³: 1e-6 kg, not "0.0000 kg", and its lengths with four
    // significant digits, not "0.00050".
    assert!(s.contains("mass            1.0000e-6 kg"), "{s}");
    assert!(s.contains("centre of mass  (5.000e-4, 5.000e-4, 5.000e-4) m"), "{s}");
    assert!(s.contains("bounds          x 0…1.000e-3, y 0…1.000e-3"), "{s}");
    // A huge mass (a metre cube of 1e9 kg/m³, the largest density taken) in scientific
    // notation, not 10 digits; its lengths in metres as usual.
    let text = "mesh = \"cube.obj\"\nmaterial = \"wood\"\ndensity = 1e9\n";
    std::fs::write(&p, text).unwrap();
    let o = run(&["info", p.to_str().unwrap()]);
    let s = String::from_utf8_lossy(&o.stdout);
    assert!(s.contains("mass            1.0000e9 kg"), "{s}");
    assert!(s.contains("centre of mass  (0.50000, 0.50000, 0.50000) m"), "{s}");
}

/// A line a link mesh's reader skipped (a typo such as `vv`) is a warning of the hand: `info`
/// shows it (text and JSON), naming the field and the mesh file, and commands that load the hand
/// print it on stderr. A link mesh may be a point cloud.
#[test]
fn hand_mesh_warnings_are_shown() {
    let dir = tempfile::tempdir().unwrap();
    let gripper = std::fs::read_to_string(root().join("hands/gripper.toml")).unwrap();
    let palm = "box = [120, 30, 20]\ncenter = [0, 0, -10]";
    assert!(gripper.contains(palm));
    let hand = write(dir.path(), "hand.toml", &gripper.replace(palm, "mesh = \"palm.obj\""));
    let corners: String = (0..8)
        .map(|i| {
            let c = |bit: u32, half: f64| if i & (1 << bit) == 0 { -half } else { half };
            format!("v {} {} {}\n", c(0, 60.0), c(1, 15.0), c(2, 10.0) - 10.0)
        })
        .collect();
    let faces = "f 1 3 7 5\nf 2 6 8 4\nf 1 5 6 2\nf 3 4 8 7\nf 1 2 4 3\nf 5 7 8 6\n";
    // A piece is the convex hull of the mesh's vertices: a point cloud (no faces) will do.
    write(dir.path(), "palm.obj", &corners);
    let cloud = json(&["info", hand.to_str().unwrap(), "--json"]);
    assert_eq!(cloud["palm"]["vertices"], 8, "{cloud}");
    write(dir.path(), "palm.obj", &format!("{corners}{faces}vv 0 0 100\n"));
    let o = run(&["info", hand.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let expected = ["warning: palm.mesh", "palm.obj", "line 15: `vv 0 0 100`", "skipped"];
    for w in expected {
        assert!(text.contains(w), "{w:?} missing from {text}");
    }
    let v = json(&["info", hand.to_str().unwrap(), "--json"]);
    let warnings = v["warnings"].as_array().unwrap();
    assert_eq!(warnings.len(), 1, "{v}");
    assert!(warnings[0].as_str().unwrap().contains("line 15"), "{v}");
    let v = json(&["info", "hands/gripper.toml", "--json"]);
    assert_eq!(v["warnings"].as_array().unwrap().len(), 0, "{v}");

    let start = std::fs::read_to_string(root().join("starts/gripper-box.toml")).unwrap();
    let start = start
        .replace("../hands/gripper.toml", hand.to_str().unwrap())
        .replace("../objects/", &format!("{}/objects/", root().display()));
    let start = write(dir.path(), "start.toml", &start);
    let o = run(&["eval", start.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    let named = format!("warning: {}: palm.mesh", hand.display());
    assert!(err.contains(&named) && err.contains("line 15"), "{err}");
}
