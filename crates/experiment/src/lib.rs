//! The imaging-volume experiment (paper Figs. 12, 13, 21): an eye is enrolled from a best-focus capture through
//! `traditional`; at each object distance, `trials` captures of the enrolled eye and of an impostor eye (new noise
//! each, cycling through the source images of each eye) are decoded, segmented afresh, encoded and scored against
//! the enrolment. The depth of field is the contiguous range around focus where the enrolled eye's mean score
//! reaches the threshold while the impostor's maximum stays below it.

use rayon::prelude::*;
use serde::Serialize;
use wfiris_capture::{blur, blur_all, capture_engine, Detector, Scene};
use wfiris_decode::{
    design, distance_from_iris_mm, DecodeMode, FilterBank, FilterDesign, BANK3_RANGES_IN,
};
use wfiris_iris::{IrisCode, Pipeline, Probe};
use wfiris_optics::units::MM_PER_IN;
use wfiris_optics::{Camera, OpticsError};

/// An eye as the experiment sees it: best-focus reference images of known scale.
#[derive(Debug, Clone)]
pub struct EyeSource {
    pub name: String,
    pub scenes: Vec<Scene>,
    /// The iris diameter the distance estimate assumes, mm (≈ 11 in people).
    pub iris_diameter_mm: f64,
}

/// The synthetic scenes: 700×620 at 40 px/mm, finer than the sensor's sampling at every distance.
pub fn synthetic_scene(seed: u64) -> wfiris_synth::SceneConfig {
    wfiris_synth::SceneConfig {
        width: 700,
        height: 620,
        px_per_mm: 40.0,
        seed,
        ..wfiris_synth::SceneConfig::default()
    }
}

/// A synthetic eye: probes are its images 1..=sources, the enrolment reference its image 0.
pub fn synthetic_eye(
    eye: &wfiris_synth::EyeIdentity,
    sources: u32,
    cfg: &wfiris_synth::SceneConfig,
) -> (EyeSource, Scene) {
    let scene = |k| Scene {
        image: wfiris_synth::render(eye, k, cfg).0,
        mm_per_px: 1.0 / cfg.px_per_mm,
    };
    (
        EyeSource {
            name: format!("{:03}{}", eye.person, eye.side.letter()),
            scenes: (1..=sources.max(1)).map(scene).collect(),
            iris_diameter_mm: 2.0 * eye.iris_radius_mm,
        },
        scene(0),
    )
}

/// The synthetic default (paper Sec. 4): person 1's left eye, enrolled from its image 0, and the same person's
/// right eye as the impostor; probes cycle through images 1..=sources of each. Returns (enrolled, impostor,
/// enrolment reference).
pub fn synthetic_pair(sources: u32, seed: u64) -> (EyeSource, EyeSource, Scene) {
    use wfiris_synth::{EyeIdentity, Side};
    let cfg = synthetic_scene(seed);
    let (left, enrol) = synthetic_eye(&EyeIdentity::new(seed, 1, Side::Left), sources, &cfg);
    let (right, _) = synthetic_eye(&EyeIdentity::new(seed, 1, Side::Right), sources, &cfg);
    (left, right, enrol)
}

/// Experiment settings.
#[derive(Debug, Clone)]
pub struct Settings {
    pub distances_mm: Vec<f64>,
    pub trials: usize,
    pub decode: DecodeMode,
    pub detector: Detector,
    pub filter: FilterDesign,
    pub seed: u64,
}

/// One distance of one camera.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    pub distance_in: f64,
    pub enrolled_mean: f64,
    pub enrolled_min: f64,
    pub impostor_mean: f64,
    pub impostor_max: f64,
    /// Captures (of either eye) that failed to segment or encode; they score 0.
    pub failed: usize,
}

/// One camera's curve and its summary.
#[derive(Debug, Clone, Serialize)]
pub struct CameraResult {
    pub optics: String,
    pub decode: DecodeMode,
    pub dof_in: f64,
    pub dof_range_in: Option<(f64, f64)>,
    pub best_focus_ratio: f64,
    pub rows: Vec<Row>,
}

#[derive(Debug)]
pub enum ExperimentError {
    Optics(OpticsError),
    Capture(String),
    Enrolment(String),
}

