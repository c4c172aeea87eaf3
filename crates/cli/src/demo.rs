//! `wfiris demo`: the README's first command. It runs on built-in defaults only (the paper's cameras and our
//! designed element) and writes a self-contained HTML report with its figures.

use std::path::PathBuf;

use clap::Args;

use crate::error::CliResult;
use crate::output::{bar, check_writable_dir, show};

#[derive(Args)]
pub struct DemoArgs {
    /// Folder the report is written to.
    #[arg(long, default_value = "report")]
    out: PathBuf,
}

pub fn run(args: DemoArgs) -> CliResult {
    check_writable_dir(&args.out)?;
    let bar = bar();
    let index = wfiris_report::demo::run(&args.out, &|p| show(&bar, p.stage, p.done, p.total))?;
    bar.finish_and_clear();
    eprintln!("wrote {}", index.display());
    Ok(())
}
