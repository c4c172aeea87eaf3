//! The pupil: a dark blob → gradient-directed Hough centre and radius (working scale) → integro-differential
//! refinement at full resolution.

use super::blob::dark_blob;
use super::config::SegmentConfig;
use super::hough::hough;
use super::operator::{integro_differential, Arcs, CircleSearch};
use super::working::Working;
use crate::error::{IrisError, Result};
use wfiris_image::Circle;

/// Finds the pupil (full-resolution px); refuses images with no dark round region or a faint pupil boundary.
pub(super) fn find(work: &Working, cfg: &SegmentConfig) -> Result<Circle> {
    let estimate = estimate(work, cfg)?;
    refine(work, estimate.scaled(work.scale))
}

/// The pupil at the working scale: the dark blob's circle, re-centred and re-sized by the Hough transform.
fn estimate(work: &Working, cfg: &SegmentConfig) -> Result<Circle> {
    let (r_min_px, r_max_px) = (
        cfg.pupil_radius_frac.0 * work.side_px,
        cfg.pupil_radius_frac.1 * work.side_px,
    );
    let blob = dark_blob(&work.image, r_min_px, r_max_px)
        .ok_or_else(|| IrisError::refused("no pupil found (no dark, round region)"))?;
    let radii_px = (
        (blob.r * 0.7).max(r_min_px),
        (blob.r * 1.35 + 2.0).min(r_max_px * 1.2),
    );
    let (pupil, _) = hough(
        &work.grad,
        (blob.x, blob.y),
        (blob.r * 0.4).max(3.0),
        radii_px,
        work.edge_threshold,
        |x, y, ux, uy| {
            // The gradient points from the dark pupil outwards.
            let (dx, dy) = (x - blob.x, y - blob.y);
            let d = (dx * dx + dy * dy).sqrt().max(1e-3);
            (ux * dx + uy * dy) / d > 0.7
        },
    )
    .unwrap_or((blob, 0.0));
    Ok(pupil)
}

/// The integro-differential operator over the full circle, centres ±2 and radii ±4 working px around `start`.
fn refine(work: &Working, start: Circle) -> Result<Circle> {
    let s = work.scale;
    let search = CircleSearch {
        centre_reach_px: 2.0 * s,
        centre_step_px: 1.0,
        radii_px: ((start.r - 4.0 * s).max(2.0), start.r + 4.0 * s),
        arcs: Arcs::Full,
        enclose: None,
        directions: 96,
        dr_px: 0.5,
        sectors: 1,
        keep: 1,
    };
    let (pupil, step) = integro_differential(&work.full, start, &search);
    if step < 0.02 {
        return Err(IrisError::refused("pupil boundary too faint"));
    }
    Ok(pupil)
}
