//! Decoding filters: minimum-mean-square-error (Wiener-type) filters designed from a camera's pixel-level PSFs over a
//! range of object distances and the detector's noise (domain notes; Wiener 1949):
//!
//! G(u) = Σ_k w_k H_k*(u) S(u) / (Σ_k w_k |H_k(u)|² S(u) + N(u)),
//!
//! H_k the system transfer function (optics × pixel aperture, sampled at the pixel pitch) at distance k, S the iris
//! texture's power spectrum (a Lorentzian, ∝ 1/(1 + (u/u_c)²)), N the white noise power. The filter is applied as
//! a spatial kernel of configurable size. [`FilterBank`] holds one filter for a range (`single`), the paper's three
//! (`bank3`, chosen by the distance estimated from the iris diameter), or one per distance (`oracle`).

use num_complex::{Complex32, Complex64};
use rustfft::FftPlanner;
use serde::{Deserialize, Serialize};
use wfiris_capture::{Convolver, Detector};
use wfiris_image::GreyImage;
use wfiris_optics::units::MM_PER_IN;
use wfiris_optics::{Camera, Psf, PsfEngine};

/// Filter design settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FilterDesign {
    /// Side of the spatial kernel applied to images, pixels (odd).
    pub kernel_px: usize,
    /// Side of the frequency grid the filter is designed on, pixels.
    pub design_px: usize,
    /// Standard deviation of the iris texture (white = 1).
    pub texture_sigma: f64,
    /// Corner of the texture's spectrum, cycles/pixel.
    pub texture_corner_cpp: f64,
    /// Exponent p of the texture spectrum S(u) = σ²/(1 + (u/u_c)²)^p (1: a Lorentzian).
    pub texture_exponent: f64,
    /// Mean level the noise is evaluated at (white = 1).
    pub mean_level: f64,
}

