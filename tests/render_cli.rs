//! `grasp-opt render`: pictures of the declared size, not blank, different for different
//! grasps; the glb and OBJ exports parse; the quality surface from a grid CSV; the same pictures
//! as SVG; bad input exits 2.

use std::path::Path;

mod common;

use common::cli::{grasp1_grid, grasp_opt};

fn render(grasp: &str, dir: &Path, extra: &[&str]) {
    let mut args = vec!["render", grasp, "--out", dir.to_str().expect("utf-8")];
    args.extend_from_slice(extra);
    let out = grasp_opt(&args);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
}

fn picture(path: &Path) -> image::RgbImage {
    image::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())).to_rgb8()
}

/// Distinct colours in a picture (a blank one has 1).
fn colours(img: &image::RgbImage) -> usize {
    let mut set: Vec<[u8; 3]> = img.pixels().map(|p| p.0).collect();
    set.sort_unstable();
    set.dedup();
    set.len()
}

const PICTURES: [&str; 10] = [
    "grasp-views.png",
    "grasp-front.png",
    "grasp-side.png",
    "grasp-top.png",
    "grasp-oblique.png",
    "slices.png",
    "slice-tau0.png",
    "slice-f0.png",
    "slice-tau-wmin.png",
    "slice-f-wmin.png",
];

#[test]
fn pictures_have_the_size_are_not_blank_and_differ_between_grasps() {
    let a = tempfile::tempdir().expect("dir");
    let b = tempfile::tempdir().expect("dir");
    render("starts/paper-barrett-1.toml", a.path(), &["--size", "400x300"]);
    render("starts/paper-barrett-2.toml", b.path(), &["--size", "400x300"]);
    for name in PICTURES {
        let pa = picture(&a.path().join(name));
        let pb = picture(&b.path().join(name));
        assert_eq!(pa.dimensions(), (400, 300), "{name}");
        assert!(colours(&pa) > 20, "{name} looks blank");
        // Not only white: at least 5 % of the pixels are drawn.
        let drawn = pa.pixels().filter(|p| p.0 != [255, 255, 255]).count();
        assert!(drawn > 400 * 300 / 20, "{name}: {drawn} pixels drawn");
        let differ = pa.pixels().zip(pb.pixels()).filter(|(x, y)| x != y).count();
        assert!(differ > 500, "{name}: grasps 1 and 2 differ in only {differ} pixels");
    }
}

fn u32_at(b: &[u8], i: usize) -> usize {
    u32::from_le_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]]) as usize
}

