//! Every loader error names the file, the field or line, and what was expected.

use std::path::{Path, PathBuf};

use grasp_opt::model::{Hand, MaterialTable, Object};
use grasp_opt::Error;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn barrett_text() -> String {
    std::fs::read_to_string(root().join("hands/barrett.toml")).unwrap()
}

/// Writes `text` as `name` in a fresh temporary directory.
fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// Loads a Barrett file with `from` replaced by `to` (exactly once), expecting an error.
fn barrett_error(from: &str, to: &str) -> (PathBuf, Error) {
    let text = barrett_text();
    assert_eq!(text.matches(from).count(), 1, "fixture `{from}` must occur once");
    let dir = tempfile::tempdir().unwrap().keep();
    let p = write(&dir, "bad_hand.toml", &text.replacen(from, to, 1));
    let Err(e) = Hand::load(&p) else { panic!("{from} -> {to}: must fail") };
    (p, e)
}

fn assert_invalid(e: &Error, path: &Path, field: &str, words: &[&str]) {
    match e {
        Error::Invalid { path: p, field: f, message } => {
            assert_eq!(p, path);
            assert_eq!(f, field, "{e}");
            for w in words {
                assert!(message.contains(w), "`{message}` lacks `{w}`");
            }
        }
        other => panic!("expected Error::Invalid for {field}, got {other:?}"),
    }
    let s = e.to_string();
    assert!(s.contains(&path.display().to_string()) && s.contains(field), "{s}");
}

#[test]
fn missing_file() {
    let p = root().join("hands/no_such_hand.toml");
    let e = Hand::load(&p).unwrap_err();
    assert!(matches!(e, Error::Io { .. }), "{e:?}");
    assert!(e.to_string().contains("no_such_hand.toml"));
    let e = Object::load(&root().join("objects/nope.toml")).unwrap_err();
    assert!(e.to_string().contains("nope.toml"));
}

#[test]
fn missing_mesh_file_names_the_mesh_and_the_field_that_names_it() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "o.toml", "mesh = \"gone.off\"\nmaterial = \"wood\"\nmass = 1\n");
    let e = Object::load(&p).unwrap_err();
    let text = e.to_string();
    assert!(matches!(&e, Error::Invalid { field, .. } if field == "mesh"), "{e:?}");
    assert!(
        text.contains("o.toml") && text.contains("gone.off") && text.contains("cannot read"),
        "{e}"
    );
}

/// A grasp whose `hand` names an object file: the error says which field named it, then what is
/// wrong inside it.
#[test]
fn an_error_in_a_referenced_file_names_the_field_that_refers_to_it() {
    let dir = tempfile::tempdir().unwrap();
    let phone = root().join("objects/phone.toml");
    let text = format!(
        "hand = {:?}\nobject = {:?}\n[wrist]\ntranslation = [0, 0, 0.2]\n",
        phone.display().to_string(),
        phone.display().to_string()
    );
    let p = write(dir.path(), "g.toml", &text);
    let e = grasp_opt::model::grasp::GraspFile::load(&p).unwrap_err();
    assert!(matches!(&e, Error::Invalid { field, .. } if field == "hand"), "{e:?}");
    let s = e.to_string();
    assert!(s.contains("g.toml") && s.contains("phone.toml"), "{s}");
    assert!(s.contains("this is an object file (it has `mesh`); expected a hand file"), "{s}");
}

#[test]
fn empty_names_are_rejected() {
    let (p, e) = barrett_error("name = \"f2\"\nbreakaway = true", "name = \"\"\nbreakaway = true");
    assert_invalid(&e, &p, "dofs[2].name", &["non-empty name"]);
    let (p, e) = barrett_error("name = \"F1 distal link\"", "name = \"  \"");
    assert_invalid(&e, &p, "chains[0].links[1].name", &["non-empty name"]);
}

#[test]
fn malformed_toml_names_the_line() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "h.toml", "name = \"x\"\n[[dofs]\nname = 3\n");
    let e = Hand::load(&p).unwrap_err();
    assert!(matches!(e, Error::Syntax { .. }), "{e:?}");
    let s = e.to_string();
    assert!(s.contains("h.toml") && s.contains("line 2"), "{s}");
}

#[test]
fn unknown_material() {
    let (p, e) = barrett_error("material = \"rubber\"", "material = \"unobtainium\"");
    assert_invalid(
        &e,
        &p,
        "palm.material",
        &["unknown material `unobtainium`", "built-in friction table", "rubber"],
    );
    assert!(!e.to_string().contains("did you mean"), "{e}");
    // A misspelling, or another case, is told the name it most likely means.
    for typo in ["Rubber", "rubbr"] {
        let (p, e) = barrett_error("material = \"rubber\"", &format!("material = \"{typo}\""));
        assert_invalid(&e, &p, "palm.material", &[&format!("`{typo}`; did you mean `rubber`?")]);
        assert_eq!(e.to_string().contains("case-sensitive"), typo == "Rubber", "{e}");
    }
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(root().join("objects/box.obj"), dir.path().join("box.obj")).unwrap();
    let p = write(dir.path(), "o.toml", "mesh = \"box.obj\"\nmaterial = \"cheese\"\nmass = 1\n");
    assert_invalid(&Object::load(&p).unwrap_err(), &p, "material", &["cheese"]);
}

#[test]
fn link_material_error_names_the_link() {
    let text = barrett_text().replacen(
        "name = \"F2 distal link\"",
        "name = \"F2 distal link\"\nmaterial = \"jelly\"",
        1,
    );
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "h.toml", &text);
    assert_invalid(&Hand::load(&p).unwrap_err(), &p, "chains[1].links[1].material", &["jelly"]);
}

