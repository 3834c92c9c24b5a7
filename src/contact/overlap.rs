//! Links of the hand that overlap each other in a located configuration.
//!
//! The locator closes each finger against the object alone: a finger that misses the object
//! closes to its limit, through the palm or another finger if they are in the way (the Barrett's
//! distal links reach 15 mm into its palm at their closed limit). [`link_overlaps`] finds such
//! overlaps after the fact, so that a grasp the hand could not take is reported, not hidden. A
//! link is not checked against the link it hangs from (the previous link of its chain, or the
//! palm for a chain's first link) or against a link on the same joint: they meet at the joint by
//! design (the shipped models' boxes overlap there by up to 11 mm). Every chain hangs from the
//! palm, so links of two chains are always checked (a finger written as two chains, the second
//! repeating the first one's joints, is two fingers here).

use super::locate::{LinkBox, PlacedBox};
use crate::kinematics;
use crate::model::{Hand, Link};
use nalgebra::{Isometry3, Vector3};
use parry3d_f64::shape::ConvexPolyhedron;

/// Two links overlap when their penetration depth ([`penetration_depth`]) exceeds this (m):
/// links that only touch (the Barrett's proximal links meet at 0 at their closed limit) do not.
pub const OVERLAP_TOLERANCE: f64 = 1e-6;

/// Two links of the hand that overlap, and by how much.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct LinkOverlap {
    /// The two links' names, the earlier in the hand file first (the palm before every chain).
    pub links: [String; 2],
    /// The deepest penetration between any two of their convex pieces (m).
    pub depth: f64,
}

impl std::fmt::Display for LinkOverlap {
    /// "`palm` and `F1 distal link`, by 15.43 mm"; under 0.1 mm in µm ("by 3.0 µm").
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        let [a, b] = &self.links;
        if self.depth >= 1e-4 {
            write!(f, "`{a}` and `{b}`, by {:.2} mm", self.depth * 1e3)
        } else {
            write!(f, "`{a}` and `{b}`, by {:.1} µm", self.depth * 1e6)
        }
    }
}

/// `overlaps` on one line, separated by semicolons, for the notes of `compare` and `grid`.
pub fn listed(overlaps: &[LinkOverlap]) -> String {
    overlaps.iter().map(|o| o.to_string()).collect::<Vec<_>>().join("; ")
}

/// A link of the hand placed in the world, for the overlap test.
struct Placed<'a> {
    link: &'a Link,
    pose: Isometry3<f64>,
    /// The chain (`None` for the palm).
    chain: Option<usize>,
    /// The joint of its chain's links it hangs from: the nearest earlier joint that carries a
    /// link (`None` when it hangs from the palm).
    parent_joint: Option<usize>,
    /// A box holding every point of the link, placed in the world.
    bounds: PlacedBox,
}

impl Placed<'_> {
    /// Whether the two links meet at a joint by design: one hangs from the other, or both hang
    /// from the same joint of one chain.
    fn adjacent(&self, other: &Placed) -> bool {
        let hangs_from = |a: &Placed, b: &Placed| match (a.chain, b.chain) {
            (Some(_), None) => a.parent_joint.is_none(),
            (Some(ca), Some(cb)) => {
                ca == cb && a.parent_joint.is_some() && a.parent_joint == b.link.joint
            }
            _ => false,
        };
        let same_joint = self.chain.is_some()
            && self.chain == other.chain
            && self.link.joint == other.link.joint;
        same_joint || hangs_from(self, other) || hangs_from(other, self)
    }

    /// Whether the two links' boxes are apart: then they cannot overlap.
    fn apart(&self, other: &Placed) -> bool {
        self.bounds.apart(&other.bounds)
    }

    /// The deepest penetration between the two links' pieces (m), 0 when none penetrates.
    fn depth(&self, other: &Placed) -> f64 {
        let mut deepest: f64 = 0.0;
        for a in &self.link.pieces {
            for b in &other.link.pieces {
                let (pa, pb) = (self.pose * a.local, other.pose * b.local);
                // GJK's yes or no first: the separating-axis depth costs the product of the two
                // pieces' edge counts (a DLR fingertip has 216), and most pieces are apart.
                if parry3d_f64::query::intersection_test(&pa, &a.shape, &pb, &b.shape)
                    .unwrap_or(true)
                {
                    deepest = deepest.max(penetration_depth((&pa, &a.shape), (&pb, &b.shape)));
                }
            }
        }
        deepest
    }
}

