//! The design file (`design.toml`): the lens, the mask family and its starting point, the distance range, the merit
//! function's weights and limits, the optimiser's budget, the task check and the tolerance analysis. Every field has
//! a default; [`DEFAULT_CONFIG`] is the shipped file, which the defaults reproduce.

use serde::{Deserialize, Serialize};
use wfiris_optics::spec::MaskKind;

use crate::error::DesignError;

/// Most field points a design samples (each multiplies the merit's cost for a lens with field aberrations).
pub const MAX_FIELD_POINTS: usize = 16;

/// The shipped default design file, with comments.
pub const DEFAULT_CONFIG: &str = include_str!("../default-design.toml");

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DesignConfig {
    /// The lens the mask is designed for: a preset name or a camera file (a mask it has is replaced).
    pub base: String,
    /// A sensor preset to put the base on (`icx204`, the paper's 1/3-in; `icx285`, 2/3-in), as `wfiris volume
    /// --sensor` does; the base's own sensor when absent.
    pub sensor: Option<String>,
    /// Name of the designed camera (and of its file's `name`).
    pub name: String,
    pub mask: MaskFamily,
    pub range: RangeConfig,
    pub merit: MeritConfig,
    pub optimizer: OptimizerConfig,
    pub task: TaskConfig,
    pub tolerance: ToleranceConfig,
}

/// The parameterised mask.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MaskFamily {
    /// `separable-polynomial` (f(x) + f(y), the paper's family) or `zernike` (non-separable, for comparison).
    pub kind: MaskKind,
    /// The free terms: polynomial orders k of x^k, or Noll indices j of Z_j.
    pub terms: Vec<usize>,
    /// Starting coefficients, waves at the lens wavelength, one per term.
    pub start_waves: Vec<f64>,
    /// Initial simplex steps, waves, one per term.
    pub step_waves: Vec<f64>,
    /// The mask's material (sets the sag of a given phase).
    pub material: String,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RangeConfig {
    /// Object distances the merit is evaluated at (inches unless a unit follows).
    pub distances: String,
    /// Field points the merit is evaluated at, as fractions of the sensor's half-width and half-height ([x, y],
    /// +y down): at each distance the object point imaged there, besides the axis, which is always evaluated. They
    /// matter only for a base lens whose file models field aberrations (`[lens.field]`); for any other the PSF is
    /// the axis' everywhere and only the axis is used.
    pub field: Vec<[f64; 2]>,
}

/// The smallest pupil radius of the synthetic eyes, mm: pupil/iris 0.30 (`wfiris_synth`) of the mean human iris
/// radius 5.855 mm (domain notes); CASIA-IrisV1's segmented pupils have pupil/iris ≥ 0.32 in 99 % of its images.
pub const REFLECTION_PUPIL_RADIUS_MM: f64 = 1.75;

