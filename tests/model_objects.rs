//! Object loading and mass properties.

use std::path::{Path, PathBuf};

use grasp_opt::model::mesh_io::{parse_obj, parse_off, read_mesh};
use grasp_opt::model::object::analyse_mesh;
use grasp_opt::model::Object;
use nalgebra::{Point3, Vector3};
use proptest::prelude::*;

fn objects() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("objects")
}

fn load(name: &str) -> Object {
    Object::load(&objects().join(name)).unwrap_or_else(|e| panic!("{e}"))
}

fn near(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

/// A unit cube [0,1]³ as 12 outward triangles.
fn unit_cube() -> (Vec<Point3<f64>>, Vec<[u32; 3]>) {
    let v: Vec<Point3<f64>> = (0..8)
        .map(|i| Point3::new((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64))
        .collect();
    // Faces as quads (outward, counter-clockwise seen from outside).
    let quads =
        [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
    let t = quads.iter().flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]).collect();
    (v, t)
}

#[test]
fn unit_cube_volume_and_com() {
    let (v, t) = unit_cube();
    let a = analyse_mesh(&v, t).unwrap();
    assert!(a.closed && a.warnings.is_empty(), "{:?}", a.warnings);
    assert!(near(a.volume, 1.0, 1e-12));
    assert!((a.center_of_mass - Point3::new(0.5, 0.5, 0.5)).norm() < 1e-12);
    assert!(near(a.max_radius, 0.75f64.sqrt(), 1e-12));
}

/// Two cubes in one closed mesh: `small` (scaled by 0.5 about `centre`) inside out, with the
/// unit cube.
fn cube_and_inverted_cube(centre: [f64; 3]) -> (Vec<Point3<f64>>, Vec<[u32; 3]>) {
    let (mut v, mut t) = unit_cube();
    let (small, faces) = unit_cube();
    let c = Vector3::from(centre);
    v.extend(small.iter().map(|p| Point3::from((p.coords - Vector3::repeat(0.5)) * 0.5 + c)));
    t.extend(faces.iter().map(|f| [f[0] + 8, f[2] + 8, f[1] + 8]));
    (v, t)
}

/// A part of a closed mesh that is inside out beside the others had its faces reversed: it is
/// flipped, with a warning. Inside another part it is a cavity: it stays, and is subtracted, also
/// when the whole mesh or one of the cavity's triangles was reversed.
#[test]
fn an_inside_out_part_is_flipped_unless_it_is_a_cavity() {
    let (v, t) = cube_and_inverted_cube([3.0, 0.5, 0.5]);
    let a = analyse_mesh(&v, t).unwrap();
    assert!(near(a.volume, 1.125, 1e-12), "{}", a.volume);
    assert_eq!(a.warnings.len(), 1, "{:?}", a.warnings);
    assert!(a.warnings[0].contains("1 of the mesh's 2 separate parts was inside out"));
    let (v, t) = cube_and_inverted_cube([0.5, 0.5, 0.5]);
    let a = analyse_mesh(&v, t.clone()).unwrap();
    assert!(near(a.volume, 0.875, 1e-12), "{}", a.volume);
    assert!(a.warnings.is_empty(), "{:?}", a.warnings);
    // The hollow cube with every face reversed: flipped whole, the cavity still a cavity.
    let reversed: Vec<[u32; 3]> = t.iter().map(|f| [f[0], f[2], f[1]]).collect();
    let a = analyse_mesh(&v, reversed).unwrap();
    assert!(near(a.volume, 0.875, 1e-12), "{}", a.volume);
    assert_eq!(a.warnings.len(), 1, "{:?}", a.warnings);
    assert!(a.warnings[0].contains("inside out (negative volume); all"), "{:?}", a.warnings);
    // One triangle of the cavity reversed (its first, where the orientation search starts): it
    // alone is re-oriented, and the cavity stays one.
    let mut one = t.clone();
    one[12].swap(1, 2);
    let a = analyse_mesh(&v, one).unwrap();
    assert!(near(a.volume, 0.875, 1e-12), "{}", a.volume);
    assert_eq!(a.warnings, vec!["1 triangle was inconsistently oriented and has been re-oriented"]);
}

/// A mesh in mm read as metres (the box, 100 m tall) loads with a warning naming the unit.
#[test]
fn a_huge_object_warns_of_its_unit() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = objects().join("box.obj");
    let text = format!("mesh = {:?}\nlength_unit = \"m\"\nmaterial = \"wood\"\nmass = 1\n", mesh);
    let p = dir.path().join("huge.toml");
    std::fs::write(&p, text).unwrap();
    let o = Object::load(&p).unwrap();
    assert!(
        o.warnings.iter().any(|w| w.contains("61.6 m") && w.contains("length_unit")),
        "{:?}",
        o.warnings
    );
    assert!(load("box.toml").warnings.is_empty());
}

