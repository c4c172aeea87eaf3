//! A boundary as edge points on rays, and a circle fitted to them robustly: where an eyelid covers part of a
//! blurred limbus the rays there find the lid's edge instead, inside the circle, and the fit leaves them out.

use super::geometry::peak_offset;
use wfiris_image::{Circle, GreyImage};

/// One ray's edge: where along it the intensity rises most (brighter outwards), and how steeply.
#[derive(Debug, Clone, Copy)]
pub(super) struct EdgePoint {
    pub x: f32,
    pub y: f32,
    /// The smoothed derivative there, intensity per px.
    pub slope: f32,
}

/// Along each of `dirs` (unit vectors) from `centre`, the radius in `radii_px` where the profile — the mean of three
/// rays ±1° apart, smoothed by a Gaussian derivative of σ `smoothing_px` — rises most; rays that leave the image
/// before the edge can be found or do not rise give no point (a ray is searched up to where it leaves the image).
pub(super) fn ray_edges(
    img: &GreyImage,
    centre: (f32, f32),
    radii_px: (f32, f32),
    dirs: &[(f32, f32)],
    smoothing_px: f32,
) -> Vec<EdgePoint> {
    let dr = (smoothing_px / 4.0).clamp(0.5, 2.0);
    let half = (2.0 * smoothing_px / dr).ceil() as usize;
    let (r0, r1) = (radii_px.0 - half as f32 * dr, radii_px.1 + half as f32 * dr);
    let n = ((r1 - r0) / dr).ceil() as usize + 1;
    // Derivative-of-Gaussian taps over ±half samples: the smoothed slope is Σ_j w_j·p[k + j].
    let sigma = smoothing_px / dr;
    let taps: Vec<f32> = (-(half as isize)..=half as isize)
        .map(|j| {
            let t = j as f32;
            -t * (-(t * t) / (2.0 * sigma * sigma)).exp()
        })
        .collect();
    // Normalised so that a unit ramp (p[k] = k·dr) has slope 1.
    let ramp: f32 = taps
        .iter()
        .enumerate()
        .map(|(j, w)| w * (j as f32 - half as f32) * dr)
        .sum();
    let spread = 1f32.to_radians();
    let mut profile = vec![0.0f32; n];
    let mut out = Vec::with_capacity(dirs.len());
    for &(c, s) in dirs {
        let sub = [
            (c, s),
            (
                c * spread.cos() - s * spread.sin(),
                s * spread.cos() + c * spread.sin(),
            ),
            (
                c * spread.cos() + s * spread.sin(),
                s * spread.cos() - c * spread.sin(),
            ),
        ];
        let mut valid = 0;
        'samples: for (k, p) in profile.iter_mut().enumerate() {
            let r = r0 + k as f32 * dr;
            let mut sum = 0.0;
            for &(dx, dy) in &sub {
                match img.sample(centre.0 + r * dx, centre.1 + r * dy) {
                    Some(v) => sum += v,
                    None => break 'samples,
                }
            }
            *p = sum / 3.0;
            valid = k + 1;
        }
        let lo = half;
        let hi = valid.saturating_sub(half);
        if hi <= lo {
            continue;
        }
        let slopes: Vec<f32> = (lo..hi)
            .map(|k| {
                taps.iter()
                    .zip(&profile[k - half..=k + half])
                    .map(|(w, p)| w * p)
                    .sum::<f32>()
                    / ramp
            })
            .collect();
        let (i, &peak) = slopes
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(b.1))
            .expect("non-empty");
        if peak > 0.0 {
            // The peak to a fraction of a sample: the vertex of the parabola through it and its neighbours.
            let frac = if i > 0 && i + 1 < slopes.len() {
                peak_offset(slopes[i - 1], peak, slopes[i + 1])
            } else {
                0.0
            };
            let r = r0 + ((lo + i) as f32 + frac) * dr;
            out.push(EdgePoint {
                x: centre.0 + r * c,
                y: centre.1 + r * s,
                slope: peak,
            });
        }
    }
    out
}

/// The circle most of `points` lie on, within `tolerance_px`: the best of `trials` circles through three points
/// (RANSAC, Fischler & Bolles, CACM 1981; the triples drawn by a fixed generator, so the result is repeatable),
/// refined by least squares on its inliers twice. An eyelid's edge where it covers the boundary is a minority of
/// the rays and falls outside the circle. `None` for fewer than 5 points or when no circle holds 30 % of them.
pub(super) fn fit_circle_robust(
    points: &[EdgePoint],
    trials: usize,
    tolerance_px: f32,
) -> Option<Circle> {
    let n = points.len();
    if n < 5 {
        return None;
    }
    let inliers = |c: &Circle| -> Vec<f64> {
        points
            .iter()
            .map(|p| {
                let d = ((p.x - c.x).hypot(p.y - c.y) - c.r).abs();
                if d <= tolerance_px {
                    1.0
                } else {
                    0.0
                }
            })
            .collect()
    };
    // A 64-bit linear congruential generator (Knuth's MMIX constants).
    let mut state = 0x2545_F491_4F6C_DD1Du64;
    let mut next = |m: usize| {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        ((state >> 33) as usize) % m
    };
    let mut best: Option<(usize, Circle)> = None;
    for _ in 0..trials {
        let (a, b, c) = (next(n), next(n), next(n));
        if a == b || b == c || a == c {
            continue;
        }
        let w: Vec<f64> = (0..n)
            .map(|i| if i == a || i == b || i == c { 1.0 } else { 0.0 })
            .collect();
        let Some(circle) = kasa(points, &w) else {
            continue;
        };
        let count = inliers(&circle).iter().filter(|&&v| v > 0.0).count();
        if best.is_none_or(|(k, _)| count > k) {
            best = Some((count, circle));
        }
    }
    let (count, mut circle) = best?;
    if count < 5 || (count as f32) < 0.3 * n as f32 {
        return None;
    }
    for _ in 0..2 {
        circle = kasa(points, &inliers(&circle))?;
    }
    Some(circle)
}

