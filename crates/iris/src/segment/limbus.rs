//! The limbus: Hough on the lateral edges for a centre → the operator on two candidates at half resolution →
//! full-resolution refinement, the circle made to enclose the pupil.

use super::blur::{full_circle, SearchScale};
use super::config::SegmentConfig;
use super::contour::{fit_circle_robust, ray_edges};
use super::hough::hough;
use super::operator::{integro_differential, Arcs, CircleSearch};
use super::working::Working;
use crate::error::{IrisError, Result};
use wfiris_image::Circle;

/// Finds the limbus around `pupil` (both in full-resolution px); refuses when no iris fits or its boundary is faint.
pub(super) fn find(
    work: &Working,
    cfg: &SegmentConfig,
    pupil: Circle,
    scale: SearchScale,
) -> Result<Circle> {
    let pupil_w = pupil.scaled(1.0 / work.scale);
    let radii_px = radius_range(work, cfg, pupil_w)?;
    if let Some(blur_px) = scale.blurred_px() {
        // Rays first; where they find no limbus (heavy lashes, a lid over most of it), the circle search below.
        let radii_full = (radii_px.0 * work.scale, radii_px.1 * work.scale);
        if let Ok(limbus) = blurred(work, pupil, radii_full, blur_px, scale) {
            return Ok(limbus);
        }
    }
    let hough_circle = match (hough_estimate(work, pupil_w, radii_px), scale.blurred_px()) {
        (Ok(c), _) => c,
        // A blurred limbus may give the Hough transform too few edges: the pupil centre is then the candidate.
        (Err(_), Some(_)) => pupil_w,
        (Err(e), None) => return Err(e),
    };
    // The Hough peak gives the centre; the operator searches the whole radius range around it (texture edges
    // inside the iris can out-vote the limbus in the Hough space, not in the operator's arc averages), on a more
    // blurred image so that the texture averages out, then refines centre and radius together.
    let coarse = coarse(work, hough_circle, pupil_w, radii_px, scale);
    let (limbus, step) = refine(work, cfg, pupil, coarse.scaled(work.half_scale), scale);
    let limbus = enclosing(limbus, pupil, cfg);
    if scale.sharp_equivalent_step(step) < 0.004 {
        return Err(IrisError::refused("limbus (iris boundary) too faint"));
    }
    Ok(limbus)
}

/// A blurred limbus: edge points on the iris' sides ([`lateral_rays`]) from the pupil centre, found with the blur's
/// smoothing beyond the pupil's blurred edge, and the circle most of them lie on ([`fit_circle_robust`]: where a
/// blurred eyelid still covers the boundary its rays find the lid, inside the circle, and drop out); then the rays
/// again from the fitted centre.
fn blurred(
    work: &Working,
    pupil: Circle,
    radii_full: (f32, f32),
    blur_px: f32,
    scale: SearchScale,
) -> Result<Circle> {
    let dirs = lateral_rays();
    let radii = (radii_full.0.max(pupil.r + 2.0 * blur_px), radii_full.1);
    if radii.1 <= radii.0 {
        return Err(IrisError::refused(
            "pupil too large for an iris to fit around it",
        ));
    }
    let faint = || IrisError::refused("limbus (iris boundary) too faint");
    let mut centre = (pupil.x, pupil.y);
    let mut limbus = None;
    for _ in 0..2 {
        let points = ray_edges(&work.full, centre, radii, &dirs, blur_px);
        let c = fit_circle_robust(&points, 400, (0.3 * blur_px).max(2.0)).ok_or_else(faint)?;
        let mut slopes: Vec<f32> = points.iter().map(|p| p.slope).collect();
        slopes.sort_by(f32::total_cmp);
        if scale.sharp_equivalent_step(slopes[slopes.len() / 2]) < 0.004 {
            return Err(faint());
        }
        centre = (c.x, c.y);
        limbus = Some(c);
    }
    let limbus = limbus.ok_or_else(faint)?;
    let offset = ((limbus.x - pupil.x).powi(2) + (limbus.y - pupil.y).powi(2)).sqrt();
    // The limbus holds the pupil with room for an iris, and nearly concentric with it: a pupil is decentred from the
    // limbus by a few tenths of a millimetre, well under a tenth of its radius; a quarter (≈ 1.5 mm) is far beyond
    // that, so a fit off by more found something else.
    if offset + pupil.r * 1.3 > limbus.r || offset > 0.25 * limbus.r {
        return Err(IrisError::refused(
            "no limbus (iris boundary) around the pupil",
        ));
    }
    Ok(limbus)
}

