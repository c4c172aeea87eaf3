//! Image quality of a segmentation (usable fraction, sharpness, contrast, pupil/iris ratio) and the acceptance check.

use super::config::SegmentConfig;
use super::geometry::PixelBox;
use super::segmentation::{Quality, Segmentation};
use super::stats::IrisStats;
use crate::error::{IrisError, Result};
use wfiris_image::Circle;
use wfiris_image::GreyImage;

/// The quality known from the boundaries and the iris statistics; usable fraction and sharpness are left at 0 for
/// [`measure_texture`].
pub(super) fn of_boundaries(
    pupil: Circle,
    limbus: Circle,
    stats: &IrisStats,
    edge_blur_px: Option<f32>,
) -> Quality {
    Quality {
        usable_iris_fraction: 0.0,
        pupil_iris_ratio: pupil.r / limbus.r,
        sharpness: 0.0,
        contrast: (stats.median - stats.pupil_level) / (stats.median + stats.pupil_level).max(1e-3),
        iris_diameter_px: 2.0 * limbus.r,
        edge_blur_px,
    }
}

/// Sets `seg.quality`'s usable iris fraction and sharpness from the annulus' pixels of `img`.
pub(super) fn measure_texture(img: &GreyImage, seg: &mut Segmentation) {
    let (w, h) = (img.width(), img.height());
    let (pupil, limbus) = (seg.pupil, seg.limbus);
    let b = PixelBox::around(limbus, w, h);
    let (mut usable, mut total, mut lap, mut sum, mut sum2) =
        (0usize, 0usize, 0.0f64, 0.0f64, 0.0f64);
    for y in b.y0.max(1)..b.y1.min(h - 2) {
        for x in b.x0.max(1)..b.x1.min(w - 2) {
            let (fx, fy) = (x as f32, y as f32);
            let dl = ((fx - limbus.x).powi(2) + (fy - limbus.y).powi(2)).sqrt();
            let dp = ((fx - pupil.x).powi(2) + (fy - pupil.y).powi(2)).sqrt();
            if dl > limbus.r || dp < pupil.r {
                continue;
            }
            total += 1;
            if seg.usable(fx, fy) {
                usable += 1;
                let v = img.at(x, y) as f64;
                let l = 4.0 * v
                    - (img.at(x - 1, y) + img.at(x + 1, y) + img.at(x, y - 1) + img.at(x, y + 1))
                        as f64;
                lap += l.abs();
                sum += v;
                sum2 += v * v;
            }
        }
    }
    let frac = usable as f32 / total.max(1) as f32;
    let std = if usable > 1 {
        ((sum2 / usable as f64) - (sum / usable as f64).powi(2))
            .max(0.0)
            .sqrt()
    } else {
        0.0
    };
    seg.quality.usable_iris_fraction = frac;
    seg.quality.sharpness = if std > 0.0 {
        (lap / usable.max(1) as f64 / std) as f32
    } else {
        0.0
    };
}

/// Refuses segmentations whose usable iris fraction is below `min_usable_fraction`.
pub(super) fn accept(quality: &Quality, cfg: &SegmentConfig) -> Result<()> {
    let frac = quality.usable_iris_fraction;
    if frac < cfg.min_usable_fraction {
        return Err(IrisError::refused(format!(
            "only {:.0} % of the iris is visible (eyelids, lashes, reflections)",
            100.0 * frac
        )));
    }
    Ok(())
}
