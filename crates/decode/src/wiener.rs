//! The minimum-mean-square-error (Wiener-type) decoding gain over a set of object distances (Wiener 1949; domain
//! notes): G(u) = Σ_k w_k H_k*(u) S(u) / (Σ_k w_k |H_k(u)|² S(u) + N(u)), accumulated one distance at a time so
//! that the 2-D filters of [`crate::filter::design`] and the 1-D filters of the mask design share one formula.

use num_complex::Complex;
use num_traits::Float;

/// The sums of the MMSE gain at one frequency, over the distances added so far.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wiener<T> {
    num: Complex<T>,
    den: T,
}

impl<T: Float> Default for Wiener<T> {
    fn default() -> Self {
        Self {
            num: Complex::new(T::zero(), T::zero()),
            den: T::zero(),
        }
    }
}

impl<T: Float> Wiener<T> {
    /// Adds a distance whose system transfer function here is `h`, with weight `weight` and object power `s`.
    #[inline]
    pub fn add(&mut self, h: Complex<T>, weight: T, s: T) {
        self.num = self.num + h.conj() * (weight * s);
        self.den = self.den + weight * h.norm_sqr() * s;
    }

    /// G = Σ w H* S / (Σ w |H|² S + N), for noise power `noise`.
    #[inline]
    pub fn gain(&self, noise: T) -> Complex<T> {
        self.num / (self.den + noise)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use num_complex::Complex64;

    #[test]
    fn one_distance_without_noise_inverts_the_transfer_function() {
        let h = Complex64::from_polar(0.3, 0.7);
        let mut w = Wiener::default();
        w.add(h, 1.0, 2.0);
        assert!((w.gain(0.0) * h - 1.0).norm() < 1e-12);
        // Noise pulls the gain below the inverse: |G·H| = S|H|²/(S|H|² + N).
        let g = w.gain(0.18);
        assert!(((g * h).re - 0.18 / 0.36).abs() < 1e-12 && (g * h).im.abs() < 1e-12);
    }

    #[test]
    fn two_distances_average_in_the_least_squares_sense() {
        // H₁ = 1, H₂ = −1 (a sign flip): no single gain restores both, the MMSE gain is 0.
        let mut w = Wiener::default();
        w.add(Complex64::new(1.0, 0.0), 0.5, 1.0);
        w.add(Complex64::new(-1.0, 0.0), 0.5, 1.0);
        assert!(w.gain(0.01).norm() < 1e-12);
    }
}
