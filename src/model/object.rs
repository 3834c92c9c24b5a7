//! Objects: a triangle mesh with a material and mass properties.
//!
//! Mass properties assume uniform density. For a closed, consistently oriented mesh the volume
//! and centre of mass come from signed tetrahedra (the divergence theorem). Fallback for a mesh
//! that is open or non-manifold (some edge not shared by exactly two triangles, or triangles
//! that cannot be oriented consistently): a warning in [`Object::warnings`], the centre of mass
//! is the area-weighted centroid of the surface and the volume is that of the vertices' convex
//! hull. A closed mesh whose triangles are inconsistently oriented is re-oriented, and a mesh
//! that is inside out (negative volume) is flipped, both with a warning. A mesh with no
//! triangles, or whose triangles all have zero area, or closed with zero volume, is an error. A
//! closed mesh's separate parts are oriented by their nesting (`orient_parts`): a cavity faces
//! inward, any other part outward; a part that did not is flipped with a warning. Triangles with
//! a repeated vertex are dropped; zero-area ones with distinct vertices are dropped only when
//! the mesh is closed without them.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use nalgebra::{Point3, Vector3};
use parry3d_f64::shape::{ConvexPolyhedron, TriMesh, TriMeshFlags};

use super::fields::{self, Tab};
use super::material::MaterialTable;
use super::mesh_io;
use crate::text::{are, count, has, sci, were};
use crate::{Error, Result};

/// An object to grasp: immutable once loaded.
#[derive(Debug, Clone)]
pub struct Object {
    /// Display name.
    pub name: String,
    /// The object file it was loaded from.
    pub path: PathBuf,
    /// The mesh file that object file names.
    pub mesh_path: PathBuf,
    /// The mesh in metres; the object frame is the world frame, coordinates as in the mesh file
    /// (after unit conversion, not recentred); outward-facing triangles.
    pub mesh: TriMesh,
    /// Material name.
    pub material: String,
    /// Volume (m³).
    pub volume: f64,
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass (m, object frame).
    pub center_of_mass: Point3<f64>,
    /// ρ: the largest distance from the centre of mass to a vertex (m).
    pub max_radius: f64,
    /// Whether the mesh is a closed, consistently oriented 2-manifold.
    pub closed: bool,
    /// The convex hull of a closed mesh of at most [`HULL_MAX_TRIANGLES`] triangles (see
    /// [`hull_of`]): clearance queries use convex–convex GJK against it where that gives the
    /// distance to the mesh.
    pub hull: Option<ObjectHull>,
    /// Things the user should know (open mesh and the fallback used, re-orientation, …).
    pub warnings: Vec<String>,
}

/// The smallest object accepted: its farthest point at least this far (m) from its centre of mass,
/// a micrometre. Anything smaller is a unit mistake, and far below the contact threshold.
pub const MIN_OBJECT_RADIUS: f64 = 1e-6;

/// An object whose farthest point lies more than this (m) from its centre of mass loads with a
/// warning: robot hands hold objects of centimetres to a metre, so this is most likely a mesh in
/// mm read as m.
pub const LARGE_OBJECT_RADIUS: f64 = 10.0;

/// The plausible densities (kg/m³) of an object's mass over its closed mesh's volume: from a
/// large empty carton's (a 60 cm one of 1 kg is 4.6) up to osmium's 22 590. Outside, the object
/// loads with a warning: a mesh in metres read as millimetres is 1e9 times too dense, a mass in
/// grams 1000 times.
pub const PLAUSIBLE_DENSITY: (f64, f64) = (1.0, 25_000.0);

/// The least plausible `density` given (kg/m³): solids start at about foam's and balsa's; a
/// `density = 2.7` is aluminium in g/cm³.
pub const MIN_GIVEN_DENSITY: f64 = 10.0;

impl Object {
    /// Loads an object file with the built-in material table.
    pub fn load(path: &Path) -> Result<Object> {
        Object::load_with(path, &MaterialTable::builtin())
    }

