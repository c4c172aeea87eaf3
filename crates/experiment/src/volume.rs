//! The imaging volume (paper Sec. 1 and 6; issue 15): over a grid of head positions — the enrolled eye at (x, y) mm
//! from the optical axis in the object plane at distance z — a whole face is imaged through each camera, decoded
//! as the camera decodes, searched for eyes ([`wfiris_iris::locate::locate_eyes`]), and every eye found is encoded
//! and scored against the enrolment. A position is *recognised* by the depth of field's criterion: the mean genuine
//! score ≥ the threshold and every impostor score below it. The volume is the recognised cells × the cell's volume.
//!
//! The face is person 1 of the seed ([`Face::new`]); its left eye is the synthetic pair's enrolled eye, enrolled as
//! the sweep enrols it (a best-focus capture of its eye-sized image 0 through `traditional`, and with
//! `enrol_captures` > 1 of its images 1001, 1002, …; [`enroll_captures`]). A frame's genuine score is the best of
//! every eye found against every template of the enrolment (the face's right eye, a different iris, is
//! among them when it is in the frame, as it would be for a device); its impostor score is the best of every eye
//! found against the enrolments of other people's left eyes (persons 2, 3, …). `bank3` estimates the distance from
//! the strongest eye's iris diameter in the scout-decoded frame, assuming the nominal 11.71 mm ([`LocatedIris`]):
//! no estimator sees the truth. Each position's scene is drawn once (its probe image cycling with the position) and
//! blurred once per camera; its trials are new sensor noise on that frame. The search looks for the human iris
//! sizes over the grid's distances (the device's working range), not for the frame's true size.
//!
//! The enrolled eye's corneal reflection is drawn by the camera at its true radiance, blurred before the sensor
//! clips it, and fitted and taken out by the decoder, as in the sweep; the other eye has none (a `Scene` holds one).
//! Each frame is blurred as the camera blurs over its field ([`FieldBlur`]): the PSF of each object point where the
//! camera file models field aberrations (`[lens.field]`; a patch grid, the presets have none and keep the axis'
//! PSF), and the relative illumination (cos⁴ and vignetting) everywhere. The head may be turned (yaw, pitch); real
//! eyes may be set into the faces ([`run_volume_with`]); a camera with field aberrations may be decoded at each
//! eye's field point ([`FieldDecoding`]). Not modelled (docs/volume.md): the turned head's other eye at its own
//! depth.

use std::collections::HashMap;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

use rayon::prelude::*;
use serde::Serialize;
use wfiris_capture::{Exposure, FieldBlur, Scene};
use wfiris_decode::{DecodeMode, Decoder, FilterChoice, KnownDistance, LocatedIris};
use wfiris_image::Circle;
use wfiris_image::GreyImage;
use wfiris_iris::locate::{locate_eyes, FoundEye, LocateConfig};
use wfiris_iris::{IrisCode, Pipeline};
use wfiris_optics::units::MM_PER_IN;
use wfiris_optics::{Camera, Psf, PsfEngine};
use wfiris_synth::periocular::{render_face_with, Face, FaceEyes, FaceFrame, FaceTruth, HeadPose};
use wfiris_synth::{EyeIdentity, SceneConfig, Side};

use crate::error::ExperimentError;
use crate::eyes::{
    real_face_eyes, synthetic_eye, synthetic_eye_scene, synthetic_scene, RealFaceEye,
    ENROLMENT_IMAGE_BASE, NOMINAL_IRIS_DIAMETER_MM,
};
use crate::intervals::{clopper_pearson, percentile_interval, resample_indices, Interval};
use crate::intervals::{BOOTSTRAP_REPLICATES, CONFIDENCE};
use crate::localisation::decoded_shift_px;
use crate::population::{threshold_at_fmr, Criteria};
use crate::progress::Progress;
use crate::rig::{check_enrol_captures, enroll_captures, trial_seed, Rig, RigParts};
use crate::settings::Settings;

/// The face scene's sampling in the object plane, px/mm, or 1.25 × the sensor's sampling at the eye where that is
/// finer (the 1/3-in sensor samples 21.7 px/mm at 21.5 in and 32 px/mm at 14 in).
pub const SCENE_PX_PER_MM: f64 = 26.0;
/// The human limbus diameters the search looks for, mm: below the 1st and above the 99th percentile of adults
/// (11.71 ± 0.42 mm, Rüfer et al. 2005), with a 10 % margin for blur on each side.
pub const SEARCH_IRIS_DIAMETER_MM: (f64, f64) = (0.9 * 10.6, 1.1 * 12.8);
/// The default grid (`wfiris volume`, Python `wfiris.volume`), as START:STOP:STEP: the enrolled eye's x and y, mm,
/// and the distances, in. It reaches past the 1/3-in sensor's field and past every preset's depth of field, and runs
/// in ≈ 9 min on 2 cores (docs/benchmarks.md).
pub const DEFAULT_X_MM: &str = "-45:45:15";
pub const DEFAULT_Y_MM: &str = "-30:30:15";
pub const DEFAULT_DISTANCES_IN: &str = "12.5:42.5:3";
/// The cameras compared by default: the four presets.
pub const DEFAULT_OPTICS: &str = "traditional,commercial-f8,wfc-cubic,wfc-designed";
/// Probe images per eye the default run cycles through.
pub const DEFAULT_SOURCES: u32 = 6;
/// Most frames a volume run may capture (cameras × cells × trials).
pub const MAX_VOLUME_FRAMES: usize = 200_000;
/// The search located the enrolled eye when an eye it found has its limbus centre within this many px of the true
/// one and its radius within this fraction of the true radius (the whole-frame test's criterion).
pub const LOCATED_WITHIN_PX: f32 = 3.0;
pub const LOCATED_RADIUS_WITHIN: f32 = 0.05;
/// Most impostor identities.
pub const MAX_IMPOSTORS: usize = 50;
/// Most people of a population run.
pub const MAX_PEOPLE: usize = 100;

/// Where the enrolled eye is put: every (x, y) at every distance, mm (x to the frame's right, y down, from the
/// optical axis in the object plane).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VolumeGrid {
    pub xs_mm: Vec<f64>,
    pub ys_mm: Vec<f64>,
    pub distances_mm: Vec<f64>,
}

impl VolumeGrid {
    /// Refuses an axis that is empty, not finite, not strictly increasing or not evenly spaced (a cell's volume
    /// is the product of the steps), and distances nearer than 100 mm.
    pub fn validate(&self) -> Result<(), ExperimentError> {
        for (field, axis) in [
            ("x_mm", &self.xs_mm),
            ("y_mm", &self.ys_mm),
            ("distances_in", &self.distances_mm),
        ] {
            let invalid = |reason: String| Err(ExperimentError::Invalid { field, reason });
            if axis.is_empty() {
                return invalid("has no value".into());
            }
            if axis.iter().any(|v| !v.is_finite()) {
                return invalid(format!("has a value that is not finite: {axis:?}"));
            }
            if axis.windows(2).any(|w| w[1] <= w[0]) {
                return invalid(format!("must be strictly increasing: {axis:?}"));
            }
            let step = Self::step(axis);
            if axis
                .windows(2)
                .any(|w| ((w[1] - w[0]) - step).abs() > 1e-6 * step.max(1.0))
            {
                return invalid(format!("must be evenly spaced: {axis:?}"));
            }
        }
        if self.distances_mm[0] < 100.0 {
            return Err(ExperimentError::Invalid {
                field: "distances_in",
                reason: format!(
                    "must be at least 100 mm (got {:.1} mm)",
                    self.distances_mm[0]
                ),
            });
        }
        Ok(())
    }

    /// The cells: every (x, y, distance), distance-major.
    pub fn cells(&self) -> usize {
        self.xs_mm.len() * self.ys_mm.len() * self.distances_mm.len()
    }

    /// One axis' step; an axis of one value stands for a 1 mm slab (a slice's "volume" is then its area × 1 mm).
    fn step(axis: &[f64]) -> f64 {
        if axis.len() < 2 {
            1.0
        } else {
            axis[1] - axis[0]
        }
    }

    /// The volume each cell stands for, in³: the product of the three steps.
    pub fn cell_in3(&self) -> f64 {
        Self::step(&self.xs_mm) * Self::step(&self.ys_mm) * Self::step(&self.distances_mm)
            / MM_PER_IN.powi(3)
    }
}

