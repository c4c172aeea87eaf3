//! `wfiris simulate`: iris score against object distance for each camera (the paper's Figs. 12, 13, 21).

use std::path::PathBuf;

use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use serde::Serialize;
use wfiris_capture::{Detector, Scene};
use wfiris_decode::{DecodeMode, FilterDesign};
use wfiris_experiment::{
    enroll, run_camera, run_population, synthetic_eye, synthetic_pair, synthetic_scene,
    CameraResult, Criteria, EyeSource, PopulationResult, Settings,
};
use wfiris_figures::{LineChart, Series};
use wfiris_optics::Camera;
use wfiris_synth::{EyeIdentity, Side};

use crate::error::{CliError, CliResult};
use crate::iris_cmd::RecognitionArgs;
use crate::optics_cmd::distances_mm;
use crate::output::{ensure_parent, print, to_json, Format};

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
    #[arg(long)]
    enrolled: Option<String>,
    /// With --eyes: the impostor eye's folder name.
    #[arg(long)]
    impostor: Option<String>,
    /// Population mode: N synthetic eyes, or a folder of eyes (the evaluate layout). Reports per distance the FNMR
    /// at --fmr and the range where it stays ≤ --max-fnmr.
    #[arg(long, conflicts_with_all = ["eyes", "enrolled", "impostor"])]
    population: Option<String>,
    /// Population mode: the false-match rate the FNMR is reported at.
    #[arg(long, default_value_t = 1e-3)]
    fmr: f64,
    /// Population mode: the largest FNMR inside the reported range.
    #[arg(long, default_value_t = 0.01)]
    max_fnmr: f64,
    /// Iris diameter assumed for real eyes' scale and for the distance estimate, mm.
    #[arg(long, default_value_t = 11.0)]
    iris_diameter_mm: f64,
    #[command(flatten)]
    recognition: RecognitionArgs,
}

/// CASIA-style names NNN_S_K.ext: the session S, if the name has that shape.
fn session_of(path: &std::path::Path) -> Option<String> {
    let stem = path.file_stem()?.to_str()?;
    let parts: Vec<&str> = stem.split('_').collect();
    (parts.len() == 3).then(|| parts[1].to_string())
}

/// The files (or, with `dirs`, the sub-folders) of `dir`, sorted by name.
fn sorted_entries(dir: &std::path::Path, dirs: bool) -> std::io::Result<Vec<PathBuf>> {
    let mut out: Vec<PathBuf> = std::fs::read_dir(dir)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| if dirs { p.is_dir() } else { p.is_file() })
        .collect();
    out.sort();
    Ok(out)
}

/// The readable, segmentable images of one eye's folder with their scale (iris diameter taken as `iris_mm`), sorted
/// by name, and how many images were skipped.
fn load_eye(
    pipeline: &wfiris_iris::Pipeline,
    folder: &std::path::Path,
    iris_mm: f64,
) -> CliResult<(Vec<(PathBuf, Scene)>, usize)> {
    let files = sorted_entries(folder, false)
        .map_err(|e| CliError::input(format!("{}: {e}", folder.display())))?;
    let (mut out, mut skipped) = (Vec::new(), 0);
    for f in files {
        let Ok(img) = wfiris_iris::GreyImage::open(&f) else {
            continue;
        };
        let Ok(seg) = wfiris_iris::segment(&img, &pipeline.config().segment) else {
            skipped += 1;
            continue;
        };
        let scene = Scene::from_iris(img, 2.0 * seg.limbus.r as f64, iris_mm)
            .map_err(|e| CliError::input(e.to_string()))?;
        out.push((f, scene));
    }
    if out.is_empty() {
        return Err(CliError::input(format!(
            "{}: no readable, segmentable eye images",
            folder.display()
        )));
    }
    Ok((out, skipped))
}

/// One real eye: its first image is the enrolment reference and the probes cycle through the other images of its
/// session (the paper's rig took its probes in one sitting), or the first image again if it has no others.
fn real_eye(images: Vec<(PathBuf, Scene)>, name: &str, iris_mm: f64) -> (EyeSource, Scene) {
    let mut own = images;
    let (first_path, first) = own.remove(0);
    let session = session_of(&first_path);
    let same: Vec<Scene> = own
        .into_iter()
        .filter(|(p, _)| session.is_none() || session_of(p) == session)
        .map(|(_, s)| s)
        .collect();
    let probes = if same.is_empty() {
        vec![first.clone()]
    } else {
        same
    };
    (
        EyeSource {
            name: name.to_string(),
            scenes: probes,
            iris_diameter_mm: iris_mm,
        },
        first,
    )
}

