//! The corneal reflection in a masked camera's raw frame, taken out before decoding.
//!
//! The reflection of the illuminator is a point of light some 10⁴ times brighter than the iris
//! (docs/simulation.md, "The corneal reflection"). A mask spreads it along its PSF and the sensor clips the core, and
//! a linear decoding filter cannot undo clipped light: it turns the clipped spot into a cross and a dark wedge that
//! mislead both the distance estimate and segmentation. A [`ReflectionModel`] fits the reflection as flux × the
//! camera's pixel-level PSF. It picks the flux, and the sub-pixel position, whose predicted clipped area best matches
//! the frame's saturated pixels. It then subtracts the fit and gives the saturated pixels the local background, so
//! the decoder sees the scene without the reflection. It reads nothing but the frame and the camera's PSF.

use rayon::prelude::*;
use wfiris_image::GreyImage;
use wfiris_optics::{Camera, Psf, PsfEngine};

/// A pixel at or above this (white = 1, the ADC's top code as read) is clipped: half a 10-bit ADC's step below 1.
pub const SATURATED: f32 = 0.9995;
/// The least overlap of predicted and observed clipped pixels for a fit to be taken (the tests see 0.75–0.85).
const MIN_OVERLAP: f64 = 0.5;
/// Clipped regions this close to the largest (px, Chebyshev) are pieces of the same reflection.
const FRAGMENT_GAP_PX: usize = 3;
/// Fewest saturated pixels taken for a reflection: a lone clipped pixel is left as it is.
const MIN_SATURATED_PX: usize = 3;
/// The ring around the saturated pixels whose darker tail gives the background under the reflection, px.
const RING_PX: (usize, usize) = (6, 12);
/// The ring's quantile taken as that background (the reflection sits in the dark pupil; its unclipped arms brighten
/// part of the ring).
const BACKGROUND_QUANTILE: f64 = 0.1;

/// Most distances a [`ReflectionModel`] holds the PSF of: every one of the default design range (18–28 in by
/// 0.5 in, 21). With 8 of them, 1.5 in apart, the fit often took the PSF of another distance, whose clipped L has
/// another shape, and left more of the reflection in the frame (`reflection_residual` example, docs/simulation.md).
pub const MAX_DISTANCES: usize = 24;

/// The camera's pixel-level PSFs at several distances, each at every sub-pixel phase of its chief ray.
#[derive(Debug, Clone)]
pub struct ReflectionModel {
    side: usize,
    /// Per distance and phase: the kernel (`side`² taps, chief ray in pixel `side/2` offset by the phase) and its
    /// taps sorted from the largest down.
    kernels: Vec<(Vec<f32>, Vec<f32>)>,
}

/// Where and how bright a fitted reflection is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FittedReflection {
    /// The kernel's corner in the frame, px (it may lie outside).
    pub origin: (isize, isize),
    /// The fitted kernel's index (distance × phase).
    pub phase: usize,
    /// Flux, in white × pixels.
    pub flux: f64,
    /// The background under it (white = 1).
    pub background: f32,
    /// Intersection over union of the predicted and the observed saturated pixels.
    pub overlap: f64,
    /// The clipped pixels taken for the reflection: the largest 8-connected region of them and its pieces nearby
    /// (bright skin that clips elsewhere in the frame is not the reflection).
    pub region: usize,
}

impl ReflectionModel {
    /// The model of `camera` at `distances_mm` (at most [`MAX_DISTANCES`] of them, evenly picked: the PSF the fit
    /// tries), from `engine`'s PSFs sampled at pitch/`subpixels`, each cropped to the square holding 99.5 % of its
    /// energy.
    pub fn new(
        camera: &Camera,
        engine: &PsfEngine,
        distances_mm: &[f64],
        subpixels: usize,
    ) -> wfiris_optics::Result<Self> {
        let k = subpixels.max(1);
        let active = wfiris_capture::edge::active_subpixels(camera, k);
        let picked = spread_evenly(distances_mm, MAX_DISTANCES);
        // Each distance's PSF and kernels on its own thread (the engine's buffers are per thread); the order kept.
        let psfs = picked
            .par_iter()
            .map(|&d| {
                let psf = engine.psf_checked(&camera.pupil_phase(d)?)?;
                let window = psf.energy_window(0.995);
                Ok(psf.crop(window))
            })
            .collect::<wfiris_optics::Result<Vec<_>>>()?;
        let side = (psfs.iter().map(|p| p.size()).max().unwrap_or(1) / k + 3) | 1;
        let kernels = psfs
            .par_iter()
            .flat_map_iter(|psf| {
                (0..k * k).map(move |i| {
                    let kernel = pixel_kernel(psf, k, active, (i % k, i / k), side);
                    let mut sorted = kernel.clone();
                    sorted.sort_by(|a, b| b.total_cmp(a));
                    (kernel, sorted)
                })
            })
            .collect();
        Ok(Self { side, kernels })
    }