/// A volume run: the grid, the captures per cell, and how many other people's enrolments score impostors.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VolumeSpec {
    pub grid: VolumeGrid,
    /// Captures of the face per cell (new noise each, cycling through the eye's probe images).
    pub trials: usize,
    /// Further people whose left eyes are enrolled only as impostors (persons `people` + 1, + 2, …).
    pub impostors: usize,
    /// Probe images per eye the trials cycle through (images 1..=sources; image 0 is enrolled).
    pub sources: u32,
    /// The people whose faces are put at every position (persons 1..=people, each enrolled by its left eye; each
    /// is an impostor to the others). One: the enrolled eye of person 1, a position recognised by the depth of
    /// field's score criterion. More: a population, a position recognised where its FNMR at `criteria.fmr` is at
    /// most `criteria.max_fnmr` (the population sweep's criterion).
    pub people: usize,
    /// The population's operating point (used when `people` ≥ 2).
    pub criteria: Criteria,
    /// The head's yaw and pitch at every position, degrees ([`HeadPose`]; 0, 0: facing the camera). The enrolled
    /// eye stays at the cell's position and looks at the camera; the other eye moves with the head.
    pub yaw_deg: f64,
    pub pitch_deg: f64,
    /// How frames of a camera with field aberrations are decoded ([`FieldDecoding`]).
    pub field_decoding: FieldDecoding,
    /// Templates each enrolment holds (1..=[`crate::MAX_ENROL_CAPTURES`]): best-focus captures of the eye's
    /// enrolment references through `traditional` ([`enroll_captures`]), every score the best over them. One is the
    /// sweep's single-capture enrolment.
    pub enrol_captures: usize,
}

/// How a volume run decodes the frames of a camera whose file models field aberrations (`[lens.field]`; for any
/// other camera every field point's PSF is the axis', and all three are the same).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FieldDecoding {
    /// Every frame through the filters designed from the axis' PSFs, the decoder as built.
    #[default]
    Axis,
    /// Each eye found in the axis-decoded frame is decoded again through filters designed where it was found in the
    /// frame (rounded to [`FIELD_DECODING_STEP_MM`] on the sensor; at each filter distance, the object point imaged
    /// there), then found again there and encoded.
    Located,
    /// An oracle, for comparison only: as `Located`, where the enrolled eye's true position (the cell's x, y) is
    /// imaged.
    Oracle,
}

impl FieldDecoding {
    /// `axis`, `located` or `oracle`; anything else is an error that lists them.
    pub fn parse(text: &str) -> Result<Self, ExperimentError> {
        match text {
            "axis" => Ok(Self::Axis),
            "located" => Ok(Self::Located),
            "oracle" => Ok(Self::Oracle),
            _ => Err(ExperimentError::Invalid {
                field: "field_decoding",
                reason: format!("unknown '{text}' (axis, located, oracle)"),
            }),
        }
    }
}

/// The image points a field-dependent decoding designs filters at, mm on the sensor from its centre: a lattice this
/// fine (0.5 mm is 5 mm in the object plane at 21.5 in; the 2/3-in sensor's 8.8 × 6.6 mm holds 19 × 15 points, each
/// designed once, when first met).
pub const FIELD_DECODING_STEP_MM: f64 = 0.5;

/// The lattice point of [`FIELD_DECODING_STEP_MM`] nearest the image point `xy` mm, in steps.
fn field_lattice(xy: (f64, f64)) -> (i64, i64) {
    (
        (xy.0 / FIELD_DECODING_STEP_MM).round() as i64,
        (xy.1 / FIELD_DECODING_STEP_MM).round() as i64,
    )
}

impl VolumeSpec {
    /// How many real eyes [`run_volume_with`] needs: each person's two and the further impostors'.
    pub fn real_eyes_needed(&self) -> usize {
        2 * self.people + self.impostors
    }
}

/// The real eyes of the folder `dir` a run of `spec` sets into its faces ([`real_face_eyes`], scaled about the
/// nominal iris diameter): the first [`VolumeSpec::real_eyes_needed`] eye folders with a segmentable image.
pub fn real_eyes_for(
    spec: &VolumeSpec,
    segment_cfg: &wfiris_iris::SegmentConfig,
    dir: &std::path::Path,
) -> Result<Vec<RealFaceEye>, ExperimentError> {
    real_face_eyes(
        segment_cfg,
        dir,
        NOMINAL_IRIS_DIAMETER_MM,
        spec.real_eyes_needed(),
    )
}

/// The largest head yaw or pitch a volume run takes, degrees: the eyes must turn back by as much to look at the
/// camera, and the eye's oculomotor range is about ±45° (Guitton & Volle, J. Neurophysiol. 58:427, 1987).
pub const MAX_HEAD_TURN_DEG: f64 = 45.0;

impl VolumeSpec {
    /// Checks the grid, the trials (1..=[`crate::settings::MAX_TRIALS`]), impostors (1..=[`MAX_IMPOSTORS`]),
    /// people (1..=[`MAX_PEOPLE`]) and the criteria, sources (≥ 1) and the frames to capture for `cameras` cameras
    /// (≤ [`MAX_VOLUME_FRAMES`]).
    pub fn validate(&self, cameras: usize) -> Result<(), ExperimentError> {
        self.grid.validate()?;
        let invalid = |field, reason| Err(ExperimentError::Invalid { field, reason });
        if !(1..=MAX_PEOPLE).contains(&self.people) {
            return invalid(
                "people",
                format!("must be in 1..={MAX_PEOPLE}, got {}", self.people),
            );
        }
        self.criteria.validate()?;
        if !(1..=crate::settings::MAX_TRIALS).contains(&self.trials) {
            return invalid(
                "trials",
                format!(
                    "must be in 1..={}, got {}",
                    crate::settings::MAX_TRIALS,
                    self.trials
                ),
            );
        }
        if !(1..=MAX_IMPOSTORS).contains(&self.impostors) {
            return invalid(
                "impostors",
                format!("must be in 1..={MAX_IMPOSTORS}, got {}", self.impostors),
            );
        }
        if self.sources == 0 {
            return invalid("sources", "must be at least 1".into());
        }
        check_enrol_captures(self.enrol_captures)?;
        for (field, v) in [("yaw-deg", self.yaw_deg), ("pitch-deg", self.pitch_deg)] {
            if !(v.is_finite() && v.abs() <= MAX_HEAD_TURN_DEG) {
                return invalid(
                    field,
                    format!("must be within ±{MAX_HEAD_TURN_DEG}° (the eyes' range to look back at the camera), got {v}"),
                );
            }
        }
        let frames = (cameras as f64)
            * (self.grid.cells() as f64)
            * (self.trials as f64)
            * (self.people as f64);
        if frames > MAX_VOLUME_FRAMES as f64 {
            return invalid(
                "x-mm, --y-mm, --distances-in, --trials, --people",
                format!(
                    "{frames} frames ({cameras} cameras × {} cells × {} trials × {} people) is more than the \
                     {MAX_VOLUME_FRAMES} a run may capture",
                    self.grid.cells(),
                    self.trials,
                    self.people
                ),
            );
        }
        Ok(())
    }
}

/// One position of the enrolled eye.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VolumeCell {
    pub x_mm: f64,
    pub y_mm: f64,
    pub distance_in: f64,
    /// False where no pixel of the enrolled iris reaches the sensor: such a cell is not recognised and is not
    /// captured (its score lists are empty).
    pub captured: bool,
    /// Whether the enrolled eye's whole iris lies inside the frame.
    pub iris_inside: bool,
    /// Each capture's genuine score: the best of every eye found against the enrolment (0 when no eye was found);
    /// in a population run every person's captures, person by person.
    pub genuine: Vec<f64>,
    /// Each capture's highest impostor score.
    pub impostor_max: Vec<f64>,
    /// A population run's false non-match rate here at its distance's threshold for the target FMR
    /// (`VolumeResult::threshold_at_fmr_per_distance`; a capture with no eye found is a non-match), with its
    /// Clopper–Pearson interval ([`CONFIDENCE`]); `None` for one person.
    pub fnmr_at_fmr: Option<f64>,
    pub fnmr_ci95: Option<Interval>,
    /// Captures in which no eye was found (failure to acquire).
    pub no_eye: usize,
    /// Captures in which an eye was found within [`LOCATED_WITHIN_PX`] and [`LOCATED_RADIUS_WITHIN`] of the
    /// enrolled eye's true limbus, carried where the decoded system displaces the image (`system_shift_px`): the
    /// truth judges the search; the search never sees it.
    pub located: usize,
    /// The same against the true limbus not moved by the system's displacement.
    pub located_unshifted: usize,
    /// Each capture's displacement of the image by the decoded system — optics at the eye's field point, pixel and
    /// the filter the decoder chose — frame px (x, y) ([`crate::localisation::decoded_shift_px`]).
    pub system_shift_px: Vec<[f64; 2]>,
    /// Each capture's found limbus centre nearest the true one, minus the true one not moved by the displacement,
    /// frame px (`None`: no eye found). Set beside `system_shift_px`, it shows whether the search sees the shift.
    pub found_offset_px: Vec<Option<[f64; 2]>>,
    /// Captures for which `bank3` chose another range's filter than the true distance's.
    pub wrong_filter: usize,
    pub genuine_mean: f64,
    pub recognised: bool,
}