/// Weights and limits of the merit function (lower is better).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MeritConfig {
    /// The iris code's frequency band at the sensor, lp/mm: the MTF's minimum over it and the range is the main
    /// term.
    #[serde(deserialize_with = "wfiris_config::exact::array2")]
    pub band_lpmm: [f64; 2],
    /// Temperature of the soft minimum over the band and the range (0: the hard minimum).
    pub softmin_temperature: f64,
    /// Post-decoding OTF phase bound (the paper's ±π/3) and the frequency it applies up to, lp/mm.
    pub phase_limit_rad: f64,
    pub phase_max_lpmm: f64,
    /// Judge the phase after removing its best linear fit at each distance: a linear phase only shifts the image.
    pub phase_remove_shift: bool,
    pub weight_phase: f64,
    /// Largest geometric RMS spot radius over the range, µm (the specular reflection grows with it).
    pub max_rms_spot_um: f64,
    pub weight_spot: f64,
    /// The corneal reflection must clip the sensor only inside a pupil of this radius, mm at the eye (paper Sec. 5.B:
    /// the PSF is bounded so that the reflection does not spill into the iris texture; [`crate::spill`]).
    pub reflection_pupil_radius_mm: f64,
    /// Weight per mm² (at the eye) of the clipped reflection outside that pupil, the largest over
    /// `reflection_points` distances spread evenly over the range (ends included; 0 points: the term is off).
    pub weight_reflection: f64,
    pub reflection_points: usize,
    /// Weight of ln(noise gain) of the decoding filters.
    pub weight_noise: f64,
    /// Weight of the decoded MTF's overshoot above 1.05 (ringing).
    pub weight_overshoot: f64,
    /// Fabrication: sag peak-to-valley and surface slope limits, and the weight of exceeding them.
    pub max_pv_sag_um: f64,
    pub max_slope_mrad: f64,
    pub weight_fabrication: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OptimizerConfig {
    /// Nelder–Mead runs: the first from `start_waves`, the others from the best point so far, perturbed.
    pub restarts: usize,
    /// Merit evaluations over all runs.
    pub max_evaluations: usize,
    /// Wall-clock budget of the optimisation, s.
    pub max_seconds: f64,
    /// A run stops when its simplex's merit spread falls below this.
    pub tolerance: f64,
    pub seed: u64,
}

/// The task check: each run's result is simulated (synthetic default eyes, `bank3`) and, among those whose
/// best-focus ratio reaches `min_ratio` (all, if none does), the design with the longest depth of field — then the
/// highest minimum enrolled score — is kept.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TaskConfig {
    pub enabled: bool,
    pub trials: usize,
    pub distances: String,
    pub min_ratio: f64,
}

/// Monte Carlo tolerancing of the final design through the same experiment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ToleranceConfig {
    pub samples: usize,
    /// Sag scale error, uniform in ±this fraction.
    pub sag_scale: f64,
    /// Decentre of the mask, µm: normal, this standard deviation per axis.
    pub decenter_um: f64,
    /// Focus error, inches of the focus distance: uniform in ±this.
    pub focus_in: f64,
    pub trials: usize,
    pub distances: String,
}

impl Default for DesignConfig {
    fn default() -> Self {
        Self {
            base: "traditional".into(),
            sensor: None,
            name: "wfc-designed".into(),
            mask: MaskFamily::default(),
            range: RangeConfig::default(),
            merit: MeritConfig::default(),
            optimizer: OptimizerConfig::default(),
            task: TaskConfig::default(),
            tolerance: ToleranceConfig::default(),
        }
    }
}

impl Default for MaskFamily {
    fn default() -> Self {
        Self {
            kind: MaskKind::SeparablePolynomial,
            terms: vec![2, 3, 4, 5, 7],
            start_waves: vec![0.0, 10.0, 0.0, 0.0, 0.0],
            step_waves: vec![2.0, 3.0, 2.0, 2.0, 2.0],
            material: "PMMA".into(),
        }
    }
}

impl Default for RangeConfig {
    fn default() -> Self {
        Self {
            distances: "17:30:1".into(),
            field: vec![[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]],
        }
    }
}

impl Default for MeritConfig {
    fn default() -> Self {
        Self {
            band_lpmm: [4.0, 25.0],
            softmin_temperature: 0.01,
            phase_limit_rad: std::f64::consts::FRAC_PI_3,
            phase_max_lpmm: 53.75,
            phase_remove_shift: true,
            weight_phase: 1.0,
            max_rms_spot_um: 175.0,
            weight_spot: 1.0,
            reflection_pupil_radius_mm: REFLECTION_PUPIL_RADIUS_MM,
            weight_reflection: 0.2,
            reflection_points: 3,
            weight_noise: 0.02,
            weight_overshoot: 1.0,
            max_pv_sag_um: 40.0,
            max_slope_mrad: 50.0,
            weight_fabrication: 10.0,
        }
    }
}

impl Default for OptimizerConfig {
    fn default() -> Self {
        Self {
            restarts: 6,
            max_evaluations: 6000,
            max_seconds: 300.0,
            tolerance: 1e-7,
            seed: 2005,
        }
    }
}

