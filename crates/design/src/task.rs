//! The task check: the simulated iris score of a camera on the synthetic default eyes, as `wfiris simulate` runs it.

use serde::Serialize;
use wfiris_experiment::{enroll, run_camera, synthetic_pair, CameraResult, EyeSource, Settings};
use wfiris_iris::{IrisCode, IrisConfig, Pipeline};
use wfiris_optics::Camera;

use crate::error::DesignError;

/// The simulated iris score of a camera on the synthetic default eyes.
#[derive(Debug, Clone, Serialize)]
pub struct TaskSummary {
    pub dof_in: f64,
    pub dof_range_in: Option<(f64, f64)>,
    pub best_focus_ratio: f64,
    pub min_enrolled: f64,
    pub max_impostor: f64,
}

impl TaskSummary {
    pub fn of(r: &CameraResult) -> Self {
        Self {
            dof_in: r.dof_in,
            dof_range_in: r.dof_range_in,
            best_focus_ratio: r.best_focus_ratio,
            min_enrolled: r
                .rows
                .iter()
                .map(|x| x.enrolled_mean)
                .fold(f64::INFINITY, f64::min),
            max_impostor: r
                .rows
                .iter()
                .map(|x| x.impostor_max)
                .fold(f64::NEG_INFINITY, f64::max),
        }
    }
}

/// The synthetic default experiment — the enrolled eye, the impostor, the enrolment — set up once.
pub struct Task {
    pipeline: Pipeline,
    eyes: (EyeSource, EyeSource),
    enrolled: IrisCode,
    seed: u64,
}

impl Task {
    pub fn new(seed: u64) -> Result<Self, DesignError> {
        let pipeline = Pipeline::new(IrisConfig::default())?;
        let (left, right, enrol) = synthetic_pair(3, seed);
        let settings = settings(vec![0.0], 1, seed);
        let source = EyeSource {
            scenes: vec![enrol],
            ..left.clone()
        };
        let enrolled = enroll(&pipeline, &source, &settings)?;
        Ok(Self {
            pipeline,
            eyes: (left, right),
            enrolled,
            seed,
        })
    }

    /// The score-against-distance experiment of `camera` (bank3 when it has a mask), as `wfiris simulate` runs it.
    pub fn run(
        &self,
        camera: &Camera,
        distances_mm: &[f64],
        trials: usize,
    ) -> Result<CameraResult, DesignError> {
        Ok(run_camera(
            &self.pipeline,
            camera,
            &self.enrolled,
            (&self.eyes.0, &self.eyes.1),
            &settings(distances_mm.to_vec(), trials, self.seed),
            &|| {},
        )?)
    }
}

/// The paper's protocol at `distances_mm`, `trials` captures, with the design's seed; the filters designed over the
/// same distances, the range the design is for.
fn settings(distances_mm: Vec<f64>, trials: usize, seed: u64) -> Settings {
    Settings {
        seed,
        design_distances_mm: distances_mm.clone(),
        ..Settings::paper_with(distances_mm, trials)
    }
}