impl Default for FilterDesign {
    fn default() -> Self {
        Self {
            kernel_px: 127,
            design_px: 256,
            texture_sigma: 0.08,
            texture_corner_cpp: 0.05,
            texture_exponent: 1.0,
            mean_level: 0.45,
        }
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
) -> Vec<f32> {
    let psf = engine.psf(
        &camera
            .pupil_phase(distance_mm)
            .expect("distance checked by the caller"),
    );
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

fn fft2(data: &mut [Complex32], n: usize, inverse: bool) {
    let mut planner = FftPlanner::new();
    let f = if inverse {
        planner.plan_fft_inverse(n)
    } else {
        planner.plan_fft_forward(n)
    };
    f.process(data);
    let mut t = vec![Complex32::default(); data.len()];
    for y in 0..n {
        for x in 0..n {
            t[x * n + y] = data[y * n + x];
        }
    }
    f.process(&mut t);
    for y in 0..n {
        for x in 0..n {
            data[x * n + y] = t[y * n + x];
        }
    }
}

/// Designs the MMSE filter for `distances_mm` (equal weights).
pub fn design(
    camera: &Camera,
    engine: &PsfEngine,
    distances_mm: &[f64],
    detector: &Detector,
    cfg: &FilterDesign,
) -> DecodingFilter {
    let n = cfg.design_px.max(16);
    let mut num = vec![Complex32::default(); n * n];
    let mut den = vec![0.0f32; n * n];
    let half = (n / 2) as isize;
    let s_of = |kx: usize, ky: usize| {
        let fx = ((kx as isize + half).rem_euclid(n as isize) - half) as f64 / n as f64;
        let fy = ((ky as isize + half).rem_euclid(n as isize) - half) as f64 / n as f64;
        let u2 = (fx * fx + fy * fy) / cfg.texture_corner_cpp.powi(2);
        (cfg.texture_sigma.powi(2) / (1.0 + u2).powf(cfg.texture_exponent)) as f32
    };
    let w = 1.0 / distances_mm.len().max(1) as f32;
    for &d in distances_mm {
        let psf = pixel_psf(camera, engine, d, detector.subpixels, n);
        // Put the centre (n/2, n/2) at the origin so that the filter corrects the PSF's shift too.
        let mut h: Vec<Complex32> = (0..n * n)
            .map(|i| {
                let (x, y) = (i % n, i / n);
                let (sx, sy) = ((x + n / 2) % n, (y + n / 2) % n);
                Complex32::new(psf[sy * n + sx], 0.0)
            })
            .collect();
        fft2(&mut h, n, false);
        for ky in 0..n {
            for kx in 0..n {
                let i = ky * n + kx;
                let s = s_of(kx, ky);
                num[i] += h[i].conj() * (w * s);
                den[i] += w * h[i].norm_sqr() * s;
            }
        }
    }
    let sigma_n = detector.noise_sigma(cfg.mean_level, camera.f_number()) as f32;
    let noise = sigma_n * sigma_n;
    let mut g: Vec<Complex32> = num
        .iter()
        .zip(&den)
        .map(|(a, &b)| a / (b + noise))
        .collect();
    fft2(&mut g, n, true);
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
    DecodingFilter {
        size: k,
        kernel,
        distances_mm: distances_mm.to_vec(),
    }
}

impl DecodingFilter {
    /// The kernel's frequency response along x at `freqs_cpp` cycles per pixel: its DTFT, phase referred to the
    /// centre tap.
    pub fn response_x(&self, freqs_cpp: &[f64]) -> Vec<Complex64> {
        let k = self.size;
        let half = (k / 2) as f64;
        // Summing the rows first: along x the response is that of the kernel's projection.
        let mut column_sums = vec![0.0f64; k];
        for row in self.kernel.chunks_exact(k) {
            for (acc, &v) in column_sums.iter_mut().zip(row) {
                *acc += v as f64;
            }
        }
        freqs_cpp
            .iter()
            .map(|&f| {
                column_sums
                    .iter()
                    .enumerate()
                    .map(|(x, &v)| {
                        Complex64::from_polar(v, -std::f64::consts::TAU * f * (x as f64 - half))
                    })
                    .sum()
            })
            .collect()
    }

    /// The filtered image (edges replicated beyond the image).
    pub fn apply(&self, img: &GreyImage) -> GreyImage {
        let out =
            Convolver::new(img.width(), img.height(), self.size).convolve(img.data(), &self.kernel);
        GreyImage::new(img.width(), img.height(), out).expect("same size")
    }
}

/// The system's OTF along x up to the pixel Nyquist: the optics' OTF (`psf`, phase referred to the chief ray) × the
/// pixel aperture × the decoding filter when there is one (paper Figs. 18 and 20; aliasing left out).
pub fn decoded_otf_x(
    camera: &Camera,
    psf: &Psf,
    filter: Option<&DecodingFilter>,
    freqs_lpmm: &[f64],
) -> Vec<Complex64> {
    let pitch_mm = camera.sensor().pitch_um * 1e-3;
    let optics = psf.otf_x(freqs_lpmm);
    let decoding = filter.map(|f| {
        let cpp: Vec<f64> = freqs_lpmm.iter().map(|f| f * pitch_mm).collect();
        f.response_x(&cpp)
    });
    optics
        .iter()
        .zip(freqs_lpmm)
        .enumerate()
        .map(|(i, (o, &f))| {
            let g = decoding.as_ref().map_or(Complex64::new(1.0, 0.0), |d| d[i]);
            o * camera.pixel_mtf(f) * g
        })
        .collect()
}

/// How captures are decoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DecodeMode {
    None,
    Single,
    Bank3,
    Oracle,
}

impl DecodeMode {
    pub fn parse(text: &str) -> Option<Self> {
        match text {
            "none" => Some(Self::None),
            "single" => Some(Self::Single),
            "bank3" => Some(Self::Bank3),
            "oracle" => Some(Self::Oracle),
            _ => None,
        }
    }
}

/// The paper's three ranges (Sec. 5.C), inches: near focus, middle, and the two ends.
pub const BANK3_RANGES_IN: [&[(f64, f64)]; 3] = [
    &[(19.5, 23.5)],
    &[(23.5, 26.5)],
    &[(18.0, 19.5), (26.5, 28.0)],
];

/// Filters and the distance ranges they serve.
#[derive(Debug, Clone)]
pub struct FilterBank {
    /// (ranges in mm, filter)
    pub filters: Vec<(Vec<(f64, f64)>, DecodingFilter)>,
}

impl FilterBank {
    /// One filter per group of `ranges_in`, each designed over the distances of `distances_mm` it serves: those
    /// inside its ranges, and those outside every range that are nearest to it (so that a wider range of distances
    /// than the bank's extends its outer filters).
    pub fn from_ranges(
        camera: &Camera,
        engine: &PsfEngine,
        distances_mm: &[f64],
        ranges_in: &[&[(f64, f64)]],
        detector: &Detector,
        cfg: &FilterDesign,
    ) -> Self {
        let groups: Vec<Vec<(f64, f64)>> = ranges_in
            .iter()
            .map(|group| {
                group
                    .iter()
                    .map(|&(a, b)| (a * MM_PER_IN, b * MM_PER_IN))
                    .collect()
            })
            .collect();
        let filters = groups
            .iter()
            .map(|mm| {
                let served: Vec<f64> = distances_mm
                    .iter()
                    .copied()
                    .filter(|&d| {
                        let best = groups
                            .iter()
                            .map(|g| gap_mm(g, d))
                            .fold(f64::INFINITY, f64::min);
                        gap_mm(mm, d) <= best + 1e-6
                    })
                    .collect();
                let ds = if served.is_empty() {
                    vec![mm[0].0 * 0.5 + mm[0].1 * 0.5]
                } else {
                    served
                };
                (mm.clone(), design(camera, engine, &ds, detector, cfg))
            })
            .collect();
        Self { filters }
    }

    /// The filter whose ranges contain `distance_mm` (the nearest range otherwise).
    pub fn select(&self, distance_mm: f64) -> &DecodingFilter {
        &self
            .filters
            .iter()
            .min_by(|a, b| gap_mm(&a.0, distance_mm).total_cmp(&gap_mm(&b.0, distance_mm)))
            .expect("a bank has filters")
            .1
    }
}

/// Distance from `d` to the nearest of `ranges` (0 inside one), mm: a bank's filter serves the distances for which
/// its gap is the smallest.
pub fn gap_mm(ranges: &[(f64, f64)], d: f64) -> f64 {
    ranges
        .iter()
        .map(|&(a, b)| {
            if d < a - 1e-6 {
                a - d
            } else if d > b + 1e-6 {
                d - b
            } else {
                0.0
            }
        })
        .fold(f64::INFINITY, f64::min)
}

/// Object distance from the iris diameter measured in the image (paper Fig. 17): the thin-lens magnification
/// m = D_px·pitch / D_mm, and d = f·(1 + 1/m).
pub fn distance_from_iris_mm(camera: &Camera, iris_diameter_px: f64, iris_diameter_mm: f64) -> f64 {
    let m = iris_diameter_px * camera.sensor().pitch_um * 1e-3 / iris_diameter_mm;
    camera.efl_mm() * (1.0 + 1.0 / m)
}
