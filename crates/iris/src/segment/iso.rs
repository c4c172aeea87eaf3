//! ISO/IEC 29794-6:2015 iris image quality of one frame, from the image and its segmentation (the standard's
//! clause 6.2, "required iris image quality metrics computed from a single image").
//!
//! [`iso_quality`] measures every metric in one pass over the iris' neighbourhood plus one strided pass of the
//! sharpness kernel over the frame: cheap enough for every frame of a through-focus series. Grey levels are read
//! as 8-bit (a sample in [0, 1] times 255), the scale the standard's constants (the 20 of the Weber ratio, the
//! sharpness constant c) are given for. docs/quality.md gives each metric's clause and formula, the choices made
//! where the standard leaves one, and which formulas and constants could not be confirmed against its text.

use serde::Serialize;

use super::segmentation::{Segmentation, MASK_OUTSIDE, MASK_SPECULAR};
use crate::error::{IrisError, Result};
use wfiris_image::{Circle, GreyImage};

/// ISO/IEC 29794-6:2015 quality of one frame; percentages are 0–100, higher is better except where noted.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct IsoQuality {
    /// Share of the iris annulus (between pupil and limbus circles) not hidden by eyelids, lashes, reflections or
    /// the frame's edge (6.2.1).
    pub usable_iris_area_pct: f32,
    /// 100·(S − I)/(S + I − 2P), medians of sclera, iris and pupil grey levels (6.2.2).
    pub iris_sclera_contrast_pct: f32,
    /// 100·W/(0.75 + W), Weber ratio W = (I − P)/(20 + P) on 8-bit levels (6.2.3).
    pub iris_pupil_contrast_pct: f32,
    /// 100·(1 − RMS of harmonics 1–16 of the measured pupil boundary radius / its mean) (6.2.4).
    pub pupil_boundary_circularity_pct: f32,
    /// Entropy of the usable iris pixels' 256-level histogram, bits (6.2.5).
    pub grey_scale_utilisation_bits: f32,
    /// The limbus circle's radius (6.2.6).
    pub iris_radius_px: f32,
    /// 100·pupil radius / iris radius (6.2.7; neither high nor low is better).
    pub pupil_iris_ratio_pct: f32,
    /// 100·(1 − distance between pupil and iris centres / iris radius), at least 0 (6.2.8).
    pub iris_pupil_concentricity_pct: f32,
    /// 100·min(1, left/0.6R, right/0.6R, top/0.2R, bottom/0.2R) of the iris' margins to the frame (6.2.9).
    pub margin_adequacy_pct: f32,
    /// 100·p²/(p² + c²), p the power of the 9×9 sharpness kernel's response, c = 180 000 (6.2.10).
    pub sharpness_pct: f32,
    /// The kernel's power p that `sharpness_pct` is computed from (not a metric of the standard: it keeps falling
    /// with blur after the percentage has left 100 %, so through-focus curves show it too).
    pub sharpness_power: f64,
    /// The 2015 edition defines no motion-blur metric among its single-image metrics: always `None`.
    pub motion_blur: Option<f32>,
}

/// The sharpness kernel of 6.2.10 (9×9, zero sum; as restated in MITRE's biqt-iris, `ISOSharpness`).
pub const SHARPNESS_KERNEL: [[i32; 9]; 9] = [
    [0, 1, 1, 2, 2, 2, 1, 1, 0],
    [1, 2, 4, 5, 5, 5, 4, 2, 1],
    [1, 4, 5, 3, 0, 3, 5, 4, 1],
    [2, 5, 3, -12, -24, -12, 3, 5, 2],
    [2, 5, 0, -24, -40, -24, 0, 5, 2],
    [2, 5, 3, -12, -24, -12, 3, 5, 2],
    [1, 4, 5, 3, 0, 3, 5, 4, 1],
    [1, 2, 4, 5, 5, 5, 4, 2, 1],
    [0, 1, 1, 2, 2, 2, 1, 1, 0],
];

/// The kernel is applied at every `SHARPNESS_STRIDE_PX`-th row and column (6.2.10, as restated in biqt-iris).
pub const SHARPNESS_STRIDE_PX: usize = 4;

/// The sharpness' half-power constant c: a power of c scores 50 % (6.2.10; the value restated in biqt-iris).
pub const SHARPNESS_C: f64 = 180_000.0;

