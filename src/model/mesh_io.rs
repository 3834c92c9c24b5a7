//! Reading triangle meshes: Wavefront OBJ, OFF and STL (ASCII and binary), by our own readers,
//! whose errors name the line. All give every vertex of the file (a link piece is the convex
//! hull of them all, so a point cloud will do) and triangle indices, in the file's own units;
//! polygons are fan-triangulated and vertices within a billionth of the mesh's size welded
//! ([`RawMesh::weld`]). An object drops the vertices no triangle uses
//! ([`RawMesh::drop_unused_vertices`]).

use std::collections::HashMap;
use std::path::Path;

use nalgebra::Point3;

use crate::error::quoted;
use crate::model::fields::finite_magnitude;
use crate::text::{count, were};
use crate::{Error, Result};

/// A triangle mesh as read from a file, in the file's units.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RawMesh {
    /// Vertex positions.
    pub vertices: Vec<Point3<f64>>,
    /// Triangles as indices into `vertices`.
    pub triangles: Vec<[u32; 3]>,
    /// Things the reader skipped that the user should know (an OBJ line it does not know, the
    /// bytes after a binary STL's declared triangles, …).
    pub warnings: Vec<String>,
}

impl RawMesh {
    /// Removes the vertices that no triangle uses, keeping the others' order, and returns how
    /// many there were: an object is its surface, and a stray vertex would widen its bounds.
    pub fn drop_unused_vertices(&mut self) -> usize {
        let mut used = vec![false; self.vertices.len()];
        for &i in self.triangles.iter().flatten() {
            used[i as usize] = true;
        }
        let mut remap = vec![0; self.vertices.len()];
        let mut kept = Vec::with_capacity(self.vertices.len());
        for (i, p) in self.vertices.iter().enumerate() {
            if used[i] {
                remap[i] = kept.len() as u32;
                kept.push(*p);
            }
        }
        for i in self.triangles.iter_mut().flatten() {
            *i = remap[*i as usize];
        }
        let dropped = self.vertices.len() - kept.len();
        self.vertices = kept;
        dropped
    }

    /// Merges each vertex into an earlier one within [`WELD_TOLERANCE`] of the mesh's size (per
    /// coordinate): the copies STL files and multi-group OBJ files repeat, and the near copies
    /// a generator's rounding leaves (a sphere's pole at sin π ≈ 1e-16 from the axis), which
    /// would otherwise open the surface. Keeps the first occurrence's order.
    pub fn weld(&mut self) {
        let Some(first) = self.vertices.first() else { return };
        let (lo, hi) = self.vertices.iter().fold((first.coords, first.coords), |(lo, hi), p| {
            (lo.inf(&p.coords), hi.sup(&p.coords))
        });
        let tol = WELD_TOLERANCE * (hi - lo).norm();
        // Cells of the tolerance's size (one cell for a mesh of one point): a near copy lies in
        // its vertex's cell or a neighbouring one.
        let cell_size = if tol > 0.0 { tol } else { 1.0 };
        let cell = |p: &Point3<f64>| ((p.coords - lo) / cell_size).map(|x| x.floor() as i64);
        let mut cells: HashMap<[i64; 3], Vec<u32>> = HashMap::new();
        let mut remap = Vec::with_capacity(self.vertices.len());
        let mut out: Vec<Point3<f64>> = Vec::new();
        for p in &self.vertices {
            let c = cell(p);
            let near = (-1..=1)
                .flat_map(|i| (-1..=1).flat_map(move |j| (-1..=1).map(move |k| [i, j, k])))
                .filter_map(|[i, j, k]| cells.get(&[c.x + i, c.y + j, c.z + k]))
                .flatten()
                .copied()
                .filter(|&v| (out[v as usize] - p).amax() <= tol)
                .min();
            let idx = near.unwrap_or_else(|| {
                out.push(*p);
                let v = (out.len() - 1) as u32;
                cells.entry([c.x, c.y, c.z]).or_default().push(v);
                v
            });
            remap.push(idx);
        }
        for t in &mut self.triangles {
            for i in t.iter_mut() {
                *i = remap[*i as usize];
            }
        }
        self.vertices = out;
    }
}

