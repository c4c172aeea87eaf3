//! The grey image: samples in [0, 1], row-major, and the sampling and filtering operations segmentation,
//! normalisation and capture need.

use crate::error::{ImageError, Result};

/// A grey image with values in [0, 1], row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct GreyImage {
    width: usize,
    height: usize,
    data: Vec<f32>,
}

impl GreyImage {
    /// An image from row-major samples in [0, 1].
    pub fn new(width: usize, height: usize, data: Vec<f32>) -> Result<Self> {
        if width == 0 || height == 0 || data.len() != width * height {
            return Err(ImageError::Invalid {
                field: "image",
                reason: format!(
                    "{} samples do not make a {width}×{height} image",
                    data.len()
                ),
            });
        }
        Ok(Self {
            width,
            height,
            data,
        })
    }

    /// A constant image.
    pub fn filled(width: usize, height: usize, value: f32) -> Self {
        Self {
            width: width.max(1),
            height: height.max(1),
            data: vec![value; width.max(1) * height.max(1)],
        }
    }

    #[inline]
    pub fn width(&self) -> usize {
        self.width
    }

    #[inline]
    pub fn height(&self) -> usize {
        self.height
    }

    #[inline]
    pub fn data(&self) -> &[f32] {
        &self.data
    }

    #[inline]
    pub fn data_mut(&mut self) -> &mut [f32] {
        &mut self.data
    }

    #[inline]
    pub fn at(&self, x: usize, y: usize) -> f32 {
        self.data[y * self.width + x]
    }

    /// Bilinear sample at (x, y) in pixel coordinates (pixel centres at integers); `None` outside the image.
    #[inline]
    pub fn sample(&self, x: f32, y: f32) -> Option<f32> {
        if !(x >= 0.0 && y >= 0.0) {
            return None;
        }
        let (x0, y0) = (x as usize, y as usize);
        if x0 + 1 >= self.width || y0 + 1 >= self.height {
            if x0 + 1 == self.width && y0 < self.height && x == x0 as f32 {
                return Some(self.at(x0, y0));
            }
            return None;
        }
        let (fx, fy) = (x - x0 as f32, y - y0 as f32);
        let (i, w) = (y0 * self.width + x0, self.width);
        // One bounds check for the 2 × 2 block: the four reads are within the slice's known length.
        let block = &self.data[i..i + w + 2];
        let top = block[0] + (block[1] - block[0]) * fx;
        let bottom = block[w] + (block[w + 1] - block[w]) * fx;
        Some(top + (bottom - top) * fy)
    }

    /// Gaussian blur with standard deviation `sigma_px` (separable, edges clamped).
    pub fn blurred(&self, sigma_px: f32) -> GreyImage {
        if sigma_px <= 0.0 {
            return self.clone();
        }
        let radius = (3.0 * sigma_px).ceil() as isize;
        let kernel: Vec<f32> = (-radius..=radius)
            .map(|i| (-(i * i) as f32 / (2.0 * sigma_px * sigma_px)).exp())
            .collect();
        let norm: f32 = kernel.iter().sum();
        let kernel: Vec<f32> = kernel.iter().map(|k| k / norm).collect();
        let (w, h) = (self.width, self.height);
        let r = radius as usize;
        // Rows: copy each into a buffer padded with its edge values, then a plain (vectorisable) convolution.
        // Each output starts from its first tap's product rather than from a zeroed buffer (0 + x = x: the same
        // sums, without a pass over the image to clear it).
        let mut tmp = Vec::with_capacity(self.data.len());
        let mut padded = vec![0.0f32; w + 2 * r];
        for y in 0..h {
            let row = &self.data[y * w..(y + 1) * w];
            padded[..r].fill(row[0]);
            padded[r..r + w].copy_from_slice(row);
            padded[r + w..].fill(row[w - 1]);
            tmp.extend(padded[..w].iter().map(|&p| kernel[0] * p));
            let out = &mut tmp[y * w..(y + 1) * w];
            for (k, &kv) in kernel.iter().enumerate().skip(1) {
                for (o, &p) in out.iter_mut().zip(&padded[k..k + w]) {
                    *o += kv * p;
                }
            }
        }
        // Columns: whole rows at a time, edge rows repeated.
        let mut out = Vec::with_capacity(self.data.len());
        let source_row = |y: usize, k: usize| {
            let yy = (y as isize + k as isize - radius).clamp(0, h as isize - 1) as usize;
            &tmp[yy * w..(yy + 1) * w]
        };
        for y in 0..h {
            out.extend(source_row(y, 0).iter().map(|&s| kernel[0] * s));
            let dst = &mut out[y * w..(y + 1) * w];
            for (k, &kv) in kernel.iter().enumerate().skip(1) {
                for (d, &s) in dst.iter_mut().zip(source_row(y, k)) {
                    *d += kv * s;
                }
            }
        }
        GreyImage {
            width: self.width,
            height: self.height,
            data: out,
        }
    }

