//! Reading triangle meshes: Wavefront OBJ (via `tobj`, after our own scan that names bad lines
//! and warns of lines it would skip), STL ASCII (via `stl_io`, after a scan of its `vertex`
//! lines) and binary (our own reader), and OFF (our own parser). All give vertices and triangle
//! indices in the file's own units; polygons are fan-triangulated and exactly coincident
//! vertices are welded.

use std::collections::HashMap;
use std::path::Path;

use nalgebra::Point3;

use crate::model::fields::within_magnitude;
use crate::{Error, Result};

/// A triangle mesh as read from a file, in the file's units.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RawMesh {
    /// Vertex positions.
    pub vertices: Vec<Point3<f64>>,
    /// Triangles as indices into `vertices`.
    pub triangles: Vec<[u32; 3]>,
    /// Things the reader skipped that the user should know (an OBJ line it does not know).
    pub warnings: Vec<String>,
}

impl RawMesh {
    /// Merges vertices with identical coordinates (as STL files and multi-group OBJ files
    /// repeat them), keeping the first occurrence's order.
    pub fn weld(&mut self) {
        let mut map: HashMap<[u64; 3], u32> = HashMap::new();
        let mut remap = Vec::with_capacity(self.vertices.len());
        let mut out = Vec::new();
        for p in &self.vertices {
            // +0.0 so that -0.0 and 0.0 weld together.
            let k = [(p.x + 0.0).to_bits(), (p.y + 0.0).to_bits(), (p.z + 0.0).to_bits()];
            let idx = *map.entry(k).or_insert_with(|| {
                out.push(*p);
                (out.len() - 1) as u32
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
    // (The readers number vertices differently from the file, so no number is given here.)
    for p in &mesh.vertices {
        let shown = crate::error::shown;
        let at = || format!("({}, {}, {})", shown(p.x), shown(p.y), shown(p.z));
        if !(p.x.is_finite() && p.y.is_finite() && p.z.is_finite()) {
            return Err(Error::syntax(path, format!("a vertex is not finite: {}", at())));
        }
        within_magnitude(p.coords.amax())
            .map_err(|m| Error::syntax(path, format!("vertex {}: coordinates {m}", at())))?;
    }
    mesh.weld();
    Ok(mesh)
}

/// Reads a Wavefront OBJ file (all its groups, polygons triangulated).
pub fn read_obj(path: &Path) -> Result<RawMesh> {
    let text = without_comments(&crate::error::read_text(path)?);
    // tobj numbers the vertices the faces use, not the file's, and its errors name no line:
    // the lines it would misread are found here first.
    let skipped = obj_unknown_lines(&text);
    if let Some((line, problem)) = obj_problem(&text) {
        let note = skipped.first().map_or(String::new(), |w| format!(" (note: {w})"));
        return Err(Error::syntax(path, format!("line {line}: {problem}{note}")));
    }
    let opts = tobj::LoadOptions { triangulate: true, ..Default::default() };
    let mut reader = std::io::BufReader::new(text.as_bytes());
    let loaded = tobj::load_obj_buf(&mut reader, &opts, |_| Err(tobj::LoadError::OpenFileFailed));
    let (models, _) =
        loaded.map_err(|e| Error::syntax(path, format!("not a valid OBJ file: {e}")))?;
    let mut mesh = RawMesh { warnings: skipped, ..RawMesh::default() };
    for m in models {
        let base = mesh.vertices.len() as u64;
        let pos = &m.mesh.positions;
        for c in pos.chunks_exact(3) {
            mesh.vertices.push(Point3::new(c[0], c[1], c[2]));
        }
        let n = (pos.len() / 3) as u64;
        for t in m.mesh.indices.chunks_exact(3) {
            if t.iter().any(|&i| i as u64 >= n) {
                return Err(Error::syntax(path, "a face refers to a vertex that does not exist"));
            }
            let ix = |i: u32| (base + i as u64) as u32;
            mesh.triangles.push([ix(t[0]), ix(t[1]), ix(t[2])]);
        }
    }
    Ok(mesh)
}

/// An OBJ text with each line cut at its `#` (a comment may follow a statement, as in
/// `f 1 2 3 # lid`, which tobj would read as a face with a bad vertex number) and without a
/// byte-order mark. Line numbers are unchanged.
fn without_comments(text: &str) -> String {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    text.lines().map(|line| line.split('#').next().unwrap_or("")).collect::<Vec<_>>().join("\n")
}

/// The first `v` or `f` line of an OBJ text that is wrong, with its number (from 1) and what is
/// wrong: a vertex without three numbers, with a coordinate that is not finite or is out of
/// range, or a face with fewer than three vertex numbers or one that is 0, not a number or
/// beyond the file's vertex count.
fn obj_problem(text: &str) -> Option<(usize, String)> {
    let vertices = text.lines().filter(|l| l.split_whitespace().next() == Some("v")).count();
    let found = |line: &str| format!("found `{}`", line.trim());
    for (i, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        let problem = match words.next() {
            Some("v") => {
                let coords: Option<Vec<f64>> = words.take(3).map(|w| w.parse().ok()).collect();
                match coords {
                    Some(c) if c.len() == 3 && c.iter().all(|x| x.is_finite()) => {
                        c.iter().find_map(|&x| within_magnitude(x).err())
                    }
                    Some(c) if c.len() == 3 => {
                        Some(format!("expected finite coordinates, {}", found(line)))
                    }
                    _ => Some(format!("expected `v x y z` with three numbers, {}", found(line))),
                }
            }
            Some("f") => {
                let corners: Vec<Option<i64>> =
                    words.map(|w| w.split('/').next().unwrap_or("").parse().ok()).collect();
                let bad = |k: &Option<i64>| {
                    k.is_none_or(|k| k == 0 || k.unsigned_abs() as usize > vertices)
                };
                (corners.len() < 3 || corners.iter().any(bad)).then(|| {
                    format!(
                        "expected a face of three or more vertex numbers from 1 to {vertices}, {}",
                        found(line)
                    )
                })
            }
            _ => None,
        };
        if let Some(problem) = problem {
            return Some((i + 1, problem));
        }
    }
    None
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

/// A warning for the lines of an OBJ text that start with no OBJ statement (a typo such as `vv`
/// loses a vertex without one): how many, and the first, with its number (from 1).
fn obj_unknown_lines(text: &str) -> Vec<String> {
    let unknown: Vec<(usize, &str)> = text
        .lines()
        .enumerate()
        .filter(|(_, l)| {
            l.split_whitespace().next().is_some_and(|word| !OBJ_STATEMENTS.contains(&word))
        })
        .collect();
    let Some(&(first, line)) = unknown.first() else { return Vec::new() };
    let more = match unknown.len() {
        1 => String::new(),
        n => format!(" (and {} more such lines)", n - 1),
    };
    vec![format!(
        "line {}: `{}` is not an OBJ statement; the line was skipped{more}",
        first + 1,
        line.trim()
    )]
}

/// Reads an STL file, ASCII or binary. A file that starts with `solid` is ASCII, unless it has
/// exactly a binary STL's length for the triangle count in its bytes 80 to 83 and holds bytes
/// that are not text (some exporters start a binary header with `solid`). Binary files are read
/// here (an 80-byte header, a triangle count, 50 bytes per triangle); ASCII ones by `stl_io`,
/// after a scan that names the first malformed `vertex` line.
pub fn read_stl(path: &Path) -> Result<RawMesh> {
    let bytes = crate::error::read_bytes(path)?;
    // The triangle count a binary header declares (none in a file shorter than the header).
    let count = (bytes.len() >= 84)
        .then(|| u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as u64);
    let binary_length = count.is_some_and(|n| bytes.len() as u64 == 84 + 50 * n);
    let text = !bytes.iter().any(|&b| b < b' ' && !b.is_ascii_whitespace());
    if bytes.starts_with(b"solid") && (text || !binary_length) {
        return read_ascii_stl(path, &bytes);
    }
    let Some(count) = count else {
        return Err(Error::syntax(
            path,
            format!(
                "not a valid STL file: {} bytes, without a `solid` line and shorter than a binary STL's 84-byte header",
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
    for facet in bytes[84..needed as usize].chunks_exact(50) {
        // Skip the normal (12 bytes); three corners of three little-endian f32s each.
        let float = |k: usize| {
            let at = 12 + 4 * k;
            f32::from_le_bytes([facet[at], facet[at + 1], facet[at + 2], facet[at + 3]]) as f64
        };
        let first = mesh.vertices.len() as u32;
        for corner in 0..3 {
            let k = 3 * corner;
            mesh.vertices.push(Point3::new(float(k), float(k + 1), float(k + 2)));
        }
        mesh.triangles.push([first, first + 1, first + 2]);
    }
    Ok(mesh)
}

/// Reads an ASCII STL text: its first malformed `vertex` line (not three finite numbers) is an
/// error naming the line; the rest of the format is checked by `stl_io`.
fn read_ascii_stl(path: &Path, bytes: &[u8]) -> Result<RawMesh> {
    let text = String::from_utf8_lossy(bytes);
    for (i, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        if words.next() != Some("vertex") {
            continue;
        }
        let coords: Option<Vec<f64>> = words.map(|w| w.parse().ok()).collect();
        if !coords.is_some_and(|c| c.len() == 3 && c.iter().all(|x| x.is_finite())) {
            return Err(Error::syntax(
                path,
                format!(
                    "line {}: expected `vertex x y z` with three finite numbers, found `{}`",
                    i + 1,
                    line.trim()
                ),
            ));
        }
    }
    let mut cursor = std::io::Cursor::new(bytes);
    let stl = stl_io::read_stl(&mut cursor)
        .map_err(|e| Error::syntax(path, format!("not a valid STL file: {e}")))?;
    let vertices =
        stl.vertices.iter().map(|v| Point3::new(v[0] as f64, v[1] as f64, v[2] as f64)).collect();
    let n = stl.vertices.len();
    let mut triangles = Vec::with_capacity(stl.faces.len());
    for f in &stl.faces {
        if f.vertices.iter().any(|&i| i >= n) {
            return Err(Error::syntax(path, "a facet refers to a vertex that does not exist"));
        }
        triangles.push([f.vertices[0] as u32, f.vertices[1] as u32, f.vertices[2] as u32]);
    }
    Ok(RawMesh { vertices, triangles, warnings: Vec::new() })
}

/// Reads an OFF file: `OFF`, then `nv nf ne`, `nv` vertex lines `x y z`, `nf` face lines
/// `n i1 … in` (polygons are fan-triangulated). `#` starts a comment; extra colour columns are
/// ignored.
pub fn read_off(path: &Path) -> Result<RawMesh> {
    let text = crate::error::read_text(path)?;
    parse_off(path, &text)
}

/// Parses OFF text (see [`read_off`]); errors name `path` and the line.
pub fn parse_off(path: &Path, text: &str) -> Result<RawMesh> {
    let err = |line: usize, msg: String| Error::syntax(path, format!("line {line}: {msg}"));
    // Non-empty lines with comments stripped, with their 1-based line numbers.
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.split('#').next().unwrap_or("").trim()))
        .filter(|(_, l)| !l.is_empty());
    let Some((hl, header)) = lines.next() else {
        return Err(Error::syntax(path, "empty file; expected an `OFF` header"));
    };
    let mut words = header.split_whitespace();
    let magic = words.next().unwrap_or("");
    if !magic.ends_with("OFF") {
        return Err(err(hl, format!("expected the `OFF` header, found `{magic}`")));
    }
    if magic != "OFF" {
        return Err(err(hl, format!("`{magic}` files are not supported; expected plain `OFF`")));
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
    if counts.len() < 2 {
        return Err(err(cl, "expected the counts `vertices faces edges`".into()));
    }
    let parse_count = |s: &str| {
        s.parse::<usize>()
            .map_err(|_| err(cl, format!("expected a vertex or face count, found `{s}`")))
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
            return Err(err(l, format!("expected three coordinates `x y z`, found `{s}`")));
        }
        let mut c = [0.0; 3];
        for j in 0..3 {
            c[j] = xs[j]
                .parse::<f64>()
                .map_err(|_| err(l, format!("expected a number, found `{}`", xs[j])))?;
            if !c[j].is_finite() {
                return Err(err(l, format!("expected a finite coordinate, found `{}`", xs[j])));
            }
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
            .ok_or_else(|| err(l, format!("expected a face `n i1 … in`, found `{s}`")))?;
        if n < 3 || xs.len() - 1 < n {
            return Err(err(
                l,
                format!("expected a face of at least 3 vertex indices, found `{s}`"),
            ));
        }
        let mut idx = Vec::with_capacity(n);
        for w in &xs[1..=n] {
            let i = w
                .parse::<usize>()
                .map_err(|_| err(l, format!("expected a vertex index, found `{w}`")))?;
            if i >= nv {
                return Err(err(
                    l,
                    format!("vertex index {i} out of range (the file has {nv} vertices)"),
                ));
            }
            idx.push(i as u32);
        }
        for j in 1..n - 1 {
            mesh.triangles.push([idx[0], idx[j], idx[j + 1]]);
        }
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
        // A vertex count whose `n + 1` overflows (found by fuzzing; it once panicked).
        let huge = format!("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n{} 0 1 2\n", usize::MAX);
        let e = parse_off(p, &huge).unwrap_err().to_string();
        assert!(e.contains("line 6") && e.contains("at least 3 vertex indices"), "{e}");
    }

    /// OBJ coordinates keep f64 precision (tobj's `use_f64`; with f32, 1e20 read back as
    /// 1.0000000200408773e20 and a 0.1 mm part lost its last nanometres).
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
}
