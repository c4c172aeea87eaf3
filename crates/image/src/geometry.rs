//! Eye geometry in pixel coordinates (x right, y down): the circles that bound the iris, eyelid margins, and
//! Daugman's rubber-sheet mapping between them.

use serde::{Deserialize, Serialize};

/// A circle in pixel coordinates (x right, y down).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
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

    /// The circle with centre and radius multiplied by `s` (a change of image scale).
    #[inline]
    pub fn scaled(&self, s: f32) -> Circle {
        Circle {
            x: self.x * s,
            y: self.y * s,
            r: self.r * s,
        }
    }

    /// Whether (x, y) lies strictly inside.
    #[inline]
    pub fn contains(&self, x: f32, y: f32) -> bool {
        (x - self.x).powi(2) + (y - self.y).powi(2) < self.r * self.r
    }
}

/// An eyelid margin: the parabola y = apex_y + curvature·(x − apex_x)², in pixels.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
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

    /// The same margin in an image scaled by `s`.
    #[inline]
    pub fn scaled(&self, s: f32) -> Eyelid {
        Eyelid {
            apex_x: self.apex_x * s,
            apex_y: self.apex_y * s,
            curvature: self.curvature / s,
        }
    }
}

/// Daugman's rubber-sheet point: x(r, θ) = (1 − r)·x_p(θ) + r·x_l(θ), for the direction (cos θ, sin θ) (Daugman,
/// "How iris recognition works", IEEE TCSVT 14(1), 2004).
#[inline]
pub fn rubber_sheet_point(
    pupil: Circle,
    limbus: Circle,
    cos_t: f32,
    sin_t: f32,
    r: f32,
) -> (f32, f32) {
    rubber_sheet_between(rubber_sheet_ends(pupil, limbus, cos_t, sin_t), r)
}

/// The pupil and limbus boundary points [x_p, y_p, x_l, y_l] in the direction (cos θ, sin θ): what
/// [`rubber_sheet_point`] interpolates between, computed once per direction when many radii are sampled.
#[inline]
pub fn rubber_sheet_ends(pupil: Circle, limbus: Circle, cos_t: f32, sin_t: f32) -> [f32; 4] {
    [
        pupil.x + pupil.r * cos_t,
        pupil.y + pupil.r * sin_t,
        limbus.x + limbus.r * cos_t,
        limbus.y + limbus.r * sin_t,
    ]
}

/// The rubber-sheet point at `r` between boundary points from [`rubber_sheet_ends`] (the same value as
/// [`rubber_sheet_point`]).
#[inline]
pub fn rubber_sheet_between([xp, yp, xl, yl]: [f32; 4], r: f32) -> (f32, f32) {
    ((1.0 - r) * xp + r * xl, (1.0 - r) * yp + r * yl)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rubber_sheet_runs_from_pupil_to_limbus() {
        let pupil = Circle {
            x: 10.0,
            y: 12.0,
            r: 5.0,
        };
        let limbus = Circle {
            x: 11.0,
            y: 11.0,
            r: 20.0,
        };
        let t = 0.7f32;
        let (c, s) = (t.cos(), t.sin());
        let at = |r| rubber_sheet_point(pupil, limbus, c, s, r);
        let close =
            |a: (f32, f32), b: (f32, f32)| (a.0 - b.0).abs() < 1e-5 && (a.1 - b.1).abs() < 1e-5;
        assert!(close(at(0.0), pupil.point(t)));
        assert!(close(at(1.0), limbus.point(t)));
        let mid = at(0.5);
        assert!(close(
            mid,
            (
                (pupil.point(t).0 + limbus.point(t).0) / 2.0,
                (pupil.point(t).1 + limbus.point(t).1) / 2.0
            )
        ));
    }

    #[test]
    fn scaling_is_a_change_of_pixel_units() {
        let lid = Eyelid {
            apex_x: 40.0,
            apex_y: 20.0,
            curvature: 0.01,
        };
        let half = lid.scaled(0.5);
        // The same margin point, in half-size pixels.
        assert!((half.y_at(30.0) - 0.5 * lid.y_at(60.0)).abs() < 1e-5);
        let c = Circle {
            x: 2.0,
            y: 4.0,
            r: 6.0,
        }
        .scaled(2.0);
        assert_eq!(
            c,
            Circle {
                x: 4.0,
                y: 8.0,
                r: 12.0
            }
        );
        assert!(c.contains(4.0, 19.9) && !c.contains(4.0, 20.1));
    }
}
