//! Which feature of the object a feature of its mesh is part of.
//!
//! A flat face split into several triangles has edges and vertices inside it that are no
//! features of the object, and a straight edge of the object can be split by vertices in its
//! middle. parry does not know this: it measures a link against each triangle on its own, and
//! where a link passes over an inner vertex or edge it reports points that the face in one
//! triangle would not have, with normals from the closest points between the link and that
//! vertex or edge. For example, a gripper pad turned 0.5° in the plane of a box's face, on the
//! box meshed in 60 × 60 quads per face, gave point contacts 2° to 8° off the face's normal,
//! where the pad's edge passed within the contact band of the mesh's inner vertices; tilted
//! instead, the pad's mesh points inside its contact band made a plane where the box in 12
//! triangles gives a line. [`SurfaceFeatures`] tells the contact analysis which feature of the
//! object a contact touches, so that it can treat the contact as the coarse mesh's would be.
//!
//! Coplanar means within [`FLAT_ANGLE`] of a neighbour, which is not transitive: a curved
//! surface whose facets meet at less than that (a cylinder of radius 33 mm in more than 62 832
//! sides, facets 3.3 µm wide) would be taken for one flat face, and the contacts of a link's
//! face on it dropped as cuts of that face. Meshes whose flat faces do not share their vertices
//! (T-junctions) keep their mesh's features.
//!
//! Neighbours are found through the mesh's BVH, and each vertex and edge is classified once per
//! analysis, in time linear in the triangles around it. The mesh's vertices are welded when it
//! is read, so triangles that share a point share its index.

use nalgebra::{Point3, Unit, Vector3};
use parry3d_f64::bounding_volume::{Aabb, BoundingVolume};
use parry3d_f64::shape::{FeatureId, PackedFeatureId, TriMesh, Triangle};
use std::collections::HashMap;

/// Triangles whose normals lie within this angle (rad) of each other are coplanar: 1e-4 rad,
/// above the rounding of single-precision mesh files (about 6e-6 rad on a millimetre triangle of
/// a 10 cm object, 6e-5 on a tenth of a millimetre) and far below the angle between the facets
/// of any curved mesh a hand is measured against (see the module documentation). Taking one
/// triangle's normal for a feature where the triangles differ by this much moves the normal by
/// at most as much.
pub const FLAT_ANGLE: f64 = 1e-4;

/// The feature of the object a point of a mesh triangle lies on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Surface {
    /// A flat face: the triangle's inside, or an edge or vertex between coplanar triangles.
    Face,
    /// An edge of the object: a mesh edge between two triangles that are not coplanar (or on
    /// the boundary of an open mesh, or shared by three triangles or more), or a vertex in the
    /// middle of a straight crease (its triangles lie in two planes, and two of its edges run
    /// along the crease).
    Edge,
    /// A vertex of the object: where more than two planes meet, on the boundary of an open
    /// mesh, or at an edge shared by three triangles or more.
    Vertex,
}

/// The object features of a mesh's vertices and edges, each found once (an analysis meets a
/// vertex again in each triangle around it: a cap fanned from its centre in 3000 triangles).
pub struct SurfaceFeatures<'a> {
    mesh: &'a TriMesh,
    vertices: HashMap<u32, Surface>,
    edges: HashMap<(u32, u32), Surface>,
}

impl<'a> SurfaceFeatures<'a> {
    /// A classifier of `mesh`'s features, with nothing classified yet.
    pub fn new(mesh: &'a TriMesh) -> Self {
        SurfaceFeatures { mesh, vertices: HashMap::new(), edges: HashMap::new() }
    }

