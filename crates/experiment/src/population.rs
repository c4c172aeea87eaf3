//! The imaging volume as a statistic (issue 4): every eye of a population enrolled, then at every distance `trials`
//! captures of every eye scored against every enrolment — genuine against its own, impostor against the others —
//! and the false non-match rate at a fixed false-match rate against distance.

use std::path::PathBuf;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use wfiris_decode::DecodeMode;
use wfiris_iris::metrics::Roc;
use wfiris_iris::{IrisCode, Pipeline, SegmentConfig};
use wfiris_optics::units::MM_PER_IN;
use wfiris_optics::Camera;

use crate::error::ExperimentError;
use crate::eyes::{EyeSource, Population};
use crate::intervals::{
    clopper_pearson, percentile_interval, resample_indices, Interval, BOOTSTRAP_REPLICATES,
    CONFIDENCE,
};
use crate::metrics::contiguous_range;
use crate::progress::Progress;
use crate::rig::{check_enrol_captures, enroll_captures, Rig};
use crate::settings::Settings;
use crate::sweep::{mean, round_in, touches_end};

/// The eyes of a population run: `N` synthetic eyes, or a folder of real eyes (the evaluate layout), as
/// `wfiris simulate --population` and the Python package take them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum PopulationSpec {
    Synthetic(usize),
    Folder(PathBuf),
}

impl PopulationSpec {
    /// A whole number is a count of synthetic eyes; anything else a folder.
    pub fn parse(text: &str) -> Self {
        match text.parse::<usize>() {
            Ok(n) => Self::Synthetic(n),
            Err(_) => Self::Folder(PathBuf::from(text)),
        }
    }

    /// The population: synthetic eyes with `sources` images each and `enrol_captures` enrolment references, or the
    /// folder's eyes scaled by `iris_diameter_mm` ([`Population::synthetic`], [`Population::from_folder`]).
    pub fn build(
        &self,
        segment: &SegmentConfig,
        sources: u32,
        seed: u64,
        enrol_captures: usize,
        iris_diameter_mm: f64,
    ) -> Result<Population, ExperimentError> {
        match self {
            Self::Synthetic(n) => Population::synthetic(*n, sources, seed, enrol_captures as u32),
            Self::Folder(dir) => Population::from_folder(segment, dir, iris_diameter_mm),
        }
    }
}

/// A population run's report (`wfiris simulate --population … --format json`): the population, the images it
/// skipped, the captures per eye and distance, and each camera's result.
#[derive(Debug, Clone, Serialize)]
pub struct PopulationReport {
    pub population: String,
    pub images_skipped: usize,
    pub trials: usize,
    pub cameras: Vec<PopulationResult>,
}

impl PopulationReport {
    pub fn new(population: &Population, trials: usize, cameras: Vec<PopulationResult>) -> Self {
        Self {
            population: population.description.clone(),
            images_skipped: population.skipped,
            trials,
            cameras,
        }
    }
}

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
    /// Its exact 95 % (Clopper–Pearson) interval, the comparisons taken as independent trials at a fixed threshold
    /// (captures of one eye are correlated, so it is narrower than the truth; `depth_ci95_in` resamples eyes).
    pub fnmr_ci95: Interval,
    /// At the fixed decision threshold (0.3): the error rates a deployed system would see.
    pub fnmr_at_threshold: f64,
    pub fmr_at_threshold: f64,
    pub genuine_comparisons: usize,
    pub impostor_comparisons: usize,
    pub failed: usize,
    /// `bank3` captures decoded with the filter of another range than the true distance's.
    pub wrong_filter: usize,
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
    /// The depth's 95 % percentile-bootstrap interval over eyes ([`bootstrap_depth`]).
    pub depth_ci95_in: Option<Interval>,
    /// The range reaches the first or the last distance swept: the depth is only a lower bound.
    pub range_touches_end: bool,
    pub rows: Vec<PopulationRow>,
}

/// The population's operating point: FNMR is read at false-match rate `fmr`, and the range is where it stays
/// ≤ `max_fnmr`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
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
/// genuine against its own, impostor against the others. The same as [`population_scores`] over every distance
/// followed by [`summarise_population`], which is how a sweep split into tasks (the Python package's Dask sweep)
/// runs it.
pub fn run_population(
    pipeline: &Pipeline,
    camera: &Camera,
    enrolled: &[Vec<IrisCode>],
    eyes: &[EyeSource],
    settings: &Settings,
    criteria: Criteria,
    progress: &(dyn Fn() + Sync),
) -> Result<PopulationResult, ExperimentError> {
    let rig = Rig::new(pipeline, camera, settings)?;
    let scores = population_scores(&rig, enrolled, eyes, &settings.distances_mm, progress)?;
    summarise_population(
        pipeline,
        camera,
        enrolled,
        eyes.len(),
        settings,
        criteria,
        &scores,
    )
}

