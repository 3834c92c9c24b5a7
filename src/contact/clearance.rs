//! Clearance queries: the separation between a link and the object, counted.
//!
//! Four ways to answer the same query (the exact Euclidean distance between a convex piece and
//! the object's surface, 0 when they overlap), picked per object by [`Method::auto`]:
//! - [`Method::Mesh`]: parry's `query::distance` against the triangle mesh. Its BVH traversal
//!   bounds each node by the distance to the piece's axis-aligned box in the mesh frame, loose
//!   for a rotated link;
//! - [`Method::Convex`]: the object is convex ([`ObjectHull::convex`]): convex–convex GJK against
//!   its hull, plus the depth below the hull's faces for a piece wholly inside (the distance to
//!   the surface, as the mesh gives);
//! - [`Method::Hull`]: a non-convex closed object with a small hull ([`Object::hull`]): away
//!   from the mesh, the GJK closest point on the hull; when it lies on a hull face that the
//!   mesh covers ([`ObjectHull::on_surface`]) the hull distance is the mesh distance (the mesh's solid
//!   lies in the hull and touches it there); otherwise (overlap, or the closest point on a face
//!   bridging a concavity), and near the mesh, the queries of [`Method::Bvh`];
//! - [`Method::Bvh`]: the mesh's BVH traversed depth first, closer child first, with a tight
//!   lower bound per node (the larger of the separations along the world axes, along the
//!   piece's own axes, and from the piece's bounding sphere), then a cheap per-triangle bound
//!   (the piece's axes, the triangle's normal) before each triangle–piece GJK
//!   ([`mesh_distance`]): the default for meshes, faster than [`Method::Mesh`] from 44
//!   triangles up and by 70× at 100k (docs/readme-bench-clearance.md).
//!
//! **Memory of nearby triangles** ([`Method::Hull`], [`Method::Bvh`]). A contact search queries
//! each link piece many times in nearly the same pose. A piece whose last answer was within
//! [`NEAR_RANGE`] of its size from the mesh gets a traversal that also keeps every triangle within
//! a window of the answer ([`NEAR_WINDOW`] of its size), with a lower bound on the distance to
//! all the others (the floor). The next query of the piece measures how far it has moved (the
//! largest displacement of a vertex: the displacement of a point is convex in the point, so no
//! point of the piece moved farther), and every triangle's distance is at least its kept value
//! less that motion. So only the kept triangles that may be nearer than the best so far are
//! measured, and the answer stands when it is below the floor less the motion; otherwise a
//! traversal renews the memory. A kept triangle is measured in closed form when the piece's
//! nearest vertex lies over the triangle's face (its height over the plane), else by GJK from the
//! simplex the same triangle and piece ended with last time, its points moved with the piece
//! (they are points of the new Minkowski difference, so GJK's answer is unchanged in accuracy).
//! The memory lives in a [`Memory`] that warm contact searches carry between calls.

use std::sync::atomic::{AtomicU8, Ordering};

use crate::model::object::ObjectHull;
use crate::model::{Link, Object};
use nalgebra::{Isometry3, Point3, Vector3};
use parry3d_f64::partitioning::BvhNode;
use parry3d_f64::query::details::closest_points_support_map_support_map_with_params;
use parry3d_f64::query::gjk::{self, CSOPoint, GJKResult, VoronoiSimplex};
use parry3d_f64::query::{self, ClosestPoints};
use parry3d_f64::shape::{ConvexPolyhedron, Shape, TriMesh};

/// Convex objects whose hull has at most this many vertices use [`Method::Convex`] (GJK's
/// support function scans every vertex).
pub const MAX_CONVEX_VERTICES: usize = 1000;

/// How a [`Clearance`] answers its queries (all give the same distances).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// parry's `query::distance` against the triangle mesh.
    Mesh,
    /// Convex–convex GJK against the hull of a convex object ([`ObjectHull::convex`]).
    Convex,
    /// GJK against the hull of a non-convex object where it certifies the mesh distance, else
    /// [`Method::Bvh`].
    Hull,
    /// Closest-first BVH traversal with tight node bounds ([`mesh_distance`]).
    Bvh,
}

/// 0: no override; otherwise 1 + the index of the forced method.
static FORCED: AtomicU8 = AtomicU8::new(0);

impl Method {
    /// The fastest method for `object`: [`Method::Convex`] for a convex object with a small
    /// hull, [`Method::Hull`] for a non-convex one with a small hull, else [`Method::Bvh`]
    /// (faster than [`Method::Mesh`] at every size measured, from the 44-triangle phone up;
    /// docs/readme-bench-clearance.md). A method forced with [`Method::force`] wins where the object allows it.
    pub fn auto(object: &Object) -> Method {
        let forced = match FORCED.load(Ordering::Relaxed) {
            1 => Some(Method::Mesh),
            2 => Some(Method::Convex),
            3 => Some(Method::Bvh),
            4 => Some(Method::Hull),
            _ => None,
        };
        let hull = object.hull.as_ref().filter(|h| h.shape.points().len() <= MAX_CONVEX_VERTICES);
        let automatic = match hull {
            Some(h) if h.convex => Method::Convex,
            Some(_) => Method::Hull,
            None => Method::Bvh,
        };
        match forced {
            Some(m) => Method::allowed(m, object),
            None => automatic,
        }
    }

    /// `method`, or [`Method::Mesh`] where the object does not allow it (no hull, or a hull
    /// that is not convex for [`Method::Convex`]).
    fn allowed(method: Method, object: &Object) -> Method {
        match (method, &object.hull) {
            (Method::Convex, Some(h)) if h.convex => Method::Convex,
            (Method::Hull, Some(_)) => Method::Hull,
            (Method::Convex | Method::Hull, _) => Method::Mesh,
            (m, _) => m,
        }
    }