/// Vertices closer than this fraction of a mesh's bounding-box diagonal (in every coordinate)
/// are one vertex: a billionth, far below any feature a hand can feel (1e-10 m on a 10 cm
/// object) and above the rounding of coordinates computed in double precision.
pub const WELD_TOLERANCE: f64 = 1e-9;

/// Reads a mesh, choosing the format by the extension (`.obj`, `.stl`, `.off`, any case).
pub fn read_mesh(path: &Path) -> Result<RawMesh> {
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    let mut mesh = match ext.as_str() {
        "obj" => read_obj(path)?,
        "stl" => read_stl(path)?,
        "off" => read_off(path)?,
        "" => {
            return Err(Error::syntax(
                path,
                "the file name has no extension; expected a .obj, .stl or .off file",
            ))
        }
        _ => {
            return Err(Error::syntax(
                path,
                format!("unknown mesh format `.{ext}`; expected a .obj, .stl or .off file"),
            ))
        }
    };
    // Every reader has checked each coordinate (finite, at most 1e9) at its line or triangle.
    mesh.weld();
    Ok(mesh)
}

/// The text of a mesh file as [`crate::error::lines_of`] gives it. Its statements are ASCII, so
/// a byte that is not UTF-8 (a Latin-1 `é` in a comment or a group name) is read as `�`.
fn mesh_text(path: &Path) -> Result<String> {
    Ok(crate::error::lines_of(&String::from_utf8_lossy(&crate::error::read_bytes(path)?)))
}

/// The triangles of a polygon (vertex indices in order, at least 3), fanned from its lowest index
/// so that a polygon listed twice from different starts (`f 1 2 3 4`, `f 3 4 1 2`) gives the same
/// triangles, which the mesh check then drops as repeats. A triangle is kept as written (the
/// check knows a triangle in any rotation).
fn fan(polygon: &[u32]) -> impl Iterator<Item = [u32; 3]> + '_ {
    let n = polygon.len();
    let start = if n > 3 { (0..n).min_by_key(|&k| polygon[k]).unwrap_or(0) } else { 0 };
    let at = move |j: usize| polygon[(start + j) % n];
    (1..n.saturating_sub(1)).map(move |j| [at(0), at(j), at(j + 1)])
}

/// Reads a Wavefront OBJ file (see [`parse_obj`]).
pub fn read_obj(path: &Path) -> Result<RawMesh> {
    parse_obj(path, &mesh_text(path)?)
}

