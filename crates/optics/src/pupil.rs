//! The pupil phase: a sum of aberration and mask terms over the normalised pupil (x, y), x² + y² ≤ 1.

use crate::mask::SeparablePolynomial;
use crate::seidel::FieldAberrations;
use crate::zernike::ZernikeSeries;

/// One term of the pupil phase, in waves.
#[derive(Debug, Clone, PartialEq)]
pub enum PhaseTerm {
    /// Defocus W020·ρ² (Hopkins' wave aberration coefficient, waves).
    Defocus { w020_waves: f64 },
    /// Primary spherical aberration W040·ρ⁴ (waves).
    Spherical { w040_waves: f64 },
    /// A separable mask f(x) + f(y).
    Separable(SeparablePolynomial),
    /// A non-separable mask, Σ c_j Z_j.
    Zernike(ZernikeSeries),
    /// The field aberrations of an off-axis point (coma, astigmatism, field curvature, distortion; waves, each with
    /// its power of the field height), the field towards the unit `direction` (cos ψ, sin ψ) in the pupil:
    /// W131·ρ²t + W222·t² + W220·ρ² + W311·t with t = x cos ψ + y sin ψ (Hopkins' coefficients).
    Field {
        aberrations: FieldAberrations,
        direction: (f64, f64),
    },
}

impl PhaseTerm {
    /// The term's phase in waves at normalised pupil coordinates (x, y).
    pub fn waves(&self, x: f64, y: f64) -> f64 {
        match self {
            PhaseTerm::Defocus { w020_waves } => w020_waves * (x * x + y * y),
            PhaseTerm::Spherical { w040_waves } => {
                let r2 = x * x + y * y;
                w040_waves * r2 * r2
            }
            PhaseTerm::Separable(poly) => poly.waves(x, y),
            PhaseTerm::Zernike(z) => z.waves(x, y),
            PhaseTerm::Field {
                aberrations: a,
                direction: (c, s),
            } => {
                let (r2, t) = (x * x + y * y, x * c + y * s);
                a.w131_waves * r2 * t + a.w222_waves * t * t + a.w220_waves * r2 + a.w311_waves * t
            }
        }
    }

    /// Whether the term depends on ρ alone (so that one quadrant of the pupil gives the rest by symmetry).
    pub fn is_radial(&self) -> bool {
        matches!(
            self,
            PhaseTerm::Defocus { .. } | PhaseTerm::Spherical { .. }
        )
    }

    /// The coefficients of f and g when the term is f(x) + g(y), so that it costs O(N) instead of O(N²) to
    /// evaluate.
    fn separable_coefficients(&self) -> Option<(Vec<f64>, Vec<f64>)> {
        match self {
            PhaseTerm::Defocus { w020_waves } => {
                let c = vec![0.0, 0.0, *w020_waves];
                Some((c.clone(), c))
            }
            PhaseTerm::Separable(poly) => Some((
                poly.coefficients_waves().to_vec(),
                poly.y_coefficients_waves().to_vec(),
            )),
            PhaseTerm::Spherical { w040_waves } if *w040_waves == 0.0 => {
                Some((Vec::new(), Vec::new()))
            }
            PhaseTerm::Spherical { .. } | PhaseTerm::Zernike(_) | PhaseTerm::Field { .. } => None,
        }
    }
}

/// The pupil phase at one object distance: a sum of [`PhaseTerm`]s (waves).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PupilPhase {
    pub terms: Vec<PhaseTerm>,
}

impl PupilPhase {
    pub fn new(terms: Vec<PhaseTerm>) -> Self {
        Self { terms }
    }

    /// Total phase in waves at (x, y).
    pub fn waves(&self, x: f64, y: f64) -> f64 {
        self.terms.iter().map(|t| t.waves(x, y)).sum()
    }

    /// Splits the phase into one separable polynomial (the sum of all separable terms) and the other terms.
    pub fn split(&self) -> (SeparablePolynomial, Vec<&PhaseTerm>) {
        let (mut sx, mut sy): (Vec<f64>, Vec<f64>) = (Vec::new(), Vec::new());
        let mut rest = Vec::new();
        let add = |sum: &mut Vec<f64>, c: Vec<f64>| {
            if sum.len() < c.len() {
                sum.resize(c.len(), 0.0);
            }
            for (s, v) in sum.iter_mut().zip(c) {
                *s += v;
            }
        };
        for term in &self.terms {
            match term.separable_coefficients() {
                Some((cx, cy)) => {
                    add(&mut sx, cx);
                    add(&mut sy, cy);
                }
                None => rest.push(term),
            }
        }
        (SeparablePolynomial::with_axes(sx, sy), rest)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn split_reproduces_the_total_phase() {
        let phase = PupilPhase::new(vec![
            PhaseTerm::Defocus { w020_waves: 3.0 },
            PhaseTerm::Spherical { w040_waves: 0.7 },
            PhaseTerm::Separable(SeparablePolynomial::cubic(19.6).decentered(0.02, -0.01)),
        ]);
        let (sep, rest) = phase.split();
        assert_eq!(rest.len(), 1);
        for &(x, y) in &[(0.1, 0.2), (-0.5, 0.6), (0.7, -0.7)] {
            let split: f64 = sep.waves(x, y) + rest.iter().map(|t| t.waves(x, y)).sum::<f64>();
            assert!((split - phase.waves(x, y)).abs() < 1e-12);
        }
    }
}