    /// Loads an object file, checking its material against `materials`.
    pub fn load_with(path: &Path, materials: &MaterialTable) -> Result<Object> {
        let root = fields::parse_file(path)?;
        let tab = Tab { t: &root, at: "", path };
        tab.check_file_keys(
            &["name", "mesh", "length_unit", "material", "mass", "density"],
            "an object file",
        )?;
        let (_, scale) = tab.length_unit()?;
        let material = tab.str_req("material")?.to_string();
        if !materials.contains(&material) {
            return Err(tab.err("material", materials.unknown_message(&material)));
        }
        let mass = tab.num_opt("mass")?;
        let density = tab.num_opt("density")?;
        match (mass, density) {
            (Some(_), Some(_)) => {
                return Err(tab.err("density", "give either `mass` or `density`, not both"))
            }
            (None, None) => {
                return Err(tab.err("mass", "missing; expected `mass` (kg) or `density` (kg/m³)"))
            }
            (Some(m), _) if m <= 0.0 => {
                return Err(tab.err("mass", format!("expected a mass > 0, found {m}")))
            }
            (_, Some(d)) if d <= 0.0 => {
                return Err(tab.err("density", format!("expected a density > 0, found {d}")))
            }
            _ => {}
        }
        let mesh_name = tab.str_req("mesh")?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let mesh_path = dir.join(mesh_name);
        let mut raw = mesh_io::read_mesh(&mesh_path).map_err(|e| e.referred_from(path, "mesh"))?;
        match raw.drop_unused_vertices() {
            0 => {}
            1 => raw.warnings.push("1 vertex that no face uses was ignored".into()),
            n => raw.warnings.push(format!("{n} vertices that no face uses were ignored")),
        }
        let vertices: Vec<Point3<f64>> =
            raw.vertices.iter().map(|p| Point3::from(p.coords * scale)).collect();
        // What the reader skipped, named with the mesh file: a warning, and a hint in an error
        // about the mesh's shape (a skipped vertex line can leave it flat or open).
        let skipped: Vec<String> =
            raw.warnings.iter().map(|w| format!("{}: {w}", mesh_path.display())).collect();
        let hint = |m: String| match skipped.first() {
            Some(w) => format!("{m} (note: {w})"),
            None => m,
        };
        let a = analyse_mesh(&vertices, raw.triangles).map_err(|m| {
            Error::invalid(path, "mesh", hint(format!("{}: {m}", mesh_path.display())))
        })?;
        if a.max_radius < MIN_OBJECT_RADIUS {
            return Err(Error::invalid(
                path,
                "mesh",
                format!(
                    "{}: the object reaches only {} m from its centre of mass; expected at least \
                     {MIN_OBJECT_RADIUS:e} m (is `length_unit` right?)",
                    mesh_path.display(),
                    crate::error::shown(a.max_radius)
                ),
            ));
        }
        let mut warnings: Vec<String> = skipped.iter().cloned().chain(a.warnings).collect();
        if a.max_radius > LARGE_OBJECT_RADIUS {
            warnings.push(format!(
                "the object reaches {:.1} m from its centre of mass, more than a hand can hold \
                 (is `length_unit` right?)",
                a.max_radius
            ));
        }
        let mass = match (mass, density) {
            (Some(m), _) => m,
            (None, Some(d)) if a.volume > 0.0 => d * a.volume,
            _ => return Err(tab.err(
                "density",
                hint(
                    "cannot derive the mass from a density: the mesh has no volume; give `mass`"
                        .into(),
                ),
            )),
        };
        // Only a closed mesh's volume is the object's (an open one's is its convex hull's).
        if a.closed && a.volume > 0.0 {
            let rho = mass / a.volume;
            let (low, high) = PLAUSIBLE_DENSITY;
            let (low, given, hint) = if density.is_some() {
                (MIN_GIVEN_DENSITY, "`density`", "`density` is in kg/m³, water's 1000")
            } else {
                (
                    low,
                    "`mass` over the mesh's volume",
                    "is `length_unit` right, or `mass` in grams?",
                )
            };
            if !(low..=high).contains(&rho) {
                warnings.push(format!(
                    "the object's density ({given}) is {} kg/m³, outside the plausible {low} to \
                     {high} kg/m³ ({hint}); the quality measures do not use the mass, so they are \
                     computed all the same",
                    crate::text::sci(rho)
                ));
            }
        }
        // A closed mesh gets pseudo-normals, so the contact locator can tell a link inside it.
        let flags = if a.closed { TriMeshFlags::ORIENTED } else { TriMeshFlags::empty() };
        let mesh = TriMesh::with_flags(vertices, a.triangles.clone(), flags)
            .map_err(|e| Error::invalid(path, "mesh", format!("{}: {e}", mesh_path.display())))?;
        let name = match tab.name_opt("name")? {
            Some(n) => n.to_string(),
            None => path.file_stem().and_then(|s| s.to_str()).unwrap_or("object").to_string(),
        };
        let hull = if a.closed { hull_of(&mesh, a.volume) } else { None };
        Ok(Object {
            name,
            path: path.to_path_buf(),
            mesh_path,
            mesh,
            material,
            volume: a.volume,
            mass,
            center_of_mass: a.center_of_mass,
            max_radius: a.max_radius,
            closed: a.closed,
            hull,
            warnings,
        })
    }