    /// Forces every [`Clearance`] created from now on (process-wide) to use `method` where the
    /// object allows it, or restores the automatic choice with `None`. For benchmarks that
    /// compare the methods through the contact locator.
    pub fn force(method: Option<Method>) {
        let code = match method {
            None => 0,
            Some(Method::Mesh) => 1,
            Some(Method::Convex) => 2,
            Some(Method::Bvh) => 3,
            Some(Method::Hull) => 4,
        };
        FORCED.store(code, Ordering::Relaxed);
    }
}

/// Counts and performs clearance queries.
pub struct Clearance<'a> {
    object: &'a Object,
    method: Method,
    /// Distance queries made so far (one per convex piece queried).
    pub queries: usize,
    /// How many of them the memory of nearby triangles answered (module doc).
    pub remembered: usize,
    /// What the queries of [`Method::Hull`] and [`Method::Bvh`] remember of each piece.
    pub memory: Memory,
}

/// What the clearance queries remember of each piece queried, for one mesh: kept between warm
/// contact searches ([`crate::contact::locate::LocatorState`]).
#[derive(Debug, Clone, Default)]
pub struct Memory {
    /// The mesh the pieces were queried against: the address of its vertex buffer, its vertex
    /// and triangle counts.
    mesh: (usize, usize, usize),
    pieces: Vec<PieceMemory>,
}

/// What the queries remember of one piece.
#[derive(Debug, Clone)]
struct PieceMemory {
    /// The piece's address, and its vertices (a piece at the same address with other vertices
    /// is another piece).
    key: usize,
    points: Vec<Point3<f64>>,
    /// [`Method::Hull`]: how many queries in a row the hull did not certify; such a piece tries
    /// the hull again only every [`HULL_RETRY`]th query.
    misses: u32,
    /// The last answer (a distance, or the cap it was held to).
    last: f64,
    /// The radius of the piece's bounding sphere.
    radius: f64,
    /// The triangles near the piece at its last traversal within [`NEAR_RANGE`].
    near: Option<Near>,
}

impl Memory {
    /// The memory of `piece` in queries against `mesh` (forgetting another mesh's pieces).
    fn of(&mut self, mesh: &TriMesh, piece: &ConvexPolyhedron) -> &mut PieceMemory {
        let vertices = mesh.vertices();
        let mesh_key = (vertices.as_ptr() as usize, vertices.len(), mesh.indices().len());
        if self.mesh != mesh_key {
            self.pieces.clear();
            self.mesh = mesh_key;
        }
        let key = piece as *const ConvexPolyhedron as usize;
        let points = piece.points();
        let slot = match self.pieces.iter().position(|p| p.key == key) {
            Some(i) if self.pieces[i].points == points => i,
            found => {
                let fresh = PieceMemory {
                    key,
                    points: points.to_vec(),
                    misses: 0,
                    last: f64::INFINITY,
                    radius: piece.local_bounding_sphere().radius,
                    near: None,
                };
                match found {
                    Some(i) => self.pieces[i] = fresh,
                    None => self.pieces.push(fresh),
                }
                found.unwrap_or(self.pieces.len() - 1)
            }
        };
        &mut self.pieces[slot]
    }
}

/// A piece whose last answer was within this fraction of its bounding radius of the mesh keeps
/// the triangles near it for its next queries (module doc): near contact, where a contact
/// search's samples are close together.
pub const NEAR_RANGE: f64 = 0.1;

/// A link that overlaps the object's surface by at most this (m) only touches it: rounding in a
/// pose built to put a face exactly on a face.
pub const TOUCH_DEPTH: f64 = 1e-9;

/// A piece the hull failed to certify tries it again every this many queries.
const HULL_RETRY: u32 = 8;

impl<'a> Clearance<'a> {
    /// A counter at zero for `object`, with the method [`Method::auto`] picks.
    pub fn new(object: &'a Object) -> Self {
        Clearance::with_method(object, Method::auto(object))
    }

    /// A counter at zero for `object` using `method` ([`Method::Convex`] and [`Method::Hull`]
    /// fall back to [`Method::Mesh`] for an object that does not allow them).
    pub fn with_method(object: &'a Object, method: Method) -> Self {
        Clearance {
            object,
            method: Method::allowed(method, object),
            queries: 0,
            remembered: 0,
            memory: Memory::default(),
        }
    }

    /// The method in use.
    pub fn method(&self) -> Method {
        self.method
    }

    /// The separation between `link` at world pose `pose` and the object's surface (0 when they
    /// overlap): the smallest over the link's convex pieces.
    pub fn of_link(&mut self, link: &Link, pose: &Isometry3<f64>) -> f64 {
        let mut best = f64::INFINITY;
        for piece in &link.pieces {
            self.queries += 1;
            let piece_pose = pose * piece.local;
            let hull = self.object.hull.as_ref();
            let d = match (self.method, hull) {
                (Method::Convex, Some(h)) => convex_distance(&h.shape, &piece_pose, &piece.shape),
                (Method::Bvh, _) => self.mesh_query(None, &piece_pose, &piece.shape, best),
                (Method::Hull, Some(h)) => {
                    self.mesh_query(Some(h), &piece_pose, &piece.shape, best)
                }
                _ => parry_distance(&self.object.mesh, &piece_pose, &piece.shape),
            };
            best = best.min(d);
        }
        best
    }

    /// `min(distance, max)` for `piece` at `pose` by the mesh: from the triangles it was near
    /// at its last query where they certify the answer; else, near the mesh, by a traversal
    /// that keeps the triangles near it; else from `hull` where it certifies the distance
    /// ([`hull_distance`], [`Method::Hull`]), or by a plain traversal.
    fn mesh_query(
        &mut self,
        hull: Option<&ObjectHull>,
        pose: &Isometry3<f64>,
        piece: &ConvexPolyhedron,
        max: f64,
    ) -> f64 {
        let mesh = &self.object.mesh;
        let memory = self.memory.of(mesh, piece);
        let remembered = memory.near.as_mut().and_then(|n| n.distance(mesh, pose, piece, max));
        let d = match remembered {
            Some(d) => {
                self.remembered += 1;
                d
            }
            None if memory.last <= NEAR_RANGE * memory.radius => {
                let (d, near) = Near::build(mesh, pose, piece, max);
                memory.near = Some(near);
                d
            }
            None => {
                memory.near = None;
                let certified = match hull {
                    Some(h) if memory.misses % HULL_RETRY == 0 => hull_distance(h, pose, piece),
                    _ => None,
                };
                match certified {
                    Some(d) => {
                        memory.misses = 0;
                        d
                    }
                    None => {
                        memory.misses += 1;
                        mesh_distance(mesh, pose, piece, max)
                    }
                }
            }
        };
        memory.last = d;
        d
    }

