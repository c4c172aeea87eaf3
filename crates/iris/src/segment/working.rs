//! The images every stage searches: the eye at a reduced working scale (with its gradients), at half that scale,
//! and blurred at full resolution.

use super::config::SegmentConfig;
use super::gradients::{percentile_pair, sobel, Gradients};
use crate::error::{IrisError, Result};
use wfiris_image::GreyImage;

/// Refuses images too small to segment or without contrast.
pub(super) fn check_input(img: &GreyImage) -> Result<()> {
    let (w, h) = (img.width(), img.height());
    if w.min(h) < 48 {
        return Err(IrisError::refused(format!(
            "image is too small ({w}×{h} px)"
        )));
    }
    let sample: Vec<f32> = img.data().iter().step_by(7).copied().collect();
    let (p05, p95) = percentile_pair(&sample, 0.05, 0.95);
    if p95 - p05 < 0.02 {
        return Err(IrisError::refused("blank image (no contrast)"));
    }
    Ok(())
}

/// The eye at the scales the stages work at.
pub(super) struct Working {
    /// Downscaled by an integer factor to at most `working_side_px` on the shorter side, blurred by `blur_sigma_px`:
    /// where the pupil and the limbus are first found.
    pub image: GreyImage,
    /// Gradients of `image`.
    pub grad: Gradients,
    /// Gradient magnitude above which a pixel of `image` is an edge.
    pub edge_threshold: f32,
    /// At half the working resolution and blurred once more, the texture averages out and the search is cheap.
    pub half: GreyImage,
    /// The full-resolution image blurred by 1 px (`image` itself when that is full resolution): where circles are
    /// refined.
    pub full: GreyImage,
    /// Full-resolution px per working px (the downscale factor).
    pub scale: f32,
    /// Full-resolution px per px of `half`.
    pub half_scale: f32,
    /// The image's shorter side in working px.
    pub side_px: f32,
}

impl Working {
    /// Downscales, blurs and differentiates `img` as `cfg` says.
    pub fn new(img: &GreyImage, cfg: &SegmentConfig) -> Self {
        let side = img.width().min(img.height());
        let factor = side.div_ceil(cfg.working_side_px).max(1);
        let image = img.downscaled(factor).blurred(cfg.blur_sigma_px);
        let scale = factor as f32;
        let grad = sobel(&image);
        let edge_threshold = grad.edge_threshold();
        let half = image.downscaled(2).blurred(cfg.blur_sigma_px * 0.7);
        let full = if factor > 1 {
            img.blurred(1.0)
        } else {
            image.clone()
        };
        Self {
            image,
            grad,
            edge_threshold,
            half,
            full,
            scale,
            half_scale: 2.0 * scale,
            side_px: side as f32 / scale,
        }
    }
}
