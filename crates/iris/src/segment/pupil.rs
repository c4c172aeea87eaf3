//! The pupil: a dark blob → gradient-directed Hough centre and radius (working scale) → integro-differential
//! refinement at full resolution.

use super::blob::dark_blob;
use super::blur::{area_radius_px, full_circle, rise_end_px, SearchScale};
use super::config::SegmentConfig;
use super::contour::{fit_circle_robust, ray_edges};
use super::hough::hough;
use super::operator::{integro_differential, Arcs, CircleSearch};
use super::working::Working;
use crate::error::{IrisError, Result};
use wfiris_image::Circle;

/// The pupil's first estimate, full-resolution px: the dark blob's circle, re-centred and re-sized by the Hough
/// transform at the working scale; refuses images with no dark round region.
pub(super) fn estimate(work: &Working, cfg: &SegmentConfig) -> Result<Circle> {
    Ok(estimate_working(work, cfg)?.scaled(work.scale))
}

/// Refines `start` (full-resolution px) at the search scale; refuses a faint pupil boundary.
pub(super) fn find(work: &Working, start: Circle, scale: SearchScale) -> Result<Circle> {
    match scale.blurred_px() {
        None => refine(work, start),
        Some(blur_px) => refine_blurred(work, start, blur_px, scale),
    }
}

/// The pupil at the working scale.
fn estimate_working(work: &Working, cfg: &SegmentConfig) -> Result<Circle> {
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
        smoothing_px: 1.0,
        sectors: 1,
        keep: 1,
    };
    let (pupil, step) = integro_differential(&work.full, start, &search);
    if step < 0.02 {
        return Err(IrisError::refused("pupil boundary too faint"));
    }
    Ok(pupil)
}

/// A blurred pupil: edge points on rays from the estimate's centre found with the blur's smoothing, the circle
/// most of them lie on ([`fit_circle_robust`]: a blurred specular spot or lashes on the boundary move the rays they
/// cross, which drop out), the rays again from its centre; the step compared at the sharp scale; then the radius
/// from the darkness inside the edge ([`area_radius_px`]), which the blur does not move (the steepest radius moves
/// outwards by about σ²/2R).
fn refine_blurred(
    work: &Working,
    start: Circle,
    blur_px: f32,
    scale: SearchScale,
) -> Result<Circle> {
    let faint = || IrisError::refused("pupil boundary too faint");
    let dirs = full_circle(96);
    let reach = (4.0 * work.scale).max(1.5 * blur_px).max(0.3 * start.r);
    let radii = ((start.r - reach).max(0.3 * start.r), start.r + reach);
    let mut centre = (start.x, start.y);
    let mut pupil = start;
    for _ in 0..2 {
        let points = ray_edges(&work.full, centre, radii, &dirs, blur_px);
        pupil = fit_circle_robust(&points, 300, (0.15 * blur_px).max(1.0)).ok_or_else(faint)?;
        let mut slopes: Vec<f32> = points.iter().map(|p| p.slope).collect();
        slopes.sort_by(f32::total_cmp);
        if scale.sharp_equivalent_step(slopes[slopes.len() / 2]) < 0.02 {
            return Err(faint());
        }
        centre = (pupil.x, pupil.y);
    }
    // The window holds the blurred edge, and ends where it has risen to the iris' level: further out the limbus'
    // rise would count as darkness the pupil holds.
    let window = 2.5 * blur_px;
    let outer = rise_end_px(&work.full, pupil).map_or(pupil.r + window, |end| {
        end.clamp(pupil.r + blur_px, pupil.r + window)
    });
    let r = area_radius_px(
        &work.full,
        pupil,
        (pupil.r - window, outer),
        &full_circle(96),
        0.5 * blur_px,
    )
    .unwrap_or(pupil.r);
    Ok(Circle { r, ..pupil })
}
