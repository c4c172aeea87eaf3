//! `wfiris simulate`: iris score against object distance for each camera (the paper's Figs. 12, 13, 21), for a
//! pair of eyes or a population.

use std::path::PathBuf;

use clap::Args;
use wfiris_capture::Scene;
use wfiris_decode::DecodeMode;
use wfiris_experiment::captures::{score_series, Series};
use wfiris_experiment::{
    check_enrol_captures, check_iris_diameter_mm, check_sources, real_pair, run_cameras,
    run_population_cameras, synthetic_pair, CameraResult, Criteria, ExperimentError, EyeSource,
    PopulationReport, PopulationSpec, Settings, SweepReport,
};
use wfiris_iris::Pipeline;
use wfiris_optics::spec::{Falloff, PhotometryOverrides};
use wfiris_optics::Camera;
use wfiris_report::charts::{population_chart, quality_chart, score_chart};
use wfiris_report::templates::render;

use crate::error::{CliError, CliResult};
use crate::iris_cmd::RecognitionArgs;
use crate::optics_cmd::distances_mm;
use crate::output::{bar, check_figure_path, print, show, to_json, Format};

/// The cameras `simulate` compares unless told otherwise.
pub const DEFAULT_OPTICS: &str = "traditional,commercial-f8,wfc-cubic";

#[derive(Args)]
pub struct SimulateArgs {
    /// Cameras: preset names or camera files, comma-separated [default: traditional,commercial-f8,wfc-cubic; with
    /// --captures, the series' cameras, presets by name].
    #[arg(long)]
    optics: Option<String>,
    /// Object distances, inches (list or START:STOP:STEP). The default, 12–40 in, reaches well past the paper's
    /// 18–28 in on both sides, so that a depth of field is not cut off by the sweep (one that reaches its end is
    /// flagged as a lower bound); the paper's protocol is 18:28:0.5.
    #[arg(
        long = "distances-in",
        default_value = "12:40:0.5",
        allow_hyphen_values = true
    )]
    distances: String,
    /// Object distances the decoding filters are designed over, inches: the camera's design range, which the sweep
    /// does not change (the ends filter serves distances past it, as `wfiris decode` does). `--decode oracle`
    /// designs a filter per swept distance instead.
    #[arg(
        long = "design-distances-in",
        default_value = "18:28:0.5",
        allow_hyphen_values = true
    )]
    design_distances: String,
    #[arg(long, default_value_t = 10)]
    trials: usize,
    /// none, single, bank3 or oracle (applies to cameras with a phase mask; plain lenses are not decoded).
    #[arg(long, default_value = "bank3")]
    decode: String,
    /// Decode frames with the corneal reflection left in: by default the decoder fits it to the clipped pixels and
    /// takes it out first (docs/simulation.md, "The corneal reflection").
    #[arg(long)]
    keep_reflection: bool,
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
    /// Write the score-vs-distance figure here (PNG or SVG).
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Write the ISO/IEC 29794-6 quality-vs-distance figure here (PNG or SVG): median sharpness and usable iris
    /// area of the frames recognition saw.
    #[arg(long, conflicts_with = "population")]
    plot_quality: Option<PathBuf>,
    #[command(flatten)]
    pair: PairArgs,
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
    /// Population mode: best-focus captures each eye is enrolled with (1–16); a probe scores the best over them.
    /// Synthetic eyes draw them from images of their own, real eyes from their first image and then their other
    /// sessions' images (never the probes), each capture with its own noise.
    #[arg(long, default_value_t = 1, requires = "population")]
    enrol_captures: usize,
    /// Score a capture series instead of simulating: a folder with manifest.json (written by `wfiris capture`, or by
    /// a camera on a rail; docs/formats.md). Distances and trials are the series'; --optics gives camera files for
    /// cameras of the series that are not presets.
    #[arg(long, conflicts_with_all = ["population", "eyes", "enrolled", "impostor", "sources", "seed", "trials", "distances"])]
    captures: Option<PathBuf>,
    #[command(flatten)]
    light: LightArgs,
    #[command(flatten)]
    recognition: RecognitionArgs,
}

