//! What segmentation hands on: the boundaries, the noise mask, the image quality, and which pixels are usable.

use serde::Serialize;

use wfiris_image::{Circle, Eyelid};

/// Image quality of one segmentation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Quality {
    /// Fraction of the iris annulus not covered by eyelids, lashes or reflections.
    pub usable_iris_fraction: f32,
    pub pupil_iris_ratio: f32,
    /// Mean |Laplacian| over usable iris pixels divided by their standard deviation (higher is sharper).
    pub sharpness: f32,
    /// Michelson contrast between iris and pupil.
    pub contrast: f32,
    pub iris_diameter_px: f32,
    /// Blur of the pupil's edge, σ of the equivalent Gaussian, px ([`crate::pupil_edge_blur_px`]): the scale the
    /// boundaries were searched at; `None` where it could not be measured.
    pub edge_blur_px: Option<f32>,
}

/// Noise-mask flags per pixel.
pub const MASK_LASH: u8 = 1;
pub const MASK_SPECULAR: u8 = 2;
/// A pixel that is not image: past the frame's edge, where a whole-frame search's window repeats the edge
/// ([`crate::locate::Window::mark_outside`]).
pub const MASK_OUTSIDE: u8 = 4;

/// Everything segmentation found in one image.
#[derive(Debug, Clone, PartialEq)]
pub struct Segmentation {
    pub pupil: Circle,
    pub limbus: Circle,
    pub upper_lid: Option<Eyelid>,
    pub lower_lid: Option<Eyelid>,
    /// Per pixel of the image: [`MASK_LASH`] | [`MASK_SPECULAR`] | [`MASK_OUTSIDE`], 0 elsewhere.
    pub noise: Vec<u8>,
    pub width: usize,
    pub quality: Quality,
}

impl Segmentation {
    /// True where (x, y) is iris texture usable for coding: inside the annulus, between the eyelids, not a lash or a
    /// reflection.
    pub fn usable(&self, x: f32, y: f32) -> bool {
        if let Some(lid) = &self.upper_lid {
            if y < lid.y_at(x) {
                return false;
            }
        }
        if let Some(lid) = &self.lower_lid {
            if y > lid.y_at(x) {
                return false;
            }
        }
        if !(x >= -0.5 && y >= -0.5) {
            return false;
        }
        let (xi, yi) = ((x + 0.5) as usize, (y + 0.5) as usize);
        if xi >= self.width {
            return false;
        }
        match self.noise.get(yi * self.width + xi) {
            Some(&flags) => flags == 0,
            None => false,
        }
    }
}
