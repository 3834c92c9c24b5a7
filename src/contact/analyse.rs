//! Contact analysis: the patches between touching links and the object, classified as point,
//! line or plane contacts, turned into point contacts with normals and friction.
//!
//! For each link piece within the contact threshold, parry's contact manifold against the object
//! mesh gives the patch's corner points (its clipping pairs a vertex with a face, or an edge with
//! an edge), and the closest point between the piece and the triangle, whose features it does
//! not know (it is placed by where it lies: on a vertex of the piece or not, on the triangle's
//! face, edge or vertex). By the pair of features that touch:
//! - one feature is a face: the normal is that face's normal (parry's manifold normal);
//! - edge on edge: the normal is along the cross product of the two edges (parry's closest-point
//!   direction, which is perpendicular to both);
//! - vertex on edge, vertex on vertex: no tangent plane; the point is discarded as unstable.
//!
//! The object's features are its own, not its mesh's ([`SurfaceFeatures`]): an edge or vertex
//! between coplanar triangles is part of the face, and a vertex in the middle of a straight
//! crease is part of the edge. A link's vertex there touches the face (or the edge). A link's
//! face or edge meeting an inner vertex or edge of a flat face, or a link's face over a vertex in
//! the middle of an edge, is where the triangulation cuts the patch, and that point is dropped
//! (the link's vertices on the face and its crossings with the object's real edges bound the
//! patch, as on the face in one triangle); so is the closest point on a flat face unless it is a
//! vertex of the piece (then it is that vertex on the face: parry clips at most four vertices of
//! a piece's face, so a cylinder's cap can touch with a vertex only the closest point stands
//! for), since otherwise it repeats a clipped point or lies anywhere along a parallel edge. A
//! manifold whose points within the prediction all lie on flat faces takes the face's normal. So
//! a face split into many triangles, or a box face's diagonal, gives the patches of the face in
//! one piece.
//!
//! A link's points are grouped by normal (cos > [`SAME_NORMAL_COS`]), and a group is split into
//! the parts that touch each other: the points of one convex piece are one part (a convex piece
//! meets a plane in one convex region), and two pieces' parts join when their regions come within
//! the merge distance (neighbouring facets touching across their shared edge, overlapping pieces
//! of one link). So the DLR
//! palm's two outer facets on a handset face are two line contacts, as in the paper's grasp 4,
//! not one plane patch spanning the trough between them. Within a part, the points are reduced
//! to the corners of their 2-D convex hull, and corners closer than the merge distance to one
//! kept before them (the closest to the link first) are dropped. A part of one corner is a point
//! contact (at the point closest to the link), two a line contact, more a plane contact.
//! Normals point into the object: the direction the link pushes.

use super::clearance::TOUCH_DEPTH;
use super::flat::{Surface, SurfaceFeatures};
use crate::contact_set::{ContactSet, PointContact, DEFAULT_CONE_EDGES};
use crate::kinematics;
use crate::model::{Hand, Link, MaterialTable, Object};
use nalgebra::{Isometry3, Point3, Translation3, Unit, Vector3};
use parry3d_f64::bounding_volume::BoundingVolume;
use parry3d_f64::query::details::NormalConstraints;
use parry3d_f64::query::{ContactManifold, DefaultQueryDispatcher, PersistentQueryDispatcher};
use parry3d_f64::shape::{ConvexPolyhedron, PackedFeatureId, Shape, Triangle};

/// Normals within this cosine belong to one contact patch.
pub const SAME_NORMAL_COS: f64 = 0.999;
/// The default distance below which two corners of a contact patch are merged, and two pieces'
/// contact regions join (m).
pub const DEFAULT_MERGE_DISTANCE: f64 = 1e-3;

/// The kind of a contact patch, by its number of corners.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ContactKind {
    /// A single point.
    Point,
    /// Two points: a segment.
    Line,
    /// Three or more points: a polygon.
    Plane,
}

/// One contact patch between a link and the object.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkContact {
    /// The link's name.
    pub link: String,
    /// The chain of the link; `None` for the palm.
    pub chain: Option<usize>,
    /// Point, line or plane.
    pub kind: ContactKind,
    /// The patch corners in the object frame (m).
    pub points: Vec<Point3<f64>>,
    /// Unit normal into the object.
    pub normal: Vector3<f64>,
    /// The friction coefficient between the link's and the object's materials.
    pub mu: f64,
}

/// Settings of the contact analysis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AnalyseOptions {
    /// The contact threshold (m): a point at most this far from the link touches it.
    pub threshold: f64,
    /// Points up to this far from the link (m, at least `threshold`) belong to a patch.
    pub prediction: f64,
    /// Corners of a patch closer than this are merged, and pieces' regions this close join (m).
    pub merge_distance: f64,
}