#[test]
fn undefined_dof() {
    let (p, e) = barrett_error(
        "dof = \"f3\"\nmin_deg = 0\nmax_deg = 144",
        "dof = \"f9\"\nmin_deg = 0\nmax_deg = 144",
    );
    assert_invalid(&e, &p, "chains[2].joints[0].dof", &["`f9`", "not defined"]);
    let (p, e) = barrett_error("closing = { dof = \"f2\"", "closing = { dof = \"thumb\"");
    assert_invalid(&e, &p, "chains[1].closing.dof", &["`thumb`"]);
}

#[test]
fn min_greater_than_max() {
    let (p, e) = barrett_error(
        "name = \"F2 proximal\"\ntheta_deg = 5\na = 70\ndof = \"f2\"\nmin_deg = 0",
        "name = \"F2 proximal\"\ntheta_deg = 5\na = 70\ndof = \"f2\"\nmin_deg = 150",
    );
    assert_invalid(&e, &p, "chains[1].joints[1].min_deg", &["min > max"]);
}

/// A prismatic joint's limit given in degrees is named as such, not as an unknown key.
#[test]
fn a_prismatic_joint_limit_in_degrees_says_it_takes_a_length() {
    let text = std::fs::read_to_string(root().join("hands/gripper.toml")).unwrap();
    let from = "min = -45";
    assert_eq!(text.matches(from).count(), 1, "fixture `{from}` must occur once");
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "g.toml", &text.replacen(from, "min_deg = -45", 1));
    let e = Hand::load(&p).unwrap_err();
    assert_invalid(
        &e,
        &p,
        "chains[0].joints[0].min_deg",
        &["prismatic", "takes a length", "`min`"],
    );
}

/// A chain must have a link: without one it can never touch the object.
#[test]
fn a_chain_without_links_is_an_error() {
    let text = std::fs::read_to_string(root().join("hands/gripper.toml")).unwrap();
    let link = "[[chains.links]]\nname = \"left pad\"";
    let start = text.find(link).expect("the left pad");
    let end = start + text[start..].find("\n\n").expect("the entry's end");
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "g.toml", &format!("{}{}", &text[..start], &text[end..]));
    let e = Hand::load(&p).unwrap_err();
    assert_invalid(&e, &p, "chains[0].links", &["at least one", "never touches"]);
}

/// Range messages give the values in degrees (a revolute DOF) whatever the file wrote them in.
#[test]
fn a_default_outside_its_range_is_shown_in_degrees() {
    let (p, e) = barrett_error("default_deg = 0", "default_deg = 500");
    assert_invalid(&e, &p, "dofs[0].default_deg", &["default 500.0000°", "[0.0000°, 180.0000°]"]);
}

#[test]
fn nan_and_infinity() {
    let (p, e) = barrett_error("a = 55\ndof = \"f3\"", "a = nan\ndof = \"f3\"");
    assert_invalid(&e, &p, "chains[2].joints[1].a", &["finite"]);
    let (p, e) = barrett_error("translation = [-25, 0, -1]", "translation = [-25, inf, -1]");
    assert_invalid(&e, &p, "chains[1].base.translation[1]", &["finite"]);
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(root().join("objects/box.obj"), dir.path().join("box.obj")).unwrap();
    let p = write(dir.path(), "o.toml", "mesh = \"box.obj\"\nmaterial = \"wood\"\nmass = -inf\n");
    assert_invalid(&Object::load(&p).unwrap_err(), &p, "mass", &["finite"]);
    // A NaN inside a mesh file: the OFF parser names the line.
    let m = write(dir.path(), "nan.off", "OFF\n3 1 0\n0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n");
    let p = write(dir.path(), "n.toml", "mesh = \"nan.off\"\nmaterial = \"wood\"\nmass = 1\n");
    let e = Object::load(&p).unwrap_err().to_string();
    assert!(
        e.contains(&m.display().to_string()) && e.contains("line 4") && e.contains("finite"),
        "{e}"
    );
}