/// Parses OBJ text: every `v` line is a vertex (`v x y z`, with an optional `w` or colour
/// `r g b`), in the file's order, and every `f` line a polygon of vertex numbers (1 for the
/// first `v` line; negative ones count back from the last vertex defined before the face;
/// `v/vt/vn` corners use their first number), fan-triangulated from its lowest vertex number. A `#` starts a comment, also
/// after a statement (`f 1 2 3 # lid`). The other OBJ statements (normals, texture
/// coordinates, groups, materials, …) are skipped; line, point and free-form elements (`l`, `p`,
/// `curv`, `curv2`, `surf`) with a warning, as they add no triangles; a line that starts with
/// no OBJ statement (a typo such as `vv`) with a warning naming it. A statement ending in `\`
/// goes on on the next line. Errors name `path` and the (first) line.
pub fn parse_obj(path: &Path, text: &str) -> Result<RawMesh> {
    let total = obj_statements(text).filter(|s| s.1.split_whitespace().next() == Some("v")).count();
    let mut mesh = RawMesh::default();
    // The lines that start with no OBJ statement: the first (its number and text), and how many.
    let mut unknown: (Option<(usize, String)>, usize) = (None, 0);
    let mut elements = 0;
    // The first vertex line with more than a vertex's numbers (read as its first three).
    let mut extra: Option<usize> = None;
    // A bad line's error notes the first line skipped before it (a misspelt `v` shifts the
    // vertex numbers after it).
    let err = |line: usize, msg: String, unknown: &(Option<(usize, String)>, usize)| {
        let note = match &unknown.0 {
            Some((l, skipped)) => format!(" (note: line {l}: `{}` was skipped)", quoted(skipped)),
            None => String::new(),
        };
        Error::syntax(path, format!("line {line}: {msg}{note}"))
    };
    for (i, statement) in obj_statements(text) {
        let statement = statement.as_ref();
        let mut words = statement.split_whitespace();
        let found = || format!("found `{}`", quoted(statement));
        match words.next() {
            None => {}
            Some("v") => {
                let numbers: Vec<&str> = words.collect();
                let c: Option<Vec<f64>> = numbers.iter().take(3).map(|w| w.parse().ok()).collect();
                let c = match c {
                    Some(c) if c.len() == 3 => c,
                    _ => {
                        let expected = "expected `v x y z`: three numbers (then an optional `w` \
                                        or colour `r g b`)";
                        return Err(err(i + 1, format!("{expected}, {}", found()), &unknown));
                    }
                };
                // What may follow: `w`, or a colour `r g b` (some exporters add an alpha).
                let rest_is_numbers = numbers[3..].iter().all(|w| w.parse::<f64>().is_ok());
                if !(rest_is_numbers && [0, 1, 3, 4].contains(&(numbers.len() - 3))) {
                    extra.get_or_insert(i + 1);
                }
                if let Some(m) = c.iter().find_map(|&x| finite_magnitude(x).err()) {
                    return Err(err(i + 1, format!("{m}, in `{}`", quoted(statement)), &unknown));
                }
                mesh.vertices.push(Point3::new(c[0], c[1], c[2]));
            }
            Some("f") => {
                let so_far = mesh.vertices.len() as i64;
                let corners: Option<Vec<u32>> = words
                    .map(|w| {
                        // `v`, `v/vt`, `v//vn` or `v/vt/vn`.
                        if w.split('/').count() > 3 {
                            return None;
                        }
                        let k: i64 = w.split('/').next()?.parse().ok()?;
                        let index = if k < 0 { so_far + k } else { k - 1 };
                        (k != 0 && index >= 0 && (index as usize) < total).then_some(index as u32)
                    })
                    .collect();
                match corners {
                    Some(c) if c.len() >= 3 => mesh.triangles.extend(fan(&c)),
                    _ if total == 0 => {
                        let msg = format!("a face, but the file has no `v` lines, {}", found());
                        return Err(err(i + 1, msg, &unknown));
                    }
                    _ => {
                        return Err(err(
                            i + 1,
                            format!(
                                "expected a face of three or more vertex numbers from 1 to \
                                 {total}{}, {}",
                                match so_far {
                                    0 => String::new(),
                                    n => format!(" (or from −1 back to −{n})"),
                                },
                                found()
                            ),
                            &unknown,
                        ))
                    }
                }
            }
            Some("l" | "p" | "curv" | "curv2" | "surf") => elements += 1,
            Some(word) if OBJ_STATEMENTS.contains(&word) => {}
            Some(_) => {
                unknown.0.get_or_insert_with(|| (i + 1, statement.to_string()));
                unknown.1 += 1;
            }
        }
    }
    if elements > 0 {
        mesh.warnings.push(format!(
            "{} (`l`, `p`, `curv`, `curv2`, `surf`) {} skipped: only faces (`f`) make the \
             surface",
            count(
                elements,
                "line, point, curve or surface element",
                "line, point, curve or surface elements"
            ),
            were(elements)
        ));
    }
    if let Some(line) = extra {
        mesh.warnings.push(format!(
            "line {line}: a vertex with more than `x y z` and an optional `w` or colour `r g b`; \
             its first three numbers were read (and so on other such lines)"
        ));
    }
    if let (Some((first, line)), count) = &unknown {
        let more = match count {
            1 => String::new(),
            n => format!(" (and {} more such lines)", n - 1),
        };
        mesh.warnings.push(format!(
            "line {first}: `{}` is not an OBJ statement; the line was skipped{more}",
            quoted(line)
        ));
    }
    Ok(mesh)
}