/// Rays cast from the pupil centre to measure its boundary for circularity (6.2.4).
pub const CIRCULARITY_RAYS: usize = 128;

/// Fourier harmonics of the boundary radius counted as departure from a circle (6.2.4; 16, as in biqt-iris).
pub const CIRCULARITY_HARMONICS: usize = 16;

/// Horizontal and vertical margins, as fractions of the iris radius, that score 100 % (6.2.9; 0.6 and 0.2 as
/// restated in biqt-iris).
pub const MARGIN_HORIZONTAL_FRAC: f32 = 0.6;
pub const MARGIN_VERTICAL_FRAC: f32 = 0.2;

/// A sample in [0, 1] as an 8-bit grey level.
#[inline]
fn level8(v: f32) -> f32 {
    v.clamp(0.0, 1.0) * 255.0
}

/// The median of `v` (the mean of the middle two for an even count); `None` when empty.
fn median(v: &mut [f32]) -> Option<f32> {
    let n = v.len();
    if n == 0 {
        return None;
    }
    let (_, &mut hi, _) = v.select_nth_unstable_by(n / 2, f32::total_cmp);
    if n % 2 == 1 {
        return Some(hi);
    }
    let lo = v[..n / 2].iter().copied().fold(f32::NEG_INFINITY, f32::max);
    Some(0.5 * (lo + hi))
}

fn check_circle(c: Circle, name: &str, limit_px: f32) -> Result<()> {
    if c.x.is_finite() && c.y.is_finite() && c.r.is_finite() && c.r > 0.0 && c.r <= limit_px {
        let far = c.x.abs().max(c.y.abs());
        if far <= 2.0 * limit_px {
            return Ok(());
        }
    }
    Err(IrisError::param(
        name,
        format!(
            "a circle of finite centre near the image and radius in (0, {limit_px}] px expected, got \
             ({}, {}) r {}",
            c.x, c.y, c.r
        ),
    ))
}

/// Whether (x, y) lies between the eyelids (an absent lid hides nothing).
#[inline]
fn between_lids(seg: &Segmentation, x: f32, y: f32) -> bool {
    let above_lower = match seg.lower_lid {
        Some(lid) => y <= lid.y_at(x),
        None => true,
    };
    let below_upper = match seg.upper_lid {
        Some(lid) => y >= lid.y_at(x),
        None => true,
    };
    above_lower && below_upper
}

/// ISO/IEC 29794-6:2015 quality of `img` segmented as `seg` (its circles, eyelids and noise mask). Refuses a
/// segmentation that is not of this image (another width, a mask of another size) or whose circles are not
/// finite, positive and of at most the image's width plus height.
pub fn iso_quality(img: &GreyImage, seg: &Segmentation) -> Result<IsoQuality> {
    let (w, h) = (img.width(), img.height());
    if seg.width != w || seg.noise.len() != w * h {
        return Err(IrisError::param(
            "segmentation",
            format!(
                "not of this {w}×{h} image (width {}, noise mask of {} pixels)",
                seg.width,
                seg.noise.len()
            ),
        ));
    }
    let limit_px = (w + h) as f32;
    check_circle(seg.pupil, "segmentation.pupil", limit_px)?;
    check_circle(seg.limbus, "segmentation.limbus", limit_px)?;
    let regions = Regions::measure(img, seg);
    let (pupil, limbus) = (seg.pupil, seg.limbus);
    let (mut pupil_px, mut iris_px, mut sclera_px) = (regions.pupil, regions.iris, regions.sclera);
    let p = median(&mut pupil_px);
    let i = median(&mut iris_px);
    let s = median(&mut sclera_px);
    let centre_offset_px = ((pupil.x - limbus.x).powi(2) + (pupil.y - limbus.y).powi(2)).sqrt();
    let power = sharpness_power(img);
    Ok(IsoQuality {
        usable_iris_area_pct: 100.0 * regions.usable as f32 / regions.annulus.max(1) as f32,
        iris_sclera_contrast_pct: match (s, i, p) {
            (Some(s), Some(i), Some(p)) => iris_sclera_contrast_pct(s, i, p),
            _ => 0.0,
        },
        iris_pupil_contrast_pct: match (i, p) {
            (Some(i), Some(p)) => iris_pupil_contrast_pct(i, p),
            _ => 0.0,
        },
        pupil_boundary_circularity_pct: match (i, p) {
            (Some(i), Some(p)) => pupil_boundary_circularity_pct(img, seg, 0.5 * (i + p)),
            _ => 0.0,
        },
        grey_scale_utilisation_bits: entropy_bits(&regions.histogram),
        iris_radius_px: limbus.r,
        pupil_iris_ratio_pct: 100.0 * pupil.r / limbus.r,
        iris_pupil_concentricity_pct: 100.0 * (1.0 - centre_offset_px / limbus.r).max(0.0),
        margin_adequacy_pct: margin_adequacy_pct(limbus, w, h),
        sharpness_pct: sharpness_pct(power),
        sharpness_power: power,
        motion_blur: None,
    })
}