/// The penetration depth of two convex pieces placed in the world (m): the shortest translation
/// that separates them, 0 when they are apart or only touch. By the separating-axis theorem:
/// the smallest overlap of their projections onto the normals of the faces of their Minkowski
/// difference, which are the face normals of either and the cross products of those pairs of
/// an edge of each whose arcs on the sphere of normals (from one adjacent face's normal to the
/// other's) cross: a test per pair of edges, and one projection per face of the difference, not
/// one per pair. parry merges a piece's faces whose normals differ by up to about 2e-4 rad, so
/// on thin pieces (under a millimetre) the depth can come out up to tens of µm high, never low:
/// every axis's overlap bounds it from above. Pieces with more than [`EXACT_EDGE_PAIRS`] pairs
/// of edges get an upper bound (`bounded_depth`). (parry's own `contact` runs EPA, which on
/// polyhedra can stop early: it gives 3.5 mm for two 10 mm bars overlapping by 5 mm, and 0 for
/// two coincident ones.)
pub fn penetration_depth(
    (pose_a, a): (&Isometry3<f64>, &ConvexPolyhedron),
    (pose_b, b): (&Isometry3<f64>, &ConvexPolyhedron),
) -> f64 {
    let points = |pose: &Isometry3<f64>, s: &ConvexPolyhedron| -> Vec<Vector3<f64>> {
        s.points().iter().map(|p| (pose * p).coords).collect()
    };
    let (points_a, points_b) = (points(pose_a, a), points(pose_b, b));
    let normals = |pose: &Isometry3<f64>, s: &ConvexPolyhedron| -> Vec<Vector3<f64>> {
        s.faces().iter().map(|f| pose.rotation * f.normal.into_inner()).collect()
    };
    if a.edges().len() * b.edges().len() > EXACT_EDGE_PAIRS {
        return bounded_depth((pose_a, a), (pose_b, b), &points_a, &points_b);
    }
    let (normals_a, normals_b) = (normals(pose_a, a), normals(pose_b, b));
    // Each edge as its direction and its two faces' normals (B's negated, for A − B). An edge
    // inside a merged face has one face on both sides: an empty arc, which crosses none.
    let edges = |pose: &Isometry3<f64>, s: &ConvexPolyhedron, normals: &[Vector3<f64>], sign| {
        let face = |f: u32| normals.get(f as usize).map_or(Vector3::zeros(), |n| sign * n);
        s.edges()
            .iter()
            .map(|e| (pose.rotation * e.dir.into_inner(), face(e.faces[0]), face(e.faces[1])))
            .collect::<Vec<_>>()
    };
    let edges_a = edges(pose_a, a, &normals_a, 1.0);
    let edges_b = edges(pose_b, b, &normals_b, -1.0);
    let crosses = edges_a.iter().flat_map(|&(u, na, nb)| {
        edges_b.iter().filter_map(move |&(v, nc, nd)| {
            // The arcs na–nb and nc–nd cross when each arc's ends lie on both sides of the
            // other's great circle, and on the same hemisphere (Gregorius, "The separating
            // axis test between convex polyhedra", GDC 2013).
            let (bxa, dxc) = (nb.cross(&na), nd.cross(&nc));
            let (cba, dba, adc, bdc) = (nc.dot(&bxa), nd.dot(&bxa), na.dot(&dxc), nb.dot(&dxc));
            let crossing = cba * dba < 0.0 && adc * bdc < 0.0 && cba * bdc > 0.0;
            let c = u.cross(&v);
            // Parallel edges add no axis (their plane's normal is among the faces').
            (crossing && c.norm() > 1e-9).then(|| c.normalize())
        })
    });
    let axes = normals_a.iter().chain(&normals_b).copied().chain(crosses);
    smallest_overlap(axes, &points_a, &points_b)
}

/// Pieces with more pairs of edges than this (a 216-edge DLR fingertip against another has
/// 46 656) get `bounded_depth`: the exact test's cost grows with the pairs (two spheres of
/// 256 segments took 50 s).
pub const EXACT_EDGE_PAIRS: usize = 1_000_000;