/// The statements of OBJ text, each with its (0-based) line number and without its comment: a
/// statement that ends in a backslash goes on on the next line (the backslash read as a space),
/// and is numbered by its first line. A comment (after `#`) ends the statement: a backslash at the
/// end of a comment continues nothing.
fn obj_statements(text: &str) -> impl Iterator<Item = (usize, std::borrow::Cow<'_, str>)> {
    // A line's statement, and whether it goes on on the next line.
    fn split(line: &str) -> (&str, bool) {
        match line.split_once('#') {
            Some((statement, _)) => (statement, false),
            None => match line.trim_end().strip_suffix('\\') {
                Some(statement) => (statement, true),
                None => (line, false),
            },
        }
    }
    let mut lines = text.lines().enumerate();
    std::iter::from_fn(move || {
        let (first, line) = lines.next()?;
        let (statement, mut goes_on) = split(line);
        let mut joined = std::borrow::Cow::Borrowed(statement);
        while goes_on {
            let Some((_, next)) = lines.next() else { break };
            let (more, on) = split(next);
            let joined = joined.to_mut();
            joined.push(' ');
            joined.push_str(more);
            goes_on = on;
        }
        Some((first, joined))
    })
}

/// The statements of the OBJ format (vertex data, elements, grouping, display and free-form
/// geometry): a line that starts with anything else is skipped by the reader.
const OBJ_STATEMENTS: [&str; 37] = [
    "v",
    "vt",
    "vn",
    "vp",
    "f",
    "l",
    "p",
    "o",
    "g",
    "s",
    "mg",
    "usemtl",
    "mtllib",
    "cstype",
    "deg",
    "bmat",
    "step",
    "curv",
    "curv2",
    "surf",
    "parm",
    "trim",
    "hole",
    "scrv",
    "sp",
    "end",
    "con",
    "bevel",
    "c_interp",
    "d_interp",
    "lod",
    "usemap",
    "maplib",
    "shadow_obj",
    "trace_obj",
    "ctech",
    "stech",
];