#[test]
fn empty_and_degenerate_meshes() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "empty.off", "OFF\n0 0 0\n");
    let p = write(dir.path(), "e.toml", "mesh = \"empty.off\"\nmaterial = \"wood\"\nmass = 1\n");
    assert_invalid(&Object::load(&p).unwrap_err(), &p, "mesh", &["empty.off", "no triangles"]);
    write(dir.path(), "line.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n");
    let p = write(dir.path(), "l.toml", "mesh = \"line.obj\"\nmaterial = \"wood\"\nmass = 1\n");
    assert_invalid(&Object::load(&p).unwrap_err(), &p, "mesh", &["degenerate"]);
    // A non-finite vertex is found by its line (the OBJ reader renumbers the vertices).
    write(dir.path(), "nan.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv nan 0 0\nf 1 2 4\n");
    let p = write(dir.path(), "n.toml", "mesh = \"nan.obj\"\nmaterial = \"wood\"\nmass = 1\n");
    assert_invalid(&Object::load(&p).unwrap_err(), &p, "mesh", &["nan.obj", "line 4", "finite"]);
    // So is a coordinate beyond the 1e9 limit (1e39 is also beyond f32's range).
    write(dir.path(), "huge.obj", "v 0 0 0\nv 1e39 0 0\nv 0 1 0\nf 1 2 3\n");
    let p = write(dir.path(), "f.toml", "mesh = \"huge.obj\"\nmaterial = \"wood\"\nmass = 1\n");
    assert_invalid(&Object::load(&p).unwrap_err(), &p, "mesh", &["huge.obj", "line 2", "1e9"]);
    // A vertex line that is not three numbers, and a face naming a vertex the file lacks, are
    // found by their lines too, with what was expected.
    write(dir.path(), "word.obj", "v 0 0 0\nv 1 0 0\nv 0 one 0\nf 1 2 3\n");
    let p = write(dir.path(), "w.toml", "mesh = \"word.obj\"\nmaterial = \"wood\"\nmass = 1\n");
    let expected = ["word.obj", "line 3", "three numbers", "`v 0 one 0`"];
    assert_invalid(&Object::load(&p).unwrap_err(), &p, "mesh", &expected);
    write(dir.path(), "face.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 7\n");
    let p = write(dir.path(), "c.toml", "mesh = \"face.obj\"\nmaterial = \"wood\"\nmass = 1\n");
    let expected = ["face.obj", "line 5", "from 1 to 3", "`f 1 2 7`"];
    assert_invalid(&Object::load(&p).unwrap_err(), &p, "mesh", &expected);
    // Faces whose corners are all the same point are degenerate, not missing.
    write(dir.path(), "point.obj", "v 0 0 0\nv 0 0 0\nv 0 0 0\nf 1 2 3\n");
    let p = write(dir.path(), "p.toml", "mesh = \"point.obj\"\nmaterial = \"wood\"\nmass = 1\n");
    assert_invalid(&Object::load(&p).unwrap_err(), &p, "mesh", &["degenerate", "repeated vertex"]);
    // An object a nanometre across: a unit mistake.
    write(
        dir.path(),
        "nano.obj",
        "v 0 0 0\nv 1e-6 0 0\nv 0 1e-6 0\nv 0 0 1e-6\nf 1 3 2\nf 1 2 4\nf 2 3 4\nf 1 4 3\n",
    );
    let text = "mesh = \"nano.obj\"\nlength_unit = \"mm\"\nmaterial = \"wood\"\nmass = 1\n";
    let p = write(dir.path(), "nano.toml", text);
    assert_invalid(&Object::load(&p).unwrap_err(), &p, "mesh", &["nano.obj", "length_unit"]);
    // A geometry piece whose points are flat.
    let (p, e) = barrett_error(
        "box = [89, 89, 40]",
        "points = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]]",
    );
    assert_invalid(&e, &p, "palm.points", &["flat"]);
    // A DH angle in radians above a turn is most likely degrees.
    let (p, e) =
        barrett_error("name = \"F1 distal\"\ntheta_deg = 40", "name = \"F1 distal\"\ntheta = 90");
    assert_invalid(&e, &p, "chains[0].joints[2].theta", &["90 rad", "theta_deg"]);
    // A joint limit in radians above a turn is refused; a DOF's value is not checked (a geared
    // DOF's range is the joint's divided by its ratio), so a default of 8 rad loads (clamped).
    let (p, e) = barrett_error(
        "min_deg = 0\nmax_deg = 180\n\n[[chains.joints]]\nname = \"F1 proximal\"",
        "min_deg = 0\nmax = 7\n\n[[chains.joints]]\nname = \"F1 proximal\"",
    );
    assert_invalid(&e, &p, "chains[0].joints[0].max", &["7 rad", "max_deg"]);
    let dir = tempfile::tempdir().unwrap();
    let geared = barrett_text()
        .replacen("default_deg = 0\n", "default = 8\n", 1)
        .replace("dof = \"spread\"\n", "dof = \"spread\"\nratio = 0.25\n");
    assert!(Hand::load(&write(dir.path(), "geared.toml", &geared)).is_ok());
    // A link mesh of two points names the mesh and its vertex count.
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "two.obj", "v 0 0 0\nv 1 1 1\n");
    let hand = barrett_text().replacen("box = [89, 89, 40]", "mesh = \"two.obj\"", 1);
    let p = write(dir.path(), "h.toml", &hand);
    let e = Hand::load(&p).unwrap_err();
    assert_invalid(&e, &p, "palm.mesh", &["two.obj: its 2 vertices do not span a solid"]);
    // A link mesh of junk lines says that no vertex was read and why (the skipped line), where it
    // had said "its 0 vertices do not span a solid" with the hint about thin pieces.
    write(dir.path(), "junk.obj", "hello world\nfoo bar\n");
    let hand = barrett_text().replacen("box = [89, 89, 40]", "mesh = \"junk.obj\"", 1);
    let p = write(dir.path(), "h.toml", &hand);
    let e = Hand::load(&p).unwrap_err();
    let words =
        ["junk.obj: no vertices were read", "line 1: `hello world` is not an OBJ statement"];
    assert_invalid(&e, &p, "palm.mesh", &words);
    assert!(!e.to_string().contains("thinner"), "{e}");
    // A box 0.01 mm thick and 89 mm across: its hull comes out flat, and the message says why.
    let (p, e) = barrett_error("box = [89, 89, 40]", "box = [89, 89, 0.01]");
    assert_invalid(&e, &p, "palm.box", &["do not span a solid", "thinner than about 5e-4"]);
    // A piece a nanometre across: a unit mistake.
    let (p, e) = barrett_error(
        "box = [89, 89, 40]",
        "points = [[0, 0, 0], [1e-6, 0, 0], [0, 1e-6, 0], [0, 0, 1e-6]]",
    );
    assert_invalid(&e, &p, "palm.points", &["1e-9 m across", "length_unit"]);
}

/// An OBJ line that starts with no OBJ statement is skipped with a warning naming the mesh and
/// the line; when the skipped line was a misspelt vertex, the error it leads to says so too.
#[test]
fn obj_lines_that_are_no_statement_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let tetra = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 2 3 4\nf 1 4 3\n";
    let comments = "# a comment\n\no tetra\ns off\n";
    write(dir.path(), "ok.obj", &format!("{comments}{tetra}"));
    let p = write(dir.path(), "ok.toml", "mesh = \"ok.obj\"\nmaterial = \"wood\"\nmass = 1\n");
    assert_eq!(Object::load(&p).unwrap().warnings, Vec::<String>::new(), "known statements");
    write(dir.path(), "extra.obj", &format!("{tetra}hello world\nvv 1 1 1\n"));
    let p = write(dir.path(), "e.toml", "mesh = \"extra.obj\"\nmaterial = \"wood\"\nmass = 1\n");
    let o = Object::load(&p).unwrap();
    assert_eq!(o.warnings.len(), 1, "{:?}", o.warnings);
    for w in ["extra.obj", "line 9", "`hello world`", "skipped", "1 more"] {
        assert!(o.warnings[0].contains(w), "{w:?} missing from {:?}", o.warnings);
    }
    write(dir.path(), "typo.obj", &tetra.replacen("v 0 0 1", "vv 0 0 1", 1));
    let p = write(dir.path(), "t.toml", "mesh = \"typo.obj\"\nmaterial = \"wood\"\nmass = 1\n");
    let expected = ["typo.obj", "line 6", "from 1 to 3", "note: line 4: `vv 0 0 1`"];
    assert_invalid(&Object::load(&p).unwrap_err(), &p, "mesh", &expected);
}