    /// The number of triangles.
    pub fn triangles(&self) -> usize {
        self.mesh.indices().len()
    }
}

/// Meshes with more triangles than this get no [`ObjectHull`] (large hulls make slow GJK).
pub const HULL_MAX_TRIANGLES: usize = 5000;

/// The convex hull of an object's mesh.
#[derive(Debug, Clone)]
pub struct ObjectHull {
    /// The hull.
    pub shape: ConvexPolyhedron,
    /// Per face of `shape`: whether the mesh's triangles cover it, so that it lies on the mesh's
    /// surface (a face that bridges a concavity does not).
    pub on_surface: Vec<bool>,
    /// Whether the mesh is convex (it is its hull): see [`convex_polyhedron`].
    pub convex: bool,
}

/// The vertices some triangle of `mesh` uses, each once, in index order.
fn used_points(mesh: &TriMesh) -> Vec<Point3<f64>> {
    let mut used: Vec<u32> = mesh.indices().iter().flatten().copied().collect();
    used.sort_unstable();
    used.dedup();
    used.iter().map(|&i| mesh.vertices()[i as usize]).collect()
}

/// The convex hull of the closed, outward-oriented `mesh` (enclosing `volume`), with the faces
/// that lie on the mesh's surface; `None` for a mesh of more than [`HULL_MAX_TRIANGLES`]
/// triangles or when the hull cannot be built.
pub fn hull_of(mesh: &TriMesh, volume: f64) -> Option<ObjectHull> {
    if mesh.indices().len() > HULL_MAX_TRIANGLES {
        return None;
    }
    let points = used_points(mesh);
    let convex = convex_polyhedron(mesh, &points, volume);
    let is_convex = convex.is_some();
    let shape = match convex {
        Some(c) => c,
        None => ConvexPolyhedron::from_convex_hull(&points)?,
    };
    const TOL: f64 = 1e-9;
    let aabb = mesh.local_aabb();
    let size = (aabb.maxs - aabb.mins).norm();
    let v = mesh.vertices();
    let corners = shape.vertices_adj_to_face();
    // parry's hull drops a dimension thinner than about 5e-4 of the others (a plate 0.2 mm
    // thick and a metre across comes out flat): a hull that leaves a vertex outside bounds no
    // distance from below, so the object gets none.
    let holds_every_vertex = shape.faces().iter().all(|f| {
        let on = shape.points()[corners[f.first_vertex_or_edge as usize] as usize];
        let b = f.normal.dot(&on.coords);
        points.iter().all(|p| f.normal.dot(&p.coords) <= b + TOL * size)
    });
    if !holds_every_vertex {
        return None;
    }
    let on_surface = shape
        .faces()
        .iter()
        .map(|f| {
            if is_convex {
                return true;
            }
            let n = f.normal.into_inner();
            let first = f.first_vertex_or_edge as usize;
            let poly: Vec<Point3<f64>> = corners[first..first + f.num_vertices_or_edges as usize]
                .iter()
                .map(|&i| shape.points()[i as usize])
                .collect();
            let b = n.dot(&poly[0].coords);
            let face_area: f64 = (1..poly.len().saturating_sub(1))
                .map(|i| n.dot(&(poly[i] - poly[0]).cross(&(poly[i + 1] - poly[0]))) / 2.0)
                .sum();
            let covered: f64 = mesh
                .indices()
                .iter()
                .map(|t| tri_pts(v, t))
                .filter(|p| p.iter().all(|q| (n.dot(&q.coords) - b).abs() <= TOL * size))
                .map(|[p, q, r]| n.dot(&(q - p).cross(&(r - p))) / 2.0)
                .filter(|a| *a > 0.0)
                .sum();
            face_area > 0.0 && (covered - face_area).abs() <= TOL * face_area
        })
        .collect();
    Some(ObjectHull { shape, on_surface, convex: is_convex })
}

