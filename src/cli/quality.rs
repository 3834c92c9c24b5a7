//! `grasp-opt quality`.

use crate::Result;

/// Arguments of `grasp-opt quality`.
#[derive(Debug, clap::Args)]
pub struct QualityArgs {}

/// Runs `grasp-opt quality`.
pub fn run(_args: &QualityArgs) -> Result<()> {
    Err(crate::Error::Usage("`quality` is not implemented yet".into()))
}