/// 6.2.2: 100·(S − I)/(S + I − 2P), in [0, 100]; 0 when S + I − 2P ≤ 0 (no contrast to measure).
pub fn iris_sclera_contrast_pct(sclera: f32, iris: f32, pupil: f32) -> f32 {
    let d = sclera + iris - 2.0 * pupil;
    if d > 0.0 {
        (100.0 * (sclera - iris) / d).clamp(0.0, 100.0)
    } else {
        0.0
    }
}

/// 6.2.3: 100·W/(0.75 + W), W = (I − P)/(20 + P) on 8-bit levels; 0 when the pupil is not darker than the iris.
pub fn iris_pupil_contrast_pct(iris: f32, pupil: f32) -> f32 {
    let weber = ((iris - pupil) / (20.0 + pupil)).max(0.0);
    100.0 * weber / (0.75 + weber)
}

/// 6.2.9: the iris' smallest margin to the frame's edges (pixel centres at integers, edges at −0.5 and
/// side − 0.5), each as a fraction of the margin that scores 100 %, times 100, in [0, 100].
pub fn margin_adequacy_pct(limbus: Circle, width_px: usize, height_px: usize) -> f32 {
    let r = limbus.r;
    let left = (limbus.x + 0.5 - r) / (MARGIN_HORIZONTAL_FRAC * r);
    let right = (width_px as f32 - 0.5 - limbus.x - r) / (MARGIN_HORIZONTAL_FRAC * r);
    let top = (limbus.y + 0.5 - r) / (MARGIN_VERTICAL_FRAC * r);
    let bottom = (height_px as f32 - 0.5 - limbus.y - r) / (MARGIN_VERTICAL_FRAC * r);
    100.0 * left.min(right).min(top).min(bottom).clamp(0.0, 1.0)
}

/// 6.2.10: the power p of the sharpness kernel's response — Σ response² over every fourth row and column where
/// the kernel fits, divided by the frame's pixel count — on 8-bit levels. Each response is squared on its own
/// (biqt-iris squares row sums of responses instead).
pub fn sharpness_power(img: &GreyImage) -> f64 {
    let (w, h) = (img.width(), img.height());
    if w < 9 || h < 9 {
        return 0.0;
    }
    let data = img.data();
    let mut ss = 0.0f64;
    for y in (4..h - 4).step_by(SHARPNESS_STRIDE_PX) {
        for x in (4..w - 4).step_by(SHARPNESS_STRIDE_PX) {
            let mut response = 0.0f32;
            for (ky, row) in SHARPNESS_KERNEL.iter().enumerate() {
                let line = &data[(y + ky - 4) * w + x - 4..(y + ky - 4) * w + x + 5];
                for (&k, &v) in row.iter().zip(line) {
                    response += k as f32 * level8(v);
                }
            }
            ss += (response as f64).powi(2);
        }
    }
    ss / (w * h) as f64
}

/// 6.2.10: 100·p²/(p² + c²) for a kernel power p ([`sharpness_power`]).
pub fn sharpness_pct(power: f64) -> f32 {
    let p2 = power * power;
    (100.0 * p2 / (p2 + SHARPNESS_C * SHARPNESS_C)) as f32
}

