//! MOCK
use nalgebra::Isometry3;
use parry3d_f64::shape::ConvexPolyhedron;
use std::path::PathBuf;
pub struct Hand {
    pub name: String,
    pub path: PathBuf,
    pub dofs: Vec<Dof>,
    pub palm: Link,
    pub chains: Vec<Chain>,
}
pub struct Dof {
    pub name: String,
    pub min: f64,
    pub max: f64,
    pub default: f64,
    pub breakaway: bool,
}
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum JointKind {
    Revolute,
    Prismatic,
}
pub struct Joint {
    pub name: String,
    pub kind: JointKind,
    pub theta: f64,
    pub d: f64,
    pub a: f64,
    pub alpha: f64,
    pub dof: usize,
    pub ratio: f64,
    pub offset: f64,
    pub min: f64,
    pub max: f64,
}
pub struct Link {
    pub name: String,
    pub joint: Option<usize>,
    pub pieces: Vec<ConvexPiece>,
    pub material: String,
}
pub struct ConvexPiece {
    pub local: Isometry3<f64>,
    pub shape: ConvexPolyhedron,
}
pub struct Chain {
    pub name: String,
    pub base: Isometry3<f64>,
    pub joints: Vec<Joint>,
    pub links: Vec<Link>,
    pub closing: Option<Closing>,
}
pub struct Closing {
    pub dof: usize,
    pub direction: f64,
}
impl Hand {
    pub fn dof_index(&self, name: &str) -> Option<usize> {
        self.dofs.iter().position(|d| d.name == name)
    }
}