impl std::fmt::Display for ExperimentError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ExperimentError::Optics(e) => write!(f, "{e}"),
            ExperimentError::Capture(e) => write!(f, "capture: {e}"),
            ExperimentError::Enrolment(e) => write!(f, "enrolment failed: {e}"),
        }
    }
}

impl std::error::Error for ExperimentError {}

impl From<OpticsError> for ExperimentError {
    fn from(e: OpticsError) -> Self {
        ExperimentError::Optics(e)
    }
}

fn capture_err(e: impl std::fmt::Display) -> ExperimentError {
    ExperimentError::Capture(e.to_string())
}

/// The enrolled code: a best-focus, noisy capture of the eye's first source image through `traditional`.
pub fn enroll(
    pipeline: &Pipeline,
    eye: &EyeSource,
    settings: &Settings,
) -> Result<IrisCode, ExperimentError> {
    let camera = Camera::preset("traditional")?;
    let engine = capture_engine(&camera, &settings.detector).map_err(capture_err)?;
    let d = camera.focus_distance_mm();
    let psf = engine.psf(&camera.pupil_phase(d)?);
    let clean = blur(&camera, &psf, &eye.scenes[0], d, &settings.detector).map_err(capture_err)?;
    let img = settings
        .detector
        .expose(&clean, camera.f_number(), settings.seed);
    pipeline
        .encode(&img)
        .map(|e| e.code)
        .map_err(|e| ExperimentError::Enrolment(e.to_string()))
}

/// A camera ready to capture: its capture PSF engine and, for a masked camera, its decoding filters.
pub struct Rig<'a> {
    pub camera: &'a Camera,
    pub settings: &'a Settings,
    pipeline: &'a Pipeline,
    engine: wfiris_optics::PsfEngine,
    bank: Option<FilterBank>,
    /// `bank3`: a single wide filter decodes a first look, from which the distance — and the bank's filter — is
    /// estimated.
    scout: Option<wfiris_decode::DecodingFilter>,
}

impl<'a> Rig<'a> {
    pub fn new(
        pipeline: &'a Pipeline,
        camera: &'a Camera,
        settings: &'a Settings,
    ) -> Result<Self, ExperimentError> {
        let det = &settings.detector;
        let engine = capture_engine(camera, det).map_err(capture_err)?;
        let ranges: Option<&[&[(f64, f64)]]> = match settings.decode {
            DecodeMode::Single => Some(&[&[(f64::MIN, f64::MAX)]]),
            DecodeMode::Bank3 => Some(&BANK3_RANGES_IN),
            _ => None,
        };
        let bank = ranges.map(|r| {
            FilterBank::from_ranges(
                camera,
                &engine,
                &settings.distances_mm,
                r,
                det,
                &settings.filter,
            )
        });
        let scout = (settings.decode == DecodeMode::Bank3).then(|| {
            design(
                camera,
                &engine,
                &settings.distances_mm,
                det,
                &settings.filter,
            )
        });
        Ok(Self {
            camera,
            settings,
            pipeline,
            engine,
            bank,
            scout,
        })
    }

    /// The camera set up at one object distance: its PSF and, for `oracle`, the filter for that distance.
    pub fn at(&self, distance_mm: f64) -> Result<AtDistance<'_>, ExperimentError> {
        let (camera, settings) = (self.camera, self.settings);
        let psf = self.engine.psf(&camera.pupil_phase(distance_mm)?);
        let oracle = (settings.decode == DecodeMode::Oracle).then(|| {
            design(
                camera,
                &self.engine,
                &[distance_mm],
                &settings.detector,
                &settings.filter,
            )
        });
        Ok(AtDistance {
            rig: self,
            distance_mm,
            psf,
            oracle,
        })
    }
}

/// A [`Rig`] at one object distance.
pub struct AtDistance<'r> {
    rig: &'r Rig<'r>,
    pub distance_mm: f64,
    pub psf: wfiris_optics::Psf,
    oracle: Option<wfiris_decode::DecodingFilter>,
}

