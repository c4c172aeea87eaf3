//! The OTF along fx by direct integration of the pupil's autocorrelation (Hopkins 1955; Goodman, *Introduction to
//! Fourier Optics*, §6.3): OTF(s) = (1/π) ∬ exp{i2π[W(x − s/2, y) − W(x + s/2, y)]} dx dy over the overlap of the
//! two shifted unit disks, s = 2f/f_c the shear in pupil radii. No FFT and no pupil sampling: the phase is
//! evaluated where the quadrature needs it, so a merit function can call it thousands of times. Also the
//! geometric RMS spot radius from the wavefront slope.

use num_complex::Complex64;
use wfiris_optics::{PhaseTerm, PupilPhase, SeparablePolynomial};

use crate::quadrature::{composite, gauss_legendre};

/// A camera's pupil phase at one object distance ([`wfiris_optics::Camera::pupil_phase`]), prepared for direct
/// integration: the terms the fast path needs picked out, and a bound on the phase's curvature.
#[derive(Debug, Clone)]
pub struct PupilModel {
    phase: PupilPhase,
    /// W020 and W040, waves, and the separable mask when the phase is defocus + spherical + at most one separable
    /// mask (the fast path); `None` otherwise.
    fast: Option<(f64, f64, Option<SeparablePolynomial>)>,
    /// A bound on |∂²W/∂x²| over the disk, waves: it sets how finely the integrand's oscillation is resolved.
    curvature: f64,
}

impl PupilModel {
    pub fn new(phase: PupilPhase) -> Self {
        let (mut w020, mut w040, mut masks, mut other) = (0.0, 0.0, Vec::new(), false);
        let mut curvature = 0.0;
        for term in &phase.terms {
            match term {
                PhaseTerm::Defocus { w020_waves } => {
                    w020 += w020_waves;
                    curvature += 2.0 * w020_waves.abs();
                }
                PhaseTerm::Spherical { w040_waves } => {
                    w040 += w040_waves;
                    curvature += 12.0 * w040_waves.abs();
                }
                PhaseTerm::Separable(p) => {
                    masks.push(p.clone());
                    curvature += p
                        .coefficients_waves()
                        .iter()
                        .enumerate()
                        .map(|(k, c)| (k * k.saturating_sub(1)) as f64 * c.abs())
                        .sum::<f64>();
                }
                t @ (PhaseTerm::Zernike(_) | PhaseTerm::Field { .. }) => {
                    other = true;
                    curvature += sampled_curvature(|x, y| t.waves(x, y));
                }
            }
        }
        let fast = (!other && masks.len() <= 1).then(|| (w020, w040, masks.pop()));
        Self {
            phase,
            fast,
            curvature,
        }
    }

    /// Phase in waves at (x, y).
    pub fn waves(&self, x: f64, y: f64) -> f64 {
        self.phase.waves(x, y)
    }

    fn separable(&self) -> bool {
        self.fast.is_some()
    }

