//! Iris statistics: intensity levels sampled over the annulus and in the pupil, for the eyelid, lash and reflection
//! thresholds and the contrast.

use super::gradients::percentile;
use wfiris_image::rubber_sheet_point;
use wfiris_image::Circle;
use wfiris_image::GreyImage;

/// Robust intensity statistics of one iris.
#[derive(Debug, Clone, Copy)]
pub(super) struct IrisStats {
    /// Median intensity of the iris annulus.
    pub median: f32,
    /// Robust standard deviation of the annulus, 1.4826 × the median absolute deviation (the normal distribution's
    /// MAD/σ), at least 0.01.
    pub sigma: f32,
    /// Median absolute intensity step over 3 px downwards inside the annulus: how much the texture itself steps.
    pub texture_step: f32,
    /// Median intensity at half the pupil radius.
    pub pupil_level: f32,
}

impl IrisStats {
    /// Samples the annulus of `blurred` (every 0.5°, 12 radii from 15 to 85 % of the way out) and the pupil of `img`.
    pub fn measure(img: &GreyImage, blurred: &GreyImage, pupil: Circle, limbus: Circle) -> Self {
        let mut iris_vals = Vec::new();
        let mut steps = Vec::new();
        let mut pupil_vals = Vec::new();
        for k in 0..720 {
            let t = (k as f32 * 0.5).to_radians();
            let (c, si) = (t.cos(), t.sin());
            for j in 0..12 {
                let (x, y) = rubber_sheet_point(pupil, limbus, c, si, 0.15 + 0.7 * j as f32 / 11.0);
                if let (Some(v), Some(v2)) = (blurred.sample(x, y), blurred.sample(x, y + 3.0)) {
                    iris_vals.push(v);
                    steps.push((v - v2).abs());
                }
            }
            if let Some(v) = img.sample(pupil.x + 0.5 * pupil.r * c, pupil.y + 0.5 * pupil.r * si) {
                pupil_vals.push(v);
            }
        }
        let median = percentile(&iris_vals, 0.5);
        let dev: Vec<f32> = iris_vals.iter().map(|v| (v - median).abs()).collect();
        Self {
            median,
            sigma: (1.4826 * percentile(&dev, 0.5)).max(0.01),
            texture_step: percentile(&steps, 0.5),
            pupil_level: percentile(&pupil_vals, 0.5),
        }
    }
}
