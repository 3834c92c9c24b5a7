//! The grasp scene: the object, the hand links (one colour per finger, light proximal to dark
//! distal, the palm grey), the contacts with their friction cones, the force and torque parts of
//! the worst-case wrench, and axes through the centre of mass.

use super::scene::{render_panels, Marker, Part, Rgba, Scene, Segment, View};
use super::{Drawing, Format};
use crate::evaluate::Evaluation;
use crate::kinematics;
use crate::model::grasp::GraspFile;
use crate::text::quality_value;
use nalgebra::{Point3, Vector3};

/// Base colours of the fingers (chains), in chain order (repeated when there are more).
pub const FINGER_COLOURS: [[f64; 3]; 5] = [
    [0.85, 0.20, 0.20],
    [0.20, 0.60, 0.25],
    [0.20, 0.35, 0.85],
    [0.85, 0.55, 0.10],
    [0.60, 0.25, 0.75],
];

/// The palm's colour.
pub const PALM_COLOUR: Rgba = [0.55, 0.55, 0.55, 1.0];

/// The object's colour.
pub const OBJECT_COLOUR: Rgba = [0.92, 0.90, 0.82, 1.0];

/// The friction cones' colour (translucent).
pub const CONE_COLOUR: Rgba = [1.0, 0.6, 0.0, 0.55];

/// The colour of link `k` of `n` on finger `chain`: light for the proximal link, dark for the
/// distal one.
pub fn link_colour(chain: usize, k: usize, n: usize) -> Rgba {
    let base = FINGER_COLOURS[chain % FINGER_COLOURS.len()];
    let t = if n > 1 { k as f64 / (n - 1) as f64 } else { 1.0 };
    // t = 0: blend 55 % towards white; t = 1: 35 % towards black.
    let light = 0.55 * (1.0 - t);
    let dark = 0.35 * t;
    let c = |x: f64| x + (1.0 - x) * light - x * dark;
    [c(base[0]), c(base[1]), c(base[2]), 1.0]
}

