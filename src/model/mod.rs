//! Hand and object models, materials and the file formats that describe them.

pub(crate) mod fields;
pub mod geometry;
pub mod hand;
pub mod material;
pub mod mesh_io;
pub mod object;

pub use hand::{Chain, Closing, ConvexPiece, Dof, Hand, Joint, JointKind, Link};
pub use material::MaterialTable;
pub use object::Object;