    /// Whether `link` at `pose`, at separation `separation` (from [`Clearance::of_link`]),
    /// penetrates the object: it lies inside the closed object, or a piece overlaps the surface
    /// by more than [`TOUCH_DEPTH`]. A link that only touches the surface (a palm put exactly on
    /// a face, separation 0) does not penetrate.
    pub fn penetrates(&self, link: &Link, pose: &Isometry3<f64>, separation: f64) -> bool {
        self.link_inside(link, pose)
            || (separation <= 0.0
                && link.pieces.iter().any(|piece| {
                    let contact = query::contact(
                        &(pose * piece.local),
                        &piece.shape,
                        &Isometry3::identity(),
                        &self.object.mesh,
                        0.0,
                    );
                    // No answer from parry counts as an overlap, as the distance 0 says.
                    contact.map_or(true, |c| c.is_some_and(|c| c.dist < -TOUCH_DEPTH))
                }))
    }

    /// Whether `link` at `pose` lies (partly) inside the closed object without touching its surface:
    /// whether a piece's centroid is inside. (The centroid is interior to the piece, so a piece
    /// that only touches the surface from outside has it outside; a vertex could lie on the
    /// surface, where inside and outside are a matter of rounding.)
    pub fn link_inside(&self, link: &Link, pose: &Isometry3<f64>) -> bool {
        if !self.object.closed {
            return false;
        }
        link.pieces.iter().any(|piece| {
            let corners = piece.shape.points();
            let centroid =
                corners.iter().map(|c| c.coords).sum::<Vector3<f64>>() / corners.len() as f64;
            let p = pose * piece.local * Point3::from(centroid);
            match &self.object.hull {
                Some(h) if self.method == Method::Convex => inside_depth(&h.shape, &p) > 0.0,
                _ => parry3d_f64::query::PointQuery::contains_local_point(&self.object.mesh, &p),
            }
        })
    }
}

/// parry's distance between `piece` at `pose` and `mesh` (0 on failure).
fn parry_distance(mesh: &TriMesh, pose: &Isometry3<f64>, piece: &ConvexPolyhedron) -> f64 {
    query::distance(pose, piece as &dyn Shape, &Isometry3::identity(), mesh as &dyn Shape)
        .unwrap_or(0.0)
}

/// The distance between `piece` at `pose` and the mesh whose hull is `hull`, when the hull
/// certifies it: the piece is clear of the hull and the closest point of the hull lies on a
/// face that the mesh covers (in its plane and inside its polygon, within 1e-9 of the hull's
/// size). `None` otherwise.
pub fn hull_distance(
    hull: &ObjectHull,
    pose: &Isometry3<f64>,
    piece: &ConvexPolyhedron,
) -> Option<f64> {
    let ClosestPoints::WithinMargin(on_hull, on_piece) =
        query::closest_points(&Isometry3::identity(), &hull.shape, pose, piece, f64::INFINITY)
            .ok()?
    else {
        return None;
    };
    let d = (on_piece - on_hull).norm();
    if d <= 0.0 {
        return None;
    }
    let shape = &hull.shape;
    let corners = shape.vertices_adj_to_face();
    let aabb = shape.local_aabb();
    let tol = 1e-9 * (aabb.maxs - aabb.mins).norm();
    let certified = shape.faces().iter().zip(&hull.on_surface).any(|(f, &on)| {
        let first = f.first_vertex_or_edge as usize;
        let ring = &corners[first..first + f.num_vertices_or_edges as usize];
        let corner = |k: usize| shape.points()[ring[k % ring.len()] as usize];
        on && f.normal.dot(&(on_hull - corner(0))).abs() <= tol
            && (0..ring.len()).all(|k| {
                let (a, b) = (corner(k), corner(k + 1));
                let edge = b - a;
                f.normal.dot(&edge.cross(&(on_hull - a))) >= -tol * edge.norm()
            })
    });
    certified.then_some(d)
}

/// The smallest depth of `p` below the faces of `hull` (negative outside).
fn inside_depth(hull: &ConvexPolyhedron, p: &Point3<f64>) -> f64 {
    let corners = hull.vertices_adj_to_face();
    hull.faces()
        .iter()
        .map(|f| {
            let on = hull.points()[corners[f.first_vertex_or_edge as usize] as usize];
            f.normal.dot(&(on - p))
        })
        .fold(f64::INFINITY, f64::min)
}

/// The distance between the convex `piece` at `pose` and the surface of the convex `hull`
/// (0 when the piece crosses the surface; the depth below the surface when the piece lies
/// wholly inside, as the distance to the triangle mesh gives).
pub fn convex_distance(
    hull: &ConvexPolyhedron,
    pose: &Isometry3<f64>,
    piece: &ConvexPolyhedron,
) -> f64 {
    let d = query::distance(pose, piece, &Isometry3::identity(), hull).unwrap_or(0.0);
    if d > 0.0 {
        return d;
    }
    // Overlapping the solid: inside by min over faces f of (b_f − max over the piece of n_f·x).
    let corners = hull.vertices_adj_to_face();
    let depth = hull
        .faces()
        .iter()
        .map(|f| {
            let n = f.normal.into_inner();
            let on = hull.points()[corners[f.first_vertex_or_edge as usize] as usize];
            let reach =
                piece.points().iter().map(|p| n.dot(&(pose * p).coords)).fold(f64::MIN, f64::max);
            n.dot(&on.coords) - reach
        })
        .fold(f64::INFINITY, f64::min);
    depth.max(0.0)
}

