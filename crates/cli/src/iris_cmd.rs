//! Recognition commands: `segment`, `evaluate`.

use std::path::PathBuf;

use clap::Args;
use serde::Serialize;
use wfiris_iris::crossval;
use wfiris_iris::evaluate::{enroll_all_with, evaluate, list_dataset};
use wfiris_iris::{
    iso_quality, Circle, Eyelid, IrisConfig, IsoQuality, Pipeline, Quality, QualityFailure,
};

use crate::error::{CliError, CliResult};
use crate::frames_cmd::{load_image, FrameArgs};
use crate::output::{bar, check_writable_dir, print, show, to_json, Format};
use wfiris_report::templates::render;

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
    /// Prints the settings in force (defaults, file and options merged, checked) as TOML and exits.
    #[arg(long)]
    pub print_config: bool,
}

impl RecognitionArgs {
    pub fn pipeline(&self) -> CliResult<Pipeline> {
        let mut cfg = match &self.config {
            Some(path) => IrisConfig::from_file(path)?,
            None => IrisConfig::default(),
        };
        if let Some(e) = &self.encoder {
            cfg.encoder.kind = e
                .parse()
                .map_err(|e| CliError::input(format!("--encoder: {e}")))?;
        }
        if let Some(b) = self.code_bits {
            cfg.encoder.code_bits = b;
        }
        let pipeline = Pipeline::new(cfg)?;
        if self.print_config {
            print(&pipeline.config().to_toml())?;
            std::process::exit(0);
        }
        Ok(pipeline)
    }
}

#[derive(Args)]
pub struct SegmentArgs {
    /// Eye images.
    #[arg(required = true)]
    images: Vec<PathBuf>,
    #[command(flatten)]
    recognition: RecognitionArgs,
    #[command(flatten)]
    camera: FrameArgs,
    /// Write overlays (circles, eyelids, mask) and the normalised texture here, as PNG.
    #[arg(long)]
    debug_dir: Option<PathBuf>,
    /// json: everything found; table: a line or two per image; csv: the ISO/IEC 29794-6 metrics, a row per image.
    #[arg(long, value_enum, default_value_t = Format::Json)]
    format: Format,
}

/// One image of `segment`'s output: what was found, or why nothing was.
#[derive(Serialize)]
#[serde(untagged)]
enum SegmentRow {
    Found {
        image: String,
        pupil: Circle,
        limbus: Circle,
        upper_lid: Option<Eyelid>,
        lower_lid: Option<Eyelid>,
        quality: Quality,
        /// ISO/IEC 29794-6:2015 metrics (docs/quality.md).
        iso_quality: IsoQuality,
        /// With a `[quality]` policy: the limits this image crosses (empty when it passes). `segment` reports
        /// them; `enroll`, `verify`, `identify` and `evaluate` refuse such an image.
        #[serde(skip_serializing_if = "Option::is_none")]
        quality_failures: Option<Vec<QualityFailure>>,
        valid_code_bits: u32,
    },
    Failed {
        image: String,
        error: String,
    },
}

pub fn segment(args: SegmentArgs) -> CliResult {
    let pipeline = args.recognition.pipeline()?;
    if let Some(dir) = &args.debug_dir {
        check_writable_dir(dir)?;
        // Overlays are named by the image's stem: two images of one name would overwrite each other.
        let mut seen = std::collections::HashMap::new();
        for path in &args.images {
            let stem = path.file_stem().map(|s| s.to_os_string());
            if let Some(other) = seen.insert(stem, path) {
                return Err(CliError::input(format!(
                    "--debug-dir: {} and {} would write the same overlay files (rename one)",
                    other.display(),
                    path.display()
                )));
            }
        }
    }
    let decoder = args.camera.decoder(&pipeline)?;
    let (mut rows, mut errors) = (Vec::new(), Vec::new());
    for path in &args.images {
        // Quality is reported here, not acted on: the policy's verdict is a field of the row.
        let encoded = load_image(path, decoder.as_ref())
            .and_then(|img| {
                let enc = pipeline.encode_unchecked(&img)?;
                let iso = iso_quality(&img, &enc.segmentation)?;
                Ok((img, enc, iso))
            })
            .map_err(|e| e.with_origin(&path.display().to_string()));
        let (img, enc, iso) = match encoded {
            Ok(v) => v,
            Err(e) => {
                errors.push(e.to_string());
                rows.push(SegmentRow::Failed {
                    image: path.display().to_string(),
                    error: e.to_string(),
                });
                continue;
            }
        };
        if let Some(dir) = &args.debug_dir {
            let stem = path
                .file_stem()
                .map_or("image".into(), |s| s.to_string_lossy().to_string());
            wfiris_report::overlay::write_debug(dir, &stem, &img, &enc)?;
        }
        let seg = &enc.segmentation;
        rows.push(SegmentRow::Found {
            image: path.display().to_string(),
            pupil: seg.pupil,
            limbus: seg.limbus,
            upper_lid: seg.upper_lid,
            lower_lid: seg.lower_lid,
            quality: seg.quality,
            iso_quality: iso,
            quality_failures: pipeline.config().quality.as_ref().map(|p| p.check(&iso)),
            valid_code_bits: enc.code.valid_bits(),
        });
    }
    match args.format {
        Format::Json => print(&to_json(&rows))?,
        Format::Table => print(&render("segment.txt", serde_json::json!({ "rows": rows }))?)?,
        Format::Csv => print(&render("segment.csv", serde_json::json!({ "rows": rows }))?)?,
    }
    match errors.len() {
        0 => Ok(()),
        1 => Err(CliError::input(errors.remove(0))),
        n => Err(CliError::input(format!(
            "{n} of {} images failed: {}",
            args.images.len(),
            errors.join("; ")
        ))),
    }
}