/// Real eyes from `dir`: the enrolled eye as [`real_eye`]; the impostor's probes are its first session.
fn real_eyes(
    pipeline: &wfiris_iris::Pipeline,
    dir: &std::path::Path,
    enrolled: &str,
    impostor: &str,
    iris_mm: f64,
) -> CliResult<(EyeSource, Vec<Scene>, EyeSource)> {
    let (own, _) = load_eye(pipeline, &dir.join(enrolled), iris_mm)?;
    let (eye, first) = real_eye(own, enrolled, iris_mm);
    let (other, _) = load_eye(pipeline, &dir.join(impostor), iris_mm)?;
    let other_session = session_of(&other[0].0);
    let other_scenes: Vec<Scene> = other
        .into_iter()
        .filter(|(p, _)| other_session.is_none() || session_of(p) == other_session)
        .map(|(_, s)| s)
        .collect();
    Ok((
        eye,
        vec![first],
        EyeSource {
            name: impostor.to_string(),
            scenes: other_scenes,
            iris_diameter_mm: iris_mm,
        },
    ))
}

/// A population: each eye with its enrolment reference, a description, and the images that could not be used.
struct Population {
    eyes: Vec<(EyeSource, Scene)>,
    description: String,
    skipped: usize,
}

/// The population: every eye folder of `dir` (the evaluate layout), or `n` synthetic eyes (persons 1, 2, … both
/// sides).
fn population(
    pipeline: &wfiris_iris::Pipeline,
    spec: &str,
    sources: u32,
    seed: u64,
    iris_mm: f64,
) -> CliResult<Population> {
    if let Ok(n) = spec.parse::<usize>() {
        if n < 2 {
            return Err(CliError::input("--population: at least 2 eyes"));
        }
        let cfg = synthetic_scene(seed);
        let eyes = (0..n)
            .map(|i| {
                let side = if i % 2 == 0 { Side::Left } else { Side::Right };
                let id = EyeIdentity::new(seed, (i / 2 + 1) as u32, side);
                synthetic_eye(&id, sources, &cfg)
            })
            .collect();
        return Ok(Population {
            eyes,
            description: format!("{n} synthetic eyes"),
            skipped: 0,
        });
    }
    let dir = std::path::Path::new(spec);
    let folders = sorted_entries(dir, true)
        .map_err(|e| CliError::input(format!("--population {}: {e}", dir.display())))?;
    let (mut eyes, mut skipped) = (Vec::new(), 0);
    for folder in &folders {
        let name = folder
            .file_name()
            .map_or(String::new(), |n| n.to_string_lossy().to_string());
        match load_eye(pipeline, folder, iris_mm) {
            Ok((images, s)) => {
                skipped += s;
                eyes.push(real_eye(images, &name, iris_mm));
            }
            Err(_) => skipped += 1,
        }
    }
    if eyes.len() < 2 {
        return Err(CliError::input(format!(
            "--population {}: needs at least 2 eye folders with segmentable images",
            dir.display()
        )));
    }
    Ok(Population {
        description: format!("{} eyes from {}", eyes.len(), dir.display()),
        eyes,
        skipped,
    })
}

#[derive(Serialize)]
struct Report {
    cameras: Vec<CameraResult>,
}

/// The synthetic default pair (see [`wfiris_experiment::synthetic_pair`]).
pub fn synthetic_eyes(sources: u32, seed: u64) -> CliResult<((EyeSource, EyeSource), Vec<Scene>)> {
    let (left, right, enrol) = synthetic_pair(sources, seed);
    Ok(((left, right), vec![enrol]))
}

