//! Zernike polynomials over the unit disk, Noll's ordering and normalisation (Noll, J. Opt. Soc. Am. 66, 207, 1976):
//! Z_j = √(n+1)·R_n^m(ρ) for m = 0, and √(2(n+1))·R_n^m(ρ)·cos(mθ) (j even) or ·sin(mθ) (j odd) otherwise, so
//! that each has unit RMS over the disk. A [`ZernikeSeries`] is the non-separable mask family.

/// (n, m) of Noll index `j` ≥ 1.
pub fn noll_to_nm(j: usize) -> (usize, usize) {
    let j = j.max(1);
    let mut n = 0;
    while (n + 1) * (n + 2) / 2 < j {
        n += 1;
    }
    // Index within the order, 1-based; the m values of order n run |m| = n%2, n%2, …, pairs at each |m| > 0.
    let k = j - n * (n + 1) / 2;
    let m = if n % 2 == 0 {
        2 * (k / 2)
    } else {
        2 * ((k - 1) / 2) + 1
    };
    (n, m)
}

/// The radial polynomial R_n^m(ρ) (n − m even).
pub fn radial(n: usize, m: usize, rho: f64) -> f64 {
    let mut sum = 0.0;
    let fact = |k: usize| (1..=k).fold(1.0f64, |a, b| a * b as f64);
    for s in 0..=(n - m) / 2 {
        let c = if s % 2 == 0 { 1.0 } else { -1.0 } * fact(n - s)
            / (fact(s) * fact((n + m) / 2 - s) * fact((n - m) / 2 - s));
        sum += c * rho.powi((n - 2 * s) as i32);
    }
    sum
}

/// Z_j at normalised pupil coordinates (x, y).
pub fn zernike(j: usize, x: f64, y: f64) -> f64 {
    let (n, m) = noll_to_nm(j);
    let rho = x.hypot(y);
    let r = radial(n, m, rho);
    if m == 0 {
        ((n + 1) as f64).sqrt() * r
    } else {
        let theta = y.atan2(x);
        let angular = if j.is_multiple_of(2) {
            (m as f64 * theta).cos()
        } else {
            (m as f64 * theta).sin()
        };
        (2.0 * (n + 1) as f64).sqrt() * r * angular
    }
}

/// Σ c_j Z_j, waves at the working wavelength; `coefficients_waves[i]` multiplies Z_{i+1}.
#[derive(Debug, Clone, PartialEq)]
pub struct ZernikeSeries {
    coefficients_waves: Vec<f64>,
    /// The series is evaluated at (x − dx, y − dy): a decentred mask, pupil radii.
    shift: (f64, f64),
    /// Non-zero terms, expanded: c_j·N·Σ_s r_s·ρ^(n−m−2s) times Re or Im of (x + iy)^m.
    terms: Vec<Term>,
}

/// (n, m, cosine) of Fringe (University of Arizona) index `j` in 1..=37: group k holds n + m = 2k, m from k down
/// to 0, a cosine then a sine term for m > 0; term 37 is (12, 0) (Wyant & Creath 1992, Table 2; Zemax's "Zernike
/// Fringe"). `None` beyond 37.
pub fn fringe_to_nm(j: usize) -> Option<(usize, usize, bool)> {
    if j == 37 {
        return Some((12, 0, true));
    }
    let mut index = 0;
    for k in 0..=5 {
        for m in (0..=k).rev() {
            let n = 2 * k - m;
            for cosine in if m == 0 {
                &[true][..]
            } else {
                &[true, false][..]
            } {
                index += 1;
                if index == j {
                    return Some((n, m, *cosine));
                }
            }
        }
    }
    None
}

/// The Noll index of (n, m) and the cosine (or sine) term.
fn noll_index(n: usize, m: usize, cosine: bool) -> usize {
    let first = n * (n + 1) / 2 + 1;
    (first..first + n + 1)
        .find(|&j| noll_to_nm(j) == (n, m) && (m == 0 || j.is_multiple_of(2) == cosine))
        .expect("every (n, m) with n − m even has its Noll terms")
}

/// Fringe coefficients (unnormalised R_n^m·cos/sin mθ, waves; `fringe[i]` multiplies Z_{i+1}) as Noll ones
/// (unit RMS): c_Noll = c_Fringe / √(n + 1) for m = 0, / √(2(n + 1)) otherwise. `None` past term 37.
pub fn fringe_to_noll(fringe: &[f64]) -> Option<Vec<f64>> {
    let mut noll = Vec::new();
    for (i, &c) in fringe.iter().enumerate() {
        let (n, m, cosine) = fringe_to_nm(i + 1)?;
        let j = noll_index(n, m, cosine);
        if noll.len() < j {
            noll.resize(j, 0.0);
        }
        let norm = if m == 0 {
            (n + 1) as f64
        } else {
            2.0 * (n + 1) as f64
        }
        .sqrt();
        noll[j - 1] += c / norm;
    }
    Some(noll)
}