    /// The reflection fitted to `raw`'s saturated pixels; `None` when fewer than a few are clipped, when more are
    /// clipped than a point of light spread by the PSF could clip, or when no fit overlaps half of them.
    pub fn fit(&self, raw: &GreyImage) -> Option<FittedReflection> {
        let (w, h) = (raw.width(), raw.height());
        let saturated = largest_clipped_region(raw);
        if saturated.len() < MIN_SATURATED_PX {
            return None;
        }
        let background = ring_quantile(raw, &saturated, BACKGROUND_QUANTILE)?;
        let area = saturated.len();
        // More clipped pixels than any kernel has taps within 10⁻⁴ of its peak: not a point of light the PSF
        // spread (an overexposed frame, bright skin), so nothing is fitted.
        let most = self
            .kernels
            .iter()
            .map(|(_, sorted)| {
                sorted
                    .iter()
                    .take_while(|&&v| v >= 1e-4 * sorted[0])
                    .count()
            })
            .max()
            .unwrap_or(0);
        if area > most {
            return None;
        }
        let mut mask = vec![false; w * h];
        for &(x, y) in &saturated {
            mask[y * w + x] = true;
        }
        let (cx, cy) = centroid(&saturated);
        let mut best: Option<FittedReflection> = None;
        for (phase, (kernel, sorted)) in self.kernels.iter().enumerate() {
            // The flux whose clipped area is the observed one: the area-th largest tap reaches white.
            let tap = sorted[(area - 1).min(sorted.len() - 1)].max(f32::MIN_POSITIVE);
            let flux = (1.0 - background as f64).max(1e-3) / tap as f64;
            let threshold = ((1.0 - background as f64) / flux) as f32;
            let predicted: Vec<(usize, usize)> = (0..self.side * self.side)
                .filter(|&i| kernel[i] >= threshold)
                .map(|i| (i % self.side, i / self.side))
                .collect();
            let (px, py) = centroid(&predicted);
            for dy in -3isize..=3 {
                for dx in -3isize..=3 {
                    let origin = (
                        (cx - px).round() as isize + dx,
                        (cy - py).round() as isize + dy,
                    );
                    let hits = predicted
                        .iter()
                        .filter(|&&(x, y)| {
                            let (fx, fy) = (x as isize + origin.0, y as isize + origin.1);
                            fx >= 0
                                && fy >= 0
                                && (fx as usize) < w
                                && (fy as usize) < h
                                && mask[fy as usize * w + fx as usize]
                        })
                        .count();
                    let overlap = hits as f64 / (predicted.len() + area - hits) as f64;
                    if best.is_none_or(|b| overlap > b.overlap) {
                        best = Some(FittedReflection {
                            origin,
                            phase,
                            flux,
                            background,
                            overlap,
                            region: 0,
                        });
                    }
                }
            }
        }
        // A fit that explains under half of the clipped pixels is not the reflection.
        best.filter(|b| b.overlap >= MIN_OVERLAP)
            .map(|b| FittedReflection {
                region: saturated.len(),
                ..b
            })
    }

    /// `raw` without its reflection: the fit subtracted, the saturated pixels set to the background under it (never
    /// below 0). Unchanged (`None`) when nothing is clipped, or the clipped pixels are not a reflection the PSF
    /// explains ([`Self::fit`]).
    pub fn remove(&self, raw: &GreyImage) -> Option<GreyImage> {
        let fit = self.fit(raw)?;
        let (w, h) = (raw.width(), raw.height());
        let kernel = &self.kernels[fit.phase].0;
        let mut out = raw.clone();
        let data = out.data_mut();
        for ky in 0..self.side {
            let y = ky as isize + fit.origin.1;
            if y < 0 || y >= h as isize {
                continue;
            }
            for kx in 0..self.side {
                let x = kx as isize + fit.origin.0;
                if x < 0 || x >= w as isize {
                    continue;
                }
                let i = y as usize * w + x as usize;
                data[i] =
                    (data[i] - (fit.flux * kernel[ky * self.side + kx] as f64) as f32).max(0.0);
            }
        }
        for (x, y) in largest_clipped_region(raw) {
            data[y * w + x] = fit.background;
        }
        Some(out)
    }
}

/// `n` of `distances` spread evenly, the first and the last included (all of them when `n` is at least as many; the
/// middle one for 1).
pub fn spread_evenly(distances: &[f64], n: usize) -> Vec<f64> {
    let len = distances.len();
    match n {
        0 => Vec::new(),
        _ if n >= len => distances.to_vec(),
        1 => vec![distances[len / 2]],
        _ => (0..n).map(|i| distances[i * (len - 1) / (n - 1)]).collect(),
    }
}