/// Weighted Kåsa fit: minimises Σ w (x² + y² + Dx + Ey + F)² by the 3×3 normal equations (coordinates centred).
fn kasa(points: &[EdgePoint], w: &[f64]) -> Option<Circle> {
    let sw: f64 = w.iter().sum();
    if sw < 5.0 * f64::EPSILON {
        return None;
    }
    let mx = points
        .iter()
        .zip(w)
        .map(|(p, w)| w * p.x as f64)
        .sum::<f64>()
        / sw;
    let my = points
        .iter()
        .zip(w)
        .map(|(p, w)| w * p.y as f64)
        .sum::<f64>()
        / sw;
    let (mut a, mut b) = ([[0.0f64; 3]; 3], [0.0f64; 3]);
    for (p, &wi) in points.iter().zip(w) {
        let (x, y) = (p.x as f64 - mx, p.y as f64 - my);
        let row = [x, y, 1.0];
        let z = -(x * x + y * y);
        for i in 0..3 {
            for j in 0..3 {
                a[i][j] += wi * row[i] * row[j];
            }
            b[i] += wi * row[i] * z;
        }
    }
    let [d, e, f] = solve3(a, b)?;
    let (cx, cy) = (-d / 2.0, -e / 2.0);
    let r2 = cx * cx + cy * cy - f;
    (r2 > 0.0).then(|| Circle {
        x: (cx + mx) as f32,
        y: (cy + my) as f32,
        r: r2.sqrt() as f32,
    })
}

/// Solves a 3×3 system by Cramer's rule; `None` when it is singular.
fn solve3(a: [[f64; 3]; 3], b: [f64; 3]) -> Option<[f64; 3]> {
    let det = |m: [[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(a);
    if d.abs() < 1e-12 {
        return None;
    }
    let mut out = [0.0; 3];
    for (k, o) in out.iter_mut().enumerate() {
        let mut m = a;
        for i in 0..3 {
            m[i][k] = b[i];
        }
        *o = det(m) / d;
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(x: f32, y: f32) -> EdgePoint {
        EdgePoint { x, y, slope: 1.0 }
    }

    #[test]
    fn a_circle_is_recovered_from_its_points_with_a_third_of_them_on_a_lid_line() {
        // 60 points on a circle (50, 40, r 30); those in the top third moved onto a chord, as an eyelid covers it.
        let pts: Vec<EdgePoint> = (0..60)
            .map(|i| {
                let t = i as f32 / 60.0 * std::f32::consts::TAU;
                let (x, y) = (50.0 + 30.0 * t.cos(), 40.0 + 30.0 * t.sin());
                if y < 40.0 - 15.0 {
                    point(x, 40.0 - 15.0)
                } else {
                    point(x, y)
                }
            })
            .collect();
        let c = fit_circle_robust(&pts, 200, 0.5).unwrap();
        assert!(
            (c.x - 50.0).abs() < 0.2 && (c.y - 40.0).abs() < 0.2 && (c.r - 30.0).abs() < 0.2,
            "{c:?}"
        );
        // The plain fit is pulled down and shrunk by the lid.
        let plain = kasa(&pts, &vec![1.0; pts.len()]).unwrap();
        assert!(plain.y > 41.0, "{plain:?}");
    }

    #[test]
    fn the_edges_of_a_blurred_disc_lie_on_its_circle() {
        let (w, h) = (160, 160);
        let data: Vec<f32> = (0..w * h)
            .map(|i| {
                let (x, y) = ((i % w) as f32 - 80.0, (i / w) as f32 - 80.0);
                if x.hypot(y) < 50.0 {
                    0.2
                } else {
                    0.7
                }
            })
            .collect();
        let img = GreyImage::new(w, h, data).unwrap().blurred(4.0);
        let dirs: Vec<(f32, f32)> = (0..36)
            .map(|i| {
                let t = i as f32 / 36.0 * std::f32::consts::TAU;
                (t.cos(), t.sin())
            })
            .collect();
        let pts = ray_edges(&img, (82.0, 79.0), (30.0, 70.0), &dirs, 4.0);
        assert_eq!(pts.len(), 36);
        let c = fit_circle_robust(&pts, 200, 1.0).unwrap();
        assert!(
            (c.x - 80.0).abs() < 0.5 && (c.y - 80.0).abs() < 0.5 && (c.r - 50.0).abs() < 1.0,
            "{c:?}"
        );
    }
}
