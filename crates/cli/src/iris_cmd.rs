//! Recognition commands: `segment`, `evaluate`.

use std::path::PathBuf;

use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use serde::Serialize;
use wfiris_iris::evaluate::{enroll_all, evaluate, list_dataset, Roc};
use wfiris_iris::{IrisConfig, Pipeline};

use crate::error::{CliError, CliResult};
use crate::output::{print, to_json, Format};

/// Options shared by every command that encodes irises.
#[derive(Args, Clone)]
pub struct RecognitionArgs {
    /// Recognition settings (TOML; see docs/recognition.md); defaults otherwise.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Encoder: log-gabor, gabor or hilbert (overrides the config file).
    #[arg(long)]
    pub encoder: Option<String>,
    /// Code length in bits: 2048, 4096, 8192 or 16384 (overrides the config file).
    #[arg(long)]
    pub code_bits: Option<usize>,
}

impl RecognitionArgs {
    pub fn pipeline(&self) -> CliResult<Pipeline> {
        let mut cfg = match &self.config {
            Some(path) => {
                let text = std::fs::read_to_string(path)
                    .map_err(|e| CliError::input(format!("{}: {e}", path.display())))?;
                toml::from_str::<IrisConfig>(&text).map_err(|e| {
                    CliError::input(format!(
                        "{}: {}",
                        path.display(),
                        e.message().replace('\n', " ")
                    ))
                })?
            }
            None => IrisConfig::default(),
        };
        if let Some(e) = &self.encoder {
            cfg.encoder.kind = e.clone();
        }
        if let Some(b) = self.code_bits {
            cfg.encoder.code_bits = b;
        }
        Pipeline::new(cfg).map_err(|e| CliError::input(e.to_string()))
    }
}

#[derive(Args)]
pub struct SegmentArgs {
    /// Eye images.
    #[arg(required = true)]
    images: Vec<PathBuf>,
    #[command(flatten)]
    recognition: RecognitionArgs,
    /// Write overlays (circles, eyelids, mask) and the normalised texture here, as PNG.
    #[arg(long)]
    debug_dir: Option<PathBuf>,
}

#[derive(Serialize)]
struct SegmentRow {
    image: String,
    pupil: wfiris_iris::Circle,
    limbus: wfiris_iris::Circle,
    upper_lid: Option<wfiris_iris::Eyelid>,
    lower_lid: Option<wfiris_iris::Eyelid>,
    quality: wfiris_iris::Quality,
    valid_code_bits: u32,
}

pub fn segment(args: SegmentArgs) -> CliResult {
    let pipeline = args.recognition.pipeline()?;
    let mut rows = Vec::new();
    let mut first_error = None;
    for path in &args.images {
        let img = match wfiris_iris::GreyImage::open(path) {
            Ok(i) => i,
            Err(e) => {
                first_error.get_or_insert(e.to_string());
                continue;
            }
        };
        match pipeline.encode(&img) {
            Ok(enc) => {
                if let Some(dir) = &args.debug_dir {
                    let stem = path
                        .file_stem()
                        .map_or("image".into(), |s| s.to_string_lossy().to_string());
                    crate::overlay::write_debug(dir, &stem, &img, &enc)?;
                }
                rows.push(SegmentRow {
                    image: path.display().to_string(),
                    pupil: enc.segmentation.pupil,
                    limbus: enc.segmentation.limbus,
                    upper_lid: enc.segmentation.upper_lid,
                    lower_lid: enc.segmentation.lower_lid,
                    quality: enc.segmentation.quality,
                    valid_code_bits: enc.code.valid_bits(),
                });
            }
            Err(e) => {
                first_error.get_or_insert(e.with_origin(&path.display().to_string()).to_string());
            }
        }
    }
    print(&to_json(&rows))?;
    match first_error {
        Some(e) => Err(CliError::input(e)),
        None => Ok(()),
    }
}

#[derive(Args)]
pub struct EvaluateArgs {
    /// A folder with one sub-folder of images per eye.
    dir: PathBuf,
    #[command(flatten)]
    recognition: RecognitionArgs,
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
    /// Write the DET curve and the score histograms here (PNG).
    #[arg(long)]
    plot_dir: Option<PathBuf>,
}

