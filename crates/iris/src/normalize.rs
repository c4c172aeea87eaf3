//! Daugman's rubber sheet: the iris annulus unwrapped to Φ angular × P radial samples, its noise mask carried along.

use serde::{Deserialize, Serialize};

use wfiris_image::{rubber_sheet_between, rubber_sheet_ends, GreyImage};

use crate::segment::Segmentation;

/// Rubber-sheet settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NormalizeConfig {
    /// Angular samples Φ (columns), over 0..2π.
    pub angular: usize,
    /// Radial samples P (rows), from the pupil towards the limbus.
    pub radial: usize,
    /// Part of the pupil→limbus span sampled, as fractions (0 = pupil boundary, 1 = limbus).
    #[serde(deserialize_with = "wfiris_config::exact::pair")]
    pub radial_range: (f32, f32),
}

impl Default for NormalizeConfig {
    fn default() -> Self {
        Self {
            angular: 512,
            radial: 64,
            radial_range: (0.03, 0.88),
        }
    }
}

/// The unwrapped iris: `radial` rows × `angular` columns, row 0 next to the pupil; column j at θ = 2πj/Φ, measured
/// from +x towards +y (image coordinates).
#[derive(Debug, Clone, PartialEq)]
pub struct Texture {
    pub angular: usize,
    pub radial: usize,
    pub values: Vec<f32>,
    pub valid: Vec<bool>,
}

impl Texture {
    /// Fraction of valid samples.
    pub fn valid_fraction(&self) -> f32 {
        self.valid.iter().filter(|&&v| v).count() as f32 / self.valid.len().max(1) as f32
    }

    /// The texture as an image (invalid samples black) for debugging.
    pub fn to_image(&self) -> GreyImage {
        let data = self
            .values
            .iter()
            .zip(&self.valid)
            .map(|(&v, &ok)| if ok { v } else { 0.0 })
            .collect();
        GreyImage::new(self.angular, self.radial, data).expect("sizes match")
    }
}

/// Unwraps the iris of `img` as segmented by `seg`.
pub fn normalize(img: &GreyImage, seg: &Segmentation, cfg: &NormalizeConfig) -> Texture {
    let (na, nr) = (cfg.angular.max(8), cfg.radial.max(2));
    let mut values = vec![0.0f32; na * nr];
    let mut valid = vec![false; na * nr];
    let (r0, r1) = cfg.radial_range;
    // Per column, the pupil and limbus boundary points, between which each row's samples lie.
    let ends: Vec<[f32; 4]> = (0..na)
        .map(|j| {
            let t = std::f32::consts::TAU * j as f32 / na as f32;
            rubber_sheet_ends(seg.pupil, seg.limbus, t.cos(), t.sin())
        })
        .collect();
    // Row by row, so that both outputs are written in order.
    for i in 0..nr {
        let r = r0 + (r1 - r0) * i as f32 / (nr - 1) as f32;
        let row = i * na..(i + 1) * na;
        for ((&end, v), ok) in ends
            .iter()
            .zip(&mut values[row.clone()])
            .zip(&mut valid[row])
        {
            let (x, y) = rubber_sheet_between(end, r);
            if let Some(sample) = img.sample(x, y) {
                *v = sample;
                *ok = seg.usable(x, y);
            }
        }
    }
    Texture {
        angular: na,
        radial: nr,
        values,
        valid,
    }
}
