//! Daugman's rubber sheet on a known annulus: an image drawn as a known function of the rubber-sheet coordinates
//! (r, θ) between non-concentric pupil and limbus circles, unwrapped, must give that function back at the sampled
//! (r, θ) to bilinear-interpolation accuracy; eyelids, noise masks and the image border must invalidate exactly the
//! samples whose image point — computed here from the rubber-sheet formula x = (1 − r)·x_p(θ) + r·x_l(θ) — lies
//! beyond them; and turning the pattern by whole sample steps shifts the texture columns.
//!
//! The image is built by inverting the rubber sheet analytically: the point at (r, θ) is p + r·D + R(r)·u(θ) with
//! D = c_l − c_p, R(r) = r_p + r·(r_l − r_p), u = (cos θ, sin θ), so |q − r·D| = R(r) for q = x − c_p, a quadratic
//! in r.

use std::f64::consts::TAU;

use wfiris_iris::{
    normalize, Circle, Eyelid, GreyImage, NormalizeConfig, Quality, Segmentation, Texture,
};

const WIDTH_PX: usize = 200;
const HEIGHT_PX: usize = 200;

fn pupil() -> Circle {
    Circle {
        x: 96.5,
        y: 103.0,
        r: 25.0,
    }
}

fn limbus() -> Circle {
    Circle {
        x: 100.0,
        y: 100.0,
        r: 70.0,
    }
}

/// The rubber-sheet coordinates (r, θ) of image point (x, y) for the given circles; r < 0 inside the pupil.
fn rubber_sheet_coords(pupil: Circle, limbus: Circle, x: f64, y: f64) -> (f64, f64) {
    let (qx, qy) = (x - pupil.x as f64, y - pupil.y as f64);
    let (dx, dy) = ((limbus.x - pupil.x) as f64, (limbus.y - pupil.y) as f64);
    let (rp, delta) = (pupil.r as f64, (limbus.r - pupil.r) as f64);
    // (|D|² − Δ²)·r² − 2·(q·D + r_p·Δ)·r + (|q|² − r_p²) = 0; the root with R(r) > 0, in the stable form.
    let a = dx * dx + dy * dy - delta * delta;
    let b = qx * dx + qy * dy + rp * delta;
    let c = qx * qx + qy * qy - rp * rp;
    let r = c / (b + (b * b - a * c).max(0.0).sqrt());
    let theta = (qy - r * dy).atan2(qx - r * dx).rem_euclid(TAU);
    (r, theta)
}

/// The image point of rubber-sheet coordinates (r, θ), straight from Daugman's formula.
fn rubber_sheet_point(pupil: Circle, limbus: Circle, r: f64, theta: f64) -> (f64, f64) {
    let (c, s) = (theta.cos(), theta.sin());
    let (xp, yp) = (
        pupil.x as f64 + pupil.r as f64 * c,
        pupil.y as f64 + pupil.r as f64 * s,
    );
    let (xl, yl) = (
        limbus.x as f64 + limbus.r as f64 * c,
        limbus.y as f64 + limbus.r as f64 * s,
    );
    ((1.0 - r) * xp + r * xl, (1.0 - r) * yp + r * yl)
}

/// A smooth pattern that tells θ from −θ and r from 1 − r, in [0.15, 0.85].
fn pattern(r: f64, theta: f64) -> f64 {
    0.5 + 0.15 * (6.0 * theta + 1.0).cos() + 0.2 * (TAU * r).sin()
}

fn image_of(f: impl Fn(f64, f64) -> f64, width_px: usize, height_px: usize) -> GreyImage {
    let mut data = Vec::with_capacity(width_px * height_px);
    for y in 0..height_px {
        for x in 0..width_px {
            let (r, theta) = rubber_sheet_coords(pupil(), limbus(), x as f64, y as f64);
            data.push(f(r, theta) as f32);
        }
    }
    GreyImage::new(width_px, height_px, data).unwrap()
}

fn segmentation(width_px: usize, height_px: usize) -> Segmentation {
    Segmentation {
        pupil: pupil(),
        limbus: limbus(),
        upper_lid: None,
        lower_lid: None,
        noise: vec![0; width_px * height_px],
        width: width_px,
        quality: Quality {
            usable_iris_fraction: 1.0,
            pupil_iris_ratio: pupil().r / limbus().r,
            sharpness: 1.0,
            contrast: 1.0,
            iris_diameter_px: 2.0 * limbus().r,
            edge_blur_px: None,
        },
    }
}