/// How far from horizontal the blurred limbus' rays reach below the centre and above it, degrees. Where a blurred lid
/// crosses the limbus its edge merges with the limbus' over a blur's width, so the rays near the crossing find edges
/// that are displaced without being outliers and pull the centre vertically; the upper lid covers more of the iris
/// than the lower one, hence the smaller reach above (the operator's lateral arcs are asymmetric the same way).
/// Chosen on synthetic persons 1–6 through `traditional` (152 → 176 of 180 captures localised over 18.5–25.5 in;
/// 60°/35° gave 177, 45°/45° 166, 90° 152) and checked on persons 7–18 (docs/recognition.md). Below widened from
/// 60° to 75° on 2026-12-24, chosen on persons 1–6 (`traditional` 176 → 178 of 180, `wfc-cubic` 250 → 252 of 252;
/// 90° gave 172 and 251) and checked on persons 7–30 (all 30: 882 → 887 of 900 and 1,257 → 1,260 of 1,260): the
/// lower limbus, which the lower lid rarely covers, is what fixes the centre's height.
const LIMBUS_RAYS_BELOW_DEG: f32 = 75.0;
const LIMBUS_RAYS_ABOVE_DEG: f32 = 45.0;

/// The blurred limbus' ray directions: of 120 over the circle, those within [`LIMBUS_RAYS_BELOW_DEG`] of horizontal
/// below the centre (image y down) and [`LIMBUS_RAYS_ABOVE_DEG`] above it.
fn lateral_rays() -> Vec<(f32, f32)> {
    let (below, above) = (
        LIMBUS_RAYS_BELOW_DEG.to_radians().sin(),
        LIMBUS_RAYS_ABOVE_DEG.to_radians().sin(),
    );
    full_circle(120)
        .into_iter()
        .filter(|&(_, sin)| sin <= below + 1e-6 && -sin <= above + 1e-6)
        .collect()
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
fn coarse(
    work: &Working,
    hough_circle: Circle,
    pupil_w: Circle,
    radii_px: (f32, f32),
    scale: SearchScale,
) -> Circle {
    // Texture edges can pull the Hough centre away; the pupil centre is the other candidate (the limbus is nearly
    // concentric with it), and the operator's step decides between them.
    let pupil_h = pupil_w.scaled(0.5);
    // A blurred edge is searched with the blur's smoothing (in px of the half image) and the range widened by the
    // kernel's reach, so that the whole range stays searchable.
    let sigma_h = scale.smoothing_px(work.half_scale) / work.half_scale;
    let margin = if sigma_h > 1.0 {
        2.0 * sigma_h + 1.0
    } else {
        0.0
    };
    let search = CircleSearch {
        centre_reach_px: 2.0,
        centre_step_px: 1.0,
        radii_px: (
            (radii_px.0 / 2.0 - margin).max(1.0),
            radii_px.1 / 2.0 + margin,
        ),
        arcs: Arcs::Lateral,
        enclose: Some(pupil_h),
        directions: 48,
        dr_px: (sigma_h / 4.0).max(1.0),
        smoothing_px: sigma_h.max(1.0),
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
/// 11 strongest count (occluded sectors drop out); for a blurred limbus (where the rays found none) radii ± the
/// blur too, smoothed at its scale, on the iris' sides only. Returns the circle and its step.
fn refine(
    work: &Working,
    cfg: &SegmentConfig,
    pupil: Circle,
    start: Circle,
    scale: SearchScale,
) -> (Circle, f32) {
    let s = work.scale;
    // A blurred eyelid's edge reaches into the iris and merges with the limbus above and below it: a blurred
    // limbus is refined on the iris' sides only.
    let (half, margin, dr_px, smoothing_px, arcs, sectors, keep) = match scale.blurred_px() {
        None => (4.0 * s, 0.0, 0.5, 1.0, Arcs::Full, 16, 11),
        Some(b) => (
            (4.0 * s).max(1.0 * b),
            2.25 * b,
            (b / 4.0).max(0.5),
            b,
            Arcs::Lateral,
            4,
            4,
        ),
    };
    let search = CircleSearch {
        centre_reach_px: 3.0 * s,
        centre_step_px: 1.0,
        radii_px: (
            (start.r - half).max(pupil.r * cfg.limbus_pupil_ratio.0) - margin,
            start.r + half + margin,
        ),
        arcs,
        enclose: Some(pupil),
        directions: 128,
        dr_px,
        smoothing_px,
        sectors,
        keep,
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