/// A comment may follow a statement on its line (`f 1 3 2 # base`, as some exporters write):
/// the mesh is the one without the comments, and line numbers in errors still count them.
#[test]
fn obj_comments_after_statements_are_ignored() {
    let dir = tempfile::tempdir().unwrap();
    let tetra = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 2 3 4\nf 1 4 3\n";
    let commented: String =
        tetra.lines().enumerate().map(|(i, l)| format!("{l} # line {}\n", i + 1)).collect();
    let load = |name: &str, text: &str| {
        write(dir.path(), name, text);
        let toml = format!("mesh = \"{name}\"\nmaterial = \"wood\"\nmass = 1\n");
        Object::load(&write(dir.path(), &format!("{name}.toml"), &toml))
    };
    let plain = load("plain.obj", tetra).unwrap();
    let with_comments = load("commented.obj", &commented).unwrap();
    assert_eq!(with_comments.warnings, Vec::<String>::new());
    assert_eq!(with_comments.mesh.vertices(), plain.mesh.vertices());
    assert_eq!(with_comments.mesh.indices(), plain.mesh.indices());
    let bad = commented.replacen("f 2 3 4 # line 7", "f 2 3 9 # line 7", 1);
    let p = dir.path().join("bad.obj.toml");
    let e = load("bad.obj", &bad).unwrap_err();
    assert_invalid(&e, &p, "mesh", &["bad.obj", "line 7", "`f 2 3 9`"]);
}

/// What the OBJ reader takes and what it names: colour columns load; a vertex line of another
/// length and a negative face number beyond the vertices so far are errors at their line;
/// `l` and `p` elements are skipped with a warning (they are no surface); a vertex no face uses
/// is dropped from an object with a warning (it would widen the bounds); a byte-order mark is
/// not part of the first line.
#[test]
fn obj_reader_cases() {
    let dir = tempfile::tempdir().unwrap();
    let load = |name: &str, text: &str| {
        write(dir.path(), name, text);
        let toml = format!("mesh = \"{name}\"\nmaterial = \"wood\"\nmass = 1\n");
        let p = write(dir.path(), &format!("{name}.toml"), &toml);
        (Object::load(&p), p)
    };
    let tetra = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 2 3 4\nf 1 4 3\n";
    let plain = load("plain.obj", tetra).0.unwrap();
    let same = |o: &Object| {
        assert_eq!(o.mesh.vertices(), plain.mesh.vertices());
        assert_eq!(o.mesh.indices(), plain.mesh.indices());
    };
    let coloured = tetra.replace("v 0 0 1\n", "v 0 0 1 1.0 0.5 0.0\n");
    let o = load("colour.obj", &coloured).0.unwrap();
    same(&o);
    assert!(o.warnings.is_empty(), "{:?}", o.warnings);
    let relative = tetra.replace("f 2 3 4", "f -3 -2 -1");
    same(&load("relative.obj", &relative).0.unwrap());
    same(&load("bom.obj", &format!("\u{feff}{tetra}")).0.unwrap());

    // Numbers beyond `x y z w` or a colour are read past, with a warning (as tobj did).
    let o = load("five.obj", &tetra.replace("v 1 0 0", "v 1 0 0 7 8")).0.unwrap();
    same(&o);
    assert!(
        o.warnings.iter().any(|w| w.contains("line 2: a vertex with more")),
        "{:?}",
        o.warnings
    );
    let (e, p) = load("word.obj", &tetra.replace("v 1 0 0", "v 1 zero 0"));
    assert_invalid(&e.unwrap_err(), &p, "mesh", &["word.obj", "line 2", "`v 1 zero 0`"]);
    let (e, p) = load("early.obj", &format!("f -1 -2 -3\n{tetra}"));
    assert_invalid(&e.unwrap_err(), &p, "mesh", &["early.obj", "line 1", "from 1 to 4,"]);
    let (e, p) = load("back.obj", &tetra.replace("f 2 3 4", "f -1 -2 -5"));
    assert_invalid(&e.unwrap_err(), &p, "mesh", &["line 7", "from −1 back to −4", "`f -1 -2 -5`"]);

    let o = load("lines.obj", &format!("{tetra}l 1 2 3 4\np 1\nsurf 0 1 0 1 1 2 3 4\n")).0.unwrap();
    same(&o);
    assert_eq!(o.warnings.len(), 1, "{:?}", o.warnings);
    assert!(o.warnings[0].contains("3 line, point, curve or surface elements"), "{:?}", o.warnings);
    let (e, p) = load("slashes.obj", &tetra.replace("f 2 3 4", "f 2/1/1/1 3 4"));
    assert_invalid(&e.unwrap_err(), &p, "mesh", &["line 7", "`f 2/1/1/1 3 4`"]);
    let (e, p) = load("nov.obj", &tetra.replace("v ", "V "));
    assert_invalid(&e.unwrap_err(), &p, "mesh", &["line 5", "no `v` lines", "note: line 1"]);
    // Old Mac line ends (a lone CR), and a Latin-1 byte in a comment, are read as lines.
    same(&load("cr.obj", &tetra.replace('\n', "\r")).0.unwrap());
    std::fs::write(
        dir.path().join("latin1.obj"),
        [b"# caf\xe9\n".as_slice(), tetra.as_bytes()].concat(),
    )
    .unwrap();
    let toml = "mesh = \"latin1.obj\"\nmaterial = \"wood\"\nmass = 1\n";
    same(&Object::load(&write(dir.path(), "latin1.toml", toml)).unwrap());
    // A quoted line is cut and its control characters escaped.
    let o = load("long.obj", &format!("{tetra}zz \x1b[2J{}\n", "x".repeat(10_000))).0.unwrap();
    assert!(
        o.warnings[0].contains("`zz \\u{1b}[2Jxxx") && o.warnings[0].contains("x…`"),
        "{:?}",
        o.warnings
    );
    assert!(o.warnings[0].len() < 300, "{}", o.warnings[0].len());
    let o = load("stray.obj", &format!("{tetra}v 9 9 9\n")).0.unwrap();
    same(&o);
    assert!(
        o.warnings.iter().any(|w| w.contains("1 vertex that no face uses")),
        "{:?}",
        o.warnings
    );
}

