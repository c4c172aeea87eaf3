//! The noise mask: eyelashes (darker than the iris) and specular reflections (brighter), inside the limbus.

use super::config::SegmentConfig;
use super::geometry::PixelBox;
use super::segmentation::{MASK_LASH, MASK_SPECULAR};
use super::stats::IrisStats;
use wfiris_image::Circle;
use wfiris_image::GreyImage;

/// Flags lashes and reflections (dilated by 2 px) within the limbus' bounding square, per pixel of `img`.
pub(super) fn mask(
    img: &GreyImage,
    limbus: Circle,
    stats: &IrisStats,
    cfg: &SegmentConfig,
) -> Vec<u8> {
    let (w, h) = (img.width(), img.height());
    // Lashes: darker than the iris by `lash_sigmas`, but not as dark as the pupil; reflections: brighter by
    // `specular_sigmas`, short of saturation.
    let lash_t = (stats.median - cfg.lash_sigmas * stats.sigma).max(stats.pupil_level + 0.02);
    let spec_t = (stats.median + cfg.specular_sigmas * stats.sigma).min(0.98);
    let mut noise = vec![0u8; w * h];
    let b = PixelBox::around(limbus, w, h);
    let mut specular = Vec::new();
    for y in b.y0..=b.y1 {
        for x in b.x0..=b.x1 {
            let v = img.at(x, y);
            if v < lash_t {
                noise[y * w + x] |= MASK_LASH;
            } else if v > spec_t {
                specular.push((x, y));
            }
        }
    }
    for (x, y) in specular {
        for yy in y.saturating_sub(2)..=(y + 2).min(h - 1) {
            for xx in x.saturating_sub(2)..=(x + 2).min(w - 1) {
                noise[yy * w + xx] |= MASK_SPECULAR;
            }
        }
    }
    noise
}
