//! Phase masks: the separable polynomial family P(x, y) = exp{i 2π [f(x) + f(y)]} of the paper (Sec. 5.B), and a
//! non-separable Zernike series for comparison.

use crate::zernike::ZernikeSeries;

/// A mask's phase, waves at the working wavelength over the normalised pupil.
#[derive(Debug, Clone, PartialEq)]
pub enum MaskPhase {
    Separable(SeparablePolynomial),
    Zernike(ZernikeSeries),
}

impl MaskPhase {
    pub fn waves(&self, x: f64, y: f64) -> f64 {
        match self {
            MaskPhase::Separable(p) => p.waves(x, y),
            MaskPhase::Zernike(z) => z.waves(x, y),
        }
    }

    /// The separable polynomial, if the mask is one.
    pub fn separable(&self) -> Option<&SeparablePolynomial> {
        match self {
            MaskPhase::Separable(p) => Some(p),
            MaskPhase::Zernike(_) => None,
        }
    }

    /// Peak-to-valley and slope over the unit disk on a `samples`² grid (see [`SeparablePolynomial::stats`]).
    pub fn stats(&self, waves_to_sag_um: f64, radius_mm: f64, samples: usize) -> MaskStats {
        match self {
            MaskPhase::Separable(p) => p.stats(waves_to_sag_um, radius_mm, samples),
            MaskPhase::Zernike(z) => {
                grid_stats(|x, y| z.waves(x, y), waves_to_sag_um, radius_mm, samples)
            }
        }
    }
}

/// PV and largest slope of any phase over the unit disk on a grid; the slope by central differences.
pub fn grid_stats(
    waves: impl Fn(f64, f64) -> f64,
    waves_to_sag_um: f64,
    radius_mm: f64,
    samples: usize,
) -> MaskStats {
    let samples = samples.max(3);
    let step = 2.0 / (samples - 1) as f64;
    let h = 1e-5;
    let (mut lo, mut hi, mut slope2) = (f64::INFINITY, f64::NEG_INFINITY, 0.0f64);
    for j in 0..samples {
        let y = -1.0 + step * j as f64;
        for i in 0..samples {
            let x = -1.0 + step * i as f64;
            if x * x + y * y > 1.0 + 1e-12 {
                continue;
            }
            let v = waves(x, y);
            lo = lo.min(v);
            hi = hi.max(v);
            let gx = (waves(x + h, y) - waves(x - h, y)) / (2.0 * h);
            let gy = (waves(x, y + h) - waves(x, y - h)) / (2.0 * h);
            slope2 = slope2.max(gx * gx + gy * gy);
        }
    }
    let pv_waves = hi - lo;
    MaskStats {
        pv_waves,
        pv_sag_um: pv_waves * waves_to_sag_um,
        max_slope_mrad: slope2.sqrt() * waves_to_sag_um / radius_mm,
    }
}

/// A separable polynomial phase f(x) + g(y), f(x) = Σ c_k x^k, in waves at the working wavelength, with x and y
/// normalised to the pupil radius. The paper's masks have g = f; a decentred mask ([`Self::decentered`]) does not.
#[derive(Debug, Clone, PartialEq)]
pub struct SeparablePolynomial {
    coefficients_waves: Vec<f64>,
    /// g's coefficients when they differ from f's.
    y_coefficients_waves: Option<Vec<f64>>,
}

/// Peak-to-valley and slope of a mask, as a fabricator needs them.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct MaskStats {
    /// Peak-to-valley phase over the clear aperture, waves at the working wavelength.
    pub pv_waves: f64,
    /// Peak-to-valley sag over the clear aperture, µm of the mask material.
    pub pv_sag_um: f64,
    /// Largest surface slope |∇h| over the clear aperture, mrad (µm of sag per mm).
    pub max_slope_mrad: f64,
}

impl SeparablePolynomial {
    /// `coefficients_waves[k]` multiplies x^k (and y^k).
    pub fn new(coefficients_waves: Vec<f64>) -> Self {
        Self {
            coefficients_waves,
            y_coefficients_waves: None,
        }
    }

    /// f(x) + g(y) with different polynomials.
    pub fn with_axes(x_waves: Vec<f64>, y_waves: Vec<f64>) -> Self {
        if x_waves == y_waves {
            return Self::new(x_waves);
        }
        Self {
            coefficients_waves: x_waves,
            y_coefficients_waves: Some(y_waves),
        }
    }

    /// The mask moved by (dx, dy) pupil radii: f(x − dx) + g(y − dy), expanded exactly (binomial theorem).
    pub fn decentered(&self, dx: f64, dy: f64) -> Self {
        let shift = |c: &[f64], d: f64| -> Vec<f64> {
            let mut out = vec![0.0; c.len()];
            for (k, &ck) in c.iter().enumerate() {
                let mut binom = 1.0;
                for j in (0..=k).rev() {
                    // C(k, j)·x^j·(−d)^(k−j)
                    out[j] += ck * binom * (-d).powi((k - j) as i32);
                    binom = binom * j as f64 / (k - j + 1) as f64;
                }
            }
            out
        };
        Self::with_axes(
            shift(&self.coefficients_waves, dx),
            shift(self.y_coefficients_waves(), dy),
        )
    }

