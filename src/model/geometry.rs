//! Poses and convex link geometry as written in hand files.
//!
//! A pose is `translation = [x, y, z]` (or `center`, in the file's length unit) plus a rotation,
//! either `rotate_deg = [[rx, ry, rz], …]` (a sequence of rotation vectors in degrees, applied
//! one after the other about the axes produced by the previous ones, so R = R1·R2·…; e.g.
//! `[[0, -90, 0], [0, 0, -90]]` is −90° about y then −90° about the new z) or
//! `rpy_deg = [roll, pitch, yaw]` (R = Rz(yaw)·Ry(pitch)·Rx(roll)). `rotate` and `rpy` take radians.

use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use parry3d_f64::shape::ConvexPolyhedron;

use super::fields::{numbers, within_a_turn, Tab};
use super::hand::ConvexPiece;
use crate::Result;

/// Default number of facets around a round primitive.
pub const DEFAULT_SEGMENTS: usize = 16;

/// The shape keys a geometry piece may use (exactly one of them).
pub const SHAPE_KEYS: &[&str] = &["box", "sphere", "cylinder", "capsule", "mesh", "points"];

/// The pose keys a geometry piece or chain base may use.
pub const POSE_KEYS: &[&str] = &["translation", "center", "rotate_deg", "rotate", "rpy_deg", "rpy"];

/// Reads a pose (`translation`/`center`, `rotate_deg`/`rotate`/`rpy_deg`/`rpy`); lengths are
/// multiplied by `scale` (metres per file unit).
pub(crate) fn read_pose(tab: &Tab, scale: f64) -> Result<Isometry3<f64>> {
    let t = match (tab.nums_opt("translation", 3)?, tab.nums_opt("center", 3)?) {
        (Some(_), Some(_)) => {
            return Err(tab.err("center", "give either `translation` or `center`, not both"))
        }
        (Some(v), None) | (None, Some(v)) => Vector3::new(v[0], v[1], v[2]) * scale,
        (None, None) => Vector3::zeros(),
    };
    let given: Vec<&str> =
        ["rotate_deg", "rotate", "rpy_deg", "rpy"].into_iter().filter(|k| tab.has(k)).collect();
    if given.len() > 1 {
        return Err(
            tab.err(given[1], format!("give only one of `{}` and `{}`", given[0], given[1]))
        );
    }
    let mut r = UnitQuaternion::identity();
    match given.first().copied() {
        Some(k @ ("rotate_deg" | "rotate")) => {
            let f = if k == "rotate_deg" { PI / 180.0 } else { 1.0 };
            let field = tab.field(k);
            let list = match tab.t.get(k) {
                Some(toml::Value::Array(a)) => a,
                _ => {
                    return Err(
                        tab.err(k, "expected a list of rotation vectors, e.g. [[0, 180, 0]]")
                    )
                }
            };
            if list.is_empty() {
                return Err(tab.err(
                    k,
                    "expected at least one rotation vector, e.g. [[0, 180, 0]] (leave the key \
                     out for no rotation)",
                ));
            }
            // One vector written without its brackets: `[180, 0, 90]` for `[[180, 0, 90]]`.
            if list.len() == 3 && list.iter().all(|v| v.is_integer() || v.is_float()) {
                let numbers: Vec<String> = list.iter().map(|v| v.to_string()).collect();
                let one = numbers.join(", ");
                return Err(tab.err(
                    k,
                    format!(
                        "expected a list of rotation vectors (axis × angle), found numbers: for \
                         one rotation write [[{one}]]; for roll, pitch and yaw angles use `{}`",
                        if k == "rotate_deg" { "rpy_deg" } else { "rpy" }
                    ),
                ));
            }
            for (i, v) in list.iter().enumerate() {
                let at = format!("{field}[{i}]");
                let x = numbers(tab.path, &at, v, Some(3))?;
                let axis = Vector3::new(x[0], x[1], x[2]);
                let degrees_key = (k == "rotate").then_some("rotate_deg");
                within_a_turn(tab.path, &at, axis.norm() * f, degrees_key)?;
                r *= UnitQuaternion::from_scaled_axis(axis * f);
            }
        }
        Some(k @ ("rpy_deg" | "rpy")) => {
            let f = if k == "rpy_deg" { PI / 180.0 } else { 1.0 };
            let x = tab.nums_opt(k, 3)?.unwrap_or_default();
            let largest = x.iter().fold(0.0, |m: f64, a| m.max(a.abs()));
            within_a_turn(tab.path, &tab.field(k), largest * f, (k == "rpy").then_some("rpy_deg"))?;
            r = UnitQuaternion::from_euler_angles(x[0] * f, x[1] * f, x[2] * f);
        }
        _ => {}
    }
    Ok(Isometry3::from_parts(Translation3::from(t), r))
}