/// The closed, outward-oriented `mesh` (enclosing `volume`) as a [`ConvexPolyhedron`], if it
/// is convex: its vertices' convex hull has the same volume within 1e-9 relative and no edge
/// is reflex by more than 1e-9 of the mesh's size (so every vertex lies on the hull's boundary).
/// `None` for a non-convex or open mesh, or when the hull cannot be built. `points` are the
/// vertices the mesh's triangles use.
pub fn convex_polyhedron(
    mesh: &TriMesh,
    points: &[Point3<f64>],
    volume: f64,
) -> Option<ConvexPolyhedron> {
    const TOL: f64 = 1e-9;
    if points.len() < 4 || volume <= 0.0 {
        return None;
    }
    let (hull_points, hull_tris) = parry3d_f64::transformation::try_convex_hull(points).ok()?;
    let aabb = mesh.local_aabb();
    let size = (aabb.maxs - aabb.mins).norm();
    let reference = aabb.center();
    let hull_volume = signed_volume(&hull_points, &hull_tris, &reference).0.abs();
    if (hull_volume - volume).abs() > TOL * hull_volume {
        return None;
    }
    // No reflex edge: across every edge, the neighbouring triangle's far vertex lies on or
    // below the triangle's plane (within 1e-9 of the mesh's size). With the volume test this
    // puts every vertex on the hull's boundary.
    let v = mesh.vertices();
    let mut opposite: HashMap<(u32, u32), u32> = HashMap::with_capacity(3 * mesh.indices().len());
    for t in mesh.indices() {
        for k in 0..3 {
            opposite.insert((t[k], t[(k + 1) % 3]), t[(k + 2) % 3]);
        }
    }
    for t in mesh.indices() {
        let [a, b, c] = tri_pts(v, t);
        let n = (b - a).cross(&(c - a));
        let len = n.norm();
        if len <= 1e-12 * size * size {
            continue;
        }
        let n = n / len;
        for k in 0..3 {
            let far = opposite.get(&(t[(k + 1) % 3], t[k]))?;
            if n.dot(&(v[*far as usize] - a)) > TOL * size {
                return None;
            }
        }
    }
    ConvexPolyhedron::from_convex_mesh(hull_points, &hull_tris)
}

/// The result of [`analyse_mesh`].
#[derive(Debug, Clone, PartialEq)]
pub struct MeshAnalysis {
    /// The triangles, re-oriented outward where that was possible; degenerate index triples
    /// (a repeated vertex) removed.
    pub triangles: Vec<[u32; 3]>,
    /// Volume (closed) or the convex hull's volume (fallback).
    pub volume: f64,
    /// Centre of mass (closed) or area-weighted surface centroid (fallback).
    pub center_of_mass: Point3<f64>,
    /// Largest distance from the centre of mass to a vertex used by a triangle.
    pub max_radius: f64,
    /// Closed, consistently orientable 2-manifold.
    pub closed: bool,
    /// Warnings for the user.
    pub warnings: Vec<String>,
}

fn tri_pts(v: &[Point3<f64>], t: &[u32; 3]) -> [Point3<f64>; 3] {
    [v[t[0] as usize], v[t[1] as usize], v[t[2] as usize]]
}

/// Signed volume and first moment (Σ Vᵢ·cᵢ) of a triangle set about `r`.
fn signed_volume(v: &[Point3<f64>], tris: &[[u32; 3]], r: &Point3<f64>) -> (f64, Vector3<f64>) {
    let mut vol = 0.0;
    let mut moment = Vector3::zeros();
    for t in tris {
        let [a, b, c] = tri_pts(v, t);
        let (a, b, c) = (a - r, b - r, c - r);
        let dv = a.dot(&b.cross(&c)) / 6.0;
        vol += dv;
        moment += dv * (a + b + c) / 4.0;
    }
    (vol, moment)
}

/// The warning for a closed mesh whose every part faced inward.
const INSIDE_OUT: &str =
    "the mesh was inside out (negative volume); all triangles have been flipped";

/// The most separate parts of a closed mesh whose nesting `orient_parts` works out (each part
/// against every other whose bounding box holds its own).
pub const MAX_NESTED_PARTS: usize = 1000;

/// The most triangle terms of winding numbers `orient_parts` sums (about half a second):
/// beyond it, as beyond [`MAX_NESTED_PARTS`], a mesh keeps its parts as the file orients them.
pub const MAX_NESTING_WORK: usize = 20_000_000;