/// What one distance of a population run measured: per probe eye its genuine and impostor scores, the captures that
/// failed and those decoded with another range's filter. Independent of the other distances (each capture's noise
/// is seeded by its distance, [`crate::rig::trial_seed`]), so a sweep can be split into tasks by distance.
#[derive(Debug, Clone, PartialEq)]
pub struct DistanceScores {
    pub distance_mm: f64,
    /// The decoding the camera's rig used (a plain lens is never decoded).
    pub decode: DecodeMode,
    pub per_eye: Vec<EyeScores>,
    pub failed: usize,
    pub wrong_filter: usize,
}

/// The scores through `rig` at `distances_mm` (each one of the rig's settings' distances, whose whole list set its
/// capture engine and decoder, so that a part of a run measures exactly what the whole run measures there).
pub fn population_scores(
    rig: &Rig,
    enrolled: &[Vec<IrisCode>],
    eyes: &[EyeSource],
    distances_mm: &[f64],
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<DistanceScores>, ExperimentError> {
    if let Some(d) = distances_mm
        .iter()
        .find(|d| !rig.settings.distances_mm.contains(d))
    {
        return Err(ExperimentError::Invalid {
            field: "distances",
            reason: format!("{d} mm is not one of the run's distances"),
        });
    }
    let decode = rig.decoder().mode();
    distances_mm
        .par_iter()
        .map(|&d| -> Result<DistanceScores, ExperimentError> {
            let at = rig.at(d)?;
            let mut per_eye = Vec::with_capacity(eyes.len());
            let (mut failed, mut wrong_filter) = (0, 0);
            for (i, eye) in eyes.iter().enumerate() {
                let mut scores = EyeScores::default();
                for probe in at.probe_codes(eye, i)? {
                    failed += probe.code.is_none() as usize;
                    wrong_filter += probe.wrong_filter as usize;
                    for (j, e) in enrolled.iter().enumerate() {
                        let s = rig.score_best(&probe.code, e);
                        if i == j {
                            scores.genuine.push(s);
                        } else {
                            scores.impostor.push(s);
                        }
                    }
                }
                per_eye.push(scores);
            }
            progress();
            Ok(DistanceScores {
                distance_mm: d,
                decode,
                per_eye,
                failed,
                wrong_filter,
            })
        })
        .collect()
}

/// A camera's [`PopulationResult`] from the scores at every one of `settings.distances_mm`, in that order
/// ([`population_scores`], all at once or in parts): per distance FNMR at the target FMR, then the range, its
/// bootstrap interval over eyes and whether it touches an end.
pub fn summarise_population(
    pipeline: &Pipeline,
    camera: &Camera,
    enrolled: &[Vec<IrisCode>],
    eyes: usize,
    settings: &Settings,
    criteria: Criteria,
    scores: &[DistanceScores],
) -> Result<PopulationResult, ExperimentError> {
    let in_order = scores.len() == settings.distances_mm.len()
        && scores
            .iter()
            .zip(&settings.distances_mm)
            .all(|(s, &d)| s.distance_mm == d && s.per_eye.len() == eyes);
    if !in_order {
        return Err(ExperimentError::Invalid {
            field: "scores",
            reason: format!(
                "{} distances of scores for a run of {} distances and {eyes} eyes (each distance once, in order)",
                scores.len(),
                settings.distances_mm.len()
            ),
        });
    }
    let Criteria { fmr, max_fnmr } = criteria;
    let threshold = pipeline.config().matching.threshold;
    let rows: Vec<PopulationRow> = scores
        .iter()
        .map(|s| {
            let genuine: Vec<f64> = s
                .per_eye
                .iter()
                .flat_map(|e| e.genuine.iter().copied())
                .collect();
            let impostor: Vec<f64> = s
                .per_eye
                .iter()
                .flat_map(|e| e.impostor.iter().copied())
                .collect();
            // Failed captures score 0 against every enrolment: counted among the genuine scores, not apart.
            let roc = Roc::new(&genuine, 0, &impostor);
            let t = roc.threshold_at_fmr(fmr);
            let non_matches = genuine.iter().filter(|&&g| g < t).count();
            PopulationRow {
                distance_in: round_in(s.distance_mm),
                genuine_mean: mean(&genuine),
                impostor_mean: mean(&impostor),
                threshold_at_fmr: t,
                fnmr_at_fmr: roc.fnmr(t),
                fnmr_ci95: clopper_pearson(non_matches, genuine.len(), CONFIDENCE),
                fnmr_at_threshold: roc.fnmr(threshold),
                fmr_at_threshold: roc.fmr(threshold),
                genuine_comparisons: genuine.len(),
                impostor_comparisons: impostor.len(),
                failed: s.failed,
                wrong_filter: s.wrong_filter,
            }
        })
        .collect();
    let focus_in = camera.focus_distance_mm() / MM_PER_IN;
    let (range_in, depth_in) = contiguous_range(
        &rows,
        focus_in,
        |r| r.distance_in,
        |r| r.fnmr_at_fmr <= max_fnmr,
    );
    let per_distance: Vec<&[EyeScores]> = scores.iter().map(|s| s.per_eye.as_slice()).collect();
    let distances_in: Vec<f64> = rows.iter().map(|r| r.distance_in).collect();
    let depth_ci95_in = bootstrap_depth(
        &per_distance,
        &distances_in,
        focus_in,
        criteria,
        settings.seed,
    );
    let range_touches_end = touches_end(&rows, range_in, |r| r.distance_in);
    Ok(PopulationResult {
        optics: camera.name().to_string(),
        decode: scores.first().map_or(settings.decode, |s| s.decode),
        eyes,
        enrol_captures: enrolled.iter().map(Vec::len).max().unwrap_or(0),
        fmr,
        max_fnmr,
        range_in,
        depth_in,
        depth_ci95_in,
        range_touches_end,
        rows,
    })
}

/// One probe eye's scores at one distance: against its own enrolment, and against every other.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct EyeScores {
    pub genuine: Vec<f64>,
    pub impostor: Vec<f64>,
}