/// A density outside 1 to 25 000 kg/m³ warns of the unit: the box (240 cm³, 168 g) in metres
/// read as millimetres, or its mass in grams; a `density` below 10 kg/m³ (2.7: aluminium in
/// g/cm³) warns of its unit. They had loaded silently (found by a review). An open mesh, whose
/// volume is its convex hull's, is not judged.
#[test]
fn an_implausible_density_warns_of_its_unit() {
    let dir = tempfile::tempdir().unwrap();
    let warnings = |mesh: &Path, unit: &str, amount: &str| {
        let text =
            format!("mesh = {mesh:?}\nlength_unit = \"{unit}\"\nmaterial = \"wood\"\n{amount}\n");
        let p = dir.path().join("o.toml");
        std::fs::write(&p, text).unwrap();
        Object::load(&p).unwrap().warnings
    };
    let boxed = objects().join("box.obj");
    assert_eq!(warnings(&boxed, "mm", "mass = 0.168"), Vec::<String>::new());
    let mass_hint = ["outside the plausible 1 to 25000 kg/m³", "length_unit", "grams"];
    let density_hint = ["outside the plausible 10 to 25000 kg/m³", "`density` is in kg/m³"];
    for (unit, amount, rho, hint) in [
        ("mm", "mass = 168", "is 7e5 kg/m³", &mass_hint[..]),
        ("cm", "mass = 0.168", "is 0.7 kg/m³", &mass_hint),
        ("mm", "density = 2.7", "is 2.7 kg/m³", &density_hint),
        ("mm", "density = 2.7e6", "is 2.7e6 kg/m³", &density_hint),
    ] {
        let w = warnings(&boxed, unit, amount);
        assert_eq!(w.len(), 1, "{unit}, {amount}: {w:?}");
        for word in hint.iter().chain(&[rho]) {
            assert!(w[0].contains(word), "{unit}, {amount}: {word:?} missing from {w:?}");
        }
        assert!(!w[0].contains(if amount.starts_with("mass") { "`density`" } else { "grams" }));
    }
    // The box without its top: open, so its warning is the open mesh's alone.
    let text = std::fs::read_to_string(&boxed).unwrap();
    let faces: Vec<&str> = text.lines().filter(|l| l.starts_with("f ")).collect();
    let open: String = text.lines().filter(|l| *l != faces[0]).map(|l| format!("{l}\n")).collect();
    let open_box = dir.path().join("open.obj");
    std::fs::write(&open_box, open).unwrap();
    let w = warnings(&open_box, "mm", "mass = 168");
    assert!(!w.is_empty() && w.iter().all(|w| !w.contains("density")), "{w:?}");
}

/// parry's convex hull of a plate thinner than about 5e-4 of its width comes out flat, which
/// would put the far face outside the hull the clearance search bounds distances by: such an
/// object gets no hull (the search uses the mesh alone); a plate ten times as thick keeps one.
#[test]
fn a_plate_too_thin_for_a_hull_gets_none() {
    let dir = tempfile::tempdir().unwrap();
    let (v, t) = unit_cube();
    for (thickness, has_hull) in [(0.2, false), (2.0, true)] {
        let mut obj = String::new();
        for p in &v {
            obj += &format!("v {} {} {}\n", p.x * 1000.0, p.y * thickness, p.z * 1000.0);
        }
        for f in &t {
            obj += &format!("f {} {} {}\n", f[0] + 1, f[1] + 1, f[2] + 1);
        }
        std::fs::write(dir.path().join("plate.obj"), obj).unwrap();
        let text = "mesh = \"plate.obj\"\nlength_unit = \"mm\"\nmaterial = \"wood\"\nmass = 1\n";
        let p = dir.path().join("plate.toml");
        std::fs::write(&p, text).unwrap();
        let o = Object::load(&p).unwrap();
        assert!(o.closed, "{thickness} mm");
        assert_eq!(o.hull.is_some(), has_hull, "{thickness} mm");
    }
}