    /// The OTF along fx at shear `s` (normalised frequency f/f_c = s/2), phase referred to the chief ray, with the
    /// sign convention of [`wfiris_optics::Psf::otf_x`].
    pub fn otf_x(&self, s: f64) -> Complex64 {
        let s = s.abs();
        if s >= 2.0 {
            return Complex64::new(0.0, 0.0);
        }
        let a = 1.0 - s / 2.0;
        // Each half x ∈ [0, a] (the overlap's edge has a kink at x = 0) through x = a·sin φ, which removes the
        // square-root end point; 8-point panels, two or more per oscillation of the integrand.
        let cycles = s * self.curvature * a;
        let panels = ((2.0 * cycles).ceil() as usize + 3).min(300);
        let rule = gauss_legendre(8);
        let xs: Vec<(f64, f64)> = composite(0.0, std::f64::consts::FRAC_PI_2, panels, &rule)
            .into_iter()
            .flat_map(|(phi, w)| {
                let (x, dx) = (a * phi.sin(), a * phi.cos());
                [(x, w * dx), (-x, w * dx)]
            })
            .collect();
        // y: the separable part of a mask cancels in the difference, leaving only W040's smooth y² term; a
        // non-separable mask oscillates in y as fast as its mixed derivative allows.
        let y_rule = if self.separable() {
            gauss_legendre(12)
        } else {
            let panels = ((2.0 * s * self.curvature).ceil() as usize + 2).min(200);
            let nodes = composite(-1.0, 1.0, panels, &rule);
            (
                nodes.iter().map(|n| n.0).collect(),
                nodes.iter().map(|n| n.1).collect(),
            )
        };
        let tau = std::f64::consts::TAU;
        let mut acc = Complex64::new(0.0, 0.0);
        if let Some((w2, w4, sep)) = &self.fast {
            // f(x) + g(y): g cancels; W020's and W040's differences are −2xs·W020 and −2xs(2x² + s²/2 + 2y²)·W040,
            // so the y integral is ∫ exp(−iβy²) dy over [−Y, Y], β = 8π·W040·x·s, by its power series.
            let (w2, w4) = (*w2, *w4);
            for &(x, wx) in &xs {
                let edge = 1.0 - (x.abs() + s / 2.0).powi(2);
                if edge <= 0.0 {
                    continue;
                }
                let half = edge.sqrt();
                let a = sep
                    .as_ref()
                    .map_or(0.0, |p| p.f(x - s / 2.0) - p.f(x + s / 2.0))
                    - 2.0 * x * s * w2
                    - 2.0 * x * s * (2.0 * x * x + s * s / 2.0) * w4;
                let beta = 4.0 * tau * w4 * x * s;
                acc += Complex64::from_polar(wx, tau * a) * fresnel_chord(beta, half);
            }
            return acc / std::f64::consts::PI;
        }
        for &(x, wx) in &xs {
            let edge = 1.0 - (x.abs() + s / 2.0).powi(2);
            if edge <= 0.0 {
                continue;
            }
            let half = edge.sqrt();
            let mut inner = Complex64::new(0.0, 0.0);
            for (t, wt) in y_rule.0.iter().zip(&y_rule.1) {
                let y = half * t;
                let d = self.waves(x - s / 2.0, y) - self.waves(x + s / 2.0, y);
                inner += Complex64::from_polar(*wt, tau * d);
            }
            acc += inner * (wx * half);
        }
        acc / std::f64::consts::PI
    }

    /// Geometric RMS spot radius, µm: ε = −2·F#·λ·∇W (W in waves, ∇ over the normalised pupil), averaged over the
    /// disk (Welford §9; Smith, *Modern Optical Engineering*, §11).
    pub fn rms_spot_radius_um(&self, f_number: f64, wavelength_um: f64) -> f64 {
        let (r_nodes, r_weights) = gauss_legendre(16);
        let angles = 48;
        let h = 1e-5;
        let (mut sw, mut sx, mut sy, mut sxx) = (0.0, 0.0, 0.0, 0.0);
        for (t, wt) in r_nodes.iter().zip(&r_weights) {
            let r = 0.5 * (t + 1.0);
            for k in 0..angles {
                let th = std::f64::consts::TAU * (k as f64 + 0.5) / angles as f64;
                let (x, y) = (r * th.cos(), r * th.sin());
                let gx = (self.waves(x + h, y) - self.waves(x - h, y)) / (2.0 * h);
                let gy = (self.waves(x, y + h) - self.waves(x, y - h)) / (2.0 * h);
                let w = wt * r;
                sw += w;
                sx += w * gx;
                sy += w * gy;
                sxx += w * (gx * gx + gy * gy);
            }
        }
        let var = sxx / sw - (sx / sw).powi(2) - (sy / sw).powi(2);
        2.0 * f_number * wavelength_um * var.max(0.0).sqrt()
    }
}