/// The 95 % percentile-bootstrap interval of the population's depth over eyes: each of [`BOOTSTRAP_REPLICATES`]
/// replicates draws as many probe eyes as there are, with replacement, pools the drawn eyes' genuine and impostor
/// scores at every distance (`per_distance[d][eye]`, at `distances_in[d]`), reads FNMR at the target FMR from them
/// and measures the range again. Resampling whole eyes keeps the correlation between one eye's captures, which is
/// what makes a population's FNMR uncertain.
pub fn bootstrap_depth(
    per_distance: &[&[EyeScores]],
    distances_in: &[f64],
    focus_in: f64,
    criteria: Criteria,
    seed: u64,
) -> Option<Interval> {
    let eyes = per_distance.first().map_or(0, |e| e.len());
    if eyes == 0 || per_distance.len() != distances_in.len() {
        return None;
    }
    let mut depths: Vec<f64> = (0..BOOTSTRAP_REPLICATES)
        .into_par_iter()
        .map(|b| {
            let drawn = resample_indices(eyes, eyes, seed, b);
            let pass: Vec<(f64, bool)> = per_distance
                .iter()
                .zip(distances_in)
                .map(|(per_eye, &d)| {
                    let mut impostor: Vec<f64> = drawn
                        .iter()
                        .flat_map(|&e| per_eye[e].impostor.iter().copied())
                        .collect();
                    let t = threshold_at_fmr(&mut impostor, criteria.fmr);
                    let (mut below, mut n) = (0usize, 0usize);
                    for &e in &drawn {
                        n += per_eye[e].genuine.len();
                        below += per_eye[e].genuine.iter().filter(|&&s| s < t).count();
                    }
                    (d, below as f64 <= criteria.max_fnmr * n.max(1) as f64)
                })
                .collect();
            contiguous_range(&pass, focus_in, |p| p.0, |p| p.1).1
        })
        .collect();
    percentile_interval(&mut depths, CONFIDENCE)
}