pub fn run(args: SimulateArgs) -> CliResult {
    let pipeline = args.recognition.pipeline()?;
    let distances = distances_mm("--distances-in", &args.distances)?;
    let decode = DecodeMode::parse(&args.decode).ok_or_else(|| {
        CliError::input(format!(
            "--decode: unknown mode '{}' (none, single, bank3, oracle)",
            args.decode
        ))
    })?;
    if args.trials == 0 {
        return Err(CliError::input("--trials must be at least 1"));
    }
    let cameras = args
        .optics
        .split(',')
        .map(|name| Camera::resolve(name.trim()))
        .collect::<Result<Vec<_>, _>>()?;
    for c in &cameras {
        for &d in &distances {
            c.check_distance(d)?;
        }
    }
    let settings = Settings {
        distances_mm: distances.clone(),
        trials: args.trials,
        decode,
        detector: Detector::default(),
        filter: FilterDesign::default(),
        seed: args.seed,
    };
    if let Some(spec) = &args.population {
        return run_population_mode(&args, &pipeline, &cameras, &settings, spec);
    }
    let (eyes, enrol_scene) = match &args.eyes {
        None => synthetic_eyes(args.sources, args.seed)?,
        Some(dir) => {
            let (Some(e), Some(i)) = (&args.enrolled, &args.impostor) else {
                return Err(CliError::input(
                    "--eyes needs --enrolled ID and --impostor ID",
                ));
            };
            let (enrolled, first, impostor) =
                real_eyes(&pipeline, dir, e, i, args.iris_diameter_mm)?;
            ((enrolled, impostor), first)
        }
    };
    let results = run_cameras(&pipeline, &cameras, &settings, &eyes, enrol_scene)?;
    if let Some(path) = &args.plot {
        ensure_parent(path)?;
        score_figure(&results, pipeline.config().matching.threshold).render(path)?;
    }
    let text = match args.format {
        Format::Json => to_json(&Report { cameras: results }),
        _ => {
            let mut s = String::new();
            for r in &results {
                s.push_str(&format!(
                    "{:<15} decode {:<6} DOF {:.1} in {}  best-focus ratio {:.1}\n",
                    r.optics,
                    format!("{:?}", r.decode).to_lowercase(),
                    r.dof_in,
                    r.dof_range_in
                        .map_or("(none)".into(), |(a, b)| format!("({a}–{b} in)")),
                    r.best_focus_ratio
                ));
            }
            s
        }
    };
    print(&text)
}

#[derive(Serialize)]
struct PopulationReport {
    population: String,
    images_skipped: usize,
    trials: usize,
    cameras: Vec<PopulationResult>,
}

fn run_population_mode(
    args: &SimulateArgs,
    pipeline: &wfiris_iris::Pipeline,
    cameras: &[Camera],
    settings: &Settings,
    spec: &str,
) -> CliResult {
    for (flag, v) in [("--fmr", args.fmr), ("--max-fnmr", args.max_fnmr)] {
        if !(v > 0.0 && v < 1.0) {
            return Err(CliError::input(format!(
                "{flag}: must be in (0, 1), got {v}"
            )));
        }
    }
    let Population {
        eyes,
        description,
        skipped,
    } = population(
        pipeline,
        spec,
        args.sources,
        args.seed,
        args.iris_diameter_mm,
    )?;
    let bar = ProgressBar::new((eyes.len() + cameras.len() * settings.distances_mm.len()) as u64)
        .with_style(
            ProgressStyle::with_template("{msg:>14} {bar:30} {pos}/{len} {elapsed}")
                .expect("static template"),
        );
    bar.set_message("enrolling");
    let enrolled = eyes
        .par_iter()
        .map(|(eye, first)| {
            let source = EyeSource {
                scenes: vec![first.clone()],
                ..eye.clone()
            };
            let code = enroll(pipeline, &source, settings)
                .map_err(|e| CliError::failure(format!("{}: {e}", eye.name)));
            bar.inc(1);
            code
        })
        .collect::<CliResult<Vec<_>>>()?;
    let probes: Vec<EyeSource> = eyes.into_iter().map(|(e, _)| e).collect();
    let mut results = Vec::new();
    for camera in cameras {
        bar.set_message(camera.name().to_string());
        let mut s = settings.clone();
        if camera.mask().is_none() {
            s.decode = DecodeMode::None;
        }
        let r = run_population(
            pipeline,
            camera,
            &enrolled,
            &probes,
            &s,
            Criteria {
                fmr: args.fmr,
                max_fnmr: args.max_fnmr,
            },
            &|| bar.inc(1),
        )
        .map_err(|e| CliError::failure(e.to_string()))?;
        results.push(r);
    }
    bar.finish_and_clear();
    if let Some(path) = &args.plot {
        ensure_parent(path)?;
        population_figure(&results).render(path)?;
    }
    let text = match args.format {
        Format::Json => to_json(&PopulationReport {
            population: description,
            images_skipped: skipped,
            trials: settings.trials,
            cameras: results,
        }),
        _ => {
            let mut s = format!(
                "# {description}, {} trials per eye and distance; FNMR at FMR {}\n",
                settings.trials, args.fmr
            );
            for r in &results {
                s.push_str(&format!(
                    "{:<15} decode {:<6} FNMR ≤ {} % over {:.1} in {}\n",
                    r.optics,
                    format!("{:?}", r.decode).to_lowercase(),
                    100.0 * r.max_fnmr,
                    r.depth_in,
                    r.range_in
                        .map_or("(none)".into(), |(a, b)| format!("({a}–{b} in)")),
                ));
                s.push_str("  distance_in  fnmr_at_fmr  genuine_mean  impostor_mean  failed\n");
                for row in &r.rows {
                    s.push_str(&format!(
                        "  {:>11.2}  {:>11.4}  {:>12.3}  {:>13.3}  {:>6}\n",
                        row.distance_in,
                        row.fnmr_at_fmr,
                        row.genuine_mean,
                        row.impostor_mean,
                        row.failed
                    ));
                }
            }
            s
        }
    };
    print(&text)
}

