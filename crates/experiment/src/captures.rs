//! The sweep's raw frames, made without scoring them: the rail experiment of the paper's Figs. 12 and 13 (each eye
//! at each distance, `trials` frames) as files another recogniser — or wfiris, later — can read.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use wfiris_decode::DecodeMode;
use wfiris_image::{FrameMeta, GreyImage};
use wfiris_iris::Pipeline;
use wfiris_optics::Camera;

use crate::error::ExperimentError;
use crate::eyes::EyeSource;
use crate::progress::Progress;
use crate::rig::{trial_seed, Rig};
use crate::settings::Settings;
use crate::sweep::round_in;

/// Which eye of the sweep's pair a frame shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Role {
    Enrolled,
    Impostor,
}

impl Role {
    /// The eye's noise stream in the sweep (0 enrolled, 1 impostor).
    pub fn stream(self) -> usize {
        match self {
            Role::Enrolled => 0,
            Role::Impostor => 1,
        }
    }
}

/// One raw frame of a capture series: what made it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CaptureRecord {
    pub optics: String,
    pub eye: String,
    pub role: Role,
    pub distance_in: f64,
    pub distance_mm: f64,
    /// The capture's index at this distance, from 0.
    pub trial: usize,
    /// The noise seed of this capture ([`trial_seed`]).
    pub seed: u64,
}

/// Captures, for every camera, distance and trial of `settings`, a raw (undecoded) frame of each eye in `eyes`, and
/// hands it to `each` (which writes it, say); returns the records in camera, distance, eye, trial order. The frames
/// are exactly those the sweep decodes and scores (same seeds, same source images).
pub fn capture_series(
    pipeline: &Pipeline,
    cameras: &[Camera],
    settings: &Settings,
    eyes: &[(Role, &EyeSource)],
    each: &(dyn Fn(&CaptureRecord, GreyImage) -> Result<(), ExperimentError> + Sync),
    progress: &(dyn Fn(Progress) + Sync),
) -> Result<Vec<CaptureRecord>, ExperimentError> {
    settings.validate(cameras.len(), eyes.len(), 0)?;
    // Raw frames only: no filters to design.
    let raw = Settings {
        decode: DecodeMode::None,
        ..settings.clone()
    };
    let total = cameras.len() * settings.distances_mm.len();
    let done = std::sync::atomic::AtomicUsize::new(0);
    let mut records = Vec::new();
    for camera in cameras {
        let rig = Rig::new(pipeline, camera, &raw)?;
        let per_distance = settings
            .distances_mm
            .par_iter()
            .map(|&d| -> Result<Vec<CaptureRecord>, ExperimentError> {
                let at = rig.at(d)?;
                let mut out = Vec::new();
                for &(role, eye) in eyes {
                    for trial in 0..settings.trials {
                        let record = CaptureRecord {
                            optics: camera.name().to_string(),
                            eye: eye.name.clone(),
                            role,
                            distance_in: round_in(d),
                            distance_mm: d,
                            trial,
                            seed: trial_seed(settings.seed, d, role.stream(), trial),
                        };
                        each(&record, at.trial_capture(eye, role.stream(), trial)?)?;
                        out.push(record);
                    }
                }
                let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
                progress(Progress::new(camera.name(), n, total));
                Ok(out)
            })
            .collect::<Result<Vec<_>, _>>()?;
        records.extend(per_distance.into_iter().flatten());
    }
    Ok(records)
}

/// The series' manifest (docs/formats.md): the frames of a capture series and what made each.
#[derive(Serialize, Deserialize)]
pub struct Manifest {
    pub format: String,
    pub version: u32,
    pub seed: u64,
    pub trials: usize,
    pub adc_bits: u32,
    pub depth: u32,
    pub enrolled: String,
    pub impostor: String,
    /// The enrolment frame, relative to the manifest.
    pub enrolment: String,
    /// Ground truth, for checking estimators against: never read by wfiris's estimators.
    pub truth_iris_diameter_mm: std::collections::BTreeMap<String, f64>,
    pub frames: Vec<ManifestFrame>,
}

#[derive(Serialize, Deserialize)]
pub struct ManifestFrame {
    /// Relative to the manifest.
    pub path: String,
    #[serde(flatten)]
    pub record: CaptureRecord,
}

/// The `tEXt` metadata of a series' frame: what made it (docs/formats.md, Camera frames).
pub fn frame_meta(r: &CaptureRecord) -> FrameMeta {
    let mut m = FrameMeta::new();
    m.insert("optics".into(), r.optics.clone());
    m.insert("eye".into(), r.eye.clone());
    m.insert(
        "role".into(),
        match r.role {
            Role::Enrolled => "enrolled".into(),
            Role::Impostor => "impostor".into(),
        },
    );
    m.insert("distance_in".into(), r.distance_in.to_string());
    m.insert("distance_mm".into(), r.distance_mm.to_string());
    m.insert("trial".into(), r.trial.to_string());
    m.insert("seed".into(), r.seed.to_string());
    m.insert(
        "software".into(),
        format!("wfiris {}", env!("CARGO_PKG_VERSION")),
    );
    m
}

/// A name (a camera's, an eye's) as one folder name inside the series: a name of `../x` or `a/b` must not write
/// outside it.
fn path_component(name: &str) -> String {
    let safe: String = name
        .chars()
        .map(|c| {
            if matches!(c, '/' | '\\' | ':') {
                '_'
            } else {
                c
            }
        })
        .collect();
    match safe.as_str() {
        "" | "." | ".." => "_".into(),
        _ => safe,
    }
}

/// Where a frame goes in a series, relative to its manifest: `OPTICS/EYE/<D>in_<T>.png`.
pub fn series_path(r: &CaptureRecord) -> String {
    format!(
        "{}/{}/{}in_{}.png",
        path_component(&r.optics),
        path_component(&r.eye),
        r.distance_in,
        r.trial
    )
}