/// All contacts of a grasp.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Analysis {
    /// The contact patches.
    pub contacts: Vec<LinkContact>,
    /// Points discarded as unstable (vertex on edge, vertex on vertex).
    pub discarded: usize,
}

/// Finds and classifies every contact between the hand (at `wrist` with `joints`) and the object.
pub fn analyse(
    hand: &Hand,
    object: &Object,
    wrist: &Isometry3<f64>,
    joints: &[Vec<f64>],
    materials: &MaterialTable,
    options: &AnalyseOptions,
) -> Analysis {
    let poses = kinematics::forward(hand, wrist, joints);
    let mut analysis = Analysis::default();
    let mut surface_features = SurfaceFeatures::new(&object.mesh);
    let links = std::iter::once((None, &hand.palm, poses.palm)).chain(
        hand.chains.iter().enumerate().flat_map(|(c, chain)| {
            chain.links.iter().zip(&poses.chains[c].links).map(move |(l, p)| (Some(c), l, *p))
        }),
    );
    for (chain, link, pose) in links {
        let (manifolds, discarded) =
            link_manifolds(link, &pose, object, options.prediction, &mut surface_features);
        analysis.discarded += discarded;
        // Friction: the loaders check every link–object pair against the table (`GraspFile::load`;
        // the built-in table, which `compare` uses, has every pair), so this is found.
        let mu = materials.mu(&link.material, &object.material).unwrap_or(0.0);
        for (normal, group) in patches(manifolds, options) {
            let corners = patch_corners(group, &normal, options.merge_distance);
            let kind = match corners.len() {
                1 => ContactKind::Point,
                2 => ContactKind::Line,
                _ => ContactKind::Plane,
            };
            analysis.contacts.push(LinkContact {
                link: link.name.clone(),
                chain,
                kind,
                points: corners,
                normal,
                mu,
            });
        }
    }
    analysis
}

/// A contact point on the object (object frame) and its separation from the link (m).
type SeparatedPoint = (Point3<f64>, f64);

/// The contact points of a link piece against one object triangle, within the prediction.
struct Manifold {
    /// The link piece (its index in the link's pieces).
    piece: usize,
    /// Unit normal into the object.
    normal: Vector3<f64>,
    /// The points, each with its separation.
    points: Vec<SeparatedPoint>,
}

impl Manifold {
    /// The smallest separation of its points.
    fn closest(&self) -> f64 {
        self.points.iter().map(|p| p.1).fold(f64::INFINITY, f64::min)
    }
}