    /// The mesh feature of triangle `triangle` that `point` (on the triangle, object frame)
    /// lies on, and the feature of the object it is part of. `feature` is parry's name for the
    /// triangle's feature (vertex or edge 0, 1, 2 for a, b, c and ab, bc, ca; its face); an
    /// unknown feature (the closest point parry adds to its clipped points) is found from where
    /// the point lies on the triangle. A degenerate triangle's features are all vertices.
    pub fn classify(
        &mut self,
        triangle: u32,
        feature: PackedFeatureId,
        point: &Point3<f64>,
    ) -> (PackedFeatureId, Surface) {
        let mesh = self.mesh;
        let shape = mesh.triangle(triangle);
        if shape.normal().is_none() {
            return (feature, Surface::Vertex);
        }
        let feature = match feature.unpack() {
            FeatureId::Unknown => feature_at(&shape, point),
            _ => feature,
        };
        let corners = mesh.indices()[triangle as usize];
        let surface = match feature.unpack() {
            FeatureId::Edge(i) if i < 3 => {
                let (p, q) = (corners[i as usize], corners[(i as usize + 1) % 3]);
                *self.edges.entry((p.min(q), p.max(q))).or_insert_with(|| edge_surface(mesh, p, q))
            }
            FeatureId::Vertex(i) if i < 3 => {
                let v = corners[i as usize];
                *self.vertices.entry(v).or_insert_with(|| vertex_surface(mesh, v))
            }
            FeatureId::Face(_) => Surface::Face,
            _ => Surface::Vertex,
        };
        (feature, surface)
    }

    /// Whether an edge–edge point that parry reports on edge `edge` of triangle `triangle`, at
    /// `point` on it and `link_point` on the link's edge (object frame), is one parry clamped
    /// to an end of the triangle's edge that is a vertex in the middle of a straight crease:
    /// then the closest points do not differ only across the crease (to a thousandth of their
    /// distance), as those of two edges that cross do.
    pub fn clamped_at_mid_crease(
        &mut self,
        triangle: u32,
        edge: PackedFeatureId,
        point: &Point3<f64>,
        link_point: &Point3<f64>,
    ) -> bool {
        let shape = self.mesh.triangle(triangle);
        let at = feature_at(&shape, point);
        let (FeatureId::Edge(e), FeatureId::Vertex(v)) = (edge.unpack(), at.unpack()) else {
            return false;
        };
        if e >= 3 || (v != e && v != (e + 1) % 3) {
            return false;
        }
        if self.classify(triangle, at, point).1 != Surface::Edge {
            return false;
        }
        let corners = [shape.a, shape.b, shape.c];
        let along = (corners[(e as usize + 1) % 3] - corners[e as usize]).try_normalize(0.0);
        let gap = point - link_point;
        !along.is_some_and(|a| gap.dot(&a).abs() <= 1e-3 * gap.norm())
    }
}

/// Whether two triangles of `mesh` are coplanar (normals within [`FLAT_ANGLE`]); never for a
/// degenerate one.
fn coplanar(mesh: &TriMesh, a: u32, b: u32) -> bool {
    match (mesh.triangle(a).normal(), mesh.triangle(b).normal()) {
        (Some(n), Some(m)) => n.dot(&m) >= FLAT_ANGLE.cos(),
        _ => false,
    }
}

/// What the object's surface is along mesh edge `p`–`q`: a face when exactly two triangles
/// share it and they are coplanar, otherwise an edge (a crease, the boundary of an open mesh,
/// or an edge shared by three triangles or more).
fn edge_surface(mesh: &TriMesh, p: u32, q: u32) -> Surface {
    let sharing: Vec<u32> = triangles_around(mesh, p)
        .into_iter()
        .filter(|&t| mesh.indices()[t as usize].contains(&q))
        .collect();
    match sharing.as_slice() {
        [a, b] if coplanar(mesh, *a, *b) => Surface::Face,
        _ => Surface::Edge,
    }
}

/// What the object's surface is at mesh vertex `vertex`: a face when every triangle around it
/// is coplanar, an edge when they lie in two planes and exactly two of its edges lie between
/// triangles of different planes, otherwise (or on the boundary of an open mesh, or at an edge
/// shared by three triangles or more) a vertex. Linear in the triangles around it.
fn vertex_surface(mesh: &TriMesh, vertex: u32) -> Surface {
    let around = triangles_around(mesh, vertex);
    let min_cos = FLAT_ANGLE.cos();
    // The planes (at most two matter), as the normal of their first triangle.
    let mut planes: Vec<Unit<Vector3<f64>>> = Vec::new();
    // Each edge from the vertex, by its other end: how many triangles share it, the plane of
    // the first, and whether another's plane differs.
    let mut edges: HashMap<u32, (usize, usize, bool)> = HashMap::new();
    for &t in &around {
        let Some(n) = mesh.triangle(t).normal() else { return Surface::Vertex };
        let plane = match planes.iter().position(|p| p.dot(&n) >= min_cos) {
            Some(p) => p,
            None if planes.len() < 2 => {
                planes.push(n);
                planes.len() - 1
            }
            None => return Surface::Vertex,
        };
        for &other in mesh.indices()[t as usize].iter().filter(|&&v| v != vertex) {
            let entry = edges.entry(other).or_insert((0, plane, false));
            entry.0 += 1;
            entry.2 |= entry.1 != plane;
        }
    }
    // Inside the surface: each edge from the vertex is shared by exactly two triangles.
    if edges.values().any(|&(count, _, _)| count != 2) {
        return Surface::Vertex;
    }
    let creases = edges.values().filter(|&&(_, _, crease)| crease).count();
    match (planes.len(), creases) {
        (1, _) => Surface::Face,
        (2, 2) => Surface::Edge,
        _ => Surface::Vertex,
    }
}