/// Orients each part (connected component, already consistently oriented) of a closed mesh by
/// how deep it lies: a part inside an even number of others (none, for an ordinary solid) must
/// enclose positive volume, one inside an odd number (a cavity) negative. "Inside" is the winding
/// number of the other part at a point of this one (the centre of its largest triangle), for
/// the parts whose bounding box holds this one's. Flips the parts that disagree (not one that
/// encloses no volume, such as a two-sided sheet) and returns how many there were; `None`, with
/// nothing flipped, when the nesting would take too long to work out ([`MAX_NESTED_PARTS`],
/// [`MAX_NESTING_WORK`]).
fn orient_parts(
    vertices: &[Point3<f64>],
    tris: &mut [[u32; 3]],
    components: &[(Vec<usize>, bool)],
    reference: &Point3<f64>,
) -> Option<usize> {
    struct Part {
        volume: f64,
        lo: Vector3<f64>,
        hi: Vector3<f64>,
        probe: Point3<f64>,
    }
    if components.len() > MAX_NESTED_PARTS {
        return None;
    }
    let parts: Vec<Part> = components
        .iter()
        .map(|(comp, _)| {
            let sub: Vec<[u32; 3]> = comp.iter().map(|&t| tris[t]).collect();
            let (mut lo, mut hi) =
                (Vector3::repeat(f64::INFINITY), Vector3::repeat(-f64::INFINITY));
            let mut largest = (f64::NEG_INFINITY, Point3::origin());
            for t in &sub {
                let [a, b, c] = tri_pts(vertices, t);
                for p in [a, b, c] {
                    lo = lo.inf(&p.coords);
                    hi = hi.sup(&p.coords);
                }
                let area = (b - a).cross(&(c - a)).norm();
                if area > largest.0 {
                    largest = (area, Point3::from((a.coords + b.coords + c.coords) / 3.0));
                }
            }
            Part { volume: signed_volume(vertices, &sub, reference).0, lo, hi, probe: largest.1 }
        })
        .collect();
    // For each part, the parts whose bounding box holds its own.
    let holders: Vec<Vec<usize>> = parts
        .iter()
        .enumerate()
        .map(|(i, part)| {
            let holds = |other: &Part| {
                (part.lo - other.lo).min() >= 0.0 && (other.hi - part.hi).min() >= 0.0
            };
            (0..parts.len()).filter(|&j| j != i && holds(&parts[j])).collect()
        })
        .collect();
    let work: usize = holders.iter().flatten().map(|&j| components[j].0.len()).sum();
    if work > MAX_NESTING_WORK {
        return None;
    }
    let mut flipped = 0;
    for ((comp, _), (part, holders)) in components.iter().zip(parts.iter().zip(&holders)) {
        let depth = holders
            .iter()
            .filter(|&&j| winding_number(vertices, tris, &components[j].0, &part.probe).abs() > 0.5)
            .count();
        let flat = part.volume.abs() <= 1e-12 * (part.hi - part.lo).norm().powi(3);
        if !flat && (part.volume > 0.0) != (depth % 2 == 0) {
            for &t in comp {
                tris[t].swap(1, 2);
            }
            flipped += 1;
        }
    }
    Some(flipped)
}

/// The winding number of the closed surface `part` (triangle indices into `tris`) about `p`:
/// ±1 inside, 0 outside (the sum of the triangles' solid angles over 4π, Van Oosterom and
/// Strackee's formula).
fn winding_number(
    vertices: &[Point3<f64>],
    tris: &[[u32; 3]],
    part: &[usize],
    p: &Point3<f64>,
) -> f64 {
    let solid_angle: f64 = part
        .iter()
        .map(|&t| {
            let [a, b, c] = tri_pts(vertices, &tris[t]).map(|q| q - p);
            let (la, lb, lc) = (a.norm(), b.norm(), c.norm());
            let det = a.dot(&b.cross(&c));
            let den = la * lb * lc + a.dot(&b) * lc + a.dot(&c) * lb + b.dot(&c) * la;
            2.0 * det.atan2(den)
        })
        .sum();
    solid_angle / (4.0 * std::f64::consts::PI)
}

