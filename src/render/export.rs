//! The scene for any 3-D viewer: binary glTF 2.0 (.glb) and Wavefront OBJ.
//!
//! Both write each [`Part`](super::scene::Part) as its own mesh (faces fanned into triangles in
//! the glb, kept as polygons in the OBJ) with flat normals; the glb also carries the scene's
//! segments (axes, worst-wrench arrows) as line primitives. Coordinates are the scene's (metres
//! for a grasp, in the object frame). The object frame is z-up, as robotics frames are, where
//! glTF's is y-up: the glb's mesh nodes hang from one root node, [`GLB_ROOT`], turned −90° about
//! x, so that a glTF viewer (Blender, three.js) shows +z up; the vertex data stay in the object
//! frame. The OBJ, which has no frame convention, holds the object frame as is.

use super::scene::Scene;
use serde_json::json;
use std::fmt::Write;

/// The name of the glb's root node, which turns the object frame's +z to glTF's +y.
pub const GLB_ROOT: &str = "object frame (z up)";

/// The glb magic (`glTF`).
pub const GLB_MAGIC: u32 = 0x4654_6C67;
/// The JSON chunk type.
pub const CHUNK_JSON: u32 = 0x4E4F_534A;
/// The binary chunk type.
pub const CHUNK_BIN: u32 = 0x004E_4942;

struct Buffer {
    bytes: Vec<u8>,
    views: Vec<serde_json::Value>,
    accessors: Vec<serde_json::Value>,
}

impl Buffer {
    /// Adds a float VEC3 accessor (with min/max) and returns its index.
    fn vec3(&mut self, data: &[[f32; 3]]) -> usize {
        while self.bytes.len() % 4 != 0 {
            self.bytes.push(0);
        }
        let offset = self.bytes.len();
        let mut lo = [f32::MAX; 3];
        let mut hi = [f32::MIN; 3];
        for v in data {
            for k in 0..3 {
                lo[k] = lo[k].min(v[k]);
                hi[k] = hi[k].max(v[k]);
                self.bytes.extend_from_slice(&v[k].to_le_bytes());
            }
        }
        self.views.push(json!({
            "buffer": 0, "byteOffset": offset, "byteLength": data.len() * 12, "target": 34962
        }));
        self.accessors.push(json!({
            "bufferView": self.views.len() - 1, "componentType": 5126, "count": data.len(),
            "type": "VEC3", "min": lo, "max": hi
        }));
        self.accessors.len() - 1
    }
}

/// The scene as a binary glTF 2.0 file.
pub fn to_glb(scene: &Scene) -> Vec<u8> {
    let mut buf = Buffer { bytes: Vec::new(), views: Vec::new(), accessors: Vec::new() };
    let mut materials = Vec::new();
    let mut meshes = Vec::new();
    let f = |p: &nalgebra::Point3<f64>| [p.x as f32, p.y as f32, p.z as f32];
    for part in &scene.parts {
        let mut pos = Vec::new();
        let mut nrm = Vec::new();
        for face in &part.faces {
            if face.len() < 3 {
                continue;
            }
            let mut n = nalgebra::Vector3::zeros();
            for k in 1..face.len() - 1 {
                n += (face[k] - face[0]).cross(&(face[k + 1] - face[0]));
            }
            let n = n.try_normalize(1e-300).unwrap_or_else(nalgebra::Vector3::z);
            let n = [n.x as f32, n.y as f32, n.z as f32];
            for k in 1..face.len() - 1 {
                for p in [&face[0], &face[k], &face[k + 1]] {
                    pos.push(f(p));
                    nrm.push(n);
                }
            }
        }
        if pos.is_empty() {
            continue;
        }
        let a_pos = buf.vec3(&pos);
        let a_nrm = buf.vec3(&nrm);
        let c = part.color;
        materials.push(json!({
            "name": part.name,
            "pbrMetallicRoughness": {
                "baseColorFactor": [c[0], c[1], c[2], c[3]],
                "metallicFactor": 0.0, "roughnessFactor": 0.8
            },
            "alphaMode": if c[3] < 1.0 { "BLEND" } else { "OPAQUE" },
            "doubleSided": true
        }));
        meshes.push(json!({
            "name": part.name,
            "primitives": [{
                "attributes": { "POSITION": a_pos, "NORMAL": a_nrm },
                "material": materials.len() - 1, "mode": 4
            }]
        }));
    }
    for (i, s) in scene.segments.iter().enumerate() {
        let a = buf.vec3(&[f(&s.a), f(&s.b)]);
        let c = s.color;
        let name = s.label.clone().unwrap_or_else(|| format!("segment {i}"));
        materials.push(json!({
            "name": name,
            "pbrMetallicRoughness": {
                "baseColorFactor": [c[0], c[1], c[2], 1.0],
                "metallicFactor": 0.0, "roughnessFactor": 0.8
            }
        }));
        meshes.push(json!({
            "name": name,
            "primitives": [{ "attributes": { "POSITION": a }, "material": materials.len() - 1, "mode": 1 }]
        }));
    }
    while buf.bytes.len() % 4 != 0 {
        buf.bytes.push(0);
    }
    let mut nodes: Vec<_> =
        meshes.iter().enumerate().map(|(i, m)| json!({ "mesh": i, "name": m["name"] })).collect();
    let half = std::f64::consts::FRAC_1_SQRT_2;
    let mut root = json!({
        "name": GLB_ROOT,
        // The unit quaternion (x, y, z, w) of −90° about x: +z to +y, +y to −z.
        "rotation": [-half, 0.0, 0.0, half],
    });
    // glTF allows no empty list of children.
    if !meshes.is_empty() {
        root["children"] = json!((0..meshes.len()).collect::<Vec<_>>());
    }
    nodes.push(root);
    let mut doc = json!({
        "asset": { "version": "2.0", "generator": "grasp-opt" },
        "scene": 0,
        "scenes": [{ "nodes": [nodes.len() - 1] }],
        "nodes": nodes,
        "meshes": meshes,
        "materials": materials,
        "accessors": buf.accessors,
        "bufferViews": buf.views,
    });
    if !buf.bytes.is_empty() {
        doc["buffers"] = json!([{ "byteLength": buf.bytes.len() }]);
    } else {
        doc["bufferViews"] = json!(null);
        if let Some(o) = doc.as_object_mut() {
            o.remove("bufferViews");
            o.remove("accessors");
        }
    }
    let mut text = doc.to_string().into_bytes();
    while text.len() % 4 != 0 {
        text.push(b' ');
    }
    let bin_len = if buf.bytes.is_empty() { 0 } else { 8 + buf.bytes.len() };
    let total = 12 + 8 + text.len() + bin_len;
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(&GLB_MAGIC.to_le_bytes());
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(text.len() as u32).to_le_bytes());
    out.extend_from_slice(&CHUNK_JSON.to_le_bytes());
    out.extend_from_slice(&text);
    if !buf.bytes.is_empty() {
        out.extend_from_slice(&(buf.bytes.len() as u32).to_le_bytes());
        out.extend_from_slice(&CHUNK_BIN.to_le_bytes());
        out.extend_from_slice(&buf.bytes);
    }
    out
}