/// Reads an STL file, ASCII or binary. A file of text (no control bytes but whitespace, after a
/// byte-order mark) is ASCII, whatever its first word. Any other is binary when it is long
/// enough for the triangle count in its bytes 80 to 83 (some exporters start a binary header
/// with `solid`; a binary STL's count and attribute bytes are not text), else ASCII if it starts
/// with `solid` (text with a stray control byte, such as a DOS end-of-file mark; one that reads
/// as text without a triangle is reported as a binary file with a wrong count). Binary files
/// are read here (an 80-byte header, a triangle count, 50 bytes per triangle; bytes after the
/// declared triangles are ignored with a warning), ASCII ones by `read_ascii_stl`.
pub fn read_stl(path: &Path) -> Result<RawMesh> {
    let bytes = crate::error::read_bytes(path)?;
    let body = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(&bytes);
    if body.is_empty() {
        return Err(Error::syntax(path, "empty file; expected an ASCII or binary STL mesh"));
    }
    if !body.iter().any(|&b| b < b' ' && !b.is_ascii_whitespace()) {
        return read_ascii_stl(path, body);
    }
    // The triangle count a binary header declares (none in a file shorter than the header).
    let count = (bytes.len() >= 84)
        .then(|| u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as u64);
    let fits = count.is_some_and(|n| bytes.len() as u64 >= 84 + 50 * n);
    if !fits && body.get(..5).is_some_and(|b| b.eq_ignore_ascii_case(b"solid")) {
        let ascii = read_ascii_stl(path, body);
        // Read as text without an error but without a triangle: most likely a binary file
        // whose header starts with `solid` and whose count is wrong, which is what to say.
        let no_triangles = ascii.as_ref().is_ok_and(|m| m.triangles.is_empty());
        if let (true, Some(n)) = (no_triangles, count) {
            return Err(Error::syntax(
                path,
                format!(
                    "not a valid STL file: it starts with `solid` but is not text, and as a \
                     binary STL its header declares {n} triangles ({} bytes), but the file has {} \
                     bytes",
                    84 + 50 * n,
                    bytes.len()
                ),
            ));
        }
        return ascii;
    }
    let Some(count) = count else {
        return Err(Error::syntax(
            path,
            format!(
                "not a valid STL file: {} bytes, not text and shorter than a binary STL's 84-byte header",
                bytes.len()
            ),
        ));
    };
    let needed = 84 + 50 * count;
    if (bytes.len() as u64) < needed {
        return Err(Error::syntax(
            path,
            format!(
                "not a valid STL file: as a binary STL its header declares {count} triangles ({needed} bytes), but the file has {} bytes",
                bytes.len()
            ),
        ));
    }
    let mut mesh = RawMesh::default();
    for (k, facet) in bytes[84..needed as usize].chunks_exact(50).enumerate() {
        // Skip the normal (12 bytes); three corners of three little-endian f32s each.
        let float = |k: usize| {
            let at = 12 + 4 * k;
            f32::from_le_bytes([facet[at], facet[at + 1], facet[at + 2], facet[at + 3]]) as f64
        };
        let first = mesh.vertices.len() as u32;
        for corner in 0..3 {
            let at = 3 * corner;
            let p = Point3::new(float(at), float(at + 1), float(at + 2));
            if let Some(m) = p.iter().find_map(|&x| finite_magnitude(x).err()) {
                return Err(Error::syntax(
                    path,
                    format!("triangle {} (of {count}), corner {}: {m}", k + 1, corner + 1),
                ));
            }
            mesh.vertices.push(p);
        }
        mesh.triangles.push([first, first + 1, first + 2]);
    }
    if bytes.len() as u64 > needed {
        mesh.warnings.push(format!(
            "{} bytes after the {count} triangles the binary header declares were ignored (is \
             the count in bytes 80 to 83 right?)",
            bytes.len() as u64 - needed
        ));
    }
    Ok(mesh)
}

