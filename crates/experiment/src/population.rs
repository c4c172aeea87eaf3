//! The imaging volume as a statistic (issue 4): every eye of a population enrolled, then at every distance `trials`
//! captures of every eye scored against every enrolment — genuine against its own, impostor against the others —
//! and the false non-match rate at a fixed false-match rate against distance.

use rayon::prelude::*;
use serde::Serialize;
use wfiris_decode::DecodeMode;
use wfiris_iris::metrics::Roc;
use wfiris_iris::{IrisCode, Pipeline};
use wfiris_optics::units::MM_PER_IN;
use wfiris_optics::Camera;

use crate::error::ExperimentError;
use crate::eyes::{EyeSource, Population};
use crate::metrics::contiguous_range;
use crate::progress::Progress;
use crate::rig::{check_enrol_captures, enroll_captures, Rig};
use crate::settings::Settings;
use crate::sweep::{mean, round_in};

/// One distance of a population run.
#[derive(Debug, Clone, Serialize)]
pub struct PopulationRow {
    pub distance_in: f64,
    pub genuine_mean: f64,
    pub impostor_mean: f64,
    /// The score at which this distance's impostor comparisons reach the target FMR.
    pub threshold_at_fmr: f64,
    /// Genuine comparisons below `threshold_at_fmr` (failed captures count as non-matches).
    pub fnmr_at_fmr: f64,
    /// At the fixed decision threshold (0.3): the error rates a deployed system would see.
    pub fnmr_at_threshold: f64,
    pub fmr_at_threshold: f64,
    pub genuine_comparisons: usize,
    pub impostor_comparisons: usize,
    pub failed: usize,
}

/// A camera over a population: the imaging volume as a statistic.
#[derive(Debug, Clone, Serialize)]
pub struct PopulationResult {
    pub optics: String,
    pub decode: DecodeMode,
    pub eyes: usize,
    /// Templates each eye is enrolled with; a probe's score against an eye is the best over them.
    pub enrol_captures: usize,
    pub fmr: f64,
    /// The largest FNMR allowed inside the range (default 1 %).
    pub max_fnmr: f64,
    /// The contiguous range around focus where FNMR at the target FMR ≤ `max_fnmr`, and its length.
    pub range_in: Option<(f64, f64)>,
    pub depth_in: f64,
    pub rows: Vec<PopulationRow>,
}

/// The population's operating point: FNMR is read at false-match rate `fmr`, and the range is where it stays
/// ≤ `max_fnmr`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Criteria {
    pub fmr: f64,
    pub max_fnmr: f64,
}

impl Default for Criteria {
    fn default() -> Self {
        Self {
            fmr: 1e-3,
            max_fnmr: 0.01,
        }
    }
}

impl Criteria {
    /// Both rates in (0, 1).
    pub fn validate(&self) -> Result<(), ExperimentError> {
        for (field, v) in [("fmr", self.fmr), ("max_fnmr", self.max_fnmr)] {
            if !(v > 0.0 && v < 1.0) {
                return Err(ExperimentError::Invalid {
                    field,
                    reason: format!("must be in (0, 1), got {v}"),
                });
            }
        }
        Ok(())
    }
}

/// Every eye enrolled (best-focus `traditional` captures, `enrolled[i]` its templates), then at every distance
/// `trials` captures of every eye scored against every enrolment — the best over its templates ([`Rig::score_best`]):
/// genuine against its own, impostor against the others.
pub fn run_population(
    pipeline: &Pipeline,
    camera: &Camera,
    enrolled: &[Vec<IrisCode>],
    eyes: &[EyeSource],
    settings: &Settings,
    criteria: Criteria,
    progress: &(dyn Fn() + Sync),
) -> Result<PopulationResult, ExperimentError> {
    let Criteria { fmr, max_fnmr } = criteria;
    let rig = Rig::new(pipeline, camera, settings)?;
    let threshold = pipeline.config().matching.threshold;
    let rows = settings
        .distances_mm
        .par_iter()
        .map(|&d| -> Result<PopulationRow, ExperimentError> {
            let at = rig.at(d)?;
            let (mut genuine, mut impostor) = (Vec::new(), Vec::new());
            let mut failed = 0;
            for (i, eye) in eyes.iter().enumerate() {
                for probe in at.probe_codes(eye, i)? {
                    failed += probe.code.is_none() as usize;
                    for (j, e) in enrolled.iter().enumerate() {
                        let s = rig.score_best(&probe.code, e);
                        if i == j {
                            genuine.push(s);
                        } else {
                            impostor.push(s);
                        }
                    }
                }
            }
            progress();
            // Failed captures score 0 against every enrolment: counted among the genuine scores, not apart.
            let roc = Roc::new(&genuine, 0, &impostor);
            let t = roc.threshold_at_fmr(fmr);
            Ok(PopulationRow {
                distance_in: round_in(d),
                genuine_mean: mean(&genuine),
                impostor_mean: mean(&impostor),
                threshold_at_fmr: t,
                fnmr_at_fmr: roc.fnmr(t),
                fnmr_at_threshold: roc.fnmr(threshold),
                fmr_at_threshold: roc.fmr(threshold),
                genuine_comparisons: genuine.len(),
                impostor_comparisons: impostor.len(),
                failed,
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    let focus_in = camera.focus_distance_mm() / MM_PER_IN;
    let (range_in, depth_in) = contiguous_range(
        &rows,
        focus_in,
        |r| r.distance_in,
        |r| r.fnmr_at_fmr <= max_fnmr,
    );
    Ok(PopulationResult {
        optics: camera.name().to_string(),
        decode: rig.decoder().mode(),
        eyes: eyes.len(),
        enrol_captures: enrolled.iter().map(Vec::len).max().unwrap_or(0),
        fmr,
        max_fnmr,
        range_in,
        depth_in,
        rows,
    })
}

/// Enrols every eye of `population` with `enrol_captures` templates ([`enroll_captures`], on all cores) and runs
/// every camera, reporting after each enrolment and each distance.
pub fn run_population_cameras(
    pipeline: &Pipeline,
    cameras: &[Camera],
    population: &Population,
    settings: &Settings,
    criteria: Criteria,
    enrol_captures: usize,
    progress: &(dyn Fn(Progress) + Sync),
) -> Result<Vec<PopulationResult>, ExperimentError> {
    criteria.validate()?;
    check_enrol_captures(enrol_captures)?;
    let eyes = &population.eyes;
    settings.validate(cameras.len(), eyes.len(), eyes.len())?;
    let total = eyes.len() + cameras.len() * settings.distances_mm.len();
    let done = std::sync::atomic::AtomicUsize::new(0);
    let tick = |stage: &str| {
        let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
        progress(Progress::new(stage, n, total));
    };
    let enrolled = eyes
        .par_iter()
        .map(|(eye, references)| {
            let codes = enroll_captures(pipeline, &eye.name, references, enrol_captures, settings);
            tick("enrolling");
            codes
        })
        .collect::<Result<Vec<_>, _>>()?;
    let probes: Vec<EyeSource> = eyes.iter().map(|(e, _)| e.clone()).collect();
    cameras
        .iter()
        .map(|camera| {
            run_population(
                pipeline,
                camera,
                &enrolled,
                &probes,
                settings,
                criteria,
                &|| tick(camera.name()),
            )
        })
        .collect()
}
