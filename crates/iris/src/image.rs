//! Grey images: reading eye images from disk (PNG, JPEG, BMP, TIFF, PGM; 8 or 16 bit; RGB turned to grey) and the
//! sampling operations segmentation and normalisation need.

use std::path::Path;

use crate::error::{IrisError, Result};

/// A grey image with values in [0, 1], row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct GreyImage {
    width: usize,
    height: usize,
    data: Vec<f32>,
}

/// Largest side accepted when reading a file, pixels.
pub const MAX_SIDE_PX: u32 = 16_384;
/// Largest decoded size accepted, bytes.
pub const MAX_DECODED_BYTES: u64 = 512 << 20;

impl GreyImage {
    /// An image from row-major samples in [0, 1].
    pub fn new(width: usize, height: usize, data: Vec<f32>) -> Result<Self> {
        if width == 0 || height == 0 || data.len() != width * height {
            return Err(IrisError::param(
                "image",
                format!(
                    "{} samples do not make a {width}×{height} image",
                    data.len()
                ),
            ));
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

    pub fn width(&self) -> usize {
        self.width
    }

    pub fn height(&self) -> usize {
        self.height
    }

    pub fn data(&self) -> &[f32] {
        &self.data
    }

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
        let i = y0 * self.width + x0;
        let top = self.data[i] + (self.data[i + 1] - self.data[i]) * fx;
        let bottom = self.data[i + self.width]
            + (self.data[i + self.width + 1] - self.data[i + self.width]) * fx;
        Some(top + (bottom - top) * fy)
    }

    /// Reads an eye image. 16-bit files whose largest value fits in 10 (or 12) bits are scaled as 10- (or 12-) bit
    /// sensor data; colour is turned to grey (Rec. 601 luma).
    pub fn open(path: &Path) -> Result<Self> {
        let err = |reason: String| IrisError::Image {
            path: path.display().to_string(),
            reason,
        };
        let bytes = std::fs::read(path).map_err(|e| err(e.to_string()))?;
        Self::decode(&bytes).map_err(err)
    }

    /// Decodes an image file held in memory; the error is a reason, without the file name.
    pub fn decode(bytes: &[u8]) -> std::result::Result<Self, String> {
        if bytes.is_empty() {
            return Err("empty file".into());
        }
        let format = image::guess_format(bytes)
            .map_err(|_| "not an image file (unknown format)".to_string())?;
        if format == image::ImageFormat::Jpeg && !bytes.ends_with(&[0xFF, 0xD9]) {
            // Decoders fill a cut-off JPEG with grey without complaint; an eye half missing is not an eye.
            return Err("truncated JPEG (no end-of-image marker)".into());
        }
        let mut reader = image::ImageReader::with_format(std::io::Cursor::new(bytes), format);
        let mut limits = image::Limits::default();
        limits.max_image_width = Some(MAX_SIDE_PX);
        limits.max_image_height = Some(MAX_SIDE_PX);
        limits.max_alloc = Some(MAX_DECODED_BYTES);
        reader.limits(limits);
        let img = reader.decode().map_err(|e| match e {
            image::ImageError::Limits(_) => format!(
                "image too large (limit {MAX_SIDE_PX} px a side, {} MiB decoded)",
                MAX_DECODED_BYTES >> 20
            ),
            other => format!("cannot decode {format:?}: {other}"),
        })?;
        let (width, height) = (img.width() as usize, img.height() as usize);
        if width == 0 || height == 0 {
            return Err("image has no pixels".into());
        }
        let data: Vec<f32> = match img {
            image::DynamicImage::ImageLuma8(g) => {
                g.into_raw().into_iter().map(|v| v as f32 / 255.0).collect()
            }
            image::DynamicImage::ImageLuma16(g) => {
                let raw = g.into_raw();
                let max = raw.iter().copied().max().unwrap_or(0);
                let full = if max <= 1023 {
                    1023.0
                } else if max <= 4095 {
                    4095.0
                } else {
                    65535.0
                };
                raw.into_iter().map(|v| v as f32 / full).collect()
            }
            other => other.to_luma32f().into_raw(),
        };
        Ok(Self {
            width,
            height,
            data,
        })
    }

    /// Writes the image as an 8-bit grey PNG.
    pub fn save_png(&self, path: &Path) -> Result<()> {
        let bytes: Vec<u8> = self
            .data
            .iter()
            .map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8)
            .collect();
        image::GrayImage::from_raw(self.width as u32, self.height as u32, bytes)
            .expect("sizes match")
            .save(path)
            .map_err(|e| IrisError::Image {
                path: path.display().to_string(),
                reason: e.to_string(),
            })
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
        let mut tmp = vec![0.0f32; self.data.len()];
        let mut padded = vec![0.0f32; w + 2 * r];
        for y in 0..h {
            let row = &self.data[y * w..(y + 1) * w];
            padded[..r].fill(row[0]);
            padded[r..r + w].copy_from_slice(row);
            padded[r + w..].fill(row[w - 1]);
            let out = &mut tmp[y * w..(y + 1) * w];
            for (k, &kv) in kernel.iter().enumerate() {
                for (o, &p) in out.iter_mut().zip(&padded[k..k + w]) {
                    *o += kv * p;
                }
            }
        }
        // Columns: whole rows at a time, edge rows repeated.
        let mut out = vec![0.0f32; self.data.len()];
        for y in 0..h {
            let dst = &mut out[y * w..(y + 1) * w];
            for (k, &kv) in kernel.iter().enumerate() {
                let yy = (y as isize + k as isize - radius).clamp(0, h as isize - 1) as usize;
                for (d, &s) in dst.iter_mut().zip(&tmp[yy * w..(yy + 1) * w]) {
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

    fn png_bytes(img: image::DynamicImage) -> Vec<u8> {
        let mut out = std::io::Cursor::new(Vec::new());
        img.write_to(&mut out, image::ImageFormat::Png).unwrap();
        out.into_inner()
    }

    #[test]
    fn decodes_8_and_16_bit_and_colour() {
        let g8 = image::GrayImage::from_fn(4, 3, |x, _| image::Luma([(x * 85) as u8]));
        let img = GreyImage::decode(&png_bytes(g8.into())).unwrap();
        assert_eq!((img.width(), img.height()), (4, 3));
        assert_eq!(img.at(3, 0), 1.0);
        // 10-bit data in a 16-bit container: 1023 is white.
        let g16 = image::ImageBuffer::<image::Luma<u16>, _>::from_fn(2, 2, |x, _| {
            image::Luma([x as u16 * 1023])
        });
        let img = GreyImage::decode(&png_bytes(image::DynamicImage::ImageLuma16(g16))).unwrap();
        assert_eq!(img.at(1, 0), 1.0);
        let rgb = image::RgbImage::from_pixel(2, 2, image::Rgb([255, 255, 255]));
        let img = GreyImage::decode(&png_bytes(rgb.into())).unwrap();
        assert!((img.at(0, 0) - 1.0).abs() < 1e-3);
    }

    #[test]
    fn bad_files_are_errors() {
        assert!(GreyImage::decode(&[]).unwrap_err().contains("empty"));
        assert!(GreyImage::decode(b"hello world, not an image")
            .unwrap_err()
            .contains("not an image"));
        let g8 = image::GrayImage::from_pixel(64, 64, image::Luma([100]));
        let mut jpeg = std::io::Cursor::new(Vec::new());
        image::DynamicImage::from(g8)
            .write_to(&mut jpeg, image::ImageFormat::Jpeg)
            .unwrap();
        let jpeg = jpeg.into_inner();
        assert!(GreyImage::decode(&jpeg).is_ok());
        assert!(GreyImage::decode(&jpeg[..jpeg.len() / 2])
            .unwrap_err()
            .contains("truncated"));
        let png = png_bytes(image::GrayImage::from_pixel(64, 64, image::Luma([100])).into());
        assert!(GreyImage::decode(&png[..png.len() / 2]).is_err());
    }

    #[test]
    fn bilinear_sampling_interpolates_and_refuses_outside() {
        let img = GreyImage::new(2, 2, vec![0.0, 1.0, 0.0, 1.0]).unwrap();
        assert_eq!(img.sample(0.5, 0.5), Some(0.5));
        assert_eq!(img.sample(-0.1, 0.0), None);
        assert_eq!(img.sample(0.0, 1.5), None);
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
