//! Linear convolution of an image with a centred kernel by FFT (zero-padded, edges replicated beyond the image).

use std::sync::Arc;

use num_complex::Complex32;
use rustfft::{Fft, FftPlanner};

/// FFT plans for convolving `width`×`height` images with `kernel`×`kernel` kernels.
pub struct Convolver {
    width: usize,
    height: usize,
    kernel: usize,
    pw: usize,
    ph: usize,
    fft_w: Arc<dyn Fft<f32>>,
    fft_h: Arc<dyn Fft<f32>>,
    ifft_w: Arc<dyn Fft<f32>>,
    ifft_h: Arc<dyn Fft<f32>>,
}

fn good_size(n: usize) -> usize {
    // Smallest 2^a·3^b ≥ n: fast sizes for rustfft.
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
        let mut planner = FftPlanner::new();
        Self {
            width,
            height,
            kernel,
            pw,
            ph,
            fft_w: planner.plan_fft_forward(pw),
            fft_h: planner.plan_fft_forward(ph),
            ifft_w: planner.plan_fft_inverse(pw),
            ifft_h: planner.plan_fft_inverse(ph),
        }
    }

    /// Forward 2-D FFT of `data` (pw wide, ph high); the spectrum is left transposed (ph wide, pw high), which is
    /// all a pointwise product needs and saves a transpose.
    fn forward_transposed(&self, data: &mut Vec<Complex32>, scratch: &mut Vec<Complex32>) {
        self.fft_w.process(data);
        scratch.resize(data.len(), Complex32::default());
        transpose(data, scratch, self.pw, self.ph);
        self.fft_h.process(scratch);
        std::mem::swap(data, scratch);
    }

    /// Inverse of [`Self::forward_transposed`]: a transposed spectrum in, the image (pw wide) out.
    fn inverse_from_transposed(&self, data: &mut Vec<Complex32>, scratch: &mut Vec<Complex32>) {
        self.ifft_h.process(data);
        scratch.resize(data.len(), Complex32::default());
        transpose(data, scratch, self.ph, self.pw);
        self.ifft_w.process(scratch);
        std::mem::swap(data, scratch);
    }

    /// `image` (row-major `width`×`height`) ⊛ `kernel` (`kernel`² samples, centre at the middle); same size out.
    /// Outside the image the nearest edge value is used, so borders do not darken.
    pub fn convolve(&self, image: &[f32], kernel: &[f32]) -> Vec<f32> {
        let (w, h, k, pw, ph) = (self.width, self.height, self.kernel, self.pw, self.ph);
        let half = k / 2;
        let mut a = vec![Complex32::default(); pw * ph];
        // Image placed at (half, half), with replicated borders filling the padding around it.
        for y in 0..ph {
            let sy = (y as isize - half as isize).clamp(0, h as isize - 1) as usize;
            for x in 0..pw {
                let sx = (x as isize - half as isize).clamp(0, w as isize - 1) as usize;
                a[y * pw + x] = Complex32::new(image[sy * w + sx], 0.0);
            }
        }
        let mut b = vec![Complex32::default(); pw * ph];
        for y in 0..k {
            for x in 0..k {
                b[y * pw + x] = Complex32::new(kernel[y * k + x], 0.0);
            }
        }
        let mut scratch = Vec::new();
        self.forward_transposed(&mut a, &mut scratch);
        self.forward_transposed(&mut b, &mut scratch);
        let scale = 1.0 / (pw * ph) as f32;
        for (x, y) in a.iter_mut().zip(&b) {
            *x = *x * *y * scale;
        }
        self.inverse_from_transposed(&mut a, &mut scratch);
        // Output pixel (x, y) sits at padded (x + 2·half, y + 2·half) after the kernel's own offset.
        let mut out = vec![0.0f32; w * h];
        for y in 0..h {
            for x in 0..w {
                out[y * w + x] = a[(y + 2 * half) * pw + x + 2 * half].re;
            }
        }
        out
    }
}

fn transpose(src: &[Complex32], dst: &mut [Complex32], width: usize, height: usize) {
    transpose::transpose(src, dst, width, height);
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
    fn flat_images_stay_flat_to_the_edges() {
        let img = vec![0.5f32; 30 * 20];
        let k = vec![1.0 / 49.0; 49];
        let out = Convolver::new(30, 20, 7).convolve(&img, &k);
        assert!(out.iter().all(|v| (v - 0.5).abs() < 1e-4));
    }
}
