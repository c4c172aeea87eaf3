//! `wfiris simulate`: iris score against object distance for each camera (the paper's Figs. 12, 13, 21).

use std::path::PathBuf;

use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use serde::Serialize;
use wfiris_capture::{Detector, Scene};
use wfiris_decode::{DecodeMode, FilterDesign};
use wfiris_experiment::{enroll, run_camera, CameraResult, EyeSource, Settings};
use wfiris_figures::{LineChart, Series};
use wfiris_optics::Camera;
use wfiris_synth::{render, EyeIdentity, SceneConfig, Side};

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

/// Real eyes from `dir`: the enrolled eye's first image is the enrolment reference and the probes cycle through the
/// other images of its session (the paper's rig took its probes in one sitting); the impostor uses its first
/// session. Each image's scale comes from its segmented iris diameter taken as `iris_mm`.
fn real_eyes(
    pipeline: &wfiris_iris::Pipeline,
    dir: &std::path::Path,
    enrolled: &str,
    impostor: &str,
    iris_mm: f64,
) -> CliResult<(EyeSource, Vec<Scene>, EyeSource)> {
    let load = |name: &str| -> CliResult<Vec<(PathBuf, Scene)>> {
        let folder = dir.join(name);
        let mut files: Vec<PathBuf> = std::fs::read_dir(&folder)
            .map_err(|e| CliError::input(format!("{}: {e}", folder.display())))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.is_file())
            .collect();
        files.sort();
        let mut out = Vec::new();
        for f in files {
            let Ok(img) = wfiris_iris::GreyImage::open(&f) else {
                continue;
            };
            let seg = wfiris_iris::segment(&img, &pipeline.config().segment)
                .map_err(|e| CliError::input(format!("{}: {e}", f.display())))?;
            let scene = Scene::from_iris(img, 2.0 * seg.limbus.r as f64, iris_mm)
                .map_err(|e| CliError::input(e.to_string()))?;
            out.push((f, scene));
        }
        if out.is_empty() {
            return Err(CliError::input(format!(
                "{}: no readable eye images",
                folder.display()
            )));
        }
        Ok(out)
    };
    let mut own = load(enrolled)?;
    let (first_path, first) = own.remove(0);
    let session = session_of(&first_path);
    let same: Vec<Scene> = own
        .iter()
        .filter(|(p, _)| session.is_none() || session_of(p) == session)
        .map(|(_, s)| s.clone())
        .collect();
    let probes = if same.is_empty() {
        vec![first.clone()]
    } else {
        same
    };
    let other = load(impostor)?;
    let other_session = session_of(&other[0].0);
    let other_scenes: Vec<Scene> = other
        .iter()
        .filter(|(p, _)| other_session.is_none() || session_of(p) == other_session)
        .map(|(_, s)| s.clone())
        .collect();
    Ok((
        EyeSource {
            name: enrolled.to_string(),
            scenes: probes,
            iris_diameter_mm: iris_mm,
        },
        vec![first],
        EyeSource {
            name: impostor.to_string(),
            scenes: other_scenes,
            iris_diameter_mm: iris_mm,
        },
    ))
}

#[derive(Serialize)]
struct Report {
    cameras: Vec<CameraResult>,
}

/// The synthetic default: person 1's left eye enrolled (from its image 0), the same person's right eye as the
/// impostor (paper Sec. 4); probes cycle through images 1..=sources of each.
pub fn synthetic_eyes(sources: u32, seed: u64) -> CliResult<((EyeSource, EyeSource), Vec<Scene>)> {
    let scene = SceneConfig {
        width: 700,
        height: 620,
        px_per_mm: 40.0,
        seed,
        ..SceneConfig::default()
    };
    let make = |side: Side| -> CliResult<EyeSource> {
        let eye = EyeIdentity::new(seed, 1, side);
        let scenes = (1..=sources.max(1))
            .map(|k| Scene {
                image: render(&eye, k, &scene).0,
                mm_per_px: 1.0 / scene.px_per_mm,
            })
            .collect();
        Ok(EyeSource {
            name: format!("001{}", side.letter()),
            scenes,
            iris_diameter_mm: 2.0 * eye.iris_radius_mm,
        })
    };
    let left = EyeIdentity::new(seed, 1, Side::Left);
    let enrol = vec![Scene {
        image: render(&left, 0, &scene).0,
        mm_per_px: 1.0 / scene.px_per_mm,
    }];
    Ok(((make(Side::Left)?, make(Side::Right)?), enrol))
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
    let settings = Settings {
        distances_mm: distances.clone(),
        trials: args.trials,
        decode,
        detector: Detector::default(),
        filter: FilterDesign::default(),
        seed: args.seed,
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