/// The scene's faces as OBJ text: one object (`o`) per part, its corners as `v` lines (a corner
/// shared by faces of the part, as written to the micrometre, is one vertex, so a part is one
/// connected surface in a modeller), one `f` per face (segments are left out). The companion
/// MTL is [`to_mtl`], named `mtl_name`.
pub fn to_obj(scene: &Scene, mtl_name: Option<&str>) -> String {
    let mut out = String::from("# grasp-opt scene\n");
    if let Some(m) = mtl_name {
        let _ = writeln!(out, "mtllib {m}");
    }
    let mut next = 1usize;
    for (i, part) in scene.parts.iter().enumerate() {
        let _ = writeln!(out, "o {}", part.name.replace(char::is_whitespace, "_"));
        if mtl_name.is_some() {
            let _ = writeln!(out, "usemtl m{i}");
        }
        let mut index: std::collections::HashMap<String, usize> = Default::default();
        for face in part.faces.iter().filter(|f| f.len() >= 3) {
            let mut idx = Vec::with_capacity(face.len());
            for p in face {
                let v = format!("{:.6} {:.6} {:.6}", p.x, p.y, p.z);
                let k = *index.entry(v.clone()).or_insert_with(|| {
                    let _ = writeln!(out, "v {v}");
                    next += 1;
                    next - 1
                });
                idx.push(k.to_string());
            }
            let _ = writeln!(out, "f {}", idx.join(" "));
        }
    }
    out
}

/// The materials of [`to_obj`] (one `m{i}` per part, diffuse colour and opacity).
pub fn to_mtl(scene: &Scene) -> String {
    let mut out = String::new();
    for (i, part) in scene.parts.iter().enumerate() {
        let c = part.color;
        let _ =
            writeln!(out, "newmtl m{i}\nKd {:.3} {:.3} {:.3}\nd {:.3}\n", c[0], c[1], c[2], c[3]);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The JSON chunk of a glb.
    fn json_of(glb: &[u8]) -> serde_json::Value {
        let length = u32::from_le_bytes([glb[12], glb[13], glb[14], glb[15]]) as usize;
        serde_json::from_slice(&glb[20..20 + length]).expect("the JSON chunk")
    }

    /// An empty scene's root node has no `children` (glTF allows no empty list of them).
    #[test]
    fn an_empty_scenes_root_has_no_children_list() {
        let doc = json_of(&to_glb(&Scene::default()));
        let root = &doc["nodes"][doc["scenes"][0]["nodes"][0].as_u64().expect("root") as usize];
        assert_eq!(root["name"], GLB_ROOT);
        assert!(root.get("children").is_none(), "{root}");
    }
}
