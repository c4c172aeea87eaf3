//! Image files: eye images read from disk (PNG, JPEG, BMP, TIFF, PGM; 8 or 16 bit; colour turned to grey), with
//! limits on size, and written as 8-bit grey PNG. Camera frames with their bit depth are in [`crate::frame`].

use std::path::Path;

use crate::error::{ImageError, Result};
use crate::grey::GreyImage;

/// Largest side accepted when reading a file, pixels.
pub const MAX_SIDE_PX: u32 = 16_384;
/// Largest decoded size accepted, bytes.
pub const MAX_DECODED_BYTES: u64 = 512 << 20;
/// Most pixels accepted (5000 × 5000): a grey image of this size is 100 MB as samples, and segmentation keeps a
/// few working copies of it.
pub const MAX_PIXELS: u64 = 25_000_000;

/// Largest image file read, bytes: a 25 Mpx image (the pixel limit) is at most 100 MB even as 16-bit BMP or TIFF.
pub const MAX_FILE_BYTES: u64 = 256 << 20;

/// The bytes of an image file: a regular file of at most [`MAX_FILE_BYTES`] (a pipe, a device or a larger file is
/// refused unread).
pub fn read_image_file(path: &Path) -> std::io::Result<Vec<u8>> {
    wfiris_config::read_regular_file(path, MAX_FILE_BYTES)
}

/// Writes `bytes` to `path` whole or not at all: into a hidden temporary file beside it, then renamed over it, so
/// that a failure part-way (a full disk, a kill) leaves no partial file and an earlier file intact.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    // A symbolic link is followed (the file it names is replaced, not the link); a device, FIFO or socket is
    // never replaced by a file.
    let resolved;
    let path = match std::fs::symlink_metadata(path) {
        Ok(m) if m.file_type().is_symlink() => {
            resolved = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf());
            resolved.as_path()
        }
        _ => path,
    };
    if let Ok(m) = std::fs::metadata(path) {
        if !m.is_file() {
            return Err(std::io::Error::other(
                "not a regular file (a folder, device or pipe is not replaced)",
            ));
        }
    }
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .map_or("out".into(), |n| n.to_string_lossy().to_string());
    let tmp = dir.join(format!(".{name}.{}.tmp", std::process::id()));
    let result = std::fs::write(&tmp, bytes).and_then(|()| std::fs::rename(&tmp, path));
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

impl GreyImage {
    /// Reads an eye image. 16-bit files whose largest value fits in 10 (or 12) bits are scaled as 10- (or 12-) bit
    /// sensor data; colour is turned to grey (Rec. 601 luma).
    pub fn open(path: &Path) -> Result<Self> {
        let bytes = read_image_file(path).map_err(|e| ImageError::File {
            path: path.display().to_string(),
            reason: e.to_string(),
        })?;
        Self::decode(&bytes).map_err(|e| e.in_file(path))
    }

    /// Decodes an image file held in memory; the error is a reason, without the file name.
    pub fn decode(bytes: &[u8]) -> Result<Self> {
        decode_image(bytes).map_err(ImageError::Decode)
    }

    /// Writes the image as an 8-bit grey PNG.
    pub fn save_png(&self, path: &Path) -> Result<()> {
        let bytes: Vec<u8> = self
            .data()
            .iter()
            .map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8)
            .collect();
        let mut png = std::io::Cursor::new(Vec::new());
        image::GrayImage::from_raw(self.width() as u32, self.height() as u32, bytes)
            .expect("sizes match")
            .write_to(&mut png, image::ImageFormat::Png)
            .expect("PNG encoding into memory does not fail");
        write_atomic(path, png.get_ref()).map_err(|e| ImageError::File {
            path: path.display().to_string(),
            reason: e.to_string(),
        })
    }
}

/// The bit depth a 16-bit PNG declares (crate::frame), if any.
fn declared_bits(bytes: &[u8]) -> Option<u32> {
    crate::frame::png_header(bytes)
        .and_then(|(bits, depth, _)| (depth == png::BitDepth::Sixteen).then_some(bits)?)
}