/// [`Roc::threshold_at_fmr`] by selection instead of a sort (`impostor` is reordered): just above the score that
/// `⌊fmr·n⌋` impostors exceed.
pub(crate) fn threshold_at_fmr(impostor: &mut [f64], fmr: f64) -> f64 {
    let n = impostor.len();
    let allowed = (fmr * n as f64).floor() as usize;
    if allowed >= n {
        return f64::NEG_INFINITY;
    }
    let (_, kth, _) = impostor.select_nth_unstable_by(n - 1 - allowed, f64::total_cmp);
    *kth + 1e-9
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
    let enrolled = enroll_population(pipeline, population, enrol_captures, settings, &|| {
        tick("enrolling")
    })?;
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

/// Every eye of `population` enrolled with `enrol_captures` best-focus captures ([`enroll_captures`]), in order.
pub fn enroll_population(
    pipeline: &Pipeline,
    population: &Population,
    enrol_captures: usize,
    settings: &Settings,
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<Vec<IrisCode>>, ExperimentError> {
    check_enrol_captures(enrol_captures)?;
    population
        .eyes
        .par_iter()
        .map(|(eye, references)| {
            let codes = enroll_captures(pipeline, &eye.name, references, enrol_captures, settings);
            progress();
            codes
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_run_split_by_distance_equals_the_whole_run() {
        let pipeline = Pipeline::new(wfiris_iris::IrisConfig::default()).unwrap();
        let camera = Camera::preset("wfc-cubic").unwrap();
        let population = Population::synthetic(2, 1, 11, 1).unwrap();
        let settings = Settings::paper_with(vec![500.0, 546.1, 600.0], 1);
        let enrolled = enroll_population(&pipeline, &population, 1, &settings, &|| {}).unwrap();
        let eyes: Vec<EyeSource> = population.eyes.iter().map(|(e, _)| e.clone()).collect();
        let criteria = Criteria::default();
        let whole = run_population(
            &pipeline,
            &camera,
            &enrolled,
            &eyes,
            &settings,
            criteria,
            &|| {},
        )
        .unwrap();
        // One task per distance, run in reverse order, then put back in order.
        let mut parts: Vec<DistanceScores> = settings
            .distances_mm
            .iter()
            .rev()
            .flat_map(|&d| {
                // Each part with its own rig, as a task on another worker builds it.
                let rig = Rig::new(&pipeline, &camera, &settings).unwrap();
                population_scores(&rig, &enrolled, &eyes, &[d], &|| {}).unwrap()
            })
            .collect();
        let summary = |scores: &[DistanceScores]| {
            summarise_population(
                &pipeline, &camera, &enrolled, 2, &settings, criteria, scores,
            )
        };
        // Out of order (or incomplete) parts are refused, not summarised wrongly.
        assert!(summary(&parts).is_err() && summary(&parts[1..]).is_err());
        parts.reverse();
        let split = summary(&parts).unwrap();
        assert_eq!(
            serde_json::to_string(&split).unwrap(),
            serde_json::to_string(&whole).unwrap()
        );
        assert_eq!(split.decode, DecodeMode::Bank3);
        // A distance that is not the run's is refused.
        let rig = Rig::new(&pipeline, &camera, &settings).unwrap();
        assert!(population_scores(&rig, &enrolled, &eyes, &[510.0], &|| {}).is_err());
    }

    fn eye(genuine: &[f64]) -> EyeScores {
        EyeScores {
            genuine: genuine.to_vec(),
            impostor: (0..200).map(|k| 0.01 * (k % 20) as f64).collect(),
        }
    }

    #[test]
    fn selected_threshold_equals_the_roc_s() {
        let impostor: Vec<f64> = (0..5000)
            .map(|k| ((k * 7919) % 1000) as f64 / 3000.0)
            .collect();
        for fmr in [1e-4, 1e-3, 0.01, 0.5] {
            let want = Roc::new(&[0.5], 0, &impostor).threshold_at_fmr(fmr);
            assert_eq!(threshold_at_fmr(&mut impostor.clone(), fmr), want, "{fmr}");
        }
    }

    #[test]
    fn eye_bootstrap_is_a_point_for_alike_eyes_and_spans_the_ends_an_odd_eye_decides() {
        let criteria = Criteria {
            fmr: 1e-3,
            max_fnmr: 0.01,
        };
        let distances_in = [19.0, 20.0, 21.0, 22.0, 23.0];
        // Twenty eyes matching at 20–22 in (scores well above every impostor), none at the ends.
        let alike: Vec<Vec<EyeScores>> = distances_in
            .iter()
            .map(|&d| {
                let g = if (20.0..=22.0).contains(&d) { 0.6 } else { 0.1 };
                (0..20).map(|_| eye(&[g; 5])).collect()
            })
            .collect();
        let views: Vec<&[EyeScores]> = alike.iter().map(|v| v.as_slice()).collect();
        assert_eq!(
            bootstrap_depth(&views, &distances_in, 21.0, criteria, 7),
            Some(Interval { lo: 2.0, hi: 2.0 })
        );
        // One eye of twenty fails at 20 in: FNMR 5 % there when it is drawn (1 − (19/20)^20 ≈ 64 % of the
        // replicates), 0 when not; the range is 1 or 2 in.
        let mut odd = alike.clone();
        odd[1][0] = eye(&[0.1; 5]);
        let views: Vec<&[EyeScores]> = odd.iter().map(|v| v.as_slice()).collect();
        assert_eq!(
            bootstrap_depth(&views, &distances_in, 21.0, criteria, 7),
            Some(Interval { lo: 1.0, hi: 2.0 })
        );
        assert_eq!(bootstrap_depth(&[], &[], 21.0, criteria, 7), None);
    }
}
