//! Linear convolution of an image with a centred kernel by FFT (zero-padded, edges replicated beyond the image).
//! Real-to-complex transforms along rows, complex ones along columns; a kernel's spectrum can be computed once and
//! reused for every image of the same size.

use std::sync::Arc;

use num_complex::Complex32;
use realfft::{ComplexToReal, RealFftPlanner, RealToComplex};
use rustfft::{Fft, FftPlanner};

/// FFT plans for convolving `width`×`height` images with `kernel`×`kernel` kernels.
pub struct Convolver {
    width: usize,
    height: usize,
    kernel: usize,
    pw: usize,
    ph: usize,
    r2c: Arc<dyn RealToComplex<f32>>,
    c2r: Arc<dyn ComplexToReal<f32>>,
    fft_h: Arc<dyn Fft<f32>>,
    ifft_h: Arc<dyn Fft<f32>>,
}

/// A kernel's spectrum on a [`Convolver`]'s padded grid, stored transposed (one column of the 2-D spectrum per
/// row), scaled by the inverse transform's 1/(pw·ph).
pub struct KernelSpectrum {
    pw: usize,
    ph: usize,
    data: Vec<Complex32>,
}

impl KernelSpectrum {
    /// Memory held, bytes.
    pub fn bytes(&self) -> usize {
        self.data.len() * std::mem::size_of::<Complex32>()
    }
}

/// Smallest 2^a·3^b ≥ n: fast sizes for rustfft.
pub fn good_size(n: usize) -> usize {
    let mut best = n.next_power_of_two();
    let mut p3 = 1;
    while p3 <= best {
        let mut v = p3;
        while v < n {
            v *= 2;
        }
        best = best.min(v);
        p3 *= 3;
    }
    best
}

impl Convolver {
    pub fn new(width: usize, height: usize, kernel: usize) -> Self {
        let (pw, ph) = (good_size(width + kernel), good_size(height + kernel));
        let pw = pw + pw % 2;
        let mut real = RealFftPlanner::<f32>::new();
        let mut planner = FftPlanner::new();
        Self {
            width,
            height,
            kernel,
            pw,
            ph,
            r2c: real.plan_fft_forward(pw),
            c2r: real.plan_fft_inverse(pw),
            fft_h: planner.plan_fft_forward(ph),
            ifft_h: planner.plan_fft_inverse(ph),
        }
    }

    fn half_width(&self) -> usize {
        self.pw / 2 + 1
    }

    /// Forward 2-D transform of `rows` (ph rows of pw reals, consumed as scratch); the spectrum comes out
    /// transposed: `half_width()` rows of ph.
    fn forward(&self, rows: &mut [f32]) -> Vec<Complex32> {
        let (pw, ph, cw) = (self.pw, self.ph, self.half_width());
        let mut spec = vec![Complex32::default(); cw * ph];
        let mut scratch = self.r2c.make_scratch_vec();
        for (row, out) in rows.chunks_exact_mut(pw).zip(spec.chunks_exact_mut(cw)) {
            self.r2c
                .process_with_scratch(row, out, &mut scratch)
                .expect("sizes match the plan");
        }
        let mut t = vec![Complex32::default(); cw * ph];
        transpose::transpose(&spec, &mut t, cw, ph);
        self.fft_h.process(&mut t);
        t
    }

    /// The spectrum of `kernel` (`kernel`² samples, centre at the middle) for [`Self::convolve_with`].
    pub fn spectrum(&self, kernel: &[f32]) -> KernelSpectrum {
        let (k, pw, ph) = (self.kernel, self.pw, self.ph);
        let mut rows = vec![0.0f32; pw * ph];
        for y in 0..k {
            rows[y * pw..y * pw + k].copy_from_slice(&kernel[y * k..(y + 1) * k]);
        }
        let scale = 1.0 / (pw * ph) as f32;
        let mut data = self.forward(&mut rows);
        data.iter_mut().for_each(|v| *v *= scale);
        KernelSpectrum { pw, ph, data }
    }

    /// `image` (row-major `width`×`height`) ⊛ `kernel` (`kernel`² samples, centre at the middle); same size out.
    /// Outside the image the nearest edge value is used, so borders do not darken.
    pub fn convolve(&self, image: &[f32], kernel: &[f32]) -> Vec<f32> {
        self.convolve_with(image, &self.spectrum(kernel))
    }