/// Decodes an image file held in memory, within [`MAX_SIDE_PX`] and [`MAX_DECODED_BYTES`].
fn decode_image(bytes: &[u8]) -> std::result::Result<GreyImage, String> {
    if bytes.is_empty() {
        return Err("empty file".into());
    }
    let format =
        image::guess_format(bytes).map_err(|_| "not an image file (unknown format)".to_string())?;
    if format == image::ImageFormat::Jpeg && !bytes.ends_with(&[0xFF, 0xD9]) {
        // Decoders fill a cut-off JPEG with grey without complaint; an eye half missing is not an eye.
        return Err("truncated JPEG (no end-of-image marker)".into());
    }
    // The header's size first: an image of too many pixels is refused before anything is allocated for it.
    let (w, h) = image::ImageReader::with_format(std::io::Cursor::new(bytes), format)
        .into_dimensions()
        .map_err(|e| format!("cannot decode {format:?}: {e}"))?;
    if w as u64 * h as u64 > MAX_PIXELS {
        return Err(format!(
            "image too large ({w}×{h} px; at most {MAX_PIXELS} pixels)"
        ));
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
        // Some decoders' messages carry Rust debug text (`ChunkType { … }`): not for a user's eyes.
        other if other.to_string().contains(" { ") => {
            format!("cannot decode {format:?}: corrupt or unsupported data")
        }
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
        image::DynamicImage::ImageLuma16(g) if declared_bits(bytes).is_some() => {
            // A frame that states its ADC's depth (sBIT): full-range samples back to DN / (2^B − 1), exactly.
            let levels = ((1u32 << declared_bits(bytes).unwrap_or(16)) - 1) as f64;
            g.into_raw()
                .into_iter()
                .map(|v| ((v as f64 * levels / 65535.0).round() / levels) as f32)
                .collect()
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
    GreyImage::new(width, height, data).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    #[cfg(unix)]
    use std::os::unix::fs::FileTypeExt;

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
    fn atomic_writes_replace_whole_files_and_leave_nothing_on_failure() {
        let dir = std::env::temp_dir().join(format!("wfiris-atomic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("a.txt");
        write_atomic(&f, b"first").unwrap();
        write_atomic(&f, b"second").unwrap();
        assert_eq!(std::fs::read(&f).unwrap(), b"second");
        // Into a folder that does not exist: an error, and no stray temporary file anywhere.
        assert!(write_atomic(&dir.join("missing/b.txt"), b"x").is_err());
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
        // A device is not replaced (as root, a rename over /dev/null would succeed).
        let e = write_atomic(Path::new("/dev/null"), b"x").unwrap_err();
        assert!(e.to_string().contains("not a regular file"), "{e}");
        assert!(std::fs::metadata("/dev/null")
            .unwrap()
            .file_type()
            .is_char_device());
        // A link is followed: the file it names gets the bytes, the link stays a link.
        #[cfg(unix)]
        {
            let link = dir.join("link.txt");
            std::os::unix::fs::symlink(&f, &link).unwrap();
            write_atomic(&link, b"third").unwrap();
            assert!(std::fs::symlink_metadata(&link)
                .unwrap()
                .file_type()
                .is_symlink());
            assert_eq!(std::fs::read(&f).unwrap(), b"third");
        }
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn bad_files_are_errors() {
        assert!(GreyImage::decode(&[])
            .unwrap_err()
            .to_string()
            .contains("empty"));
        assert!(GreyImage::decode(b"hello world, not an image")
            .unwrap_err()
            .to_string()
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
            .to_string()
            .contains("truncated"));
        let png = png_bytes(image::GrayImage::from_pixel(64, 64, image::Luma([100])).into());
        assert!(GreyImage::decode(&png[..png.len() / 2]).is_err());
    }
}