/// One camera over the grid.
#[derive(Debug, Clone, Serialize)]
pub struct VolumeResult {
    pub optics: String,
    pub sensor: String,
    pub decode: DecodeMode,
    pub cells: Vec<VolumeCell>,
    /// The recognised volume, in³ and cm³.
    pub volume_in3: f64,
    pub volume_cm3: f64,
    /// Its bootstrap interval ([`CONFIDENCE`], [`BOOTSTRAP_REPLICATES`]): over each cell's captures for one
    /// person, over the people for a population (thresholds and FNMRs recomputed for each resample).
    pub volume_interval_in3: Option<Interval>,
    /// A population run's threshold for the target FMR at each distance, from every impostor comparison of the
    /// distance's captures (empty for one person; `None` where nothing was captured).
    pub threshold_at_fmr_per_distance: Vec<Option<f64>>,
    /// The volume of the cells whose enrolled iris lies wholly in the frame: the field of view's bound.
    pub field_volume_in3: f64,
    /// A recognised cell lies on the grid's boundary: the volume may be cut off by the grid (a lower bound).
    pub touches_grid_edge: bool,
    /// Recognised cells per distance, in the grid's order.
    pub recognised_per_distance: Vec<usize>,
    /// Frames in which the whole enrolled iris lay in the frame, and of them those where no eye was found
    /// (failure to acquire).
    pub frames_iris_inside: usize,
    pub no_eye_iris_inside: usize,
    /// Of the frames with the whole enrolled iris inside, those in which it was located (as [`VolumeCell::located`]),
    /// and those in which it was within the tolerances of the truth not moved by the system's displacement.
    pub located_iris_inside: usize,
    pub located_unshifted_iris_inside: usize,
    /// Frames for which `bank3` chose another range's filter than the true distance's.
    pub wrong_filter: usize,
    /// The frame blur's patch grid at each distance (nodes along x and y: [1, 1] where the camera file models no
    /// field aberrations), and the worst L1 difference between a true PSF and its interpolation over all of them
    /// ([`wfiris_capture::FieldBlur::interpolation_error`]).
    pub patch_grid_per_distance: Vec<[usize; 2]>,
    pub patch_interpolation_error: f64,
}

/// One capture of a volume run, before its cell summarises it.
struct Shot {
    /// The person (0-based) whose face this is.
    person: usize,
    genuine: f64,
    impostor: f64,
    /// The scores against every other enrolment: the population's other people, then the further impostors.
    impostors: Vec<f64>,
    no_eye: bool,
    /// bank3 chose another range's filter than the true distance's.
    wrong: bool,
    inside: bool,
    located: bool,
    located_unshifted: bool,
    shift: [f64; 2],
    found_offset: Option<[f64; 2]>,
}

/// Every camera's result over one grid.
#[derive(Debug, Clone, Serialize)]
pub struct VolumeReport {
    pub grid: VolumeGrid,
    /// Whose eyes were put at the positions: synthetic faces, or real eyes set into them ([`run_volume_with`]).
    pub eyes: String,
    pub trials: usize,
    pub impostors: usize,
    /// People put at each position, and (for more than one) the population's operating point.
    pub people: usize,
    pub criteria: Option<Criteria>,
    /// The head's yaw and pitch at every position, degrees.
    pub yaw_deg: f64,
    pub pitch_deg: f64,
    /// How frames of cameras with field aberrations were decoded.
    pub field_decoding: FieldDecoding,
    /// Templates per enrolment, every score the best over them.
    pub enrol_captures: usize,
    pub threshold: f64,
    pub cell_in3: f64,
    pub cameras: Vec<VolumeResult>,
}

/// The search's settings for a camera over `distances_mm`: the human iris sizes ([`SEARCH_IRIS_DIAMETER_MM`]) at
/// the nearest and farthest distance, in its pixels. Refuses a range wider than the search's
/// [`wfiris_iris::locate::MAX_RADIUS_RATIO`]:1.
pub fn locate_config_for(
    camera: &Camera,
    distances_mm: &[f64],
    pipeline: &Pipeline,
) -> Result<LocateConfig, ExperimentError> {
    let radius_px = |d_mm: f64, iris_mm: f64| -> Result<f32, ExperimentError> {
        Ok(
            (0.5 * iris_mm * camera.magnification(d_mm)? / (camera.sensor().pitch_um * 1e-3))
                as f32,
        )
    };
    let (near, far) = (
        distances_mm.iter().copied().fold(f64::INFINITY, f64::min),
        distances_mm.iter().copied().fold(0.0, f64::max),
    );
    let (lo, hi) = (
        radius_px(far, SEARCH_IRIS_DIAMETER_MM.0)?,
        radius_px(near, SEARCH_IRIS_DIAMETER_MM.1)?,
    );
    let cfg = LocateConfig {
        segment: pipeline.config().segment.clone(),
        ..LocateConfig::for_iris_radius_px(lo, hi)
    };
    cfg.validate().map_err(|e| ExperimentError::Invalid {
        field: "distances_in",
        reason: format!(
            "{:.1}–{:.1} in is too deep for one search of the whole frame ({e})",
            near / MM_PER_IN,
            far / MM_PER_IN
        ),
    })?;
    Ok(cfg)
}

/// The face scene of the enrolled eye at (x, y) mm for `camera` at `distance_mm`: the field of view and a
/// pixel's margin, drawn at [`SCENE_PX_PER_MM`] or 1.25 × the sensor's sampling at the eye, whichever is finer.
#[allow(clippy::too_many_arguments)]
fn face_scene(
    camera: &Camera,
    distance_mm: f64,
    face: &Face,
    given: FaceEyes<'_>,
    image: u32,
    (x_mm, y_mm): (f64, f64),
    (yaw_deg, pitch_deg): (f64, f64),
    seed: u64,
) -> Result<(Scene, FaceTruth), ExperimentError> {
    let m = camera.magnification(distance_mm)?;
    let sensor = camera.sensor();
    let pitch_mm = sensor.pitch_um * 1e-3;
    let px_per_mm = SCENE_PX_PER_MM.max(1.25 * m / pitch_mm);
    let size = |px: u32| ((px as f64 + 1.0) * pitch_mm / m * px_per_mm).ceil() as usize;
    let frame = FaceFrame {
        width: size(sensor.width_px),
        height: size(sensor.height_px),
        px_per_mm,
    };
    // The left eye sits half the IPD to the right of the point between the eyes (the subject faces the camera;
    // a yawed head foreshortens the IPD by cos(yaw)).
    let pose = HeadPose {
        x_mm: x_mm - 0.5 * face.ipd_mm * yaw_deg.to_radians().cos(),
        y_mm,
        roll_deg: 0.0,
        yaw_deg,
        pitch_deg,
    };
    // The camera adds the enrolled (left) eye's corneal reflection at its true radiance, as the sweep's scenes
    // (a Scene holds one: the right eye, a distractor here, has none).
    let cfg = SceneConfig {
        seed,
        specular_spot: false,
        ..SceneConfig::default()
    };
    let (image, truth) = render_face_with(face, given, image, &pose, &frame, &cfg);
    let scene = Scene {
        image,
        mm_per_px: 1.0 / px_per_mm,
        corneal_apex_px: None,
    };
    let scene = match truth.eyes.iter().find(|e| e.truth.side == Side::Left) {
        Some(e) => scene.with_corneal_apex(e.truth.pupil.x as f64, e.truth.pupil.y as f64),
        None => scene,
    };
    Ok((scene, truth))
}

/// What makes two cameras' scenes of one position the same: the magnification, the pitch and the sensor's size.
type SceneKey = (u64, u64, u32, u32);

