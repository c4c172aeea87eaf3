//! The curves segmentation fits, in pixel coordinates (x right, y down): circles for pupil and limbus, parabolas for
//! the eyelids.

use serde::Serialize;

/// A circle in pixel coordinates (x right, y down).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
pub struct Circle {
    pub x: f32,
    pub y: f32,
    pub r: f32,
}

impl Circle {
    /// The point at angle `theta` (radians, from +x towards +y).
    #[inline]
    pub fn point(&self, theta: f32) -> (f32, f32) {
        (self.x + self.r * theta.cos(), self.y + self.r * theta.sin())
    }
}

/// An eyelid margin: the parabola y = apex_y + curvature·(x − apex_x)², in pixels.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
pub struct Eyelid {
    pub apex_x: f32,
    pub apex_y: f32,
    pub curvature: f32,
}

impl Eyelid {
    #[inline]
    pub fn y_at(&self, x: f32) -> f32 {
        self.apex_y + self.curvature * (x - self.apex_x) * (x - self.apex_x)
    }
}

/// `c` in the coordinates of an image `s` times as large (centre and radius multiplied by `s`).
pub(super) fn scaled(c: Circle, s: f32) -> Circle {
    Circle {
        x: c.x * s,
        y: c.y * s,
        r: c.r * s,
    }
}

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