impl AtDistance<'_> {
    /// The iris codes of `trials` captures of `eye` (new noise each, cycling through its source images), decoded
    /// and segmented afresh; `None` where segmentation or encoding failed. `stream` separates the noise of
    /// different eyes.
    pub fn probe_codes(
        &self,
        eye: &EyeSource,
        stream: usize,
    ) -> Result<Vec<Option<IrisCode>>, ExperimentError> {
        let rig = self.rig;
        let (camera, settings, det) = (rig.camera, rig.settings, &rig.settings.detector);
        let (d, psf, oracle) = (self.distance_mm, &self.psf, &self.oracle);
        let clean = blur_all(camera, psf, &eye.scenes, d, det).map_err(capture_err)?;
        let mut codes = Vec::with_capacity(settings.trials);
        for t in 0..settings.trials {
            let seed = settings.seed
                ^ ((d * 1e3) as u64).wrapping_mul(0x9E37_79B9)
                ^ ((stream * 1000 + t + 1) as u64) << 32;
            let raw = det.expose(&clean[t % clean.len()], camera.f_number(), seed);
            let decoded = match (settings.decode, &rig.bank, oracle) {
                (DecodeMode::Oracle, _, Some(f)) => f.apply(&raw),
                (DecodeMode::Single, Some(b), _) => b.select(d).apply(&raw),
                (DecodeMode::Bank3, Some(b), _) => {
                    let first = rig
                        .scout
                        .as_ref()
                        .expect("bank3 has a scout filter")
                        .apply(&raw);
                    let estimate = wfiris_iris::segment(&first, &rig.pipeline.config().segment)
                        .map(|s| {
                            distance_from_iris_mm(
                                camera,
                                2.0 * s.limbus.r as f64,
                                eye.iris_diameter_mm,
                            )
                        })
                        .unwrap_or(camera.focus_distance_mm());
                    b.select(estimate).apply(&raw)
                }
                _ => raw,
            };
            codes.push(rig.pipeline.encode(&decoded).ok().map(|e| e.code));
        }
        Ok(codes)
    }
}

impl Rig<'_> {
    /// The score of `probe` against `enrolled` (0 for a failed capture or too few common bits).
    pub fn score(&self, probe: &Option<IrisCode>, enrolled: &IrisCode) -> f64 {
        let m = &self.pipeline.config().matching;
        probe.as_ref().map_or(0.0, |code| {
            Probe::new(code, m.max_shift)
                .compare(enrolled, m)
                .map(|s| s.score)
                .unwrap_or(0.0)
        })
    }
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