/// A malformed `vertex` line of an ASCII STL is named by its number.
#[test]
fn ascii_stl_vertex_lines_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let facet = |v: &str| {
        format!(
            "facet normal 0 0 1\nouter loop\nvertex 0 0 0\n{v}\nvertex 0 1 0\nendloop\nendfacet\n"
        )
    };
    for (bad, line) in [("vertex 1 0", "vertex 1 0"), ("vertex nan 0 0", "vertex nan 0 0")] {
        write(
            dir.path(),
            "bad.stl",
            &format!("solid s\n{}{}endsolid s\n", facet("vertex 1 0 0"), facet(bad)),
        );
        let p = write(dir.path(), "s.toml", "mesh = \"bad.stl\"\nmaterial = \"wood\"\nmass = 1\n");
        let expected = ["bad.stl", "line 12", "three finite numbers", line];
        assert_invalid(&Object::load(&p).unwrap_err(), &p, "mesh", &expected);
    }
}

#[test]
fn other_field_errors() {
    let (p, e) = barrett_error("length_unit = \"mm\"", "length_unit = \"furlong\"");
    assert_invalid(&e, &p, "length_unit", &["furlong", "mm"]);
    let (p, e) = barrett_error(
        "min_deg = 0\nmax_deg = 180\n\n[[chains.joints]]\nname = \"F1 proximal\"",
        "min_degs = 0\nmax_deg = 180\n\n[[chains.joints]]\nname = \"F1 proximal\"",
    );
    assert_invalid(&e, &p, "chains[0].joints[0].min_degs", &["unknown key"]);
    let (p, e) = barrett_error("joint = \"F3 distal\"", "joint = \"F3 knuckle\"");
    assert_invalid(&e, &p, "chains[2].links[1].joint", &["F3 knuckle"]);
    let (p, e) =
        barrett_error("name = \"f2\"\nbreakaway = true", "name = \"f1\"\nbreakaway = true");
    assert_invalid(&e, &p, "dofs[2].name", &["twice"]);
    // A closing DOF held to one value could never close its finger.
    let (p, e) = barrett_error(
        "name = \"f2\"\nbreakaway = true",
        "name = \"f2\"\nbreakaway = true\nmin_deg = 30\nmax_deg = 30",
    );
    assert_invalid(&e, &p, "dofs[2].name", &["no range to close through", "30.0000°", "`closing`"]);
    // Limits that span more than a turn load, with a warning naming the joint.
    let text = barrett_text();
    let spread = "min_deg = 0\nmax_deg = 180\n\n[[chains.joints]]\nname = \"F1 proximal\"";
    assert_eq!(text.matches(spread).count(), 1);
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "turns.toml", &text.replace(spread, &spread.replace("180", "3600")));
    let h = Hand::load(&p).unwrap();
    assert_eq!(h.warnings.len(), 1, "{:?}", h.warnings);
    for w in ["chains[0].joints[0].min_deg", "3600°", "more than a turn"] {
        assert!(h.warnings[0].contains(w), "{w:?} missing from {:?}", h.warnings);
    }
    assert!(Hand::load(&write(dir.path(), "b.toml", &text)).unwrap().warnings.is_empty());
    // A DOF's radians beyond a turn load with a warning naming its degrees key (a geared DOF
    // may span more than a turn); they had loaded silently. A default there is out of range, an
    // error with the same hint.
    let spread_dof = "name = \"spread\"          # F1 and F2 spread synchronously\ndefault_deg = 0";
    assert_eq!(text.matches(spread_dof).count(), 1);
    let radians = text.replace(spread_dof, &format!("{spread_dof}\nmin = -11\nmax = 92"));
    let h = Hand::load(&write(dir.path(), "radians.toml", &radians)).unwrap();
    assert_eq!(h.warnings.len(), 2, "{:?}", h.warnings);
    for (w, words) in h.warnings.iter().zip([["dofs[0].min", "-630°"], ["dofs[0].max", "5271°"]])
    {
        for word in words.iter().chain(&["more than a turn", "_deg`"]) {
            assert!(w.contains(word), "{word:?} missing from {w:?}");
        }
    }
    assert_eq!((h.dofs[0].min, h.dofs[0].max), (0.0, std::f64::consts::PI), "the joints' range");
    let (p, e) = barrett_error(spread_dof, &spread_dof.replace("default_deg = 0", "default = 30"));
    assert_invalid(&e, &p, "dofs[0].default", &["1718.8734°", "for degrees use `default_deg`"]);
    // A coupling ratio of 1e-300 gave the DOF a 300-digit range.
    let f1_distal = "name = \"F1 distal\"\ntheta_deg = 40\na = 55\ndof = \"f1\"\nratio = ";
    for bad in ["1e-300", "-1e-5", "20000"] {
        let (p, e) =
            barrett_error(&format!("{f1_distal}0.3333333333333333"), &format!("{f1_distal}{bad}"));
        assert_invalid(&e, &p, "chains[0].joints[2].ratio", &["0.0001 to 10000", bad]);
    }
    let (p, e) = barrett_error(
        "ratio = 0.3333333333333333\nmin_deg = 0\nmax_deg = 48\n\n[[chains.links]]\nname = \"F3",
        "ratio = 0\nmin_deg = 0\nmax_deg = 48\n\n[[chains.links]]\nname = \"F3",
    );
    assert_invalid(&e, &p, "chains[2].joints[1].ratio", &["0.0001 to 10000", "found 0"]);
}

