//! Segmentation: pupil and limbus circles (centres by a gradient-directed circular Hough transform, radii and centres
//! refined by Daugman's integro-differential operator, the paper's Eq. 1), upper and lower eyelids (parabolas
//! found by the same operator along curves), and masks of eyelashes and specular reflections.
//!
//! [`segment`] runs the stages in order, one module each: `working` (the scaled images and gradients), `pupil`,
//! `limbus`, `stats` (the iris annulus' levels), `eyelids`, `noise` (lashes and reflections) and `quality` (with the
//! acceptance check). Coarse to fine: `blur` measures the pupil edge's blur once the pupil is first found, and above
//! 3 px the pupil and the limbus are searched at that scale — edge points on rays and a robust circle through them
//! (`contour`), the pupil's radius from the darkness its edge holds — instead of by the sharp-scale circle search. They share `gradients` (Sobel, percentiles), `hough`, `operator` (the integro-differential
//! operator) and `blob` (the pupil's first estimate); `geometry`, `config` and `segmentation` hold the types.
//!
//! [`iso_quality`] measures a frame and its segmentation by ISO/IEC 29794-6:2015 ([`IsoQuality`]), and a
//! [`QualityPolicy`] accepts or refuses it on those metrics (docs/quality.md).

mod blob;
mod blur;
mod config;
mod contour;
mod eyelids;
mod geometry;
pub(crate) mod gradients;
mod hough;
mod iso;
mod limbus;
mod noise;
mod operator;
mod policy;
mod pupil;
mod quality;
mod segmentation;
mod stats;
mod working;

pub use config::SegmentConfig;
pub use iso::{
    circularity_pct, iris_pupil_contrast_pct, iris_sclera_contrast_pct, iso_quality,
    margin_adequacy_pct, sharpness_pct, sharpness_power, IsoQuality, CIRCULARITY_HARMONICS,
    CIRCULARITY_RAYS, MARGIN_HORIZONTAL_FRAC, MARGIN_VERTICAL_FRAC, SHARPNESS_C, SHARPNESS_KERNEL,
    SHARPNESS_STRIDE_PX,
};
pub use policy::{Bound, QualityFailure, QualityPolicy};
pub use segmentation::{Quality, Segmentation, MASK_LASH, MASK_OUTSIDE, MASK_SPECULAR};
pub use wfiris_image::{Circle, Eyelid};

use crate::error::Result;

/// The blur of the pupil's edge in `img` around `pupil`, as the σ of a Gaussian, px (the 25–75 % rise of the mean
/// radial profile / 1.349); `None` where there is no dark disc with a rise around it.
pub fn pupil_edge_blur_px(img: &GreyImage, pupil: Circle) -> Option<f32> {
    blur::edge_sigma_px(img, pupil)
}
use stats::IrisStats;
use wfiris_image::GreyImage;
use working::Working;

/// Segments an eye image. Refuses images with no dark round pupil, no limbus edge around it, or too little
/// visible iris, with the reason.
pub fn segment(img: &GreyImage, cfg: &SegmentConfig) -> Result<Segmentation> {
    working::check_input(img)?;
    let work = Working::new(img, cfg);
    let estimate = pupil::estimate(&work, cfg)?;
    // Coarse to fine: the pupil edge's blur, measured around the pupil found at the sharp scale (or, where that
    // refuses it, around the estimate), sets the scale every boundary is then searched at.
    let sharp = pupil::find(&work, estimate, blur::SearchScale::SHARP);
    let scale = blur::SearchScale {
        edge_blur_px: blur::edge_sigma_px(img, *sharp.as_ref().unwrap_or(&estimate)),
    };
    let pupil = match (sharp, scale.blurred_px()) {
        (Ok(p), None) => p,
        (Err(e), None) => return Err(e),
        (_, Some(_)) => pupil::find(&work, estimate, scale)?,
    };
    let limbus = limbus::find(&work, cfg, pupil, scale)?;
    // Iris statistics over the annulus, for lid, lash and reflection thresholds.
    let stats = IrisStats::measure(img, &work.full, pupil, limbus);
    let (upper_lid, lower_lid) = eyelids::find(&work, pupil, limbus, stats.texture_step);
    let noise = noise::mask(img, limbus, &stats, cfg);
    let mut seg = Segmentation {
        pupil,
        limbus,
        upper_lid,
        lower_lid,
        noise,
        width: img.width(),
        quality: quality::of_boundaries(pupil, limbus, &stats, scale.edge_blur_px),
    };
    quality::measure_texture(img, &mut seg);
    quality::accept(&seg.quality, cfg)?;
    Ok(seg)
}

/// Measures `seg`'s usable iris fraction and sharpness again from `img` and applies `cfg`'s usable-fraction limit:
/// after pixels have been flagged in its noise mask (a whole-frame search's pixels past the frame's edge).
pub(crate) fn remeasure_texture(
    img: &GreyImage,
    seg: &mut Segmentation,
    cfg: &SegmentConfig,
) -> Result<()> {
    quality::measure_texture(img, seg);
    quality::accept(&seg.quality, cfg)
}
