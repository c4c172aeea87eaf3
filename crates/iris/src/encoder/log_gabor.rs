//! Masek's 1-D log-Gabor encoder (L. Masek, *Recognition of Human Iris Patterns for Biometric Identification*, 2003).

use super::common::{single_band_code, AngularFilter, CodeGrid, Encoder};
use crate::code::IrisCode;
use crate::normalize::Texture;

/// G(f) = exp(−(ln(f/f₀))² / (2·(ln σ/f₀)²)) along θ, one ring per code row.
pub struct LogGabor {
    grid: CodeGrid,
    f0: f32,
    sigma_on_f: f32,
    filter: AngularFilter,
}

impl LogGabor {
    pub fn new(grid: CodeGrid, f0_cycles: f32, sigma_on_f: f32) -> Self {
        let l = sigma_on_f.ln();
        let filter = AngularFilter::new(grid.angular, |k| {
            (-(k / f0_cycles).ln().powi(2) / (2.0 * l * l)).exp()
        });
        Self {
            grid,
            f0: f0_cycles,
            sigma_on_f,
            filter,
        }
    }
}

impl Encoder for LogGabor {
    fn name(&self) -> &'static str {
        "log-gabor"
    }

    fn descriptor(&self) -> String {
        format!(
            "log-gabor;f0={};sigma_on_f={};{}",
            self.f0,
            self.sigma_on_f,
            self.grid.describe()
        )
    }

    fn encode(&self, texture: &Texture) -> IrisCode {
        single_band_code(&self.grid, &self.filter, self.f0, 1.0 / 3.0, texture)
    }
}