#[test]
fn material_override_file() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "m.toml", "[[pair]]\na = \"rubber\"\nb = \"ice\"\nmu = 0.05\n\n[[pair]]\na = \"plastic\"\nb = \"rubber\"\nmu = 0.8\n");
    let t = MaterialTable::load(&p).unwrap();
    assert_eq!(t.mu("ice", "rubber"), Some(0.05));
    assert_eq!(t.mu("rubber", "plastic"), Some(0.8)); // overridden
    assert_eq!(t.mu("wood", "stone"), Some(0.6)); // built-in kept
    assert_eq!(t.mu("ice", "frictionless"), Some(0.0));
    assert!(t.contains("ice"));
    let p = write(dir.path(), "bad.toml", "[[pair]]\na = \"rubber\"\nb = \"ice\"\nmu = -1\n");
    assert_invalid(&MaterialTable::load(&p).unwrap_err(), &p, "pair[0].mu", &["from 0 to 1e6"]);
    // Above 1e6 the hull loses its precision (μ = 1e9 failed as flat where 1e8 closed).
    let p = write(dir.path(), "huge.toml", "[[pair]]\na = \"rubber\"\nb = \"ice\"\nmu = 1e9\n");
    let e = MaterialTable::load(&p).unwrap_err();
    assert_invalid(&e, &p, "pair[0].mu", &["from 0 to 1e6", "found 1e9"]);
    let p = write(dir.path(), "nan.toml", "[[pair]]\na = \"rubber\"\nb = \"ice\"\nmu = nan\n");
    assert_invalid(&MaterialTable::load(&p).unwrap_err(), &p, "pair[0].mu", &["finite"]);
    // A hand may use a material from the override table.
    let text = barrett_text().replacen("material = \"rubber\"", "material = \"ice\"", 1);
    let h = write(dir.path(), "h.toml", &text);
    assert!(Hand::load(&h).is_err());
    let t = MaterialTable::load(&write(
        dir.path(),
        "ok.toml",
        "[[pair]]\na = \"rubber\"\nb = \"ice\"\nmu = 0.05\n",
    ))
    .unwrap();
    assert_eq!(Hand::load_with(&h, &t).unwrap().palm.material, "ice");
}

mod fuzz {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(200))]
        /// Replacing any number in a shipped hand file by an arbitrary value never panics: the
        /// loader returns a hand or an error.
        #[test]
        fn hand_loader_never_panics(file in 0usize..3, which in 0usize..400,
                                    value in prop_oneof![
                                        Just("nan".to_string()), Just("-inf".to_string()), Just("0".to_string()),
                                        Just("1e308".to_string()), Just("-1e-320".to_string()), Just("\"x\"".to_string()),
                                        Just("[]".to_string()), Just("[1, 2]".to_string()), Just("{}".to_string()),
                                        (-1e4f64..1e4).prop_map(|x| format!("{x}")),
                                    ]) {
            let name = ["barrett.toml", "dlr.toml", "gripper.toml"][file];
            let text = std::fs::read_to_string(root().join("hands").join(name)).unwrap();
            // Find the `which`-th "= <number>" and replace the number.
            let mut spans = Vec::new();
            for (i, _) in text.match_indices("= ") {
                let rest = &text[i + 2..];
                let n = rest.find(|c: char| !(c.is_ascii_digit() || c == '-' || c == '.')).unwrap_or(rest.len());
                if n > 0 && rest[..n].parse::<f64>().is_ok() {
                    spans.push((i + 2, i + 2 + n));
                }
            }
            prop_assume!(!spans.is_empty());
            let (a, b) = spans[which % spans.len()];
            let mutated = format!("{}{}{}", &text[..a], value, &text[b..]);
            let dir = tempfile::tempdir().unwrap();
            let p = write(dir.path(), name, &mutated);
            if let Ok(h) = Hand::load(&p) {
                for d in &h.dofs {
                    prop_assert!(d.min.is_finite() && d.max.is_finite() && d.min <= d.max);
                    prop_assert!(d.default >= d.min && d.default <= d.max);
                }
            }
        }
    }
}

mod mesh_fuzz {
    use super::*;
    use grasp_opt::model::mesh_io::read_mesh;
    use proptest::prelude::*;

    fn line() -> impl Strategy<Value = String> {
        let num = prop_oneof![
            Just("0".to_string()),
            Just("1".to_string()),
            Just("-1".to_string()),
            Just("nan".to_string()),
            Just("1e999".to_string()),
            Just("x".to_string()),
            Just("3".to_string()),
            Just("-7".to_string()),
            Just("99999999999".to_string()),
            Just("1/2/3".to_string()),
            Just("2//1".to_string())
        ];
        (
            prop_oneof![
                Just("v"),
                Just("f"),
                Just("vn"),
                Just("#"),
                Just("OFF"),
                Just("3"),
                Just("4"),
                Just("g")
            ],
            proptest::collection::vec(num, 0..5),
        )
            .prop_map(|(k, ns)| format!("{k} {}", ns.join(" ")))
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(300))]
        /// Garbage OBJ / OFF / STL files give an error or a mesh, never a panic.
        #[test]
        fn mesh_readers_never_panic(lines in proptest::collection::vec(line(), 0..12), ext in 0usize..3,
                                    bytes in proptest::collection::vec(any::<u8>(), 0..200)) {
            let dir = tempfile::tempdir().unwrap();
            let name = ["m.obj", "m.off", "m.stl"][ext];
            let p = dir.path().join(name);
            if ext == 2 {
                std::fs::write(&p, &bytes).unwrap();
            } else {
                std::fs::write(&p, lines.join("\n")).unwrap();
            }
            if let Ok(m) = read_mesh(&p) {
                for t in &m.triangles {
                    prop_assert!(t.iter().all(|&i| (i as usize) < m.vertices.len()));
                }
                let obj = write(dir.path(), "o.toml", &format!("mesh = \"{name}\"\nmaterial = \"wood\"\nmass = 1\n"));
                let _ = Object::load(&obj);
            }
        }
    }
}

