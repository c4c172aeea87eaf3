//! The OTF along fx by direct integration of the pupil's autocorrelation (Hopkins 1955; Goodman, *Introduction to
//! Fourier Optics*, §6.3): OTF(s) = (1/π) ∬ exp{i2π[W(x − s/2, y) − W(x + s/2, y)]} dx dy over the overlap of the
//! two shifted unit disks, s = 2f/f_c the shear in pupil radii. No FFT and no pupil sampling: the phase is
//! evaluated where the quadrature needs it, so a merit function can call it thousands of times. Also the
//! geometric RMS spot radius from the wavefront slope.

use num_complex::Complex64;
use wfiris_optics::seidel::FieldAberrations;
use wfiris_optics::{PhaseTerm, PupilPhase, SeparablePolynomial};

use crate::quadrature::{composite, gauss_legendre};

/// A camera's pupil phase at one object distance ([`wfiris_optics::Camera::pupil_phase`], or
/// [`wfiris_optics::Camera::pupil_phase_at`] at a field point), prepared for direct integration: the terms the fast
/// path needs picked out, and a bound on the phase's curvature.
#[derive(Debug, Clone)]
pub struct PupilModel {
    phase: PupilPhase,
    /// The terms of the fast path, when the phase is defocus + spherical + at most one separable mask + at most one
    /// Seidel field term; `None` otherwise.
    fast: Option<Fast>,
    /// A bound on the second derivatives |∂²W/∂x²|, |∂²W/∂y²|, |∂²W/∂x∂y| over the disk, waves: it sets how finely
    /// the integrand's oscillation is resolved (the same for the transposed phase).
    curvature: f64,
    /// The phase is read as W(y, x): [`PupilModel::otf_y`]'s slow path.
    transposed: bool,
}

/// The fast path's terms: W020 and W040 (waves), a separable mask, and one Seidel field term (its aberrations and
/// the field's direction).
#[derive(Debug, Clone)]
struct Fast {
    w020: f64,
    w040: f64,
    mask: Option<SeparablePolynomial>,
    field: Option<(FieldAberrations, (f64, f64))>,
}

impl Fast {
    /// The same terms for W(y, x): the mask's axes swapped, the field's direction reflected about y = x.
    fn transposed(&self) -> Self {
        Self {
            mask: self.mask.as_ref().map(|p| {
                SeparablePolynomial::with_axes(
                    p.y_coefficients_waves().to_vec(),
                    p.coefficients_waves().to_vec(),
                )
            }),
            field: self.field.map(|(a, (c, s))| (a, (s, c))),
            ..self.clone()
        }
    }
}

