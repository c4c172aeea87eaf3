//! The score-against-distance sweep of one eye pair (paper Figs. 12, 13, 21): at each distance, `trials` captures
//! of the enrolled eye and of the impostor, scored against the enrolment; the depth of field is where the enrolled
//! eye's mean reaches the threshold while the impostor stays below it.

use rayon::prelude::*;
use serde::Serialize;
use wfiris_capture::Scene;
use wfiris_decode::DecodeMode;
use wfiris_iris::{IrisCode, IsoQuality, Pipeline};
use wfiris_optics::units::MM_PER_IN;
use wfiris_optics::Camera;

use crate::error::ExperimentError;
use crate::eyes::EyeSource;
use crate::intervals::{
    percentile_interval, resample_indices, Interval, BOOTSTRAP_REPLICATES, CONFIDENCE,
};
use crate::metrics::{contiguous_range, nearest};
use crate::progress::Progress;
use crate::quality::QualityRow;
use crate::rig::{enroll, Rig};
use crate::settings::Settings;

/// One distance of one camera.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    pub distance_in: f64,
    pub enrolled_mean: f64,
    pub enrolled_min: f64,
    pub impostor_mean: f64,
    pub impostor_max: f64,
    /// Captures (of either eye) that failed to segment or encode (failure to acquire); they score 0.
    pub failed: usize,
    /// Every capture's score against the enrolment, the enrolled eye's and the impostor's: the evidence the
    /// summaries and the bootstrap interval rest on.
    pub enrolled_scores: Vec<f64>,
    pub impostor_scores: Vec<f64>,
    /// `bank3` captures (of either eye) decoded with the filter of another range than the true distance's: the
    /// distance estimate's errors (0 for other decoders).
    pub wrong_filter: usize,
    /// The ISO/IEC 29794-6 quality of the frames recognition saw (medians over both eyes' captures that
    /// segmented); absent if none did.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub quality: Option<QualityRow>,
}

/// One camera's curve and its summary.
#[derive(Debug, Clone, Serialize)]
pub struct CameraResult {
    pub optics: String,
    pub decode: DecodeMode,
    pub dof_in: f64,
    pub dof_range_in: Option<(f64, f64)>,
    /// The depth of field's 95 % percentile-bootstrap interval over the captures at each distance
    /// ([`bootstrap_depth_of_field`]).
    pub dof_ci95_in: Option<Interval>,
    /// The depth of field reaches the first or the last distance swept: the camera may hold beyond it, and the
    /// figure is only a lower bound.
    pub dof_touches_end: bool,
    pub best_focus_ratio: f64,
    /// `bank3` captures over the whole sweep decoded with another range's filter ([`Row::wrong_filter`]).
    pub wrong_filter: usize,
    pub rows: Vec<Row>,
}

impl Row {
    /// The row of the scores at `distance_mm` of the enrolled eye's and the impostor's captures, and the quality
    /// of the frames that segmented.
    pub fn from_scores(
        distance_mm: f64,
        enrolled: &[f64],
        impostor: &[f64],
        failed: usize,
        quality: &[IsoQuality],
    ) -> Self {
        Row {
            quality: QualityRow::of(quality),
            distance_in: round_in(distance_mm),
            enrolled_mean: mean(enrolled),
            enrolled_min: enrolled.iter().cloned().fold(f64::INFINITY, f64::min),
            impostor_mean: mean(impostor),
            impostor_max: impostor.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
            failed,
            enrolled_scores: enrolled.to_vec(),
            impostor_scores: impostor.to_vec(),
            wrong_filter: 0,
        }
    }

    /// This row with `wrong_filter` captures decoded with another range's filter.
    pub fn with_wrong_filter(self, wrong_filter: usize) -> Self {
        Self {
            wrong_filter,
            ..self
        }
    }
}

impl CameraResult {
    /// A camera's curve and its summary: the depth of field around the camera's focus at `threshold` with its
    /// bootstrap interval (replicates drawn from `seed`), and the ratio of the enrolled eye's to the impostor's
    /// mean score at the distance nearest focus.
    pub fn new(
        camera: &Camera,
        decode: DecodeMode,
        rows: Vec<Row>,
        threshold: f64,
        seed: u64,
    ) -> Self {
        let focus_in = camera.focus_distance_mm() / MM_PER_IN;
        let (dof_range_in, dof_in) = depth_of_field(&rows, focus_in, threshold);
        let dof_touches_end = touches_end(&rows, dof_range_in, |r| r.distance_in);
        let dof_ci95_in = bootstrap_depth_of_field(&rows, focus_in, threshold, seed);
        let best_focus_ratio = nearest(&rows, focus_in, |r| r.distance_in).map_or(0.0, |i| {
            rows[i].enrolled_mean / rows[i].impostor_mean.max(1e-3)
        });
        CameraResult {
            optics: camera.name().to_string(),
            decode,
            dof_in,
            dof_range_in,
            dof_ci95_in,
            dof_touches_end,
            best_focus_ratio,
            wrong_filter: rows.iter().map(|r| r.wrong_filter).sum(),
            rows,
        }
    }
}

