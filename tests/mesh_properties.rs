//! Property tests of the mesh readers and the mass properties: a mesh written as OBJ, OFF or
//! ASCII STL, with the variations exporters produce (line ends, a byte-order mark, comments,
//! relative and `v/vt/vn` face numbers), reads back as itself; a closed mesh of separate boxes,
//! some hollow, keeps its volume and centre of mass whichever parts or triangles come reversed,
//! when some triangles are listed twice, and when the boxes share edges (not a 2-manifold).

use std::path::Path;

use grasp_opt::model::mesh_io::{parse_obj, parse_off, read_mesh};
use grasp_opt::model::object::analyse_mesh;
use nalgebra::{Point3, Vector3};
use proptest::prelude::*;

/// A mesh as vertices and triangles.
type Mesh = (Vec<Point3<f64>>, Vec<[u32; 3]>);

/// The axis-aligned box from `lo` of `size`, its triangles facing out (in when `inward`),
/// numbered from `base`.
fn cuboid(lo: Vector3<f64>, size: Vector3<f64>, base: u32, inward: bool) -> Mesh {
    let corner = |i: u32| {
        let pick = |bit: u32, s: f64| if i & bit == 0 { 0.0 } else { s };
        Point3::from(lo + Vector3::new(pick(1, size.x), pick(2, size.y), pick(4, size.z)))
    };
    let quads =
        [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
    let triangles = quads
        .iter()
        .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
        .map(|t| if inward { [t[0], t[2], t[1]] } else { t })
        .map(|t| t.map(|i| i + base))
        .collect();
    ((0..8).map(corner).collect(), triangles)
}

/// One part of the test meshes: a box of `size` eighths (exact in single precision, as STL
/// stores it) at `x` along the x axis, hollow when `hollow` (a cavity one eighth inside each
/// face).
#[derive(Debug, Clone)]
struct Part {
    size: [u32; 3],
    hollow: bool,
}

fn parts() -> impl Strategy<Value = Vec<Part>> {
    let part =
        ([4u32..16, 4..16, 4..16], any::<bool>()).prop_map(|(size, hollow)| Part { size, hollow });
    prop::collection::vec(part, 1..5)
}

/// The closed mesh of `parts`, 3 units apart along x (so they never touch), its expected volume
/// and centre of mass, and the triangle ranges of its shells (an outer surface or a cavity).
fn build(parts: &[Part]) -> (Mesh, f64, Point3<f64>, Vec<std::ops::Range<usize>>) {
    let (mut vertices, mut triangles) = (Vec::new(), Vec::new());
    let (mut volume, mut moment, mut shells) = (0.0, Vector3::zeros(), Vec::new());
    for (k, p) in parts.iter().enumerate() {
        let lo = Vector3::new(3.0 * k as f64, 0.0, 0.0);
        let size = Vector3::from(p.size.map(|s| s as f64 / 8.0));
        let mut shell = |lo: Vector3<f64>, size: Vector3<f64>, inward: bool| {
            let (v, t) = cuboid(lo, size, vertices.len() as u32, inward);
            shells.push(triangles.len()..triangles.len() + t.len());
            vertices.extend(v);
            triangles.extend(t);
            let signed = if inward { -1.0 } else { 1.0 } * size.product();
            volume += signed;
            moment += signed * (lo + size / 2.0);
        };
        shell(lo, size, false);
        if p.hollow {
            shell(lo + Vector3::repeat(0.125), size - Vector3::repeat(0.25), true);
        }
    }
    ((vertices, triangles), volume, Point3::from(moment / volume), shells)
}

/// `mesh` as OBJ text: `v` lines in full precision, then faces whose corners are written as
/// plain, negative (counted back from the last vertex) or `v/vt/vn` numbers by `style`, with a
/// comment after some statements, some statements continued on the next line (a `\` at the
/// end), lines ended by `end`.
fn obj_text(mesh: &Mesh, style: &[u8], end: &str) -> String {
    let mut text = String::from("# written by a test \\");
    for (k, p) in mesh.0.iter().enumerate() {
        let split = if k % 4 == 1 { format!(" \\{end} ") } else { " ".into() };
        text += &format!("{end}v {:?}{split}{:?} {:?}", p.x, p.y, p.z);
    }
    let n = mesh.0.len() as i64;
    for (k, t) in mesh.1.iter().enumerate() {
        let corners: Vec<String> = t
            .iter()
            .map(|&i| match style[k % style.len()] % 3 {
                0 => format!("{}", i + 1),
                1 => format!("{}", i as i64 - n),
                _ => format!("{}/1/{}", i + 1, i + 1),
            })
            .collect();
        let comment = if k % 5 == 0 { " # a face \\" } else { "" };
        let joint = if k % 7 == 3 { format!("\\{end}") } else { String::new() };
        text += &format!("{end}f {} {joint}{}{comment}", corners[..2].join(" "), corners[2]);
    }
    text + end
}

/// Whether two meshes have the same triangles, corner by corner (by position: a reader may
/// number vertices differently after welding).
fn same_triangles(a: &Mesh, b: &Mesh) -> bool {
    let corners = |m: &Mesh| -> Vec<[Point3<f64>; 3]> {
        m.1.iter().map(|t| t.map(|i| m.0[i as usize])).collect()
    };
    corners(a) == corners(b)
}

/// The closed boxes of `parts`, each of the same height `height` (in eighths), placed corner to
/// corner so that each shares its vertical edge at its low x and y with the previous one's at
/// high x and y: a mesh that is not a 2-manifold (that edge has four triangles) but whose every
/// edge is traversed as often each way. Its expected volume and centre of mass.
fn edge_sharing_boxes(parts: &[Part], height: u32) -> (Mesh, f64, Point3<f64>) {
    let (mut vertices, mut triangles) = (Vec::new(), Vec::new());
    let (mut volume, mut moment) = (0.0, Vector3::zeros());
    let mut lo = Vector3::zeros();
    let mut previous: Option<u32> = None;
    for p in parts {
        let size =
            Vector3::new(p.size[0] as f64 / 8.0, p.size[1] as f64 / 8.0, height as f64 / 8.0);
        let base = vertices.len() as u32;
        let (v, t) = cuboid(lo, size, base, false);
        vertices.extend(v);
        // Corners 0 and 4 (low x and y) are the previous box's 3 and 7 (high x and y).
        let shared = |i: u32| match previous {
            Some(prev) if i == base => prev + 3,
            Some(prev) if i == base + 4 => prev + 7,
            _ => i,
        };
        triangles.extend(t.into_iter().map(|t| t.map(shared)));
        volume += size.product();
        moment += size.product() * (lo + size / 2.0);
        if p.hollow {
            let (v, t) = cuboid(
                lo + Vector3::repeat(0.125),
                size - Vector3::repeat(0.25),
                vertices.len() as u32,
                true,
            );
            vertices.extend(v);
            triangles.extend(t);
            let cavity = (size - Vector3::repeat(0.25)).product();
            volume -= cavity;
            moment -= cavity * (lo + size / 2.0);
        }
        previous = Some(base);
        lo += Vector3::new(size.x, size.y, 0.0);
    }
    ((vertices, triangles), volume, Point3::from(moment / volume))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// A file that lists some triangles twice (in any rotation of their corners) gives the mesh
    /// it would without them: closed, the same volume and centre of mass, and one warning.
    #[test]
    fn repeated_triangles_do_not_change_the_mass_properties(
        parts in parts(),
        repeats in prop::collection::vec((any::<prop::sample::Index>(), 0usize..3), 1..6),
    ) {
        let ((vertices, mut triangles), volume, centre, _) = build(&parts);
        for (pick, turn) in &repeats {
            let mut t = triangles[pick.index(triangles.len())];
            t.rotate_left(*turn);
            triangles.push(t);
        }
        let a = analyse_mesh(&vertices, triangles).unwrap();
        prop_assert!(a.closed, "{:?}", a.warnings);
        prop_assert!((a.volume - volume).abs() <= 1e-12 * volume, "{} against {volume}", a.volume);
        prop_assert!((a.center_of_mass - centre).norm() <= 1e-12 * (1.0 + centre.coords.norm()));
        prop_assert_eq!(a.warnings.len(), 1, "{:?}", a.warnings);
        prop_assert!(a.warnings[0].starts_with(&format!("{} triangle", repeats.len())), "{:?}", a.warnings);
    }

    /// Boxes that share an edge (not a 2-manifold) keep their exact volume and centre of mass,
    /// with the warning that says so; a single box is an ordinary closed mesh.
    #[test]
    fn boxes_sharing_an_edge_keep_their_exact_mass_properties(
        parts in parts(),
        height in 4u32..16,
    ) {
        let ((vertices, triangles), volume, centre) = edge_sharing_boxes(&parts, height);
        let a = analyse_mesh(&vertices, triangles).unwrap();
        prop_assert!((a.volume - volume).abs() <= 1e-12 * volume, "{} against {volume}", a.volume);
        prop_assert!((a.center_of_mass - centre).norm() <= 1e-12 * (1.0 + centre.coords.norm()));
        let balanced = a.warnings.iter().any(|w| w.contains("every edge is traversed as often"));
        prop_assert_eq!(balanced, parts.len() > 1, "{:?}", a.warnings);
        prop_assert_eq!(a.closed, parts.len() == 1);
    }

    /// Hollow and solid boxes keep their volume and centre of mass when whole shells, the whole
    /// mesh, or one triangle of it come reversed.
    #[test]
    fn reversed_shells_do_not_change_the_mass_properties(
        parts in parts(),
        reversed in prop::collection::vec(any::<bool>(), 8),
        whole in any::<bool>(),
        one in any::<prop::sample::Index>(),
    ) {
        let ((vertices, mut triangles), volume, centre, shells) = build(&parts);
        for (shell, flip) in shells.iter().zip(reversed.iter().cycle()) {
            if *flip ^ whole {
                triangles[shell.clone()].iter_mut().for_each(|t| t.swap(1, 2));
            }
        }
        let k = one.index(triangles.len());
        triangles[k].swap(1, 2);
        let a = analyse_mesh(&vertices, triangles).unwrap();
        prop_assert!(a.closed);
        prop_assert!((a.volume - volume).abs() <= 1e-12 * volume, "{} against {volume}", a.volume);
        prop_assert!((a.center_of_mass - centre).norm() <= 1e-12 * (1.0 + centre.coords.norm()));
    }

    /// OBJ (any line ends, a byte-order mark, any face-number style), OFF and ASCII STL read back
    /// the mesh written.
    #[test]
    fn meshes_read_back_as_written(
        parts in parts(),
        style in prop::collection::vec(any::<u8>(), 1..6),
        end in prop::sample::select(vec!["\n", "\r\n", "\r"]),
        bom in any::<bool>(),
    ) {
        let (mesh, ..) = build(&parts);
        let path = Path::new("test.obj");
        let text = obj_text(&mesh, &style, end);
        let text = if bom { format!("\u{feff}{text}") } else { text };
        let text = grasp_opt::error::lines_of(&text);
        let obj = parse_obj(path, &text).unwrap();
        prop_assert_eq!(&obj.vertices, &mesh.0);
        prop_assert_eq!(&obj.triangles, &mesh.1);
        prop_assert!(obj.warnings.is_empty(), "{:?}", obj.warnings);

        let mut off = format!("OFF\n{} {} 0\n", mesh.0.len(), mesh.1.len());
        off += &mesh.0.iter().map(|p| format!("{:?} {:?} {:?}\n", p.x, p.y, p.z)).collect::<String>();
        off += &mesh.1.iter().map(|t| format!("3 {} {} {}\n", t[0], t[1], t[2])).collect::<String>();
        let off = parse_off(Path::new("test.off"), &off).unwrap();
        prop_assert_eq!(&off.vertices, &mesh.0);
        prop_assert_eq!(&off.triangles, &mesh.1);

        let mut stl = String::from("solid test\n");
        for t in &mesh.1 {
            stl += "facet normal 0 0 0\nouter loop\n";
            for &i in t {
                let p = mesh.0[i as usize];
                stl += &format!("vertex {} {} {}\n", p.x, p.y, p.z);
            }
            stl += "endloop\nendfacet\n";
        }
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("test.stl");
        std::fs::write(&file, stl.replace('\n', end)).unwrap();
        let read = read_mesh(&file).unwrap();
        prop_assert_eq!(read.vertices.len(), mesh.0.len(), "welded to the distinct corners");
        prop_assert!(same_triangles(&(read.vertices, read.triangles), &mesh));
    }
}