#[derive(Args)]
pub struct EvaluateArgs {
    /// A folder with one sub-folder of images per eye.
    dir: PathBuf,
    #[command(flatten)]
    recognition: RecognitionArgs,
    #[command(flatten)]
    camera: FrameArgs,
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
    /// Write the DET curve and the score histograms here (PNG).
    #[arg(long)]
    plot_dir: Option<PathBuf>,
    /// K-fold cross-validation over eyes (2 to the number of eyes; 1 = the plain evaluation): f₀, the fragile-bit
    /// fraction, the rotation range and the threshold are chosen on K − 1 folds and the held-out fold is scored
    /// with them (docs/recognition.md, "Cross-validated protocol").
    #[arg(long)]
    folds: Option<usize>,
}

pub fn run_evaluate(args: EvaluateArgs) -> CliResult {
    if args.format == Format::Csv {
        return Err(CliError::input(
            "--format: evaluate prints a table or json (its report is not one table)",
        ));
    }
    let pipeline = args.recognition.pipeline()?;
    if let Some(dir) = &args.plot_dir {
        check_writable_dir(dir)?;
    }
    let decoder = args.camera.decoder(&pipeline)?;
    let files = list_dataset(&args.dir)?;
    if let Some(folds) = args.folds.filter(|&k| k != 1) {
        if args.plot_dir.is_some() {
            return Err(CliError::input(
                "--plot-dir: the plots are of one evaluation, not of --folds",
            ));
        }
        let load = |p: &std::path::Path| load_image(p, decoder.as_ref());
        return run_cross_validation(&pipeline, &files, &load, folds, args.format);
    }
    let bar = bar();
    bar.set_length(files.len() as u64);
    bar.set_message("encoding");
    let load = |p: &std::path::Path| load_image(p, decoder.as_ref());
    let images = enroll_all_with(&pipeline, &files, &load, &|| bar.inc(1));
    bar.finish_and_clear();
    let r = evaluate(&pipeline, &images)?;
    if let Some(dir) = &args.plot_dir {
        wfiris_report::charts::write_evaluation_plots(dir, &r)?;
    }
    match args.format {
        Format::Json => print(&to_json(&r)),
        _ => print(&render("evaluate.txt", serde_json::json!({ "r": r }))?),
    }
}

/// `evaluate --folds K`: the folds checked before any image is read, each image segmented once, the grid searched
/// per fold.
fn run_cross_validation(
    pipeline: &Pipeline,
    files: &[(String, PathBuf)],
    load: &(dyn Fn(&std::path::Path) -> Result<wfiris_iris::GreyImage, wfiris_iris::IrisError>
          + Sync),
    folds: usize,
    format: Format,
) -> CliResult {
    let eyes: Vec<String> = files.iter().map(|(eye, _)| eye.clone()).collect();
    crossval::partition(&eyes, folds).map_err(|e| CliError::from(e).prefixed("--"))?;
    let bar = bar();
    bar.set_length(files.len() as u64);
    bar.set_message("segmenting");
    let images = crossval::prepare_all_with(pipeline, files, load, &|| bar.inc(1));
    let r = crossval::cross_validate(
        pipeline.config(),
        &images,
        folds,
        &crossval::Grid::default(),
        &|p| show(&bar, p.stage, p.done, p.total),
    )?;
    bar.finish_and_clear();
    match format {
        Format::Json => print(&to_json(&r)),
        _ => print(&render("crossval.txt", serde_json::json!({ "r": r }))?),
    }
}
