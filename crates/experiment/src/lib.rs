//! The imaging-volume experiment (paper Figs. 12, 13, 21): an eye is enrolled from a best-focus capture through
//! `traditional`; at each object distance, `trials` captures of the enrolled eye and of an impostor eye (new noise
//! each, cycling through the source images of each eye) are decoded, segmented afresh, encoded and scored against
//! the enrolment.
//!
//! [`EyeSource`]s are the eyes imaged — synthetic ([`synthetic_pair`], [`Population::synthetic`]) or real, read
//! from a folder with their scale from the segmented iris ([`real_pair`], [`Population::from_folder`]). A [`Rig`]
//! is one camera with its capture engine and [`wfiris_decode::Decoder`], built from [`Settings`] (the paper's
//! protocol: [`Settings::paper`]); [`Rig::at`] sets it at a distance, where [`AtDistance::probe_codes`] captures,
//! decodes and encodes. [`run_camera`] sweeps one pair of eyes into a [`CameraResult`] — score against distance and
//! the depth of field ([`depth_of_field`]); [`run_population`] sweeps a population into FNMR at a fixed FMR
//! against distance ([`PopulationResult`]). [`texture`] measures an iris texture's power spectrum, the decoding
//! filters' signal model and the synthetic eyes' calibration against real ones.
//!
//! ```
//! use wfiris_experiment::{enroll, run_camera, synthetic_pair, EyeSource, Settings};
//! use wfiris_iris::{IrisConfig, Pipeline};
//! use wfiris_optics::{units::MM_PER_IN, Camera};
//!
//! let pipeline = Pipeline::new(IrisConfig::default()).unwrap();
//! let (left, right, enrol) = synthetic_pair(1, 2005);
//! // The paper's protocol, at best focus and 8 in beyond it, two captures each.
//! let settings = Settings::paper_with(vec![21.5 * MM_PER_IN, 29.5 * MM_PER_IN], 2);
//! let enrolled = enroll(&pipeline, &EyeSource { scenes: vec![enrol], ..left.clone() }, &settings).unwrap();
//! let camera = Camera::preset("traditional").unwrap();
//! let r = run_camera(&pipeline, &camera, &enrolled, (&left, &right), &settings, &|| {}).unwrap();
//! assert!(r.rows[0].enrolled_mean > 0.6 && r.rows[0].impostor_max < 0.3); // in focus: recognised
//! assert!(r.rows[1].enrolled_mean < 0.3); // 8 in out of focus: not
//! assert_eq!(r.dof_range_in, Some((21.5, 21.5)));
//! ```

pub mod captures;
pub mod error;
pub mod eyes;
pub mod intervals;
pub mod localisation;
pub mod metrics;
pub mod population;
pub mod progress;
pub mod quality;
pub mod rig;
pub mod settings;
pub mod sweep;
pub mod texture;
pub mod volume;

pub use captures::{capture_series, CaptureRecord, Role};
pub use error::ExperimentError;
pub use eyes::{
    check_iris_diameter_mm, check_sources, eye_of_image, image_eye, load_eye,
    modelled_iris_diameter_mm, real_eye, real_pair, synthetic_eye, synthetic_pair, synthetic_scene,
    EyeSource, Population, NOMINAL_IRIS_DIAMETER_MM,
};
pub use intervals::{clopper_pearson, Interval};
pub use metrics::contiguous_range;
pub use population::{
    enroll_population, population_scores, run_population, run_population_cameras,
    summarise_population, Criteria, DistanceScores, EyeScores, PopulationReport, PopulationResult,
    PopulationRow, PopulationSpec,
};
pub use progress::Progress;
pub use quality::QualityRow;
pub use rig::{
    check_enrol_captures, enroll, enroll_captures, enrolment_capture, enrolment_seed, trial_seed,
    AtDistance, Capture, Rig, RigParts, MAX_ENROL_CAPTURES,
};
pub use settings::Settings;
pub use sweep::{
    depth_of_field, run_camera, run_cameras, run_synthetic, CameraResult, Row, SweepReport,
};
pub use volume::{
    run_volume, run_volume_with, VolumeCell, VolumeGrid, VolumeReport, VolumeResult, VolumeSpec,
};