/// Beyond 1000 parts the nesting is not worked out: a correct hollow cube among 1000 small cubes
/// keeps its cavity (the parts keep the file's orientation). A part that encloses no volume (a
/// two-sided triangle) is not reported as inside out.
#[test]
fn many_parts_keep_their_orientation_and_a_sheet_is_not_inside_out() {
    let (mut v, mut t) = cube_and_inverted_cube([0.5, 0.5, 0.5]);
    let (cube, faces) = unit_cube();
    for k in 0..1000u32 {
        let base = v.len() as u32;
        let at = Vector3::new(3.0 + 2.0 * (k % 40) as f64, 2.0 * (k / 40) as f64, 0.0);
        v.extend(cube.iter().map(|p| Point3::from(p.coords * 0.5 + at)));
        t.extend(faces.iter().map(|f| f.map(|i| i + base)));
    }
    let a = analyse_mesh(&v, t).unwrap();
    assert!(near(a.volume, 0.875 + 1000.0 * 0.125, 1e-9), "{}", a.volume);
    assert!(a.warnings.is_empty(), "{:?}", a.warnings);

    let (mut v, mut t) = unit_cube();
    v.extend([Point3::new(5.0, 0.0, 0.0), Point3::new(6.0, 0.0, 0.0), Point3::new(5.0, 1.0, 0.0)]);
    t.extend([[8, 9, 10], [8, 10, 9]]);
    let a = analyse_mesh(&v, t).unwrap();
    assert!(near(a.volume, 1.0, 1e-12), "{}", a.volume);
    assert!(a.warnings.iter().all(|w| !w.contains("inside out")), "{:?}", a.warnings);
}

#[test]
fn box_object() {
    // objects/box.obj: 60 × 40 × 100 mm centred at the origin; wood, density 700 kg/m³.
    let o = load("box.toml");
    assert!(near(o.volume, 0.06 * 0.04 * 0.10, 1e-12));
    assert!(near(o.mass, 700.0 * 2.4e-4, 1e-9));
    assert!(o.center_of_mass.coords.norm() < 1e-12);
    assert!(near(
        o.max_radius,
        (0.03f64.powi(2) + 0.02f64.powi(2) + 0.05f64.powi(2)).sqrt(),
        1e-12
    ));
    assert_eq!(o.triangles(), 12);
    assert!(o.closed && o.warnings.is_empty());
    assert_eq!(o.material, "wood");
}

#[test]
fn sphere_volume_within_facet_error() {
    // The faceted sphere's vertices lie on r = 40 mm, so it is inscribed: its volume is below
    // 4/3 π r³, and above 4/3 π d³ where d is the smallest distance from the centre to a face
    // plane (the ball of radius d lies inside the polyhedron).
    let o = load("sphere.toml");
    let r = 0.040;
    let v = o.mesh.vertices();
    let mut d = f64::INFINITY;
    for t in o.mesh.indices() {
        let (a, b, c) = (v[t[0] as usize], v[t[1] as usize], v[t[2] as usize]);
        let n = (b - a).cross(&(c - a)).normalize();
        // Outward orientation: the centre is behind every face.
        assert!(n.dot(&a.coords) > 0.0, "face {t:?} faces inward");
        d = d.min(n.dot(&a.coords));
    }
    let ball = |x: f64| 4.0 / 3.0 * std::f64::consts::PI * x.powi(3);
    assert!(d > 0.95 * r, "facets too coarse: d = {d}");
    assert!(
        o.volume < ball(r) && o.volume > ball(d),
        "{} not in ({}, {})",
        o.volume,
        ball(d),
        ball(r)
    );
    // Rel. error below 5 % (here ≈ 2.9 %).
    assert!((ball(r) - o.volume) / ball(r) < 0.05);
    assert!(o.center_of_mass.coords.norm() < 1e-7);
    assert!(near(o.max_radius, r, 1e-6));
    assert_eq!(o.triangles(), 528);
}

#[test]
fn phone_matches_reference_spans() {
    let o = load("phone.toml");
    let v = o.mesh.vertices();
    assert_eq!(v.len(), 24);
    assert_eq!(o.triangles(), 44);
    assert!(o.closed && o.warnings.is_empty(), "{:?}", o.warnings);
    let (mut lo, mut hi) = (Vector3::repeat(f64::INFINITY), Vector3::repeat(f64::NEG_INFINITY));
    for p in v {
        lo = lo.inf(&p.coords);
        hi = hi.sup(&p.coords);
    }
    let want_lo = Vector3::new(-0.0285, -0.1071, -0.0301);
    let want_hi = Vector3::new(0.0285, 0.0959, 0.0219);
    assert!((lo - want_lo).norm() < 1e-9 && (hi - want_hi).norm() < 1e-9, "{lo:?} {hi:?}");
    assert_eq!(o.mass, 0.5);
    assert_eq!(o.material, "plastic");
    // Roughly symmetric about x = 0; reference point to farthest vertex ≈ 111 mm.
    assert!(o.center_of_mass.x.abs() < 1e-4);
    let r0 = v.iter().map(|p| p.coords.norm()).fold(0.0, f64::max);
    assert!((r0 - 0.111).abs() < 0.002, "{r0}");
    assert!(o.volume > 2.0e-4 && o.volume < 57e-3 * 203e-3 * 52e-3);
}