/// (r, θ) of texture sample (row, col), from the configuration's documented layout.
fn sample_coords(cfg: &NormalizeConfig, row: usize, col: usize) -> (f64, f64) {
    let (r0, r1) = (cfg.radial_range.0 as f64, cfg.radial_range.1 as f64);
    let r = r0 + (r1 - r0) * row as f64 / (cfg.radial - 1) as f64;
    (r, TAU * col as f64 / cfg.angular as f64)
}

fn config() -> NormalizeConfig {
    NormalizeConfig {
        angular: 256,
        radial: 32,
        radial_range: (0.05, 0.9),
    }
}

fn at(tex: &Texture, row: usize, col: usize) -> (f32, bool) {
    let i = row * tex.angular + col;
    (tex.values[i], tex.valid[i])
}

#[test]
fn the_texture_is_the_pattern_at_the_sampled_coordinates() {
    for cfg in [config(), NormalizeConfig::default()] {
        let img = image_of(pattern, WIDTH_PX, HEIGHT_PX);
        let tex = normalize(&img, &segmentation(WIDTH_PX, HEIGHT_PX), &cfg);
        assert_eq!((tex.angular, tex.radial), (cfg.angular, cfg.radial));
        assert_eq!(tex.values.len(), cfg.angular * cfg.radial);
        let mut worst = (0.0f64, 0, 0);
        for row in 0..cfg.radial {
            for col in 0..cfg.angular {
                let (v, ok) = at(&tex, row, col);
                assert!(ok, "sample ({row}, {col}) is invalid in a clean image");
                let (r, theta) = sample_coords(&cfg, row, col);
                let err = (v as f64 - pattern(r, theta)).abs();
                if err > worst.0 {
                    worst = (err, row, col);
                }
            }
        }
        // Bilinear interpolation of this pattern on 1-px pixels is good to about 2e-3.
        assert!(
            worst.0 < 5e-3,
            "{cfg:?}: error {} at (row, col) ({}, {})",
            worst.0,
            worst.1,
            worst.2
        );
    }
}

#[test]
fn turning_the_pattern_by_whole_samples_shifts_the_columns() {
    let cfg = config();
    let seg = segmentation(WIDTH_PX, HEIGHT_PX);
    let base = normalize(&image_of(pattern, WIDTH_PX, HEIGHT_PX), &seg, &cfg);
    for shift_cols in [10usize, 37] {
        let turn_rad = TAU * shift_cols as f64 / cfg.angular as f64;
        let turned = image_of(|r, theta| pattern(r, theta - turn_rad), WIDTH_PX, HEIGHT_PX);
        let tex = normalize(&turned, &seg, &cfg);
        let mut worst = 0.0f32;
        for row in 0..cfg.radial {
            for col in 0..cfg.angular {
                let (a, _) = at(&base, row, col);
                let (b, _) = at(&tex, row, (col + shift_cols) % cfg.angular);
                worst = worst.max((a - b).abs());
            }
        }
        assert!(
            worst < 5e-3,
            "{shift_cols} columns: worst difference {worst}"
        );
    }
}

/// Checks `valid` against `expected_valid(x, y)` at every sample's image point, skipping points within `margin`
/// (by `distance(x, y)`) of the boundary. Returns (valid, invalid) counts.
fn check_validity(
    tex: &Texture,
    cfg: &NormalizeConfig,
    expected_valid: impl Fn(f64, f64) -> bool,
    distance_px: impl Fn(f64, f64) -> f64,
    what: &str,
) -> (usize, usize) {
    let (mut valid, mut invalid) = (0, 0);
    for row in 0..cfg.radial {
        for col in 0..cfg.angular {
            let (r, theta) = sample_coords(cfg, row, col);
            let (x, y) = rubber_sheet_point(pupil(), limbus(), r, theta);
            if distance_px(x, y) < 1e-3 {
                continue;
            }
            let want = expected_valid(x, y);
            let (_, ok) = at(tex, row, col);
            assert_eq!(
                ok, want,
                "{what}: sample ({row}, {col}) at ({x:.3}, {y:.3}) px"
            );
            if want {
                valid += 1;
            } else {
                invalid += 1;
            }
        }
    }
    (valid, invalid)
}

