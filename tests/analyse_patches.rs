//! Contact patches are the whole overlap, whatever the triangulation or the rounding.
//!
//! The shipped gripper's pads are 20 × 55 mm faces (palm y ±10 mm; 55 mm of their 60 mm length
//! reach over the box's top). Closed on the box, each lies flat on a box face that is split into
//! two triangles, so the patch must be that rectangle; on the can, each pad touches the cylinder
//! along a line over the can's height within the pad. A patch's corners come from the 2-D hull of
//! parry's per-triangle points, which once dropped a corner when rounding (1e-17 in one
//! coordinate) changed the sort order of the points on an edge: the box gave a pentagon and v
//! 2.2656, the can line stopped 36 mm short, and a turn of the wrist by 1e-7° gave the full
//! patches.

use grasp_opt::contact::analyse::ContactKind;
use grasp_opt::contact::locate::{ContactSearch, LocatorState};
use grasp_opt::evaluate::{evaluate, Evaluation};
use grasp_opt::model::grasp::GraspFile;
use grasp_opt::quality::{Quality, QualityOptions};
use nalgebra::{Point3, UnitQuaternion, Vector3};
use std::path::Path;

/// A start's seed with the wrist translated by `dt` (m) and turned by `dr` (a scaled axis,
/// applied before the seed's rotation).
fn eval_moved(name: &str, dt: [f64; 3], dr: [f64; 3]) -> Evaluation {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("starts").join(name);
    let grasp = GraspFile::load(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
    eval_grasp_moved(&grasp, dt, dr)
}

/// [`eval_moved`] of a loaded grasp.
fn eval_grasp_moved(grasp: &GraspFile, dt: [f64; 3], dr: [f64; 3]) -> Evaluation {
    let mut config = grasp.config.clone();
    config.wrist.translation.vector += Vector3::from(dt);
    config.wrist.rotation =
        UnitQuaternion::from_scaled_axis(Vector3::from(dr)) * config.wrist.rotation;
    let mut state = LocatorState::default();
    evaluate(grasp, &config, ContactSearch::Cold, &QualityOptions::default(), &mut state)
}

/// Evaluates a start's seed with the wrist turned by `turn_deg` about `axis` (world frame).
fn eval_turned(name: &str, axis: Vector3<f64>, turn_deg: f64) -> Evaluation {
    eval_moved(name, [0.0; 3], (axis.normalize() * turn_deg.to_radians()).into())
}

fn eval(name: &str) -> Evaluation {
    eval_moved(name, [0.0; 3], [0.0; 3])
}

/// The kind and corners (mm) of `link`'s patch.
fn corners_mm(e: &Evaluation, link: &str) -> (ContactKind, Vec<Point3<f64>>) {
    let patch = e.analysis.contacts.iter().find(|c| c.link == link).expect(link);
    (patch.kind, patch.points.iter().map(|p| p * 1e3).collect())
}

/// As many corners as expected, each expected one within 1 µm of one of them.
fn assert_corners(actual: &[Point3<f64>], expected: &[[f64; 3]]) {
    assert_eq!(actual.len(), expected.len(), "corners {actual:?}, expected {expected:?}");
    for e in expected {
        let d = actual.iter().map(|a| (a - Point3::from(*e)).norm()).fold(f64::MAX, f64::min);
        assert!(d < 1e-3, "no corner near {e:?} mm (nearest {d} mm; all: {actual:?})");
    }
}

#[test]
fn gripper_pads_on_the_box_touch_over_their_whole_rectangle() {
    let e = eval("gripper-box.toml");
    for (link, x) in [("left pad", -30.0), ("right pad", 30.0)] {
        let (kind, corners) = corners_mm(&e, link);
        assert_eq!(kind, ContactKind::Plane, "{link}");
        let expected = [[x, -10.0, -5.0], [x, -10.0, 50.0], [x, 10.0, -5.0], [x, 10.0, 50.0]];
        assert_corners(&corners, &expected);
    }
}

#[test]
fn gripper_pads_on_the_can_touch_along_the_can_height_they_cover() {
    let e = eval("gripper-can.toml");
    for (link, x) in [("left pad", -33.0), ("right pad", 33.0)] {
        let (kind, corners) = corners_mm(&e, link);
        assert_eq!(kind, ContactKind::Line, "{link}");
        assert_corners(&corners, &[[x, 0.0, 60.0], [x, 0.0, 115.0]]);
    }
}

/// ε within 1e-5 and v within `volume_tolerance` (relative) of each other.
fn assert_nearly_same(at: &str, a: &Quality, b: &Quality, volume_tolerance: f64) {
    assert!((a.epsilon - b.epsilon).abs() < 1e-5, "{at}: ε {} vs {}", a.epsilon, b.epsilon);
    let dv = (a.volume - b.volume).abs();
    assert!(
        dv <= volume_tolerance * a.volume.max(b.volume),
        "{at}: v {} vs {}",
        a.volume,
        b.volume
    );
}

/// Every start's seed: ε and v change by at most 1e-5 (relative for v) when the wrist turns by
/// 1e-7° about any world axis. The turn itself moves the contacts by about 2e-10 m, but a finger
/// may stop one step of the locator's grid (2⁻²⁰ rad) earlier or later, about 1e-7 m of contact
/// motion on a 0.1 m finger, which moves ε by about 1e-6; a dropped patch corner moved v by 7 %.
#[test]
fn a_tiny_turn_of_the_wrist_changes_the_quality_only_slightly() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("starts");
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    for name in &names {
        let still = eval(name);
        for axis in [Vector3::x(), Vector3::y(), Vector3::z()] {
            let turned = eval_turned(name, axis, 1e-7);
            let at = format!("{name} turned by 1e-7° about {axis:?}");
            assert_nearly_same(&at, &still.quality, &turned.quality, 1e-5);
        }
    }
}