/// The volume and centre of mass of a mesh that is not a 2-manifold but whose every edge is
/// traversed as often in one direction as in the other (`edges` as [`edge_uses`] gives them): a
/// closed oriented surface, whose signed tetrahedra give the exact volume. `None` when some edge
/// is unbalanced or the volume is zero (at the scale `diag`).
fn balanced_volume(
    vertices: &[Point3<f64>],
    tris: &[[u32; 3]],
    edges: &HashMap<(u32, u32), Vec<(usize, bool)>>,
    reference: &Point3<f64>,
    diag: f64,
) -> Option<(f64, Point3<f64>)> {
    let balanced = edges
        .values()
        .all(|uses| 2 * uses.iter().filter(|(_, forward)| *forward).count() == uses.len());
    if !balanced {
        return None;
    }
    let (vol, moment) = signed_volume(vertices, tris, reference);
    (vol.abs() > 1e-12 * diag * diag * diag).then(|| (vol.abs(), reference + moment / vol))
}

/// Drops every triangle that repeats an earlier one: the same three vertices in the same cyclic
/// order (a file that lists a face twice). Returns how many were dropped. A triangle and its
/// reverse are both kept: together they are a two-sided sheet, not a repeat.
fn drop_repeated_triangles(tris: &mut Vec<[u32; 3]>) -> usize {
    let before = tris.len();
    let mut seen = std::collections::HashSet::with_capacity(before);
    tris.retain(|t| {
        let first = (0..3).min_by_key(|&k| t[k]).unwrap_or(0);
        seen.insert([t[first], t[(first + 1) % 3], t[(first + 2) % 3]])
    });
    before - tris.len()
}

/// The triangles that use each undirected edge (low index, high index): (triangle, whether it
/// runs from low to high).
fn edge_uses(tris: &[[u32; 3]]) -> HashMap<(u32, u32), Vec<(usize, bool)>> {
    let mut edges: HashMap<(u32, u32), Vec<(usize, bool)>> = HashMap::new();
    for (ti, t) in tris.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            edges.entry((a.min(b), a.max(b))).or_default().push((ti, a < b));
        }
    }
    edges
}

/// What is wrong with the `edges` of a mesh that is not closed: how many are not shared by
/// exactly two triangles, and one of them by where its ends are; `None` when every edge is.
fn open_edges(
    vertices: &[Point3<f64>],
    edges: &HashMap<(u32, u32), Vec<(usize, bool)>>,
) -> Option<String> {
    let bad: Vec<(&(u32, u32), usize)> =
        edges.iter().filter(|(_, u)| u.len() != 2).map(|(e, u)| (e, u.len())).collect();
    if bad.is_empty() {
        return None;
    }
    let boundary = bad.iter().filter(|(_, n)| *n == 1).count();
    let (e, n) = bad.iter().min_by_key(|(e, _)| **e).map(|(e, n)| (**e, *n)).unwrap_or(((0, 0), 0));
    // Named by where its ends are: the file's vertex numbers are gone after welding and
    // dropping unused vertices.
    let at = |i: u32| {
        let p = vertices[i as usize];
        format!("({}, {}, {})", sci(p.x), sci(p.y), sci(p.z))
    };
    Some(format!(
        "{} of {} edges {} not shared by exactly two triangles ({}; e.g. the edge from {} to {} m \
         is used {})",
        bad.len(),
        edges.len(),
        are(bad.len()),
        count(boundary, "open boundary edge", "open boundary edges"),
        at(e.0),
        at(e.1),
        count(n, "time", "times")
    ))
}