/// A name with a control character (a line break, a terminal's escape sequence) is refused, as
/// the text output would carry it raw.
#[test]
fn names_with_control_characters_are_rejected() {
    let (p, e) = barrett_error("name = \"F1 distal link\"", "name = \"F1\\u001b[2J link\"");
    assert_invalid(&e, &p, "chains[0].links[1].name", &["control characters", "\\u{1b}"]);
}

/// A DH angle in degrees of more than a turn is a slip too (as one in radians is); joint limits
/// that far apart load with a warning (`other_field_errors`).
#[test]
fn an_angle_in_degrees_beyond_a_turn_is_refused() {
    let (p, e) = barrett_error("\"F1 distal\"\ntheta_deg = 40", "\"F1 distal\"\ntheta_deg = 1e9");
    assert_invalid(&e, &p, "chains[0].joints[2].theta_deg", &["1e9°", "more than a turn"]);
    let (p, e) = barrett_error("\"F1 distal\"\ntheta_deg = 40", "\"F1 distal\"\ntheta_deg = -400");
    assert_invalid(&e, &p, "chains[0].joints[2].theta_deg", &["-400°", "within ±360°"]);
}

/// `segments` on a shape with no round part is refused; breakaway on a DOF that closes no chain,
/// and a default on a closing DOF, load with a warning that names them.
#[test]
fn settings_that_do_nothing_are_named() {
    let (p, e) = barrett_error(
        "joint = \"F1 distal\"\nbox = [55, 16, 22]",
        "joint = \"F1 distal\"\nbox = [55, 16, 22]\nsegments = 8",
    );
    assert_invalid(&e, &p, "chains[0].links[1].segments", &["`box` piece", "no round part"]);
    let text =
        barrett_text().replacen("default_deg = 0\n", "default_deg = 0\nbreakaway = true\n", 1);
    let dir = tempfile::tempdir().unwrap();
    let hand = Hand::load(&write(dir.path(), "h.toml", &text)).unwrap();
    let w: Vec<&String> = hand.warnings.iter().filter(|w| w.contains("breakaway")).collect();
    assert_eq!(w.len(), 1, "{:?}", hand.warnings);
    assert!(
        w[0].contains("dofs[0].breakaway") && w[0].contains("`spread` closes no chain"),
        "{w:?}"
    );
    // A closing DOF's default: the locator closes it from the open end of its range anyway.
    let text = barrett_text().replacen(
        "name = \"f2\"\nbreakaway = true\n",
        "name = \"f2\"\nbreakaway = true\ndefault_deg = 30\n",
        1,
    );
    let hand = Hand::load(&write(dir.path(), "h.toml", &text)).unwrap();
    assert_eq!(hand.warnings.len(), 1, "{:?}", hand.warnings);
    // A default the file does not give warns of nothing, whichever end is open: the gripper's
    // jaws closing toward −, from the top of `grip`'s range, where the unset default is 0.
    let gripper = std::fs::read_to_string(root().join("hands/gripper.toml")).unwrap().replace(
        "closing = { dof = \"grip\", direction = \"+\" }",
        "closing = { dof = \"grip\", direction = \"-\" }",
    );
    let jaws = Hand::load(&write(dir.path(), "g.toml", &gripper)).unwrap();
    assert!(jaws.warnings.is_empty(), "{:?}", jaws.warnings);
    assert!(
        // The key given (it had read `dofs[2].default` for `default_deg`).
        hand.warnings[0].starts_with("dofs[2].default_deg: `f2` is a closing DOF")
            && hand.warnings[0].contains("does nothing"),
        "{:?}",
        hand.warnings
    );
}

/// A file that is not UTF-8 text says where the first bad byte is; a file over the size limit
/// is refused before it is read (reading it could exhaust the memory and abort).
#[test]
fn unreadable_text_and_oversized_files_say_why() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("latin1.toml");
    let mut bytes = b"name = \"x\"\n# caf".to_vec();
    bytes.extend([0xe9, b'\n']);
    std::fs::write(&p, &bytes).unwrap();
    let e = Hand::load(&p).unwrap_err().to_string();
    assert!(e.contains("not UTF-8 text (line 2, byte 6 of the line)"), "{e}");
    let big = dir.path().join("big.stl");
    let f = std::fs::File::create(&big).unwrap();
    f.set_len(grasp_opt::error::MAX_FILE_BYTES + 1).unwrap();
    let e = grasp_opt::model::mesh_io::read_mesh(&big).unwrap_err().to_string();
    assert!(e.contains("1073741825 bytes") && e.contains("up to 1073741824 bytes"), "{e}");
}

/// A hand with a non-closing prismatic DOF `width` (0 to 20 mm) under one closing finger.
const SLIDING_FINGER_HAND: &str = r#"
name = "sliding finger"
length_unit = "mm"
material = "rubber"

[[dofs]]
name = "width"
min = 0
max = 20

[[dofs]]
name = "close"

[palm]
name = "palm"
material = "metal"
box = [80, 100, 20]
center = [0, 0, -10]