/// Poses 1e-9 m or 1e-7 m apart whose quality once jumped (found by a probe of
/// 26 000 tiny perturbations around every start): each pair now gives nearly the same ε and v.
/// - The Barrett on the can: parry repeats a manifold's closest point a varying number of times,
///   and the patch normal was a mean over points (Δε −1.1e-3); now one vote per manifold.
/// - The DLR on the can: the 1 mm merge kept the first point in the mesh's triangle order, a
///   point just inside the prediction instead of the touching one 0.39 mm away (Δε −2.5 %); now
///   the closest point is kept, and a facet that enters at the prediction starts with no weight
///   in the patch normal.
#[test]
fn poses_a_hair_apart_give_nearly_the_same_quality() {
    let can_dt = [-0.0002195642152942405, -0.0006422621595737003, 0.0017545686889769232];
    let can_dr = [0.003035660838482104, 0.01149204012727692, 0.0008777892730705989];
    let shift = Vector3::new(0.99282, 0.11914, 0.01075).normalize() * 1e-9;
    let shifted = [can_dt[0] + shift.x, can_dt[1] + shift.y, can_dt[2] + shift.z];
    let dlr_dr = [-0.016055395719493954, 0.005466720079251935, -0.0006121450831453654];
    let dlr_dt = |x: f64| [x, 8.184704425355429e-05, -0.00018550522628087311];
    let pairs = [
        ("barrett-can.toml", (can_dt, can_dr), (shifted, can_dr)),
        (
            "dlr-can.toml",
            (dlr_dt(0.0008775625617692552), dlr_dr),
            (dlr_dt(0.0008776625617692552), dlr_dr),
        ),
    ];
    for (name, (dt_a, dr_a), (dt_b, dr_b)) in pairs {
        let (a, b) = (eval_moved(name, dt_a, dr_a), eval_moved(name, dt_b, dr_b));
        let (qa, qb) = (&a.quality, &b.quality);
        eprintln!("{name}: ε {} / {}, v {} / {}", qa.epsilon, qb.epsilon, qa.volume, qb.volume);
        assert_eq!(qa.force_closure, qb.force_closure, "{name}: force closure changed");
        assert_nearly_same(name, qa, qb, 1e-4);
    }
}