#[test]
fn bracket_com_by_hand() {
    // L profile in x–z: foot 60 × 10 (area 600, centroid (30, 5)), upright 10 × 40 (area 400,
    // centroid (5, 30)); 30 mm deep along y, centred on y = 0.
    // x̄ = (600·30 + 400·5)/1000 = 20 mm, z̄ = (600·5 + 400·30)/1000 = 15 mm;
    // V = 1000 mm² · 30 mm = 3·10⁴ mm³ = 3·10⁻⁵ m³; mass = 2700 · 3·10⁻⁵ = 0.081 kg.
    let o = load("bracket.toml");
    assert!(o.closed && o.warnings.is_empty());
    assert!(near(o.volume, 3e-5, 1e-15));
    assert!((o.center_of_mass - Point3::new(0.020, 0.0, 0.015)).norm() < 1e-12);
    assert!(near(o.mass, 0.081, 1e-12));
    // Farthest vertex from the COM: the foot's tip (60, ±15, 0) mm → √(40² + 15² + 15²) = √2050
    // mm (the upright's top (0, ±15, 50) is only √(20² + 15² + 35²) = √1850 away).
    assert!(near(o.max_radius, 2050f64.sqrt() / 1000.0, 1e-12));
}

#[test]
fn can_is_a_32_gon_prism() {
    // Area of a regular 32-gon of circumradius 33 mm: ½·32·33²·sin(2π/32); height 115 mm.
    let o = load("can.toml");
    let area = 0.5 * 32.0 * 0.033f64.powi(2) * (2.0 * std::f64::consts::PI / 32.0).sin();
    assert!((o.volume - area * 0.115).abs() / o.volume < 1e-5, "{}", o.volume); // STL is f32
    assert!((o.center_of_mass - Point3::new(0.0, 0.0, 0.0575)).norm() < 1e-6);
    assert!(o.closed);
}

#[test]
fn shipped_meshes_use_three_formats() {
    for f in ["phone.off", "box.obj", "can.stl", "sphere.stl", "bracket.obj"] {
        let m = read_mesh(&objects().join(f)).unwrap_or_else(|e| panic!("{e}"));
        assert!(!m.triangles.is_empty());
    }
    // sphere.stl is binary, can.stl ASCII.
    let head = std::fs::read(objects().join("sphere.stl")).unwrap();
    assert!(!head.starts_with(b"solid"));
    let head = std::fs::read(objects().join("can.stl")).unwrap();
    assert!(head.starts_with(b"solid"));
}

/// A zero-area triangle (three distinct, collinear vertices) added to a closed mesh is dropped
/// with a warning, and the mesh stays closed with its true volume; one that a mesh needs to be
/// closed is kept (here, a cube whose edge 0–1 is split at its midpoint on one side only, the
/// crack filled by the sliver 0–m–1).
#[test]
fn zero_area_triangles_are_dropped_only_where_that_closes_the_mesh() {
    let (mut v, mut t) = unit_cube();
    v.push(Point3::new(0.5, 0.0, 0.0));
    let m = (v.len() - 1) as u32;
    let mut with_sliver = t.clone();
    with_sliver.push([0, m, 1]);
    let a = analyse_mesh(&v, with_sliver).unwrap();
    assert!(a.closed, "{:?}", a.warnings);
    assert!(near(a.volume, 1.0, 1e-12), "{}", a.volume);
    assert!((a.center_of_mass - Point3::new(0.5, 0.5, 0.5)).norm() < 1e-12);
    assert_eq!(a.triangles.len(), 12);
    assert!(a.warnings.iter().any(|w| w.contains("1 triangle of zero area was dropped")));
    // The T-junction: face z = 0 ([0, 2, 3, 1] as [0, 2, 3], [0, 3, 1]) re-triangulated through
    // the midpoint m of edge 0–1, and the sliver 0–m–1 closing the crack against face y = 0.
    let bottom = t.iter().position(|tri| *tri == [0, 3, 1]).unwrap();
    t[bottom] = [m, 3, 1];
    t.push([0, 3, m]);
    let closed_without = analyse_mesh(&v, t.clone()).unwrap();
    assert!(!closed_without.closed);
    t.push([0, m, 1]);
    let needed = analyse_mesh(&v, t).unwrap();
    assert!(needed.closed, "{:?}", needed.warnings);
    assert!(near(needed.volume, 1.0, 1e-12));
    assert!(needed.warnings.iter().all(|w| !w.contains("zero area")), "{:?}", needed.warnings);
}

/// A triangle listed twice (same vertices, same cyclic order, here rotated) is dropped with a
/// warning and the cube stays closed with its true volume.
#[test]
fn repeated_triangles_are_dropped() {
    let (v, mut t) = unit_cube();
    let [a, b, c] = t[3];
    t.push([b, c, a]);
    t.push(t[7]);
    let m = analyse_mesh(&v, t).unwrap();
    assert!(m.closed, "{:?}", m.warnings);
    assert_eq!(m.triangles.len(), 12);
    assert!(near(m.volume, 1.0, 1e-12), "{}", m.volume);
    assert_eq!(
        m.warnings,
        vec!["2 triangles repeating an earlier one (the same vertices in the same cyclic order) were dropped"]
    );
}