pub fn run_evaluate(args: EvaluateArgs) -> CliResult {
    let pipeline = args.recognition.pipeline()?;
    let files = list_dataset(&args.dir).map_err(|e| CliError::input(e.to_string()))?;
    let bar = ProgressBar::new(files.len() as u64).with_style(
        ProgressStyle::with_template("encoding {bar:30} {pos}/{len} {elapsed}")
            .expect("static template"),
    );
    let images = enroll_all(&pipeline, &files, &|| bar.inc(1));
    bar.finish_and_clear();
    let report = evaluate(&pipeline, &images).map_err(|e| CliError::failure(e.to_string()))?;
    if let Some(dir) = &args.plot_dir {
        plots(dir, &report)?;
    }
    let text = match args.format {
        Format::Json => to_json(&report),
        _ => format!(
            "images {}  failed to enroll {}\ngenuine pairs {} (mean {:.3} ± {:.3})  impostor pairs {} (mean {:.3} ± {:.3})\n\
             d' {:.2}  EER {:.3} % (at s = {:.3})  FNMR {:.3} % at FMR 1e-2, {:.3} % at 1e-3, {:.3} % at 1e-4\n\
             at the threshold s ≥ {}: FMR {:.4} %, FNMR {:.3} %\n{:.2} ms per image\n",
            report.images,
            report.failed_to_enroll,
            report.genuine_pairs,
            report.genuine_mean,
            report.genuine_std,
            report.impostor_pairs,
            report.impostor_mean,
            report.impostor_std,
            report.d_prime,
            100.0 * report.eer,
            report.eer_threshold,
            100.0 * report.fnmr_at_fmr["0.01"],
            100.0 * report.fnmr_at_fmr["0.001"],
            100.0 * report.fnmr_at_fmr["0.0001"],
            report.threshold,
            100.0 * report.fmr_at_threshold,
            100.0 * report.fnmr_at_threshold,
            1e3 * report.seconds_per_image,
        ),
    };
    print(&text)
}

fn plots(dir: &std::path::Path, report: &wfiris_iris::evaluate::EvaluationReport) -> CliResult {
    use wfiris_figures::{LineChart, Series};
    std::fs::create_dir_all(dir).map_err(|e| crate::error::write_error(dir, e))?;
    let roc = Roc::new(
        &report.genuine_scores,
        report.genuine_pairs_failed,
        &report.impostor_scores,
    );
    let det: Vec<(f64, f64)> = roc
        .det()
        .into_iter()
        .filter(|p| p.0 > 0.0 && p.1 > 0.0)
        .collect();
    LineChart {
        title: "DET curve".into(),
        x_label: "false match rate".into(),
        y_label: "false non-match rate".into(),
        series: vec![Series::line("", det)],
        log_x: true,
        log_y: true,
        x_range: Some((1e-5, 1.0)),
        y_range: Some((1e-4, 1.0)),
        ..Default::default()
    }
    .render(&dir.join("det.png"))?;
    let hist = |scores: &[f64]| -> Vec<(f64, f64)> {
        let bins = 60;
        let mut counts = vec![0usize; bins];
        for &s in scores {
            let b = (((s + 0.2) / 1.2) * bins as f64)
                .floor()
                .clamp(0.0, (bins - 1) as f64) as usize;
            counts[b] += 1;
        }
        counts
            .iter()
            .enumerate()
            .map(|(i, &c)| {
                (
                    -0.2 + 1.2 * (i as f64 + 0.5) / bins as f64,
                    c as f64 / scores.len().max(1) as f64,
                )
            })
            .collect()
    };
    LineChart {
        title: "score distributions (s = 1 − 2·HD)".into(),
        x_label: "score".into(),
        y_label: "fraction of pairs".into(),
        series: vec![
            Series::line("genuine", hist(&report.genuine_scores)),
            Series::line("impostor", hist(&report.impostor_scores)),
        ],
        hlines: vec![],
        ..Default::default()
    }
    .render(&dir.join("histograms.png"))?;
    Ok(())
}