[[chains]]
name = "A"
base = { translation = [0, 40, 0] }
closing = { dof = "close", direction = "+" }

[[chains.joints]]
name = "A slide"
type = "prismatic"
theta_deg = -90
alpha_deg = -90
dof = "width"
min = 0
max = 20

[[chains.joints]]
name = "A proximal"
theta_deg = -90
a = 60
dof = "close"
min_deg = 0
max_deg = 100

[[chains.links]]
name = "A link"
joint = "A proximal"
box = [60, 16, 16]
center = [-30, 0, 0]
"#;

/// A plain `[dofs]` value is in radians for a revolute DOF and in the file's `length_unit` for a
/// prismatic one (as a hand file's lengths are); `_mm` and `_deg` say their unit. Out of range,
/// the error says how a plain value is read.
#[test]
fn a_plain_dof_value_is_in_radians_or_the_files_length_unit() {
    let dir = tempfile::tempdir().unwrap();
    let hand = write(dir.path(), "hand.toml", SLIDING_FINGER_HAND);
    let object = root().join("objects/box.toml");
    let grasp = |unit: &str, dofs: &str| {
        let text = format!(
            "hand = {:?}\nobject = {:?}\n{unit}\n[wrist]\ntranslation = [0, 0, 0.2]\n[dofs]\n{dofs}\n",
            hand.display().to_string(),
            object.display().to_string()
        );
        let p = write(dir.path(), "grasp.toml", &text);
        (grasp_opt::model::grasp::GraspFile::load(&p), p)
    };
    let width =
        |g: &grasp_opt::model::grasp::GraspFile| g.config.dofs[g.hand.dof_index("width").unwrap()];
    for (unit, dofs) in [
        ("length_unit = \"mm\"", "width = 10"),
        ("length_unit = \"cm\"", "width = 1"),
        ("", "width = 0.01"),
        ("", "width_mm = 10"),
    ] {
        let (g, _) = grasp(unit, dofs);
        let g = g.unwrap_or_else(|e| panic!("{unit} {dofs}: {e}"));
        assert!((width(&g) - 0.01).abs() < 1e-15, "{unit} {dofs}: {}", width(&g));
    }
    let (g, p) = grasp("", "width = 10");
    assert_invalid(
        &g.err().unwrap_or_else(|| panic!("10 m is out of range")),
        &p,
        "dofs.width",
        &["10 m is outside the DOF's range [0, 0.02] m", "length_unit (m)", "`width_mm`"],
    );
    let (g, p) = grasp("length_unit = \"mm\"", "width = 30");
    assert_invalid(
        &g.err().unwrap_or_else(|| panic!("30 mm is out of range")),
        &p,
        "dofs.width",
        &["30 mm is outside the DOF's range [0, 20] mm"],
    );
    let start = root().join("starts/paper-barrett-2.toml");
    let text = std::fs::read_to_string(&start)
        .unwrap()
        .replace("\"../", &format!("\"{}/", root().display()))
        .replacen("spread_deg = ", "spread = 30 #", 1);
    let p = write(dir.path(), "spread.toml", &text);
    let e = grasp_opt::model::grasp::GraspFile::load(&p).err();
    assert_invalid(
        &e.expect("30 rad is out of range"),
        &p,
        "dofs.spread",
        &["30 rad", "radians; `spread_deg` gives degrees"],
    );
}

/// A hand file in mm without `length_unit` loads (a 55 m link is not impossible to compute with)
/// but warns of each piece longer than a hand's link; a grasp file whose wrist is tens of metres
/// from the object warns too.
#[test]
fn lengths_that_look_like_millimetres_read_as_metres_warn() {
    let text = barrett_text().replacen("length_unit = \"mm\"\n", "", 1);
    let dir = tempfile::tempdir().unwrap();
    let hand = Hand::load(&write(dir.path(), "h.toml", &text)).unwrap();
    let large: Vec<&String> =
        hand.warnings.iter().filter(|w| w.contains("more than a hand's link")).collect();
    assert!(!large.is_empty(), "{:?}", hand.warnings);
    assert!(
        large.iter().any(|w| w.starts_with("chains[0].links[1].box: the piece is 55")),
        "{large:?}"
    );
    assert!(Hand::load(&root().join("hands/barrett.toml")).unwrap().warnings.is_empty());

    let start = std::fs::read_to_string(root().join("starts/paper-barrett-2.toml"))
        .unwrap()
        .replace("\"../", &format!("\"{}/", root().display()));
    let load = |text: &str| {
        let p = write(dir.path(), "grasp.toml", text);
        grasp_opt::model::grasp::GraspFile::load(&p).unwrap()
    };
    assert_eq!(load(&start).far_wrist_warning(), None);
    let far = load(&start.replacen("length_unit = \"mm\"\n", "", 1)).far_wrist_warning();
    assert!(
        // Four digits of a computed distance (it had printed all 17).
        far.as_deref().is_some_and(|w| w.contains("is 37.69 m from the object's centre of mass")),
        "{far:?}"
    );
}

/// A chain whose joint a closing DOF drives, but which has no `closing` itself, is told how to
/// give it one.
#[test]
fn a_chain_driven_by_a_closing_dof_without_closing_is_told_the_fix() {
    let text = std::fs::read_to_string(root().join("hands/gripper.toml")).unwrap();
    let line = "closing = { dof = \"grip\", direction = \"+\" }\n";
    let at = text.rfind(line).expect("the second jaw's closing");
    let text = format!("{}{}", &text[..at], &text[at + line.len()..]);
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "g.toml", &text);
    let e = Hand::load(&p).expect_err("a jaw driven by grip without closing");
    assert_invalid(
        &e,
        &p,
        "chains[1].joints",
        &["which closes chain", "has no `closing`: give it `closing = { dof = \"grip\""],
    );
}