impl PupilModel {
    pub fn new(phase: PupilPhase) -> Self {
        let (mut w020, mut w040, mut masks, mut fields, mut other) =
            (0.0, 0.0, Vec::new(), Vec::new(), false);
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
                    let bound = |c: &[f64]| {
                        c.iter()
                            .enumerate()
                            .map(|(k, c)| (k * k.saturating_sub(1)) as f64 * c.abs())
                            .sum::<f64>()
                    };
                    curvature += bound(p.coefficients_waves()).max(bound(p.y_coefficients_waves()));
                }
                PhaseTerm::Field {
                    aberrations,
                    direction,
                } => {
                    fields.push((*aberrations, *direction));
                    curvature += sampled_curvature(|x, y| term.waves(x, y));
                }
                t @ PhaseTerm::Zernike(_) => {
                    other = true;
                    curvature += sampled_curvature(|x, y| t.waves(x, y));
                }
            }
        }
        let fast = (!other && masks.len() <= 1 && fields.len() <= 1).then(|| Fast {
            w020,
            w040,
            mask: masks.pop(),
            field: fields.pop(),
        });
        Self {
            phase,
            fast,
            curvature,
            transposed: false,
        }
    }

    /// Phase in waves at (x, y).
    pub fn waves(&self, x: f64, y: f64) -> f64 {
        if self.transposed {
            self.phase.waves(y, x)
        } else {
            self.phase.waves(x, y)
        }
    }

    /// Whether the OTF along fy can differ from the one along fx: a field term, a Zernike term, or a mask whose
    /// axes differ (a decentred one).
    pub fn is_anisotropic(&self) -> bool {
        match &self.fast {
            Some(f) => {
                f.field.is_some()
                    || f.mask
                        .as_ref()
                        .is_some_and(|p| p.coefficients_waves() != p.y_coefficients_waves())
            }
            None => true,
        }
    }

    /// The OTF along fy at shear `s`: the OTF along fx of the transposed phase W(y, x).
    pub fn otf_y(&self, s: f64) -> Complex64 {
        self.transposed().otf_x(s)
    }

    /// The model of the transposed phase W(y, x), whose OTF along fx is this one's along fy (build it once to
    /// evaluate many frequencies).
    pub fn transposed(&self) -> Self {
        Self {
            phase: self.phase.clone(),
            fast: self.fast.as_ref().map(Fast::transposed),
            curvature: self.curvature,
            transposed: !self.transposed,
        }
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
        let tau = std::f64::consts::TAU;
        let mut acc = Complex64::new(0.0, 0.0);
        if let Some(fast) = &self.fast {
            // f(x) + g(y): g cancels; W020's and W040's differences are −2xs·W020 and −2xs(2x² + s²/2 + 2y²)·W040,
            // and a Seidel field term's (cubic at most) is a + B·y + q·y² waves exactly, so the y integral is
            // ∫ exp(i(b·y − β·y²)) dy over [−Y, Y], b = 2π·B, β = 8π·W040·x·s − 2π·q.
            let (w2, w4, h) = (fast.w020, fast.w040, s / 2.0);
            let field = fast.field.map(|(aberrations, direction)| PhaseTerm::Field {
                aberrations,
                direction,
            });
            for &(x, wx) in &xs {
                let edge = 1.0 - (x.abs() + h).powi(2);
                if edge <= 0.0 {
                    continue;
                }
                let half = edge.sqrt();
                let (mut a, mut beta, mut b) = (
                    fast.mask.as_ref().map_or(0.0, |p| p.f(x - h) - p.f(x + h))
                        - 2.0 * x * s * w2
                        - 2.0 * x * s * (2.0 * x * x + s * s / 2.0) * w4,
                    4.0 * tau * w4 * x * s,
                    0.0,
                );
                if let Some(t) = &field {
                    let d = |y: f64| t.waves(x - h, y) - t.waves(x + h, y);
                    let (d0, dp, dm) = (d(0.0), d(1.0), d(-1.0));
                    a += d0;
                    b = tau * 0.5 * (dp - dm);
                    beta -= tau * (0.5 * (dp + dm) - d0);
                }
                acc += Complex64::from_polar(wx, tau * a) * chord(b, beta, half);
            }
            return acc / std::f64::consts::PI;
        }
        // y: a non-separable phase oscillates in y as fast as its mixed derivative allows.
        let y_rule = {
            let panels = ((2.0 * s * self.curvature).ceil() as usize + 2).min(200);
            let nodes = composite(-1.0, 1.0, panels, &rule);
            (
                nodes.iter().map(|n| n.0).collect::<Vec<_>>(),
                nodes.iter().map(|n| n.1).collect::<Vec<_>>(),
            )
        };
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

/// ∫_{−Y}^{Y} exp(i(b·y − β·y²)) dy: without a linear term (b = 0), [`fresnel_chord`]; Gauss–Legendre panels (two per
/// oscillation) up to [`CHORD_PANEL_CYCLES`] oscillations; beyond, in closed form: by the Fresnel integrals after
/// completing the square (Abramowitz & Stegun 7.3), or, for a quadratic term too small for that to be accurate,
/// the linear phase's integral with the quadratic term to first order.
fn chord(b: f64, beta: f64, half: f64) -> Complex64 {
    if b == 0.0 {
        return fresnel_chord(beta, half);
    }
    let y2 = half * half;
    let cycles = (b.abs() * half + beta.abs() * y2) / std::f64::consts::TAU;
    if cycles <= CHORD_PANEL_CYCLES {
        let panels = (2.0 * cycles).ceil() as usize + 1;
        return composite(-half, half, panels, &gauss_legendre(8))
            .into_iter()
            .map(|(y, w)| Complex64::from_polar(w, b * y - beta * y * y))
            .sum();
    }
    if beta.abs() * y2 < 1e-6 {
        // ∫ e^{iby}(1 − iβy²) dy: the even moments of e^{iby} over [−Y, Y] (|bY| > 3π here, so no cancellation);
        // the next term is (βY²)²/2 of the integral.
        let (sn, cs) = (b * half).sin_cos();
        let m0 = 2.0 * sn / b;
        let m2 = 2.0 * ((y2 / b - 2.0 / b.powi(3)) * sn + 2.0 * half / (b * b) * cs);
        return Complex64::new(m0, -beta * m2);
    }
    // b·y − β·y² = −β(y − y₀)² + β·y₀², y₀ = b/(2β); ∫ e^{−iβu²} du over [A, B] = √(π/2|β|)·(ΔC ∓ i·ΔS) at
    // t = u·√(2|β|/π).
    let y0 = b / (2.0 * beta);
    let k = (2.0 * beta.abs() / std::f64::consts::PI).sqrt();
    let (c1, s1) = fresnel_cs((half - y0) * k);
    let (c0, s0) = fresnel_cs((-half - y0) * k);
    let sign = beta.signum();
    let inner = Complex64::new(c1 - c0, -sign * (s1 - s0)) / k;
    inner * Complex64::from_polar(1.0, beta * y0 * y0)
}

/// Oscillations of the chord's integrand up to which [`chord`] uses Gauss–Legendre panels.
const CHORD_PANEL_CYCLES: f64 = 3.0;

/// The Fresnel integrals C(x) = ∫₀ˣ cos(πt²/2) dt and S(x) = ∫₀ˣ sin(πt²/2) dt, to ≈ 1e-15: the power series
/// for |x| ≤ 1.5, the continued fraction of the complementary error function beyond (Press et al., *Numerical
/// Recipes*, 3rd ed., §6.8).
fn fresnel_cs(x: f64) -> (f64, f64) {
    use std::f64::consts::{FRAC_PI_2, PI};
    const EPS: f64 = 1e-16;
    let ax = x.abs();
    let (c, s) = if ax < 1e-150 {
        (ax, 0.0)
    } else if ax <= 1.5 {
        let fact = FRAC_PI_2 * ax * ax;
        let (mut sum, mut sums, mut sumc) = (0.0f64, 0.0f64, ax);
        let (mut sign, mut odd, mut term, mut n) = (1.0f64, true, ax, 3.0f64);
        for k in 1..200 {
            term *= fact / k as f64;
            sum += sign * term / n;
            let test = sum.abs() * EPS;
            if odd {
                sign = -sign;
                sums = sum;
                sum = sumc;
            } else {
                sumc = sum;
                sum = sums;
            }
            if term < test {
                break;
            }
            odd = !odd;
            n += 2.0;
        }
        (sumc, sums)
    } else {
        let pix2 = PI * ax * ax;
        let mut b = Complex64::new(1.0, -pix2);
        let mut cc = Complex64::new(1e300, 0.0);
        let mut d = b.inv();
        let mut h = d;
        let mut n = -1.0f64;
        for _ in 2..200 {
            n += 2.0;
            let a = -n * (n + 1.0);
            b += 4.0;
            d = (d * a + b).inv();
            cc = b + cc.inv() * a;
            let del = cc * d;
            h *= del;
            if (del.re - 1.0).abs() + del.im.abs() < EPS {
                break;
            }
        }
        h *= Complex64::new(ax, -ax);
        let cs = Complex64::new(0.5, 0.5)
            * (Complex64::new(1.0, 0.0) - Complex64::from_polar(1.0, 0.5 * pix2) * h);
        (cs.re, cs.im)
    };
    if x < 0.0 {
        (-c, -s)
    } else {
        (c, s)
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

/// max(|∂²W/∂x²|, |∂²W/∂y²|, |∂²W/∂x∂y|) on a 33² grid over the disk, by central differences, with a margin.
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
            let yy = (w(x, y + h) - 2.0 * w(x, y) + w(x, y - h)) / (h * h);
            let xy = (w(x + h, y + h) - w(x + h, y - h) - w(x - h, y + h) + w(x - h, y - h))
                / (4.0 * h * h);
            best = best.max(xx.abs()).max(yy.abs()).max(xy.abs());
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

    /// ∫_{−Y}^{Y} exp(i(b·y − β·y²)) dy by brute force: 4,000 Gauss–Legendre panels.
    fn chord_by_brute_force(b: f64, beta: f64, half: f64) -> Complex64 {
        composite(-half, half, 4000, &gauss_legendre(8))
            .into_iter()
            .map(|(y, w)| Complex64::from_polar(w, b * y - beta * y * y))
            .sum()
    }

    #[test]
    fn the_chord_integral_matches_brute_force_in_every_regime() {
        // Few oscillations (panels), many (Fresnel integrals, either sign), a quadratic term too small for the
        // Fresnel form (first order), and none.
        for &(b, beta) in &[
            (2.0, 0.5),
            (-3.0, 1.0),
            (40.0, 0.3),
            (-75.0, 12.0),
            (30.0, -25.0),
            (5.0, 60.0),
            (-120.0, -0.004),
            (90.0, 3e-8),
            (-60.0, -5e-9),
            (55.0, 0.0),
        ] {
            for half in [0.05, 0.4, 0.9, 1.0] {
                let (got, want) = (chord(b, beta, half), chord_by_brute_force(b, beta, half));
                assert!(
                    (got - want).norm() < 1e-9,
                    "b {b}, β {beta}, Y {half}: {got} vs {want}"
                );
            }
        }
        // The Fresnel integrals' known values: C(∞) = S(∞) = ½; C(1) = 0.7798934, S(1) = 0.4382591 (A&S Table 7.7).
        let (c, s) = fresnel_cs(1.0);
        assert!((c - 0.779_893_400_376_8).abs() < 1e-12 && (s - 0.438_259_147_390_4).abs() < 1e-12);
        let (c, s) = fresnel_cs(-2.0);
        assert!((c + 0.488_253_406_075_3).abs() < 1e-12 && (s + 0.343_415_678_363_7).abs() < 1e-12);
        let (c, s) = fresnel_cs(1e4);
        assert!((c - 0.5).abs() < 1e-4 && (s - 0.5).abs() < 1e-4);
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
