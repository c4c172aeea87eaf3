//! One decoding filter: its design from a camera's pixel-level PSFs over a set of distances, the texture and
//! noise model it assumes, its frequency response and its application to an image.

use std::sync::Arc;

use num_complex::{Complex32, Complex64};
use rustfft::{Fft, FftPlanner};
use serde::{Deserialize, Serialize};
use wfiris_capture::{Convolver, Detector, Exposure, KernelSpectrum};
use wfiris_image::GreyImage;
use wfiris_optics::{Camera, PsfEngine};

use crate::wiener::Wiener;

/// Filter design settings: the kernel, the design grid, and the signal and noise model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FilterDesign {
    /// Side of the spatial kernel applied to images, pixels (odd). 255 by default: the MMSE filter of the
    /// off-the-shelf cubic near focus needs more than ±63 px, and a 127-px kernel cut from it missed its response
    /// (1.10 against 0.92 at 5 lp/mm) and cost 0.08 of genuine score at focus on CASIA-IrisV1 (docs/simulation.md,
    /// the dip at focus).
    pub kernel_px: usize,
    /// Side of the frequency grid the filter is designed on, pixels (twice the kernel, so that the kernel is not
    /// wrapped around the grid).
    pub design_px: usize,
    /// Standard deviation of the iris texture (white = 1).
    pub texture_sigma: f64,
    /// Corner of the texture's spectrum, cycles/pixel.
    pub texture_corner_cpp: f64,
    /// Exponent p of the texture spectrum S(u) = σ²/(1 + (u/u_c)²)^p (1: a Lorentzian).
    pub texture_exponent: f64,
    /// Mean level the noise is evaluated at (white = 1).
    pub mean_level: f64,
    /// Take the corneal reflection out of a frame before decoding it ([`crate::ReflectionModel`]): fitted to the
    /// frame's clipped pixels as flux × the PSF and subtracted.
    pub remove_reflection: bool,
}

impl Default for FilterDesign {
    fn default() -> Self {
        Self {
            kernel_px: 255,
            design_px: 512,
            texture_sigma: 0.08,
            texture_corner_cpp: 0.05,
            texture_exponent: 1.0,
            mean_level: 0.45,
            remove_reflection: true,
        }
    }
}

impl FilterDesign {
    /// The iris texture's power spectrum S = σ²/(1 + u²/u_c²)^p at squared spatial frequency `freq_sq_cpp2`
    /// (cycles/pixel, squared; u² = f_x² + f_y² in 2-D).
    #[inline]
    pub fn texture_power(&self, freq_sq_cpp2: f64) -> f64 {
        let u2 = freq_sq_cpp2 / self.texture_corner_cpp.powi(2);
        self.texture_sigma.powi(2) / (1.0 + u2).powf(self.texture_exponent)
    }

    /// Standard deviation of the detector's white noise at the design's mean level under `light` (units of the
    /// scene's white, as the texture spectrum is); its square is the noise power N.
    pub fn noise_sigma(&self, detector: &Detector, light: &Exposure) -> f64 {
        detector.noise_sigma(self.mean_level, light)
    }
}

/// A spatial decoding kernel, centred, `size`² taps.
#[derive(Debug, Clone, PartialEq)]
pub struct DecodingFilter {
    pub size: usize,
    pub kernel: Vec<f32>,
    /// The object distances it was designed for, mm.
    pub distances_mm: Vec<f64>,
}

/// The PSF at `distance_mm` integrated over the pixels and sampled at the pitch, centred in a `side`² array
/// (energy beyond it wrapped, as a DFT of the sampled system sees it). `engine` samples at pitch/`subpixels`.
pub fn pixel_psf(
    camera: &Camera,
    engine: &PsfEngine,
    distance_mm: f64,
    subpixels: usize,
    side: usize,
) -> wfiris_optics::Result<Vec<f32>> {
    let psf = engine.psf_checked(&camera.pupil_phase(distance_mm)?)?;
    Ok(binned(&psf, subpixels, side))
}

/// [`pixel_psf`] at the object point `field_mm` (x, y) from the axis ([`Camera::pupil_phase_at`]: the camera file's
/// field aberrations there; the axis' PSF for a camera that models none).
pub fn pixel_psf_at(
    camera: &Camera,
    engine: &PsfEngine,
    distance_mm: f64,
    field_mm: (f64, f64),
    subpixels: usize,
    side: usize,
) -> wfiris_optics::Result<Vec<f32>> {
    let psf = engine.psf_checked(&camera.pupil_phase_at(distance_mm, field_mm)?)?;
    Ok(binned(&psf, subpixels, side))
}