/// FNMR at the target FMR against distance, one colour per camera, with the 1 % line: the imaging volume as a
/// statistic.
pub fn population_figure(results: &[PopulationResult]) -> LineChart {
    let series = results
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let c = wfiris_figures::PALETTE[i % wfiris_figures::PALETTE.len()];
            Series::line(
                format!("{} ({} eyes)", r.optics, r.eyes),
                r.rows
                    .iter()
                    .map(|row| (row.distance_in, 100.0 * row.fnmr_at_fmr))
                    .collect(),
            )
            .with_markers()
            .with_color([c.0, c.1, c.2])
        })
        .collect();
    LineChart {
        title: format!(
            "false non-match rate at FMR {} against object distance",
            results.first().map_or(1e-3, |r| r.fmr)
        ),
        x_label: "object distance (in)".into(),
        y_label: "FNMR (%)".into(),
        series,
        hlines: results
            .first()
            .map(|r| vec![(100.0 * r.max_fnmr, format!("{} %", 100.0 * r.max_fnmr))])
            .unwrap_or_default(),
        y_range: Some((0.0, 100.0)),
        ..Default::default()
    }
}

/// Enrols the first eye from `enrol_scene` and runs every camera (plain lenses undecoded), with a progress bar.
pub fn run_cameras(
    pipeline: &wfiris_iris::Pipeline,
    cameras: &[Camera],
    settings: &Settings,
    eyes: &(EyeSource, EyeSource),
    enrol_scene: Vec<Scene>,
) -> CliResult<Vec<CameraResult>> {
    let enrol_source = EyeSource {
        scenes: enrol_scene,
        ..eyes.0.clone()
    };
    let enrolled =
        enroll(pipeline, &enrol_source, settings).map_err(|e| CliError::failure(e.to_string()))?;
    let bar = ProgressBar::new((cameras.len() * settings.distances_mm.len()) as u64).with_style(
        ProgressStyle::with_template("{msg:>14} {bar:30} {pos}/{len} {elapsed}")
            .expect("static template"),
    );
    let mut results = Vec::new();
    for camera in cameras {
        bar.set_message(camera.name().to_string());
        let mut s = settings.clone();
        if camera.mask().is_none() {
            s.decode = DecodeMode::None;
        }
        let r = run_camera(pipeline, camera, &enrolled, (&eyes.0, &eyes.1), &s, &|| {
            bar.inc(1)
        })
        .map_err(|e| CliError::failure(e.to_string()))?;
        results.push(r);
    }
    bar.finish_and_clear();
    Ok(results)
}

/// Score against distance, enrolled and impostor eye per camera, with the threshold line (paper Fig. 21).
pub fn score_figure(results: &[CameraResult], threshold: f64) -> LineChart {
    let mut series = Vec::new();
    for (i, r) in results.iter().enumerate() {
        let c = wfiris_figures::PALETTE[i % wfiris_figures::PALETTE.len()];
        let rgb = [c.0, c.1, c.2];
        series.push(
            Series::line(
                format!("{} enrolled", r.optics),
                r.rows
                    .iter()
                    .map(|row| (row.distance_in, row.enrolled_mean))
                    .collect(),
            )
            .with_markers()
            .with_color(rgb),
        );
        series.push(
            Series::line(
                format!("{} other eye", r.optics),
                r.rows
                    .iter()
                    .map(|row| (row.distance_in, row.impostor_mean))
                    .collect(),
            )
            .dashed()
            .with_color(rgb),
        );
    }
    LineChart {
        title: "iris score against object distance".into(),
        x_label: "object distance (in)".into(),
        y_label: "score s = 1 − 2·HD".into(),
        series,
        hlines: vec![(threshold, format!("threshold {threshold}"))],
        y_range: Some((0.0, 1.0)),
        ..Default::default()
    }
}
