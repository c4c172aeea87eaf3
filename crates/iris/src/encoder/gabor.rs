//! Daugman's 2-D Gabor phase-quadrant encoder (J. Daugman, "How iris recognition works", IEEE TCSVT 14(1), 2004).

use super::common::{single_band_code, AngularFilter, CodeGrid, Encoder};
use crate::code::IrisCode;
use crate::normalize::Texture;

/// exp(−(r−r₀)²/α²)·exp(−(θ−θ₀)²/β²)·exp(−iω(θ−θ₀)): separable, so a radial Gaussian then an angular Gabor, whose
/// spectrum is a Gaussian of relative width `sigma_on_f` around ω (DC removed).
pub struct Gabor {
    grid: CodeGrid,
    f0: f32,
    sigma_on_f: f32,
    filter: AngularFilter,
}

impl Gabor {
    pub fn new(grid: CodeGrid, f0_cycles: f32, sigma_on_f: f32) -> Self {
        let s = sigma_on_f * f0_cycles;
        let filter = AngularFilter::new(grid.angular, |k| {
            (-(k - f0_cycles).powi(2) / (2.0 * s * s)).exp()
        });
        Self {
            grid,
            f0: f0_cycles,
            sigma_on_f,
            filter,
        }
    }
}

impl Encoder for Gabor {
    fn name(&self) -> &'static str {
        "gabor"
    }

    fn descriptor(&self) -> String {
        format!(
            "gabor;f0={};sigma_on_f={};{}",
            self.f0,
            self.sigma_on_f,
            self.grid.describe()
        )
    }

    fn encode(&self, texture: &Texture) -> IrisCode {
        // The radial envelope spans about two code rows (α ≈ band).
        single_band_code(&self.grid, &self.filter, self.f0, 0.7, texture)
    }
}
