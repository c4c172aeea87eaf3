//! A design run: optimisation from the design file's start, then the task check of every run's result.

use serde::Serialize;
use wfiris_optics::range::parse_distances_mm;
use wfiris_optics::spec::{CameraSpec, MaskKind};
use wfiris_optics::units::LengthUnit;
use wfiris_optics::Camera;

use crate::config::DesignConfig;
use crate::error::DesignError;
use crate::merit::{Evaluation, Problem};
use crate::optimize;
use crate::progress::Progress;
use crate::task::{Task, TaskSummary};

/// One optimiser run's result and, if the task check ran, its simulated curve.
#[derive(Debug, Clone, Serialize)]
pub struct Candidate {
    pub params_waves: Vec<f64>,
    pub evaluation: Evaluation,
    pub task: Option<TaskSummary>,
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