/// The piece in the mesh frame, for cheap lower bounds on its distance to boxes and triangles.
struct Bounds {
    /// The piece's own axes (orthonormal) in the mesh frame.
    axes: [Vector3<f64>; 3],
    /// The piece's extent along each of its axes.
    lo: [f64; 3],
    hi: [f64; 3],
    /// Its axis-aligned box in the mesh frame.
    mins: Vector3<f64>,
    maxs: Vector3<f64>,
    /// Its bounding sphere (centre of the box above, radius).
    centre: Vector3<f64>,
    radius: f64,
    /// Its vertices in the mesh frame.
    world: Vec<Vector3<f64>>,
}

impl Bounds {
    fn new(pose: &Isometry3<f64>, piece: &ConvexPolyhedron) -> Bounds {
        let r = pose.rotation.to_rotation_matrix();
        let axes: [Vector3<f64>; 3] =
            [r.matrix().column(0).into(), r.matrix().column(1).into(), r.matrix().column(2).into()];
        let t = pose.translation.vector;
        let (mut llo, mut lhi) =
            (Vector3::repeat(f64::INFINITY), Vector3::repeat(f64::NEG_INFINITY));
        let (mut mins, mut maxs) = (llo, lhi);
        let world: Vec<Vector3<f64>> = piece
            .points()
            .iter()
            .map(|p| {
                llo = llo.inf(&p.coords);
                lhi = lhi.sup(&p.coords);
                let w = pose * p;
                mins = mins.inf(&w.coords);
                maxs = maxs.sup(&w.coords);
                w.coords
            })
            .collect();
        let centre = (mins + maxs) / 2.0;
        let radius = world.iter().map(|w| (w - centre).norm()).fold(0.0, f64::max);
        let mut lo = [0.0; 3];
        let mut hi = [0.0; 3];
        for k in 0..3 {
            let shift = axes[k].dot(&t);
            lo[k] = llo[k] + shift;
            hi[k] = lhi[k] + shift;
        }
        Bounds { axes, lo, hi, mins, maxs, centre, radius, world }
    }

    /// A lower bound on the distance from the piece to the box [`mins`, `maxs`]: the largest of
    /// the box–box distance, the separation along the piece's axes (orthonormal, so their gaps
    /// combine in quadrature) and the bounding sphere's distance.
    fn to_box(&self, mins: &Vector3<f64>, maxs: &Vector3<f64>) -> f64 {
        let gap = (mins - self.maxs).sup(&(self.mins - maxs)).sup(&Vector3::zeros());
        let world = gap.norm_squared();
        let centre = (mins + maxs) / 2.0;
        let half = (maxs - mins) / 2.0;
        let mut own = 0.0;
        for k in 0..3 {
            let a = &self.axes[k];
            let c = a.dot(&centre);
            let h = a.x.abs() * half.x + a.y.abs() * half.y + a.z.abs() * half.z;
            let g = (c - h - self.hi[k]).max(self.lo[k] - c - h).max(0.0);
            own += g * g;
        }
        let sphere =
            ((centre - self.centre).abs() - half).sup(&Vector3::zeros()).norm() - self.radius;
        world.max(own).sqrt().max(sphere)
    }

    /// A lower bound on the distance from the piece to the triangle `t`: the larger of its
    /// separation along the piece's axes (the triangle's own extent, tighter than its box) and
    /// along the triangle's normal.
    fn to_triangle(&self, t: &[Point3<f64>; 3]) -> f64 {
        let own = self.along_own_axes(t);
        let Some(n) = unit_normal(t) else { return own };
        let ((lo, _), (hi, _)) = heights_over(t, &n, &self.world);
        own.max(lo).max(-hi)
    }

    /// The separation of the triangle `t` from the piece along the piece's axes.
    fn along_own_axes(&self, t: &[Point3<f64>; 3]) -> f64 {
        let mut own = 0.0;
        for k in 0..3 {
            let a = &self.axes[k];
            let (p, q, r) = (a.dot(&t[0].coords), a.dot(&t[1].coords), a.dot(&t[2].coords));
            let g = (p.min(q).min(r) - self.hi[k]).max(self.lo[k] - p.max(q).max(r)).max(0.0);
            own += g * g;
        }
        own.sqrt()
    }
}

/// A triangle no nearer than the best so far by more than this (metres) beyond its separating
/// plane is skipped: the triangles that share the closest vertex or edge tie with it, and
/// would each cost a GJK to confirm what the plane already shows.
const PLANE_TIE: f64 = 1e-12;

/// The distance between the convex `piece` at `pose` (in the mesh frame) and the surface of
/// `mesh`, or `max` if that is smaller: the result is `min(distance, max)`, exact to
/// `PLANE_TIE` (1e-12 m).
///
/// The mesh's BVH is traversed closer child first; a node is skipped when a lower bound on its
/// distance (see `Bounds::to_box`: tight for a rotated link, unlike the link's axis-aligned
/// box) is not below the best distance found, and a triangle when its own cheap bound is not,
/// or when it lies beyond the best triangle's separating plane by that distance; the remaining
/// triangles get a triangle–piece GJK.
pub fn mesh_distance(
    mesh: &TriMesh,
    pose: &Isometry3<f64>,
    piece: &ConvexPolyhedron,
    max: f64,
) -> f64 {
    traverse(mesh, &Bounds::new(pose, piece), pose, piece, max, None).0
}

/// The triangles near a piece at a reference pose, which answer later queries of the same
/// piece nearby without a traversal ([`Near::distance`]).
#[derive(Debug, Clone)]
struct Near {
    /// The piece's vertices in the mesh frame at the reference pose.
    world: Vec<Vector3<f64>>,
    /// Triangles (index, lower bound on their distance at the reference pose), nearest first.
    triangles: Vec<(u32, f64)>,
    /// A lower bound on the distance at the reference pose from the piece to every triangle
    /// not in `triangles`.
    floor: f64,
    /// The direction from the piece to the nearest triangle at the reference pose (GJK's
    /// first guess in later queries).
    towards: Option<Vector3<f64>>,
    /// The GJK simplex of the nearest triangle at the last query that ran one, with that
    /// triangle and the piece's pose then: the next GJK on the triangle starts from it.
    simplex: Option<(u32, VoronoiSimplex, Isometry3<f64>)>,
}