/// Points this close to a triangle's edge, as a fraction of its longest edge, lie on it.
const ON_EDGE: f64 = 1e-9;

/// The feature of `triangle` that `point` (on it) lies on: a vertex, an edge (as parry numbers
/// them) or the face.
fn feature_at(triangle: &Triangle, point: &Point3<f64>) -> PackedFeatureId {
    let corners = [triangle.a, triangle.b, triangle.c];
    let longest = (0..3).map(|i| (corners[(i + 1) % 3] - corners[i]).norm()).fold(0.0, f64::max);
    // Whether the point lies on edge i (from corner i to corner i + 1).
    let on_edge = |i: usize| {
        let (s, e) = (corners[i], corners[(i + 1) % 3]);
        let along = e - s;
        let t = ((point - s).dot(&along) / along.norm_squared()).clamp(0.0, 1.0);
        (point - (s + along * t)).norm() <= ON_EDGE * longest
    };
    let on: Vec<usize> = (0..3).filter(|&i| on_edge(i)).collect();
    match on.as_slice() {
        [] => PackedFeatureId::face(0),
        [i] => PackedFeatureId::edge(*i as u32),
        // Two edges meet at the corner after the first of them (edges 2 and 0 at corner 0).
        [0, 1] => PackedFeatureId::vertex(1),
        [1, 2] => PackedFeatureId::vertex(2),
        _ => PackedFeatureId::vertex(0),
    }
}

