//! MOCK (replaced by the models branch at merge).
pub mod hand;
pub mod material;
pub mod object;
pub use hand::*;
pub use material::MaterialTable;
pub use object::Object;