/// The contact manifolds (object frame) between `link` at `pose` and the object within
/// `prediction`, one per link piece and object triangle, and the number of unstable points
/// discarded.
///
/// Each is parry's convex–convex manifold of the piece against the triangle (what parry's
/// triangle-mesh manifold holds, one per triangle near the piece, in the order of the mesh's
/// BVH), with a tighter choice of triangles: parry takes every triangle whose box meets the
/// piece's box grown by the prediction and a 10 % margin, and most of them end up empty; here a
/// triangle is taken only when its box comes within twice the prediction of the piece's. A
/// triangle whose box stays farther is farther than the prediction from the piece, so its
/// manifold holds no point.
fn link_manifolds(
    link: &Link,
    pose: &Isometry3<f64>,
    object: &Object,
    prediction: f64,
    surface_features: &mut SurfaceFeatures,
) -> (Vec<Manifold>, usize) {
    let mut manifolds = Vec::new();
    let mut discarded = 0;
    let mesh = &object.mesh;
    for (piece_index, piece) in link.pieces.iter().enumerate() {
        let piece_pose = pose * piece.local;
        let reach = piece.shape.compute_aabb(&piece_pose).loosened(2.0 * prediction);
        let centre = piece_pose * piece.shape.local_aabb().center();
        for triangle_id in mesh.bvh().intersect_aabb(&reach) {
            // The BVH may return padding indices past the last triangle.
            if triangle_id >= mesh.num_triangles() as u32 {
                continue;
            }
            let triangle = mesh.triangle(triangle_id);
            let mut lift = 0.0;
            let mut measured_pose = piece_pose;
            let mut manifold =
                triangle_manifold(object, triangle_id, &piece.shape, &piece_pose, prediction);
            let closest = manifold.points.iter().map(|c| c.dist).fold(f64::INFINITY, f64::min);
            if closest <= TOUCH_DEPTH {
                // Touching (a face put exactly on a face): parry's direction between coincident
                // closest points is arbitrary (a palm on a box's top gave a normal 22° off, and
                // points 2 cm "deep"). Measure with the piece lifted off the triangle's plane.
                let Some(up) = facing(&triangle, &centre) else { continue };
                lift = TOUCH_LIFT;
                measured_pose = Translation3::from(up.into_inner() * lift) * piece_pose;
                manifold = triangle_manifold(
                    object,
                    triangle_id,
                    &piece.shape,
                    &measured_pose,
                    prediction + lift,
                );
            }
            let normal = (piece_pose.rotation * manifold.local_n1).normalize();
            if !normal.iter().all(|x| x.is_finite()) {
                continue;
            }
            let mut found = Manifold { piece: piece_index, normal, points: Vec::new() };
            // Whether every point within the prediction lies on a flat face of the object.
            let mut all_flat = true;
            for contact in &manifold.points {
                let separation = contact.dist - lift;
                if separation > prediction {
                    continue;
                }
                let link_feature = piece_feature(&piece.shape, contact.fid1, &contact.local_p1);
                let (mesh_feature, surface) =
                    surface_features.classify(triangle_id, contact.fid2, &contact.local_p2);
                // Every point, kept or not: a manifold that also touches a real edge or vertex
                // (a fingertip's vertex over a crease, within the band of both faces) keeps
                // parry's normal, which then lies between the faces'.
                all_flat &= surface == Surface::Face;
                // Points where the mesh's own vertices and edges cut a patch, which the object
                // in fewer triangles would not have: a link's face or edge meeting a vertex or
                // edge inside a flat face (inside the patch, or on the link's boundary between
                // the points that bound it), a link's face over a vertex in the middle of an
                // edge (on that edge, between the link's crossings with it). parry's closest
                // point (features unknown) on a flat face goes too: it repeats a clipped point,
                // or lies anywhere along a link's edge or face parallel to the face, where it
                // could win a corner's merge by rounding.
                let cut = match surface {
                    Surface::Face => {
                        link_feature.is_unknown()
                            || (!mesh_feature.is_face() && !link_feature.is_vertex())
                    }
                    Surface::Edge if mesh_feature.is_vertex() => {
                        link_feature.is_face() || link_feature.is_unknown()
                    }
                    // parry clamps an edge–edge pair to the ends of the triangle's edge. At a
                    // vertex in the middle of a straight crease the point then stands for a
                    // crossing on the crease's next piece (whose triangles report it), unless
                    // the link's edge passes through that vertex: its closest points then differ
                    // only across the crease.
                    Surface::Edge if link_feature.is_edge() => surface_features
                        .clamped_at_mid_crease(
                            triangle_id,
                            mesh_feature,
                            &contact.local_p2,
                            &(measured_pose * contact.local_p1),
                        ),
                    Surface::Edge | Surface::Vertex => false,
                };
                if cut {
                    continue;
                }
                // Stable: a face on either side, or edge on edge (a link's vertex on the
                // object's edge or vertex has no tangent plane).
                let stable = link_feature.is_face()
                    || surface == Surface::Face
                    || (link_feature.is_edge() && surface == Surface::Edge)
                    || link_feature.is_unknown();
                if !stable {
                    discarded += 1;
                    continue;
                }
                // The triangle is in the mesh (object) frame.
                found.points.push((contact.local_p2, separation));
            }
            if found.points.is_empty() {
                continue;
            }
            // Where the surface is flat, the face's normal (into the object: away from the
            // piece), whatever features parry's direction came from.
            if all_flat {
                if let Some(up) = facing(&triangle, &centre) {
                    found.normal = -up.into_inner();
                }
            }
            manifolds.push(found);
        }
    }
    (manifolds, discarded)
}

/// A link piece's feature `feature` at `point` (piece frame): a vertex of the piece when parry
/// does not know the feature (its closest point) and the point is one of the piece's vertices
/// (within a billionth of the piece's size), else `feature`. parry clips at most four vertices
/// of a piece's face, so a piece with larger faces (a cylinder's cap) can touch with a vertex
/// that only its closest point stands for.
fn piece_feature(
    piece: &ConvexPolyhedron,
    feature: PackedFeatureId,
    point: &Point3<f64>,
) -> PackedFeatureId {
    if !feature.is_unknown() {
        return feature;
    }
    let size = piece.local_aabb().extents().norm();
    match piece.points().iter().position(|v| (v - point).norm() <= 1e-9 * size) {
        Some(i) => PackedFeatureId::vertex(i as u32),
        None => feature,
    }
}

/// The unit normal of `triangle` on the side of `point` (a link piece's centre); `None` for a
/// degenerate triangle.
fn facing(triangle: &Triangle, point: &Point3<f64>) -> Option<Unit<Vector3<f64>>> {
    let normal = triangle.normal()?;
    Some(if normal.dot(&(point - triangle.a)) < 0.0 { -normal } else { normal })
}

/// A piece that touches a triangle (separation within [`TOUCH_DEPTH`]) is measured this far
/// (m) off the triangle's plane, where the closest points, and so the normal, are well defined;
/// the separations are then taken back by as much. The points can move by up to this (a
/// triangle perpendicular to the face it touches is lifted sideways), below the 2-D hull's
/// tolerance on a patch of a millimetre or more.
const TOUCH_LIFT: f64 = 1e-8;

