//! How blurred the eye is: the width of the pupil's edge, measured on the mean radial profile around a first
//! estimate of the pupil. Every later stage searches at a scale matched to it (coarse-to-fine).

use wfiris_image::{Circle, GreyImage};

/// A Gaussian-blurred step rises from 25 % to 75 % of its height over 2·0.6745·σ = 1.349 σ (the normal quartiles).
const QUARTILE_SPAN_SIGMAS: f32 = 1.349;

/// Directions the radial profile averages over.
const DIRECTIONS: usize = 72;

/// Radius spacing of the profile, px.
const DR_PX: f32 = 0.5;

/// The edge blur of the pupil boundary, σ of the Gaussian that would blur a step as much, full-resolution px:
/// the 25–75 % rise of the mean radial profile around `pupil` divided by [`QUARTILE_SPAN_SIGMAS`]. The rise runs from
/// the darkest level inside to the brightest before the profile stops rising ([`PupilRise`]); the profile is the
/// median over directions. `None` when the profile has no rise (no dark disc there).
pub(super) fn edge_sigma_px(img: &GreyImage, pupil: Circle) -> Option<f32> {
    let mut profile = RadialProfile::new(img, pupil);
    let rise = PupilRise::of(&mut profile, pupil.r)?;
    let profile = &profile.samples;
    let (k_lo, lo) = (rise.k_lo, profile[rise.k_lo]);
    let (k_hi, hi) = profile[k_lo..=rise.k_end]
        .iter()
        .copied()
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(k, v)| (k + k_lo, v))?;
    if hi - lo < 0.02 || k_hi <= k_lo {
        return None;
    }
    let crossing = |frac: f32| {
        let level = lo + frac * (hi - lo);
        (k_lo..k_hi).find_map(|k| {
            let (a, b) = (profile[k], profile[k + 1]);
            (a < level && b >= level).then(|| (k as f32 + (level - a) / (b - a)) * DR_PX)
        })
    };
    let (q1, q3) = (crossing(0.25)?, crossing(0.75)?);
    Some(((q3 - q1) / QUARTILE_SPAN_SIGMAS).max(0.0))
}

/// Where the pupil's blurred edge has risen to the iris' level around `pupil`, px from its centre: the end of the
/// rise in the radial profile ([`PupilRise`]). `None` when the profile has no rise.
pub(super) fn rise_end_px(img: &GreyImage, pupil: Circle) -> Option<f32> {
    let mut profile = RadialProfile::new(img, pupil);
    PupilRise::of(&mut profile, pupil.r).map(|rise| rise.k_end as f32 * DR_PX)
}

/// The median over [`DIRECTIONS`] of the image along rays from a circle's centre, every [`DR_PX`] out to
/// [`PROFILE_REACH_RADII`] radii or until fewer than half the rays are inside the image; sampled outwards only as
/// far as it is read (a sharp pupil's rise ends soon past its edge).
struct RadialProfile<'a> {
    img: &'a GreyImage,
    centre: (f32, f32),
    dirs: Vec<(f32, f32)>,
    values: Vec<f32>,
    samples: Vec<f32>,
    reach: usize,
    ended: bool,
}

impl<'a> RadialProfile<'a> {
    fn new(img: &'a GreyImage, c: Circle) -> Self {
        Self {
            img,
            centre: (c.x, c.y),
            dirs: full_circle(DIRECTIONS),
            values: Vec::with_capacity(DIRECTIONS),
            samples: Vec::new(),
            reach: (PROFILE_REACH_RADII * c.r / DR_PX) as usize + 1,
            ended: false,
        }
    }

