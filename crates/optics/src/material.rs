//! Refractive indices of the mask materials wfiris knows.

use crate::error::{OpticsError, Result};

/// An optical material for phase masks, with a dispersion model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Material {
    /// Poly(methyl methacrylate), the paper's mask material.
    Pmma,
}

/// Names accepted for [`Material::parse`].
pub const MATERIALS: &str = "PMMA";

/// Cauchy coefficients of PMMA, n(λ) = A + B/λ², fitted through the catalogue indices at the F (486.1 nm, 1.4978)
/// and C (656.3 nm, 1.4892) lines; this gives 1.4938 at 546.1 nm and 1.4862 at 780 nm.
const PMMA_CAUCHY_A: f64 = 1.478_75;
const PMMA_CAUCHY_B_UM2: f64 = 0.004_501;

impl Material {
    pub fn parse(field: &str, name: &str) -> Result<Self> {
        match name.trim().to_ascii_uppercase().as_str() {
            "PMMA" | "ACRYLIC" => Ok(Material::Pmma),
            _ => Err(OpticsError::field(
                field,
                format!("unknown material '{name}' (known: {MATERIALS})"),
            )),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Material::Pmma => "PMMA",
        }
    }

    /// Refractive index at `wavelength_nm` (two-term Cauchy fit; see the constants).
    pub fn refractive_index(self, wavelength_nm: f64) -> f64 {
        let l_um = wavelength_nm * 1e-3;
        match self {
            Material::Pmma => PMMA_CAUCHY_A + PMMA_CAUCHY_B_UM2 / (l_um * l_um),
        }
    }

    /// Phase in waves at `wavelength_nm` produced by `sag_um` of this material in air: (n − 1)·h/λ.
    pub fn sag_um_to_waves(self, sag_um: f64, wavelength_nm: f64) -> f64 {
        (self.refractive_index(wavelength_nm) - 1.0) * sag_um / (wavelength_nm * 1e-3)
    }

    /// Sag in µm that produces `waves` of phase at `wavelength_nm`: h = waves·λ/(n − 1).
    pub fn waves_to_sag_um(self, waves: f64, wavelength_nm: f64) -> f64 {
        waves * wavelength_nm * 1e-3 / (self.refractive_index(wavelength_nm) - 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pmma_matches_catalogue_and_domain_notes() {
        let n = |l| Material::Pmma.refractive_index(l);
        assert!((n(486.1) - 1.4978).abs() < 2e-4);
        assert!((n(656.3) - 1.4892).abs() < 2e-4);
        assert!((n(587.6) - 1.4917).abs() < 5e-4, "n_d {}", n(587.6));
        assert!((n(546.1) - 1.4936).abs() < 5e-4);
        assert!((n(780.0) - 1.486).abs() < 1e-3);
    }

    #[test]
    fn off_the_shelf_element_is_about_19_6_waves_cubic_at_780() {
        // 57 waves peak-to-valley at 546 nm (paper, Sec. 4) → sag → waves at 780 nm; a·(x³+y³) has PV 2a on the disk.
        let sag = Material::Pmma.waves_to_sag_um(57.0, 546.0);
        assert!((sag - 63.0).abs() < 0.5, "sag {sag}");
        let a = Material::Pmma.sag_um_to_waves(sag, 780.0) / 2.0;
        assert!((a - 19.6).abs() < 0.1, "a {a}");
    }
}