/// parry's convex–convex contact manifold of a piece (at `piece_pose`, object frame) against
/// one triangle of the object's mesh, within `prediction`; empty if parry fails.
fn triangle_manifold(
    object: &Object,
    triangle_id: u32,
    shape: &ConvexPolyhedron,
    piece_pose: &Isometry3<f64>,
    prediction: f64,
) -> ContactManifold<(), ()> {
    let mesh = &object.mesh;
    // The pose exactly as parry's trimesh dispatch derives it from the object's pose in the
    // piece frame: the piece in the mesh frame, and back.
    let pos12 = piece_pose.inverse().inverse().inverse();
    let constraints = mesh.triangle_normal_constraints(triangle_id);
    let mut manifold = ContactManifold::<(), ()>::with_data(0, triangle_id, ());
    let result = DefaultQueryDispatcher.contact_manifold_convex_convex(
        &pos12,
        shape,
        &mesh.triangle(triangle_id),
        None,
        constraints.as_ref().map(|c| c as &dyn NormalConstraints),
        prediction,
        &mut manifold,
    );
    if result.is_err() {
        manifold.points.clear();
    }
    manifold
}

/// The contact patches of a link: its manifolds grouped by normal ([`group_by_normal`]), each
/// group split into its parts that touch ([`touching_parts`]), with each part's normal and points.
fn patches(
    manifolds: Vec<Manifold>,
    options: &AnalyseOptions,
) -> Vec<(Vector3<f64>, Vec<SeparatedPoint>)> {
    group_by_normal(manifolds)
        .into_iter()
        .flat_map(|group| touching_parts(group, options.merge_distance))
        .map(|part| patch_normal_and_points(part, options))
        .collect()
}

/// Groups the manifolds whose normals agree (cos > [`SAME_NORMAL_COS`] with the group's closest
/// manifold; manifolds are taken closest first, so the grouping does not depend on the mesh's
/// triangle order). Each group keeps that order.
fn group_by_normal(mut manifolds: Vec<Manifold>) -> Vec<Vec<Manifold>> {
    manifolds.sort_by(|a, b| a.closest().total_cmp(&b.closest()));
    group_by_first(manifolds, |first, m| first.normal.dot(&m.normal) > SAME_NORMAL_COS)
}

/// `items` in groups, in order: each joins the first group whose first item it `matches`, or
/// starts a new one.
fn group_by_first<T>(
    items: impl IntoIterator<Item = T>,
    matches: impl Fn(&T, &T) -> bool,
) -> Vec<Vec<T>> {
    let mut groups: Vec<Vec<T>> = Vec::new();
    for item in items {
        match groups.iter_mut().find(|g| matches(&g[0], &item)) {
            Some(group) => group.push(item),
            None => groups.push(vec![item]),
        }
    }
    groups
}

/// Splits a group of manifolds into the parts that touch. The manifolds of one piece are one
/// part (a convex piece meets a plane in one convex region). Two parts join when their regions,
/// reduced to the corners of their points' 2-D hull, come within `merge` of each other across the
/// group's normal and along it: neighbouring facets touching across their shared edge, and
/// overlapping pieces of one link, are one patch. Parts keep the group's order (closest manifold
/// first), each part where its first manifold was. Linear in the manifolds; the regions are
/// compared piece by piece, by their few corners.
fn touching_parts(group: Vec<Manifold>, merge: f64) -> Vec<Vec<Manifold>> {
    // One part per piece, in the order of each piece's first manifold.
    let parts = group_by_first(group, |first, m| first.piece == m.piece);
    if parts.len() < 2 {
        return parts;
    }
    let normal = parts[0][0].normal;
    let regions: Vec<Region> = parts.iter().map(|part| Region::of(part, &normal)).collect();
    // Union–find over the parts.
    let mut root: Vec<usize> = (0..parts.len()).collect();
    fn find(root: &mut [usize], mut i: usize) -> usize {
        while root[i] != i {
            root[i] = root[root[i]];
            i = root[i];
        }
        i
    }
    for i in 1..parts.len() {
        for j in 0..i {
            let (a, b) = (find(&mut root, i), find(&mut root, j));
            if a != b && regions[i].within(&regions[j], merge) {
                root[a.max(b)] = a.min(b);
            }
        }
    }
    let roots: Vec<usize> = (0..parts.len()).map(|i| find(&mut root, i)).collect();
    let joined = group_by_first(roots.into_iter().zip(parts), |first, part| first.0 == part.0);
    joined
        .into_iter()
        .map(|same_root| same_root.into_iter().flat_map(|(_, part)| part).collect())
        .collect()
}

/// A piece's contact region in a same-normal group: its corners in the plane across the normal
/// (counter-clockwise; one or two for a point or a line) and its span along the normal.
struct Region {
    corners: Vec<(f64, f64)>,
    heights: (f64, f64),
}