/// Where a circle found in `camera`'s frame lies on the sensor, mm from its centre (the optical axis).
fn image_point_mm(camera: &Camera, c: Circle) -> (f64, f64) {
    let s = camera.sensor();
    let mm_per_px = s.pitch_um * 1e-3;
    (
        (c.x as f64 - 0.5 * (s.width_px as f64 - 1.0)) * mm_per_px,
        (c.y as f64 - 0.5 * (s.height_px as f64 - 1.0)) * mm_per_px,
    )
}

/// The sensor's half-width and half-height, mm.
fn sensor_half_mm(camera: &Camera) -> (f64, f64) {
    let s = camera.sensor();
    (
        0.5 * s.width_px as f64 * s.pitch_um * 1e-3,
        0.5 * s.height_px as f64 * s.pitch_um * 1e-3,
    )
}

/// Whether any of the iris of radius `r_mm` at (x, y) mm in the object plane at `distance_mm` falls on `camera`'s
/// sensor (the image is upright: an object at +(x, y) is imaged at +m·(x, y) from the sensor's centre).
fn iris_can_be_in_frame(
    camera: &Camera,
    distance_mm: f64,
    (x_mm, y_mm): (f64, f64),
    r_mm: f64,
) -> Result<bool, ExperimentError> {
    let m = camera.magnification(distance_mm)?;
    let s = camera.sensor();
    let (half_w, half_h) = (
        0.5 * s.width_px as f64 * s.pitch_um * 1e-3,
        0.5 * s.height_px as f64 * s.pitch_um * 1e-3,
    );
    let (dx, dy) = (
        ((x_mm * m).abs() - half_w).max(0.0),
        ((y_mm * m).abs() - half_h).max(0.0),
    );
    Ok(dx.hypot(dy) < r_mm * m)
}

/// Runs every camera over `spec`'s grid: each cell's scene is drawn once and imaged through every camera (the
/// same scene, light, detector and recogniser). `settings` gives the detector, the decoding mode and filters and
/// the seed; its distances are replaced by the grid's.
pub fn run_volume(
    pipeline: &Pipeline,
    cameras: &[Camera],
    settings: &Settings,
    spec: &VolumeSpec,
    progress: &(dyn Fn(Progress) + Sync),
) -> Result<VolumeReport, ExperimentError> {
    run_volume_with(pipeline, cameras, settings, spec, None, progress)
}