/// A quad listed twice from different corners (`f 1 4 3 2` and `f 3 2 1 4`) fans into the same
/// two triangles, which are dropped as repeats: the cube stays closed with its true volume (it
/// had fanned into two other triangles, left the mesh open and fallen back to the hull).
#[test]
fn a_polygon_repeated_from_another_corner_is_dropped() {
    let corners = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n";
    let faces = "f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n";
    let text = format!("{corners}{faces}f 3 2 1 4\nf 7 8 5 6\n");
    let obj = parse_obj(Path::new("cube.obj"), &grasp_opt::error::lines_of(&text)).unwrap();
    let off_faces = "4 0 3 2 1\n4 4 5 6 7\n4 0 1 5 4\n4 1 2 6 5\n4 2 3 7 6\n4 3 0 4 7\n4 2 1 0 3\n";
    let off = format!("OFF\n8 7 0\n{}{off_faces}", corners.replace("v ", ""));
    let off = parse_off(Path::new("cube.off"), &off).unwrap();
    for (mesh, repeats) in [(obj, 4), (off, 2)] {
        let m = analyse_mesh(&mesh.vertices, mesh.triangles).unwrap();
        assert!(m.closed, "{:?}", m.warnings);
        assert!(near(m.volume, 1.0, 1e-12), "{}", m.volume);
        assert_eq!(
            m.warnings,
            vec![format!(
                "{repeats} triangles repeating an earlier one (the same vertices in the same \
                 cyclic order) were dropped"
            )]
        );
    }
}

/// Two unit cubes that share one edge (a "bowtie"): the shared edge is used by four triangles,
/// so the mesh is not a 2-manifold, but each edge runs as often one way as the other, so the
/// volume (2) and the centre of mass (the shared edge's midpoint) are exact, not the fallback's
/// convex hull (whose volume would be 4).
#[test]
fn two_cubes_sharing_an_edge_get_their_exact_volume() {
    let (mut v, mut t) = unit_cube();
    let (other, faces) = unit_cube();
    // The second cube is the first moved by (1, 1, 0); its vertices 0 and 4 (at (1, 1, 0) and
    // (1, 1, 1)) are the first cube's 3 and 7.
    let mut index = Vec::new();
    for p in &other {
        let q = p + Vector3::new(1.0, 1.0, 0.0);
        match v.iter().position(|w| *w == q) {
            Some(i) => index.push(i as u32),
            None => {
                v.push(q);
                index.push((v.len() - 1) as u32);
            }
        }
    }
    t.extend(faces.iter().map(|f| f.map(|i| index[i as usize])));
    let m = analyse_mesh(&v, t).unwrap();
    assert!(!m.closed);
    assert!(near(m.volume, 2.0, 1e-12), "{}", m.volume);
    assert!((m.center_of_mass - Point3::new(1.0, 1.0, 0.5)).norm() < 1e-12, "{}", m.center_of_mass);
    assert_eq!(m.warnings.len(), 1, "{:?}", m.warnings);
    assert!(
        m.warnings[0].contains(
            "1 of 35 edges is not shared by exactly two triangles (0 open boundary edges"
        ) && m.warnings[0].contains("is used 4 times")
            && m.warnings[0].contains("exact (2 m³)"),
        "{}",
        m.warnings[0]
    );
}

#[test]
fn open_mesh_warns_and_falls_back() {
    let (v, mut t) = unit_cube();
    t.pop(); // remove one triangle: 3 boundary edges
    let a = analyse_mesh(&v, t.clone()).unwrap();
    assert!(!a.closed);
    assert_eq!(a.warnings.len(), 1);
    let w = &a.warnings[0];
    assert!(
        w.contains("not a closed manifold")
            && w.contains("surface centroid")
            && w.contains("convex hull"),
        "{w}"
    );
    // An open edge is named by its ends' positions (the file's vertex numbers are gone after
    // welding): the triangle removed was (1, 0, 0), (1, 1, 1), (1, 0, 1).
    assert!(
        w.contains("3 open boundary edges; e.g. the edge from (1, 0, 0) to (1, 0, 1) m"),
        "{w}"
    );
    // Fallback volume = convex hull volume = 1; COM = area-weighted centroid of 11 triangles.
    assert!(near(a.volume, 1.0, 1e-9));
    let mut c = Vector3::zeros();
    for tri in &t {
        c += (v[tri[0] as usize].coords + v[tri[1] as usize].coords + v[tri[2] as usize].coords)
            / 3.0
            * 0.5;
    }
    c /= 5.5;
    assert!((a.center_of_mass.coords - c).norm() < 1e-12);
    assert!(
        (a.center_of_mass - Point3::new(0.5, 0.5, 0.5)).norm() > 1e-3,
        "not silently the true COM"
    );
}