/// The 8 corners of a box of size `s`, centred at the origin.
pub fn box_points(s: [f64; 3]) -> Vec<Point3<f64>> {
    let mut v = Vec::with_capacity(8);
    for i in 0..8 {
        let sx = if i & 1 == 0 { -0.5 } else { 0.5 };
        let sy = if i & 2 == 0 { -0.5 } else { 0.5 };
        let sz = if i & 4 == 0 { -0.5 } else { 0.5 };
        v.push(Point3::new(sx * s[0], sy * s[1], sz * s[2]));
    }
    v
}

/// Points of a faceted sphere of radius `r` (`n` segments around, `n/2` rings), centred at the
/// origin; all points lie on the sphere.
pub fn sphere_points(r: f64, n: usize) -> Vec<Point3<f64>> {
    capsule_points(r, 0.0, n)
}

/// Points of a faceted capsule along x: two hemispheres of radius `r` whose centres are
/// `length` apart, centred at the origin (`length = 0` is a sphere).
pub fn capsule_points(r: f64, length: f64, n: usize) -> Vec<Point3<f64>> {
    let n = n.max(4);
    let rings = (n / 2).max(2);
    let mut v =
        vec![Point3::new(-0.5 * length - r, 0.0, 0.0), Point3::new(0.5 * length + r, 0.0, 0.0)];
    for k in 1..rings {
        let phi = PI * k as f64 / rings as f64; // polar angle from −x
        let x = -r * phi.cos();
        let rr = r * phi.sin();
        // Rings on the −x half belong to the −x hemisphere, the others to the +x one; the
        // equator ring appears on both ends.
        let shifts: &[f64] = if 2 * k == rings && length > 0.0 {
            &[-0.5, 0.5]
        } else if 2 * k == rings {
            &[0.0]
        } else if 2 * k < rings {
            &[-0.5]
        } else {
            &[0.5]
        };
        for &s in shifts {
            for j in 0..n {
                let a = 2.0 * PI * j as f64 / n as f64;
                v.push(Point3::new(x + s * length, rr * a.cos(), rr * a.sin()));
            }
        }
    }
    v
}

/// Points of a faceted cylinder of radius `r` and length `length` along x, centred.
pub fn cylinder_points(r: f64, length: f64, n: usize) -> Vec<Point3<f64>> {
    let n = n.max(3);
    let mut v = Vec::with_capacity(2 * n);
    for s in [-0.5, 0.5] {
        for j in 0..n {
            let a = 2.0 * PI * j as f64 / n as f64;
            v.push(Point3::new(s * length, r * a.cos(), r * a.sin()));
        }
    }
    v
}

fn positive(tab: &Tab, key: &str, x: f64) -> Result<f64> {
    if x > 0.0 {
        Ok(x)
    } else {
        Err(tab.err(key, format!("expected a size > 0, found {x}")))
    }
}

/// The smallest link piece accepted: its bounding box at least this (m, a micrometre) long along
/// some axis. Anything smaller is a unit mistake, far below the contact threshold (objects have
/// the like limit, [`super::object::MIN_OBJECT_RADIUS`]).
pub const MIN_PIECE_SIZE: f64 = 1e-6;

