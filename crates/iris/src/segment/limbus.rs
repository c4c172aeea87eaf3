//! The limbus: Hough on the lateral edges for a centre → the operator on two candidates at half resolution →
//! full-resolution refinement, the circle made to enclose the pupil.

use super::config::SegmentConfig;
use super::hough::hough;
use super::operator::{integro_differential, Arcs, CircleSearch};
use super::working::Working;
use crate::error::{IrisError, Result};
use wfiris_image::Circle;

/// Finds the limbus around `pupil` (both in full-resolution px); refuses when no iris fits or its boundary is faint.
pub(super) fn find(work: &Working, cfg: &SegmentConfig, pupil: Circle) -> Result<Circle> {
    let pupil_w = pupil.scaled(1.0 / work.scale);
    let radii_px = radius_range(work, cfg, pupil_w)?;
    let hough_circle = hough_estimate(work, pupil_w, radii_px)?;
    // The Hough peak gives the centre; the operator searches the whole radius range around it (texture edges
    // inside the iris can out-vote the limbus in the Hough space, not in the operator's arc averages), on a more
    // blurred image so that the texture averages out, then refines centre and radius together.
    let coarse = coarse(work, hough_circle, pupil_w, radii_px);
    let (limbus, step) = refine(work, cfg, pupil, coarse.scaled(work.half_scale));
    let limbus = enclosing(limbus, pupil, cfg);
    if step < 0.004 {
        return Err(IrisError::refused("limbus (iris boundary) too faint"));
    }
    Ok(limbus)
}

/// The limbus radii searched around the pupil `pupil_w` (working px), by the limbus/pupil ratio and the image size.
fn radius_range(work: &Working, cfg: &SegmentConfig, pupil_w: Circle) -> Result<(f32, f32)> {
    let r_min_px = (pupil_w.r * cfg.limbus_pupil_ratio.0).max(pupil_w.r + 6.0);
    let r_max_px =
        (pupil_w.r * cfg.limbus_pupil_ratio.1).min(cfg.max_limbus_radius_frac * work.side_px);
    if r_max_px <= r_min_px {
        return Err(IrisError::refused(
            "pupil too large for an iris to fit around it",
        ));
    }
    Ok((r_min_px, r_max_px))
}

/// The Hough circle voted for by lateral, outward-pointing edges around the pupil (working px).
fn hough_estimate(work: &Working, pupil_w: Circle, radii_px: (f32, f32)) -> Result<Circle> {
    let (limbus, _) = hough(
        &work.grad,
        (pupil_w.x, pupil_w.y),
        (pupil_w.r * 0.35).max(4.0),
        radii_px,
        work.edge_threshold * 0.5,
        |x, y, ux, uy| {
            let (dx, dy) = (x - pupil_w.x, y - pupil_w.y);
            let d = (dx * dx + dy * dy).sqrt().max(1e-3);
            ux.abs() > 0.75 && (ux * dx + uy * dy) / d > 0.6
        },
    )
    .ok_or_else(|| IrisError::refused("no limbus (iris boundary) found"))?;
    Ok(limbus)
}

/// The operator on the lateral arcs over the whole radius range at half the working resolution, from two
/// candidate centres; the stronger step wins (px of the half-resolution image).
fn coarse(work: &Working, hough_circle: Circle, pupil_w: Circle, radii_px: (f32, f32)) -> Circle {
    // Texture edges can pull the Hough centre away; the pupil centre is the other candidate (the limbus is nearly
    // concentric with it), and the operator's step decides between them.
    let pupil_h = pupil_w.scaled(0.5);
    let search = CircleSearch {
        centre_reach_px: 2.0,
        centre_step_px: 1.0,
        radii_px: (radii_px.0 / 2.0, radii_px.1 / 2.0),
        arcs: Arcs::Lateral,
        enclose: Some(pupil_h),
        directions: 48,
        dr_px: 1.0,
        sectors: 1,
        keep: 1,
    };
    [hough_circle.scaled(0.5), pupil_h]
        .into_iter()
        .map(|c| integro_differential(&work.half, c, &search))
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(c, _)| c)
        .expect("two candidates")
}

/// The operator at full resolution around `start`, centres ±3 and radii ±4 working px, over 16 sectors of which the
/// 11 strongest count (occluded sectors drop out). Returns the circle and its step.
fn refine(work: &Working, cfg: &SegmentConfig, pupil: Circle, start: Circle) -> (Circle, f32) {
    let s = work.scale;
    let search = CircleSearch {
        centre_reach_px: 3.0 * s,
        centre_step_px: 1.0,
        radii_px: (
            (start.r - 4.0 * s).max(pupil.r * cfg.limbus_pupil_ratio.0),
            start.r + 4.0 * s,
        ),
        arcs: Arcs::Full,
        enclose: Some(pupil),
        directions: 128,
        dr_px: 0.5,
        sectors: 16,
        keep: 11,
    };
    integro_differential(&work.full, start, &search)
}

/// The limbus must enclose the pupil: otherwise a circle concentric with the pupil, at least the smallest ratio
/// larger.
fn enclosing(limbus: Circle, pupil: Circle, cfg: &SegmentConfig) -> Circle {
    let offset = ((limbus.x - pupil.x).powi(2) + (limbus.y - pupil.y).powi(2)).sqrt();
    if offset + pupil.r + 2.0 > limbus.r {
        Circle {
            x: pupil.x,
            y: pupil.y,
            r: limbus.r.max(pupil.r * cfg.limbus_pupil_ratio.0),
        }
    } else {
        limbus
    }
}