#[test]
fn non_manifold_edge_warns() {
    let (mut v, mut t) = unit_cube();
    // A fin: an extra triangle on the edge 0–1 makes that edge shared by three triangles.
    v.push(Point3::new(0.5, -1.0, -1.0));
    t.push([0, 1, 8]);
    let a = analyse_mesh(&v, t).unwrap();
    assert!(!a.closed);
    assert!(a.warnings[0].contains("used 3 times"), "{}", a.warnings[0]);
}

#[test]
fn inside_out_mesh_is_flipped() {
    let (v, t) = unit_cube();
    let flipped: Vec<[u32; 3]> = t.iter().map(|t| [t[0], t[2], t[1]]).collect();
    let a = analyse_mesh(&v, flipped).unwrap();
    assert!(a.closed && near(a.volume, 1.0, 1e-12));
    assert!(a.warnings.iter().any(|w| w.contains("inside out")));
    assert_eq!(a.triangles, t, "triangles restored to outward orientation");
}

#[test]
fn inconsistent_triangles_are_reoriented() {
    let (v, t) = unit_cube();
    let mut bad = t.clone();
    bad[3] = [bad[3][0], bad[3][2], bad[3][1]];
    bad[7] = [bad[7][0], bad[7][2], bad[7][1]];
    let a = analyse_mesh(&v, bad).unwrap();
    assert!(a.closed && near(a.volume, 1.0, 1e-12), "{a:?}");
    assert!((a.center_of_mass - Point3::new(0.5, 0.5, 0.5)).norm() < 1e-12);
    assert!(a.warnings.iter().any(|w| w.contains("re-oriented")));
    assert_eq!(a.triangles, t);
}

#[test]
fn degenerate_meshes_are_errors() {
    let (v, _) = unit_cube();
    assert!(analyse_mesh(&v, vec![]).unwrap_err().contains("no triangles"));
    // Collinear points: zero area.
    let line: Vec<Point3<f64>> = (0..4).map(|i| Point3::new(i as f64, 0.0, 0.0)).collect();
    let e = analyse_mesh(&line, vec![[0, 1, 2], [1, 2, 3], [0, 2, 3]]).unwrap_err();
    assert!(e.contains("degenerate"), "{e}");
    // A closed but flat surface (two triangles back to back): zero volume.
    let e = analyse_mesh(&v, vec![[0, 1, 2], [0, 2, 1]]).unwrap_err();
    assert!(e.contains("no volume"), "{e}");
    // Only triangles with a repeated vertex.
    let e = analyse_mesh(&v, vec![[0, 0, 1]]).unwrap_err();
    assert!(e.contains("degenerate") && e.contains("repeated vertex"), "{e}");
}

proptest! {
    /// Translating a mesh leaves its volume and ρ unchanged and moves its COM with it.
    #[test]
    fn translation_invariance(tx in -10.0f64..10.0, ty in -10.0f64..10.0, tz in -10.0f64..10.0,
                              which in 0usize..3) {
        let (v, t) = match which {
            0 => unit_cube(),
            _ => {
                let m = read_mesh(&objects().join(["phone.off", "bracket.obj"][which - 1])).unwrap();
                (m.vertices, m.triangles)
            }
        };
        let a = analyse_mesh(&v, t.clone()).unwrap();
        let d = Vector3::new(tx, ty, tz);
        let moved: Vec<Point3<f64>> = v.iter().map(|p| p + d).collect();
        let b = analyse_mesh(&moved, t).unwrap();
        prop_assert!((a.volume - b.volume).abs() <= 1e-9 * a.volume);
        prop_assert!((a.center_of_mass + d - b.center_of_mass).norm() <= 1e-9 * (1.0 + d.norm()));
        prop_assert!((a.max_radius - b.max_radius).abs() <= 1e-9 * (1.0 + d.norm()));
    }
}

/// The four faces of the tetrahedron (0,0,0), (1,0,0), (0,1,0), (0,0,1), outward.
const TETRA: [[[f32; 3]; 3]; 4] = [
    [[0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]],
    [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]],
    [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
    [[0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]],
];