/// Orients each connected part of the closed mesh `tris` consistently (breadth-first over the
/// shared `edges`, flipping the fewer triangles), then each part outward by its nesting
/// ([`orient_parts`]), with a warning for what it changed. An error (the reason) when the
/// surface is not orientable; `tris` is then left as it was.
fn orient_closed(
    vertices: &[Point3<f64>],
    tris: &mut [[u32; 3]],
    edges: &HashMap<(u32, u32), Vec<(usize, bool)>>,
    reference: &Point3<f64>,
    warnings: &mut Vec<String>,
) -> std::result::Result<(), String> {
    let mut flip: Vec<Option<bool>> = vec![None; tris.len()];
    let mut adj: Vec<Vec<(usize, bool, bool)>> = vec![Vec::new(); tris.len()];
    for uses in edges.values() {
        let (t0, d0) = uses[0];
        let (t1, d1) = uses[1];
        adj[t0].push((t1, d0, d1));
        adj[t1].push((t0, d1, d0));
    }
    let mut components: Vec<(Vec<usize>, bool)> = Vec::new();
    for start in 0..tris.len() {
        if flip[start].is_some() {
            continue;
        }
        flip[start] = Some(false);
        let mut comp = vec![start];
        let mut changed = false;
        let mut i = 0;
        while i < comp.len() {
            let t = comp[i];
            i += 1;
            let ft = flip[t].unwrap_or(false);
            for &(u, dt, du) in &adj[t] {
                // Consistent neighbours traverse the shared edge in opposite directions.
                let want = (dt ^ ft) == du; // flip u so that (du ^ fu) != (dt ^ ft)
                match flip[u] {
                    None => {
                        flip[u] = Some(want);
                        changed |= want;
                        comp.push(u);
                    }
                    Some(fu) if fu != want => {
                        return Err("the surface is not orientable (its triangles cannot be \
                                    oriented consistently)"
                            .into());
                    }
                    _ => {}
                }
            }
        }
        components.push((comp, changed));
    }
    let mut reoriented = 0usize;
    for (comp, changed) in &components {
        if !changed {
            continue;
        }
        // The search started from the part's first triangle as the file has it; when that one
        // was the odd one out, flip the fewer (the same surface).
        let flips = comp.iter().filter(|&&t| flip[t] == Some(true)).count();
        let odd_out = Some(2 * flips <= comp.len());
        for &t in comp {
            if flip[t] == odd_out {
                tris[t].swap(1, 2);
                reoriented += 1;
            }
        }
    }
    if reoriented > 0 {
        warnings.push(format!(
            "{} {} inconsistently oriented and {} been re-oriented",
            count(reoriented, "triangle", "triangles"),
            were(reoriented),
            has(reoriented)
        ));
    }
    match orient_parts(vertices, tris, &components, reference) {
        Some(n) if n == components.len() => warnings.push(INSIDE_OUT.into()),
        Some(n) if n > 0 => warnings.push(format!(
            "{n} of the mesh's {} separate parts {} inside out (a part inside an odd number of \
             others is a cavity and faces inward, any other outward); {} been flipped",
            components.len(),
            were(n),
            if n == 1 { "it has" } else { "they have" }
        )),
        // Nothing to flip, or too many parts to tell: the whole mesh is flipped afterwards if
        // it is inside out.
        _ => {}
    }
    Ok(())
}