impl Near {
    /// The mesh BVH traversal of [`mesh_distance`] that also keeps every triangle whose lower
    /// bound lies within [`NEAR_WINDOW`] of the piece's size of the result.
    fn build(
        mesh: &TriMesh,
        pose: &Isometry3<f64>,
        piece: &ConvexPolyhedron,
        max: f64,
    ) -> (f64, Near) {
        let bounds = Bounds::new(pose, piece);
        let window = NEAR_WINDOW * bounds.radius;
        let mut kept = Vec::new();
        let (d, towards) = traverse(mesh, &bounds, pose, piece, max, Some((window, &mut kept)));
        let floor = d + window;
        kept.retain(|&(_, lower)| lower < floor);
        kept.sort_by(|a, b| a.1.total_cmp(&b.1));

        (d, Near { world: bounds.world, triangles: kept, floor, towards, simplex: None })
    }

    /// `min(distance, max)` for `piece` at `pose`, when this entry certifies it: every
    /// triangle's distance is at least its reference distance less how far the piece can have
    /// moved (the largest displacement of a vertex: the displacement of a point is convex in
    /// the point), so the kept triangles that may be nearer are measured ([`triangle_distance`])
    /// and the others are no nearer than the floor less that motion. `None` when the floor does
    /// not certify it.
    fn distance(
        &mut self,
        mesh: &TriMesh,
        pose: &Isometry3<f64>,
        piece: &ConvexPolyhedron,
        max: f64,
    ) -> Option<f64> {
        // `piece` is the one this entry was built for (`Memory::of` checks its vertices), so its
        // vertices pair up with `self.world`.
        let world: Vec<Vector3<f64>> = piece.points().iter().map(|p| (pose * p).coords).collect();
        let moved = world
            .iter()
            .zip(&self.world)
            .map(|(p, w)| (p - w).norm_squared())
            .fold(0.0, f64::max)
            .sqrt();
        let floor = self.floor - moved;
        if floor <= 0.0 {
            return None;
        }
        let mut best = max;
        // The separating plane of the closest triangle so far, as in `traverse`.
        let mut plane = None;
        let mut nearest = None;
        for &(index, lower) in &self.triangles {
            if lower - moved >= best {
                break;
            }
            let pts = triangle_points(mesh, index);
            if plane.is_some_and(|p: Separating| p.beyond(&pts) >= best - PLANE_TIE) {
                continue;
            }
            let mut simplex = VoronoiSimplex::new();
            let start = match &self.simplex {
                Some((cached, s, then)) if *cached == index => {
                    simplex = s.clone();
                    GjkStart::Simplex(&mut simplex, *then)
                }
                _ => GjkStart::Towards(self.towards, &mut simplex),
            };
            let (closest, by_gjk) = triangle_distance(&pts, &world, pose, piece, best, start)?;
            match closest {
                Closest::Apart(d, n) => {
                    if d < best {
                        plane = Some(Separating::along(n, &world));
                        best = d;
                        if by_gjk {
                            nearest = Some((index, simplex));
                        }
                    }
                }
                Closest::Overlap => best = 0.0,
                Closest::Beyond => {}
            }
        }
        if let Some(p) = plane {
            self.towards = Some(p.normal);
        }
        if let Some((index, simplex)) = nearest {
            self.simplex = Some((index, simplex, *pose));
        }
        (best <= floor).then_some(best)
    }
}

/// The triangles kept near a piece lie within this fraction of its bounding radius of the
/// nearest one (module doc): the memory serves while the piece moves by less than about half
/// of that.
pub const NEAR_WINDOW: f64 = 0.1;

/// The corners of triangle `index` of `mesh`.
fn triangle_points(mesh: &TriMesh, index: u32) -> [Point3<f64>; 3] {
    let t = mesh.indices()[index as usize];
    let v = mesh.vertices();
    [v[t[0] as usize], v[t[1] as usize], v[t[2] as usize]]
}

/// A plane `normal · x = height` with a piece in `normal · x ≤ height`: the plane through the
/// piece's support along the direction to its closest triangle.
#[derive(Debug, Clone, Copy)]
struct Separating {
    normal: Vector3<f64>,
    height: f64,
}

impl Separating {
    /// The plane with unit `normal` touching the points `world` (the piece's vertices).
    fn along(normal: Vector3<f64>, world: &[Vector3<f64>]) -> Separating {
        let height = world.iter().map(|w| normal.dot(w)).fold(f64::NEG_INFINITY, f64::max);
        Separating { normal, height }
    }

    /// How far beyond the plane the nearest of `pts` lies: a lower bound on the distance from
    /// the piece to the triangle `pts` when positive.
    fn beyond(&self, pts: &[Point3<f64>; 3]) -> f64 {
        pts.iter().map(|p| self.normal.dot(&p.coords)).fold(f64::INFINITY, f64::min) - self.height
    }
}

/// How a triangle lies from a piece.
enum Closest {
    /// At this distance (> 0), in this direction (unit, from the piece to the triangle).
    Apart(f64, Vector3<f64>),
    /// They overlap.
    Overlap,
    /// Farther than the distance asked about.
    Beyond,
}

