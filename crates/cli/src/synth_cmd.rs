//! `wfiris synth`: synthetic eyes in the evaluation layout, with ground truth beside each image.

use std::path::PathBuf;

use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use wfiris_synth::{eye_folder, render, EyeIdentity, SceneConfig, Side};

use crate::error::{write_error, CliError, CliResult};
use crate::output::to_json;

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
    if args.identities == 0 || args.images_per_eye == 0 {
        return Err(CliError::input(
            "--identities and --images-per-eye must be at least 1",
        ));
    }
    if args.identities > 100_000 || args.images_per_eye > 1000 {
        return Err(CliError::input(
            "at most 100000 identities and 1000 images per eye",
        ));
    }
    let scene = SceneConfig {
        seed: args.seed,
        ..SceneConfig::default()
    };
    let jobs: Vec<(u32, Side)> = (1..=args.identities)
        .flat_map(|p| [(p, Side::Left), (p, Side::Right)])
        .collect();
    let bar = ProgressBar::new(jobs.len() as u64 * args.images_per_eye as u64).with_style(
        ProgressStyle::with_template("synth {bar:30} {pos}/{len} {elapsed}")
            .expect("static template"),
    );
    jobs.par_iter()
        .try_for_each(|&(person, side)| -> CliResult {
            let eye = EyeIdentity::new(args.seed, person, side);
            let dir = args.out.join(eye_folder(person, side));
            std::fs::create_dir_all(&dir).map_err(|e| write_error(&dir, e))?;
            for k in 1..=args.images_per_eye {
                let (img, truth) = render(&eye, k, &scene);
                let stem = format!("{}_{k}", eye_folder(person, side));
                let png = dir.join(format!("{stem}.png"));
                img.save_png(&png)
                    .map_err(|e| CliError::failure(e.to_string()))?;
                let json = dir.join(format!("{stem}.json"));
                std::fs::write(&json, to_json(&truth)).map_err(|e| write_error(&json, e))?;
                bar.inc(1);
            }
            Ok(())
        })?;
    bar.finish_and_clear();
    eprintln!(
        "wrote {} eyes × {} images to {}",
        jobs.len(),
        args.images_per_eye,
        args.out.display()
    );
    Ok(())
}