/// Reads an ASCII STL text: `solid [name]`, then facets (`facet normal …`, `outer loop`, three
/// `vertex x y z` lines, `endloop`, `endfacet`), then `endsolid [name]`; keywords in any case,
/// and any number of solids (all are read). Coordinates are single-precision numbers, as STL
/// defines them (and as the binary form stores them); the facet normals are not used (the
/// triangles' winding orients them). Errors name the line.
fn read_ascii_stl(path: &Path, bytes: &[u8]) -> Result<RawMesh> {
    let text = crate::error::lines_of(&String::from_utf8_lossy(bytes));
    let err = |line: usize, msg: String| Error::syntax(path, format!("line {line}: {msg}"));
    let mut mesh = RawMesh::default();
    // The open facet: its first line and the corners read so far.
    let mut facet: Option<(usize, Vec<Point3<f64>>)> = None;
    for (i, line) in text.lines().enumerate() {
        // A line of control bytes alone (a DOS end-of-file mark, padding) is blank.
        let line = line.trim_matches(|c: char| c.is_whitespace() || c.is_control());
        let mut words = line.split_whitespace();
        let Some(keyword) = words.next() else { continue };
        let found = || format!("found `{}`", quoted(line));
        match (keyword.to_ascii_lowercase().as_str(), &mut facet) {
            ("facet", None) => facet = Some((i + 1, Vec::new())),
            ("vertex", Some((start, corners))) if corners.len() == 3 => {
                let msg = format!("a fourth vertex in the facet that starts at line {start}");
                return Err(err(i + 1, format!("{msg}; expected 3 (a triangle), {}", found())));
            }
            ("vertex", Some((_, corners))) => {
                let coords: Option<Vec<f32>> = words.map(|w| w.parse().ok()).collect();
                match coords {
                    Some(c) if c.len() == 3 && c.iter().all(|x| x.is_finite()) => {
                        if let Some(m) = c.iter().find_map(|&x| finite_magnitude(x as f64).err()) {
                            return Err(err(i + 1, format!("{m}, in `{}`", quoted(line))));
                        }
                        corners.push(Point3::new(c[0] as f64, c[1] as f64, c[2] as f64))
                    }
                    _ => {
                        return Err(err(
                            i + 1,
                            format!(
                                "expected `vertex x y z` with three finite numbers (single \
                                 precision, below about 3.4e38), {}",
                                found()
                            ),
                        ))
                    }
                }
            }
            ("outer" | "endloop", Some(_)) => {}
            ("endfacet", Some((start, corners))) => {
                if corners.len() != 3 {
                    let n = corners.len();
                    let msg = format!("the facet that starts at line {start} has {n} vertices");
                    return Err(err(i + 1, format!("{msg}; expected 3")));
                }
                let first = mesh.vertices.len() as u32;
                mesh.vertices.append(corners);
                mesh.triangles.push([first, first + 1, first + 2]);
                facet = None;
            }
            ("solid" | "endsolid", None) => {}
            (_, Some((start, _))) => {
                return Err(err(
                    i + 1,
                    format!(
                        "expected `outer loop`, `vertex x y z`, `endloop` or `endfacet` in the \
                         facet that starts at line {start}, {}",
                        found()
                    ),
                ))
            }
            (_, None) => {
                return Err(err(
                    i + 1,
                    format!("expected `facet normal …`, `solid` or `endsolid`, {}", found()),
                ))
            }
        }
    }
    if let Some((start, _)) = facet {
        return Err(Error::syntax(
            path,
            format!("the file ends in the facet that starts at line {start}; expected `endfacet`"),
        ));
    }
    Ok(mesh)
}

/// Reads an OFF file: `OFF`, then `nv nf ne`, `nv` vertex lines `x y z`, `nf` face lines
/// `n i1 … in` (polygons are fan-triangulated from their lowest index). `#` starts a comment; extra colour columns are
/// ignored.
pub fn read_off(path: &Path) -> Result<RawMesh> {
    parse_off(path, &mesh_text(path)?)
}