/// The triangles of `mesh` that use vertex `vertex`, found through the BVH.
fn triangles_around(mesh: &TriMesh, vertex: u32) -> Vec<u32> {
    let point: Point3<f64> = mesh.vertices()[vertex as usize];
    // A box a hair larger than the point, so that rounding in the BVH's boxes cannot miss a
    // triangle that has the point as a corner.
    let hair = f64::EPSILON * (1.0 + point.coords.amax());
    let probe = Aabb::new(point, point).loosened(hair);
    mesh.bvh()
        .intersect_aabb(&probe)
        // The BVH may return padding indices past the last triangle.
        .filter(|&t| t < mesh.num_triangles() as u32)
        .filter(|&t| mesh.indices()[t as usize].contains(&vertex))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use parry3d_f64::shape::TriMeshFlags;

    /// A square in the z = 0 plane split into four triangles around its centre (vertex 4),
    /// with the centre raised by `lift` (a shallow pyramid when not 0).
    fn square(lift: f64) -> TriMesh {
        let v = vec![
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(1.0, 0.0, 0.0),
            Point3::new(1.0, 1.0, 0.0),
            Point3::new(0.0, 1.0, 0.0),
            Point3::new(0.5, 0.5, lift),
        ];
        let t = vec![[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]];
        TriMesh::with_flags(v, t, TriMeshFlags::empty()).expect("square")
    }

    /// The surface at `feature` of triangle 0 of `mesh`, with the point at its first vertex.
    fn surface(mesh: &TriMesh, feature: PackedFeatureId) -> Surface {
        SurfaceFeatures::new(mesh).classify(0, feature, &mesh.vertices()[0]).1
    }

    #[test]
    fn inner_features_of_a_flat_face_are_the_face_and_its_boundary_is_not() {
        let mesh = square(0.0);
        // Triangle 0 is (0, 1, 4): vertex 2 is the centre, edges 1 and 2 lead to it.
        assert_eq!(surface(&mesh, PackedFeatureId::vertex(2)), Surface::Face);
        assert_eq!(surface(&mesh, PackedFeatureId::edge(1)), Surface::Face);
        assert_eq!(surface(&mesh, PackedFeatureId::edge(2)), Surface::Face);
        assert_eq!(surface(&mesh, PackedFeatureId::face(0)), Surface::Face);
        // The outer edge and corners lie on the boundary of the open sheet.
        assert_eq!(surface(&mesh, PackedFeatureId::edge(0)), Surface::Edge);
        assert_eq!(surface(&mesh, PackedFeatureId::vertex(0)), Surface::Vertex);
        assert_eq!(surface(&mesh, PackedFeatureId::vertex(1)), Surface::Vertex);
    }

    #[test]
    fn a_crease_above_the_flat_angle_is_not_flat_and_one_below_is() {
        // The centre raised by h tilts each triangle by atan(2h), and two opposite ones by twice
        // that: 2e-4 to 4e-4 rad apart is a crease, 2e-5 to 4e-5 is not. Four planes meet at
        // the raised centre.
        let creased = square(1e-4);
        assert_eq!(surface(&creased, PackedFeatureId::vertex(2)), Surface::Vertex);
        assert_eq!(surface(&creased, PackedFeatureId::edge(1)), Surface::Edge);
        let nearly = square(1e-5);
        assert_eq!(surface(&nearly, PackedFeatureId::vertex(2)), Surface::Face);
        assert_eq!(surface(&nearly, PackedFeatureId::edge(1)), Surface::Face);
    }

    #[test]
    fn a_vertex_in_the_middle_of_a_straight_crease_is_an_edge() {
        // A roof: the planes x = z and z = 1 − x meet along the ridge x = 0.5, split at its
        // middle vertex 2. Every edge from vertex 2 is shared by two triangles.
        let v = vec![
            Point3::new(0.5, -1.0, 0.5), // 0: ridge start
            Point3::new(0.5, 1.0, 0.5),  // 1: ridge end
            Point3::new(0.5, 0.0, 0.5),  // 2: ridge middle
            Point3::new(0.0, -1.0, 0.0), // 3, 4: the left eave
            Point3::new(0.0, 1.0, 0.0),
            Point3::new(1.0, -1.0, 0.0), // 5, 6: the right eave
            Point3::new(1.0, 1.0, 0.0),
        ];
        let t = vec![[3, 2, 0], [3, 4, 2], [4, 1, 2], [0, 2, 5], [2, 6, 5], [2, 1, 6]];
        let mesh = TriMesh::with_flags(v, t, TriMeshFlags::empty()).expect("roof");
        assert_eq!(vertex_surface(&mesh, 2), Surface::Edge);
        // The ridge's edges are the object's edge; the eave's corners lie on the boundary.
        assert_eq!(surface(&mesh, PackedFeatureId::edge(1)), Surface::Edge);
        assert_eq!(vertex_surface(&mesh, 3), Surface::Vertex);
        // A third plane through the middle vertex makes it a vertex of the object.
        let mut v3 = mesh.vertices().to_vec();
        v3[4].z = 0.1;
        let bent = TriMesh::with_flags(v3, mesh.indices().to_vec(), TriMeshFlags::empty()).unwrap();
        assert_eq!(vertex_surface(&bent, 2), Surface::Vertex);
    }

    #[test]
    fn an_unknown_feature_is_found_from_where_the_point_lies() {
        let t = Triangle::new(
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(1.0, 0.0, 0.0),
            Point3::new(0.0, 1.0, 0.0),
        );
        let at = |x: f64, y: f64| feature_at(&t, &Point3::new(x, y, 0.0)).unpack();
        assert_eq!(at(0.25, 0.25), FeatureId::Face(0));
        assert_eq!(at(0.5, 0.0), FeatureId::Edge(0));
        assert_eq!(at(0.5, 0.5), FeatureId::Edge(1));
        assert_eq!(at(0.0, 0.5), FeatureId::Edge(2));
        assert_eq!(at(0.0, 0.0), FeatureId::Vertex(0));
        assert_eq!(at(1.0, 0.0), FeatureId::Vertex(1));
        assert_eq!(at(0.0, 1.0), FeatureId::Vertex(2));
    }
}