/// Noll coefficients of the same wavefront turned by `angle` radians about the axis (counter-clockwise, from +x
/// towards +y): W'(ρ, θ) = W(ρ, θ − angle). Each (cos mθ, sin mθ) pair (a, b) becomes
/// (a cos mα − b sin mα, a sin mα + b cos mα).
pub fn rotate_noll(coefficients: &[f64], angle: f64) -> Vec<f64> {
    let mut out = coefficients.to_vec();
    for (i, &c) in coefficients.iter().enumerate() {
        let j = i + 1;
        let (n, m) = noll_to_nm(j);
        if m == 0 || !j.is_multiple_of(2) {
            continue;
        }
        // j even is the cosine term; its sine partner is the odd index of the same (n, m).
        let partner = noll_index(n, m, false);
        let b = coefficients.get(partner - 1).copied().unwrap_or(0.0);
        let (sin, cos) = (m as f64 * angle).sin_cos();
        out[i] = c * cos - b * sin;
        if partner > out.len() {
            out.resize(partner, 0.0);
        }
        out[partner - 1] = c * sin + b * cos;
    }
    // Sine terms whose cosine partner lies beyond the list.
    for (i, &b) in coefficients.iter().enumerate() {
        let j = i + 1;
        let (n, m) = noll_to_nm(j);
        if m == 0 || j.is_multiple_of(2) {
            continue;
        }
        let partner = noll_index(n, m, true);
        if partner > coefficients.len() {
            let (sin, cos) = (m as f64 * angle).sin_cos();
            out.resize(out.len().max(partner), 0.0);
            out[partner - 1] = -b * sin;
            out[i] = b * cos;
        }
    }
    out
}

#[derive(Debug, Clone, PartialEq)]
struct Term {
    m: usize,
    cosine: bool,
    /// (power of ρ², coefficient) pairs of R_n^m(ρ)/ρ^m, scaled by c_j and the normalisation.
    radial: Vec<(i32, f64)>,
}

impl ZernikeSeries {
    pub fn new(coefficients_waves: Vec<f64>) -> Self {
        let fact = |k: usize| (1..=k).fold(1.0f64, |a, b| a * b as f64);
        let terms = coefficients_waves
            .iter()
            .enumerate()
            .filter(|(_, c)| **c != 0.0)
            .map(|(i, &c)| {
                let j = i + 1;
                let (n, m) = noll_to_nm(j);
                let norm = if m == 0 {
                    ((n + 1) as f64).sqrt()
                } else {
                    (2.0 * (n + 1) as f64).sqrt()
                };
                let radial = (0..=(n - m) / 2)
                    .map(|s| {
                        let r = if s % 2 == 0 { 1.0 } else { -1.0 } * fact(n - s)
                            / (fact(s) * fact((n + m) / 2 - s) * fact((n - m) / 2 - s));
                        (((n - m) / 2 - s) as i32, c * norm * r)
                    })
                    .collect();
                Term {
                    m,
                    cosine: m == 0 || j.is_multiple_of(2),
                    radial,
                }
            })
            .collect();
        Self {
            coefficients_waves,
            shift: (0.0, 0.0),
            terms,
        }
    }

    /// The mask moved by (dx, dy) pupil radii.
    pub fn decentered(mut self, dx: f64, dy: f64) -> Self {
        self.shift = (self.shift.0 + dx, self.shift.1 + dy);
        self
    }

    pub fn coefficients_waves(&self) -> &[f64] {
        &self.coefficients_waves
    }