#[test]
fn glb_and_obj_exports_parse() {
    let dir = tempfile::tempdir().expect("dir");
    render("starts/paper-barrett-1.toml", dir.path(), &["--size", "200x150"]);
    let glb = std::fs::read(dir.path().join("scene.glb")).expect("glb");
    assert_eq!(&glb[0..4], b"glTF");
    assert_eq!(u32_at(&glb, 4), 2);
    assert_eq!(u32_at(&glb, 8), glb.len());
    let json_len = u32_at(&glb, 12);
    assert_eq!(&glb[16..20], b"JSON");
    assert_eq!(json_len % 4, 0);
    let doc: serde_json::Value = serde_json::from_slice(&glb[20..20 + json_len]).expect("json");
    assert_eq!(doc["asset"]["version"], "2.0");
    let bin_at = 20 + json_len;
    let bin_len = u32_at(&glb, bin_at);
    assert_eq!(&glb[bin_at + 4..bin_at + 8], b"BIN\0");
    assert_eq!(bin_at + 8 + bin_len, glb.len());
    assert_eq!(doc["buffers"][0]["byteLength"].as_u64(), Some(bin_len as u64));
    let meshes = doc["meshes"].as_array().expect("meshes");
    assert!(meshes.len() >= 5, "object, palm, links, cones");
    // One root node holds every mesh's node, turned so that the object frame's +z is glTF's up
    // (+y): the quaternion (x, y, z, w) of −90° about x.
    let nodes = doc["nodes"].as_array().expect("nodes");
    let roots = doc["scenes"][0]["nodes"].as_array().expect("scene nodes");
    assert_eq!(roots.len(), 1);
    let root = &nodes[roots[0].as_u64().expect("index") as usize];
    assert_eq!(root["name"], "object frame (z up)");
    let children: Vec<u64> =
        root["children"].as_array().expect("children").iter().filter_map(|c| c.as_u64()).collect();
    let mesh_nodes: Vec<u64> =
        (0..nodes.len() as u64).filter(|&i| nodes[i as usize]["mesh"].is_u64()).collect();
    assert_eq!((children.clone(), mesh_nodes.len()), (mesh_nodes, meshes.len()));
    let q: Vec<f64> =
        root["rotation"].as_array().expect("rotation").iter().filter_map(|v| v.as_f64()).collect();
    let (x, w) = (q[0], q[3]);
    assert!(q[1] == 0.0 && q[2] == 0.0 && (x * x + w * w - 1.0).abs() < 1e-12);
    // The rotation's image of +z (its matrix's third column) is (2(xz + wy), 2(yz − wx),
    // 1 − 2(x² + y²)) = +y.
    assert!((-2.0 * w * x - 1.0).abs() < 1e-12 && (1.0 - 2.0 * x * x).abs() < 1e-12, "{q:?}");
    for view in doc["bufferViews"].as_array().expect("views") {
        let end = view["byteOffset"].as_u64().expect("offset")
            + view["byteLength"].as_u64().expect("len");
        assert!(end as usize <= bin_len);
    }
    for acc in doc["accessors"].as_array().expect("accessors") {
        let view = &doc["bufferViews"][acc["bufferView"].as_u64().expect("view") as usize];
        assert_eq!(
            acc["count"].as_u64().expect("count") * 12,
            view["byteLength"].as_u64().expect("len")
        );
    }
    // OBJ: every face refers to existing vertices; the face count is the scene's.
    let obj = std::fs::read_to_string(dir.path().join("scene.obj")).expect("obj");
    let nv = obj.lines().filter(|l| l.starts_with("v ")).count();
    let faces: Vec<Vec<usize>> = obj
        .lines()
        .filter_map(|l| l.strip_prefix("f "))
        .map(|l| l.split_whitespace().map(|i| i.parse().expect("index")).collect())
        .collect();
    assert!(faces.len() > 44, "at least the phone's 44 triangles");
    assert!(faces.iter().flatten().all(|&i| i >= 1 && i <= nv));
    // The phone is the first object: its 44 triangles share its 24 vertices (a part is one
    // surface, not loose triangles), each edge used once each way.
    let first: Vec<&str> = obj
        .lines()
        .skip_while(|l| !l.starts_with("o "))
        .skip(1)
        .take_while(|l| !l.starts_with("o "))
        .collect();
    assert_eq!(first.iter().filter(|l| l.starts_with("v ")).count(), 24);
    let phone = &faces[..44];
    assert_eq!(first.iter().filter(|l| l.starts_with("f ")).count(), 44);
    let mut edges: Vec<(usize, usize)> =
        phone.iter().flat_map(|f| (0..3).map(move |k| (f[k], f[(k + 1) % 3]))).collect();
    edges.sort();
    for &(a, b) in &edges {
        assert!(edges.binary_search(&(b, a)).is_ok(), "edge {a}-{b} has no twin");
    }
    edges.dedup();
    assert_eq!(edges.len(), 132, "each directed edge once");
    // The slice OBJs.
    let slice = std::fs::read_to_string(dir.path().join("slice-tau0.obj")).expect("slice obj");
    let sv = slice.lines().filter(|l| l.starts_with("v ")).count();
    assert!(sv >= 4);
    for l in slice.lines().filter_map(|l| l.strip_prefix("f ")) {
        assert!(l
            .split_whitespace()
            .all(|i| (1..=sv).contains(&i.parse::<usize>().expect("index"))));
    }
}