/// A binary STL whose 80-byte header starts with `solid` (as some exporters write) is read as
/// binary, and gives the same mesh as the ASCII file of the same facets (whose name is not
/// ASCII: it is still text).
#[test]
fn binary_stl_with_a_solid_header_reads_like_its_ascii_twin() {
    let dir = tempfile::tempdir().unwrap();
    let mut binary = b"solid tetra, binary".to_vec();
    binary.resize(80, 0);
    binary.extend((TETRA.len() as u32).to_le_bytes());
    let mut ascii = String::from("solid tétraèdre\n");
    for face in TETRA {
        binary.extend([0u8; 12]); // the normal
        ascii += "facet normal 0 0 0\nouter loop\n";
        for corner in face {
            binary.extend(corner.iter().flat_map(|c| c.to_le_bytes()));
            ascii += &format!("vertex {} {} {}\n", corner[0], corner[1], corner[2]);
        }
        binary.extend([0u8; 2]); // the attribute count
        ascii += "endloop\nendfacet\n";
    }
    ascii += "endsolid tetra\n";
    let (b, a) = (dir.path().join("b.stl"), dir.path().join("a.stl"));
    std::fs::write(&b, &binary).unwrap();
    std::fs::write(&a, ascii).unwrap();
    let (mb, ma) = (read_mesh(&b).unwrap(), read_mesh(&a).unwrap());
    assert_eq!(mb.triangles.len(), 4);
    assert_eq!(mb.vertices.len(), 4, "corners welded");
    let analysed = analyse_mesh(&mb.vertices, mb.triangles.clone()).unwrap();
    assert!(near(analysed.volume, 1.0 / 6.0, 1e-12), "{}", analysed.volume);
    assert!(analysed.closed);
    let sorted = |mut v: Vec<Point3<f64>>| {
        v.sort_by(|p, q| p.coords.as_slice().partial_cmp(q.coords.as_slice()).unwrap());
        v
    };
    assert_eq!(sorted(mb.vertices), sorted(ma.vertices));
}

/// A binary STL whose header starts with `solid` and whose triangle count is wrong (more than
/// the file holds) is named as that, not read as an ASCII file without triangles ("the mesh has
/// no triangles"; found by a fuzzing review).
#[test]
fn binary_stl_with_a_solid_header_and_a_wrong_count_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let mut binary = b"solid fake".to_vec();
    binary.resize(80, b' ');
    binary.extend(u32::MAX.to_le_bytes());
    for face in TETRA {
        binary.extend([0u8; 12]);
        binary.extend(face.iter().flatten().flat_map(|c| c.to_le_bytes()));
        binary.extend([0u8; 2]);
    }
    let path = dir.path().join("bad.stl");
    std::fs::write(&path, &binary).unwrap();
    let e = read_mesh(&path).unwrap_err().to_string();
    assert!(e.contains("starts with `solid` but is not text"), "{e}");
    assert!(e.contains("declares 4294967295 triangles"), "{e}");
}

/// The ASCII STL of `TETRA`, with `solid_line` as its first line, keywords cased by `case`, and
/// each facet's lines from `facet`.
fn ascii_tetra(solid_line: &str, case: fn(&str) -> String) -> String {
    let mut text = format!("{solid_line}\n");
    for face in TETRA {
        text += &case("facet normal 0 0 0\n  outer loop\n");
        for c in face {
            text += &format!("    {} {} {} {}\n", case("vertex"), c[0], c[1], c[2]);
        }
        text += &case("  endloop\nendfacet\n");
    }
    text + &case("endsolid\n")
}