/// Parses OFF text (see [`read_off`]); errors name `path` and the line.
pub fn parse_off(path: &Path, text: &str) -> Result<RawMesh> {
    let err = |line: usize, msg: String| Error::syntax(path, format!("line {line}: {msg}"));
    // Non-empty lines with comments stripped, with their 1-based line numbers.
    let mut lines = text
        .lines()
        .enumerate()
        // A line of control bytes alone (a DOS end-of-file mark) is blank.
        .map(|(i, l)| {
            let statement = l.split('#').next().unwrap_or("");
            (i + 1, statement.trim_matches(|c: char| c.is_whitespace() || c.is_control()))
        })
        .filter(|(_, l)| !l.is_empty());
    let Some((hl, header)) = lines.next() else {
        return Err(Error::syntax(path, "empty file; expected an `OFF` header"));
    };
    let mut words = header.split_whitespace();
    let magic = words.next().unwrap_or("");
    if !magic.ends_with("OFF") {
        return Err(err(hl, format!("expected the `OFF` header, found `{}`", quoted(magic))));
    }
    if magic != "OFF" {
        let msg = format!("`{}` files are not supported; expected plain `OFF`", quoted(magic));
        return Err(err(hl, msg));
    }
    // The counts may follow the header on the same line.
    let rest: Vec<&str> = words.collect();
    let (cl, counts) = if rest.is_empty() {
        match lines.next() {
            Some((l, s)) => (l, s.split_whitespace().collect::<Vec<_>>()),
            None => return Err(err(hl, "expected the counts `vertices faces edges`".into())),
        }
    } else {
        (hl, rest)
    };
    if counts.len() < 2 || counts.len() > 3 {
        let found = format!("found `{}`", quoted(&counts.join(" ")));
        return Err(err(cl, format!("expected the counts `vertices faces edges`, {found}")));
    }
    let parse_count = |s: &str| {
        s.parse::<usize>()
            .map_err(|_| err(cl, format!("expected a vertex or face count, found `{}`", quoted(s))))
    };
    let nv = parse_count(counts[0])?;
    let nf = parse_count(counts[1])?;
    let mut mesh = RawMesh::default();
    for k in 0..nv {
        let Some((l, s)) = lines.next() else {
            return Err(Error::syntax(path, format!("end of file after {k} of {nv} vertices")));
        };
        let xs: Vec<&str> = s.split_whitespace().collect();
        if xs.len() < 3 {
            return Err(err(
                l,
                format!("expected three coordinates `x y z`, found `{}`", quoted(s)),
            ));
        }
        let mut c = [0.0; 3];
        for j in 0..3 {
            c[j] = xs[j]
                .parse::<f64>()
                .map_err(|_| err(l, format!("expected a number, found `{}`", quoted(xs[j]))))?;
            finite_magnitude(c[j]).map_err(|m| err(l, format!("{m}, in `{}`", quoted(s))))?;
        }
        mesh.vertices.push(Point3::new(c[0], c[1], c[2]));
    }
    for k in 0..nf {
        let Some((l, s)) = lines.next() else {
            return Err(Error::syntax(path, format!("end of file after {k} of {nf} faces")));
        };
        let xs: Vec<&str> = s.split_whitespace().collect();
        let n = xs
            .first()
            .and_then(|w| w.parse::<usize>().ok())
            .ok_or_else(|| err(l, format!("expected a face `n i1 … in`, found `{}`", quoted(s))))?;
        if n < 3 || xs.len() - 1 < n {
            return Err(err(
                l,
                format!("expected a face of at least 3 vertex indices, found `{}`", quoted(s)),
            ));
        }
        let mut idx = Vec::with_capacity(n);
        for w in &xs[1..=n] {
            let i = w
                .parse::<usize>()
                .map_err(|_| err(l, format!("expected a vertex index, found `{}`", quoted(w))))?;
            if i >= nv {
                return Err(err(
                    l,
                    format!("vertex index {i} out of range (the file has {nv} vertices)"),
                ));
            }
            idx.push(i as u32);
        }
        mesh.triangles.extend(fan(&idx));
    }
    if let Some((l, s)) = lines.next() {
        return Err(err(
            l,
            format!(
                "the header counts {nv} vertices and {nf} faces, but more lines follow \
                 (found `{}`); are the counts right?",
                quoted(s)
            ),
        ));
    }
    Ok(mesh)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn off_parses_quads_and_reports_lines() {
        let p = Path::new("t.off");
        let m = parse_off(p, "OFF\n# c\n4 1 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n").unwrap();
        assert_eq!(m.vertices.len(), 4);
        assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3]]);
        let e = parse_off(p, "OFF\n3 1 0\n0 0 0\n1 x 0\n0 1 0\n3 0 1 2\n").unwrap_err().to_string();
        assert!(e.contains("t.off") && e.contains("line 4"), "{e}");
        let e = parse_off(p, "OFF 3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n").unwrap_err().to_string();
        assert!(e.contains("line 5") && e.contains("out of range"), "{e}");
        // Counts followed by something else, and a coordinate beyond 1e9, at their lines.
        let e = parse_off(p, "OFF\n3 1 0 junk\n").unwrap_err().to_string();
        assert!(e.contains("line 2") && e.contains("`3 1 0 junk`"), "{e}");
        let e = parse_off(p, "OFF\n3 1 0\n0 0 0\n1e10 0 0\n0 1 0\n3 0 1 2\n").unwrap_err();
        assert!(e.to_string().contains("line 4") && e.to_string().contains("1e10"), "{e}");
        // Lines beyond the counts: a second part the header leaves out.
        let more = "OFF 3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 2 1 0\n";
        let e = parse_off(p, more).unwrap_err().to_string();
        assert!(e.contains("line 6") && e.contains("counts 3 vertices and 1 faces"), "{e}");
        // A vertex count whose `n + 1` overflows (found by fuzzing; it once panicked).
        let huge = format!("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n{} 0 1 2\n", usize::MAX);
        let e = parse_off(p, &huge).unwrap_err().to_string();
        assert!(e.contains("line 6") && e.contains("at least 3 vertex indices"), "{e}");
    }

    /// A statement ending in a backslash goes on on the next line and is numbered by its first;
    /// a comment's backslash continues nothing, and neither does a blank line.
    #[test]
    fn obj_statements_continue_after_a_backslash() {
        let p = Path::new("c.obj");
        let text = "v 0 0 0\nv 1 \\\n 0 0\nv 0 1 0 # a comment \\\nf 1 2 \\\n3\nf 1 2 \\\n 9\n";
        let e = parse_obj(p, text).unwrap_err().to_string();
        assert!(e.contains("line 7") && e.contains("found `f 1 2   9`"), "{e}");
        let m = parse_obj(p, &text[..text.find("f 1 2 \\\n 9").unwrap()]).unwrap();
        assert_eq!(m.vertices.len(), 3);
        assert_eq!(m.vertices[1], Point3::new(1.0, 0.0, 0.0));
        assert_eq!(m.triangles, vec![[0, 1, 2]]);
        let e = parse_obj(p, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 \\\n\n3\n").unwrap_err();
        assert!(e.to_string().contains("line 4"), "{e}");
    }

    /// OBJ coordinates keep f64 precision (with f32, 1e20 read back as 1.0000000200408773e20
    /// and a 0.1 mm part lost its last nanometres).
    #[test]
    fn obj_coordinates_keep_double_precision() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.obj");
        std::fs::write(&path, "v 0 0 0\nv 0.1000000001 0 0\nv 0 123456789.5 0\nf 1 2 3\n").unwrap();
        let m = read_obj(&path).unwrap();
        assert_eq!(m.vertices[1].x, 0.1000000001);
        assert_eq!(m.vertices[2].y, 123456789.5);
    }

    #[test]
    fn weld_merges_duplicates() {
        let mut m = RawMesh {
            vertices: vec![
                Point3::origin(),
                Point3::new(1.0, 0.0, 0.0),
                Point3::new(-0.0, 0.0, 0.0),
            ],
            triangles: vec![[0, 1, 2]],
            warnings: Vec::new(),
        };
        m.weld();
        assert_eq!(m.vertices.len(), 2);
        assert_eq!(m.triangles, vec![[0, 1, 0]]);
    }

    /// Vertices within 1e-9 of the mesh's size weld into the first of them, across cell
    /// boundaries too; ones just beyond stay apart.
    #[test]
    fn weld_merges_near_copies_within_the_tolerance() {
        let d = 1e-9 * 3f64.sqrt(); // 1e-9 of a unit cube's diagonal, per coordinate
        let mut m = RawMesh {
            vertices: vec![
                Point3::new(0.0, 0.0, 0.0),
                Point3::new(1.0, 1.0, 1.0),
                Point3::new(1e-16, -0.0, 1e-15),
                Point3::new(0.5, 0.5, 0.5),
                Point3::new(0.5 - 0.9 * d, 0.5 + 0.9 * d, 0.5),
                Point3::new(0.5 + 1.1 * d, 0.5, 0.5),
            ],
            triangles: vec![[0, 2, 3], [3, 4, 5]],
            warnings: Vec::new(),
        };
        m.weld();
        assert_eq!(m.vertices.len(), 4, "{:?}", m.vertices);
        assert_eq!(m.triangles, vec![[0, 0, 2], [2, 2, 3]]);
    }
}