/// Overrides of the cameras' photometry (their camera files' `[illumination]` and `[sensor]`), the same for every
/// camera of the run.
#[derive(Args, Default)]
pub struct LightArgs {
    /// Illuminator irradiance at the eye, mW/cm², at the illumination's reference distance (default 1 at 21.5 in).
    #[arg(long = "irradiance-mw-per-cm2")]
    pub irradiance_mw_per_cm2: Option<f64>,
    /// How the irradiance falls with distance: inverse-square (a source beside the lens) or none.
    #[arg(long, value_parser = ["inverse-square", "none"])]
    pub falloff: Option<String>,
    /// Exposure time, ms (default 10).
    #[arg(long = "exposure-ms")]
    pub exposure_ms: Option<f64>,
    /// Sensor full well, e⁻ (default 20,000).
    #[arg(long = "full-well-e")]
    pub full_well_e: Option<f64>,
    /// Sensor read noise, e⁻ RMS (default 10).
    #[arg(long = "read-noise-e")]
    pub read_noise_e: Option<f64>,
    /// Sensor quantum efficiency at the wavelength (default 0.18).
    #[arg(long = "quantum-efficiency")]
    pub quantum_efficiency: Option<f64>,
    /// The cornea's specular reflectance (default 0.025): the corneal reflection of the illuminator, drawn at its
    /// true radiance and blurred before the sensor clips it; 0 draws none.
    #[arg(long = "cornea-reflectance")]
    pub cornea_reflectance: Option<f64>,
}

impl LightArgs {
    /// `camera` with these overrides ([`Camera::with_photometry`]), checked as a camera file is.
    pub fn apply(&self, camera: Camera) -> CliResult<Camera> {
        let o = PhotometryOverrides {
            irradiance_mw_per_cm2: self.irradiance_mw_per_cm2,
            falloff: self.falloff.as_deref().map(|f| match f {
                "none" => Falloff::None,
                _ => Falloff::InverseSquare,
            }),
            exposure_ms: self.exposure_ms,
            full_well_e: self.full_well_e,
            read_noise_e: self.read_noise_e,
            quantum_efficiency: self.quantum_efficiency,
            cornea_reflectance: self.cornea_reflectance,
        };
        Ok(camera.with_photometry(&o)?)
    }
}

/// The eyes a sweep or a capture series images: the synthetic pair, or two real eyes of a folder.
#[derive(Args)]
pub struct PairArgs {
    /// Source images per synthetic eye (captures cycle through them).
    #[arg(long, default_value_t = 3)]
    pub sources: u32,
    #[arg(long, default_value_t = 2005)]
    pub seed: u64,
    /// Real eyes: a folder with one sub-folder of best-focus images per eye (the evaluate layout).
    #[arg(long)]
    pub eyes: Option<PathBuf>,
    /// With --eyes: the enrolled eye's folder name.
    #[arg(long, requires = "eyes")]
    pub enrolled: Option<String>,
    /// With --eyes: the impostor eye's folder name.
    #[arg(long, requires = "eyes")]
    pub impostor: Option<String>,
    /// Iris diameter the distance estimate assumes for real eyes, mm; each real eye's own (which sets its scale) is
    /// modelled as this × the adult spread (±3.6 % SD), fixed by the eye's name.
    #[arg(long, default_value_t = 11.0)]
    pub iris_diameter_mm: f64,
}

impl PairArgs {
    /// Checks the counts and sizes before any work.
    pub fn check(&self) -> CliResult {
        check_sources(self.sources).map_err(as_option)?;
        check_iris_diameter_mm(self.iris_diameter_mm).map_err(as_option)
    }

    /// (enrolled, impostor, enrolment reference): the synthetic default, or the real eyes named.
    pub fn pair(&self, pipeline: &Pipeline) -> CliResult<(EyeSource, EyeSource, Scene)> {
        match &self.eyes {
            None => Ok(synthetic_pair(self.sources, self.seed)),
            Some(dir) => {
                let (Some(e), Some(i)) = (&self.enrolled, &self.impostor) else {
                    return Err(CliError::input(
                        "--eyes needs --enrolled ID and --impostor ID",
                    ));
                };
                real_pair(&pipeline.config().segment, dir, e, i, self.iris_diameter_mm)
                    .map_err(as_option)
            }
        }
    }
}