/// How the triangle `pts` lies from `piece` at `pose` (its vertices `world`, in the mesh frame),
/// within `max`; `None` when GJK fails. When the triangle's plane separates them and the
/// projection of a nearest vertex of the piece onto that plane lies in the triangle, the
/// distance is that vertex's height over the plane (the plane bounds it from below, and the
/// vertex and its projection attain it); otherwise a triangle–piece GJK. Also says whether GJK
/// ran (and left its simplex in `start`'s).
fn triangle_distance(
    pts: &[Point3<f64>; 3],
    world: &[Vector3<f64>],
    pose: &Isometry3<f64>,
    piece: &ConvexPolyhedron,
    max: f64,
    start: GjkStart<'_>,
) -> Option<(Closest, bool)> {
    if let Some((d, n)) = over_face(pts, world) {
        return Some((if d <= max { Closest::Apart(d, n) } else { Closest::Beyond }, false));
    }
    let tri = parry3d_f64::shape::Triangle::new(pts[0], pts[1], pts[2]);
    let found = match start {
        // GJK on the Minkowski difference triangle − piece, from its support away from `towards`.
        GjkStart::Towards(towards, simplex) => closest_points_support_map_support_map_with_params(
            pose,
            &tri,
            piece,
            max,
            simplex,
            towards.map(|t| -t),
        ),
        // From the simplex of an earlier query, its points moved with the piece: they are
        // points of the new Minkowski difference, so GJK's answer is as exact.
        GjkStart::Simplex(simplex, then) => {
            let shift = pose * then.inverse();
            simplex.modify_pnts(&|p: &mut CSOPoint| *p = CSOPoint::new(p.orig1, shift * p.orig2));
            gjk::closest_points(pose, &tri, piece, max, true, simplex)
        }
    };
    let closest = match found {
        GJKResult::ClosestPoints(on_tri, on_piece, _) => {
            let d = (on_tri - on_piece).norm();
            if d > 0.0 {
                Closest::Apart(d, (on_tri - on_piece) / d)
            } else {
                Closest::Overlap
            }
        }
        GJKResult::Intersection => Closest::Overlap,
        GJKResult::NoIntersection(_) | GJKResult::Proximity(_) => Closest::Beyond,
    };
    Some((closest, true))
}