/// A sub-pixel PSF integrated over `subpixels`² blocks into a `side`² array centred on the chief ray.
fn binned(psf: &wfiris_optics::Psf, subpixels: usize, side: usize) -> Vec<f32> {
    let (m, k) = (psf.size(), subpixels.max(1));
    let c = (m / 2) as isize;
    let mut out = vec![0.0f32; side * side];
    let half = (side / 2) as isize;
    for iy in 0..m {
        // Sub-pixel offset from the chief ray → pixel index (pixels centred on the chief ray's sub-pixel block).
        let py = ((iy as isize - c) + (k as isize / 2)).div_euclid(k as isize);
        for ix in 0..m {
            let v = psf.data()[iy * m + ix];
            if v == 0.0 {
                continue;
            }
            let px = ((ix as isize - c) + (k as isize / 2)).div_euclid(k as isize);
            let (x, y) = (
                (px + half).rem_euclid(side as isize),
                (py + half).rem_euclid(side as isize),
            );
            out[y as usize * side + x as usize] += v;
        }
    }
    out
}

/// A square 2-D FFT planned once: rows, a cache-blocked transpose, rows again, transposed back.
struct Fft2 {
    n: usize,
    forward: Arc<dyn Fft<f32>>,
    inverse: Arc<dyn Fft<f32>>,
}

impl Fft2 {
    fn new(n: usize) -> Self {
        let mut planner = FftPlanner::new();
        Self {
            n,
            forward: planner.plan_fft_forward(n),
            inverse: planner.plan_fft_inverse(n),
        }
    }

    /// Transforms `data` (n × n, row-major) in place; `scratch` holds n² samples.
    fn process(&self, data: &mut [Complex32], scratch: &mut Vec<Complex32>, inverse: bool) {
        let f = if inverse {
            &self.inverse
        } else {
            &self.forward
        };
        scratch.resize(data.len(), Complex32::default());
        f.process(data);
        transpose::transpose(data, scratch, self.n, self.n);
        f.process(scratch);
        transpose::transpose(scratch, data, self.n, self.n);
    }
}

/// Designs the MMSE filter for `distances_mm` (equal weights): G = Σ H* S / (Σ |H|² S + N) on a `design_px`² grid
/// ([`Wiener`]), H the pixel-level system transfer function at each distance, S [`FilterDesign::texture_power`], N
/// the detector's noise; then cut to a `kernel_px`² kernel of unit DC gain.
pub fn design(
    camera: &Camera,
    engine: &PsfEngine,
    distances_mm: &[f64],
    detector: &Detector,
    cfg: &FilterDesign,
) -> wfiris_optics::Result<DecodingFilter> {
    design_at(camera, engine, distances_mm, None, detector, cfg)
}