/// ∫_{−Y}^{Y} exp(−iβy²) dy = 2Y·Σ_n (−iβY²)ⁿ / (n!(2n + 1)); the series for |βY²| ≤ 6, Gauss–Legendre beyond.
fn fresnel_chord(beta: f64, half: f64) -> Complex64 {
    let z = beta * half * half;
    if z.abs() <= 6.0 {
        let mut term = Complex64::new(1.0, 0.0);
        let mut sum = Complex64::new(1.0, 0.0);
        for n in 1..60 {
            term *= Complex64::new(0.0, -z) / n as f64;
            let add = term / (2 * n + 1) as f64;
            sum += add;
            if add.norm() < 1e-13 {
                break;
            }
        }
        return sum * (2.0 * half);
    }
    let (t, w) = gauss_legendre(24);
    t.iter()
        .zip(&w)
        .map(|(t, w)| Complex64::from_polar(w * half, -beta * (half * t).powi(2)))
        .sum()
}

/// max(|∂²W/∂x²|, |∂²W/∂x∂y|) on a 33² grid over the disk, by central differences, with a margin.
fn sampled_curvature(w: impl Fn(f64, f64) -> f64) -> f64 {
    let h = 1e-3;
    let mut best = 0.0f64;
    for j in 0..33 {
        for i in 0..33 {
            let (x, y) = (-1.0 + i as f64 / 16.0, -1.0 + j as f64 / 16.0);
            if x * x + y * y > 1.0 {
                continue;
            }
            let xx = (w(x + h, y) - 2.0 * w(x, y) + w(x - h, y)) / (h * h);
            let xy = (w(x + h, y + h) - w(x + h, y - h) - w(x - h, y + h) + w(x - h, y - h))
                / (4.0 * h * h);
            best = best.max(xx.abs()).max(xy.abs());
        }
    }
    1.5 * best
}

#[cfg(test)]
mod tests {
    use super::*;
    use wfiris_optics::otf::diffraction_limited_mtf;

    fn model(w020_waves: f64, mask: Option<SeparablePolynomial>) -> PupilModel {
        let mut terms = vec![PhaseTerm::Defocus { w020_waves }];
        terms.extend(mask.map(PhaseTerm::Separable));
        PupilModel::new(PupilPhase::new(terms))
    }

    #[test]
    fn a_clear_pupil_gives_the_diffraction_limited_mtf() {
        let p = model(0.0, None);
        for nu in [0.0, 0.1, 0.3, 0.5, 0.8, 0.95] {
            let got = p.otf_x(2.0 * nu);
            assert!(
                (got.re - diffraction_limited_mtf(nu)).abs() < 1e-6,
                "{nu}: {got}"
            );
            assert!(got.im.abs() < 1e-9);
        }
        assert_eq!(p.otf_x(2.5).norm(), 0.0);
    }

    #[test]
    fn rms_spot_radii_match_the_ray_aberration_integrals() {
        // Defocus: ∂W/∂x = 2·W020·x, ⟨x²⟩ = 1/4 on the disk: RMS radius = 2F#λ·√2·W020.
        let (fno, lambda) = (3.5, 0.78);
        let p = model(5.0, None);
        let want = 2.0 * fno * lambda * 2f64.sqrt() * 5.0;
        assert!((p.rms_spot_radius_um(fno, lambda) / want - 1.0).abs() < 1e-6);
        // Cubic a(x³ + y³): var(∂W/∂x) = 9a²(⟨x⁴⟩ − ⟨x²⟩²) = 9a²/16 per axis.
        let p = model(0.0, Some(SeparablePolynomial::cubic(19.6)));
        let want = 2.0 * fno * lambda * (2.0 * 9.0 * 19.6f64.powi(2) / 16.0).sqrt();
        assert!((p.rms_spot_radius_um(fno, lambda) / want - 1.0).abs() < 1e-6);
    }
}