/// 6.2.5: −Σ pᵢ log₂ pᵢ over a histogram's non-empty bins, bits.
fn entropy_bits(histogram: &[u32; 256]) -> f32 {
    let n: u64 = histogram.iter().map(|&c| c as u64).sum();
    if n == 0 {
        return 0.0;
    }
    let bits: f64 = histogram
        .iter()
        .filter(|&&c| c > 0)
        .map(|&c| {
            let p = c as f64 / n as f64;
            -p * p.log2()
        })
        .sum();
    bits as f32
}

/// The pixels each metric reads, gathered in one pass over the iris' neighbourhood.
struct Regions {
    /// Pixel centres inside the annulus, in the frame or not.
    annulus: usize,
    /// Of those, in the frame and usable ([`Segmentation::usable`]).
    usable: usize,
    /// 8-bit histogram of the usable annulus (for grey-scale utilisation).
    histogram: [u32; 256],
    /// 8-bit levels: the pupil within 0.8 of its radius, between the lids, not a reflection.
    pupil: Vec<f32>,
    /// The usable iris between 1.1 pupil radii (from the pupil centre) and 0.9 iris radii (from the iris centre).
    iris: Vec<f32>,
    /// The sclera between 1.1 and 1.2 iris radii, within 30° of horizontal, between the lids.
    sclera: Vec<f32>,
}

impl Regions {
    fn measure(img: &GreyImage, seg: &Segmentation) -> Regions {
        let (w, h) = (img.width() as i64, img.height() as i64);
        let (pupil, limbus) = (seg.pupil, seg.limbus);
        // The lattice box holding the sclera ring and the pupil core; out-of-frame points count for the annulus only.
        let reach = 1.2 * limbus.r;
        let x0 = (limbus.x - reach).min(pupil.x - pupil.r).floor() as i64;
        let x1 = (limbus.x + reach).max(pupil.x + pupil.r).ceil() as i64;
        let y0 = (limbus.y - reach).min(pupil.y - pupil.r).floor() as i64;
        let y1 = (limbus.y + reach).max(pupil.y + pupil.r).ceil() as i64;
        let (rl2, rp2) = (limbus.r.powi(2), pupil.r.powi(2));
        let (core2, guard_in2, guard_out2) = (
            (0.8 * pupil.r).powi(2),
            (1.1 * pupil.r).powi(2),
            (0.9 * limbus.r).powi(2),
        );
        let (sclera_in2, sclera_out2) = ((1.1 * limbus.r).powi(2), (1.2 * limbus.r).powi(2));
        let tan30 = (30f32).to_radians().tan();
        let mut r = Regions {
            annulus: 0,
            usable: 0,
            histogram: [0; 256],
            pupil: Vec::new(),
            iris: Vec::new(),
            sclera: Vec::new(),
        };
        for y in y0..=y1 {
            let fy = y as f32;
            let row_in_frame = (0..h).contains(&y);
            for x in x0..=x1 {
                let fx = x as f32;
                let dl2 = (fx - limbus.x).powi(2) + (fy - limbus.y).powi(2);
                let dp2 = (fx - pupil.x).powi(2) + (fy - pupil.y).powi(2);
                let in_annulus = dl2 < rl2 && dp2 >= rp2;
                r.annulus += in_annulus as usize;
                if !(row_in_frame && (0..w).contains(&x)) {
                    continue;
                }
                let v8 = level8(img.at(x as usize, y as usize));
                if in_annulus {
                    if seg.usable(fx, fy) {
                        r.usable += 1;
                        r.histogram[v8.round() as usize] += 1;
                        if dp2 >= guard_in2 && dl2 <= guard_out2 {
                            r.iris.push(v8);
                        }
                    }
                } else if dp2 <= core2 {
                    let flags = seg.noise[y as usize * w as usize + x as usize];
                    if flags & (MASK_SPECULAR | MASK_OUTSIDE) == 0 && between_lids(seg, fx, fy) {
                        r.pupil.push(v8);
                    }
                } else if dl2 >= sclera_in2
                    && dl2 <= sclera_out2
                    && (fy - limbus.y).abs() <= tan30 * (fx - limbus.x).abs()
                    && between_lids(seg, fx, fy)
                    && seg.noise[y as usize * w as usize + x as usize] & MASK_OUTSIDE == 0
                {
                    r.sclera.push(v8);
                }
            }
        }
        r
    }
}