    /// As [`Self::convolve`], with the kernel's spectrum computed beforehand by this convolver's [`Self::spectrum`].
    pub fn convolve_with(&self, image: &[f32], kernel: &KernelSpectrum) -> Vec<f32> {
        let (w, h, pw, ph, cw) = (self.width, self.height, self.pw, self.ph, self.half_width());
        assert!(
            kernel.pw == pw && kernel.ph == ph,
            "kernel spectrum from another convolver"
        );
        let half = self.kernel / 2;
        // Image placed at (half, half), with replicated borders filling the padding around it.
        let mut rows = vec![0.0f32; pw * ph];
        for (y, row) in rows.chunks_exact_mut(pw).enumerate() {
            let sy = (y as isize - half as isize).clamp(0, h as isize - 1) as usize;
            let src = &image[sy * w..(sy + 1) * w];
            for (x, v) in row.iter_mut().enumerate() {
                *v = src[(x as isize - half as isize).clamp(0, w as isize - 1) as usize];
            }
        }
        let mut t = self.forward(&mut rows);
        for (a, b) in t.iter_mut().zip(&kernel.data) {
            *a *= *b;
        }
        self.ifft_h.process(&mut t);
        let mut spec = vec![Complex32::default(); cw * ph];
        transpose::transpose(&t, &mut spec, ph, cw);
        // Output pixel (x, y) sits at padded (x + 2·half, y + 2·half) after the kernel's own offset.
        let mut out = vec![0.0f32; w * h];
        let mut line = vec![0.0f32; pw];
        let mut scratch = self.c2r.make_scratch_vec();
        for y in 0..h {
            let bins = &mut spec[(y + 2 * half) * cw..(y + 2 * half + 1) * cw];
            // A real image's row spectrum has real DC and Nyquist bins; drop rounding residue.
            bins[0].im = 0.0;
            bins[cw - 1].im = 0.0;
            self.c2r
                .process_with_scratch(bins, &mut line, &mut scratch)
                .expect("sizes match the plan");
            out[y * w..(y + 1) * w].copy_from_slice(&line[2 * half..2 * half + w]);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_delta_kernel_is_the_identity_and_a_shifted_delta_shifts() {
        let (w, h) = (20, 15);
        let img: Vec<f32> = (0..w * h).map(|i| (i % 7) as f32).collect();
        let mut k = vec![0.0f32; 25];
        k[12] = 1.0;
        let out = Convolver::new(w, h, 5).convolve(&img, &k);
        for (a, b) in out.iter().zip(&img) {
            assert!((a - b).abs() < 1e-4);
        }
        // Kernel weight one to the right of centre: output(x) = input(x − 1).
        let mut k = vec![0.0f32; 25];
        k[13] = 1.0;
        let out = Convolver::new(w, h, 5).convolve(&img, &k);
        assert!((out[5 * w + 6] - img[5 * w + 5]).abs() < 1e-4);
    }

    #[test]
    fn matches_direct_convolution_with_replicated_edges() {
        let (w, h, k) = (23, 17, 7);
        let img: Vec<f32> = (0..w * h).map(|i| ((i * 37 % 101) as f32).sin()).collect();
        let kernel: Vec<f32> = (0..k * k)
            .map(|i| ((i * 13 % 29) as f32 / 29.0) - 0.3)
            .collect();
        let conv = Convolver::new(w, h, k);
        let spectrum = conv.spectrum(&kernel);
        let out = conv.convolve_with(&img, &spectrum);
        let half = (k / 2) as isize;
        let at = |x: isize, y: isize| {
            img[y.clamp(0, h as isize - 1) as usize * w + x.clamp(0, w as isize - 1) as usize]
        };
        for y in 0..h as isize {
            for x in 0..w as isize {
                let mut direct = 0.0;
                for j in -half..=half {
                    for i in -half..=half {
                        direct += kernel[((j + half) * k as isize + i + half) as usize]
                            * at(x - i, y - j);
                    }
                }
                assert!((out[y as usize * w + x as usize] - direct).abs() < 1e-4);
            }
        }
    }

    #[test]
    fn flat_images_stay_flat_to_the_edges() {
        let img = vec![0.5f32; 30 * 20];
        let k = vec![1.0 / 49.0; 49];
        let out = Convolver::new(30, 20, 7).convolve(&img, &k);
        assert!(out.iter().all(|v| (v - 0.5).abs() < 1e-4));
    }
}