/// Builds the grasp scene of an evaluation (`e` from [`crate::evaluate::evaluate`] on
/// `grasp` at `wrist`).
pub fn grasp_scene(grasp: &GraspFile, wrist: &nalgebra::Isometry3<f64>, e: &Evaluation) -> Scene {
    let mut scene = Scene::default();
    let object = &grasp.object;
    scene.parts.push(Part {
        outline: Some([0.45, 0.43, 0.38, 0.8]),
        ..Part::from_mesh(
            &object.name,
            OBJECT_COLOUR,
            object.mesh.vertices(),
            object.mesh.indices(),
        )
    });
    let poses = kinematics::forward(&grasp.hand, wrist, &e.located.joints);
    for (chain, k, link) in grasp.hand.links() {
        let (pose, colour) = match chain {
            None => (poses.palm, PALM_COLOUR),
            Some(c) => {
                let Some(pose) = poses.chains.get(c).and_then(|p| p.links.get(k)) else {
                    continue;
                };
                (*pose, link_colour(c, k, grasp.hand.chains[c].links.len()))
            }
        };
        for (i, piece) in link.pieces.iter().enumerate() {
            let (vertices, triangles) = piece.shape.to_trimesh();
            let world: Vec<Point3<f64>> = vertices.iter().map(|p| pose * piece.local * p).collect();
            // A link of several pieces names each (the DLR palm's four were all `palm`).
            let name = match link.pieces.len() {
                1 => link.name.clone(),
                _ => format!("{} piece {}", link.name, i + 1),
            };
            scene.parts.push(Part {
                outline: Some([0.1, 0.1, 0.1, 0.35]),
                ..Part::from_mesh(&name, colour, &world, &triangles)
            });
        }
    }
    let com = object.center_of_mass;
    let radius = object.max_radius.max(1e-6);
    // Friction cones outside the object: apex at the contact, axis against the normal.
    let mut cones = Part {
        name: "friction cones".into(),
        color: CONE_COLOUR,
        outline: None,
        faces: Vec::new(),
    };
    let height = 0.18 * radius;
    for c in &e.contact_set.contacts {
        let n = c.normal.try_normalize(1e-12).unwrap_or_else(Vector3::z);
        let t1 = if n.x.abs() < 0.9 { n.cross(&Vector3::x()) } else { n.cross(&Vector3::y()) };
        let t1 = t1.normalize();
        let t2 = n.cross(&t1);
        let base = c.position - n * height;
        let r = c.mu.max(0.02) * height;
        let m = 16;
        let rim: Vec<Point3<f64>> = (0..m)
            .map(|j| {
                let a = 2.0 * std::f64::consts::PI * j as f64 / m as f64;
                base + r * (a.cos() * t1 + a.sin() * t2)
            })
            .collect();
        for j in 0..m {
            cones.faces.push(vec![c.position, rim[j], rim[(j + 1) % m]]);
        }
        scene.markers.push(Marker { at: c.position, radius: 3, color: [0.8, 0.0, 0.0, 1.0] });
    }
    if !cones.faces.is_empty() {
        scene.parts.push(cones);
    }
    // Axes through the centre of mass.
    let axes = [
        ("x", Vector3::x(), [0.8, 0.1, 0.1, 1.0]),
        ("y", Vector3::y(), [0.1, 0.55, 0.1, 1.0]),
        ("z", Vector3::z(), [0.1, 0.2, 0.8, 1.0]),
    ];
    for (name, dir, colour) in axes {
        let a = com - dir * 0.6 * radius;
        let b = com + dir * 1.25 * radius;
        let label = Some(name.to_string());
        scene.segments.push(Segment { a, b, color: colour, width: 1, arrow: true, label });
    }
    // The worst-case wrench (hardest to resist: −u), force and torque parts from the centre.
    let u = e.quality.worst_wrench;
    let f = -Vector3::new(u[0], u[1], u[2]);
    let t = -Vector3::new(u[3], u[4], u[5]);
    for (name, v, colour) in
        [("f worst", f, [0.85, 0.0, 0.55, 1.0]), ("τ worst", t, [0.0, 0.55, 0.65, 1.0])]
    {
        if v.norm() > 1e-9 {
            let b = com + v / v.norm().max(0.25) * radius;
            let label = Some(name.to_string());
            scene.segments.push(Segment { a: com, b, color: colour, width: 3, arrow: true, label });
        }
    }
    scene
}

/// Caption lines of a grasp picture: hand, object, ε, v, contacts.
pub fn grasp_caption(grasp: &GraspFile, e: &Evaluation) -> Vec<String> {
    let q = &e.quality;
    let mut lines = vec![
        format!("{} on {}", grasp.hand.name, grasp.object.name),
        format!(
            "ε = {}  v = {}  force closure: {}  contacts: {} ({} points)",
            quality_value(q.epsilon),
            quality_value(q.volume),
            if q.force_closure { "yes" } else { "no" },
            e.analysis.contacts.len(),
            e.contact_set.contacts.len()
        ),
    ];
    if let Some(r) = &q.reason {
        lines.push(r.clone());
    }
    lines
}

/// Draws one view of the grasp scene.
pub fn render_view(
    scene: &Scene,
    view: View,
    caption: &[String],
    size: (u32, u32),
    format: Format,
) -> Result<Drawing, String> {
    let title = format!("grasp, {} view", view.name);
    render_panels(size, format, 1, &[(scene, view, title, caption.to_vec())])
}

/// Draws the four standard views on a 2 × 2 grid (caption under the first).
pub fn render_views(
    scene: &Scene,
    caption: &[String],
    size: (u32, u32),
    format: Format,
) -> Result<Drawing, String> {
    let panels: Vec<_> = View::standard()
        .into_iter()
        .enumerate()
        .map(|(i, v)| {
            let cap = if i == 0 { caption.to_vec() } else { Vec::new() };
            (scene, v, v.name.to_string(), cap)
        })
        .collect();
    render_panels(size, format, 2, &panels)
}
