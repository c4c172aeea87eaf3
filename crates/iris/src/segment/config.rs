//! Segmentation settings.

use serde::Serialize;

/// Segmentation settings. The defaults scale with the image: radii are fractions of its shorter side.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SegmentConfig {
    /// Smallest and largest pupil radius, as fractions of the image's shorter side.
    #[serde(deserialize_with = "wfiris_config::exact::pair")]
    pub pupil_radius_frac: (f32, f32),
    /// Largest limbus radius, fraction of the shorter side.
    pub max_limbus_radius_frac: f32,
    /// Limbus/pupil radius ratio range searched.
    #[serde(deserialize_with = "wfiris_config::exact::pair")]
    pub limbus_pupil_ratio: (f32, f32),
    /// Blur applied before gradients, px (at the working scale).
    pub blur_sigma_px: f32,
    /// Images whose shorter side exceeds this are searched at a reduced scale first.
    pub working_side_px: usize,
    /// Lashes: darker than the iris median by this many robust standard deviations.
    pub lash_sigmas: f32,
    /// Reflections: brighter than the iris median by this many robust standard deviations.
    pub specular_sigmas: f32,
    /// Refuse images whose usable iris fraction is below this.
    pub min_usable_fraction: f32,
}

impl Default for SegmentConfig {
    fn default() -> Self {
        Self {
            pupil_radius_frac: (0.03, 0.25),
            max_limbus_radius_frac: 0.62,
            limbus_pupil_ratio: (1.45, 6.0),
            blur_sigma_px: 1.5,
            working_side_px: 360,
            lash_sigmas: 3.0,
            specular_sigmas: 4.0,
            min_usable_fraction: 0.25,
        }
    }
}