/// [`design`] from the PSFs of the object points imaged at `image_mm` (x, y) from the sensor's centre (the axis' for
/// `None`): at each distance d the object point image_mm / m(d) (the image is upright). The filter of a decoding
/// that depends on where in the frame the eye is, for a camera file with field aberrations.
pub fn design_at(
    camera: &Camera,
    engine: &PsfEngine,
    distances_mm: &[f64],
    image_mm: Option<(f64, f64)>,
    detector: &Detector,
    cfg: &FilterDesign,
) -> wfiris_optics::Result<DecodingFilter> {
    let n = cfg.design_px.max(16);
    let fft = Fft2::new(n);
    let mut scratch = Vec::new();
    let mut sums = vec![Wiener::<f32>::default(); n * n];
    let half = (n / 2) as isize;
    let s_of = |kx: usize, ky: usize| {
        let fx = ((kx as isize + half).rem_euclid(n as isize) - half) as f64 / n as f64;
        let fy = ((ky as isize + half).rem_euclid(n as isize) - half) as f64 / n as f64;
        cfg.texture_power(fx * fx + fy * fy) as f32
    };
    let w = 1.0 / distances_mm.len().max(1) as f32;
    for &d in distances_mm {
        let psf = match image_mm {
            None => pixel_psf(camera, engine, d, detector.subpixels, n)?,
            Some((x, y)) => {
                let m = camera.magnification(d)?;
                pixel_psf_at(camera, engine, d, (x / m, y / m), detector.subpixels, n)?
            }
        };
        // Put the centre (n/2, n/2) at the origin so that the filter corrects the PSF's shift too.
        let mut h: Vec<Complex32> = (0..n * n)
            .map(|i| {
                let (x, y) = (i % n, i / n);
                let (sx, sy) = ((x + n / 2) % n, (y + n / 2) % n);
                Complex32::new(psf[sy * n + sx], 0.0)
            })
            .collect();
        fft.process(&mut h, &mut scratch, false);
        for ky in 0..n {
            for kx in 0..n {
                let i = ky * n + kx;
                sums[i].add(h[i], w, s_of(kx, ky));
            }
        }
    }
    // The light at the middle of the distances served (the noise of its captures, in the scene's units).
    let mid_mm = 0.5
        * (distances_mm.iter().copied().fold(f64::INFINITY, f64::min)
            + distances_mm
                .iter()
                .copied()
                .fold(f64::NEG_INFINITY, f64::max));
    let at_mm = if mid_mm.is_finite() {
        mid_mm
    } else {
        camera.focus_distance_mm()
    };
    let sigma_n = cfg.noise_sigma(detector, &Exposure::of(camera, at_mm)) as f32;
    let noise = sigma_n * sigma_n;
    let mut g: Vec<Complex32> = sums.iter().map(|s| s.gain(noise)).collect();
    fft.process(&mut g, &mut scratch, true);
    let k = cfg.kernel_px.max(1) | 1;
    let kh = k / 2;
    let mut kernel = vec![0.0f32; k * k];
    let scale = 1.0 / (n * n) as f32;
    for y in 0..k {
        for x in 0..k {
            let (sx, sy) = ((x + n - kh) % n, (y + n - kh) % n);
            kernel[y * k + x] = g[sy * n + sx].re * scale;
        }
    }
    // Unit DC gain: a flat field stays flat.
    let sum: f32 = kernel.iter().sum();
    if sum.abs() > 1e-6 {
        kernel.iter_mut().for_each(|v| *v /= sum);
    }
    Ok(DecodingFilter {
        size: k,
        kernel,
        distances_mm: distances_mm.to_vec(),
    })
}

/// A filter planned for one image size: the convolver's FFT plans and the kernel's spectrum, computed once.
pub struct PlannedFilter {
    convolver: Convolver,
    spectrum: KernelSpectrum,
}

impl PlannedFilter {
    /// The filtered image (edges replicated beyond the image); `img` must have the planned size.
    pub fn apply(&self, img: &GreyImage) -> GreyImage {
        let out = self.convolver.convolve_with(img.data(), &self.spectrum);
        GreyImage::new(img.width(), img.height(), out).expect("same size")
    }

    /// Bytes held by the plan's spectrum (for cache budgets).
    pub fn spectrum_bytes(&self) -> usize {
        self.spectrum.bytes()
    }
}

impl DecodingFilter {
    /// The kernel's frequency response along x at `freqs_cpp` cycles per pixel: its DTFT, phase referred to the
    /// centre tap.
    pub fn response_x(&self, freqs_cpp: &[f64]) -> Vec<Complex64> {
        self.projected_response(freqs_cpp, false)
    }

    /// The same along y.
    pub fn response_y(&self, freqs_cpp: &[f64]) -> Vec<Complex64> {
        self.projected_response(freqs_cpp, true)
    }

    /// Along one axis the response is that of the kernel's projection onto it (its column sums for x, its row
    /// sums for y).
    fn projected_response(&self, freqs_cpp: &[f64], along_y: bool) -> Vec<Complex64> {
        let k = self.size;
        let half = (k / 2) as f64;
        let mut proj = vec![0.0f64; k];
        for (i, &v) in self.kernel.iter().enumerate() {
            proj[if along_y { i / k } else { i % k }] += v as f64;
        }
        freqs_cpp
            .iter()
            .map(|&f| {
                proj.iter()
                    .enumerate()
                    .map(|(x, &v)| {
                        Complex64::from_polar(v, -std::f64::consts::TAU * f * (x as f64 - half))
                    })
                    .sum()
            })
            .collect()
    }

    /// Plans the filter for `width`×`height` images.
    pub fn plan(&self, width: usize, height: usize) -> PlannedFilter {
        let convolver = Convolver::new(width, height, self.size);
        let spectrum = convolver.spectrum(&self.kernel);
        PlannedFilter {
            convolver,
            spectrum,
        }
    }

    /// The filtered image (edges replicated beyond the image), planning it afresh; a [`crate::Decoder`] keeps the
    /// plans of the sizes it has seen.
    pub fn apply(&self, img: &GreyImage) -> GreyImage {
        self.plan(img.width(), img.height()).apply(img)
    }
}