/// A link piece longer than this (m) along some axis loads with a warning: a hand's links are
/// centimetres long, so this is most likely a hand file in mm without `length_unit = "mm"` (as
/// [`super::object::LARGE_OBJECT_RADIUS`] is for objects).
pub const LARGE_PIECE_SIZE: f64 = 5.0;

/// The most vertices a link piece's mesh may have: the piece is their convex hull, whose
/// construction grows faster than the count (90 000 points take about 1 s, a million over 2
/// minutes), and a link needs far fewer.
pub const MAX_PIECE_POINTS: usize = 100_000;

/// Where a hand file's pieces come from: its length unit (metres per file unit) and directory
/// (mesh paths are relative to it), and the warnings of the mesh files the pieces name (an OBJ
/// line the reader skipped), each naming the field and the mesh file.
pub(crate) struct PieceSource<'a> {
    /// Metres per unit of the hand file.
    pub scale: f64,
    /// The hand file's directory.
    pub dir: &'a Path,
    /// The mesh files' warnings so far.
    pub warnings: Vec<String>,
    /// The mesh files read so far.
    pub mesh_files: Vec<PathBuf>,
}

/// Reads one convex piece: exactly one shape key (`box = [x, y, z]`, `sphere = r`,
/// `cylinder = [r, length]`, `capsule = [r, length]` (both along x), `mesh = "file"` (its convex
/// hull, in the hand file's length unit), `points = [[x, y, z], …]` (their convex hull)), plus an
/// optional pose and `segments` (facets around a round shape).
pub(crate) fn read_piece(tab: &Tab, source: &mut PieceSource) -> Result<ConvexPiece> {
    let scale = source.scale;
    let mut allowed: Vec<&str> = SHAPE_KEYS.to_vec();
    allowed.extend_from_slice(POSE_KEYS);
    allowed.push("segments");
    tab.check_keys(&allowed)?;
    let shapes: Vec<&str> = SHAPE_KEYS.iter().copied().filter(|k| tab.has(k)).collect();
    let key = match shapes.as_slice() {
        [k] => *k,
        [] => {
            return Err(tab.err(
                "box",
                format!("missing geometry; expected one of: {}", SHAPE_KEYS.join(", ")),
            ))
        }
        [a, b, ..] => {
            return Err(tab.err(b, format!("give only one shape per piece (found `{a}` and `{b}`)")))
        }
    };
    if tab.has("segments") && !matches!(key, "sphere" | "cylinder" | "capsule") {
        return Err(tab.err(
            "segments",
            format!("a `{key}` piece has no round part to facet; `segments` is for a sphere, cylinder or capsule"),
        ));
    }
    let segments = match tab.num_opt("segments")? {
        None => DEFAULT_SEGMENTS,
        Some(s) if (3.0..=256.0).contains(&s) && s.fract() == 0.0 => s as usize,
        Some(s) => {
            return Err(
                tab.err("segments", format!("expected a whole number from 3 to 256, found {s}"))
            )
        }
    };
    // What the points are, for an error: a mesh's vertices are named with the file.
    let mut points_are = "the points".to_string();
    let points: Vec<Point3<f64>> = match key {
        "box" => {
            let s = tab.nums_opt("box", 3)?.unwrap_or_default();
            for &x in &s {
                positive(tab, "box", x)?;
            }
            box_points([s[0] * scale, s[1] * scale, s[2] * scale])
        }
        "sphere" => {
            let r = positive(tab, "sphere", tab.num_req("sphere")?)?;
            sphere_points(r * scale, segments)
        }
        "cylinder" | "capsule" => {
            let s = tab.nums_opt(key, 2)?.unwrap_or_default();
            let r = positive(tab, key, s[0])? * scale;
            if key == "cylinder" {
                cylinder_points(r, positive(tab, key, s[1])? * scale, segments)
            } else {
                if s[1] < 0.0 {
                    return Err(tab.err(key, format!("expected a length ≥ 0, found {}", s[1])));
                }
                capsule_points(r, s[1] * scale, segments)
            }
        }
        "mesh" => {
            let file = source.dir.join(tab.str_req("mesh")?);
            let m = super::mesh_io::read_mesh(&file)
                .map_err(|e| e.referred_from(tab.path, tab.field("mesh")))?;
            if !source.mesh_files.contains(&file) {
                source.mesh_files.push(file.clone());
            }
            let (field, shown) = (tab.field("mesh"), file.display());
            if m.vertices.len() > MAX_PIECE_POINTS {
                return Err(tab.err(
                    "mesh",
                    format!(
                        "{shown}: {} vertices; a link piece is their convex hull, so give at most \
                         {MAX_PIECE_POINTS} (its hull, or a decimated mesh)",
                        m.vertices.len()
                    ),
                ));
            }
            // The reader's first note (a line it skipped) goes into an error too: a file of
            // junk lines had read as "its 0 vertices do not span a solid".
            let note = m.warnings.first().map(|w| format!(" (note: {w})")).unwrap_or_default();
            if m.vertices.is_empty() {
                return Err(tab.err("mesh", format!("{shown}: no vertices were read{note}")));
            }
            let vertices = crate::text::count(m.vertices.len(), "vertex", "vertices");
            points_are = format!("{shown}: its {vertices}{note}");
            source.warnings.extend(m.warnings.iter().map(|w| format!("{field}: {shown}: {w}")));
            m.vertices.iter().map(|p| Point3::from(p.coords * scale)).collect()
        }
        _ => {
            let list = match tab.t.get("points") {
                Some(toml::Value::Array(a)) => a,
                _ => return Err(tab.err("points", "expected a list of points [[x, y, z], …]")),
            };
            let field = tab.field("points");
            let mut pts = Vec::new();
            for (i, v) in list.iter().enumerate() {
                let x = numbers(tab.path, &format!("{field}[{i}]"), v, Some(3))?;
                pts.push(Point3::new(x[0], x[1], x[2]) * scale);
            }
            pts
        }
    };
    let local = read_pose(tab, scale)?;
    let shape = solid_hull(&points).ok_or_else(|| {
        tab.err(
            key,
            format!(
                "{points_are} do not span a solid (their convex hull is flat or empty; the hull \
                 flattens a piece thinner than about 5e-4 of its largest size)"
            ),
        )
    })?;
    let aabb = shape.local_aabb();
    let across = (aabb.maxs - aabb.mins).max();
    if across < MIN_PIECE_SIZE {
        return Err(tab.err(
            key,
            format!(
                "the piece is {} m across, less than {MIN_PIECE_SIZE:e} m (is `length_unit` \
                 right?)",
                crate::error::shown(across)
            ),
        ));
    }
    if across > LARGE_PIECE_SIZE {
        source.warnings.push(format!(
            "{}: the piece is {} m across, more than a hand's link (is `length_unit` right?)",
            tab.field(key),
            crate::error::shown(across)
        ));
    }
    Ok(ConvexPiece { local, shape })
}

