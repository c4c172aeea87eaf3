//! Encoders: a [`Texture`] in, an [`IrisCode`] out. All three filter each ring of the unwrapped iris along the
//! angle with a quadrature band-pass (via FFT: the iris is periodic in θ, so circular convolution is exact), then
//! quantise the complex response:
//!
//! - [`LogGabor`] — Masek's 1-D log-Gabor, phase quadrant bits (Masek 2003);
//! - [`Gabor`] — Daugman's 2-D Gabor: a Gaussian radial envelope times a complex Gabor along θ (separable), phase
//!   quadrant bits (Daugman 2004);
//! - [`Hilbert`] — the paper's: three band-pass filters, Hilbert transform, emergent phase and instantaneous
//!   frequency, binary thresholds (after Tisse et al. 2002).

mod common;
mod gabor;
mod hilbert;
mod log_gabor;

use serde::{Deserialize, Serialize};

pub use common::{CodeGrid, Encoder};
pub use gabor::Gabor;
pub use hilbert::Hilbert;
pub use log_gabor::LogGabor;

use crate::error::{IrisError, Result};

/// The encoders: spelled `log-gabor`, `gabor`, `hilbert` in files and on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EncoderKind {
    /// Masek's 1-D log-Gabor ([`LogGabor`]).
    LogGabor,
    /// Daugman's 2-D Gabor ([`Gabor`]).
    Gabor,
    /// The paper's Hilbert-transform code ([`Hilbert`]).
    Hilbert,
}

impl EncoderKind {
    pub const ALL: [EncoderKind; 3] = [Self::LogGabor, Self::Gabor, Self::Hilbert];

    pub fn as_str(self) -> &'static str {
        match self {
            Self::LogGabor => "log-gabor",
            Self::Gabor => "gabor",
            Self::Hilbert => "hilbert",
        }
    }
}

impl std::fmt::Display for EncoderKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(self.as_str())
    }
}

impl std::str::FromStr for EncoderKind {
    type Err = String;

    fn from_str(text: &str) -> std::result::Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|k| k.as_str() == text)
            .ok_or_else(|| format!("unknown encoder '{text}' (known: {ENCODERS})"))
    }
}

/// Which encoder, and its settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EncoderConfig {
    pub kind: EncoderKind,
    /// Code length in bits: 2048, 4096, 8192 or 16384.
    pub code_bits: usize,
    /// Centre frequency of the (finest) band, cycles per revolution of the iris.
    pub cycles_per_revolution: f32,
    /// Fraction of the weakest responses whose bits are masked as fragile (Daugman's fragile bits).
    pub fragile_fraction: f32,
    /// A cell is valid when at least this fraction of the texture under the filter's core is.
    pub min_valid_fraction: f32,
}

impl Default for EncoderConfig {
    fn default() -> Self {
        Self {
            kind: EncoderKind::LogGabor,
            code_bits: 2048,
            cycles_per_revolution: 16.0,
            fragile_fraction: 0.2,
            min_valid_fraction: 0.8,
        }
    }
}

/// The encoder names accepted in [`EncoderConfig::kind`].
pub const ENCODERS: &str = "log-gabor, gabor, hilbert";

impl EncoderConfig {
    /// Code grid (rows, cols) with 2 bits a cell.
    pub fn grid(&self) -> Result<(usize, usize)> {
        match self.code_bits {
            2048 => Ok((8, 128)),
            4096 => Ok((8, 256)),
            8192 => Ok((16, 256)),
            16384 => Ok((16, 512)),
            other => Err(IrisError::param(
                "encoder.code_bits",
                format!("{other} is not one of 2048, 4096, 8192, 16384"),
            )),
        }
    }

    /// Builds the encoder for textures of `angular` samples.
    pub fn build(&self, angular: usize) -> Result<Box<dyn Encoder>> {
        let (rows, cols) = self.grid()?;
        if cols > angular {
            return Err(IrisError::param(
                "encoder.code_bits",
                format!(
                    "{} bits need at least {cols} angular samples, the texture has {angular}",
                    self.code_bits
                ),
            ));
        }
        if !(self.cycles_per_revolution > 0.0 && self.cycles_per_revolution < angular as f32 / 4.0)
        {
            return Err(IrisError::param(
                "encoder.cycles_per_revolution",
                format!(
                    "must be in (0, {}) for {angular} angular samples",
                    angular / 4
                ),
            ));
        }
        if !(0.0..0.9).contains(&self.fragile_fraction) {
            return Err(IrisError::param(
                "encoder.fragile_fraction",
                "must be in [0, 0.9)",
            ));
        }
        let grid = CodeGrid {
            rows,
            cols,
            angular,
            fragile_fraction: self.fragile_fraction,
            min_valid_fraction: self.min_valid_fraction,
        };
        let f0 = self.cycles_per_revolution;
        Ok(match self.kind {
            EncoderKind::LogGabor => Box::new(LogGabor::new(grid, f0, 0.5)),
            EncoderKind::Gabor => Box::new(Gabor::new(grid, f0, 0.45)),
            EncoderKind::Hilbert => Box::new(Hilbert::new(grid, f0)),
        })
    }
}