    /// Sample `k`, `None` past the profile's end.
    fn at(&mut self, k: usize) -> Option<f32> {
        while self.samples.len() <= k && !self.ended {
            let k = self.samples.len();
            if k >= self.reach {
                self.ended = true;
                break;
            }
            let r = k as f32 * DR_PX;
            let (cx, cy) = self.centre;
            self.values.clear();
            let img = self.img;
            self.values.extend(
                self.dirs
                    .iter()
                    .filter_map(|&(dx, dy)| img.sample(cx + r * dx, cy + r * dy)),
            );
            if self.values.len() < DIRECTIONS / 2 {
                self.ended = true;
                break;
            }
            // The median over directions: a specular spot or the lashes crossing a few of them do not widen it.
            let mid = self.values.len() / 2;
            let median = *self.values.select_nth_unstable_by(mid, f32::total_cmp).1;
            self.samples.push(median);
        }
        self.samples.get(k).copied()
    }

    /// The slope over ±1 px at sample `k` (which exists): the samples 2 beyond and 2 before, or the last one.
    fn slope(&mut self, k: usize) -> f32 {
        let ahead = match self.at(k + 2) {
            Some(v) => v,
            None => *self.samples.last().expect("sample k exists"),
        };
        ahead - self.samples[k.saturating_sub(2)]
    }
}

/// The pupil's edge in a radial profile (samples [`DR_PX`] apart): the darkest sample inside the pupil's radius,
/// the edge as the first peak of the slope (over ±1 px) beyond it that reaches half the steepest slope within two
/// radii (the limbus, further out, may be steeper), and the rise's end, the slope's first minimum below half that
/// peak: the iris' plateau, before the limbus rises.
struct PupilRise {
    k_lo: usize,
    k_end: usize,
}

impl PupilRise {
    fn of(p: &mut RadialProfile, pupil_r: f32) -> Option<Self> {
        let inner_end = (pupil_r / DR_PX) as usize;
        p.at(inner_end + 2)?;
        let (k_lo, _) = p.samples[..=inner_end]
            .iter()
            .copied()
            .enumerate()
            .min_by(|a, b| a.1.total_cmp(&b.1))?;
        let two_radii = (2.0 * pupil_r / DR_PX) as usize;
        let mut steepest = 0.0f32;
        let mut k = k_lo;
        while k < two_radii && p.at(k).is_some() {
            steepest = steepest.max(p.slope(k));
            k += 1;
        }
        if steepest <= 0.0 {
            return None;
        }
        // The first sample from `from` on where `test(slope here, slope at the next sample or None at the end)`.
        let first =
            |p: &mut RadialProfile, from: usize, test: &dyn Fn(f32, Option<f32>) -> bool| {
                let mut k = from;
                while p.at(k).is_some() {
                    let here = p.slope(k);
                    let next = p.at(k + 1).is_some().then(|| p.slope(k + 1));
                    if test(here, next) {
                        return Some(k);
                    }
                    k += 1;
                }
                None
            };
        let k_peak = first(p, k_lo, &|s, next| {
            s >= 0.5 * steepest && next.is_none_or(|n| n <= s)
        })?;
        let peak = p.slope(k_peak);
        let k_end = first(p, k_peak + 1, &|s, next| {
            s < 0.5 * peak && next.is_none_or(|n| n >= s)
        })
        .unwrap_or(p.samples.len() - 1);
        Some(Self { k_lo, k_end })
    }
}

/// How far the blur's radial profile reaches, in radii of the pupil it is measured around: far enough past a first
/// estimate half the pupil's size for the rise to end inside it; the rise's end, not the reach, bounds it before the
/// limbus.
const PROFILE_REACH_RADII: f32 = 3.0;

/// Edges blurred beyond this (σ, full-resolution px) are searched at the blur's scale; sharper ones as before.
pub(super) const BLURRED_ABOVE_PX: f32 = 3.0;

/// The scale the boundaries are searched at: the edge blur of the pupil when it is above [`BLURRED_ABOVE_PX`].
#[derive(Debug, Clone, Copy)]
pub(super) struct SearchScale {
    /// The measured edge blur, σ px (`None` if it could not be measured).
    pub edge_blur_px: Option<f32>,
}

impl SearchScale {
    /// The sharp scale, whatever the blur.
    pub const SHARP: SearchScale = SearchScale { edge_blur_px: None };