    /// The off-the-shelf cubic a·(x³ + y³).
    pub fn cubic(a_waves: f64) -> Self {
        Self::new(vec![0.0, 0.0, 0.0, a_waves])
    }

    /// f's coefficients (x^k).
    pub fn coefficients_waves(&self) -> &[f64] {
        &self.coefficients_waves
    }

    /// g's coefficients (y^k).
    pub fn y_coefficients_waves(&self) -> &[f64] {
        self.y_coefficients_waves
            .as_deref()
            .unwrap_or(&self.coefficients_waves)
    }

    /// f(x) in waves (Horner).
    pub fn f(&self, x: f64) -> f64 {
        horner(&self.coefficients_waves, x)
    }

    /// g(y) in waves.
    pub fn g(&self, y: f64) -> f64 {
        horner(self.y_coefficients_waves(), y)
    }

    /// f′(x) in waves per unit normalised coordinate.
    pub fn df(&self, x: f64) -> f64 {
        derivative(&self.coefficients_waves, x)
    }

    /// g′(y).
    pub fn dg(&self, y: f64) -> f64 {
        derivative(self.y_coefficients_waves(), y)
    }

    /// Phase f(x) + g(y) in waves.
    pub fn waves(&self, x: f64, y: f64) -> f64 {
        self.f(x) + self.g(y)
    }

    /// Peak-to-valley phase and slope over the unit disk, sampled on a `samples`² grid (1001 is ample for
    /// polynomials up to order ~20). `waves_to_sag_um` converts waves to sag; `radius_mm` is the pupil radius.
    pub fn stats(&self, waves_to_sag_um: f64, radius_mm: f64, samples: usize) -> MaskStats {
        let samples = samples.max(3);
        let (mut lo, mut hi, mut slope2) = (f64::INFINITY, f64::NEG_INFINITY, 0.0f64);
        let step = 2.0 / (samples - 1) as f64;
        let coords: Vec<f64> = (0..samples).map(|i| -1.0 + step * i as f64).collect();
        let fx: Vec<f64> = coords.iter().map(|&x| self.f(x)).collect();
        let dfx: Vec<f64> = coords.iter().map(|&x| self.df(x)).collect();
        let gy: Vec<f64> = coords.iter().map(|&y| self.g(y)).collect();
        let dgy: Vec<f64> = coords.iter().map(|&y| self.dg(y)).collect();
        for (j, &y) in coords.iter().enumerate() {
            for (i, &x) in coords.iter().enumerate() {
                if x * x + y * y <= 1.0 + 1e-12 {
                    let v = fx[i] + gy[j];
                    lo = lo.min(v);
                    hi = hi.max(v);
                    slope2 = slope2.max(dfx[i] * dfx[i] + dgy[j] * dgy[j]);
                }
            }
        }
        let pv_waves = hi - lo;
        MaskStats {
            pv_waves,
            pv_sag_um: pv_waves * waves_to_sag_um,
            max_slope_mrad: slope2.sqrt() * waves_to_sag_um / radius_mm,
        }
    }
}

fn horner(c: &[f64], x: f64) -> f64 {
    c.iter().rev().fold(0.0, |acc, &c| acc * x + c)
}

fn derivative(c: &[f64], x: f64) -> f64 {
    c.iter()
        .enumerate()
        .skip(1)
        .rev()
        .fold(0.0, |acc, (k, &c)| acc * x + k as f64 * c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_decentred_mask_is_the_same_surface_moved() {
        let m = SeparablePolynomial::new(vec![0.1, -0.4, 1.5, 19.6, 0.0, -2.0]);
        let d = m.decentered(0.03, -0.05);
        for (x, y) in [(0.2, -0.7), (-0.9, 0.1), (0.0, 0.0), (0.5, 0.5)] {
            assert!((d.waves(x, y) - m.waves(x - 0.03, y + 0.05)).abs() < 1e-12);
        }
        assert_ne!(d.coefficients_waves(), d.y_coefficients_waves());
        assert_eq!(m.decentered(0.0, 0.0), m);
    }

    #[test]
    fn cubic_pv_over_disk_is_2a() {
        let m = SeparablePolynomial::cubic(19.6);
        let s = m.stats(1.0, 1.0, 1001);
        assert!((s.pv_waves - 39.2).abs() < 1e-9, "{s:?}");
        // |∇(a(x³+y³))| = 3a·sqrt(x⁴+y⁴) is largest at (±1, 0): 3a.
        assert!((s.max_slope_mrad - 3.0 * 19.6).abs() < 1e-9, "{s:?}");
    }

    #[test]
    fn horner_and_derivative_agree_with_direct_sums() {
        let m = SeparablePolynomial::new(vec![0.5, -1.0, 2.0, 0.0, 3.0]);
        for &x in &[-1.0f64, -0.3, 0.0, 0.7, 1.0] {
            let f = 0.5 - x + 2.0 * x * x + 3.0 * x.powi(4);
            let df = -1.0 + 4.0 * x + 12.0 * x.powi(3);
            assert!((m.f(x) - f).abs() < 1e-12);
            assert!((m.df(x) - df).abs() < 1e-12);
        }
    }
}
