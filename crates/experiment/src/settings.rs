//! The experiment's settings and the paper's protocol.

use wfiris_capture::Detector;
use wfiris_decode::{DecodeMode, FilterDesign};
use wfiris_optics::units::MM_PER_IN;

use crate::error::ExperimentError;

/// The paper's object distances (Sec. 5.D): 18 to 28 in, every 0.5 in, inches.
pub const PAPER_DISTANCES_IN: (f64, f64, f64) = (18.0, 28.0, 0.5);
/// Captures per eye and distance in the paper's rig: ten.
pub const PAPER_TRIALS: usize = 10;
/// The seed of the built-in runs (the paper's year).
pub const PAPER_SEED: u64 = 2005;

/// Most captures per eye and distance.
pub const MAX_TRIALS: usize = 1000;
/// Most captures one run makes (cameras × distances × eyes × trials): ≈ 20 ms each, a day's work on two cores.
pub const MAX_CAPTURES: f64 = 5e6;
/// Most comparisons one population run scores (captures × enrolled eyes).
pub const MAX_COMPARISONS: f64 = 1e10;

/// The paper's distances, 18–28 in every 0.5 in, mm.
fn paper_distances_mm() -> Vec<f64> {
    let (start, stop, step) = PAPER_DISTANCES_IN;
    let n = ((stop - start) / step).round() as usize;
    (0..=n)
        .map(|i| (start + step * i as f64) * MM_PER_IN)
        .collect()
}

/// Experiment settings: where, how often, how decoded, with what detector.
#[derive(Debug, Clone)]
pub struct Settings {
    /// The object distances captured and scored.
    pub distances_mm: Vec<f64>,
    /// The object distances the decoding filters (`single`, `bank3` and its distance scout) and the corneal-reflection
    /// model are designed over: the camera's design range, not the sweep's, so that sweeping further does not change
    /// the filters a camera decodes with (as `wfiris decode --design-distances-in`). `oracle` designs one filter per
    /// swept distance instead. Default: the paper's 18–28 in every 0.5 in (Sec. 5.D, the range its bank serves).
    pub design_distances_mm: Vec<f64>,
    pub trials: usize,
    pub decode: DecodeMode,
    pub detector: Detector,
    pub filter: FilterDesign,
    pub seed: u64,
}

impl Settings {
    /// The paper's protocol: every 0.5 in over 18–28 in, ten captures per eye and distance, the three-filter bank
    /// for masked cameras, the default detector and filter design, seed 2005.
    pub fn paper() -> Self {
        Self {
            distances_mm: paper_distances_mm(),
            design_distances_mm: paper_distances_mm(),
            trials: PAPER_TRIALS,
            decode: DecodeMode::Bank3,
            detector: Detector::default(),
            filter: FilterDesign::default(),
            seed: PAPER_SEED,
        }
    }

    /// Checks the settings for a run of `cameras` cameras over `eyes` eyes, each scored against `enrolled`
    /// enrolments: trials in 1..=[`MAX_TRIALS`], at least one distance, and the work within [`MAX_CAPTURES`] and
    /// [`MAX_COMPARISONS`].
    pub fn validate(
        &self,
        cameras: usize,
        eyes: usize,
        enrolled: usize,
    ) -> Result<(), ExperimentError> {
        let invalid = |field, reason| Err(ExperimentError::Invalid { field, reason });
        if !(1..=MAX_TRIALS).contains(&self.trials) {
            return invalid(
                "trials",
                format!("must be in 1..={MAX_TRIALS}, got {}", self.trials),
            );
        }
        if self.distances_mm.is_empty() {
            return invalid("distances", "no distances".into());
        }
        let captures =
            cameras as f64 * self.distances_mm.len() as f64 * eyes as f64 * self.trials as f64;
        if captures > MAX_CAPTURES {
            return invalid(
                "trials",
                format!(
                    "{captures:.3e} captures (cameras × distances × eyes × trials), more than {MAX_CAPTURES:e}"
                ),
            );
        }
        if captures * enrolled as f64 > MAX_COMPARISONS {
            return invalid(
                "population",
                format!(
                    "{:.3e} comparisons (captures × enrolled eyes), more than {MAX_COMPARISONS:e}",
                    captures * enrolled as f64
                ),
            );
        }
        Ok(())
    }

    /// The distances the decoder's filters are designed over for this decode mode: the swept ones for `oracle` (a
    /// filter per true distance), the design range otherwise.
    pub fn filter_distances_mm(&self) -> &[f64] {
        match self.decode {
            DecodeMode::Oracle => &self.distances_mm,
            _ => &self.design_distances_mm,
        }
    }

    /// The paper's protocol at other distances and with another number of captures (the filters still designed over
    /// the paper's 18–28 in).
    pub fn paper_with(distances_mm: Vec<f64>, trials: usize) -> Self {
        Self {
            distances_mm,
            trials,
            ..Self::paper()
        }
    }
}