/// ASCII STL as exporters write it: a bare `solid` line (no name), upper-case keywords, tabs,
/// CRLF or CR line ends, a byte-order mark, blank space before `solid`, facets without a `solid`
/// line, several solids in one file (all read); and its errors, each at its line.
#[test]
fn ascii_stl_variants_and_errors() {
    let dir = tempfile::tempdir().unwrap();
    let read = |name: &str, text: &str| {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        read_mesh(&p)
    };
    let plain = read("plain.stl", &ascii_tetra("solid t", str::to_string)).unwrap();
    assert_eq!((plain.vertices.len(), plain.triangles.len()), (4, 4));
    let upper = |s: &str| s.to_uppercase();
    for (name, text) in [
        ("bare.stl", ascii_tetra("solid", str::to_string)),
        ("upper.stl", ascii_tetra("SOLID T", upper)),
        ("tabs.stl", ascii_tetra("solid\tt", |s| s.replace("  ", "\t"))),
        ("crlf.stl", ascii_tetra("solid", str::to_string).replace('\n', "\r\n")),
        ("cr.stl", ascii_tetra("solid", str::to_string).replace('\n', "\r")),
        ("bom.stl", format!("\u{feff}{}", ascii_tetra("solid t", str::to_string))),
        ("indented.stl", format!("\n  {}", ascii_tetra("solid t", str::to_string))),
        ("facets.stl", ascii_tetra("", str::to_string).replace("endsolid\n", "")),
        ("dos.stl", ascii_tetra("solid t", str::to_string) + "\x1a"),
    ] {
        assert_eq!(read(name, &text).unwrap(), plain, "{name}");
    }
    let moved: String = ascii_tetra("solid second", str::to_string)
        .lines()
        .map(|l| match l.trim().strip_prefix("vertex ") {
            Some(xyz) => {
                let c: Vec<f32> = xyz.split(' ').map(|w| w.parse().unwrap()).collect();
                format!("vertex {} {} {}\n", c[0] + 5.0, c[1], c[2])
            }
            None => format!("{l}\n"),
        })
        .collect();
    let two = read("two.stl", &(ascii_tetra("solid first", str::to_string) + &moved)).unwrap();
    assert_eq!((two.vertices.len(), two.triangles.len()), (8, 8), "both solids are read");

    let tetra = ascii_tetra("solid t", str::to_string);
    for (name, text, words) in [
        (
            "four.stl",
            tetra.replacen("endloop", "vertex 1 1 1\nendloop", 1),
            vec!["line 7", "a fourth vertex", "line 2"],
        ),
        ("two.stl", tetra.replacen("vertex 0 1 0\n", "", 1), vec!["line 7", "2 vertices"]),
        ("big.stl", tetra.replacen("vertex 0 0 0", "vertex 1e39 0 0", 1), vec!["line 4", "1e39"]),
        (
            "far.stl",
            tetra.replacen("vertex 0 0 0", "vertex 1e10 0 0", 1),
            vec!["line 4", "at most 1e9", "`vertex 1e10 0 0`"],
        ),
        ("word.stl", tetra.replacen("endloop", "colour 1\nendloop", 1), vec!["line 7", "colour 1"]),
        (
            "open.stl",
            tetra.replace("endsolid\n", "facet normal 0 0 1\n"),
            vec!["line 30", "expected `endfacet`"],
        ),
    ] {
        let e = read(name, &text).unwrap_err().to_string();
        for w in words.iter().chain(&[name]) {
            assert!(e.contains(w), "{name}: {w:?} missing from {e}");
        }
    }
}

/// A binary STL longer than its header's triangle count says (also one whose header starts with
/// `solid`): the declared triangles are read and the rest is named in a warning.
#[test]
fn binary_stl_bytes_beyond_the_count_are_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let mut binary = vec![0u8; 80];
    binary.extend(3u32.to_le_bytes());
    for face in TETRA {
        binary.extend([0u8; 12]);
        binary.extend(face.iter().flatten().flat_map(|c| c.to_le_bytes()));
        binary.extend([0u8; 2]);
    }
    for (name, header) in [("short.stl", b"binary".as_slice()), ("solid.stl", b"solid header")] {
        binary[..header.len()].copy_from_slice(header);
        let p = dir.path().join(name);
        std::fs::write(&p, &binary).unwrap();
        let m = read_mesh(&p).unwrap();
        assert_eq!(m.triangles.len(), 3, "{name}");
        assert_eq!(m.warnings.len(), 1, "{name}: {:?}", m.warnings);
        assert!(m.warnings[0].contains("50 bytes after the 3 triangles"), "{:?}", m.warnings);
    }
    // A coordinate that is not finite names its triangle.
    binary[84 + 50 + 12..84 + 50 + 16].copy_from_slice(&f32::NAN.to_le_bytes());
    let p = dir.path().join("nan.stl");
    std::fs::write(&p, &binary).unwrap();
    let e = read_mesh(&p).unwrap_err().to_string();
    assert!(e.contains("triangle 2 (of 3), corner 1") && e.contains("NaN"), "{e}");
}

/// A closed mesh whose volume is next to nothing for its size (the box with one corner 300 km
/// off: 200 m³ in a 3e5 m diagonal) is an error that gives the volume and why it counts as
/// none, where it had said "encloses no volume (200 m³)" (found by a review).
#[test]
fn a_closed_mesh_of_negligible_volume_says_for_its_size() {
    let dir = tempfile::tempdir().expect("dir");
    let obj = std::fs::read_to_string(objects().join("box.obj")).expect("box.obj");
    let far = obj.replacen("v -30 -20 -50", "v -3e8 -20 -50", 1);
    assert_ne!(far, obj);
    std::fs::write(dir.path().join("far.obj"), far).expect("write");
    let toml = dir.path().join("far.toml");
    std::fs::write(
        &toml,
        "mesh = \"far.obj\"\nlength_unit = \"mm\"\nmaterial = \"wood\"\nmass = 0.2\n",
    )
    .expect("write");
    let e = Object::load(&toml).expect_err("negligible volume").to_string();
    for words in ["next to no volume for its size", "200 m³", "3e5 m diagonal", "length_unit"] {
        assert!(e.contains(words), "{words}: {e}");
    }
}