/// 6.2.4: casts [`CIRCULARITY_RAYS`] rays from the pupil centre and takes, on each, the radius where the image
/// (bilinear, 8-bit) first rises through `threshold` (midway between the pupil's and the iris' medians), searched
/// from 0.5 to 1.5 pupil radii and not past half way to the limbus. A ray with no crossing, or whose crossing is
/// outside the lids or on a reflection, takes the mean of the others. The score is 100·(1 − σ/C₀) with
/// C_k = (1/N)·Σₙ r_n·e^(−2πikn/N) and σ = √(2·Σ_{k=1}^{16} |C_k|²) (the RMS of those harmonics), at least 0;
/// 0 when no ray finds the boundary.
fn pupil_boundary_circularity_pct(img: &GreyImage, seg: &Segmentation, threshold: f32) -> f32 {
    let (pupil, limbus) = (seg.pupil, seg.limbus);
    let step_px = 0.25f32;
    let mut radii = [f32::NAN; CIRCULARITY_RAYS];
    for (n, radius) in radii.iter_mut().enumerate() {
        let theta = std::f32::consts::TAU * n as f32 / CIRCULARITY_RAYS as f32;
        let (ux, uy) = (theta.cos(), theta.sin());
        // Distance along the ray to the limbus: |p + t·u − l| = R.
        let (ox, oy) = (pupil.x - limbus.x, pupil.y - limbus.y);
        let b = ux * ox + uy * oy;
        let disc = b * b - (ox * ox + oy * oy - limbus.r * limbus.r);
        let to_limbus = if disc > 0.0 { -b + disc.sqrt() } else { 0.0 };
        let (r0, r1) = (
            0.5 * pupil.r,
            (1.5 * pupil.r).min(0.5 * (pupil.r + to_limbus)),
        );
        let at = |t: f32| img.sample(pupil.x + t * ux, pupil.y + t * uy).map(level8);
        let Some(mut prev) = at(r0) else { continue };
        if prev >= threshold {
            continue;
        }
        let mut t = r0;
        while t + step_px <= r1 {
            let Some(cur) = at(t + step_px) else { break };
            if cur >= threshold {
                let r = t + step_px * (threshold - prev) / (cur - prev);
                let (x, y) = (pupil.x + r * ux, pupil.y + r * uy);
                let (xi, yi) = ((x + 0.5) as usize, (y + 0.5) as usize);
                let specular = seg
                    .noise
                    .get(yi * seg.width + xi)
                    .is_some_and(|&f| f & (MASK_SPECULAR | MASK_OUTSIDE) != 0);
                if between_lids(seg, x, y) && !specular {
                    *radius = r;
                }
                break;
            }
            prev = cur;
            t += step_px;
        }
    }
    let valid: Vec<f32> = radii.iter().copied().filter(|r| r.is_finite()).collect();
    if valid.is_empty() {
        return 0.0;
    }
    let mean = valid.iter().sum::<f32>() / valid.len() as f32;
    let radii: Vec<f64> = radii
        .iter()
        .map(|&r| if r.is_finite() { r as f64 } else { mean as f64 })
        .collect();
    circularity_pct(&radii)
}

/// 100·(1 − √(2·Σ_{k=1}^{16} |C_k|²)/C₀), at least 0, of boundary radii `radii` at equally spaced angles.
pub fn circularity_pct(radii: &[f64]) -> f32 {
    let n = radii.len();
    if n == 0 {
        return 0.0;
    }
    let coefficient = |k: usize| {
        let (mut re, mut im) = (0.0f64, 0.0f64);
        for (j, &r) in radii.iter().enumerate() {
            let phi = std::f64::consts::TAU * (k * j) as f64 / n as f64;
            re += r * phi.cos();
            im -= r * phi.sin();
        }
        (re / n as f64, im / n as f64)
    };
    let c0 = coefficient(0).0;
    if c0 <= 0.0 {
        return 0.0;
    }
    let harmonics = CIRCULARITY_HARMONICS.min((n - 1) / 2);
    let power: f64 = (1..=harmonics)
        .map(|k| {
            let (re, im) = coefficient(k);
            re * re + im * im
        })
        .sum();
    (100.0 * (1.0 - (2.0 * power).sqrt() / c0)).max(0.0) as f32
}