/// The convex hull of `points` as a [`ConvexPolyhedron`], or `None` when the points do not span
/// a solid (parry accepts a flat set and returns a two-faced "polyhedron"; we do not).
pub fn solid_hull(points: &[Point3<f64>]) -> Option<ConvexPolyhedron> {
    let (v, t) = parry3d_f64::transformation::try_convex_hull(points).ok()?;
    let mut lo = v.first()?.coords;
    let mut hi = lo;
    for p in &v {
        lo = lo.inf(&p.coords);
        hi = hi.sup(&p.coords);
    }
    let diag = (hi - lo).norm();
    let c = Point3::from((lo + hi) / 2.0);
    let volume: f64 = t
        .iter()
        .map(|f| {
            let (a, b, d) = (v[f[0] as usize] - c, v[f[1] as usize] - c, v[f[2] as usize] - c);
            a.dot(&b.cross(&d)) / 6.0
        })
        .sum();
    if diag.is_nan() || diag <= 0.0 || volume.abs() <= 1e-9 * diag * diag * diag {
        return None;
    }
    ConvexPolyhedron::from_convex_mesh(v, &t)
}

/// A UV sphere of `radius` about `centre` with `lat` latitude bands and `lon` longitudes:
/// vertices and outward-oriented triangles, 2·lon·(lat − 1) of them (a test and benchmark mesh
/// of any size). Fewer than 2 bands or 3 longitudes count as that many.
pub fn uv_sphere(
    centre: Point3<f64>,
    radius: f64,
    lat: usize,
    lon: usize,
) -> (Vec<Point3<f64>>, Vec<[u32; 3]>) {
    let (lat, lon) = (lat.max(2), lon.max(3));
    let mut v = vec![centre + Vector3::z() * radius];
    for i in 1..lat {
        let th = std::f64::consts::PI * i as f64 / lat as f64;
        for j in 0..lon {
            let ph = 2.0 * std::f64::consts::PI * j as f64 / lon as f64;
            v.push(
                centre + radius * Vector3::new(th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos()),
            );
        }
    }
    v.push(centre - Vector3::z() * radius);
    let ring = |i: usize, j: usize| (1 + (i - 1) * lon + j % lon) as u32;
    let bottom = (v.len() - 1) as u32;
    let mut t = Vec::new();
    for j in 0..lon {
        t.push([0, ring(1, j), ring(1, j + 1)]);
        t.push([bottom, ring(lat - 1, j + 1), ring(lat - 1, j)]);
    }
    for i in 1..lat - 1 {
        for j in 0..lon {
            t.push([ring(i, j), ring(i + 1, j), ring(i + 1, j + 1)]);
            t.push([ring(i, j), ring(i + 1, j + 1), ring(i, j + 1)]);
        }
    }
    (v, t)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pose(text: &str) -> Isometry3<f64> {
        let t: toml::Table = text.parse().unwrap();
        read_pose(&Tab { t: &t, at: "base", path: Path::new("t.toml") }, 0.001).unwrap()
    }

    #[test]
    fn rotations_compose_intrinsically() {
        // −90° about y, then −90° about the new z: x ↦ −y, y ↦ z (the Barrett F3 base).
        let p = pose("translation = [0, -50, -1]\nrotate_deg = [[0, -90, 0], [0, 0, -90]]");
        assert!((p.rotation * Vector3::x() + Vector3::y()).norm() < 1e-12);
        assert!((p.rotation * Vector3::y() - Vector3::z()).norm() < 1e-12);
        assert!((p.translation.vector - Vector3::new(0.0, -0.05, -0.001)).norm() < 1e-15);
        // rpy: R = Rz(yaw)·Ry(pitch)·Rx(roll); yaw 90° maps x to y.
        let p = pose("rpy_deg = [0, 0, 90]");
        assert!((p.rotation * Vector3::x() - Vector3::y()).norm() < 1e-12);
        let t: toml::Table = "rpy_deg = [0, 0, 90]\nrotate_deg = [[0, 0, 90]]".parse().unwrap();
        let e = read_pose(&Tab { t: &t, at: "base", path: Path::new("t.toml") }, 1.0).unwrap_err();
        assert!(e.to_string().contains("only one"), "{e}");
    }

    #[test]
    fn round_primitives_have_the_right_extent() {
        let c = capsule_points(1.0, 4.0, 12);
        let xs = c.iter().map(|p| p.x);
        assert_eq!(xs.clone().fold(f64::INFINITY, f64::min), -3.0);
        assert_eq!(xs.fold(f64::NEG_INFINITY, f64::max), 3.0);
        assert!(c.iter().all(|p| {
            let q = Vector3::new(p.x - p.x.clamp(-2.0, 2.0), p.y, p.z);
            (q.norm() - 1.0).abs() < 1e-12
        }));
        let s = sphere_points(2.0, 16);
        assert!(s.iter().all(|p| (p.coords.norm() - 2.0).abs() < 1e-12));
        assert!(solid_hull(&s).is_some());
        assert!(solid_hull(&cylinder_points(1.0, 2.0, 8)).is_some());
        let flat: Vec<Point3<f64>> = box_points([1.0, 1.0, 0.0]);
        assert!(solid_hull(&flat).is_none());
    }
}
