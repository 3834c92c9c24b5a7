//! `grasp-opt info`.

use crate::Result;

/// Arguments of `grasp-opt info`.
#[derive(Debug, clap::Args)]
pub struct InfoArgs {}

/// Runs `grasp-opt info`.
pub fn run(_args: &InfoArgs) -> Result<()> {
    Err(crate::Error::Usage("`info` is not implemented yet".into()))
}
