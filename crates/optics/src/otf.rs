//! Optical transfer functions: the Fourier transform of the PSF (Goodman §6.3), its modulus (MTF) and phase (PTF),
//! and the analytic references they are tested against.

use std::sync::{Arc, Mutex};

use num_complex::Complex32;
use realfft::{RealFftPlanner, RealToComplex};
use rustfft::{Fft, FftPlanner};

use crate::psf::{give_back, take_workspace, Psf};

/// FFT plans for 2-D OTFs of PSFs of one size.
#[derive(Clone)]
pub struct OtfEngine {
    size: usize,
    r2c: Arc<dyn RealToComplex<f32>>,
    c2c: Arc<dyn Fft<f32>>,
    pool: Arc<Mutex<Vec<OtfWorkspace>>>,
}

impl std::fmt::Debug for OtfEngine {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("OtfEngine")
            .field("size", &self.size)
            .finish()
    }
}

/// Per-thread buffers for [`OtfEngine::otf_with`].
#[derive(Default)]
pub struct OtfWorkspace {
    row_in: Vec<f32>,
    half: Vec<Complex32>,
    scratch_r: Vec<Complex32>,
    scratch_c: Vec<Complex32>,
}

/// A 2-D OTF on the half plane fx ≥ 0: `rows()` = size/2 + 1 values of fx (0, df, …), each a full row of `size` fy
/// values in FFT order (0, df, …, −df). Normalised to 1 at zero frequency; phase referred to the chief ray.
#[derive(Debug, Clone, PartialEq)]
pub struct Otf2d {
    size: usize,
    df_lpmm: f64,
    data: Vec<Complex32>,
}

impl OtfEngine {
    pub fn new(size: usize) -> Self {
        Self {
            size,
            r2c: RealFftPlanner::<f32>::new().plan_fft_forward(size),
            c2c: FftPlanner::<f32>::new().plan_fft_forward(size),
            pool: Arc::default(),
        }
    }

    /// Side of the PSFs this engine transforms.
    pub fn size(&self) -> usize {
        self.size
    }

    /// The 2-D OTF of `psf`, with buffers from the engine's pool (safe to call from many threads at once).
    pub fn otf(&self, psf: &Psf) -> Otf2d {
        let mut ws = take_workspace(&self.pool);
        let otf = self.otf_with(psf, &mut ws);
        give_back(&self.pool, ws);
        otf
    }

    /// The 2-D OTF of `psf` (whose size must be this engine's).
    pub fn otf_with(&self, psf: &Psf, ws: &mut OtfWorkspace) -> Otf2d {
        let m = self.size;
        assert_eq!(psf.size(), m, "OtfEngine planned for another PSF size");
        let h = m / 2 + 1;
        ws.row_in.resize(m, 0.0);
        ws.half.resize(m * h, Complex32::default());
        ws.scratch_r
            .resize(self.r2c.get_scratch_len(), Complex32::default());
        ws.scratch_c
            .resize(self.c2c.get_inplace_scratch_len(), Complex32::default());
        // The chief ray sits at index m/2: rotating rows and columns by m/2 (ifftshift) puts it at the origin so that
        // the phase is referred to it, and dividing by the total normalises the OTF to 1 at zero frequency. Both
        // ride on the copy into the real FFT's input.
        let total = psf.total();
        let scale = if total != 0.0 {
            (1.0 / total) as f32
        } else {
            0.0
        };
        let half_m = m / 2;
        for (y, out) in ws.half.chunks_exact_mut(h).enumerate() {
            let src = &psf.data()[((y + half_m) % m) * m..][..m];
            let (left, right) = src.split_at(half_m);
            let (dst_left, dst_right) = ws.row_in.split_at_mut(m - half_m);
            for (dst, &v) in dst_left.iter_mut().zip(right) {
                *dst = v * scale;
            }
            for (dst, &v) in dst_right.iter_mut().zip(left) {
                *dst = v * scale;
            }
            // Real-to-complex along x for every row y: half[y][fx].
            self.r2c
                .process_with_scratch(&mut ws.row_in, out, &mut ws.scratch_r)
                .expect("buffer sizes match the plan");
        }
        // Transpose to data[fx][y] and transform along y.
        let mut data = vec![Complex32::default(); h * m];
        transpose::transpose(&ws.half, &mut data, h, m);
        self.c2c.process_with_scratch(&mut data, &mut ws.scratch_c);
        Otf2d {
            size: m,
            df_lpmm: 1.0 / (m as f64 * psf.dx_um() * 1e-3),
            data,
        }
    }
}

impl Otf2d {
    /// Frequency step, cycles/mm.
    pub fn df_lpmm(&self) -> f64 {
        self.df_lpmm
    }

    /// Number of fx rows (size/2 + 1).
    pub fn rows(&self) -> usize {
        self.size / 2 + 1
    }

    /// Row length (fy samples, FFT order).
    pub fn size(&self) -> usize {
        self.size
    }

    /// OTF at (fx index ≥ 0, fy index in FFT order).
    pub fn at(&self, kx: usize, ky: usize) -> Complex32 {
        self.data[kx * self.size + ky]
    }

    /// |OTF| as a flat array in the same layout.
    pub fn mtf(&self) -> Vec<f32> {
        // √(re² + im²) rather than hypot: no overflow is possible for |OTF| ≤ 1, and it is several times faster.
        self.data
            .iter()
            .map(|c| (c.re * c.re + c.im * c.im).sqrt())
            .collect()
    }

    /// The fy = 0 slice, fx = 0, df, … (size/2 + 1 values).
    pub fn slice_fx(&self) -> Vec<Complex32> {
        (0..self.rows()).map(|kx| self.at(kx, 0)).collect()
    }
}

/// Diffraction-limited MTF of a clear circular pupil at `nu` = f / f_cutoff (Goodman Eq. 6-32):
/// (2/π)(φ − cos φ sin φ), φ = arccos ν.
pub fn diffraction_limited_mtf(nu: f64) -> f64 {
    if nu <= 0.0 {
        return 1.0;
    }
    if nu >= 1.0 {
        return 0.0;
    }
    let phi = nu.acos();
    2.0 / std::f64::consts::PI * (phi - phi.cos() * phi.sin())
}

/// MTF of a square pixel aperture of side `aperture_um` along one axis: |sinc(f·w)| = |sin(π f w)/(π f w)|.
pub fn pixel_mtf(freq_lpmm: f64, aperture_um: f64) -> f64 {
    let x = std::f64::consts::PI * freq_lpmm * aperture_um * 1e-3;
    if x.abs() < 1e-12 {
        1.0
    } else {
        (x.sin() / x).abs()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn analytic_mtfs_have_their_textbook_values() {
        assert_eq!(diffraction_limited_mtf(0.0), 1.0);
        assert_eq!(diffraction_limited_mtf(1.0), 0.0);
        // (2/π)(π/3 − ½·√3/2) at ν = 0.5.
        let expected =
            2.0 / std::f64::consts::PI * (std::f64::consts::FRAC_PI_3 - 0.5 * 3f64.sqrt() / 2.0);
        assert!((diffraction_limited_mtf(0.5) - expected).abs() < 1e-12);
        // First zero of the pixel sinc at f = 1/w.
        assert!(pixel_mtf(1.0 / 4.65e-3, 4.65) < 1e-12);
        assert!((pixel_mtf(107.5, 4.65) - 2.0 / std::f64::consts::PI).abs() < 1e-3);
    }
}