/// Checks a triangle mesh and computes its volume, centre of mass and ρ (see the module
/// documentation for the rules). Vertex indices must be in range. Returns an error message for
/// an empty or degenerate mesh.
pub fn analyse_mesh(
    vertices: &[Point3<f64>],
    triangles: Vec<[u32; 3]>,
) -> std::result::Result<MeshAnalysis, String> {
    let mut warnings = Vec::new();
    if let Some(t) = triangles.iter().find(|t| t.iter().any(|&i| i as usize >= vertices.len())) {
        return Err(format!("triangle {t:?} refers to a vertex that does not exist"));
    }
    let n0 = triangles.len();
    let mut tris: Vec<[u32; 3]> =
        triangles.into_iter().filter(|t| t[0] != t[1] && t[1] != t[2] && t[0] != t[2]).collect();
    if n0 > tris.len() {
        let dropped = n0 - tris.len();
        warnings.push(format!(
            "{} with a repeated vertex {} dropped",
            count(dropped, "triangle", "triangles"),
            were(dropped)
        ));
    }
    let distinct = drop_repeated_triangles(&mut tris);
    if distinct > 0 {
        warnings.push(format!(
            "{} repeating an earlier one (the same vertices in the same cyclic order) {} dropped",
            count(distinct, "triangle", "triangles"),
            were(distinct)
        ));
    }
    if tris.is_empty() && n0 > 0 {
        return Err(format!(
            "the mesh is degenerate: each of its {n0} triangles has a repeated vertex (after \
             merging vertices at the same point); expected a closed triangle mesh"
        ));
    }
    if tris.is_empty() {
        return Err("the mesh has no triangles; expected a closed triangle mesh".into());
    }
    // Scale of the mesh, for tolerances.
    let used: Vec<usize> = {
        let mut u: Vec<usize> = tris.iter().flat_map(|t| t.iter().map(|&i| i as usize)).collect();
        u.sort_unstable();
        u.dedup();
        u
    };
    let mut lo = vertices[used[0]].coords;
    let mut hi = lo;
    for &i in &used {
        lo = lo.inf(&vertices[i].coords);
        hi = hi.sup(&vertices[i].coords);
    }
    let diag = (hi - lo).norm();
    let reference = Point3::from((lo + hi) / 2.0);
    let mut areas: Vec<f64> = tris
        .iter()
        .map(|t| {
            let [a, b, c] = tri_pts(vertices, t);
            (b - a).cross(&(c - a)).norm() / 2.0
        })
        .collect();
    let area: f64 = areas.iter().sum();
    if diag.is_nan() || diag <= 0.0 || area <= 1e-12 * diag * diag {
        return Err("the mesh is degenerate: its triangles have zero area (all points coincide or are collinear)".into());
    }

    let mut edges = edge_uses(&tris);
    // A triangle of zero area (three distinct but collinear vertices) can break an otherwise
    // closed surface: one added to a closed mesh uses an edge a third time. Such triangles
    // are dropped when the mesh is closed without them (and kept otherwise: one may be what
    // joins a T-junction).
    let zero_area = 1e-12 * diag * diag;
    if edges.values().any(|u| u.len() != 2) && areas.iter().any(|&a| a <= zero_area) {
        let kept: Vec<[u32; 3]> =
            tris.iter().zip(&areas).filter(|(_, &a)| a > zero_area).map(|(t, _)| *t).collect();
        let kept_edges = edge_uses(&kept);
        if kept_edges.values().all(|u| u.len() == 2) {
            let dropped = tris.len() - kept.len();
            warnings.push(format!(
                "{} of zero area {} dropped (the mesh is closed without them)",
                count(dropped, "triangle", "triangles"),
                were(dropped)
            ));
            tris = kept;
            areas.retain(|&a| a > zero_area);
            edges = kept_edges;
        }
    }
    let mut problem = open_edges(vertices, &edges);
    let mut closed = problem.is_none();
    if closed {
        if let Err(why) = orient_closed(vertices, &mut tris, &edges, &reference, &mut warnings) {
            closed = false;
            problem = Some(why);
        }
    }
    let problem = problem.unwrap_or_default();

    let (volume, com) = if closed {
        let (mut vol, mut moment) = signed_volume(vertices, &tris, &reference);
        if vol < 0.0 {
            for t in &mut tris {
                t.swap(1, 2);
            }
            vol = -vol;
            moment = -moment;
            warnings.push(INSIDE_OUT.into());
        }
        if vol <= 1e-12 * diag * diag * diag {
            return Err(format!(
                "the mesh is degenerate: it is closed but encloses next to no volume for its size \
                 ({} m³, under 1e-12 of the cube of its {} m diagonal: a sheet, or a vertex far \
                 off; is `length_unit` right?)",
                sci(vol),
                sci(diag)
            ));
        }
        (vol, reference + moment / vol)
    } else if let Some((vol, com)) = balanced_volume(vertices, &tris, &edges, &reference, diag) {
        // Not a 2-manifold, but a closed oriented surface all the same (two closed parts that
        // share an edge or a vertex): the divergence theorem holds as for a closed mesh.
        warnings.push(format!(
            "the mesh is not a closed manifold: {problem}; but every edge is traversed as often \
             in each direction, so the triangles close up and the volume and centre of mass are \
             exact ({} m³); a link inside it cannot be told from one outside",
            sci(vol)
        ));
        (vol, com)
    } else {
        // Fallback: area-weighted surface centroid and the convex hull's volume.
        let mut c = Vector3::zeros();
        for (t, a) in tris.iter().zip(&areas) {
            let [p, q, r] = tri_pts(vertices, t);
            c += *a * (p.coords + q.coords + r.coords) / 3.0;
        }
        let com = Point3::from(c / area);
        let pts: Vec<Point3<f64>> = used.iter().map(|&i| vertices[i]).collect();
        let hull_volume = match parry3d_f64::transformation::try_convex_hull(&pts) {
            Ok((hv, hi)) => signed_volume(&hv, &hi, &reference).0.abs(),
            Err(_) => 0.0,
        };
        warnings.push(format!(
            "the mesh is not a closed manifold: {problem}; the centre of mass is the area-weighted surface centroid and the volume is that of \
             the convex hull ({} m³); a link inside it cannot be told from one outside",
            sci(hull_volume)
        ));
        (hull_volume, com)
    };
    let max_radius = used.iter().map(|&i| (vertices[i] - com).norm()).fold(0.0, f64::max);
    Ok(MeshAnalysis { triangles: tris, volume, center_of_mass: com, max_radius, closed, warnings })
}