/// The cameras of a comma-separated list (presets or camera files), each checked at every distance.
pub fn cameras(list: &str, distances_mm: &[f64]) -> CliResult<Vec<Camera>> {
    let cameras = list
        .split(',')
        .map(|name| Camera::resolve(name.trim()))
        .collect::<Result<Vec<_>, _>>()?;
    for c in &cameras {
        for &d in distances_mm {
            c.check_distance(d)?;
        }
    }
    Ok(cameras)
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
    args.pair.check()?;
    for path in [&args.plot, &args.plot_quality].into_iter().flatten() {
        check_figure_path(path)?;
    }
    let mut settings = Settings {
        decode,
        seed: args.pair.seed,
        ..Settings::paper_with(
            distances_mm("--distances-in", &args.distances)?,
            args.trials,
        )
    };
    settings.design_distances_mm = distances_mm("--design-distances-in", &args.design_distances)?;
    settings.filter.remove_reflection = !args.keep_reflection;
    let bar = bar();
    let progress = |p: wfiris_experiment::Progress| show(&bar, p.stage, p.done, p.total);
    if let Some(dir) = &args.captures {
        check_iris_diameter_mm(args.pair.iris_diameter_mm).map_err(as_option)?;
        let series = Series::open(dir)?;
        let cameras = series_cameras(&series, args.optics.as_deref())?;
        let results = score_series(
            &pipeline,
            &series,
            &cameras,
            &settings,
            args.pair.iris_diameter_mm,
            &progress,
        )
        .map_err(as_option)?;
        bar.finish_and_clear();
        return report(&args, results, pipeline.config().matching.threshold);
    }
    let cameras = cameras(
        args.optics.as_deref().unwrap_or(DEFAULT_OPTICS),
        &settings.distances_mm,
    )?
    .into_iter()
    .map(|c| args.light.apply(c))
    .collect::<CliResult<Vec<_>>>()?;
    if let Some(spec) = &args.population {
        let criteria = Criteria {
            fmr: args.fmr,
            max_fnmr: args.max_fnmr,
        };
        criteria.validate().map_err(as_option)?;
        check_enrol_captures(args.enrol_captures).map_err(as_option)?;
        let population = PopulationSpec::parse(spec)
            .build(
                &pipeline.config().segment,
                args.pair.sources,
                args.pair.seed,
                args.enrol_captures,
                args.pair.iris_diameter_mm,
            )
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
            args.enrol_captures,
            &progress,
        )
        .map_err(as_option)?;
        bar.finish_and_clear();
        if let Some(path) = &args.plot {
            population_chart(&results).render(path)?;
        }
        let report = PopulationReport::new(&population, settings.trials, results);
        return match args.format {
            Format::Json => print(&to_json(&report)),
            Format::Csv => print(&render("population.csv", &report)?),
            Format::Table => print(&render("population.txt", &report)?),
        };
    }
    let (enrolled, impostor, enrol) = args.pair.pair(&pipeline)?;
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
    report(&args, results, pipeline.config().matching.threshold)
}

/// The cameras of a capture series: each of `optics` (presets or camera files) whose name the series uses, and
/// the presets of the others' names.
fn series_cameras(series: &Series, optics: Option<&str>) -> CliResult<Vec<Camera>> {
    let given = match optics {
        Some(list) => list
            .split(',')
            .map(|name| Camera::resolve(name.trim()))
            .collect::<Result<Vec<_>, _>>()?,
        None => Vec::new(),
    };
    series
        .camera_names()
        .iter()
        .map(|name| match given.iter().find(|c| c.name() == name) {
            Some(c) => Ok(c.clone()),
            None => Camera::preset(name).map_err(|_| {
                CliError::input(format!(
                    "--captures: the series' camera '{name}' is not a preset: give its camera file with --optics"
                ))
            }),
        })
        .collect()
}

/// A sweep's report: the figure if asked, and the table, JSON or CSV.
fn report(args: &SimulateArgs, results: Vec<CameraResult>, threshold: f64) -> CliResult {
    if let Some(path) = &args.plot {
        score_chart(&results, threshold).render(path)?;
    }
    if let Some(path) = &args.plot_quality {
        quality_chart(&results).render(path)?;
    }
    let report = SweepReport { cameras: results };
    match args.format {
        Format::Json => print(&to_json(&report)),
        Format::Csv => print(&render("simulate.csv", &report)?),
        Format::Table => print(&render("simulate.txt", &report)?),
    }
}
