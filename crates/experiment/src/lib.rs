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

/// Runs one camera over every distance; `progress` is called after each distance.
pub fn run_camera(
    pipeline: &Pipeline,
    camera: &Camera,
    enrolled: &IrisCode,
    eyes: (&EyeSource, &EyeSource),
    settings: &Settings,
    progress: &(dyn Fn() + Sync),
) -> Result<CameraResult, ExperimentError> {
    let det = &settings.detector;
    let engine = capture_engine(camera, det).map_err(capture_err)?;
    let match_cfg = &pipeline.config().matching;
    let bank = match settings.decode {
        DecodeMode::Single => Some(FilterBank::from_ranges(
            camera,
            &engine,
            &settings.distances_mm,
            &[&[(f64::MIN, f64::MAX)]],
            det,
            &settings.filter,
        )),
        DecodeMode::Bank3 => Some(FilterBank::from_ranges(
            camera,
            &engine,
            &settings.distances_mm,
            &BANK3_RANGES_IN,
            det,
            &settings.filter,
        )),
        _ => None,
    };
    // A single wide filter decodes a first look, from which the distance — and so the bank's filter — is estimated.
    let scout = match settings.decode {
        DecodeMode::Bank3 => Some(design(
            camera,
            &engine,
            &settings.distances_mm,
            det,
            &settings.filter,
        )),
        _ => None,
    };
    let rows = settings
        .distances_mm
        .par_iter()
        .map(|&d| -> Result<Row, ExperimentError> {
            let psf = engine.psf(&camera.pupil_phase(d)?);
            let oracle = (settings.decode == DecodeMode::Oracle)
                .then(|| design(camera, &engine, &[d], det, &settings.filter));
            let mut scores = [Vec::new(), Vec::new()];
            let mut failed = 0;
            for (e, eye) in [eyes.0, eyes.1].into_iter().enumerate() {
                let clean = blur_all(camera, &psf, &eye.scenes, d, det).map_err(capture_err)?;
                for t in 0..settings.trials {
                    let seed = settings.seed
                        ^ ((d * 1e3) as u64).wrapping_mul(0x9E37_79B9)
                        ^ ((e * 1000 + t + 1) as u64) << 32;
                    let raw = det.expose(&clean[t % clean.len()], camera.f_number(), seed);
                    let decoded = match (settings.decode, &bank, &oracle) {
                        (DecodeMode::None, _, _) => raw,
                        (DecodeMode::Oracle, _, Some(f)) => f.apply(&raw),
                        (DecodeMode::Single, Some(b), _) => b.select(d).apply(&raw),
                        (DecodeMode::Bank3, Some(b), _) => {
                            let first = scout
                                .as_ref()
                                .expect("bank3 has a scout filter")
                                .apply(&raw);
                            let estimate = wfiris_iris::segment(&first, &pipeline.config().segment)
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
                    let score = match pipeline.encode(&decoded) {
                        Ok(enc) => Probe::new(&enc.code, match_cfg.max_shift)
                            .compare(enrolled, match_cfg)
                            .map(|s| s.score)
                            .unwrap_or(0.0),
                        Err(_) => {
                            failed += 1;
                            0.0
                        }
                    };
                    scores[e].push(score);
                }
            }
            progress();
            let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
            Ok(Row {
                distance_in: (d / MM_PER_IN * 1e6).round() / 1e6,
                enrolled_mean: mean(&scores[0]),
                enrolled_min: scores[0].iter().cloned().fold(f64::INFINITY, f64::min),
                impostor_mean: mean(&scores[1]),
                impostor_max: scores[1].iter().cloned().fold(f64::NEG_INFINITY, f64::max),
                failed,
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    let (dof_range_in, dof_in) = depth_of_field(
        &rows,
        camera.focus_distance_mm() / MM_PER_IN,
        match_cfg.threshold,
    );
    let focus = rows
        .iter()
        .min_by(|a, b| {
            (a.distance_in - camera.focus_distance_mm() / MM_PER_IN)
                .abs()
                .total_cmp(&(b.distance_in - camera.focus_distance_mm() / MM_PER_IN).abs())
        })
        .expect("at least one distance");
    Ok(CameraResult {
        optics: camera.name().to_string(),
        decode: settings.decode,
        dof_in,
        dof_range_in,
        best_focus_ratio: focus.enrolled_mean / focus.impostor_mean.max(1e-3),
        rows,
    })
}

/// The contiguous run of distances around `focus_in` where the enrolled mean is ≥ `threshold` and the impostor's
/// maximum is below it; its length in inches (0 if the distance nearest focus fails).
pub fn depth_of_field(rows: &[Row], focus_in: f64, threshold: f64) -> (Option<(f64, f64)>, f64) {
    let ok = |r: &Row| r.enrolled_mean >= threshold && r.impostor_max < threshold;
    let Some(start) = rows
        .iter()
        .enumerate()
        .min_by(|a, b| {
            (a.1.distance_in - focus_in)
                .abs()
                .total_cmp(&(b.1.distance_in - focus_in).abs())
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
    let range = (rows[lo].distance_in, rows[hi].distance_in);
    (Some(range), range.1 - range.0)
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