    /// The blur σ, px, when it is large enough to change the search; `None` for a sharp image.
    pub fn blurred_px(&self) -> Option<f32> {
        self.edge_blur_px.filter(|&b| b > BLURRED_ABOVE_PX)
    }

    /// σ of the operator's derivative smoothing, px: the edge blur (matched filter), or `sharp_px`.
    pub fn smoothing_px(&self, sharp_px: f32) -> f32 {
        self.blurred_px().map_or(sharp_px, |b| b.max(sharp_px))
    }

    /// The operator's step as it would be at the sharp scale: a Gaussian-blurred step of height A gives a smoothed
    /// derivative A / √(2π(σ_b² + σ_s²)), so the step times √(σ_b² + σ_s²) / √2 (σ_b = σ_s = 1 px at the sharp
    /// scale) is independent of the blur.
    pub fn sharp_equivalent_step(&self, step: f32) -> f32 {
        match self.blurred_px() {
            Some(b) => {
                step * (b * b + self.smoothing_px(1.0).powi(2)).sqrt() / std::f32::consts::SQRT_2
            }
            None => step,
        }
    }
}

/// The radius of a blurred circular edge around `c` from the darkness it holds: with M(r) the mean profile
/// normalised from its level at `r_a` (inside, 0) to its level at `r_b` (outside, 1), R² = r_a² + 2∫(1 − M) r dr over
/// [r_a, r_b] — exact for any circularly symmetric blur narrower than the window, since blurring moves intensity but
/// does not create it (the peak of the derivative moves outwards by ≈ σ²/2R and more for a defocus disc). `dirs`
/// are the directions sampled (unit vectors); `None` if the window leaves the image or has no step.
pub(super) fn area_radius_px(
    img: &GreyImage,
    c: Circle,
    (r_a, r_b): (f32, f32),
    dirs: &[(f32, f32)],
    level_span_px: f32,
) -> Option<f32> {
    let median_at = |r: f32| -> Option<f32> {
        let mut v: Vec<f32> = dirs
            .iter()
            .filter_map(|&(dx, dy)| img.sample(c.x + r * dx, c.y + r * dy))
            .collect();
        if v.len() < dirs.len() * 9 / 10 {
            return None;
        }
        // The median over directions: a specular spot or a lash crossing a few of them does not move it.
        let mid = v.len() / 2;
        let (_, m, _) = v.select_nth_unstable_by(mid, |a, b| a.total_cmp(b));
        Some(*m)
    };
    let r_a = r_a.max(0.0);
    let levels = |from: f32, to: f32| -> Option<f32> {
        let n = 4;
        let mut s = 0.0;
        for i in 0..n {
            s += median_at(from + (to - from) * (i as f32 + 0.5) / n as f32)?;
        }
        Some(s / n as f32)
    };
    let lo = levels((r_a - level_span_px).max(0.0), r_a)?;
    let hi = levels(r_b, r_b + level_span_px)?;
    if hi - lo < 0.01 {
        return None;
    }
    let n = ((r_b - r_a) / DR_PX).ceil().max(2.0) as usize;
    let dr = (r_b - r_a) / n as f32;
    let mut acc = 0.0f32;
    for i in 0..n {
        let r = r_a + (i as f32 + 0.5) * dr;
        let m = ((median_at(r)? - lo) / (hi - lo)).clamp(0.0, 1.0);
        acc += (1.0 - m) * r * dr;
    }
    Some((r_a * r_a + 2.0 * acc).sqrt())
}