/// An upper bound of the penetration depth of two large pieces (m): the smallest overlap along
/// their own frames' axes, the line between their points' centres and parry's contact normal.
/// Each axis's overlap bounds the depth from above; for round pieces the line between centres is
/// close to the best.
fn bounded_depth(
    (pose_a, a): (&Isometry3<f64>, &ConvexPolyhedron),
    (pose_b, b): (&Isometry3<f64>, &ConvexPolyhedron),
    points_a: &[Vector3<f64>],
    points_b: &[Vector3<f64>],
) -> f64 {
    let centre =
        |points: &[Vector3<f64>]| points.iter().sum::<Vector3<f64>>() / points.len() as f64;
    let between = centre(points_b) - centre(points_a);
    let contact = parry3d_f64::query::contact(pose_a, a, pose_b, b, 0.0).ok().flatten();
    let frame = |pose: &Isometry3<f64>| {
        let r = pose.rotation.to_rotation_matrix().into_inner();
        [r.column(0).into_owned(), r.column(1).into_owned(), r.column(2).into_owned()]
    };
    let axes = frame(pose_a)
        .into_iter()
        .chain(frame(pose_b))
        .chain(contact.map(|c| c.normal1.into_inner()))
        .chain(between.try_normalize(1e-12));
    smallest_overlap(axes, points_a, points_b)
}

/// The smallest overlap of the projections of `points_a` and `points_b` onto any of the unit
/// `axes` (m), 0 when some axis separates them.
fn smallest_overlap(
    axes: impl Iterator<Item = Vector3<f64>>,
    points_a: &[Vector3<f64>],
    points_b: &[Vector3<f64>],
) -> f64 {
    let range = |points: &[Vector3<f64>], axis: &Vector3<f64>| {
        points
            .iter()
            .map(|p| p.dot(axis))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| (lo.min(x), hi.max(x)))
    };
    let overlap = |axis: Vector3<f64>| {
        let ((lo_a, hi_a), (lo_b, hi_b)) = (range(points_a, &axis), range(points_b, &axis));
        (hi_a - lo_b).min(hi_b - lo_a)
    };
    axes.map(overlap).fold(f64::INFINITY, f64::min).max(0.0)
}