impl Default for TaskConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            trials: 3,
            distances: "17:30:1".into(),
            min_ratio: 5.0,
        }
    }
}

impl Default for ToleranceConfig {
    fn default() -> Self {
        Self {
            samples: 12,
            sag_scale: 0.05,
            decenter_um: 50.0,
            focus_in: 0.25,
            trials: 3,
            distances: "17:30:0.5".into(),
        }
    }
}

impl DesignConfig {
    /// Parses a design file; `origin` prefixes error messages.
    pub fn from_toml(text: &str, origin: &str) -> Result<Self, DesignError> {
        let cfg: Self =
            wfiris_config::from_toml(text, origin).map_err(|e| DesignError::Config {
                origin: e.origin,
                reason: e.reason,
            })?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// Checks what parsing cannot: lengths agree, numbers are finite and in range.
    pub fn validate(&self) -> Result<(), DesignError> {
        let bad = |field: &str, reason: String| {
            Err(DesignError::Invalid {
                field: field.to_string(),
                reason,
            })
        };
        let m = &self.mask;
        if m.terms.is_empty() || m.terms.len() > 16 {
            return bad(
                "mask.terms",
                format!("1 to 16 terms, got {}", m.terms.len()),
            );
        }
        if let Some(t) = m.terms.iter().find(|&&t| t == 0 || t > 40) {
            return bad("mask.terms", format!("terms must be in 1..=40, got {t}"));
        }
        if let Some(t) = m
            .terms
            .iter()
            .enumerate()
            .find_map(|(i, t)| m.terms[..i].contains(t).then_some(t))
        {
            return bad("mask.terms", format!("term {t} is given twice"));
        }
        if m.step_waves.contains(&0.0) {
            return bad("mask.step_waves", "a step of 0 never moves its term".into());
        }
        for (field, v) in [
            ("mask.start_waves", &m.start_waves),
            ("mask.step_waves", &m.step_waves),
        ] {
            if v.len() != m.terms.len() {
                return bad(
                    field,
                    format!("has {} values for {} terms", v.len(), m.terms.len()),
                );
            }
            if let Some(x) = v.iter().find(|x| !x.is_finite()) {
                return bad(field, format!("must be finite, got {x}"));
            }
            let max = wfiris_optics::camera::MAX_ABERRATION_WAVES;
            if let Some(x) = v.iter().find(|x| x.abs() > max) {
                return bad(field, format!("at most {max} waves in size, got {x}"));
            }
        }
        let r = &self.merit;
        let positive = [
            ("merit.max_rms_spot_um", r.max_rms_spot_um),
            (
                "merit.reflection_pupil_radius_mm",
                r.reflection_pupil_radius_mm,
            ),
            ("merit.max_pv_sag_um", r.max_pv_sag_um),
            ("merit.max_slope_mrad", r.max_slope_mrad),
            ("merit.phase_limit_rad", r.phase_limit_rad),
            ("merit.phase_max_lpmm", r.phase_max_lpmm),
            ("optimizer.max_seconds", self.optimizer.max_seconds),
        ];
        for (field, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return bad(field, format!("must be > 0, got {v}"));
            }
        }
        let non_negative = [
            ("merit.softmin_temperature", r.softmin_temperature),
            ("merit.weight_phase", r.weight_phase),
            ("merit.weight_spot", r.weight_spot),
            ("merit.weight_reflection", r.weight_reflection),
            ("merit.weight_noise", r.weight_noise),
            ("merit.weight_overshoot", r.weight_overshoot),
            ("merit.weight_fabrication", r.weight_fabrication),
            ("optimizer.tolerance", self.optimizer.tolerance),
            ("tolerance.sag_scale", self.tolerance.sag_scale),
            ("tolerance.decenter_um", self.tolerance.decenter_um),
            ("tolerance.focus_in", self.tolerance.focus_in),
            ("task.min_ratio", self.task.min_ratio),
        ];
        for (field, v) in non_negative {
            if !(v.is_finite() && v >= 0.0) {
                return bad(field, format!("must be ≥ 0, got {v}"));
            }
        }
        if r.reflection_points > 64 {
            return bad(
                "merit.reflection_points",
                format!("at most 64 distances, got {}", r.reflection_points),
            );
        }
        let [lo, hi] = r.band_lpmm;
        if !(lo.is_finite() && hi.is_finite() && 0.0 < lo && lo < hi) {
            return bad(
                "merit.band_lpmm",
                format!("must be [low, high] with 0 < low < high, got [{lo}, {hi}]"),
            );
        }
        if self.optimizer.max_evaluations == 0 || self.optimizer.restarts == 0 {
            return bad(
                "optimizer",
                "max_evaluations and restarts must be at least 1".into(),
            );
        }
        // Bounded work: each merit evaluation is ≈ 13 ms, each simulated trial of the task check a few seconds.
        for (field, v, max) in [
            (
                "optimizer.max_evaluations",
                self.optimizer.max_evaluations,
                1_000_000,
            ),
            ("optimizer.restarts", self.optimizer.restarts, 1000),
            ("task.trials", self.task.trials, 1000),
            ("tolerance.samples", self.tolerance.samples, 10_000),
            ("tolerance.trials", self.tolerance.trials, 1000),
        ] {
            if v > max {
                return bad(field, format!("at most {max}, got {v}"));
            }
        }
        if self.optimizer.max_seconds > 7.0 * 86_400.0 {
            return bad(
                "optimizer.max_seconds",
                format!(
                    "at most a week (604800 s), got {}",
                    self.optimizer.max_seconds
                ),
            );
        }
        let f = &self.range.field;
        if f.is_empty() || f.len() > MAX_FIELD_POINTS {
            return bad(
                "range.field",
                format!("1 to {MAX_FIELD_POINTS} field points, got {}", f.len()),
            );
        }
        if let Some(p) = f
            .iter()
            .find(|p| !p.iter().all(|v| v.is_finite() && v.abs() <= 1.0))
        {
            return bad(
                "range.field",
                format!(
                    "fractions of the sensor's half-width and half-height, in [-1, 1], got [{}, {}]",
                    p[0], p[1]
                ),
            );
        }
        if self.task.enabled && self.task.trials == 0 {
            return bad("task.trials", "must be at least 1".into());
        }
        if self.tolerance.samples > 0 && self.tolerance.trials == 0 {
            return bad("tolerance.trials", "must be at least 1".into());
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_file_is_the_defaults() {
        assert_eq!(
            DesignConfig::from_toml(DEFAULT_CONFIG, "default").unwrap(),
            DesignConfig::default()
        );
    }

    #[test]
    fn bad_files_name_the_field() {
        let cases = [
            ("[mask]\nkind = \"spline\"", "mask.kind"),
            (
                "[mask]\nterms = [3, 5]\nstart_waves = [1.0]\nstep_waves = [1.0, 1.0]",
                "mask.start_waves",
            ),
            ("[merit]\nmax_pv_sag_um = -4.0", "merit.max_pv_sag_um"),
            ("[merit]\nband_lpmm = [30.0, 10.0]", "merit.band_lpmm"),
            ("[optimizer]\nmax_evaluations = 0", "optimizer"),
            ("colour = 3", "unknown field"),
            ("[merit]\nweight_phase = nan", "merit.weight_phase"),
            ("[range]\nfield = []", "range.field"),
            ("[range]\nfield = [[0.0, 1.5]]", "range.field"),
            ("[range]\nfield = [[nan, 0.0]]", "range.field"),
        ];
        for (text, needle) in cases {
            let e = DesignConfig::from_toml(text, "t.toml")
                .unwrap_err()
                .to_string();
            assert!(e.contains(needle), "{text}: {e}");
        }
    }
}