/// Where a triangle–piece GJK starts; the simplex holds its final simplex afterwards.
enum GjkStart<'s> {
    /// A fresh simplex, from the support away from this direction (from the piece to the
    /// triangle) when there is one.
    Towards(Option<Vector3<f64>>, &'s mut VoronoiSimplex),
    /// The simplex of the same triangle and piece with the piece at this pose.
    Simplex(&'s mut VoronoiSimplex, Isometry3<f64>),
}

/// The distance between the triangle `pts` and the convex hull of `world` when it is a vertex's
/// height over the triangle's face (see [`triangle_distance`]), with the direction from the
/// piece to the triangle.
fn over_face(pts: &[Point3<f64>; 3], world: &[Vector3<f64>]) -> Option<(f64, Vector3<f64>)> {
    let n = unit_normal(pts)?;
    let (lo, hi) = heights_over(pts, &n, world);
    let (height, vertex, towards) = if lo.0 > 0.0 {
        (lo.0, lo.1, -n)
    } else if hi.0 < 0.0 {
        (-hi.0, hi.1, n)
    } else {
        return None;
    };
    let foot = world[vertex] + towards * height;
    let inside = (0..3).all(|k| {
        let (a, b) = (pts[k].coords, pts[(k + 1) % 3].coords);
        n.dot(&(b - a).cross(&(foot - a))) >= 0.0
    });
    inside.then_some((height, towards))
}

/// The unit normal of the triangle `t` (`None` when it is degenerate).
fn unit_normal(t: &[Point3<f64>; 3]) -> Option<Vector3<f64>> {
    let normal = (t[1] - t[0]).cross(&(t[2] - t[0]));
    let len = normal.norm();
    (len > 0.0).then(|| normal / len)
}

/// The lowest and the highest of the points `world` over the plane of the triangle `t` (unit
/// normal `n`): (height, index) each.
fn heights_over(
    t: &[Point3<f64>; 3],
    n: &Vector3<f64>,
    world: &[Vector3<f64>],
) -> ((f64, usize), (f64, usize)) {
    let c = n.dot(&t[0].coords);
    let (mut lo, mut hi) = ((f64::INFINITY, 0), (f64::NEG_INFINITY, 0));
    for (i, w) in world.iter().enumerate() {
        let h = n.dot(w) - c;
        if h < lo.0 {
            lo = (h, i);
        }
        if h > hi.0 {
            hi = (h, i);
        }
    }
    (lo, hi)
}

/// The traversal of [`mesh_distance`]. With `keep = Some((window, kept))` nodes are pruned only
/// when their bound is not below the best distance plus `window`, and every triangle reached
/// is pushed to `kept` with a lower bound on its distance (its GJK distance when it got one).
fn traverse(
    mesh: &TriMesh,
    bounds: &Bounds,
    pose: &Isometry3<f64>,
    piece: &ConvexPolyhedron,
    max: f64,
    keep: Option<(f64, &mut Vec<(u32, f64)>)>,
) -> (f64, Option<Vector3<f64>>) {
    let (window, kept) = match keep {
        Some((w, k)) => (w, Some(std::cell::RefCell::new(k))),
        None => (0.0, None),
    };
    let record = |leaf: u32, lower: f64| {
        if let Some(k) = &kept {
            k.borrow_mut().push((leaf, lower));
        }
    };
    // The separating plane of the closest triangle so far: a triangle whose vertices all lie at
    // least `best` beyond it is no closer.
    let plane = std::cell::Cell::new(None::<Separating>);
    let found = mesh.bvh().find_best(
        max,
        |node: &BvhNode, _| bounds.to_box(&node.mins().coords, &node.maxs().coords) - window,
        |leaf, best| {
            let pts = triangle_points(mesh, leaf);
            if let Some(beyond) = plane.get().map(|p| p.beyond(&pts)) {
                if beyond >= best - PLANE_TIE {
                    record(leaf, beyond);
                    return None;
                }
            }
            let lower = bounds.to_triangle(&pts);
            if lower >= best {
                record(leaf, lower);
                return None;
            }
            let towards = plane.get().map(|p| p.normal);
            let start = GjkStart::Towards(towards, &mut VoronoiSimplex::new());
            let Some((found, _)) = triangle_distance(&pts, &bounds.world, pose, piece, best, start)
            else {
                record(leaf, lower);
                return None;
            };
            match found {
                Closest::Apart(d, n) => {
                    record(leaf, d);
                    if d < best {
                        plane.set(Some(Separating::along(n, &bounds.world)));
                    }
                    Some(d)
                }
                Closest::Overlap => {
                    record(leaf, 0.0);
                    Some(0.0)
                }
                Closest::Beyond => {
                    record(leaf, lower.max(best));
                    None
                }
            }
        },
    );
    let d = found.map_or(max, |(_, d)| d.min(max));
    (d, plane.get().map(|p| p.normal))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::test_fixtures::cuboid;
    use crate::model::ConvexPiece;
    use nalgebra::Vector3;
    use parry3d_f64::shape::TriMeshFlags;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use std::path::Path;

    fn load(name: &str) -> Object {
        Object::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("objects").join(name))
            .expect("object")
    }

    /// A Barrett-sized proximal link (70 × 20 × 25 mm), off its frame's origin.
    fn link() -> Link {
        let piece = ConvexPiece {
            local: Isometry3::translation(0.035, 0.0, 0.0),
            shape: cuboid([-0.035, -0.01, -0.0125], [0.035, 0.01, 0.0125]),
        };
        Link { name: "l".into(), joint: None, pieces: vec![piece], material: "rubber".into() }
    }

    /// Random poses around `mesh` (its box grown by 60 mm), random orientations.
    fn poses(mesh: &TriMesh, n: usize, seed: u64) -> Vec<Isometry3<f64>> {
        let aabb = mesh.local_aabb();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        (0..n)
            .map(|_| {
                let mut r = |lo: f64, hi: f64| rng.random_range(lo..hi);
                let t = Vector3::new(
                    r(aabb.mins.x - 0.06, aabb.maxs.x + 0.06),
                    r(aabb.mins.y - 0.06, aabb.maxs.y + 0.06),
                    r(aabb.mins.z - 0.06, aabb.maxs.z + 0.06),
                );
                let w = Vector3::new(r(-1.0, 1.0), r(-1.0, 1.0), r(-1.0, 1.0)) * 3.0;
                Isometry3::new(t, w)
            })
            .collect()
    }

    /// A UV sphere mesh (see `model::geometry::uv_sphere`).
    pub(super) fn uv_sphere(centre: Point3<f64>, radius: f64, lat: usize, lon: usize) -> TriMesh {
        let (v, t) = crate::model::geometry::uv_sphere(centre, radius, lat, lon);
        TriMesh::with_flags(v, t, TriMeshFlags::ORIENTED).expect("sphere mesh")
    }

    fn compare(object: &Object, a: Method, b: Method, n: usize) {
        let l = link();
        let (mut zero, mut inside) = (0, 0);
        for (i, pose) in poses(&object.mesh, n, 11).iter().enumerate() {
            let mut ca = Clearance::with_method(object, a);
            let mut cb = Clearance::with_method(object, b);
            assert_eq!((ca.method(), cb.method()), (a, b));
            let (da, db) = (ca.of_link(&l, pose), cb.of_link(&l, pose));
            assert!((da - db).abs() <= 1e-9, "pose {i}: {a:?} {da} vs {b:?} {db}");
            assert_eq!(ca.link_inside(&l, pose), cb.link_inside(&l, pose), "pose {i}");
            assert_eq!((ca.queries, cb.queries), (1, 1));
            zero += (da == 0.0) as usize;
            inside += (da > 0.0 && ca.link_inside(&l, pose)) as usize;
        }
        assert!(zero > 0 && zero < n, "{zero} of {n} overlapping");
        let _ = inside;
    }

    /// The phone's convex hull as an object.
    fn phone_hull() -> Object {
        let phone = load("phone.toml");
        let shape = phone.hull.expect("hull").shape;
        let (v, t) = shape.to_trimesh();
        let volume = shape.mass_properties(1.0).mass();
        let mesh = TriMesh::with_flags(v, t, TriMeshFlags::ORIENTED).expect("hull mesh");
        let hull = crate::model::object::hull_of(&mesh, volume);
        Object { name: "phone hull".into(), mesh, hull, volume, ..load("phone.toml") }
    }

    #[test]
    fn methods_by_object() {
        let phone = load("phone.toml");
        let hull = phone.hull.as_ref().expect("phone hull");
        assert!(!hull.convex, "the phone has a reflex edge along its bottom");
        assert!(hull.on_surface.iter().any(|&o| o) && !hull.on_surface.iter().all(|&o| o));
        assert_eq!(Method::auto(&phone), Method::Hull);
        assert_eq!(Method::auto(&load("box.toml")), Method::Convex);
        assert_eq!(Method::auto(&phone_hull()), Method::Convex);
        assert_eq!(Clearance::with_method(&phone, Method::Convex).method(), Method::Mesh);
        let fixture = crate::contact::test_fixtures::box_object([0.0; 3], [0.1, 0.05, 0.02]);
        assert!(fixture.hull.expect("hull").convex);
    }

    #[test]
    fn convex_path_matches_the_mesh() {
        for object in [load("box.toml"), phone_hull()] {
            compare(&object, Method::Mesh, Method::Convex, 2000);
        }
    }

    #[test]
    fn hull_path_matches_the_mesh() {
        let phone = load("phone.toml");
        compare(&phone, Method::Mesh, Method::Hull, 3000);
        compare(&phone, Method::Mesh, Method::Bvh, 3000);
        compare(&load("bracket.toml"), Method::Mesh, Method::Bvh, 2000);
        let l = link();
        let certified = poses(&phone.mesh, 3000, 11)
            .iter()
            .filter(|p| {
                hull_distance(
                    phone.hull.as_ref().unwrap(),
                    &(*p * l.pieces[0].local),
                    &l.pieces[0].shape,
                )
                .is_some()
            })
            .count();
        assert!(certified > 1000, "{certified} of 3000 certified by the hull");
    }

    #[test]
    fn a_reused_hull_counter_matches_the_mesh() {
        // One counter over a slow walk, so the skipped hull tries (`misses`) are exercised.
        let phone = load("phone.toml");
        let l = link();
        let mut hull = Clearance::new(&phone);
        assert_eq!(hull.method(), Method::Hull);
        let start = Isometry3::new(Vector3::new(0.0, -0.12, 0.0), Vector3::new(0.2, 0.1, 0.0));
        for i in 0..3000 {
            let s = i as f64 / 3000.0;
            let pose = Isometry3::new(
                Vector3::new(0.0, 0.24 * s, 0.05 * (9.0 * s).sin()),
                Vector3::new(0.0, 0.0, 3.0 * s),
            ) * start;
            let d = hull.of_link(&l, &pose);
            let e = Clearance::with_method(&phone, Method::Mesh).of_link(&l, &pose);
            assert!((d - e).abs() <= 1e-9, "step {i}: {d} vs {e}");
        }
        assert_eq!(hull.queries, 3000);
    }

    /// A link sinking slowly onto the surface and sliding over it, from 50 mm above to 10 mm
    /// into it, in 3000 steps; one counter (so its memory of nearby triangles is used).
    fn sinking_walk(object: &Object, method: Method, triangle: usize) -> (usize, usize, usize) {
        let l = link();
        let t = object.mesh.triangle(triangle as u32);
        let (centre, n) = (t.center(), t.normal().expect("a proper triangle"));
        let mut clearance = Clearance::with_method(object, method);
        assert_eq!(clearance.method(), method);
        let mut zero = 0;
        for i in 0..3000 {
            let s = i as f64 / 3000.0;
            let slide = Vector3::new((7.0 * s).sin(), (5.0 * s).cos(), 0.0) * 0.004;
            let along = n.into_inner() * (0.05 - 0.06 * s);
            let pose =
                Isometry3::new(centre.coords + along + slide, Vector3::new(0.3, 0.2 + s, 0.1));
            let d = clearance.of_link(&l, &pose);
            let e = Clearance::with_method(object, Method::Mesh).of_link(&l, &pose);
            assert!((d - e).abs() <= 1e-9, "{method:?} step {i}: {d} vs {e}");
            zero += (d == 0.0) as usize;
        }
        (clearance.queries, clearance.remembered, zero)
    }

    #[test]
    fn remembered_triangles_give_the_mesh_distance() {
        let phone = load("phone.toml");
        let bracket = load("bracket.toml");
        for (object, method, triangle) in
            [(&phone, Method::Hull, 0), (&phone, Method::Bvh, 7), (&bracket, Method::Bvh, 3)]
        {
            let (queries, remembered, zero) = sinking_walk(object, method, triangle);
            assert_eq!(queries, 3000);
            // Near the surface most queries come from memory; some renew it.
            assert!(remembered > 600 && remembered < 2900, "{method:?}: {remembered} remembered");
            assert!(zero > 0 && zero < 3000, "{method:?}: {zero} overlapping");
        }
    }

    #[test]
    fn a_vertex_over_a_face_is_measured_in_closed_form() {
        let tri =
            [Point3::new(0.0, 0.0, 0.0), Point3::new(1.0, 0.0, 0.0), Point3::new(0.0, 1.0, 0.0)];
        let over = |z: f64| {
            let (x, y) = (0.2, 0.3);
            [
                Vector3::new(x, y, z),
                Vector3::new(x + 0.1, y, z + 0.5),
                Vector3::new(x, y + 0.1, z + 0.2),
            ]
        };
        let (d, towards) = over_face(&tri, &over(0.25)).expect("over the face");
        assert!(
            (d - 0.25).abs() <= 1e-15 && (towards - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-15
        );
        let under = over(0.25).map(|v| Vector3::new(v.x, v.y, -v.z));
        let (d, towards) = over_face(&tri, &under).expect("under the face");
        assert!(
            (d - 0.25).abs() <= 1e-15 && (towards - Vector3::new(0.0, 0.0, 1.0)).norm() < 1e-15
        );
        // Straddling the plane, or nearest vertex beside the triangle: GJK's case.
        assert!(over_face(&tri, &over(-0.1)).is_none());
        let beside =
            [Vector3::new(2.0, 2.0, 0.1), Vector3::new(2.5, 2.0, 0.3), Vector3::new(2.0, 2.5, 0.4)];
        assert!(over_face(&tri, &beside).is_none());
    }

    #[test]
    fn a_piece_wholly_inside_gets_its_depth() {
        let o = crate::contact::test_fixtures::box_object([-0.1; 3], [0.1; 3]);
        let l = link();
        let pose = Isometry3::new(Vector3::new(-0.02, 0.03, 0.01), Vector3::new(0.3, 0.2, 0.1));
        let mut mesh = Clearance::with_method(&o, Method::Mesh);
        let mut convex = Clearance::with_method(&o, Method::Convex);
        let (a, b) = (mesh.of_link(&l, &pose), convex.of_link(&l, &pose));
        assert!(a > 0.01 && (a - b).abs() <= 1e-9, "{a} {b}");
        assert!(mesh.link_inside(&l, &pose) && convex.link_inside(&l, &pose));
    }

    #[test]
    fn bvh_path_matches_parry_on_spheres() {
        for (lat, lon) in [(16, 32), (50, 100), (158, 316)] {
            let mesh = uv_sphere(Point3::new(0.01, -0.02, 0.03), 0.05, lat, lon);
            let l = link();
            let mut zero = 0;
            for (i, pose) in poses(&mesh, 60, lat as u64).iter().enumerate() {
                let piece = &l.pieces[0];
                let p = pose * piece.local;
                let ours = mesh_distance(&mesh, &p, &piece.shape, f64::INFINITY);
                let theirs = query::distance(&p, &piece.shape, &Isometry3::identity(), &mesh)
                    .expect("distance");
                assert!((ours - theirs).abs() <= 1e-9, "{lat}: pose {i}: {ours} vs {theirs}");
                assert_eq!(mesh_distance(&mesh, &p, &piece.shape, theirs / 2.0), theirs / 2.0);
                zero += (ours == 0.0) as usize;
            }
            assert!(zero > 0 && zero < 60, "{zero}");
        }
    }
}