#[test]
fn eyelids_invalidate_the_samples_beyond_them() {
    let cfg = config();
    let img = image_of(pattern, WIDTH_PX, HEIGHT_PX);
    // Image y grows downwards: the upper lid hides what is above it (smaller y), the lower lid what is below.
    let upper = Eyelid {
        apex_x: 105.0,
        apex_y: 62.0,
        curvature: 0.006,
    };
    let lower = Eyelid {
        apex_x: 95.0,
        apex_y: 150.0,
        curvature: -0.004,
    };
    let upper_y =
        |x: f64| upper.apex_y as f64 + upper.curvature as f64 * (x - upper.apex_x as f64).powi(2);
    let lower_y =
        |x: f64| lower.apex_y as f64 + lower.curvature as f64 * (x - lower.apex_x as f64).powi(2);
    for (upper_lid, lower_lid) in [
        (Some(upper), None),
        (None, Some(lower)),
        (Some(upper), Some(lower)),
    ] {
        let seg = Segmentation {
            upper_lid,
            lower_lid,
            ..segmentation(WIDTH_PX, HEIGHT_PX)
        };
        let tex = normalize(&img, &seg, &cfg);
        let (valid, invalid) = check_validity(
            &tex,
            &cfg,
            |x, y| {
                upper_lid.is_none_or(|_| y >= upper_y(x))
                    && lower_lid.is_none_or(|_| y <= lower_y(x))
            },
            |x, y| {
                let du = upper_lid.map_or(f64::INFINITY, |_| (y - upper_y(x)).abs());
                let dl = lower_lid.map_or(f64::INFINITY, |_| (y - lower_y(x)).abs());
                du.min(dl)
            },
            &format!("lids {upper_lid:?} {lower_lid:?}"),
        );
        // The lids cut off a real part of the iris, but not most of it.
        let total = (valid + invalid) as f64;
        assert!(
            invalid as f64 > 0.03 * total && (invalid as f64) < 0.5 * total,
            "{invalid} of {total} samples under the lids"
        );
    }
}

#[test]
fn noise_mask_pixels_invalidate_the_samples_that_fall_on_them() {
    let cfg = config();
    let img = image_of(pattern, WIDTH_PX, HEIGHT_PX);
    let mut seg = segmentation(WIDTH_PX, HEIGHT_PX);
    // A lash (flag 1) on the right of the iris and a reflection (flag 2) on the left, as pixel squares.
    let squares = [(150..=160usize, 95..=105usize, 1u8), (40..=47, 80..=92, 2)];
    for &(ref xs, ref ys, flag) in &squares {
        for y in ys.clone() {
            for x in xs.clone() {
                seg.noise[y * WIDTH_PX + x] = flag;
            }
        }
    }
    let tex = normalize(&img, &seg, &cfg);
    // A sample belongs to its nearest pixel.
    let nearest = |v: f64| (v + 0.5).floor() as usize;
    let (_, invalid) = check_validity(
        &tex,
        &cfg,
        |x, y| {
            !squares
                .iter()
                .any(|(xs, ys, _)| xs.contains(&nearest(x)) && ys.contains(&nearest(y)))
        },
        // distance to the nearest pixel boundary (half-integer coordinates)
        |x, y| {
            let d = |v: f64| ((v + 0.5) - (v + 0.5).round()).abs();
            d(x).min(d(y))
        },
        "noise mask",
    );
    assert!(invalid > 20, "only {invalid} samples on the masked pixels");
}

#[test]
fn samples_outside_the_image_are_invalid() {
    // The limbus reaches x = 170 px; an image 150 px wide cuts the right of the iris off.
    let (width_px, height_px) = (150, HEIGHT_PX);
    let cfg = config();
    let img = image_of(pattern, width_px, height_px);
    let tex = normalize(&img, &segmentation(width_px, height_px), &cfg);
    let last_x = (width_px - 1) as f64;
    let (valid, invalid) = check_validity(
        &tex,
        &cfg,
        |x, _| x <= last_x,
        |x, _| (x - last_x).abs(),
        "image border",
    );
    assert!(
        invalid > 0 && valid > invalid,
        "{valid} valid, {invalid} invalid"
    );
    // Where it is valid, it is still the pattern.
    for row in 0..cfg.radial {
        for col in 0..cfg.angular {
            let (v, ok) = at(&tex, row, col);
            if ok {
                let (r, theta) = sample_coords(&cfg, row, col);
                assert!((v as f64 - pattern(r, theta)).abs() < 5e-3);
            }
        }
    }
}