/// The seed of `starts/{name}`, with its object's mesh and the wrist both moved by `shift_mm`:
/// the mesh is written as an OBJ (mm, shortest round-trip numbers) in `dir`.
fn eval_scene_moved(dir: &Path, name: &str, shift_mm: [f64; 3]) -> Evaluation {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let seed = GraspFile::load(&root.join("starts").join(name)).expect(name);
    let mesh = &seed.object.mesh;
    let shift = Vector3::from(shift_mm);
    let mut obj = String::new();
    for v in mesh.vertices() {
        let p = v.coords * 1e3 + shift;
        obj.push_str(&format!("v {} {} {}\n", p.x, p.y, p.z));
    }
    for t in mesh.indices() {
        obj.push_str(&format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1));
    }
    let tag = format!("{}-{}-{}-{}", name.trim_end_matches(".toml"), shift.x, shift.y, shift.z);
    std::fs::write(dir.join(format!("{tag}.obj")), obj).unwrap();
    let material = &seed.object.material;
    let object = format!(
        "mesh = \"{tag}.obj\"\nlength_unit = \"mm\"\nmaterial = {material:?}\nmass = {}\n",
        seed.object.mass
    );
    std::fs::write(dir.join(format!("{tag}-object.toml")), object).unwrap();
    let grasp = format!(
        "hand = {:?}\nobject = \"{tag}-object.toml\"\n[wrist]\ntranslation = [0, 0, 0]\n",
        seed.hand.path
    );
    let path = dir.join(format!("{tag}.toml"));
    std::fs::write(&path, grasp).unwrap();
    let moved = GraspFile::load(&path).unwrap_or_else(|e| panic!("{tag}: {e}"));
    let mut config = seed.config.clone();
    config.wrist.translation.vector += shift * 1e-3;
    let mut state = LocatorState::default();
    evaluate(&moved, &config, ContactSearch::Cold, &QualityOptions::default(), &mut state)
}

/// Moving the whole scene (object and hand) changes neither the patches nor the quality. A
/// translation once changed only the rounding of the pads' planar coordinates, which then held
/// both 0.0 and −0.0 on one edge; the 2-D hull sorted them apart and dropped a corner (the box
/// moved 500 mm along y: v 2.2751 for 2.4378; the can moved −250 mm: ε 0.2795 for 0.3555).
#[test]
fn the_whole_scene_moved_gives_the_same_patches_and_quality() {
    let dir = tempfile::tempdir().unwrap();
    for name in ["gripper-box.toml", "gripper-can.toml"] {
        let reference = eval_scene_moved(dir.path(), name, [0.0; 3]);
        let at = |shift: [f64; 3]| format!("{name} moved by {shift:?} mm");
        for shift in [[0.0, 500.0, 0.0], [0.0, -250.0, 0.0], [123.4, 0.0, 0.0], [0.0, 0.0, 1e4]] {
            let moved = eval_scene_moved(dir.path(), name, shift);
            assert_nearly_same(&at(shift), &reference.quality, &moved.quality, 1e-9);
            for (a, b) in reference.analysis.contacts.iter().zip(&moved.analysis.contacts) {
                assert_eq!((a.kind, a.points.len()), (b.kind, b.points.len()), "{}", at(shift));
            }
        }
    }
}