fn round_in(d_mm: f64) -> f64 {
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
            let mut failed = 0;
            for (e, eye) in [eyes.0, eyes.1].into_iter().enumerate() {
                for probe in at.probe_codes(eye, e)? {
                    failed += probe.is_none() as usize;
                    scores[e].push(rig.score(&probe, enrolled));
                }
            }
            progress();
            Ok(Row {
                distance_in: round_in(d),
                enrolled_mean: mean(&scores[0]),
                enrolled_min: scores[0].iter().cloned().fold(f64::INFINITY, f64::min),
                impostor_mean: mean(&scores[1]),
                impostor_max: scores[1].iter().cloned().fold(f64::NEG_INFINITY, f64::max),
                failed,
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    let threshold = pipeline.config().matching.threshold;
    let focus_in = camera.focus_distance_mm() / MM_PER_IN;
    let (dof_range_in, dof_in) = depth_of_field(&rows, focus_in, threshold);
    let focus = nearest(&rows, focus_in, |r| r.distance_in);
    Ok(CameraResult {
        optics: camera.name().to_string(),
        decode: settings.decode,
        dof_in,
        dof_range_in,
        best_focus_ratio: focus.enrolled_mean / focus.impostor_mean.max(1e-3),
        rows,
    })
}

/// The row whose distance is nearest `focus_in`.
fn nearest<T>(rows: &[T], focus_in: f64, distance_in: impl Fn(&T) -> f64) -> &T {
    rows.iter()
        .min_by(|a, b| {
            (distance_in(a) - focus_in)
                .abs()
                .total_cmp(&(distance_in(b) - focus_in).abs())
        })
        .expect("at least one distance")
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
    pub fmr: f64,
    /// The largest FNMR allowed inside the range (default 1 %).
    pub max_fnmr: f64,
    /// The contiguous range around focus where FNMR at the target FMR ≤ `max_fnmr`, and its length.
    pub range_in: Option<(f64, f64)>,
    pub depth_in: f64,
    pub rows: Vec<PopulationRow>,
}

/// The score threshold at which `impostors` (any order) reach false-match rate `fmr`: the smallest t such that the
/// fraction of impostor scores ≥ t is ≤ `fmr`.
pub fn threshold_at_fmr(impostors: &[f64], fmr: f64) -> f64 {
    let mut v = impostors.to_vec();
    v.sort_by(|a, b| b.total_cmp(a));
    let allowed = (fmr * v.len() as f64).floor() as usize;
    match v.get(allowed) {
        // Scores strictly above the (allowed+1)-th highest are accepted.
        Some(&s) => s + 1e-9,
        None => f64::NEG_INFINITY,
    }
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

/// Every eye enrolled (best-focus `traditional`, from `enrol[i]`), then at every distance `trials` captures of every
/// eye scored against every enrolment: genuine against its own, impostor against the others.
pub fn run_population(
    pipeline: &Pipeline,
    camera: &Camera,
    enrolled: &[IrisCode],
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
                    failed += probe.is_none() as usize;
                    for (j, e) in enrolled.iter().enumerate() {
                        let s = rig.score(&probe, e);
                        if i == j {
                            genuine.push(s);
                        } else {
                            impostor.push(s);
                        }
                    }
                }
            }
            progress();
            let t = threshold_at_fmr(&impostor, fmr);
            let frac = |v: &[f64], f: &dyn Fn(f64) -> bool| {
                v.iter().filter(|&&s| f(s)).count() as f64 / v.len().max(1) as f64
            };
            Ok(PopulationRow {
                distance_in: round_in(d),
                genuine_mean: mean(&genuine),
                impostor_mean: mean(&impostor),
                threshold_at_fmr: t,
                fnmr_at_fmr: frac(&genuine, &|s| s < t),
                fnmr_at_threshold: frac(&genuine, &|s| s < threshold),
                fmr_at_threshold: frac(&impostor, &|s| s >= threshold),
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
        decode: settings.decode,
        eyes: eyes.len(),
        fmr,
        max_fnmr,
        range_in,
        depth_in,
        rows,
    })
}

/// The contiguous run of rows around the one nearest `focus_in` that pass `ok`: its end distances and length
/// (none, 0 if the row nearest focus fails).
fn contiguous_range<T>(
    rows: &[T],
    focus_in: f64,
    distance_in: impl Fn(&T) -> f64,
    ok: impl Fn(&T) -> bool,
) -> (Option<(f64, f64)>, f64) {
    let Some(start) = rows
        .iter()
        .enumerate()
        .min_by(|a, b| {
            (distance_in(a.1) - focus_in)
                .abs()
                .total_cmp(&(distance_in(b.1) - focus_in).abs())
        })
        .map(|(i, _)| i)
    else {
        return (None, 0.0);
    };
    if !ok(&rows[start]) {
        return (None, 0.0);
    }
    let (mut lo, mut hi) = (start, start);
    while lo > 0 && ok(&rows[lo - 1]) {
        lo -= 1;
    }
    while hi + 1 < rows.len() && ok(&rows[hi + 1]) {
        hi += 1;
    }
    let range = (distance_in(&rows[lo]), distance_in(&rows[hi]));
    (Some(range), range.1 - range.0)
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
        }
    }

    #[test]
    fn threshold_at_fmr_accepts_at_most_that_share_of_impostors() {
        let imp: Vec<f64> = (0..1000).map(|i| i as f64 / 1000.0).collect();
        let t = threshold_at_fmr(&imp, 0.01);
        let accepted = imp.iter().filter(|&&s| s >= t).count();
        assert_eq!(accepted, 10);
        assert_eq!(
            imp.iter()
                .filter(|&&s| s >= threshold_at_fmr(&imp, 0.0))
                .count(),
            0
        );
        assert_eq!(threshold_at_fmr(&imp, 1.0), f64::NEG_INFINITY);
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
    }
}
