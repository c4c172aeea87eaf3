//! `wfiris demo`: the README's first command.

use clap::Args;

use crate::error::CliResult;

#[derive(Args)]
pub struct DemoArgs {}

pub fn run(_args: DemoArgs) -> CliResult {
    Ok(())
}
