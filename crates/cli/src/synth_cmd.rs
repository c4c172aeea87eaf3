//! `wfiris synth`: synthetic eyes in the evaluation layout, with ground truth beside each image.

use std::path::PathBuf;

use clap::Args;

use crate::error::CliResult;
use crate::output::bar;

#[derive(Args)]
pub struct SynthArgs {
    /// People; each has a left and a right eye (two folders).
    #[arg(long)]
    identities: u32,
    #[arg(long, default_value_t = 7)]
    images_per_eye: u32,
    #[arg(long)]
    out: PathBuf,
    #[arg(long, default_value_t = 2005)]
    seed: u64,
}

pub fn run(args: SynthArgs) -> CliResult {
    let bar = bar();
    bar.set_length(2 * args.identities as u64 * args.images_per_eye as u64);
    bar.set_message("synth");
    let eyes = wfiris_synth::write_dataset(
        &args.out,
        args.identities,
        args.images_per_eye,
        args.seed,
        &|| bar.inc(1),
    )?;
    bar.finish_and_clear();
    eprintln!(
        "wrote {eyes} eyes × {} images to {}",
        args.images_per_eye,
        args.out.display()
    );
    Ok(())
}
