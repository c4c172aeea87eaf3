//! `wfiris simulate`: iris score against object distance for each camera (the paper's Figs. 12, 13, 21), for a
//! pair of eyes or a population.

use std::path::{Path, PathBuf};

use clap::Args;
use serde::Serialize;
use wfiris_decode::DecodeMode;
use wfiris_experiment::{
    check_iris_diameter_mm, check_sources, real_pair, run_cameras, run_population_cameras,
    synthetic_pair, CameraResult, Criteria, ExperimentError, Population, PopulationResult,
    Settings,
};
use wfiris_optics::Camera;
use wfiris_report::charts::{population_chart, score_chart};
use wfiris_report::templates::render;

use crate::error::{CliError, CliResult};
use crate::iris_cmd::RecognitionArgs;
use crate::optics_cmd::distances_mm;
use crate::output::{bar, check_figure_path, csv_field, print, show, to_json, Format};

#[derive(Args)]
pub struct SimulateArgs {
    /// Cameras: preset names or camera files, comma-separated.
    #[arg(long, default_value = "traditional,commercial-f8,wfc-cubic")]
    optics: String,
    #[arg(
        long = "distances-in",
        default_value = "18:28:0.5",
        allow_hyphen_values = true
    )]
    distances: String,
    #[arg(long, default_value_t = 10)]
    trials: usize,
    /// none, single, bank3 or oracle (applies to cameras with a phase mask; plain lenses are not decoded).
    #[arg(long, default_value = "bank3")]
    decode: String,
    /// Source images per synthetic eye (captures cycle through them).
    #[arg(long, default_value_t = 3)]
    sources: u32,
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
    /// Write the score-vs-distance figure here (PNG or SVG).
    #[arg(long)]
    plot: Option<PathBuf>,
    #[arg(long, default_value_t = 2005)]
    seed: u64,
    /// Real eyes: a folder with one sub-folder of best-focus images per eye (the evaluate layout).
    #[arg(long)]
    eyes: Option<PathBuf>,
    /// With --eyes: the enrolled eye's folder name.
    #[arg(long, requires = "eyes")]
    enrolled: Option<String>,
    /// With --eyes: the impostor eye's folder name.
    #[arg(long, requires = "eyes")]
    impostor: Option<String>,
    /// Population mode: N synthetic eyes, or a folder of eyes (the evaluate layout). Reports per distance the FNMR
    /// at --fmr and the range where it stays ≤ --max-fnmr.
    #[arg(long, conflicts_with_all = ["eyes", "enrolled", "impostor"])]
    population: Option<String>,
    /// Population mode: the false-match rate the FNMR is reported at.
    #[arg(long, default_value_t = 1e-3, requires = "population")]
    fmr: f64,
    /// Population mode: the largest FNMR inside the reported range.
    #[arg(long, default_value_t = 0.01, requires = "population")]
    max_fnmr: f64,
    /// Iris diameter assumed for real eyes' scale and for the distance estimate, mm.
    #[arg(long, default_value_t = 11.0)]
    iris_diameter_mm: f64,
    #[command(flatten)]
    recognition: RecognitionArgs,
}

#[derive(Serialize)]
struct Report {
    cameras: Vec<CameraResult>,
}

#[derive(Serialize)]
struct PopulationReport {
    population: String,
    images_skipped: usize,
    trials: usize,
    cameras: Vec<PopulationResult>,
}

/// A setting's error in the words of its option: `trials: …` becomes `--trials: …`.
pub(crate) fn as_option(e: ExperimentError) -> CliError {
    match e {
        ExperimentError::Invalid { field, reason } => {
            CliError::input(format!("--{}: {reason}", field.replace('_', "-")))
        }
        other => other.into(),
    }
}

