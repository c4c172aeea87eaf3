//! Nelder–Mead simplex search (Nelder & Mead, Comput. J. 7, 308, 1965; the standard coefficients 1, 2, ½, ½) with
//! restarts, deterministic per seed, stopping on a budget of evaluations or seconds or on convergence.
//!
//! Written here rather than taken from a crate: the design loop needs a shared evaluation and time budget across
//! restarts, a progress callback per evaluation and seeded restarts — about a hundred lines, tested below on
//! Rosenbrock's function.

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use serde::Serialize;

/// Why a search stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum StopReason {
    /// Every run's simplex spread fell below the tolerance.
    Converged,
    /// The evaluation budget was spent.
    Evaluations,
    /// The time budget was spent.
    Time,
}

impl std::fmt::Display for StopReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(match self {
            StopReason::Converged => "converged",
            StopReason::Evaluations => "evaluations",
            StopReason::Time => "time",
        })
    }
}

/// How the search ran.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    pub best: Vec<f64>,
    pub best_value: f64,
    /// The best point of each run, with its value.
    pub runs: Vec<(Vec<f64>, f64)>,
    pub evaluations: usize,
    pub stopped_by: StopReason,
}

/// The search's limits.
#[derive(Debug, Clone, PartialEq)]
pub struct Budget {
    pub restarts: usize,
    pub max_evaluations: usize,
    pub max_seconds: f64,
    pub tolerance: f64,
    pub seed: u64,
}

/// Minimises `f` from `x0` with initial simplex steps `steps`; `progress(evaluations, best)` after each evaluation.
pub fn minimize(
    f: &mut dyn FnMut(&[f64]) -> f64,
    x0: &[f64],
    steps: &[f64],
    budget: &Budget,
    progress: &mut dyn FnMut(usize, f64),
) -> Outcome {
    let start = std::time::Instant::now();
    let mut rng = Pcg64::seed_from_u64(budget.seed);
    let n = x0.len();
    let mut evals = 0usize;
    let mut best = (x0.to_vec(), f64::INFINITY);
    let mut runs = Vec::new();
    let mut stopped_by = StopReason::Converged;
    let out_of_budget = |evals: usize| {
        if evals >= budget.max_evaluations {
            Some(StopReason::Evaluations)
        } else if start.elapsed().as_secs_f64() >= budget.max_seconds {
            Some(StopReason::Time)
        } else {
            None
        }
    };
    for run in 0..budget.restarts.max(1) {
        // Run 0 starts where asked; later runs from the best so far, moved by half a step (normal) per axis.
        let origin: Vec<f64> = if run == 0 {
            x0.to_vec()
        } else {
            best.0
                .iter()
                .zip(steps)
                .map(|(x, s)| x + 0.5 * s * sample_normal(&mut rng))
                .collect()
        };
        let mut eval = |x: &[f64], evals: &mut usize, best: &mut (Vec<f64>, f64)| -> f64 {
            let v = f(x);
            let v = if v.is_finite() { v } else { f64::MAX };
            *evals += 1;
            if v < best.1 {
                *best = (x.to_vec(), v);
            }
            progress(*evals, best.1);
            v
        };
        let mut simplex: Vec<(Vec<f64>, f64)> = Vec::with_capacity(n + 1);
        let v = eval(&origin, &mut evals, &mut best);
        simplex.push((origin.clone(), v));
        for i in 0..n {
            let mut x = origin.clone();
            x[i] += steps[i];
            let v = eval(&x, &mut evals, &mut best);
            simplex.push((x, v));
        }
        loop {
            simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
            let spread = simplex[n].1 - simplex[0].1;
            if spread.abs() <= budget.tolerance * (simplex[0].1.abs() + budget.tolerance) {
                break;
            }
            if let Some(why) = out_of_budget(evals) {
                stopped_by = why;
                break;
            }
            let centroid: Vec<f64> = (0..n)
                .map(|j| simplex[..n].iter().map(|p| p.0[j]).sum::<f64>() / n as f64)
                .collect();
            let towards = |t: f64| -> Vec<f64> {
                centroid
                    .iter()
                    .zip(&simplex[n].0)
                    .map(|(c, w)| c + t * (w - c))
                    .collect()
            };
            let xr = towards(-1.0);
            let fr = eval(&xr, &mut evals, &mut best);
            if fr < simplex[0].1 {
                let xe = towards(-2.0);
                let fe = eval(&xe, &mut evals, &mut best);
                simplex[n] = if fe < fr { (xe, fe) } else { (xr, fr) };
            } else if fr < simplex[n - 1].1 {
                simplex[n] = (xr, fr);
            } else {
                let (xc, fc) = if fr < simplex[n].1 {
                    let x = towards(-0.5);
                    let v = eval(&x, &mut evals, &mut best);
                    (x, v)
                } else {
                    let x = towards(0.5);
                    let v = eval(&x, &mut evals, &mut best);
                    (x, v)
                };
                if fc < simplex[n].1.min(fr) {
                    simplex[n] = (xc, fc);
                } else {
                    // Shrink towards the best vertex.
                    let b = simplex[0].0.clone();
                    for p in simplex.iter_mut().skip(1) {
                        let x: Vec<f64> =
                            p.0.iter().zip(&b).map(|(x, b)| b + 0.5 * (x - b)).collect();
                        let v = eval(&x, &mut evals, &mut best);
                        *p = (x, v);
                    }
                }
            }
        }
        simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
        runs.push(simplex[0].clone());
        if stopped_by != StopReason::Converged {
            break;
        }
    }
    Outcome {
        best: best.0,
        best_value: best.1,
        runs,
        evaluations: evals,
        stopped_by,
    }
}

