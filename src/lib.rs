//! grasp-opt: grasp analysis and local-optimisation grasp synthesis.
//!
//! The modules follow the pipeline (the README's "The pipeline"): `model` loads hands and
//! objects, `kinematics` maps joint values to link poses, `contact` closes the fingers and
//! analyses the contacts, `quality` builds the grasp wrench space and measures it, `optimise`
//! searches the wrist pose, `render` draws, and `cli` is the thin command-line layer.

#![warn(missing_docs)]

pub mod cli;
pub mod contact;
pub mod contact_set;
pub mod error;
pub mod evaluate;
pub mod kinematics;
pub mod model;
pub mod optimise;
pub mod quality;
pub mod render;
pub mod text;

pub use error::{Error, Result};