    /// Phase in waves at (x, y).
    pub fn waves(&self, x: f64, y: f64) -> f64 {
        let (x, y) = (x - self.shift.0, y - self.shift.1);
        let r2 = x * x + y * y;
        let mut total = 0.0;
        for t in &self.terms {
            // ρ^m·cos mθ and ρ^m·sin mθ are Re and Im of (x + iy)^m.
            let (mut re, mut im) = (1.0, 0.0);
            for _ in 0..t.m {
                (re, im) = (re * x - im * y, re * y + im * x);
            }
            let radial: f64 = t.radial.iter().map(|&(p, c)| c * r2.powi(p)).sum();
            total += radial * if t.cosine { re } else { im };
        }
        total
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noll_indices_follow_the_table() {
        let want = [
            (0, 0),
            (1, 1),
            (1, 1),
            (2, 0),
            (2, 2),
            (2, 2),
            (3, 1),
            (3, 1),
            (3, 3),
            (3, 3),
            (4, 0),
        ];
        for (j, nm) in want.iter().enumerate() {
            assert_eq!(noll_to_nm(j + 1), *nm, "j = {}", j + 1);
        }
    }

    #[test]
    fn a_series_equals_the_sum_of_its_polynomials() {
        let c = vec![
            0.0, 0.3, -0.2, 1.0, 0.5, 0.0, 2.0, -1.0, 0.7, 0.1, 0.4, 0.0, -0.6,
        ];
        let series = ZernikeSeries::new(c.clone());
        for (x, y) in [(0.3, -0.5), (-0.9, 0.1), (0.0, 0.0), (0.6, 0.6)] {
            let direct: f64 = c
                .iter()
                .enumerate()
                .map(|(i, v)| v * zernike(i + 1, x, y))
                .sum();
            assert!((series.waves(x, y) - direct).abs() < 1e-12);
        }
    }

    #[test]
    fn low_orders_are_the_textbook_polynomials_and_orthonormal() {
        let (x, y) = (0.3, -0.5);
        let r2 = x * x + y * y;
        assert!((zernike(4, x, y) - 3f64.sqrt() * (2.0 * r2 - 1.0)).abs() < 1e-12);
        assert!((zernike(11, x, y) - 5f64.sqrt() * (6.0 * r2 * r2 - 6.0 * r2 + 1.0)).abs() < 1e-12);
        // Z8 = √8 (3ρ³ − 2ρ) cos θ (x-coma, Noll's even j ↔ cos).
        assert!((zernike(8, x, y) - 8f64.sqrt() * (3.0 * r2 - 2.0) * x).abs() < 1e-12);
        // ⟨Z_i Z_j⟩ over the disk = δ_ij, by a midpoint rule on a 400² grid.
        let n = 400;
        for (i, j) in [(4, 4), (7, 7), (9, 9), (4, 11), (7, 8), (8, 10), (12, 13)] {
            let (mut s, mut count) = (0.0, 0usize);
            for a in 0..n {
                for b in 0..n {
                    let (x, y) = (
                        (a as f64 + 0.5) / n as f64 * 2.0 - 1.0,
                        (b as f64 + 0.5) / n as f64 * 2.0 - 1.0,
                    );
                    if x * x + y * y <= 1.0 {
                        s += zernike(i, x, y) * zernike(j, x, y);
                        count += 1;
                    }
                }
            }
            let want = if i == j { 1.0 } else { 0.0 };
            assert!(
                (s / count as f64 - want).abs() < 0.01,
                "<Z{i} Z{j}> = {}",
                s / count as f64
            );
        }
    }

    #[test]
    fn fringe_terms_are_the_noll_terms_unnormalised() {
        // Fringe Z4 = 2ρ² − 1 (defocus), Z5 = ρ²cos 2θ, Z9 = 6ρ⁴ − 6ρ² + 1, Z8 = (3ρ³ − 2ρ) sin θ: as Noll Z4/√3,
        // Z6/√6, Z11/√5 and Z7/√8 (Noll's Z6 is the cos 2θ term, Z7 the sin θ coma).
        let pts = [(0.3, 0.4), (-0.6, 0.2), (0.1, -0.9)];
        for (j, want) in [
            (
                4usize,
                Box::new(|x: f64, y: f64| 2.0 * (x * x + y * y) - 1.0)
                    as Box<dyn Fn(f64, f64) -> f64>,
            ),
            (5, Box::new(|x: f64, y: f64| x * x - y * y)),
            (
                9,
                Box::new(|x: f64, y: f64| {
                    let r2 = x * x + y * y;
                    6.0 * r2 * r2 - 6.0 * r2 + 1.0
                }),
            ),
            (
                8,
                Box::new(|x: f64, y: f64| (3.0 * (x * x + y * y) - 2.0) * y),
            ),
        ] {
            let mut fringe = vec![0.0; j];
            fringe[j - 1] = 1.0;
            let series = ZernikeSeries::new(fringe_to_noll(&fringe).unwrap());
            for &(x, y) in &pts {
                assert!(
                    (series.waves(x, y) - want(x, y)).abs() < 1e-12,
                    "Fringe Z{j} at ({x}, {y})"
                );
            }
        }
        assert_eq!(fringe_to_nm(36), Some((10, 0, true)));
        assert_eq!(fringe_to_nm(37), Some((12, 0, true)));
        assert!(fringe_to_noll(&[0.0; 38]).is_none());
    }

    #[test]
    fn a_rotated_series_is_the_wavefront_turned() {
        let c = vec![0.0, 0.3, -0.2, 0.5, 0.7, -0.4, 0.25, 0.6, 0.1, -0.3, 0.2];
        let angle = 0.7;
        let (turned, original) = (
            ZernikeSeries::new(rotate_noll(&c, angle)),
            ZernikeSeries::new(c.clone()),
        );
        for &(x, y) in &[(0.3, 0.4), (-0.6, 0.2), (0.1, -0.9)] {
            // W'(p) = W(R(−α)p).
            let (xr, yr) = (
                x * angle.cos() + y * angle.sin(),
                -x * angle.sin() + y * angle.cos(),
            );
            assert!((turned.waves(x, y) - original.waves(xr, yr)).abs() < 1e-12);
        }
        // A lone sine term (Noll Z3) turned by 90°: −Z2.
        let t = rotate_noll(&[0.0, 0.0, 1.0], std::f64::consts::FRAC_PI_2);
        assert!((t[1] + 1.0).abs() < 1e-12 && t[2].abs() < 1e-12, "{t:?}");
    }
}