    /// Downscaled by an integer `factor` (box average).
    pub fn downscaled(&self, factor: usize) -> GreyImage {
        if factor <= 1 {
            return self.clone();
        }
        let (w, h) = (self.width / factor, self.height / factor);
        let mut data = vec![0.0f32; w.max(1) * h.max(1)];
        let inv = 1.0 / (factor * factor) as f32;
        if factor == 2 && w > 0 && h > 0 {
            // The common case, without the general loop's slicing: the same sums in the same order,
            // ((a + b) + (c + d)) · ¼, so the result is bit-identical.
            for (y, out) in data.chunks_exact_mut(w).take(h).enumerate() {
                let top = &self.data[2 * y * self.width..][..2 * w];
                let bottom = &self.data[(2 * y + 1) * self.width..][..2 * w];
                for ((o, t), b) in out
                    .iter_mut()
                    .zip(top.chunks_exact(2))
                    .zip(bottom.chunks_exact(2))
                {
                    *o = ((t[0] + t[1]) + (b[0] + b[1])) * inv;
                }
            }
            return GreyImage {
                width: w.max(1),
                height: h.max(1),
                data,
            };
        }
        for y in 0..h {
            for x in 0..w {
                let mut acc = 0.0;
                for dy in 0..factor {
                    let row = &self.data[(y * factor + dy) * self.width + x * factor..][..factor];
                    acc += row.iter().sum::<f32>();
                }
                data[y * w + x] = acc * inv;
            }
        }
        GreyImage {
            width: w.max(1),
            height: h.max(1),
            data,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bilinear_sampling_interpolates_and_refuses_outside() {
        let img = GreyImage::new(2, 2, vec![0.0, 1.0, 0.0, 1.0]).unwrap();
        assert_eq!(img.sample(0.5, 0.5), Some(0.5));
        assert_eq!(img.sample(-0.1, 0.0), None);
        assert_eq!(img.sample(0.0, 1.5), None);
    }

    /// The general box average, written out: what the factor-2 fast path must equal bit for bit.
    fn box_average(img: &GreyImage, f: usize) -> Vec<f32> {
        let (w, h) = (img.width() / f, img.height() / f);
        let mut out = Vec::new();
        for y in 0..h {
            for x in 0..w {
                let mut acc = 0.0f32;
                for dy in 0..f {
                    let start = (y * f + dy) * img.width() + x * f;
                    acc += img.data()[start..start + f].iter().sum::<f32>();
                }
                out.push(acc * (1.0 / (f * f) as f32));
            }
        }
        out
    }

    #[test]
    fn downscaling_by_two_equals_the_box_average_bit_for_bit() {
        // Odd sizes: the last column and row are dropped, as by the general loop.
        for (w, h) in [(7, 5), (8, 6), (321, 279)] {
            let data: Vec<f32> = (0..w * h)
                .map(|i| ((i * 7919) % 1009) as f32 / 1009.0)
                .collect();
            let img = GreyImage::new(w, h, data).unwrap();
            let small = img.downscaled(2);
            assert_eq!((small.width(), small.height()), (w / 2, h / 2));
            let expected = box_average(&img, 2);
            assert!(small
                .data()
                .iter()
                .zip(&expected)
                .all(|(a, b)| a.to_bits() == b.to_bits()));
            assert_eq!(img.downscaled(3).data(), &box_average(&img, 3)[..]);
        }
        // Narrower than the factor: no pixel to average, and no panic.
        let thin = GreyImage::new(1, 4, vec![0.5; 4]).unwrap();
        assert_eq!(thin.downscaled(2).width(), 1);
    }

    #[test]
    fn blur_equals_a_direct_separable_convolution_with_edges_repeated() {
        let (w, h, sigma) = (13usize, 9usize, 1.3f32);
        let data: Vec<f32> = (0..w * h).map(|i| ((i * 31) % 17) as f32 / 17.0).collect();
        let img = GreyImage::new(w, h, data.clone()).unwrap();
        let r = (3.0 * sigma).ceil() as isize;
        let g: Vec<f32> = (-r..=r)
            .map(|i| (-(i * i) as f32 / (2.0 * sigma * sigma)).exp())
            .collect();
        let norm: f32 = g.iter().sum();
        let at = |x: isize, y: isize| {
            data[(y.clamp(0, h as isize - 1) as usize) * w + x.clamp(0, w as isize - 1) as usize]
        };
        let blurred = img.blurred(sigma);
        for y in 0..h as isize {
            for x in 0..w as isize {
                let mut direct = 0.0f32;
                for (j, gy) in (-r..=r).zip(&g) {
                    for (i, gx) in (-r..=r).zip(&g) {
                        direct += gx * gy * at(x + i, y + j);
                    }
                }
                direct /= norm * norm;
                let got = blurred.data()[y as usize * w + x as usize];
                assert!(
                    (got - direct).abs() < 1e-5,
                    "({x}, {y}): {got} against {direct}"
                );
            }
        }
    }

    #[test]
    fn blur_preserves_mean() {
        let data: Vec<f32> = (0..100).map(|i| (i % 7) as f32 / 7.0).collect();
        let img = GreyImage::new(10, 10, data).unwrap();
        let b = img.blurred(1.5);
        let mean = |d: &[f32]| d.iter().sum::<f32>() / d.len() as f32;
        assert!((mean(b.data()) - mean(img.data())).abs() < 0.02);
    }
}