pub fn run(args: SimulateArgs) -> CliResult {
    let pipeline = args.recognition.pipeline()?;
    let decode = DecodeMode::parse(&args.decode).ok_or_else(|| {
        CliError::input(format!(
            "--decode: unknown mode '{}' (none, single, bank3, oracle)",
            args.decode
        ))
    })?;
    check_sources(args.sources).map_err(as_option)?;
    check_iris_diameter_mm(args.iris_diameter_mm).map_err(as_option)?;
    if let Some(path) = &args.plot {
        check_figure_path(path)?;
    }
    let settings = Settings {
        decode,
        seed: args.seed,
        ..Settings::paper_with(
            distances_mm("--distances-in", &args.distances)?,
            args.trials,
        )
    };
    let cameras = args
        .optics
        .split(',')
        .map(|name| Camera::resolve(name.trim()))
        .collect::<Result<Vec<_>, _>>()?;
    for c in &cameras {
        for &d in &settings.distances_mm {
            c.check_distance(d)?;
        }
    }
    let bar = bar();
    let progress = |p: wfiris_experiment::Progress| show(&bar, p.stage, p.done, p.total);
    if let Some(spec) = &args.population {
        let criteria = Criteria {
            fmr: args.fmr,
            max_fnmr: args.max_fnmr,
        };
        criteria.validate().map_err(as_option)?;
        let population = match spec.parse::<usize>() {
            Ok(n) => Population::synthetic(n, args.sources, args.seed),
            Err(_) => Population::from_folder(
                &pipeline.config().segment,
                Path::new(spec),
                args.iris_diameter_mm,
            ),
        }
        .map_err(|e| match e {
            ExperimentError::Invalid { .. } => as_option(e),
            other => CliError::from(other).prefixed("--population "),
        })?;
        let results = run_population_cameras(
            &pipeline,
            &cameras,
            &population,
            &settings,
            criteria,
            &progress,
        )
        .map_err(as_option)?;
        bar.finish_and_clear();
        if let Some(path) = &args.plot {
            population_chart(&results).render(path)?;
        }
        let report = PopulationReport {
            population: population.description,
            images_skipped: population.skipped,
            trials: settings.trials,
            cameras: results,
        };
        return match args.format {
            Format::Json => print(&to_json(&report)),
            Format::Csv => {
                let mut out = String::from(
                    "optics,decode,distance_in,genuine_mean,impostor_mean,threshold_at_fmr,fnmr_at_fmr,\
                     fnmr_at_threshold,fmr_at_threshold,genuine_comparisons,impostor_comparisons,failed\n",
                );
                for c in &report.cameras {
                    for r in &c.rows {
                        out.push_str(&format!(
                            "{},{},{},{},{},{},{},{},{},{},{},{}\n",
                            csv_field(&c.optics),
                            c.decode.as_str(),
                            r.distance_in,
                            r.genuine_mean,
                            r.impostor_mean,
                            r.threshold_at_fmr,
                            r.fnmr_at_fmr,
                            r.fnmr_at_threshold,
                            r.fmr_at_threshold,
                            r.genuine_comparisons,
                            r.impostor_comparisons,
                            r.failed
                        ));
                    }
                }
                print(&out)
            }
            Format::Table => print(&render("population.txt", &report)?),
        };
    }
    let (enrolled, impostor, enrol) = match &args.eyes {
        None => synthetic_pair(args.sources, args.seed),
        Some(dir) => {
            let (Some(e), Some(i)) = (&args.enrolled, &args.impostor) else {
                return Err(CliError::input(
                    "--eyes needs --enrolled ID and --impostor ID",
                ));
            };
            real_pair(&pipeline.config().segment, dir, e, i, args.iris_diameter_mm)
                .map_err(as_option)?
        }
    };
    let results = run_cameras(
        &pipeline,
        &cameras,
        &settings,
        (&enrolled, &impostor),
        vec![enrol],
        &progress,
    )
    .map_err(as_option)?;
    bar.finish_and_clear();
    if let Some(path) = &args.plot {
        score_chart(&results, pipeline.config().matching.threshold).render(path)?;
    }
    let report = Report { cameras: results };
    match args.format {
        Format::Json => print(&to_json(&report)),
        Format::Csv => {
            let mut out = String::from(
                "optics,decode,distance_in,enrolled_mean,enrolled_min,impostor_mean,impostor_max,failed\n",
            );
            for c in &report.cameras {
                for r in &c.rows {
                    out.push_str(&format!(
                        "{},{},{},{},{},{},{},{}\n",
                        csv_field(&c.optics),
                        c.decode.as_str(),
                        r.distance_in,
                        r.enrolled_mean,
                        r.enrolled_min,
                        r.impostor_mean,
                        r.impostor_max,
                        r.failed
                    ));
                }
            }
            print(&out)
        }
        Format::Table => print(&render("simulate.txt", &report)?),
    }
}