pub(crate) fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

/// A distance in inches, rounded to 1e-6 in (so that 18:28:0.5 prints as written).
pub(crate) fn round_in(d_mm: f64) -> f64 {
    (d_mm / MM_PER_IN * 1e6).round() / 1e6
}

/// Runs one camera over every distance; `progress` is called after each distance.
pub fn run_camera(
    pipeline: &Pipeline,
    camera: &Camera,
    enrolled: &IrisCode,
    eyes: (&EyeSource, &EyeSource),
    settings: &Settings,
    progress: &(dyn Fn() + Sync),
) -> Result<CameraResult, ExperimentError> {
    let rig = Rig::new(pipeline, camera, settings)?;
    let rows = settings
        .distances_mm
        .par_iter()
        .map(|&d| -> Result<Row, ExperimentError> {
            let at = rig.at(d)?;
            let mut scores = [Vec::new(), Vec::new()];
            let (mut failed, mut quality, mut wrong_filter) = (0, Vec::new(), 0);
            for (e, eye) in [eyes.0, eyes.1].into_iter().enumerate() {
                for probe in at.probe_codes(eye, e)? {
                    failed += probe.code.is_none() as usize;
                    wrong_filter += probe.wrong_filter as usize;
                    quality.extend(probe.quality);
                    scores[e].push(rig.score(&probe.code, enrolled));
                }
            }
            progress();
            Ok(
                Row::from_scores(d, &scores[0], &scores[1], failed, &quality)
                    .with_wrong_filter(wrong_filter),
            )
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(CameraResult::new(
        camera,
        rig.decoder().mode(),
        rows,
        pipeline.config().matching.threshold,
        settings.seed,
    ))
}

/// A sweep's report (`wfiris simulate --format json`): each camera's score against distance and depth of field.
#[derive(Debug, Clone, serde::Serialize)]
pub struct SweepReport {
    pub cameras: Vec<CameraResult>,
}

/// Enrols the first eye of `eyes` from `enrol_scenes` (best focus, `traditional`) and runs every camera, reporting
/// after each distance.
pub fn run_cameras(
    pipeline: &Pipeline,
    cameras: &[Camera],
    settings: &Settings,
    eyes: (&EyeSource, &EyeSource),
    enrol_scenes: Vec<Scene>,
    progress: &(dyn Fn(Progress) + Sync),
) -> Result<Vec<CameraResult>, ExperimentError> {
    settings.validate(cameras.len(), 2, 1)?;
    let enrol_source = EyeSource {
        scenes: enrol_scenes,
        ..eyes.0.clone()
    };
    let enrolled = enroll(pipeline, &enrol_source, settings)?;
    let total = cameras.len() * settings.distances_mm.len();
    let done = std::sync::atomic::AtomicUsize::new(0);
    cameras
        .iter()
        .map(|camera| {
            let tick = || {
                let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
                progress(Progress::new(camera.name(), n, total));
            };
            progress(Progress::new(
                camera.name(),
                done.load(std::sync::atomic::Ordering::Relaxed),
                total,
            ));
            run_camera(pipeline, camera, &enrolled, eyes, settings, &tick)
        })
        .collect()
}

/// The synthetic default (paper Sec. 4, [`crate::synthetic_pair`] with `sources` probe images per eye) through every
/// camera: enrolled at best focus and swept.
pub fn run_synthetic(
    pipeline: &Pipeline,
    cameras: &[Camera],
    settings: &Settings,
    sources: u32,
    progress: &(dyn Fn(Progress) + Sync),
) -> Result<Vec<CameraResult>, ExperimentError> {
    crate::eyes::check_sources(sources)?;
    let (left, right, enrol) = crate::eyes::synthetic_pair(sources, settings.seed);
    run_cameras(
        pipeline,
        cameras,
        settings,
        (&left, &right),
        vec![enrol],
        progress,
    )
}

/// The contiguous run of distances around `focus_in` where the enrolled mean is ≥ `threshold` and the impostor's
/// maximum is below it; its length in inches (0 if the distance nearest focus fails).
pub fn depth_of_field(rows: &[Row], focus_in: f64, threshold: f64) -> (Option<(f64, f64)>, f64) {
    contiguous_range(
        rows,
        focus_in,
        |r| r.distance_in,
        |r| r.enrolled_mean >= threshold && r.impostor_max < threshold,
    )
}

/// The 95 % percentile-bootstrap interval of [`depth_of_field`] over the captures: each of
/// [`BOOTSTRAP_REPLICATES`] replicates redraws, at every distance, as many enrolled-eye and impostor scores as were
/// captured, with replacement, and measures the depth of field again. The eyes are fixed (one pair), so the interval
/// is that of the capture noise and the trial-to-trial variation of segmentation, not of the population; the
/// impostor's maximum over a redraw never exceeds the one measured, so the upper end leans long.
pub fn bootstrap_depth_of_field(
    rows: &[Row],
    focus_in: f64,
    threshold: f64,
    seed: u64,
) -> Option<Interval> {
    if rows.is_empty() {
        return None;
    }
    let mut lengths: Vec<f64> = (0..BOOTSTRAP_REPLICATES)
        .into_par_iter()
        .map(|b| {
            let redrawn: Vec<(f64, bool)> = rows
                .iter()
                .enumerate()
                .map(|(i, r)| {
                    let redraw = |scores: &[f64], stream: usize| -> Vec<f64> {
                        let replicate = (b * rows.len() + i) * 2 + stream;
                        resample_indices(scores.len(), scores.len(), seed, replicate)
                            .into_iter()
                            .map(|k| scores[k])
                            .collect()
                    };
                    let enrolled = redraw(&r.enrolled_scores, 0);
                    let impostor_max = redraw(&r.impostor_scores, 1)
                        .into_iter()
                        .fold(f64::NEG_INFINITY, f64::max);
                    let pass = mean(&enrolled) >= threshold && impostor_max < threshold;
                    (r.distance_in, pass)
                })
                .collect();
            contiguous_range(&redrawn, focus_in, |r| r.0, |r| r.1).1
        })
        .collect();
    percentile_interval(&mut lengths, CONFIDENCE)
}

/// Whether `range` (a run of `rows`) includes the first or the last row's distance.
pub(crate) fn touches_end<T>(
    rows: &[T],
    range: Option<(f64, f64)>,
    distance_in: impl Fn(&T) -> f64,
) -> bool {
    let (Some((lo, hi)), Some(first), Some(last)) = (range, rows.first(), rows.last()) else {
        return false;
    };
    lo <= distance_in(first) + 1e-9 || hi >= distance_in(last) - 1e-9
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(d: f64, e: f64, i: f64) -> Row {
        Row {
            distance_in: d,
            enrolled_mean: e,
            enrolled_min: e,
            impostor_mean: i,
            impostor_max: i,
            failed: 0,
            enrolled_scores: vec![e],
            impostor_scores: vec![i],
            wrong_filter: 0,
            quality: None,
        }
    }

    #[test]
    fn bootstrap_interval_is_a_point_without_spread_and_widens_with_it() {
        // Every capture scoring the same: each redraw gives the same depth of field.
        let rows: Vec<Row> = [0.1, 0.35, 0.6, 0.5, 0.31, 0.1]
            .iter()
            .enumerate()
            .map(|(i, &e)| row(19.0 + i as f64, e, 0.05))
            .collect();
        let (_, dof) = depth_of_field(&rows, 21.5, 0.3);
        assert_eq!(dof, 3.0);
        assert_eq!(
            bootstrap_depth_of_field(&rows, 21.5, 0.3, 1),
            Some(Interval { lo: 3.0, hi: 3.0 })
        );
        // At the ends of the run, half the captures pass and half fail: the end rows pass in about half the
        // redraws, so the interval spans 1 to 3 in around the measured 3.
        let mut noisy = rows.clone();
        for i in [1, 4] {
            let r = &mut noisy[i];
            r.enrolled_scores = vec![0.1, 0.55, 0.1, 0.55, 0.1, 0.55, 0.1, 0.56];
            r.enrolled_mean = mean(&r.enrolled_scores);
        }
        assert_eq!(depth_of_field(&noisy, 21.5, 0.3).1, 3.0);
        let ci = bootstrap_depth_of_field(&noisy, 21.5, 0.3, 1).unwrap();
        assert_eq!((ci.lo, ci.hi), (1.0, 3.0), "{ci:?}");
    }

    #[test]
    fn a_range_that_reaches_the_sweep_s_end_is_flagged() {
        let rows: Vec<Row> = [0.6, 0.6, 0.2]
            .iter()
            .enumerate()
            .map(|(i, &e)| row(20.0 + i as f64, e, 0.05))
            .collect();
        let (range, _) = depth_of_field(&rows, 21.5, 0.3);
        assert!(touches_end(&rows, range, |r| r.distance_in));
        assert!(!touches_end(&rows[..0], range, |r| r.distance_in));
        let inside: Vec<Row> = [0.2, 0.6, 0.2]
            .iter()
            .enumerate()
            .map(|(i, &e)| row(20.0 + i as f64, e, 0.05))
            .collect();
        assert!(!touches_end(
            &inside,
            depth_of_field(&inside, 21.0, 0.3).0,
            |r| r.distance_in
        ));
    }

    #[test]
    fn depth_of_field_is_the_passing_run_around_focus() {
        let rows = vec![
            row(19.0, 0.1, 0.05),
            row(20.0, 0.35, 0.05),
            row(21.0, 0.6, 0.1),
            row(22.0, 0.5, 0.1),
            row(23.0, 0.31, 0.2),
            row(24.0, 0.4, 0.35),
            row(25.0, 0.5, 0.1),
        ];
        assert_eq!(depth_of_field(&rows, 21.5, 0.3), (Some((20.0, 23.0)), 3.0));
        assert_eq!(depth_of_field(&rows[..1], 21.5, 0.3), (None, 0.0));
        assert_eq!(depth_of_field(&[], 21.5, 0.3), (None, 0.0));
    }
}