/// [`run_volume`] with real eyes set into the faces where `real` is given ([`crate::eyes::real_face_eyes`]; at
/// least 2 × `spec.people` + `spec.impostors` of them): person k's left eye, enrolled from its first image and
/// probed with the others of its session, is real eye k; its right eye, a distractor no one enrolls, is real eye
/// people + k; the further impostors are real eyes 2 × people + j. The face round them (its skin, brows, IPD) is
/// person k's synthetic face. A real eye's "truth" in the frame, by which its localisation is judged, is its
/// segmented circles moved and scaled: an estimate.
pub fn run_volume_with(
    pipeline: &Pipeline,
    cameras: &[Camera],
    settings: &Settings,
    spec: &VolumeSpec,
    real: Option<&[RealFaceEye]>,
    progress: &(dyn Fn(Progress) + Sync),
) -> Result<VolumeReport, ExperimentError> {
    spec.validate(cameras.len())?;
    if let Some(real) = real {
        let need = spec.real_eyes_needed();
        if real.len() < need {
            return Err(ExperimentError::Invalid {
                field: "eyes",
                reason: format!(
                    "{} people and {} impostors need {need} real eyes (each person's two and the impostors'), got {}",
                    spec.people,
                    spec.impostors,
                    real.len()
                ),
            });
        }
    }
    let grid = &spec.grid;
    let settings = Settings {
        distances_mm: grid.distances_mm.clone(),
        trials: spec.trials,
        ..settings.clone()
    };
    let seed = settings.seed;
    // The search's settings first: a grid too deep for one search is refused before any work.
    let locates = cameras
        .iter()
        .map(|camera| locate_config_for(camera, &grid.distances_mm, pipeline))
        .collect::<Result<Vec<_>, _>>()?;
    let faces: Vec<Face> = (1..=spec.people as u32)
        .map(|k| Face::new(seed, k))
        .collect();
    let scene_cfg = synthetic_scene(seed);
    // A synthetic eye's enrolment references are the population sweep's: its image 0, then images
    // ENROLMENT_IMAGE_BASE + 1, + 2, … (never probes).
    let enrol_of = |eye: &EyeIdentity| -> Result<Vec<IrisCode>, ExperimentError> {
        let (source, first) = synthetic_eye(eye, 1, &scene_cfg);
        let mut references = vec![first];
        references.extend(
            (1..spec.enrol_captures as u32)
                .map(|k| synthetic_eye_scene(eye, ENROLMENT_IMAGE_BASE + k, &scene_cfg)),
        );
        enroll_captures(
            pipeline,
            &source.name,
            &references,
            spec.enrol_captures,
            &settings,
        )
    };
    // Every person's enrolment, then the further impostors' (persons people + 1, …): for one person, persons 2, 3, ….
    // A real eye is enrolled from its first image, then its other sessions' images, as the sweep enrols it.
    let enrol_real = |eye: &RealFaceEye| {
        enroll_captures(
            pipeline,
            &eye.name,
            &eye.references,
            spec.enrol_captures,
            &settings,
        )
    };
    let enrolled: Vec<Vec<IrisCode>> = (0..spec.people)
        .into_par_iter()
        .map(|k| match real {
            Some(real) => enrol_real(&real[k]),
            None => enrol_of(&faces[k].left),
        })
        .collect::<Result<_, _>>()?;
    let impostors: Vec<Vec<IrisCode>> = (0..spec.impostors)
        .into_par_iter()
        .map(|k| match real {
            Some(real) => enrol_real(&real[2 * spec.people + k]),
            None => enrol_of(&EyeIdentity::new(
                seed,
                (spec.people + 1 + k) as u32,
                Side::Left,
            )),
        })
        .collect::<Result<_, _>>()?;
    let rigs: Vec<(Rig<'_>, LocateConfig)> = cameras
        .par_iter()
        .zip(locates)
        .map(|(camera, locate)| {
            let parts = RigParts::new(camera, &settings)?;
            Ok((Rig::from_parts(pipeline, camera, &settings, parts), locate))
        })
        .collect::<Result<_, ExperimentError>>()?;
    // A field-dependent decoding's design engines (the decoder's own, over the filters' distances), for the cameras
    // whose file models field aberrations and which are decoded; and its decoders, by camera and field point.
    let field_engines: Vec<Option<PsfEngine>> = rigs
        .iter()
        .map(|(rig, _)| {
            let aware = spec.field_decoding != FieldDecoding::Axis
                && rig.camera.has_field_model()
                && rig.decoder().mode() != DecodeMode::None;
            aware
                .then(|| -> Result<PsfEngine, ExperimentError> {
                    // Sampled for the phase at the field's corners (10 % past them, for the lattice's rounding) at
                    // every filter distance, where the field aberrations are largest.
                    let camera = rig.camera;
                    let mut phases = Vec::new();
                    for &d in settings.filter_distances_mm() {
                        let m = camera.magnification(d)?;
                        let (hx, hy) = sensor_half_mm(camera);
                        let (hx, hy) = (hx / m, hy / m);
                        phases.push(camera.pupil_phase(d)?);
                        for (sx, sy) in [(1.0, 1.0), (-1.0, 1.0), (1.0, -1.0), (-1.0, -1.0)] {
                            phases.push(camera.pupil_phase_at(d, (1.1 * sx * hx, 1.1 * sy * hy))?);
                        }
                    }
                    Ok(wfiris_capture::capture_engine_for(
                        camera,
                        &rig.detector,
                        &phases,
                    )?)
                })
                .transpose()
        })
        .collect::<Result<_, _>>()?;
    type FieldKey = (usize, i64, i64);
    let field_decoders: Mutex<HashMap<FieldKey, Arc<Decoder>>> = Mutex::default();
    // The decoder for image point `xy`, mm from the sensor's centre (its lattice point's).
    let field_decoder = |ci: usize, engine: &PsfEngine, xy: (f64, f64)| {
        let q = field_lattice(xy);
        if let Some(d) = field_decoders
            .lock()
            .expect("not poisoned")
            .get(&(ci, q.0, q.1))
        {
            return Ok::<_, ExperimentError>(Arc::clone(d));
        }
        // Designed outside the lock (two threads may design one point once each; neither waits).
        let rig = &rigs[ci].0;
        let point = (
            q.0 as f64 * FIELD_DECODING_STEP_MM,
            q.1 as f64 * FIELD_DECODING_STEP_MM,
        );
        let d = Arc::new(rig.decoder().at_field_point(
            rig.camera,
            engine,
            point,
            &rig.detector,
            &settings.filter,
        )?);
        field_decoders
            .lock()
            .expect("not poisoned")
            .insert((ci, q.0, q.1), Arc::clone(&d));
        Ok(d)
    };
    let threshold = pipeline.config().matching.threshold;
    let total = grid.cells() * spec.trials * cameras.len() * spec.people;
    let done = AtomicUsize::new(0);
    // cells[camera][cell]
    let mut per_camera: Vec<Vec<VolumeCell>> =
        vec![Vec::with_capacity(grid.cells()); cameras.len()];
    let mut patch_grids: Vec<Vec<[usize; 2]>> = vec![Vec::new(); cameras.len()];
    let mut patch_errors = vec![0.0f64; cameras.len()];
    // Each camera's frame blur at each distance: the PSF over the field (a patch grid where the camera file models
    // field aberrations) and the relative illumination; small (a few kernels), so planned for every distance first.
    let fields_at: Vec<Vec<FieldBlur>> = grid
        .distances_mm
        .par_iter()
        .map(|&d| {
            rigs.par_iter()
                .map(|(rig, _)| FieldBlur::plan(rig.camera, rig.engine(), d, &rig.detector))
                .collect::<Result<Vec<_>, _>>()
        })
        .collect::<Result<_, _>>()?;
    // Each camera's axis PSF at each distance, for the decoded system's displacement (None where the camera file
    // models field aberrations: that PSF is taken at each eye's field point).
    let axis_psfs: Vec<Vec<Option<Arc<Psf>>>> = grid
        .distances_mm
        .par_iter()
        .map(|&d| {
            rigs.par_iter()
                .map(|(rig, _)| -> Result<_, ExperimentError> {
                    Ok(if rig.camera.has_field_model() {
                        None
                    } else {
                        Some(Arc::new(
                            rig.engine().psf_checked(&rig.camera.pupil_phase(d)?)?,
                        ))
                    })
                })
                .collect::<Result<Vec<_>, _>>()
        })
        .collect::<Result<_, _>>()?;
    for fields in &fields_at {
        for (c, field) in fields.iter().enumerate() {
            patch_grids[c].push([field.grid().0, field.grid().1]);
            patch_errors[c] = patch_errors[c].max(field.interpolation_error());
        }
    }
    let positions: Vec<(f64, f64)> = grid
        .ys_mm
        .iter()
        .flat_map(|&y| grid.xs_mm.iter().map(move |&x| (x, y)))
        .collect();
    let jobs: Vec<(usize, usize)> = (0..grid.distances_mm.len())
        .flat_map(|di| (0..positions.len()).map(move |p| (di, p)))
        .collect();
    // One person's captures through one camera at one (distance, position): the person's face drawn with its left
    // eye there (once for every camera that sees the same field at the same sampling: the presets share one lens
    // and sensor, `drawn`), blurred by the camera, and `trials` frames of new noise on it, as the sweep's captures
    // of one source image are. Person k's scene and noise take stream p + k·positions, so that person 1's are
    // those of a one-person run.
    let shoot = |di: usize,
                 p: usize,
                 ci: usize,
                 k: usize,
                 drawn: &mut Vec<(SceneKey, Arc<(Scene, FaceTruth)>)>,
                 eye_psfs: &mut [Option<Arc<Psf>>]|
     -> Result<Vec<Shot>, ExperimentError> {
        let (d, xy) = (grid.distances_mm[di], positions[p]);
        let ((rig, locate), field) = (&rigs[ci], &fields_at[di][ci]);
        let face = &faces[k];
        let stream = p + k * positions.len();
        let camera = rig.camera;
        let sensor = camera.sensor();
        // The eyes set into person k's face: its own synthetic ones, or real eyes k (enrolled) and people + k.
        let given = real.map_or(FaceEyes::default(), |real| {
            let (own, other) = (&real[k], &real[spec.people + k]);
            FaceEyes {
                left: Some(&own.probes[(p + k) % own.probes.len()]),
                right: Some(&other.probes[0]),
            }
        });
        let iris_radius_mm = real.map_or(face.left.iris_radius_mm, |r| r[k].iris_radius_mm);
        if !iris_can_be_in_frame(camera, d, xy, iris_radius_mm)? {
            // No pixel of the enrolled iris reaches the sensor: not recognised, nothing to capture.
            let n = done.fetch_add(spec.trials, Ordering::Relaxed) + spec.trials;
            progress(Progress::new("volume", n, total));
            return Ok(Vec::new());
        }
        let key = (
            camera.magnification(d)?.to_bits(),
            sensor.pitch_um.to_bits(),
            sensor.width_px,
            sensor.height_px,
        );
        let shot = match drawn.iter().find(|(kk, _)| *kk == key) {
            Some((_, s)) => Arc::clone(s),
            None => {
                let image = 1 + ((p + k) as u32 % spec.sources);
                let scene_seed = trial_seed(seed, d, stream, 0);
                let turn = (spec.yaw_deg, spec.pitch_deg);
                let s = Arc::new(face_scene(
                    camera, d, face, given, image, xy, turn, scene_seed,
                )?);
                drawn.push((key, Arc::clone(&s)));
                s
            }
        };
        let (scene, truth) = (&shot.0, &shot.1);
        // The enrolled eye's true limbus in the frame's px (to judge the search by, never given to it).
        let limbus = truth
            .eyes
            .iter()
            .find(|e| e.truth.side == Side::Left)
            .map(|e| {
                crate::localisation::circle_in_frame(camera, d, scene.mm_per_px, &e.truth.limbus)
            })
            .transpose()?;
        let inside = limbus.is_some_and(|c| {
            c.x - c.r >= 0.0
                && c.y - c.r >= 0.0
                && c.x + c.r <= (sensor.width_px - 1) as f32
                && c.y + c.r <= (sensor.height_px - 1) as f32
        });
        let clean = field.blur(camera, scene, &rig.detector)?;
        // The optics' PSF at the enrolled eye's field point (the axis' where the camera file models no field
        // aberrations), for the decoded system's displacement: the same for every person at this position.
        let eye_psf = match (&axis_psfs[di][ci], &eye_psfs[ci]) {
            (Some(psf), _) | (None, Some(psf)) => Arc::clone(psf),
            (None, None) => {
                let psf = Arc::new(rig.engine().psf_checked(&camera.pupil_phase_at(d, xy)?)?);
                eye_psfs[ci] = Some(Arc::clone(&psf));
                psf
            }
        };
        let light = Exposure::of(camera, d);
        let estimating = |dec: &Decoder| match dec.mode() {
            DecodeMode::Bank3 => dec.with_estimator(Arc::new(LocatedIris::new(
                camera,
                locate.clone(),
                NOMINAL_IRIS_DIAMETER_MM,
            ))),
            DecodeMode::Oracle => dec.with_estimator(Arc::new(KnownDistance::oracle(d))),
            DecodeMode::None | DecodeMode::Single => dec.clone(),
        };
        let decoder = estimating(rig.decoder());
        // The others' enrolments: the population's other people, then the further impostors.
        let others: Vec<&Vec<IrisCode>> = enrolled
            .iter()
            .enumerate()
            .filter(|(j, _)| *j != k)
            .map(|(_, t)| t)
            .chain(&impostors)
            .collect();
        (0..spec.trials)
            .map(|t| {
                let raw = rig.as_read(rig.detector.expose(
                    &clean,
                    &light,
                    trial_seed(seed, d, stream, t),
                ));
                let again = field_engines[ci].as_ref().map(|_| raw.clone());
                let decoded = decoder.decode(raw)?;
                let wrong = match (decoder.mode(), decoded.filter) {
                    (DecodeMode::Bank3, FilterChoice::Filter(i)) => {
                        decoder.filter_index_for(d) != Some(i)
                    }
                    _ => false,
                };
                let found =
                    locate_eyes(&decoded.image, locate).map_err(ExperimentError::EyeImage)?;
                let filter = match decoded.filter {
                    FilterChoice::Raw => None,
                    FilterChoice::Filter(i) => decoder.filters().get(i),
                };
                let shift = decoded_shift_px(camera, &eye_psf, filter);
                let within = |t: &Circle| {
                    found.iter().any(|f| {
                        (f.limbus.x - t.x).hypot(f.limbus.y - t.y) < LOCATED_WITHIN_PX
                            && (f.limbus.r / t.r - 1.0).abs() < LOCATED_RADIUS_WITHIN
                    })
                };
                let moved = limbus.map(|t| Circle {
                    x: (t.x as f64 + shift.0) as f32,
                    y: (t.y as f64 + shift.1) as f32,
                    ..t
                });
                let found_offset = limbus.and_then(|t| {
                    found
                        .iter()
                        .map(|f| [(f.limbus.x - t.x) as f64, (f.limbus.y - t.y) as f64])
                        .min_by(|a, b| a[0].hypot(a[1]).total_cmp(&b[0].hypot(b[1])))
                });
                let codes: Vec<Option<IrisCode>> = match (&field_engines[ci], again) {
                    (Some(engine), Some(raw)) => {
                        // Each eye decoded again at its field point: the frame through that point's filters (once
                        // per point), the eye found again there (the nearest within a quarter of its radius), and
                        // encoded from it.
                        let mut redecoded: Vec<((i64, i64), GreyImage, Vec<FoundEye>)> = Vec::new();
                        let mut codes = Vec::with_capacity(found.len());
                        for f in &found {
                            let xy = match spec.field_decoding {
                                FieldDecoding::Oracle => {
                                    let m = camera.magnification(d)?;
                                    (xy.0 * m, xy.1 * m)
                                }
                                _ => image_point_mm(camera, f.limbus),
                            };
                            let q = field_lattice(xy);
                            if !redecoded.iter().any(|(k, ..)| *k == q) {
                                let dec = estimating(field_decoder(ci, engine, xy)?.as_ref());
                                let image = dec.decode(raw.clone())?.image;
                                let eyes = locate_eyes(&image, locate)
                                    .map_err(ExperimentError::EyeImage)?;
                                redecoded.push((q, image, eyes));
                            }
                            let (_, image, eyes) = redecoded
                                .iter()
                                .find(|(k, ..)| *k == q)
                                .expect("decoded above");
                            let gap = |g: &FoundEye| {
                                (g.limbus.x - f.limbus.x).hypot(g.limbus.y - f.limbus.y)
                            };
                            let again = eyes
                                .iter()
                                .filter(|g| gap(g) < 0.25 * f.limbus.r)
                                .min_by(|a, b| gap(a).total_cmp(&gap(b)))
                                .unwrap_or(f);
                            codes.push(pipeline.encode_found(image, again).ok().map(|e| e.code));
                        }
                        codes
                    }
                    _ => found
                        .iter()
                        .map(|f| {
                            pipeline
                                .encode_found(&decoded.image, f)
                                .ok()
                                .map(|e| e.code)
                        })
                        .collect(),
                };
                // Each score is the best of every eye found against every template of the enrolment.
                let best = |t: &[IrisCode]| {
                    codes
                        .iter()
                        .map(|c| rig.score_best(c, t))
                        .fold(0.0, f64::max)
                };
                let genuine = best(&enrolled[k]);
                let impostor_scores: Vec<f64> = others.iter().map(|t| best(t)).collect();
                let n = done.fetch_add(1, Ordering::Relaxed) + 1;
                progress(Progress::new("volume", n, total));
                Ok(Shot {
                    person: k,
                    genuine,
                    impostor: impostor_scores.iter().copied().fold(0.0, f64::max),
                    impostors: impostor_scores,
                    no_eye: found.is_empty(),
                    wrong,
                    inside,
                    located: moved.as_ref().is_some_and(within),
                    located_unshifted: limbus.as_ref().is_some_and(within),
                    shift: [shift.0, shift.1],
                    found_offset,
                })
            })
            .collect()
    };
    // Per distance and position (distance-major), per camera, every person's shots. Every (distance, position) is
    // one task, so that both cores stay busy on small grids; a person's scenes are dropped before the next's.
    let all_shots: Vec<Vec<Vec<Shot>>> = jobs
        .par_iter()
        .map(|&(di, p)| -> Result<Vec<Vec<Shot>>, ExperimentError> {
            let mut by_camera: Vec<Vec<Shot>> = (0..rigs.len()).map(|_| Vec::new()).collect();
            let mut eye_psfs: Vec<Option<Arc<Psf>>> = vec![None; rigs.len()];
            for k in 0..spec.people {
                let mut drawn = Vec::new();
                for (ci, shots) in by_camera.iter_mut().enumerate() {
                    shots.extend(shoot(di, p, ci, k, &mut drawn, &mut eye_psfs)?);
                }
            }
            Ok(by_camera)
        })
        .collect::<Result<_, _>>()?;
    let population = (spec.people > 1).then_some(spec.criteria);
    // Each cell's shots by person (person, genuine, impostor scores), for a population's bootstrap over people
    // (kept only for a population).
    let mut person_shots: Vec<Vec<Vec<PersonShot>>> =
        vec![Vec::with_capacity(grid.cells()); cameras.len()];
    let mut thresholds: Vec<Vec<Option<f64>>> = vec![Vec::new(); cameras.len()];
    for (di, &d) in grid.distances_mm.iter().enumerate() {
        let shots = &all_shots[di * positions.len()..(di + 1) * positions.len()];
        for (c, cells) in per_camera.iter_mut().enumerate() {
            // A population's threshold for the target FMR at this distance, from every impostor comparison of its
            // captures (one operating point for the camera at the distance, as the population sweep reads it).
            let threshold_at = population.and_then(|criteria| {
                let mut pool: Vec<f64> = shots
                    .iter()
                    .flat_map(|s| s[c].iter().flat_map(|x| x.impostors.iter().copied()))
                    .collect();
                (!pool.is_empty()).then(|| threshold_at_fmr(&mut pool, criteria.fmr))
            });
            if population.is_some() {
                thresholds[c].push(threshold_at);
            }
            for (p, &(x_mm, y_mm)) in positions.iter().enumerate() {
                let own = &shots[p][c];
                let distance_in = (d / MM_PER_IN * 1e6).round() / 1e6;
                if population.is_some() {
                    person_shots[c].push(
                        own.iter()
                            .map(|s| (s.person, s.genuine, s.impostors.clone()))
                            .collect(),
                    );
                }
                if own.is_empty() {
                    cells.push(VolumeCell {
                        x_mm,
                        y_mm,
                        distance_in,
                        captured: false,
                        iris_inside: false,
                        genuine: Vec::new(),
                        impostor_max: Vec::new(),
                        fnmr_at_fmr: None,
                        fnmr_ci95: None,
                        no_eye: 0,
                        located: 0,
                        located_unshifted: 0,
                        system_shift_px: Vec::new(),
                        found_offset_px: Vec::new(),
                        wrong_filter: 0,
                        genuine_mean: 0.0,
                        recognised: false,
                    });
                    continue;
                }
                let genuine: Vec<f64> = own.iter().map(|s| s.genuine).collect();
                let impostor_max: Vec<f64> = own.iter().map(|s| s.impostor).collect();
                let genuine_mean = genuine.iter().sum::<f64>() / genuine.len() as f64;
                let (fnmr_at_fmr, fnmr_ci95) = match threshold_at {
                    Some(t) => {
                        let misses = genuine.iter().filter(|&&g| g < t).count();
                        (
                            Some(misses as f64 / genuine.len() as f64),
                            Some(clopper_pearson(misses, genuine.len(), CONFIDENCE)),
                        )
                    }
                    None => (None, None),
                };
                let recognised = match population {
                    Some(criteria) => fnmr_at_fmr.is_some_and(|f| f <= criteria.max_fnmr),
                    None => {
                        genuine_mean >= threshold && impostor_max.iter().all(|&v| v < threshold)
                    }
                };
                cells.push(VolumeCell {
                    x_mm,
                    y_mm,
                    distance_in,
                    captured: true,
                    // Every person's whole enrolled iris in the frame (for one person, its captures').
                    iris_inside: own.len() == spec.people * spec.trials
                        && own.iter().all(|s| s.inside),
                    no_eye: own.iter().filter(|s| s.no_eye).count(),
                    located: own.iter().filter(|s| s.located).count(),
                    located_unshifted: own.iter().filter(|s| s.located_unshifted).count(),
                    system_shift_px: own.iter().map(|s| s.shift).collect(),
                    found_offset_px: own.iter().map(|s| s.found_offset).collect(),
                    wrong_filter: own.iter().filter(|s| s.wrong).count(),
                    genuine,
                    impostor_max,
                    fnmr_at_fmr,
                    fnmr_ci95,
                    genuine_mean,
                    recognised,
                });
            }
        }
    }
    let cell_in3 = grid.cell_in3();
    let results = rigs
        .iter()
        .zip(per_camera.into_iter().zip(person_shots))
        .zip(patch_grids.into_iter().zip(patch_errors))
        .zip(thresholds)
        .map(
            |((((rig, _), (cells, by_person)), (patch_grid, patch_error)), thresholds)| {
                let mut r = summarise(
                    rig.camera,
                    rig.decoder().mode(),
                    grid,
                    cells,
                    threshold,
                    cell_in3,
                    seed,
                );
                if let Some(criteria) = population {
                    r.volume_interval_in3 = population_interval(
                        grid,
                        &by_person,
                        spec.people,
                        criteria,
                        cell_in3,
                        seed,
                    );
                }
                VolumeResult {
                    patch_grid_per_distance: patch_grid,
                    patch_interpolation_error: patch_error,
                    threshold_at_fmr_per_distance: thresholds,
                    ..r
                }
            },
        )
        .collect();
    let eyes = match real {
        Some(real) => {
            let (p, i) = (spec.people, spec.impostors);
            let span = |a: usize, b: usize| format!("{}–{}", real[a].name, real[b - 1].name);
            format!(
                "real eyes set into synthetic faces: enrolled {}, the other eyes {}, impostors {}",
                span(0, p),
                span(p, 2 * p),
                span(2 * p, 2 * p + i)
            )
        }
        None => format!("synthetic faces, persons 1–{} of seed {seed}", spec.people),
    };
    Ok(VolumeReport {
        grid: grid.clone(),
        eyes,
        trials: spec.trials,
        impostors: spec.impostors,
        people: spec.people,
        criteria: population,
        yaw_deg: spec.yaw_deg,
        pitch_deg: spec.pitch_deg,
        field_decoding: spec.field_decoding,
        enrol_captures: spec.enrol_captures,
        threshold,
        cell_in3,
        cameras: results,
    })
}

/// One capture of a cell for the population's bootstrap: (person, genuine score, impostor scores).
type PersonShot = (usize, f64, Vec<f64>);

/// A population's volume interval: the bootstrap over people ([`BOOTSTRAP_REPLICATES`] resamples of `people`
/// with replacement; a person drawn m times weighs m). Each replicate recomputes every distance's threshold for
/// the target FMR from its people's impostor scores and every cell's FNMR from its people's genuine ones.
/// `by_person[cell]` holds each cell's captures, the cells in the grid's order (distance-major).
fn population_interval(
    grid: &VolumeGrid,
    by_person: &[Vec<PersonShot>],
    people: usize,
    criteria: Criteria,
    cell_in3: f64,
    seed: u64,
) -> Option<Interval> {
    let per_distance = grid.xs_mm.len() * grid.ys_mm.len();
    let mut replicates: Vec<f64> = (0..BOOTSTRAP_REPLICATES)
        .into_par_iter()
        .map(|r| {
            let mut weight = vec![0usize; people];
            for i in resample_indices(people, people, seed ^ 0x766f_6c75_6d65, r) {
                weight[i] += 1;
            }
            let mut recognised = 0usize;
            for cells in by_person.chunks(per_distance) {
                let mut pool: Vec<f64> = Vec::new();
                for (person, _, impostors) in cells.iter().flatten() {
                    for _ in 0..weight[*person] {
                        pool.extend_from_slice(impostors);
                    }
                }
                if pool.is_empty() {
                    continue;
                }
                let t = threshold_at_fmr(&mut pool, criteria.fmr);
                for cell in cells {
                    let (mut n, mut misses) = (0usize, 0usize);
                    for (person, genuine, _) in cell {
                        n += weight[*person];
                        if *genuine < t {
                            misses += weight[*person];
                        }
                    }
                    if n > 0 && misses as f64 <= criteria.max_fnmr * n as f64 {
                        recognised += 1;
                    }
                }
            }
            recognised as f64 * cell_in3
        })
        .collect();
    percentile_interval(&mut replicates, CONFIDENCE)
}

/// A camera's volume from its cells, with the bootstrap over each cell's captures.
fn summarise(
    camera: &Camera,
    decode: DecodeMode,
    grid: &VolumeGrid,
    cells: Vec<VolumeCell>,
    threshold: f64,
    cell_in3: f64,
    seed: u64,
) -> VolumeResult {
    let recognised = cells.iter().filter(|c| c.recognised).count();
    let on_edge = |v: f64, axis: &[f64]| {
        axis.len() > 1 && ((v - axis[0]).abs() < 1e-3 || (v - axis[axis.len() - 1]).abs() < 1e-3)
    };
    let touches_grid_edge = cells.iter().any(|c| {
        c.recognised
            && (on_edge(c.x_mm, &grid.xs_mm)
                || on_edge(c.y_mm, &grid.ys_mm)
                || on_edge(c.distance_in * MM_PER_IN, &grid.distances_mm))
    });
    let mut replicates: Vec<f64> = (0..BOOTSTRAP_REPLICATES)
        .map(|r| {
            cells
                .iter()
                .enumerate()
                .filter(|(i, c)| {
                    let n = c.genuine.len();
                    if n == 0 {
                        return false;
                    }
                    let idx = resample_indices(n, n, seed ^ (*i as u64) << 20, r);
                    let mean = idx.iter().map(|&k| c.genuine[k]).sum::<f64>() / n as f64;
                    mean >= threshold && idx.iter().all(|&k| c.impostor_max[k] < threshold)
                })
                .count() as f64
                * cell_in3
        })
        .collect();
    let per_distance = grid
        .distances_mm
        .iter()
        .map(|&d| {
            cells
                .iter()
                .filter(|c| c.recognised && (c.distance_in * MM_PER_IN - d).abs() < 1e-3)
                .count()
        })
        .collect();
    let volume_in3 = recognised as f64 * cell_in3;
    let inside = || cells.iter().filter(|c| c.iris_inside);
    let (frames_iris_inside, no_eye_iris_inside) = (
        inside().map(|c| c.genuine.len()).sum(),
        inside().map(|c| c.no_eye).sum(),
    );
    let wrong_filter = cells.iter().map(|c| c.wrong_filter).sum();
    let located_iris_inside = inside().map(|c| c.located).sum();
    let located_unshifted_iris_inside = inside().map(|c| c.located_unshifted).sum();
    VolumeResult {
        located_iris_inside,
        located_unshifted_iris_inside,
        threshold_at_fmr_per_distance: Vec::new(),
        patch_grid_per_distance: Vec::new(),
        patch_interpolation_error: 0.0,
        frames_iris_inside,
        no_eye_iris_inside,
        wrong_filter,
        optics: camera.name().to_string(),
        sensor: format!(
            "{} × {} px of {} µm",
            camera.sensor().width_px,
            camera.sensor().height_px,
            camera.sensor().pitch_um
        ),
        decode,
        field_volume_in3: cells.iter().filter(|c| c.iris_inside).count() as f64 * cell_in3,
        cells,
        volume_in3,
        volume_cm3: volume_in3 * 2.54f64.powi(3),
        volume_interval_in3: percentile_interval(&mut replicates, CONFIDENCE),
        touches_grid_edge,
        recognised_per_distance: per_distance,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid() -> VolumeGrid {
        VolumeGrid {
            xs_mm: vec![-10.0, 0.0, 10.0],
            ys_mm: vec![0.0],
            distances_mm: vec![21.5 * MM_PER_IN],
        }
    }

    #[test]
    fn bad_grids_and_unbounded_work_are_refused() {
        let spec = |g: VolumeGrid| VolumeSpec {
            grid: g,
            trials: 2,
            impostors: 3,
            sources: 2,
            people: 1,
            criteria: Criteria::default(),
            yaw_deg: 0.0,
            pitch_deg: 0.0,
            field_decoding: FieldDecoding::Axis,
            enrol_captures: 1,
        };
        assert!(spec(grid()).validate(4).is_ok());
        for (g, what) in [
            (
                VolumeGrid {
                    xs_mm: vec![],
                    ..grid()
                },
                "no value",
            ),
            (
                VolumeGrid {
                    xs_mm: vec![0.0, f64::NAN],
                    ..grid()
                },
                "not finite",
            ),
            (
                VolumeGrid {
                    ys_mm: vec![0.0, 5.0, 7.0],
                    ..grid()
                },
                "evenly",
            ),
            (
                VolumeGrid {
                    distances_mm: vec![50.0],
                    ..grid()
                },
                "100 mm",
            ),
            (
                VolumeGrid {
                    xs_mm: (0..1000).map(|i| i as f64).collect(),
                    ys_mm: (0..1000).map(|i| i as f64).collect(),
                    ..grid()
                },
                "more than",
            ),
        ] {
            let e = spec(g).validate(4).unwrap_err().to_string();
            assert!(e.contains(what), "{e}");
        }
        let e = VolumeSpec {
            impostors: 0,
            ..spec(grid())
        }
        .validate(1)
        .unwrap_err();
        assert!(e.to_string().contains("impostors"), "{e}");
        // People: none, past the most, or a population too large for the frames a run may capture; bad criteria.
        for (people, what) in [(0, "people"), (MAX_PEOPLE + 1, "people")] {
            let e = VolumeSpec {
                people,
                ..spec(grid())
            }
            .validate(1)
            .unwrap_err();
            assert!(e.to_string().contains(what), "{e}");
        }
        let wide = VolumeGrid {
            xs_mm: (0..200).map(|i| i as f64).collect(),
            ys_mm: (0..20).map(|i| i as f64).collect(),
            ..grid()
        };
        assert!(spec(wide.clone()).validate(4).is_ok());
        let e = VolumeSpec {
            people: 20,
            ..spec(wide)
        }
        .validate(4)
        .unwrap_err();
        assert!(e.to_string().contains("people"), "{e}");
        let e = VolumeSpec {
            people: 2,
            criteria: Criteria {
                fmr: f64::NAN,
                max_fnmr: 0.01,
            },
            ..spec(grid())
        }
        .validate(1)
        .unwrap_err();
        assert!(e.to_string().contains("fmr"), "{e}");
        // A head turned past the eyes' range, or not a number.
        for (yaw, pitch, what) in [
            (46.0, 0.0, "yaw-deg"),
            (f64::NAN, 0.0, "yaw-deg"),
            (0.0, -50.0, "pitch-deg"),
        ] {
            let e = VolumeSpec {
                yaw_deg: yaw,
                pitch_deg: pitch,
                ..spec(grid())
            }
            .validate(1)
            .unwrap_err();
            assert!(e.to_string().contains(what), "{e}");
        }
        assert!(VolumeSpec {
            yaw_deg: -45.0,
            pitch_deg: 30.0,
            ..spec(grid())
        }
        .validate(1)
        .is_ok());
    }

    #[test]
    fn a_populations_interval_resamples_its_people() {
        // One position at two distances, three people, two further impostor scores a capture. At the first distance
        // every genuine score clears every impostor: recognised in every resample. At the second, person 2 is not
        // found (genuine 0): FNMR 1/3 with all three, 0 in the resamples that leave person 2 out ((2/3)³ ≈ 30 %).
        let g = VolumeGrid {
            xs_mm: vec![0.0],
            ys_mm: vec![0.0],
            distances_mm: vec![500.0, 600.0],
        };
        let shot = |person: usize, genuine: f64| (person, genuine, vec![0.1, 0.12]);
        let by_person = vec![
            vec![shot(0, 0.5), shot(1, 0.45), shot(2, 0.4)],
            vec![shot(0, 0.5), shot(1, 0.45), shot(2, 0.0)],
        ];
        let iv = population_interval(&g, &by_person, 3, Criteria::default(), 1.0, 7).unwrap();
        assert_eq!((iv.lo, iv.hi), (1.0, 2.0), "{iv:?}");
        // Nobody fails: both cells in every resample.
        let all = vec![by_person[0].clone(), by_person[0].clone()];
        let iv = population_interval(&g, &all, 3, Criteria::default(), 1.0, 7).unwrap();
        assert_eq!((iv.lo, iv.hi), (2.0, 2.0), "{iv:?}");
    }

    #[test]
    fn an_iris_is_in_the_frame_while_any_of_it_reaches_the_sensor() {
        // traditional at 21.5 in: m = 0.1008 (docs/volume.md), the 1/3-in sensor 4.76 mm wide: a half-field of
        // 23.6 mm. An iris of 6 mm radius reaches the sensor while its centre is within 29.6 mm of the axis in x.
        let camera = Camera::preset("traditional").unwrap();
        let d = 21.5 * MM_PER_IN;
        let m = camera.magnification(d).unwrap();
        let edge_mm = 0.5 * 1024.0 * 4.65e-3 / m;
        assert!((edge_mm - 23.6).abs() < 0.1, "{edge_mm}");
        let seen = |x: f64, y: f64| iris_can_be_in_frame(&camera, d, (x, y), 6.0).unwrap();
        assert!(seen(0.0, 0.0) && seen(edge_mm + 5.9, 0.0) && seen(-edge_mm - 5.9, 0.0));
        assert!(!seen(edge_mm + 6.1, 0.0) && !seen(0.0, 0.5 * 768.0 * 4.65e-3 / m + 6.1));
        // Past a corner, by the distance to it.
        let (cx, cy) = (edge_mm, 0.5 * 768.0 * 4.65e-3 / m);
        assert!(seen(cx + 4.0, cy + 4.0) && !seen(cx + 4.3, cy + 4.3));
    }

    #[test]
    fn a_cell_stands_for_the_product_of_the_steps() {
        let g = VolumeGrid {
            xs_mm: vec![0.0, 25.4, 50.8],
            ys_mm: vec![0.0, 50.8],
            distances_mm: vec![500.0, 576.2],
        };
        assert!((g.cell_in3() - 1.0 * 2.0 * 3.0).abs() < 1e-9);
        assert_eq!(g.cells(), 12);
    }

    #[test]
    fn the_search_is_for_human_irises_over_the_grid_and_a_too_deep_grid_is_refused() {
        let pipeline = Pipeline::new(wfiris_iris::IrisConfig::default()).unwrap();
        let camera = Camera::preset("traditional").unwrap();
        let (d0, d1) = (18.0 * MM_PER_IN, 28.0 * MM_PER_IN);
        let cfg = locate_config_for(&camera, &[d0, d1], &pipeline).unwrap();
        // Radius px = D/2 · m / pitch: the smallest at the far end, the largest at the near end.
        let px = |d, mm: f64| 0.5 * mm * camera.magnification(d).unwrap() / 4.65e-3;
        assert!((cfg.iris_radius_px.0 as f64 - px(d1, 0.9 * 10.6)).abs() < 0.01);
        assert!((cfg.iris_radius_px.1 as f64 - px(d0, 1.1 * 12.8)).abs() < 0.01);
        // 6–100 in: 16.7 × the magnification's range, × 1.47 for the irises' sizes, past the search's 16:1.
        let e = locate_config_for(&camera, &[6.0 * MM_PER_IN, 100.0 * MM_PER_IN], &pipeline)
            .unwrap_err();
        assert!(e.to_string().contains("too deep"), "{e}");
    }

    #[test]
    fn too_few_real_eyes_for_the_people_and_impostors_are_refused_before_any_work() {
        let pipeline = Pipeline::new(wfiris_iris::IrisConfig::default()).unwrap();
        let camera = Camera::preset("traditional").unwrap();
        let cfg = synthetic_scene(3);
        let (image, truth) = wfiris_synth::render(&EyeIdentity::new(3, 1, Side::Left), 0, &cfg);
        let eye = RealFaceEye {
            name: "001".into(),
            references: vec![Scene {
                image: image.clone(),
                mm_per_px: 1.0 / cfg.px_per_mm,
                corneal_apex_px: None,
            }],
            probes: vec![wfiris_synth::periocular::GivenEye {
                image,
                px_per_mm: cfg.px_per_mm,
                pupil: truth.pupil,
                limbus: truth.limbus,
            }],
            iris_radius_mm: 5.9,
        };
        let spec = VolumeSpec {
            grid: grid(),
            trials: 1,
            impostors: 3,
            sources: 1,
            people: 2,
            criteria: Criteria::default(),
            yaw_deg: 0.0,
            pitch_deg: 0.0,
            field_decoding: FieldDecoding::Axis,
            enrol_captures: 1,
        };
        // Two people and three impostors need 2 × 2 + 3 = 7 eyes.
        let six = vec![eye; 6];
        let settings = Settings::paper_with(spec.grid.distances_mm.clone(), 1);
        let e = run_volume_with(&pipeline, &[camera], &settings, &spec, Some(&six), &|_| {})
            .unwrap_err();
        assert!(e.to_string().contains("need 7 real eyes"), "{e}");
        assert!(e.is_bad_input());
    }
}
