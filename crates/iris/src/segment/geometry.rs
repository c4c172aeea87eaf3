//! Pixel regions of the segmentation's curves (the curves themselves, [`Circle`] and [`wfiris_image::Eyelid`],
//! live in the image crate).

use wfiris_image::Circle;

/// The pixels of a `width` × `height` image covered by the bounding square of `c`, as inclusive ranges.
#[derive(Debug, Clone, Copy)]
pub(super) struct PixelBox {
    pub x0: usize,
    pub x1: usize,
    pub y0: usize,
    pub y1: usize,
}

impl PixelBox {
    /// The bounding square of `c`, clamped to the image.
    pub fn around(c: Circle, width: usize, height: usize) -> Self {
        Self {
            x0: (c.x - c.r).floor().max(0.0) as usize,
            x1: ((c.x + c.r).ceil() as usize).min(width - 1),
            y0: (c.y - c.r).floor().max(0.0) as usize,
            y1: ((c.y + c.r).ceil() as usize).min(height - 1),
        }
    }
}

/// Where the peak lies between samples, in samples from the middle one, −½ … ½: the vertex of the parabola through
/// three neighbouring values `a`, `b`, `c` with `b` the largest; 0 when the three do not curve down or an end is not
/// finite (a neighbour that could not be scored).
pub(super) fn peak_offset(a: f32, b: f32, c: f32) -> f32 {
    let d = a - 2.0 * b + c;
    if a.is_finite() && c.is_finite() && d < 0.0 {
        (0.5 * (a - c) / d).clamp(-0.5, 0.5)
    } else {
        0.0
    }
}