impl Region {
    /// The region of a part's manifolds, across and along `normal`.
    fn of(part: &[Manifold], normal: &Vector3<f64>) -> Region {
        let points: Vec<Point3<f64>> =
            part.iter().flat_map(|m| m.points.iter().map(|(p, _)| *p)).collect();
        let along = |p: &Point3<f64>| p.coords.dot(normal);
        let heights = points.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(along(p)), hi.max(along(p)))
        });
        // The hull of all the points, corners unmerged: merged corners can stand up to the
        // merge distance back from the region's edge, so two pieces sharing an edge came out
        // apart.
        let (t1, t2) = plane_axes(normal);
        let corners = plane_hull(&points, normal)
            .iter()
            .map(|p| (p.coords.dot(&t1), p.coords.dot(&t2)))
            .collect();
        Region { corners, heights }
    }

    /// Whether the two regions come within `merge` of each other, along the normal and across.
    fn within(&self, other: &Region, merge: f64) -> bool {
        let ((a0, a1), (b0, b1)) = (self.heights, other.heights);
        a0 <= b1 + merge
            && b0 <= a1 + merge
            && polygon_distance(&self.corners, &other.corners) < merge
    }
}

/// The distance between two convex polygons (counter-clockwise corners; one corner is a point,
/// two a segment): 0 where they overlap, else the least distance between their edges.
fn polygon_distance(a: &[(f64, f64)], b: &[(f64, f64)]) -> f64 {
    let cross = |o: (f64, f64), p: (f64, f64), q: (f64, f64)| {
        (p.0 - o.0) * (q.1 - o.1) - (p.1 - o.1) * (q.0 - o.0)
    };
    let inside = |poly: &[(f64, f64)], p: (f64, f64)| {
        poly.len() >= 3
            && (0..poly.len()).all(|k| cross(poly[k], poly[(k + 1) % poly.len()], p) >= 0.0)
    };
    if a.iter().any(|p| inside(b, *p)) || b.iter().any(|p| inside(a, *p)) {
        return 0.0;
    }
    // The edges, a point or a segment standing for itself.
    let edges = |poly: &[(f64, f64)]| -> Vec<((f64, f64), (f64, f64))> {
        match poly.len() {
            0 => Vec::new(),
            1 => vec![(poly[0], poly[0])],
            2 => vec![(poly[0], poly[1])],
            n => (0..n).map(|k| (poly[k], poly[(k + 1) % n])).collect(),
        }
    };
    let point_segment = |p: (f64, f64), (s, e): ((f64, f64), (f64, f64))| {
        let (dx, dy) = (e.0 - s.0, e.1 - s.1);
        let length2 = dx * dx + dy * dy;
        let t = if length2 > 0.0 {
            (((p.0 - s.0) * dx + (p.1 - s.1) * dy) / length2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        (p.0 - s.0 - t * dx).hypot(p.1 - s.1 - t * dy)
    };
    let mut least = f64::INFINITY;
    for (p, q) in edges(a) {
        for (r, t) in edges(b) {
            let crosses =
                cross(p, q, r) * cross(p, q, t) < 0.0 && cross(r, t, p) * cross(r, t, q) < 0.0;
            if crosses {
                return 0.0;
            }
            let d = point_segment(p, (r, t))
                .min(point_segment(q, (r, t)))
                .min(point_segment(r, (p, q)))
                .min(point_segment(t, (p, q)));
            least = least.min(d);
        }
    }
    least
}

/// A patch's normal and points from its manifolds (closest first).
///
/// The normal is the mean of the manifolds' normals, one weight per manifold (not per point:
/// parry repeats a manifold's closest point a number of times that changes with rounding). A
/// manifold whose closest point is within the contact threshold weighs 1; one between the
/// threshold and the prediction weighs less the farther it is, down to 0 at the prediction, so a
/// manifold that enters there (a neighbouring facet of a curved object) turns the normal
/// continuously as the hand moves.
fn patch_normal_and_points(
    part: Vec<Manifold>,
    options: &AnalyseOptions,
) -> (Vector3<f64>, Vec<SeparatedPoint>) {
    let ramp = (options.prediction - options.threshold).max(f64::MIN_POSITIVE);
    let first = part[0].normal;
    let mut sum = Vector3::zeros();
    let mut points = Vec::new();
    for m in part {
        let weight = ((options.prediction - m.closest()) / ramp).clamp(0.0, 1.0);
        sum += m.normal * weight;
        points.extend(m.points);
    }
    // All at the prediction exactly: the closest manifold's normal.
    (sum.try_normalize(0.0).unwrap_or(first), points)
}

/// The corners of the points' convex hull in the plane perpendicular to `normal`, without
/// corners closer than `merge` to a kept one (closest to the link first, so each cluster keeps
/// the corner that touches most), counter-clockwise. A patch that keeps one corner is a point:
/// the point closest to the link. One that keeps two is a line: its ends, closest first.
///
/// The hull comes first: merging the points first could let a point near a corner stand for it
/// (on a finely meshed face, a pad's corner 0.67 mm from a mesh vertex), which cut the corner
/// off the patch and made it depend on the mesh's triangles.
fn patch_corners(
    mut points: Vec<SeparatedPoint>,
    normal: &Vector3<f64>,
    merge: f64,
) -> Vec<Point3<f64>> {
    points.sort_by(|a, b| a.1.total_cmp(&b.1));
    let positions: Vec<Point3<f64>> = points.into_iter().map(|(p, _)| p).collect();
    let hull = plane_hull_indices(&positions, normal);
    // In index order, which is closest to the link first.
    let mut by_separation = hull.clone();
    by_separation.sort_unstable();
    let mut kept: Vec<usize> = Vec::new();
    for i in by_separation {
        if kept.iter().all(|&k| (positions[i] - positions[k]).norm() >= merge) {
            kept.push(i);
        }
    }
    // A corner stands for its copies (the points adjacent triangles give for it, nanometres
    // apart): the first of them, the closest to the link.
    let same = SAME_POINT.min(merge / 2.0);
    let first_copy = |i: usize| {
        positions[(0..i).find(|&j| (positions[j] - positions[i]).norm() <= same).unwrap_or(i)]
    };
    match kept.len() {
        0 => Vec::new(),
        1 => vec![positions[0]],
        2 => kept.into_iter().map(first_copy).collect(),
        _ => hull.into_iter().filter(|i| kept.contains(i)).map(first_copy).collect(),
    }
}

/// Points of a patch closer than this (m) are copies of one point.
const SAME_POINT: f64 = 1e-6;

/// The axes of the plane across `normal` in which patches are reduced: the friction pyramid's
/// default tangent and `normal` × it.
fn plane_axes(normal: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let t1 = crate::quality::wrench::default_tangent(normal);
    (t1, normal.cross(&t1))
}

/// The corners of the 2-D convex hull ([`hull_2d`]) of `points` in the plane across `normal`,
/// counter-clockwise; all of them when there are at most two.
fn plane_hull(points: &[Point3<f64>], normal: &Vector3<f64>) -> Vec<Point3<f64>> {
    plane_hull_indices(points, normal).into_iter().map(|i| points[i]).collect()
}

/// [`plane_hull`]'s corners as indices into `points`.
fn plane_hull_indices(points: &[Point3<f64>], normal: &Vector3<f64>) -> Vec<usize> {
    if points.len() <= 2 {
        return (0..points.len()).collect();
    }
    let (t1, t2) = plane_axes(normal);
    let origin = points[0];
    let planar: Vec<(f64, f64)> =
        points.iter().map(|p| ((p - origin).dot(&t1), (p - origin).dot(&t2))).collect();
    hull_2d(&planar)
}

/// Indices of the convex hull corners of 2-D points (Andrew's monotone chain), counter-clockwise.
/// Collinear points give the two extremes.
///
/// The chain pops only strict right turns and non-turns in floating point, so rounding in the
/// sort order (points on an edge parallel to an axis differ in x by 1e-17) cannot drop a corner;
/// corners within 1e-6 of the points' extent from the line through their neighbours, and between
/// them, are removed afterwards.
fn hull_2d(points: &[(f64, f64)]) -> Vec<usize> {
    // Sorted by x, then y, with −0.0 equal to 0.0 (`+ 0.0` turns −0.0 into 0.0): `total_cmp`
    // alone puts −0.0 first, and points at x = −0.0 and 0.0 out of their y order gave a hull
    // through interior points (a patch lost a corner when the scene was only translated).
    let key = |i: usize| (points[i].0 + 0.0, points[i].1 + 0.0);
    let mut order: Vec<usize> = (0..points.len()).collect();
    order.sort_by(|&a, &b| {
        let (ka, kb) = (key(a), key(b));
        ka.0.total_cmp(&kb.0).then(ka.1.total_cmp(&kb.1))
    });
    let sub = |a: usize, b: usize| (points[b].0 - points[a].0, points[b].1 - points[a].1);
    let cross = |o: usize, a: usize, b: usize| {
        let (a, b) = (sub(o, a), sub(o, b));
        a.0 * b.1 - a.1 * b.0
    };
    let mut hull: Vec<usize> = Vec::new();
    for pass in 0..2 {
        let start = hull.len();
        let sequence: Vec<usize> =
            if pass == 0 { order.clone() } else { order.iter().rev().copied().collect() };
        for i in sequence {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], i) <= 0.0
            {
                hull.pop();
            }
            hull.push(i);
        }
        hull.pop();
    }
    let scale =
        points.iter().map(|p| p.0.abs().max(p.1.abs())).fold(0.0, f64::max).max(f64::MIN_POSITIVE);
    let tolerance = 1e-6 * scale;
    // Drop corners that lie on the segment between their neighbours, within the tolerance,
    // until a whole pass drops none.
    let mut dropped = true;
    while dropped && hull.len() > 2 {
        dropped = false;
        let mut k = 0;
        while hull.len() > 2 && k < hull.len() {
            let n = hull.len();
            let (a, b, c) = (hull[(k + n - 1) % n], hull[k], hull[(k + 1) % n]);
            let (ab, bc, ac) = (sub(a, b), sub(b, c), sub(a, c));
            let length = (ac.0 * ac.0 + ac.1 * ac.1).sqrt();
            let between = ab.0 * bc.0 + ab.1 * bc.1 > 0.0;
            if between && cross(a, b, c).abs() <= tolerance * length {
                hull.remove(k);
                dropped = true;
            } else {
                k += 1;
            }
        }
    }
    hull
}