/// The box's faces split into `n` × `n` quads (two triangles each; the same closed surface), as
/// an OBJ in mm; `flipped` splits each quad along its other diagonal.
fn box_obj(n: usize, flipped: bool) -> String {
    let (x, y, z) = (30.0, 20.0, 50.0);
    // Each face: a corner and two edges whose cross product points out of the box.
    let faces: [([f64; 3], [f64; 3], [f64; 3]); 6] = [
        ([-x, -y, -z], [0.0, 2.0 * y, 0.0], [2.0 * x, 0.0, 0.0]),
        ([-x, -y, z], [2.0 * x, 0.0, 0.0], [0.0, 2.0 * y, 0.0]),
        ([-x, -y, -z], [2.0 * x, 0.0, 0.0], [0.0, 0.0, 2.0 * z]),
        ([-x, y, -z], [0.0, 0.0, 2.0 * z], [2.0 * x, 0.0, 0.0]),
        ([-x, -y, -z], [0.0, 0.0, 2.0 * z], [0.0, 2.0 * y, 0.0]),
        ([x, -y, -z], [0.0, 2.0 * y, 0.0], [0.0, 0.0, 2.0 * z]),
    ];
    let mut obj = String::new();
    let mut count = 0;
    for (o, u, v) in faces {
        let at = |i: usize, j: usize| {
            let (a, b) = (i as f64 / n as f64, j as f64 / n as f64);
            [0, 1, 2].map(|k| o[k] + u[k] * a + v[k] * b)
        };
        for i in 0..n {
            for j in 0..n {
                for p in [at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)] {
                    obj.push_str(&format!("v {} {} {}\n", p[0], p[1], p[2]));
                }
                let f = count + 1;
                let [a, b] = if flipped {
                    [[f, f + 1, f + 3], [f + 1, f + 2, f + 3]]
                } else {
                    [[f, f + 1, f + 2], [f, f + 2, f + 3]]
                };
                obj.push_str(&format!(
                    "f {} {} {}\nf {} {} {}\n",
                    a[0], a[1], a[2], b[0], b[1], b[2]
                ));
                count += 4;
            }
        }
    }
    obj
}

