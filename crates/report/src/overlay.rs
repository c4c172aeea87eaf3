//! Debug pictures of a segmentation: circles, eyelids and noise mask over the eye, and the unwrapped texture.

use std::path::Path;

use wfiris_image::GreyImage;
use wfiris_iris::segment::{MASK_LASH, MASK_SPECULAR};
use wfiris_iris::Encoded;

use crate::error::{ReportError, Result};

/// Writes `<stem>-overlay.png` (pupil green, limbus red, eyelids blue, lashes yellow, reflections magenta) and
/// `<stem>-texture.png` into `dir`.
pub fn write_debug(dir: &Path, stem: &str, img: &GreyImage, enc: &Encoded) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| ReportError::io(dir, e))?;
    let (w, h) = (img.width(), img.height());
    let mut rgb = image::RgbImage::new(w as u32, h as u32);
    let seg = &enc.segmentation;
    for y in 0..h {
        for x in 0..w {
            let v = (img.at(x, y).clamp(0.0, 1.0) * 255.0) as u8;
            let flags = seg.noise[y * w + x];
            let px = if flags & MASK_SPECULAR != 0 {
                [255, 0, 255]
            } else if flags & MASK_LASH != 0 {
                [v / 2 + 127, v / 2 + 127, v / 4]
            } else {
                [v, v, v]
            };
            rgb.put_pixel(x as u32, y as u32, image::Rgb(px));
        }
    }
    let mut dot = |x: f32, y: f32, c: [u8; 3]| {
        if x >= 0.0 && y >= 0.0 && (x as usize) < w && (y as usize) < h {
            rgb.put_pixel(x as u32, y as u32, image::Rgb(c));
        }
    };
    for k in 0..1440 {
        let t = (k as f32 / 4.0).to_radians();
        let (px, py) = seg.pupil.point(t);
        dot(px, py, [0, 255, 0]);
        let (lx, ly) = seg.limbus.point(t);
        dot(lx, ly, [255, 40, 40]);
    }
    for lid in [seg.upper_lid, seg.lower_lid].into_iter().flatten() {
        for x in 0..w {
            dot(x as f32, lid.y_at(x as f32), [60, 120, 255]);
        }
    }
    let overlay = dir.join(format!("{stem}-overlay.png"));
    let mut png = std::io::Cursor::new(Vec::new());
    rgb.write_to(&mut png, image::ImageFormat::Png)
        .expect("PNG encoding into memory does not fail");
    wfiris_image::write_atomic(&overlay, png.get_ref())
        .map_err(|e| ReportError::io(&overlay, e))?;
    enc.texture
        .to_image()
        .save_png(&dir.join(format!("{stem}-texture.png")))?;
    Ok(())
}