/// The contact set of `analysis` for the quality measures: every patch corner as a point contact,
/// the object's centre of mass as torque origin and ρ as torque radius.
pub fn contact_set(analysis: &Analysis, object: &Object, cone_edges: Option<usize>) -> ContactSet {
    ContactSet {
        cone_edges: cone_edges.unwrap_or(DEFAULT_CONE_EDGES),
        torque_origin: object.center_of_mass,
        torque_radius: object.max_radius,
        contacts: analysis
            .contacts
            .iter()
            .flat_map(|c| {
                c.points.iter().map(|p| PointContact {
                    position: *p,
                    normal: c.normal,
                    mu: c.mu,
                    tangent: None,
                })
            })
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A manifold of `piece` with points at these x (m), on the plane z = 0.
    fn manifold_at(piece: usize, xs: &[f64]) -> Manifold {
        let points = xs.iter().map(|x| (Point3::new(*x, 0.0, 0.0), 0.0)).collect();
        Manifold { piece, normal: Vector3::z(), points }
    }

    /// A manifold of `piece`: the square of side `side` (m) with its lower corner at (x, y), at
    /// height z, on planes across z.
    fn square(piece: usize, x: f64, y: f64, z: f64, side: f64) -> Manifold {
        let corners = [(0.0, 0.0), (side, 0.0), (side, side), (0.0, side)];
        let points = corners.iter().map(|(dx, dy)| (Point3::new(x + dx, y + dy, z), 0.0)).collect();
        Manifold { piece, normal: Vector3::z(), points }
    }

    /// The pieces of each part [`touching_parts`] makes of these manifolds.
    fn parts_of(group: Vec<Manifold>) -> Vec<Vec<usize>> {
        let parts = touching_parts(group, DEFAULT_MERGE_DISTANCE);
        parts.iter().map(|part| part.iter().map(|m| m.piece).collect()).collect()
    }

    #[test]
    fn parts_join_within_a_piece_and_where_pieces_touch() {
        // One piece's manifolds are one part however far apart; two pieces' join when a point of
        // one is within the merge distance of the other's (neighbouring facets across an edge).
        let far_within_one_piece = vec![manifold_at(0, &[0.0, 0.01]), manifold_at(0, &[0.5])];
        assert_eq!(parts_of(far_within_one_piece), vec![vec![0, 0]]);
        let neighbours = vec![manifold_at(0, &[0.0, 0.01]), manifold_at(1, &[0.0105, 0.03])];
        assert_eq!(parts_of(neighbours), vec![vec![0, 1]]);
        let apart = vec![manifold_at(0, &[0.0, 0.01]), manifold_at(1, &[0.012, 0.03])];
        assert_eq!(parts_of(apart), vec![vec![0], vec![1]]);
        // A chain: piece 2 touches 0 and 1, which do not touch each other; piece 3 stands apart.
        let chain = vec![
            manifold_at(0, &[0.0]),
            manifold_at(3, &[0.2]),
            manifold_at(1, &[0.1]),
            manifold_at(2, &[0.0005, 0.05, 0.0995]),
        ];
        assert_eq!(parts_of(chain), vec![vec![0, 1, 2], vec![3]]);
        // Overlapping pieces of one link (two 60 mm boxes of a palm, 30 mm apart): one patch,
        // though no corner of one is near a corner of the other (they were two); crossing
        // squares, whose corners all lie outside each other, too.
        let overlapping = vec![square(0, 0.0, 0.0, 0.0, 0.06), square(1, 0.03, 0.03, 0.0, 0.06)];
        assert_eq!(parts_of(overlapping), vec![vec![0, 1]]);
        let mut wide = manifold_at(1, &[-0.01, 0.07]);
        wide.points.iter_mut().for_each(|(p, _)| p.y = 0.03);
        let crossing = vec![square(0, 0.0, 0.0, 0.0, 0.06), wide];
        assert_eq!(parts_of(crossing), vec![vec![0, 1]]);
        // Two line pieces sharing the point x = 10 mm, their other points 0.7 mm from it: the
        // merge to 1 mm had dropped the shared point from both, leaving them 1.4 mm apart
        // (found by a review's property test).
        let mut left = manifold_at(0, &[0.0, 0.0093, 0.0100]);
        let mut right = manifold_at(1, &[0.0100, 0.0107, 0.0200]);
        left.points[2].1 = 1e-5;
        right.points[0].1 = 1e-5;
        assert_eq!(parts_of(vec![left, right]), vec![vec![0, 1]]);
        // Overlapping across the normal but 5 mm apart along it (a step of the object): apart.
        let stepped = vec![square(0, 0.0, 0.0, 0.0, 0.06), square(1, 0.03, 0.03, 0.005, 0.06)];
        assert_eq!(parts_of(stepped), vec![vec![0], vec![1]]);
    }

    #[test]
    fn hull_2d_keeps_corners_and_drops_interior_and_collinear_points() {
        let square = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0), (0.5, 0.5), (0.5, 0.0)];
        let mut hull = hull_2d(&square);
        hull.sort();
        assert_eq!(hull, vec![0, 1, 2, 3]);
        let line = [(0.0, 0.0), (2.0, 0.0), (1.0, 0.0)];
        let mut ends = hull_2d(&line);
        ends.sort();
        assert_eq!(ends, vec![0, 1]);
    }

    #[test]
    fn hull_2d_keeps_corners_when_rounding_reorders_points_on_an_edge() {
        // The gripper pad's patch (m): the edge x = 0 carries a point whose x is 1e-17 below
        // the corners', so it sorts first; a tolerant chain then dropped the corner (0, 0).
        let points = [(-1e-17, 0.030), (0.0, 0.0), (0.0, 0.055), (0.020, 0.0), (0.020, 0.055)];
        let mut hull = hull_2d(&points);
        hull.sort();
        assert_eq!(hull, vec![1, 2, 3, 4]);
    }

    #[test]
    fn hull_2d_treats_negative_zero_as_zero() {
        // The gripper pad's patch on a box moved 500 mm along y (planar mm): the edge x = 0
        // holds points at x = 0.0 and at x = −0.0, which sorted apart from their y order and
        // made a hull through interior points, without the corner (0, 55).
        let points = [
            (0.0, 0.0),
            (-20.0, 0.0),
            (-10.0, 0.0),
            (-0.0, 25.0),
            (-14.58, 34.375),
            (-10.0, 53.125),
            (-0.0, 55.0),
            (-20.0, 55.0),
            (-12.0, 55.0),
        ];
        let mut hull = hull_2d(&points);
        hull.sort();
        assert_eq!(hull, vec![0, 1, 6, 7]);
    }

    proptest::proptest! {
        /// Every point lies in the hull (within the tolerance) and the hull's corners turn left.
        #[test]
        fn hull_2d_contains_every_point_and_turns_left(
            points in proptest::collection::vec((-1.0..1.0f64, -1.0..1.0f64), 3..12),
        ) {
            let hull = hull_2d(&points);
            let n = hull.len();
            let cross = |o: (f64, f64), a: (f64, f64), b: (f64, f64)| {
                (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
            };
            for k in 0..n {
                let (a, b) = (points[hull[k]], points[hull[(k + 1) % n]]);
                if n >= 3 {
                    let c = points[hull[(k + 2) % n]];
                    proptest::prop_assert!(cross(a, b, c) > 0.0, "no left turn at {b:?}: {hull:?}");
                }
                for p in &points {
                    proptest::prop_assert!(cross(a, b, *p) >= -1e-6, "{p:?} outside {hull:?}");
                }
            }
        }

        /// Points inside a square and on its edges (shifted by rounding-sized amounts, in any
        /// order) give exactly the square's four corners.
        #[test]
        fn hull_2d_of_a_square_is_its_corners(
            inside in proptest::collection::vec((0.01..0.99f64, 0.01..0.99f64), 0..6),
            on_edges in proptest::collection::vec((0usize..4, 0.0..1.0f64, -1e-15..1e-15f64), 0..8),
            rotation in 0usize..20,
        ) {
            let square = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)];
            let mut points: Vec<(f64, f64)> = square.to_vec();
            points.extend(inside);
            for &(edge, t, noise) in &on_edges {
                let (a, b) = (square[edge], square[(edge + 1) % 4]);
                points.push((a.0 + t * (b.0 - a.0) + noise, a.1 + t * (b.1 - a.1) - noise));
            }
            let shift = rotation % points.len();
            points.rotate_left(shift);
            let mut corners: Vec<(f64, f64)> = hull_2d(&points).iter().map(|&i| points[i]).collect();
            corners.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
            let mut expected = square.to_vec();
            expected.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
            proptest::prop_assert_eq!(corners, expected);
        }
    }
}