/// `n` unit directions over the full circle.
pub(super) fn full_circle(n: usize) -> Vec<(f32, f32)> {
    (0..n)
        .map(|i| {
            let t = (i as f32 + 0.5) / n as f32 * std::f32::consts::TAU;
            (t.cos(), t.sin())
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A dark disc of radius 40 px on a grey ground, blurred by a Gaussian of σ px.
    fn blurred_disc(sigma: f32) -> GreyImage {
        blurred_eye(sigma, 40.0, None)
    }

    /// A dark pupil of radius `pupil_r` px (0.1) in an iris (0.5), optionally inside a limbus of radius `limbus_r`
    /// with a brighter sclera (0.9) beyond it, centred in a 300 × 300 image, blurred by a Gaussian of σ px.
    fn blurred_eye(sigma: f32, pupil_r: f32, limbus_r: Option<f32>) -> GreyImage {
        let (w, h) = (300, 300);
        let mut data = vec![0.0f32; w * h];
        for y in 0..h {
            for x in 0..w {
                let r = ((x as f32 - 150.0).powi(2) + (y as f32 - 150.0).powi(2)).sqrt();
                data[y * w + x] = if r < pupil_r {
                    0.1
                } else if limbus_r.is_some_and(|l| r >= l) {
                    0.9
                } else {
                    0.5
                };
            }
        }
        let img = GreyImage::new(w, h, data).unwrap();
        if sigma > 0.0 {
            img.blurred(sigma)
        } else {
            img
        }
    }

    #[test]
    fn the_edge_blur_of_a_gaussian_blurred_disc_is_its_sigma() {
        let c = Circle {
            x: 150.0,
            y: 150.0,
            r: 40.0,
        };
        for sigma in [2.0f32, 4.0, 8.0] {
            let got = edge_sigma_px(&blurred_disc(sigma), c).unwrap();
            // The pixel step itself adds ≈ 1/√12 px in quadrature; the disc's curvature a little more.
            let expected = (sigma * sigma + 1.0 / 12.0).sqrt();
            assert!(
                (got - expected).abs() < 0.1 * expected + 0.2,
                "σ {sigma}: measured {got}"
            );
        }
        assert!(edge_sigma_px(&blurred_disc(0.0), c).unwrap() < 1.0);
    }

    #[test]
    fn the_area_radius_of_a_blurred_disc_is_its_radius_where_the_steepest_circle_is_not() {
        let c = Circle {
            x: 150.0,
            y: 150.0,
            r: 40.0,
        };
        let dirs = full_circle(72);
        for sigma in [1.0f32, 6.0, 12.0] {
            let img = blurred_disc(sigma);
            let r = area_radius_px(
                &img,
                c,
                (40.0 - 3.0 * sigma, 40.0 + 3.0 * sigma),
                &dirs,
                2.0,
            )
            .unwrap();
            assert!((r - 40.0).abs() < 0.3, "σ {sigma}: {r}");
        }
    }

    /// The rise ends at the iris' level, not at the brighter sclera beyond a limbus 1.9 pupil radii out (a large
    /// pupil's, 3.6 σ past its edge at σ = 14 px), and a first estimate half the pupil's radius still sees the whole
    /// rise.
    #[test]
    fn the_edge_blur_is_the_pupils_with_a_limbus_near_it_and_from_a_small_first_estimate() {
        for sigma in [4.0f32, 8.0, 14.0] {
            let expected = (sigma * sigma + 1.0 / 12.0).sqrt();
            let near_limbus = blurred_eye(sigma, 55.0, Some(105.0));
            let at = |r: f32| Circle {
                x: 150.0,
                y: 150.0,
                r,
            };
            let got = edge_sigma_px(&near_limbus, at(55.0)).unwrap();
            assert!(
                (got - expected).abs() < 0.1 * expected + 0.2,
                "σ {sigma}, limbus 1.9 radii out: measured {got}"
            );
            let end = rise_end_px(&near_limbus, at(55.0)).unwrap();
            assert!(
                end > 55.0 + sigma && end < 105.0,
                "σ {sigma}: rise ends at {end}"
            );
            let small = blurred_eye(sigma, 33.0, Some(105.0));
            let got = edge_sigma_px(&small, at(17.0)).unwrap();
            assert!(
                (got - expected).abs() < 0.15 * expected + 0.2,
                "σ {sigma}, estimate of half the radius: measured {got}"
            );
        }
    }

    #[test]
    fn a_flat_image_has_no_edge() {
        let img = GreyImage::filled(100, 100, 0.4);
        let c = Circle {
            x: 50.0,
            y: 50.0,
            r: 20.0,
        };
        assert!(edge_sigma_px(&img, c).is_none());
    }
}
