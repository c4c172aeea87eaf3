//! Joint design of a Wavefront Coded phase mask and its decoding filters for the iris recognition task (paper
//! Sec. 5): a parameterised mask family ([`config::MaskFamily`]), a merit function evaluated from the OTF through
//! focus, the decoding filters and the fabrication limits ([`merit::Problem`]), a derivative-free optimiser
//! ([`optimize::minimize`]), a check of each optimiser run on the task itself — the simulated iris score against
//! distance — and Monte Carlo tolerancing ([`tolerance`]).

pub mod config;
pub mod merit;
pub mod optimize;
pub mod otf;
pub mod quadrature;
pub mod tolerance;

use serde::Serialize;
use wfiris_experiment::{
    enroll, run_camera, synthetic_pair, CameraResult, ExperimentError, EyeSource, Settings,
};
use wfiris_iris::{IrisCode, IrisConfig, Pipeline};
use wfiris_optics::range::parse_distances_mm;
use wfiris_optics::spec::{CameraSpec, MaskKind};
use wfiris_optics::units::LengthUnit;
use wfiris_optics::{Camera, OpticsError};

pub use config::DesignConfig;
pub use merit::{Evaluation, Problem, Terms};

#[derive(Debug, thiserror::Error)]
pub enum DesignError {
    #[error("{origin}: {reason}")]
    Config { origin: String, reason: String },
    #[error("{field}: {reason}")]
    Invalid { field: String, reason: String },
    #[error(transparent)]
    Optics(#[from] OpticsError),
    /// The task check or the tolerance analysis could not simulate.
    #[error("simulation: {0}")]
    Simulation(#[from] ExperimentError),
    #[error("recognition: {0}")]
    Recognition(#[from] wfiris_iris::IrisError),
}

/// Where a design run is, for a progress bar.
#[derive(Debug, Clone, Copy)]
pub struct Progress<'a> {
    pub stage: &'a str,
    pub done: usize,
    pub total: usize,
    /// The best merit so far (optimisation), or NaN.
    pub best_merit: f64,
}

/// One optimiser run's result and, if the task check ran, its simulated curve.
#[derive(Debug, Clone, Serialize)]
pub struct Candidate {
    pub params_waves: Vec<f64>,
    pub evaluation: Evaluation,
    pub task: Option<TaskSummary>,
}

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

/// What a design run produced.
#[derive(Debug, Clone, Serialize)]
pub struct Outcome {
    pub name: String,
    pub family: MaskKind,
    pub terms: Vec<usize>,
    pub params_waves: Vec<f64>,
    pub start: Evaluation,
    pub evaluation: Evaluation,
    pub evaluations: usize,
    pub stopped_by: optimize::StopReason,
    pub seconds: f64,
    pub candidates: Vec<Candidate>,
    #[serde(skip)]
    pub spec: CameraSpec,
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

/// The paper's protocol at `distances_mm`, `trials` captures, with the design's seed.
fn settings(distances_mm: Vec<f64>, trials: usize, seed: u64) -> Settings {
    Settings {
        seed,
        ..Settings::paper_with(distances_mm, trials)
    }
}

/// Runs the design: optimisation, then (if enabled) the task check of every run's result.
pub fn design(
    cfg: &DesignConfig,
    progress: &(dyn Fn(Progress) + Sync),
) -> Result<Outcome, DesignError> {
    let t0 = std::time::Instant::now();
    let problem = Problem::new(cfg)?;
    let o = &cfg.optimizer;
    let budget = optimize::Budget {
        restarts: o.restarts,
        max_evaluations: o.max_evaluations,
        max_seconds: o.max_seconds,
        tolerance: o.tolerance,
        seed: o.seed,
    };
    let start = problem.evaluate(&cfg.mask.start_waves);
    let mut f = |x: &[f64]| problem.evaluate(x).merit;
    let mut report = |done: usize, best: f64| {
        progress(Progress {
            stage: "optimising",
            done,
            total: o.max_evaluations,
            best_merit: best,
        })
    };
    let found = optimize::minimize(
        &mut f,
        &cfg.mask.start_waves,
        &cfg.mask.step_waves,
        &budget,
        &mut report,
    );
    let mut candidates: Vec<Candidate> = found
        .runs
        .iter()
        .map(|(x, _)| Candidate {
            params_waves: x.clone(),
            evaluation: problem.evaluate(x),
            task: None,
        })
        .collect();
    // The best merit first; the task check may then prefer another run's result.
    candidates.sort_by(|a, b| a.evaluation.merit.total_cmp(&b.evaluation.merit));
    candidates.dedup_by(|a, b| a.params_waves == b.params_waves);
    let mut chosen = 0;
    if cfg.task.enabled {
        let task = Task::new(o.seed)?;
        let distances =
            parse_distances_mm("task.distances", &cfg.task.distances, LengthUnit::Inch)?;
        let total = candidates.len();
        for (i, c) in candidates.iter_mut().enumerate() {
            progress(Progress {
                stage: "simulating runs",
                done: i,
                total,
                best_merit: f64::NAN,
            });
            let spec = problem.camera_spec(&c.params_waves, &cfg.name, "");
            let camera = Camera::from_spec(&spec)?;
            c.task = Some(TaskSummary::of(&task.run(
                &camera,
                &distances,
                cfg.task.trials,
            )?));
        }
        let key = |c: &Candidate| {
            let t = c.task.as_ref().expect("checked above");
            (t.dof_in, t.min_enrolled)
        };
        let ratio_ok = |c: &Candidate| {
            c.task
                .as_ref()
                .is_some_and(|t| t.best_focus_ratio >= cfg.task.min_ratio)
        };
        let any_ok = candidates.iter().any(ratio_ok);
        chosen = (0..candidates.len())
            .filter(|&i| !any_ok || ratio_ok(&candidates[i]))
            .max_by(|&a, &b| {
                let (ka, kb) = (key(&candidates[a]), key(&candidates[b]));
                ka.0.total_cmp(&kb.0)
                    .then(ka.1.total_cmp(&kb.1))
                    .then(b.cmp(&a))
            })
            .unwrap_or(0);
    }
    let best = candidates[chosen].clone();
    let e = &best.evaluation;
    let description = format!(
        "{} mask designed by wfiris for iris recognition over {} (merit {:.4}: min MTF {:.3} over {}–{} lp/mm, \
         sag {:.1} µm PV in {})",
        cfg.mask.kind,
        cfg.range.distances,
        e.merit,
        e.terms.min_mtf,
        cfg.merit.band_lpmm[0],
        cfg.merit.band_lpmm[1],
        e.terms.pv_sag_um,
        cfg.mask.material
    );
    let spec = problem.camera_spec(&best.params_waves, &cfg.name, &description);
    Ok(Outcome {
        name: cfg.name.clone(),
        family: cfg.mask.kind,
        terms: cfg.mask.terms.clone(),
        params_waves: best.params_waves.clone(),
        start,
        evaluation: best.evaluation,
        evaluations: found.evaluations,
        stopped_by: found.stopped_by,
        seconds: t0.elapsed().as_secs_f64(),
        candidates,
        spec,
    })
}
