//! MOCK
use nalgebra::Point3;
use parry3d_f64::shape::TriMesh;
use std::path::PathBuf;
pub struct Object {
    pub name: String,
    pub path: PathBuf,
    pub mesh: TriMesh,
    pub material: String,
    pub volume: f64,
    pub mass: f64,
    pub center_of_mass: Point3<f64>,
    pub max_radius: f64,
    pub closed: bool,
    pub warnings: Vec<String>,
}
