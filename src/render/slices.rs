//! Pictures of the four hull slices ([`crate::quality::projection`]), each with its ε ball and
//! labelled axes (fx, fy, fz or τx, τy, τz).

use super::scene::{render_panels, sphere_faces, Part, Scene, Segment, View};
use super::{Drawing, Format};
use crate::quality::projection::{Projections, Slice};
use crate::text::{quality_value, signed_fixed};
use nalgebra::{Point3, Vector3};

/// The slice polytope's colour (translucent, so the ε ball shows through).
pub const SLICE_COLOUR: [f64; 4] = [0.35, 0.6, 0.95, 0.45];

/// The ε ball's colour.
pub const BALL_COLOUR: [f64; 4] = [0.9, 0.25, 0.2, 1.0];

/// The scene of one slice: polytope, ε ball, axes through the origin.
pub fn slice_scene(slice: &Slice) -> Scene {
    let mut scene = Scene::default();
    let mut extent = slice.ball_radius;
    if let Some(p) = &slice.polytope {
        extent = extent.max(p.radius());
        scene.parts.push(Part {
            name: format!("slice {}", slice.kind.file_stem()),
            color: SLICE_COLOUR,
            outline: Some([0.05, 0.15, 0.45, 0.5]),
            faces: p
                .faces
                .iter()
                .map(|f| f.iter().map(|&i| Point3::from(p.vertices[i])).collect())
                .collect(),
        });
    }
    if slice.ball_radius > 0.0 {
        scene.parts.push(Part {
            name: "epsilon ball".into(),
            color: BALL_COLOUR,
            outline: None,
            faces: sphere_faces(Point3::origin(), slice.ball_radius, 10, 20),
        });
    }
    let extent = if extent > 0.0 { extent * 1.15 } else { 1.0 };
    let labels = slice.kind.axis_labels();
    let colours = [[0.8, 0.1, 0.1, 1.0], [0.1, 0.55, 0.1, 1.0], [0.1, 0.2, 0.8, 1.0]];
    for k in 0..3 {
        let mut dir = Vector3::zeros();
        dir[k] = 1.0;
        let b = Point3::from(dir * extent);
        scene.segments.push(Segment {
            a: Point3::from(-dir * extent),
            b,
            color: colours[k],
            width: 1,
            arrow: true,
            label: Some(format!("{} ({:.2})", labels[k], extent)),
        });
    }
    scene
}

/// Caption lines of a slice: the fixed coordinates, the ball radius, the vertex count or why
/// there is no polytope (the slice is empty or flat, or the hull could not be built).
pub fn slice_caption(slice: &Slice) -> Vec<String> {
    let fixed = if slice.kind.free_is_force() { "τ" } else { "f" };
    let v = slice.fixed;
    let mut lines = vec![format!(
        "{fixed} fixed at ({}, {}, {});  ε-ball radius {}",
        signed_fixed(v.x, 3),
        signed_fixed(v.y, 3),
        signed_fixed(v.z, 3),
        quality_value(slice.ball_radius)
    )];
    match (&slice.polytope, &slice.reason) {
        (Some(p), _) => {
            lines.push(format!("{} vertices, {} faces", p.vertices.len(), p.faces.len()))
        }
        (None, Some(r)) => lines.push(r.clone()),
        (None, None) => lines.push("empty".into()),
    }
    lines
}

/// Draws one slice.
pub fn render_slice(slice: &Slice, size: (u32, u32), format: Format) -> Result<Drawing, String> {
    let scene = slice_scene(slice);
    let title = format!("wrench space slice {}", slice.kind.title());
    render_panels(size, format, 1, &[(&scene, View::oblique(), title, slice_caption(slice))])
}

/// Draws the four slices on a 2 × 2 grid.
pub fn render_slices(p: &Projections, size: (u32, u32), format: Format) -> Result<Drawing, String> {
    let scenes: Vec<Scene> = p.slices.iter().map(slice_scene).collect();
    let panels: Vec<_> = scenes
        .iter()
        .zip(&p.slices)
        .map(|(scene, s)| (scene, View::oblique(), s.kind.title().to_string(), slice_caption(s)))
        .collect();
    render_panels(size, format, 2, &panels)
}