/// `psf` (sampled at pitch/`k`, chief ray at its centre) integrated over the pixels of a `side` × `side` kernel, the
/// chief ray in pixel `side/2` at sub-pixel `phase`, each pixel collecting its central `active` × `active`
/// sub-pixels (the fill factor) as the capture integrates it; normalised to unit sum.
pub fn pixel_kernel(
    psf: &Psf,
    k: usize,
    active: usize,
    phase: (usize, usize),
    side: usize,
) -> Vec<f32> {
    let off = (k - active.min(k)) / 2;
    let collects = |o: isize| (off..off + active).contains(&(o.rem_euclid(k as isize) as usize));
    let half = (side / 2) as isize;
    let m = psf.size();
    let c = (m / 2) as isize;
    let mut kernel = vec![0.0f32; side * side];
    for iy in 0..m {
        let sy = iy as isize - c + phase.1 as isize;
        let py = sy.div_euclid(k as isize) + half;
        if !collects(sy) || !(0..side as isize).contains(&py) {
            continue;
        }
        for ix in 0..m {
            let sx = ix as isize - c + phase.0 as isize;
            let px = sx.div_euclid(k as isize) + half;
            if collects(sx) && (0..side as isize).contains(&px) {
                kernel[py as usize * side + px as usize] += psf.data()[iy * m + ix];
            }
        }
    }
    let total: f32 = kernel.iter().sum();
    if total > 0.0 {
        kernel.iter_mut().for_each(|v| *v /= total);
    }
    kernel
}

/// The clipped pixels of the reflection, as (x, y): the largest 8-connected region of clipped pixels, with the
/// regions within [`FRAGMENT_GAP_PX`] of it (the PSF's fringes can break the clipped core into pieces); clipped
/// pixels farther away (bright skin, say) are not the reflection.
fn largest_clipped_region(raw: &GreyImage) -> Vec<(usize, usize)> {
    let (w, h) = (raw.width(), raw.height());
    let clipped: Vec<bool> = raw.data().iter().map(|&v| v >= SATURATED).collect();
    let mut label = vec![usize::MAX; w * h];
    let (mut regions, mut stack): (Vec<Vec<(usize, usize)>>, Vec<usize>) = (Vec::new(), Vec::new());
    for start in 0..w * h {
        if !clipped[start] || label[start] != usize::MAX {
            continue;
        }
        let id = regions.len();
        label[start] = id;
        stack.push(start);
        let mut region = Vec::new();
        while let Some(i) = stack.pop() {
            let (x, y) = (i % w, i / w);
            region.push((x, y));
            for ny in y.saturating_sub(1)..(y + 2).min(h) {
                for nx in x.saturating_sub(1)..(x + 2).min(w) {
                    let j = ny * w + nx;
                    if clipped[j] && label[j] == usize::MAX {
                        label[j] = id;
                        stack.push(j);
                    }
                }
            }
        }
        regions.push(region);
    }
    let Some(largest) = (0..regions.len()).max_by_key(|&i| regions[i].len()) else {
        return Vec::new();
    };
    // The regions with a pixel within the gap of the largest.
    let mut near = vec![false; regions.len()];
    near[largest] = true;
    let g = FRAGMENT_GAP_PX;
    for &(x, y) in &regions[largest] {
        for ny in y.saturating_sub(g)..(y + g + 1).min(h) {
            for nx in x.saturating_sub(g)..(x + g + 1).min(w) {
                let l = label[ny * w + nx];
                if l != usize::MAX {
                    near[l] = true;
                }
            }
        }
    }
    regions
        .into_iter()
        .enumerate()
        .filter(|(i, _)| near[*i])
        .flat_map(|(_, r)| r)
        .collect()
}

/// The mean position of pixels.
fn centroid(px: &[(usize, usize)]) -> (f64, f64) {
    let n = px.len().max(1) as f64;
    let (sx, sy) = px
        .iter()
        .fold((0.0, 0.0), |(a, b), &(x, y)| (a + x as f64, b + y as f64));
    (sx / n, sy / n)
}

/// The `q`-quantile of the unsaturated pixels between [`RING_PX`] of the saturated ones (Chebyshev distance).
fn ring_quantile(raw: &GreyImage, saturated: &[(usize, usize)], q: f64) -> Option<f32> {
    let (w, h) = (raw.width(), raw.height());
    // Chebyshev distance to the nearest saturated pixel, up to the ring's outer edge.
    let far = RING_PX.1 + 1;
    let mut dist = vec![far; w * h];
    for &(x, y) in saturated {
        for yy in y.saturating_sub(RING_PX.1)..(y + RING_PX.1 + 1).min(h) {
            for xx in x.saturating_sub(RING_PX.1)..(x + RING_PX.1 + 1).min(w) {
                let d = xx.abs_diff(x).max(yy.abs_diff(y));
                let slot = &mut dist[yy * w + xx];
                *slot = (*slot).min(d);
            }
        }
    }
    let mut ring: Vec<f32> = (0..w * h)
        .filter(|&i| (RING_PX.0..=RING_PX.1).contains(&dist[i]) && raw.data()[i] < SATURATED)
        .map(|i| raw.data()[i])
        .collect();
    if ring.is_empty() {
        return None;
    }
    let k = ((ring.len() - 1) as f64 * q).round() as usize;
    let (_, v, _) = ring.select_nth_unstable_by(k, f32::total_cmp);
    Some(*v)
}