/// The pairs of links of `hand`, with the palm at `wrist` and joint values `joints[chain][joint]`,
/// that overlap by more than [`OVERLAP_TOLERANCE`], except the pairs that meet at a joint (module
/// documentation). In the order of the hand file.
pub fn link_overlaps(hand: &Hand, wrist: &Isometry3<f64>, joints: &[Vec<f64>]) -> Vec<LinkOverlap> {
    let poses = kinematics::forward(hand, wrist, joints);
    let mut placed = vec![Placed {
        link: &hand.palm,
        pose: poses.palm,
        chain: None,
        parent_joint: None,
        bounds: LinkBox::of(&hand.palm).placed(&poses.palm),
    }];
    for (c, chain) in hand.chains.iter().enumerate() {
        for (link, pose) in chain.links.iter().zip(&poses.chains[c].links) {
            let parent_joint =
                chain.links.iter().filter_map(|l| l.joint).filter(|&j| Some(j) < link.joint).max();
            let bounds = LinkBox::of(link).placed(pose);
            placed.push(Placed { link, pose: *pose, chain: Some(c), parent_joint, bounds });
        }
    }
    let mut overlaps = Vec::new();
    for (i, a) in placed.iter().enumerate() {
        for b in &placed[i + 1..] {
            if a.adjacent(b) || a.apart(b) {
                continue;
            }
            let depth = a.depth(b);
            if depth > OVERLAP_TOLERANCE {
                overlaps
                    .push(LinkOverlap { links: [a.link.name.clone(), b.link.name.clone()], depth });
            }
        }
    }
    overlaps
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::test_fixtures::{bar, cuboid, dof, hand, revolute};
    use crate::model::{Chain, ConvexPiece};
    use nalgebra::{Point3, UnitQuaternion};

    /// A finger of one 100 mm bar along +x from `base`, turning about z.
    fn finger(name: &str, base: Isometry3<f64>, dof: usize) -> Chain {
        Chain {
            name: name.into(),
            base,
            joints: vec![revolute(&format!("{name} joint"), 0.1, dof, 1.0, (0.0, 2.0))],
            links: vec![bar(&format!("{name} bar"), 0, 0.1)],
            closing: None,
        }
    }

    fn at(x: f64, y: f64, z: f64) -> Isometry3<f64> {
        Isometry3::translation(x, y, z)
    }

    /// Two 10 mm square bars side by side, `gap` apart in y (negative: overlapping), 20 mm
    /// above the palm so that neither meets it.
    fn two_fingers(gap: f64) -> Hand {
        let dofs = vec![dof("a", 0.0, 2.0, false), dof("b", 0.0, 2.0, false)];
        let chains =
            vec![finger("A", at(0.0, 0.0, 0.02), 0), finger("B", at(0.0, 0.01 + gap, 0.02), 1)];
        hand(dofs, chains)
    }

    #[test]
    fn side_by_side_bars_overlap_by_their_shared_width() {
        let joints = vec![vec![0.0], vec![0.0]];
        let wrist = Isometry3::identity();
        for (gap, depth) in [(-0.003, 0.003), (-0.01, 0.01), (-0.0071, 0.0071)] {
            let found = link_overlaps(&two_fingers(gap), &wrist, &joints);
            assert_eq!(found.len(), 1, "gap {gap}: {found:?}");
            assert_eq!(found[0].links, ["A bar".to_string(), "B bar".to_string()]);
            assert!((found[0].depth - depth).abs() < 1e-9, "gap {gap}: {found:?}");
        }
        // Apart, touching, or within the tolerance: nothing.
        for gap in [0.001, 0.0, -0.5e-6] {
            assert!(link_overlaps(&two_fingers(gap), &wrist, &joints).is_empty(), "gap {gap}");
        }
        // Turning B's bar away by 90° clears A's: the overlap follows the joints.
        assert!(link_overlaps(&two_fingers(-0.003), &wrist, &[vec![0.0], vec![1.6]]).is_empty());
    }

    #[test]
    fn links_that_meet_at_a_joint_are_not_reported_but_others_in_the_chain_are() {
        // Three bars, each 30 mm longer than its joint's `a`, so that each overlaps the one it
        // hangs from by 30 mm along its length; the first also reaches into the palm's cube.
        let joint = |name: &str| revolute(name, 0.05, 0, 1.0, (0.0, 4.0));
        let chain = Chain {
            name: "finger".into(),
            base: at(0.0, 0.0, -0.01),
            joints: vec![joint("j0"), joint("j1"), joint("j2")],
            links: vec![bar("bar 0", 0, 0.08), bar("bar 1", 1, 0.08), bar("bar 2", 2, 0.08)],
            closing: None,
        };
        let h = hand(vec![dof("q", 0.0, 4.0, false)], vec![chain]);
        let straight = vec![vec![0.0, 0.0, 0.0]];
        assert!(link_overlaps(&h, &Isometry3::identity(), &straight).is_empty());
        // Folded back at the middle joint, the second bar reaches 5 mm into the palm's 10 mm
        // cube (x from 0), and the third lies on the first (x from −50 to 30 mm over −30 to 50
        // mm, the same 10 mm square section) and through the palm's cube.
        let folded = vec![vec![0.0, std::f64::consts::PI, 0.0]];
        let found = link_overlaps(&h, &Isometry3::identity(), &folded);
        let pairs: Vec<([&str; 2], f64)> =
            found.iter().map(|o| (o.links.each_ref().map(|l| l.as_str()), o.depth)).collect();
        let expected =
            [(["palm", "bar 1"], 0.005), (["palm", "bar 2"], 0.01), (["bar 0", "bar 2"], 0.01)];
        assert_eq!(pairs.len(), expected.len(), "{found:?}");
        for ((links, depth), (want, want_depth)) in pairs.iter().zip(expected) {
            assert!(*links == want && (depth - want_depth).abs() < 1e-9, "{found:?}");
        }
    }

    #[test]
    fn the_barrett_fingers_reach_into_the_palm_only_at_their_closed_limit() {
        let h = Hand::load(std::path::Path::new("hands/barrett.toml")).unwrap();
        assert!(h.warnings.is_empty(), "{:?}", h.warnings);
        let at_flexion = |q: f64| {
            let mut dofs: Vec<f64> = h.dofs.iter().map(|d| d.default).collect();
            for &dof in &h.closing_dofs() {
                dofs[dof] = q;
            }
            crate::kinematics::joint_values(&h, &dofs)
        };
        let wrist = Isometry3::identity();
        assert!(link_overlaps(&h, &wrist, &at_flexion(0.0)).is_empty());
        assert!(link_overlaps(&h, &wrist, &at_flexion(1.5)).is_empty());
        let closed = link_overlaps(&h, &wrist, &at_flexion(144f64.to_radians()));
        let pairs: Vec<[&str; 2]> =
            closed.iter().map(|o| o.links.each_ref().map(|l| l.as_str())).collect();
        let expected =
            ["F1 distal link", "F2 distal link", "F3 distal link"].map(|link| ["palm", link]);
        assert_eq!(pairs, expected, "{closed:?}");
        assert!(closed.iter().all(|o| o.depth > 0.015 && o.depth < 0.016), "{closed:?}");
    }

    #[test]
    fn a_hand_whose_fingers_overlap_when_open_warns_on_loading() {
        let text = std::fs::read_to_string("hands/barrett.toml").unwrap();
        // F2's base moved onto F1's side, 10 mm from it: their 25 mm wide proximal links
        // overlap by 15 mm.
        let moved = text.replace(
            "base = { translation = [-25, 0, -1] }",
            "base = { translation = [15, 0, -1], rotate_deg = [[0, 180, 0]] }",
        );
        assert_ne!(moved, text);
        let dir = std::env::temp_dir().join(format!("grasp-opt-overlap-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("barrett.toml");
        std::fs::write(&path, moved).unwrap();
        let h = Hand::load(&path);
        std::fs::remove_dir_all(&dir).unwrap();
        let warnings = h.unwrap().warnings;
        assert_eq!(warnings.len(), 1, "{warnings:?}");
        assert!(
            warnings[0].contains("`F1 proximal link` and `F2 proximal link`, by 15.00 mm"),
            "{warnings:?}"
        );
    }

    /// The penetration depth of two boxes (half-sizes about their poses) by the separating-axis
    /// theorem over all 15 axes (the 3 face normals of each, the 9 cross products of their edge
    /// directions), exact for boxes: a second implementation, without the Gauss-map pruning of
    /// [`penetration_depth`]. parry's cuboid–cuboid `contact`, the oracle before, gave 6.34 mm
    /// for a pair whose depth is 8.53 mm on every axis (found by a review's random seed).
    fn box_depth(a: (&Isometry3<f64>, Vector3<f64>), b: (&Isometry3<f64>, Vector3<f64>)) -> f64 {
        let corners = |(pose, half): (&Isometry3<f64>, Vector3<f64>)| -> Vec<Vector3<f64>> {
            (0..8)
                .map(|k| {
                    let sign = |bit: usize| if k & bit == 0 { -1.0 } else { 1.0 };
                    let local = Vector3::new(sign(1) * half.x, sign(2) * half.y, sign(4) * half.z);
                    (pose * Point3::from(local)).coords
                })
                .collect()
        };
        let (corners_a, corners_b) = (corners(a), corners(b));
        let axes_of = |pose: &Isometry3<f64>| -> [Vector3<f64>; 3] {
            [Vector3::x(), Vector3::y(), Vector3::z()].map(|e| pose.rotation * e)
        };
        let (axes_a, axes_b) = (axes_of(a.0), axes_of(b.0));
        let mut axes: Vec<Vector3<f64>> = axes_a.iter().chain(&axes_b).copied().collect();
        for u in &axes_a {
            for v in &axes_b {
                axes.extend(u.cross(v).try_normalize(1e-9));
            }
        }
        let span = |points: &[Vector3<f64>], axis: &Vector3<f64>| {
            points
                .iter()
                .map(|p| p.dot(axis))
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| (lo.min(x), hi.max(x)))
        };
        let overlap = axes.iter().map(|axis| {
            let ((a0, a1), (b0, b1)) = (span(&corners_a, axis), span(&corners_b, axis));
            (a1 - b0).min(b1 - a0)
        });
        overlap.fold(f64::INFINITY, f64::min).max(0.0)
    }

    /// A finger whose one link is a box of half-sizes `half` about the chain base, `base` in the
    /// palm frame (its joint turns by 0 with no offset).
    fn box_finger(name: &str, base: Isometry3<f64>, half: Vector3<f64>) -> Chain {
        let link = Link {
            name: name.into(),
            joint: Some(0),
            pieces: vec![ConvexPiece {
                local: Isometry3::identity(),
                shape: cuboid((-half).into(), half.into()),
            }],
            material: "rubber".into(),
        };
        let joints = vec![revolute(&format!("{name} joint"), 0.0, 0, 0.0, (0.0, 1.0))];
        Chain { name: name.into(), base, joints, links: vec![link], closing: None }
    }

    fn vector((x, y, z): (f64, f64, f64)) -> Vector3<f64> {
        Vector3::new(x, y, z)
    }

    #[test]
    fn depths_under_a_tenth_of_a_millimetre_are_shown_in_micrometres() {
        let overlap = |depth| LinkOverlap { links: ["a".into(), "b".into()], depth };
        assert_eq!(overlap(0.015431).to_string(), "`a` and `b`, by 15.43 mm");
        assert_eq!(overlap(3e-6).to_string(), "`a` and `b`, by 3.0 µm");
        assert_eq!(
            listed(&[overlap(1e-4), overlap(2.5e-5)]),
            "`a` and `b`, by 0.10 mm; `a` and `b`, by 25.0 µm"
        );
    }

    /// A UV sphere of `radius` (64 × 32 segments) as a convex piece.
    fn ball(radius: f64) -> ConvexPolyhedron {
        let mut points = vec![Point3::new(0.0, 0.0, radius), Point3::new(0.0, 0.0, -radius)];
        for i in 1..32 {
            let polar = std::f64::consts::PI * i as f64 / 32.0;
            for j in 0..64 {
                let azimuth = std::f64::consts::TAU * j as f64 / 64.0;
                let (s, c) = (polar.sin(), polar.cos());
                points.push(Point3::new(s * azimuth.cos(), s * azimuth.sin(), c) * radius);
            }
        }
        ConvexPolyhedron::from_convex_hull(&points).expect("a ball")
    }

    #[test]
    fn fine_pieces_get_an_upper_bound_close_to_the_depth() {
        let (a, b) = (ball(0.01), ball(0.008));
        assert!(a.edges().len() * b.edges().len() > EXACT_EDGE_PAIRS);
        let towards = Vector3::new(1.0, 2.0, -0.5).normalize();
        let pose_a = Isometry3::translation(0.01, 0.0, 0.0);
        for gap in [0.012, 0.015, 0.0179] {
            let pose_b = Isometry3::from_parts(
                (pose_a.translation.vector + towards * gap).into(),
                UnitQuaternion::new(Vector3::new(0.3, -0.2, 0.1)),
            );
            // Two true balls overlap by 18 mm − gap; the facets (at most 0.012 mm inside the
            // spheres) can take off a little.
            let depth = penetration_depth((&pose_a, &a), (&pose_b, &b));
            let exact = 0.018 - gap;
            assert!(depth <= exact + 1e-12 && depth > exact - 3e-5, "gap {gap}: {depth}");
        }
        let apart = Isometry3::translation(0.01 + 0.0181, 0.0, 0.0);
        assert_eq!(penetration_depth((&pose_a, &a), (&apart, &b)), 0.0);
    }

    /// Whether every face of `piece` holds its vertices on its plane (to 1e-12 m): parry merges
    /// triangles whose normals differ by up to about 2e-4 rad into one face.
    fn flat_faces(piece: &ConvexPolyhedron) -> bool {
        let around = piece.vertices_adj_to_face();
        piece.faces().iter().all(|f| {
            let first = f.first_vertex_or_edge as usize;
            let ids = &around[first..first + f.num_vertices_or_edges as usize];
            let at = |i: &u32| piece.points()[*i as usize].coords.dot(&f.normal);
            let (lo, hi) = ids
                .iter()
                .map(at)
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| (lo.min(x), hi.max(x)));
            hi - lo <= 1e-12
        })
    }

    proptest::proptest! {
        /// Two fingers' one-box links in random poses: the depth reported is the boxes' exact
        /// separating-axis depth ([`box_depth`]), and nothing is reported for boxes apart.
        #[test]
        fn box_depth_matches_parrys_cuboid_depth(
            half_a in (0.005..0.03f64, 0.005..0.03f64, 0.005..0.03f64),
            half_b in (0.005..0.03f64, 0.005..0.03f64, 0.005..0.03f64),
            shift in (-0.05..0.05f64, -0.05..0.05f64, -0.05..0.05f64),
            turn_a in (-3.2..3.2f64, -3.2..3.2f64, -3.2..3.2f64),
            turn_b in (-3.2..3.2f64, -3.2..3.2f64, -3.2..3.2f64),
        ) {
            let (half_a, half_b) = (vector(half_a), vector(half_b));
            let pose_a = Isometry3::rotation(vector(turn_a));
            let pose_b =
                Isometry3::from_parts(vector(shift).into(), UnitQuaternion::new(vector(turn_b)));
            let chains = vec![box_finger("A", pose_a, half_a), box_finger("B", pose_b, half_b)];
            let h = hand(vec![dof("q", 0.0, 1.0, false)], chains);
            let found = link_overlaps(&h, &Isometry3::identity(), &[vec![0.0], vec![0.0]]);
            let expected = box_depth((&pose_a, half_a), (&pose_b, half_b));
            let reported = found.iter().map(|o| o.depth).fold(0.0, f64::max);
            if expected > 1e-6 {
                proptest::prop_assert!(
                    (reported - expected).abs() < 1e-9,
                    "cuboids {expected}, reported {reported}: {found:?}"
                );
            } else if expected == 0.0 {
                proptest::prop_assert!(found.is_empty(), "apart, reported {found:?}");
            }
        }

        /// Two random convex pieces (hulls of 5 to 14 random points) in random poses: the depth
        /// is the distance from the origin to the boundary of their Minkowski difference (the
        /// hull, by the project's own Quickhull, of every point of one minus every point of the
        /// other), and 0 where the origin lies outside it.
        #[test]
        fn depth_is_the_minkowski_difference_s_inner_distance(
            cloud_a in proptest::collection::vec((-0.02..0.02f64, -0.02..0.02f64, -0.02..0.02f64), 5..15),
            cloud_b in proptest::collection::vec((-0.02..0.02f64, -0.02..0.02f64, -0.02..0.02f64), 5..15),
            shift in (-0.03..0.03f64, -0.03..0.03f64, -0.03..0.03f64),
            turn_b in (-3.2..3.2f64, -3.2..3.2f64, -3.2..3.2f64),
        ) {
            let hull_of = |cloud: &[(f64, f64, f64)]| {
                let points: Vec<Point3<f64>> = cloud.iter().map(|&p| vector(p).into()).collect();
                ConvexPolyhedron::from_convex_hull(&points)
            };
            let (Some(a), Some(b)) = (hull_of(&cloud_a), hull_of(&cloud_b)) else {
                return Ok(());
            };
            let pose_a = Isometry3::identity();
            let pose_b =
                Isometry3::from_parts(vector(shift).into(), UnitQuaternion::new(vector(turn_b)));
            let depth = penetration_depth((&pose_a, &a), (&pose_b, &b));
            let differences: Vec<nalgebra::SVector<f64, 3>> = a
                .points()
                .iter()
                .flat_map(|p| b.points().iter().map(move |q| p.coords - (pose_b * q).coords))
                .collect();
            let hull = crate::quality::Hull::<3>::new(&differences).expect("a solid difference");
            let inner = hull.facets().iter().map(|f| f.offset).fold(f64::INFINITY, f64::min);
            let expected = inner.max(0.0);
            // Never below the exact depth; equal to it unless parry merged triangles that are
            // not quite coplanar into one face, whose normal then misses the exact axis (the
            // module's thin-piece caveat).
            proptest::prop_assert!(
                depth > expected - 1e-12,
                "depth {depth} below the Minkowski difference's {expected}"
            );
            if flat_faces(&a) && flat_faces(&b) {
                proptest::prop_assert!(
                    (depth - expected).abs() < 1e-9,
                    "depth {depth}, Minkowski difference {expected}"
                );
            }
        }
    }
}