/// A start on the box (`starts/NAME`) moved onto the box meshed by [`box_obj`]`(n, flipped)`,
/// written into `dir`.
fn on_box_mesh(dir: &Path, name: &str, n: usize, flipped: bool) -> GraspFile {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mesh = format!("box-{n}-{flipped}");
    std::fs::write(dir.join(format!("{mesh}.obj")), box_obj(n, flipped)).unwrap();
    let object = format!(
        "mesh = \"{mesh}.obj\"\nlength_unit = \"mm\"\nmaterial = \"wood\"\ndensity = 700.0\n"
    );
    std::fs::write(dir.join(format!("{mesh}.toml")), object).unwrap();
    let start = std::fs::read_to_string(root.join("starts").join(name)).unwrap();
    let hands = format!("\"{}/hands/", root.display());
    let moved = start
        .replace("\"../hands/", &hands)
        .replace("\"../objects/box.toml\"", &format!("\"{mesh}.toml\""));
    let path = dir.join(format!("{mesh}-{name}"));
    std::fs::write(&path, moved).unwrap();
    GraspFile::load(&path).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// The same patches (kind and corner count, in order), and ε within `tolerance` of each other.
fn assert_same_patches(at: &str, coarse: &Evaluation, fine: &Evaluation, tolerance: f64) {
    let (a, b) = (coarse.quality.epsilon, fine.quality.epsilon);
    assert!((a - b).abs() <= tolerance * a, "{at}: ε {a} coarse, {b} fine");
    let kinds = |e: &Evaluation| {
        e.analysis.contacts.iter().map(|c| (c.link.clone(), c.kind)).collect::<Vec<_>>()
    };
    assert_eq!(kinds(coarse), kinds(fine), "{at}");
}

/// A finely meshed box gives the coarse box's patches and quality. Its pads' corners fall inside
/// triangles 0.67 × 1.67 mm: when points were merged (1 mm) before the hull was taken, a point
/// near a corner stood for it and cut it off (a heptagon for the rectangle, v 2.4144 for
/// 2.4378; the Barrett's ε 0.2159 for 0.2164; found by a fuzzing review).
#[test]
fn a_finely_meshed_box_gives_the_coarse_boxs_patches_and_quality() {
    let dir = tempfile::tempdir().unwrap();
    for name in ["gripper-box.toml", "barrett-box.toml"] {
        let coarse = eval(name);
        let fine = eval_grasp_moved(&on_box_mesh(dir.path(), name, 60, false), [0.0; 3], [0.0; 3]);
        assert_nearly_same(name, &coarse.quality, &fine.quality, 1e-9);
        assert_same_patches(name, &coarse, &fine, 1e-9);
        for (a, b) in coarse.analysis.contacts.iter().zip(&fine.analysis.contacts) {
            assert_eq!(a.points.len(), b.points.len(), "{name}: {}", a.link);
        }
    }
}

/// The gripper turned off its seed, on the box meshed in 60 × 60 quads per face and on the box in
/// 12 triangles with each face's other diagonal: the shipped box's contacts and quality.
/// - Turned 0.5° in the plane of its pads, each pad's edge passes within the contact band of
///   the fine mesh's inner vertices, where parry's normal came from the closest points between
///   the pad's edge and the vertex: four point contacts 2° to 8° off the face (v 2.5449 for the
///   coarse box's 2.4391).
/// - Tilted by (0.3°, 0.4°, 0), the fine mesh's points inside a pad's band made a plane where
///   the coarse box gives a line (ε 0.0126 for 0.0021), and the coarse box's diagonals added
///   points of their own.
/// - Tilted by 0.0025° about y, the diagonals' points kept planes (ε 0.1737) where the pads'
///   far corners are out of the band.
///
/// Where a pad lies along the box's top edge (the tilt by (0.3°, 0.4°, 0)), the patch normal is
/// still the mean of parry's per-triangle normals, each from the closest points to its own
/// triangle: the fine mesh's triangles at the line's far end take that end's crossing of the
/// pad's side edge with the top edge, the coarse triangle only the nearer end's. The normals
/// differ by 9e-6 rad, and this grasp's ε (0.014, two lines at different heights) by 1.5e-4 of
/// itself. Elsewhere the contacts agree to rounding.
#[test]
fn the_box_in_other_triangles_gives_the_same_contacts_off_the_seed() {
    let dir = tempfile::tempdir().unwrap();
    let deg = |v: [f64; 3]| v.map(f64::to_radians);
    let meshes = [
        on_box_mesh(dir.path(), "gripper-box.toml", 60, false),
        on_box_mesh(dir.path(), "gripper-box.toml", 1, true),
    ];
    let turns = [
        ([0.5, 0.0, 0.0], 1e-9),
        ([0.3, 0.4, 0.0], 2e-4),
        ([0.0, 0.0025, 0.0], 1e-9),
        ([0.01, -0.02, 0.03], 1e-9),
    ];
    // The Barrett moved so that a fingertip's edge crosses the box's bottom edge next to a vertex
    // the fine mesh has in the middle of it: parry clamped the crossing to that vertex, an extra
    // point 4° off (ε 0.1062 for 0.0954). A review's probe found it.
    let barrett = [
        on_box_mesh(dir.path(), "barrett-box.toml", 60, false),
        on_box_mesh(dir.path(), "barrett-box.toml", 1, true),
    ];
    let barrett_move = ([-2.647e-3, -0.576e-3, 1.325e-3], [3.3003, -0.0486, 0.8423]);
    let cases = turns
        .iter()
        .map(|&(turn, tolerance)| ("gripper-box.toml", &meshes, [0.0; 3], turn, tolerance))
        .chain([("barrett-box.toml", &barrett, barrett_move.0, barrett_move.1, 1e-9)]);
    for (start, meshes, shift, turn, tolerance) in cases {
        let shipped = eval_moved(start, shift, deg(turn));
        for (grasp, mesh) in meshes.iter().zip(["60 x 60 quads", "other diagonals"]) {
            let other = eval_grasp_moved(grasp, shift, deg(turn));
            let at = format!("{start} moved by {shift:?} m, {turn:?}°, box in {mesh}");
            assert_same_patches(&at, &shipped, &other, tolerance);
            assert_nearly_same(&at, &shipped.quality, &other.quality, tolerance);
            for (a, b) in shipped.analysis.contacts.iter().zip(&other.analysis.contacts) {
                assert_eq!(a.points.len(), b.points.len(), "{at}: {}", a.link);
                assert!(
                    (a.normal - b.normal).norm() < tolerance,
                    "{at}: {} {} {}",
                    a.link,
                    a.normal,
                    b.normal
                );
            }
        }
    }
}

/// A can of radius 33 mm and height 115 mm in `sides` sides (caps fanned from their centres), as
/// an OBJ in mm.
fn can_obj(sides: usize) -> String {
    let (r, h) = (33.0, 115.0);
    let mut obj = String::new();
    for z in [0.0, h] {
        for i in 0..sides {
            let a = std::f64::consts::TAU * i as f64 / sides as f64;
            obj.push_str(&format!("v {} {} {z}\n", r * a.cos(), r * a.sin()));
        }
    }
    obj.push_str(&format!("v 0 0 0\nv 0 0 {h}\n"));
    let (bottom, top) = (2 * sides + 1, 2 * sides + 2);
    for i in 0..sides {
        let (a, b) = (i + 1, (i + 1) % sides + 1);
        let (c, d) = (a + sides, b + sides);
        obj.push_str(&format!(
            "f {a} {b} {d}\nf {a} {d} {c}\nf {bottom} {b} {a}\nf {top} {c} {d}\n"
        ));
    }
    obj
}

/// Contacts the feature rules once dropped, found by a review of them:
/// - a can in 6 400 sides, whose facets meet at 9.8e-4 rad, was one flat face to a coplanarity
///   of 1e-3 rad, and the gripper's pads, which touch it along lines, lost every point;
/// - a pad whose face has more than four vertices (a cylinder's cap, facing the box): parry
///   clips only four of them, so the cap's vertex that touches had only parry's closest point
///   to stand for it, which was dropped on a flat face (turned 3° about y: no contact at all).
#[test]
fn contacts_that_only_a_mesh_feature_or_the_closest_point_witnesses_are_kept() {
    let dir = tempfile::tempdir().unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let absolute = |text: &str| {
        text.replace("\"../hands/", &format!("\"{}/hands/", root.display()))
            .replace("\"../objects/", &format!("\"{}/objects/", root.display()))
    };
    std::fs::write(dir.path().join("can.obj"), can_obj(6400)).unwrap();
    let object = "mesh = \"can.obj\"\nlength_unit = \"mm\"\nmaterial = \"metal\"\nmass = 0.35\n";
    std::fs::write(dir.path().join("can.toml"), object).unwrap();
    let start = std::fs::read_to_string(root.join("starts/gripper-can.toml")).unwrap();
    let path = dir.path().join("fine-can.toml");
    std::fs::write(
        &path,
        absolute(&start)
            .replace(&format!("\"{}/objects/can.toml\"", root.display()), "\"can.toml\""),
    )
    .unwrap();
    let grasp = GraspFile::load(&path).unwrap();
    let fine = eval_grasp_moved(&grasp, [0.0; 3], [0.0; 3]);
    let kinds: Vec<ContactKind> = fine.analysis.contacts.iter().map(|c| c.kind).collect();
    assert_eq!(kinds, [ContactKind::Line, ContactKind::Line], "the can in 6400 sides");
    assert!(fine.quality.force_closure && fine.quality.epsilon > 0.35, "{:?}", fine.quality);

    let hand = std::fs::read_to_string(root.join("hands/gripper.toml")).unwrap();
    let cylinder_pads =
        hand.replace("box = [60, 20, 10]", "cylinder = [10, 10]\nrotate_deg = [[0, 90, 0]]\n#");
    assert_eq!(cylinder_pads.matches("cylinder =").count(), 2);
    std::fs::write(dir.path().join("cylinder-pads.toml"), cylinder_pads).unwrap();
    let start = std::fs::read_to_string(root.join("starts/gripper-box.toml")).unwrap();
    let start = absolute(&start)
        .replace(&format!("\"{}/hands/gripper.toml\"", root.display()), "\"cylinder-pads.toml\"");
    let path = dir.path().join("cylinder-pads-box.toml");
    std::fs::write(&path, start).unwrap();
    let grasp = GraspFile::load(&path).unwrap();
    for turn in [-3.0f64, 3.0] {
        let e = eval_grasp_moved(&grasp, [0.0; 3], [0.0, turn.to_radians(), 0.0]);
        let links: Vec<&str> = e.analysis.contacts.iter().map(|c| c.link.as_str()).collect();
        assert_eq!(links, ["left pad", "right pad"], "cylinder pads turned {turn}° about y");
    }
}