#[test]
fn surface_from_a_grid_csv() {
    let dir = tempfile::tempdir().expect("dir");
    let csv = dir.path().join("grid.csv");
    let csv_s = csv.to_str().expect("utf-8");
    grasp1_grid(csv_s, &[]);
    let out_dir = dir.path().join("pics");
    let out = grasp_opt(&[
        "render",
        "--grid-csv",
        csv_s,
        "--out",
        out_dir.to_str().expect("utf-8"),
        "--size",
        "500x400",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    for name in ["surface.png", "surface-3d.png"] {
        let img = picture(&out_dir.join(name));
        assert_eq!(img.dimensions(), (500, 400), "{name}");
        assert!(colours(&img) > 20, "{name}");
    }
    // As SVG: the grid's cells as rectangles, the best point in the caption.
    let svg_dir = dir.path().join("svg");
    let svg_dir_s = svg_dir.to_str().expect("utf-8");
    let out = grasp_opt(&["render", "--grid-csv", csv_s, "--out", svg_dir_s, "--format", "svg"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let surface = std::fs::read_to_string(svg_dir.join("surface.svg")).expect("surface.svg");
    assert!(surface.matches("<rect").count() > 25, "a cell per grid point and the colour bar");
    assert!(surface.contains("best ε = 0.3390"), "the caption names the best point");
    assert!(svg_dir.join("surface-3d.svg").exists());
}

/// A surface with no best point says why in its caption, in the map and the 3-D view: points
/// that touch but are not force closure, or no feasible point at all.
#[test]
fn a_surface_without_force_closure_says_why() {
    let dir = tempfile::tempdir().expect("dir");
    let head = "y,z,feasible,force_closure,epsilon,volume,contacts\n";
    let row = |y: f64, z: f64, feasible: bool| {
        format!("{y},{z},{feasible},false,0,0,{}\n", if feasible { 2 } else { 0 })
    };
    for (name, feasible, caption) in [
        ("touching", true, "no grid point is force closure"),
        ("inside", false, "no feasible grid point"),
    ] {
        let mut text = head.to_string();
        for y in [0.0, 0.01] {
            for z in [0.0, 0.01] {
                text.push_str(&row(y, z, feasible));
            }
        }
        let csv = dir.path().join(format!("{name}.csv"));
        std::fs::write(&csv, text).expect("csv");
        let out_dir = dir.path().join(name);
        let out = grasp_opt(&[
            "render",
            "--grid-csv",
            csv.to_str().expect("utf-8"),
            "--out",
            out_dir.to_str().expect("utf-8"),
            "--format",
            "svg",
        ]);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        for file in ["surface.svg", "surface-3d.svg"] {
            let surface = std::fs::read_to_string(out_dir.join(file)).expect("the surface");
            assert!(
                surface.contains(caption),
                "{name}, {file}: the caption should say {caption:?}"
            );
        }
    }
}

#[test]
fn bad_input_exits_2() {
    let dir = tempfile::tempdir().expect("dir");
    let d = dir.path().to_str().expect("utf-8");
    let bad_csv = dir.path().join("bad.csv");
    std::fs::write(&bad_csv, "not,a,grid\n1,2,3\n").expect("write");
    for args in [
        vec!["render", "starts/paper-barrett-1.toml", "--out", d, "--size", "10x"],
        vec!["render", "starts/does-not-exist.toml", "--out", d],
        vec!["render", "--out", d],
        vec!["render", "--grid-csv", bad_csv.to_str().expect("utf-8"), "--out", d],
    ] {
        let out = grasp_opt(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        assert!(String::from_utf8_lossy(&out.stderr).starts_with("error:"), "{args:?}");
    }
}

#[test]
fn an_infeasible_grasp_still_renders_with_its_reason() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("starts/paper-barrett-1.toml")).expect("start");
    let text: String = text
        .replace("../hands", root.join("hands").to_str().expect("utf-8"))
        .replace("../objects", root.join("objects").to_str().expect("utf-8"))
        .lines()
        .map(|l| if l.starts_with("translation") { "translation = [0.0, 0.0, 0.0]" } else { l })
        .collect::<Vec<_>>()
        .join("\n");
    let dir = tempfile::tempdir().expect("dir");
    let start = dir.path().join("inside.toml");
    std::fs::write(&start, text).expect("write");
    let out_dir = dir.path().join("pics");
    render(start.to_str().expect("utf-8"), &out_dir, &["--size", "320x240", "--composites"]);
    for name in ["grasp-views.png", "slices.png"] {
        assert_eq!(picture(&out_dir.join(name)).dimensions(), (320, 240), "{name}");
    }
    assert!(!out_dir.join("scene.glb").exists(), "--composites writes no exports");
}

/// The files `render` printed, relative to `dir`.
fn written(out: &std::process::Output, dir: &Path) -> Vec<String> {
    let printed = String::from_utf8_lossy(&out.stdout);
    printed
        .lines()
        .map(|l| Path::new(l).strip_prefix(dir).expect("inside --out").display().to_string())
        .collect()
}

#[test]
fn svg_pictures_are_the_png_set_with_size_faces_and_captions() {
    let png = tempfile::tempdir().expect("dir");
    let svg = tempfile::tempdir().expect("dir");
    let other = tempfile::tempdir().expect("dir");
    let run = |grasp: &str, dir: &Path, extra: &[&str]| {
        let mut args = vec!["render", grasp, "--out", dir.to_str().expect("utf-8")];
        args.extend_from_slice(&["--size", "400x300"]);
        args.extend_from_slice(extra);
        let out = grasp_opt(&args);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        written(&out, dir)
    };
    let grasp1 = "starts/paper-barrett-1.toml";
    let as_png = run(grasp1, png.path(), &[]);
    let as_svg = run(grasp1, svg.path(), &["--format", "svg"]);
    run("starts/paper-barrett-2.toml", other.path(), &["--format", "svg"]);
    // The same files, each picture's extension .svg for .png; the exports are unchanged.
    let renamed: Vec<String> = as_png.iter().map(|f| f.replace(".png", ".svg")).collect();
    assert_eq!(as_svg, renamed);
    for export in ["scene.glb", "scene.obj", "slice-tau0.obj"] {
        let a = std::fs::read(png.path().join(export)).expect("png run's export");
        assert_eq!(std::fs::read(svg.path().join(export)).expect("svg run's export"), a);
    }
    for name in PICTURES {
        let name = name.replace(".png", ".svg");
        let read = |dir: &Path| std::fs::read_to_string(dir.join(&name)).expect("svg");
        let text = read(svg.path());
        assert!(text.starts_with(r#"<svg width="400" height="300""#), "{name}: {:.80}", text);
        assert!(text.trim_end().ends_with("</svg>"), "{name}");
        assert!(text.matches("<polygon").count() > 20, "{name}: too few faces");
        assert!(text.contains("<text"), "{name}: no text");
        assert_ne!(text, read(other.path()), "{name}: grasps 1 and 2 give the same picture");
    }
    // The captions are text: the hand, the object and grasp 1's quality (`eval`'s ε 0.3390).
    let views = std::fs::read_to_string(svg.path().join("grasp-views.svg")).expect("svg");
    let texts: Vec<&str> = views.lines().map(str::trim).collect();
    for caption in ["front", "side", "Barrett BH8 on phone"] {
        assert!(texts.contains(&caption), "grasp-views.svg lacks the text {caption:?}");
    }
    assert!(
        texts.iter().any(|t| t.starts_with("ε = 0.3390 ")),
        "grasp-views.svg lacks grasp 1's quality line"
    );
}

/// An arrow's name is left out in a view where the arrow is a dot (it points at the viewer, or
/// is tiny), where it lay on the other names there: in the unstable grasp's views (its worst
/// torque is 0.0002) "τ worst" sat exactly on the y axis's name in the front view, on x's in the
/// side view and on z's in the top view. No two texts of a view share a place now, and the
/// exports name each arrow.
#[test]
fn no_two_labels_of_a_view_sit_on_one_place() {
    let dir = tempfile::tempdir().expect("dir");
    for grasp in ["starts/paper-barrett-unstable.toml", "starts/paper-barrett-1.toml"] {
        let out_dir = dir.path().join(Path::new(grasp).file_stem().unwrap());
        let out_s = out_dir.to_str().expect("utf-8");
        let out = grasp_opt(&["render", grasp, "--out", out_s, "--format", "svg"]);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        for view in ["front", "side", "top", "oblique"] {
            let svg = std::fs::read_to_string(out_dir.join(format!("grasp-{view}.svg"))).unwrap();
            // Each text's `x="…" y="…"`, the start of its element.
            let mut places: Vec<&str> = svg
                .lines()
                .filter_map(|l| l.trim_start().strip_prefix("<text "))
                .map(|l| &l[..l.find(" dy=").expect("a text's position")])
                .collect();
            let all = places.len();
            places.sort();
            places.dedup();
            assert_eq!(places.len(), all, "{grasp}, {view}: two texts in one place");
        }
        let glb = std::fs::read(out_dir.join("scene.glb")).unwrap();
        let json = String::from_utf8_lossy(&glb);
        for name in ["\"name\":\"x\"", "\"name\":\"f worst\""] {
            assert!(json.contains(name), "{grasp}: scene.glb names no {name}");
        }
    }
}

/// A slice OBJ an earlier run left in `--out` is removed, with a warning, when this grasp's
/// slice is flat or empty: grasp 1's `slice-f0.obj` had stayed beside the unstable grasp's
/// pictures (whose f = 0 slice is empty) and passed for its own.
#[test]
fn an_earlier_runs_slice_is_not_left_to_pass_for_this_ones() {
    let dir = tempfile::tempdir().expect("dir");
    let out = dir.path().to_str().expect("utf-8");
    for grasp in ["starts/paper-barrett-1.toml", "starts/paper-barrett-unstable.toml"] {
        let run = grasp_opt(&["render", grasp, "--out", out]);
        assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
        let printed = String::from_utf8_lossy(&run.stdout);
        for slice in ["slice-f0.obj", "slice-tau0.obj"] {
            let path = dir.path().join(slice);
            assert_eq!(path.exists(), printed.contains(slice), "{grasp}: {slice}");
        }
        if grasp.ends_with("unstable.toml") {
            let err = String::from_utf8_lossy(&run.stderr);
            assert!(
                err.contains("removed") && err.contains("slice-f0.obj, an earlier run's"),
                "{err}"
            );
        }
    }
}

/// The slice OBJs of the plane- and line-contact grasps (1, 3 and 4), whose 6-D hulls have many
/// facets nearly alike, hold no slivers: no face of area under 1e-8 of the size squared, no two
/// vertices closer than 1e-6 of the size (the size: the largest distance of a vertex from the
/// vertices' mean), each face outward (its normal away from the mean), and each edge once each
/// way. Grasp 1's `slice-tau0.obj` had 229 such faces and 209 such pairs.
#[test]
fn slice_objs_hold_no_slivers() {
    for grasp in
        ["starts/paper-barrett-1.toml", "starts/paper-barrett-3.toml", "starts/paper-dlr-4.toml"]
    {
        let dir = tempfile::tempdir().expect("dir");
        render(grasp, dir.path(), &["--size", "200x150"]);
        for stem in ["tau0", "f0", "tau-wmin", "f-wmin"] {
            let path = dir.path().join(format!("slice-{stem}.obj"));
            let text = std::fs::read_to_string(&path).expect("slice obj");
            let what = format!("{grasp} slice-{stem}.obj");
            let number = |s: &str| s.parse::<f64>().expect("number");
            let vertices: Vec<[f64; 3]> = text
                .lines()
                .filter_map(|l| l.strip_prefix("v "))
                .map(|l| {
                    let c: Vec<f64> = l.split_whitespace().map(number).collect();
                    [c[0], c[1], c[2]]
                })
                .collect();
            let faces: Vec<Vec<usize>> = text
                .lines()
                .filter_map(|l| l.strip_prefix("f "))
                .map(|l| {
                    l.split_whitespace().map(|i| i.parse::<usize>().expect("index") - 1).collect()
                })
                .collect();
            let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
            let cross = |a: [f64; 3], b: [f64; 3]| {
                [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
            };
            let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
            let norm = |a: [f64; 3]| dot(a, a).sqrt();
            let n = vertices.len() as f64;
            let mean = [0, 1, 2].map(|k| vertices.iter().map(|v| v[k]).sum::<f64>() / n);
            let size = vertices.iter().map(|&v| norm(sub(v, mean))).fold(0.0, f64::max);
            let mut edges = std::collections::HashMap::new();
            for f in &faces {
                let a = vertices[f[0]];
                let mut normal = [0.0; 3];
                for w in f[1..].windows(2) {
                    let t = cross(sub(vertices[w[0]], a), sub(vertices[w[1]], a));
                    normal = [normal[0] + t[0], normal[1] + t[1], normal[2] + t[2]];
                }
                let area = norm(normal) / 2.0;
                assert!(area >= 1e-8 * size * size, "{what}: face {f:?} of area {area:e}");
                let centre = [0, 1, 2].map(|k| f.iter().map(|&i| vertices[i][k]).sum::<f64>());
                let centre = centre.map(|c| c / f.len() as f64);
                assert!(dot(normal, sub(centre, mean)) > 0.0, "{what}: face {f:?} faces inward");
                for k in 0..f.len() {
                    *edges.entry((f[k], f[(k + 1) % f.len()])).or_insert(0) += 1;
                }
            }
            for (&(a, b), &count) in &edges {
                assert!(count == 1 && edges.get(&(b, a)) == Some(&1), "{what}: edge {a}-{b}");
            }
            for (i, &v) in vertices.iter().enumerate() {
                for &w in &vertices[i + 1..] {
                    let d = norm(sub(v, w));
                    assert!(d >= 1e-6 * size, "{what}: vertices {v:?} and {w:?} {d:e} apart");
                }
            }
        }
    }
}

/// A `--composites` run into a directory where a full run wrote single views and exports
/// names them (they may be of another grasp) and leaves them, and so does any run the other
/// format's pictures; into a fresh directory it warns of nothing.
#[test]
fn composites_name_an_earlier_runs_single_views() {
    let dir = tempfile::tempdir().expect("dir");
    let out = dir.path().to_str().expect("utf-8");
    let small = ["--size", "320x240"];
    let full =
        grasp_opt(&[&["render", "starts/paper-barrett-2.toml", "--out", out][..], &small].concat());
    assert!(full.status.success(), "{}", String::from_utf8_lossy(&full.stderr));
    let composites = ["render", "starts/paper-barrett-1.toml", "--composites", "--out", out];
    let run = grasp_opt(&[&composites[..], &small].concat());
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(err.contains("15 files an earlier run wrote (grasp-front.png,"), "{err}");
    assert!(err.contains("scene.mtl)") && err.contains("another grasp"), "{err}");
    assert!(dir.path().join("grasp-front.png").exists() && dir.path().join("scene.glb").exists());
    // As SVG there, the PNG pictures are named too, composites and all: 8 single views and
    // slices, 7 exports, 2 composites.
    let run = grasp_opt(&[&composites[..], &small, &["--format", "svg"]].concat());
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success() && err.contains("17 files an earlier run wrote"), "{err}");
    assert!(err.contains("grasp-views.png") && err.contains("slice-f0.png"), "{err}");
    // A full SVG run there names the 10 PNG pictures (it rewrites the exports); it had been
    // silent.
    let full_svg = ["render", "starts/paper-barrett-1.toml", "--out", out, "--format", "svg"];
    let run = grasp_opt(&[&full_svg[..], &small].concat());
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success() && err.contains("10 files an earlier run wrote"), "{err}");
    assert!(err.contains("grasp-views.png") && err.contains(": this run wrote none"), "{err}");
    let fresh = tempfile::tempdir().expect("dir");
    let fresh_out = fresh.path().to_str().expect("utf-8");
    let composites = ["render", "starts/paper-barrett-1.toml", "--composites", "--out", fresh_out];
    let run = grasp_opt(&[&composites[..], &small].concat());
    assert!(
        run.status.success() && run.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
}

/// Text grows with the picture, so a picture reads alike at any `--size`: twice the default
/// size has twice its font sizes (a 8192-px picture had 10-px captions), half of it half, and
/// below that the text stops shrinking; a caption that would then take over 40 % of a panel (a
/// 200x150 thumbnail's slices, whose four lines covered the drawings) is left out.
#[test]
fn text_scales_with_the_picture() {
    let dir = tempfile::tempdir().expect("dir");
    let picture = |size: &str, name: &str| -> String {
        let out_dir = dir.path().join(size);
        if !out_dir.exists() {
            let out_s = out_dir.to_str().expect("utf-8");
            let args = ["render", "starts/paper-barrett-1.toml", "--out", out_s, "--format", "svg"];
            let out = grasp_opt(&[&args[..], &["--composites", "--size", size]].concat());
            assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        }
        std::fs::read_to_string(out_dir.join(name)).expect("svg")
    };
    let font_sizes = |size: &str| -> Vec<f64> {
        let svg = picture(size, "grasp-views.svg");
        // The distinct sizes (title, labels, captions), smallest first.
        let mut sizes: Vec<f64> = svg
            .split("font-size=\"")
            .skip(1)
            .map(|s| s[..s.find('"').expect("a closing quote")].parse().expect("a size"))
            .collect();
        sizes.sort_by(f64::total_cmp);
        sizes.dedup();
        sizes
    };
    let base = font_sizes("800x600");
    assert!(!base.is_empty());
    for (size, ratio) in [("1600x1200", 2.0), ("1600x600", 1.0), ("400x300", 0.5), ("300x225", 0.5)]
    {
        let sizes = font_sizes(size);
        assert_eq!(sizes.len(), base.len(), "{size}");
        for (s, b) in sizes.iter().zip(&base) {
            assert!((s / b - ratio).abs() < 1e-9, "{size}: font size {s} against {b}");
        }
    }
    // The thumbnail keeps its titles and axis names at half size, without the captions (the
    // smallest font).
    let thumbnail = font_sizes("200x150");
    let halved: Vec<f64> = base[1..].iter().map(|b| b * 0.5).collect();
    assert_eq!(thumbnail, halved, "200x150 against half of {base:?}");
    let has_caption = |size: &str| picture(size, "slices.svg").contains("faces");
    assert!(has_caption("400x300") && !has_caption("200x150"));
}
