//! The experiment's settings and the paper's protocol.

use wfiris_capture::Detector;
use wfiris_decode::{DecodeMode, FilterDesign};
use wfiris_optics::units::MM_PER_IN;

/// The paper's object distances (Sec. 5.D): 18 to 28 in, every 0.5 in, inches.
pub const PAPER_DISTANCES_IN: (f64, f64, f64) = (18.0, 28.0, 0.5);
/// Captures per eye and distance in the paper's rig: ten.
pub const PAPER_TRIALS: usize = 10;
/// The seed of the built-in runs (the paper's year).
pub const PAPER_SEED: u64 = 2005;

/// Experiment settings: where, how often, how decoded, with what detector.
#[derive(Debug, Clone)]
pub struct Settings {
    pub distances_mm: Vec<f64>,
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
        let (start, stop, step) = PAPER_DISTANCES_IN;
        let n = ((stop - start) / step).round() as usize;
        Self {
            distances_mm: (0..=n)
                .map(|i| (start + step * i as f64) * MM_PER_IN)
                .collect(),
            trials: PAPER_TRIALS,
            decode: DecodeMode::Bank3,
            detector: Detector::default(),
            filter: FilterDesign::default(),
            seed: PAPER_SEED,
        }
    }

    /// The paper's protocol at other distances and with another number of captures.
    pub fn paper_with(distances_mm: Vec<f64>, trials: usize) -> Self {
        Self {
            distances_mm,
            trials,
            ..Self::paper()
        }
    }
}
