//! The contact set: the first-class value between contact analysis and quality.
//!
//! Positions and normals are in the object (world) frame; the normal is the unit direction along
//! which the finger pushes the object (into the object). Its JSON form is what
//! `grasp-opt quality --contacts` reads and `grasp-opt eval --json` writes.

use nalgebra::{Point3, Vector3};

/// The default number of friction pyramid edges.
pub const DEFAULT_CONE_EDGES: usize = 8;

/// One point contact with Coulomb friction.
#[derive(Debug, Clone, PartialEq)]
pub struct PointContact {
    /// Contact position in the object frame (m).
    pub position: Point3<f64>,
    /// Unit normal, pointing into the object.
    pub normal: Vector3<f64>,
    /// Static friction coefficient.
    pub mu: f64,
    /// First tangent of the friction pyramid; `None` uses DESIGN.md's default recipe.
    pub tangent: Option<Vector3<f64>>,
}

/// A grasp's contacts plus what the wrench space needs to scale torques.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactSet {
    /// Number of friction pyramid edges per contact.
    pub cone_edges: usize,
    /// Torque origin c (the object's centre of mass).
    pub torque_origin: Point3<f64>,
    /// Torque radius ρ (largest distance from c to an object vertex).
    pub torque_radius: f64,
    /// The point contacts.
    pub contacts: Vec<PointContact>,
}