/// A standard normal draw (Box–Muller), so that the restarts need no further dependency.
pub(crate) fn sample_normal(rng: &mut impl Rng) -> f64 {
    let u1: f64 = rng.gen_range(f64::EPSILON..1.0);
    let u2: f64 = rng.gen_range(0.0..1.0);
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn budget(restarts: usize, max_evaluations: usize) -> Budget {
        Budget {
            restarts,
            max_evaluations,
            max_seconds: 60.0,
            tolerance: 1e-14,
            seed: 1,
        }
    }

    #[test]
    fn finds_rosenbrocks_minimum() {
        let mut rosen = |x: &[f64]| (1.0 - x[0]).powi(2) + 100.0 * (x[1] - x[0] * x[0]).powi(2);
        let out = minimize(
            &mut rosen,
            &[-1.2, 1.0],
            &[0.5, 0.5],
            &budget(3, 5000),
            &mut |_, _| {},
        );
        assert!(
            (out.best[0] - 1.0).abs() < 1e-4 && (out.best[1] - 1.0).abs() < 1e-4,
            "{out:?}"
        );
        assert_eq!(out.runs.len(), 3);
    }

    #[test]
    fn stops_on_its_budget_and_is_deterministic() {
        let mut calls = 0;
        let mut sphere = |x: &[f64]| {
            calls += 1;
            x.iter().map(|v| v * v).sum::<f64>()
        };
        let out = minimize(
            &mut sphere,
            &[3.0, -2.0, 1.0],
            &[1.0; 3],
            &budget(50, 200),
            &mut |_, _| {},
        );
        assert_eq!(out.stopped_by, StopReason::Evaluations);
        assert!(out.evaluations <= 210);
        assert_eq!(calls, out.evaluations);
        let mut sphere2 = |x: &[f64]| x.iter().map(|v| v * v).sum::<f64>();
        let again = minimize(
            &mut sphere2,
            &[3.0, -2.0, 1.0],
            &[1.0; 3],
            &budget(50, 200),
            &mut |_, _| {},
        );
        assert_eq!(out.best, again.best);
    }

    #[test]
    fn non_finite_values_are_treated_as_worst() {
        let mut f = |x: &[f64]| {
            if x[0] < 0.0 {
                f64::NAN
            } else {
                (x[0] - 2.0).powi(2)
            }
        };
        let out = minimize(&mut f, &[0.5], &[1.0], &budget(1, 500), &mut |_, _| {});
        assert!((out.best[0] - 2.0).abs() < 1e-5, "{out:?}");
    }
}
