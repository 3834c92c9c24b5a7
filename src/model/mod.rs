//! Hand and object models, materials and the file formats that describe them.

pub(crate) mod fields;
pub mod geometry;
pub mod grasp;
pub mod hand;
pub mod material;
pub mod mesh_io;
pub mod object;

pub use hand::{Chain, Closing, ConvexPiece, Dof, Hand, Joint, JointKind, Link};
pub use material::MaterialTable;
pub use object::Object;

use std::path::Path;

/// What a model file describes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ModelKind {
    /// A hand file (it has `chains`, `dofs` or `palm`).
    Hand,
    /// An object file (it has `mesh`).
    Object,
}

/// Decides from its top-level keys whether a TOML file is a hand or an object file.
pub fn detect(path: &Path) -> crate::Result<ModelKind> {
    let root = fields::parse_file(path)?;
    if root.contains_key("hand") && root.contains_key("object") {
        return Err(crate::Error::invalid(
            path,
            "hand",
            "this is a grasp or start file (it names a hand and an object): `grasp-opt eval` evaluates it; this command reads a hand or an object file",
        ));
    }
    let hand = ["chains", "dofs", "palm"].iter().any(|k| root.contains_key(*k));
    match (hand, root.contains_key("mesh")) {
        (true, false) => Ok(ModelKind::Hand),
        (false, true) => Ok(ModelKind::Object),
        (true, true) => Err(crate::Error::invalid(
            path,
            "mesh",
            "a file has either `mesh` (an object) or `chains`/`dofs`/`palm` (a hand), not both",
        )),
        (false, false) => Err(crate::Error::invalid(
            path,
            "mesh",
            "cannot tell what this file is: expected `mesh` (an object file) or `chains`, `dofs` and `palm` (a hand file)",
        )),
    }
}
