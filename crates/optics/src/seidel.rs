//! Primary spherical aberration a lens corrected for an object at infinity gains at a finite object distance, from
//! the thin-lens Seidel sum (Welford, *Aberrations of Optical Systems*, 1986, §7.3; Mahajan, *Optical Imaging and
//! Aberrations* I, §2.6):
//!
//! S_I = y⁴/(4f³) · [ (n/(n−1))² + (n+2)/(n(n−1)²)·(X + 2(n²−1)/(n+2)·C)² − n/(n+2)·C² ],  W040 = S_I / 8,
//!
//! y the marginal ray height (EPD/2), X the shape factor, C = (1 + m)/(1 − m) the conjugate factor (m < 0 the
//! magnification, C = 1 for an object at infinity). The lens is taken as a thin lens of index 1.5 bent for
//! minimum aberration at infinity, X = −2(n²−1)/(n+2); its residual at infinity is taken as corrected (W040 = 0),
//! as a multi-element lens is, and only the change with the conjugate is kept. Sign: our defocus convention
//! (W020 > 0 for nearer objects), in which under-correction — marginal rays focusing short — is W040 < 0.

/// Index of the equivalent thin lens.
pub const THIN_LENS_INDEX: f64 = 1.5;

/// W040 in waves at `distance_mm` for a lens of `efl_mm` and entrance pupil `epd_mm` corrected at infinity.
pub fn conjugate_w040_waves(efl_mm: f64, epd_mm: f64, wavelength_nm: f64, distance_mm: f64) -> f64 {
    let n = THIN_LENS_INDEX;
    let y = epd_mm / 2.0;
    let m = -efl_mm / (distance_mm - efl_mm);
    let c = (1.0 + m) / (1.0 - m);
    let x = -2.0 * (n * n - 1.0) / (n + 2.0);
    let bracket = |c: f64| {
        (n / (n - 1.0)).powi(2)
            + (n + 2.0) / (n * (n - 1.0).powi(2))
                * (x + 2.0 * (n * n - 1.0) / (n + 2.0) * c).powi(2)
            - n / (n + 2.0) * c * c
    };
    let w040_mm = y.powi(4) / (32.0 * efl_mm.powi(3)) * (bracket(c) - bracket(1.0));
    -w040_mm / (wavelength_nm * 1e-6)
}

/// The five Seidel sums of a system for one field point, mm (Welford 1986, §6.3; positive S_I under-corrected).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeidelSums {
    /// Spherical aberration S_I.
    pub s1: f64,
    /// Coma S_II.
    pub s2: f64,
    /// Astigmatism S_III.
    pub s3: f64,
    /// Petzval curvature S_IV.
    pub s4: f64,
    /// Distortion S_V.
    pub s5: f64,
}

/// A paraxial ray at one surface: its height y and its slope u before the surface (u = dy/dz, z along the light).
#[derive(Debug, Clone, Copy)]
struct Ray {
    y: f64,
    u: f64,
}

/// A thin lens in air at z = 0 and a stop before it, traced for one object point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThinLens {
    pub efl_mm: f64,
    /// Refractive index.
    pub index: f64,
    /// Coddington shape factor B = (c₁ + c₂)/(c₁ − c₂); the best form for an object at infinity is
    /// [`ThinLens::best_form_shape`].
    pub shape: f64,
    /// The stop's distance in front of the lens, mm (0: the stop at the lens).
    pub stop_before_mm: f64,
    /// The entrance pupil's (the stop's) diameter, mm.
    pub stop_diameter_mm: f64,
}

impl ThinLens {
    /// The shape of least spherical aberration for an object at infinity, B = 2(n² − 1)/(n + 2) (Coddington; Welford
    /// 1986 §7.3: 0.714 for n = 1.5, nearly plano-convex with the stronger side towards the object).
    pub fn best_form_shape(index: f64) -> f64 {
        2.0 * (index * index - 1.0) / (index + 2.0)
    }

    /// The two surfaces' curvatures c₁, c₂, 1/mm: c₁ − c₂ = K/(n − 1), c₁ + c₂ = B·K/(n − 1).
    fn curvatures(&self) -> (f64, f64) {
        let k = 1.0 / self.efl_mm / (self.index - 1.0);
        (k * (self.shape + 1.0) / 2.0, k * (self.shape - 1.0) / 2.0)
    }

    /// The Seidel sums for an object point `object_distance_mm` in front of the lens (`f64::INFINITY` for an
    /// object at infinity) at field angle `field_slope` (the chief ray's slope ū in object space, tan of the field
    /// angle), by paraxial trace of the marginal ray (through the stop's edge) and the chief ray (through its centre)
    /// and Welford's surface contributions (1986, eqs. 6.36–6.40): with A = n(u + yc), Ā = n(ū + ȳc),
    /// H = n(ū·y − u·ȳ), S_I = −ΣA²yΔ(u/n), S_II = −ΣAĀyΔ(u/n), S_III = −ΣĀ²yΔ(u/n), S_IV = −ΣH²cΔ(1/n),
    /// S_V = Σ(Ā/A)(S_III + S_IV) per surface (in a form without the 1/A).
    pub fn seidel(&self, object_distance_mm: f64, field_slope: f64) -> SeidelSums {
        let (a, s) = (self.stop_diameter_mm / 2.0, self.stop_before_mm);
        // The marginal ray leaves the axial object point and passes the stop's edge; the chief ray passes the stop's
        // centre. Both then travel s to the lens.
        let u = if object_distance_mm.is_finite() {
            a / (object_distance_mm - s)
        } else {
            0.0
        };
        let marginal = Ray { y: a + s * u, u };
        let chief = Ray {
            y: s * field_slope,
            u: field_slope,
        };
        // The Lagrange invariant H = n(ū·y − u·ȳ), n = 1 in air.
        let h = chief.u * marginal.y - marginal.u * chief.y;
        let (c1, c2) = self.curvatures();
        let n = self.index;
        let mut sums = SeidelSums {
            s1: 0.0,
            s2: 0.0,
            s3: 0.0,
            s4: 0.0,
            s5: 0.0,
        };
        let (mut m, mut ch) = (marginal, chief);
        // Two surfaces at the same z: air → glass, glass → air.
        for &(c, n0, n1) in &[(c1, 1.0, n), (c2, n, 1.0)] {
            let big_a = n0 * (m.u + m.y * c);
            let big_ab = n0 * (ch.u + ch.y * c);
            // Refraction: n'u' = nu − yc(n' − n).
            let um = (n0 * m.u - m.y * c * (n1 - n0)) / n1;
            let uc = (n0 * ch.u - ch.y * c * (n1 - n0)) / n1;
            let d_u_n = um / n1 - m.u / n0;
            let s1 = -big_a * big_a * m.y * d_u_n;
            let s2 = -big_a * big_ab * m.y * d_u_n;
            let s3 = -big_ab * big_ab * m.y * d_u_n;
            let s4 = -h * h * c * (1.0 / n1 - 1.0 / n0);
            // S_V = (Ā/A)(S_III + S_IV) per surface, written without the 1/A (finite where A = 0, a plane surface
            // facing an object at infinity): with Δ(u/n) = AΔ(1/n²) − ycΔ(1/n) and Āy − Aȳ = H,
            // S_V = −Ā³yΔ(1/n²) + Ācȳ(Āy + H)Δ(1/n).
            let d_inv_n2 = 1.0 / (n1 * n1) - 1.0 / (n0 * n0);
            let d_inv_n = 1.0 / n1 - 1.0 / n0;
            let s5 =
                -big_ab.powi(3) * m.y * d_inv_n2 + big_ab * c * ch.y * (big_ab * m.y + h) * d_inv_n;
            sums.s1 += s1;
            sums.s2 += s2;
            sums.s3 += s3;
            sums.s4 += s4;
            sums.s5 += s5;
            m.u = um;
            ch.u = uc;
        }
        sums
    }
}

impl ThinLens {
    /// The fraction of the stop's beam from a field point of chief-ray slope `field_slope` that a lens of clear
    /// aperture `clear_diameter_mm` passes (mechanical vignetting): the beam meets the lens as a disk of the marginal
    /// ray's height centred on the chief ray's, and the lens keeps the overlap of that disk with its own.
    pub fn unvignetted_fraction(
        &self,
        object_distance_mm: f64,
        field_slope: f64,
        clear_diameter_mm: f64,
    ) -> f64 {
        let (a, s) = (self.stop_diameter_mm / 2.0, self.stop_before_mm);
        let u = if object_distance_mm.is_finite() {
            a / (object_distance_mm - s)
        } else {
            0.0
        };
        let beam = (a + s * u).abs();
        let offset = (s * field_slope).abs();
        disk_overlap(beam, clear_diameter_mm / 2.0, offset) / (std::f64::consts::PI * beam * beam)
    }

    /// The chief ray's slope behind the lens for a field point of slope `field_slope` in object space: the image-side
    /// angle the cos⁴ law takes.
    pub fn image_side_slope(&self, field_slope: f64) -> f64 {
        let chief_height = self.stop_before_mm * field_slope;
        field_slope - chief_height / self.efl_mm
    }
}

/// The area common to disks of radii `r1` and `r2` whose centres are `d` apart.
pub fn disk_overlap(r1: f64, r2: f64, d: f64) -> f64 {
    let (r1, r2) = (r1.max(0.0), r2.max(0.0));
    if d >= r1 + r2 {
        return 0.0;
    }
    if d <= (r1 - r2).abs() {
        let r = r1.min(r2);
        return std::f64::consts::PI * r * r;
    }
    let a1 = ((d * d + r1 * r1 - r2 * r2) / (2.0 * d * r1))
        .clamp(-1.0, 1.0)
        .acos();
    let a2 = ((d * d + r2 * r2 - r1 * r1) / (2.0 * d * r2))
        .clamp(-1.0, 1.0)
        .acos();
    let k = ((-d + r1 + r2) * (d + r1 - r2) * (d - r1 + r2) * (d + r1 + r2))
        .max(0.0)
        .sqrt();
    r1 * r1 * a1 + r2 * r2 * a2 - 0.5 * k
}

impl SeidelSums {
    /// The sums after the stop is moved so that every chief-ray height becomes ȳ + E·y (Welford 1986, §8.3, the
    /// stop-shift equations): S_I* = S_I, S_II* = S_II + E·S_I, S_III* = S_III + 2E·S_II + E²·S_I, S_IV* = S_IV,
    /// S_V* = S_V + E(3S_III + S_IV) + 3E²·S_II + E³·S_I.
    pub fn stop_shifted(&self, e: f64) -> SeidelSums {
        let s = self;
        SeidelSums {
            s1: s.s1,
            s2: s.s2 + e * s.s1,
            s3: s.s3 + 2.0 * e * s.s2 + e * e * s.s1,
            s4: s.s4,
            s5: s.s5 + e * (3.0 * s.s3 + s.s4) + 3.0 * e * e * s.s2 + e.powi(3) * s.s1,
        }
    }

    /// The wave aberration coefficients at this field point, waves, in our sign convention (W > 0 where Welford's
    /// is < 0, as [`conjugate_w040_waves`]): W(ρ, φ) = S_I/8·ρ⁴ + S_II/2·ρ³cos φ + S_III/2·ρ²cos²φ
    /// + (S_III + S_IV)/4·ρ² + S_V/2·ρ cos φ (Welford 1986, eq. 6.41), φ from the meridional direction.
    pub fn field_waves(&self, wavelength_nm: f64) -> FieldAberrations {
        let w = -1.0 / (wavelength_nm * 1e-6);
        FieldAberrations {
            w131_waves: w * self.s2 / 2.0,
            w222_waves: w * self.s3 / 2.0,
            w220_waves: w * (self.s3 + self.s4) / 4.0,
            w311_waves: w * self.s5 / 2.0,
        }
    }
}

/// The field-dependent primary aberrations at one field point, waves: coma W131, astigmatism W222, field curvature
/// W220 (sagittal, the Petzval term and half the astigmatism) and distortion W311, each already multiplied by its
/// power of the field height.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FieldAberrations {
    pub w131_waves: f64,
    pub w222_waves: f64,
    pub w220_waves: f64,
    pub w311_waves: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_paper_lens_gains_a_quarter_wave_at_focus() {
        // By hand: y = 7.143 mm, y⁴/(32 f³) = 0.651 µm; m = −0.1009, C = 0.8167; the bracket grows by
        // 9.333·(0.714·0.1833)² + 0.4286·(1 − 0.8167²) = 0.160 + 0.143 = 0.303; 0.197 µm = 0.253 waves at 780 nm.
        let w = conjugate_w040_waves(50.0, 50.0 / 3.5, 780.0, 546.1);
        assert!((w + 0.253).abs() < 0.005, "{w}");
        assert!(conjugate_w040_waves(50.0, 14.0, 780.0, 1e12).abs() < 1e-9);
        // Nearer objects: more aberration; a slower lens: as y⁴.
        assert!(
            conjugate_w040_waves(50.0, 14.0, 780.0, 457.0)
                < conjugate_w040_waves(50.0, 14.0, 780.0, 711.0)
        );
        let ratio = conjugate_w040_waves(50.0, 14.0, 780.0, 546.0)
            / conjugate_w040_waves(50.0, 7.0, 780.0, 546.0);
        assert!((ratio - 16.0).abs() < 1e-9);
    }

    /// The paper's lens: 50 mm, F/3.5, n = 1.5 in its best form.
    fn paper_lens(stop_before_mm: f64) -> ThinLens {
        ThinLens {
            efl_mm: 50.0,
            index: THIN_LENS_INDEX,
            shape: ThinLens::best_form_shape(THIN_LENS_INDEX),
            stop_before_mm,
            stop_diameter_mm: 50.0 / 3.5,
        }
    }

    #[test]
    fn the_traced_spherical_aberration_is_the_closed_form_s_i() {
        // The closed form at infinity in the best form (Welford 1986 §7.3): S_I = y⁴K³/4 · [(n/(n−1))² − n/(n+2)];
        // by hand, y = 7.1429 mm, y⁴K³/4 = 2603.1 · 8e-6 / 4 = 5.206e-3 mm, × (9 − 0.4286) = 44.62 µm.
        let lens = paper_lens(0.0);
        let s1 = lens.seidel(f64::INFINITY, 0.0).s1;
        assert!((s1 - 44.63e-3).abs() < 0.05e-3, "{s1}");
        // Its change with the conjugate is the one the camera model uses, to rounding.
        for d in [457.2, 546.1, 711.2] {
            let change = lens.seidel(d, 0.0).s1 - s1;
            let w040 = -change / 8.0 / 780e-6;
            let closed = conjugate_w040_waves(50.0, 50.0 / 3.5, 780.0, d);
            assert!(
                (w040 - closed).abs() < 1e-9 + 1e-9 * closed.abs(),
                "{d}: {w040} vs {closed}"
            );
        }
    }

    #[test]
    fn the_best_form_is_the_least_spherical_aberration_at_infinity() {
        // Coddington: B = 2(n² − 1)/(n + 2) = 0.714 for n = 1.5.
        let s1 = |shape: f64| {
            ThinLens {
                shape,
                ..paper_lens(0.0)
            }
            .seidel(f64::INFINITY, 0.0)
            .s1
        };
        let best = ThinLens::best_form_shape(1.5);
        assert!((best - 0.714_285_7).abs() < 1e-6);
        assert!(s1(best) < s1(best - 0.05) && s1(best) < s1(best + 0.05));
        // Plano-convex with the flat side towards the object (B = −1) is the classic poor orientation: 4.3× worse.
        assert!(s1(-1.0) / s1(best) > 4.0, "{}", s1(-1.0) / s1(best));
    }

    #[test]
    fn a_thin_lens_at_its_stop_has_the_textbook_field_sums() {
        // Welford 1986 eqs. 7.24–7.26: with the stop at a thin lens S_III = H²K and S_IV = H²K/n whatever the shape
        // and conjugate, and S_V = 0.
        for (shape, d) in [(0.714, f64::INFINITY), (0.0, 546.1), (-1.0, 300.0)] {
            let lens = ThinLens {
                shape,
                ..paper_lens(0.0)
            };
            let slope = 0.06; // 3.4°, the corner of a 1/3-in sensor behind 50 mm
            let sums = lens.seidel(d, slope);
            let u = if d.is_finite() {
                lens.stop_diameter_mm / 2.0 / d
            } else {
                0.0
            };
            // H = ū·y − u·ȳ, and ȳ = 0 at a lens that is its own stop.
            let h = slope * lens.stop_diameter_mm / 2.0;
            let _ = u;
            let k = 1.0 / lens.efl_mm;
            assert!(
                (sums.s3 - h * h * k).abs() < 1e-12,
                "{shape} {d}: {} vs {}",
                sums.s3,
                h * h * k
            );
            assert!((sums.s4 - h * h * k / 1.5).abs() < 1e-12);
            assert!(sums.s5.abs() < 1e-12, "{}", sums.s5);
        }
    }

    #[test]
    fn moving_the_stop_follows_the_stop_shift_equations() {
        // The stop s = 20 mm before the lens. Against a lens that is its own stop with the same marginal ray (height y
        // at the lens, slope u), the chief ray from the same object point becomes ū* = ū + E·u, ȳ* = E·y, passing the
        // new stop's centre: E·y − s·ū* = 0, E = s·ū/(y − s·u) (Welford 1986 §8.3). The traced sums and the
        // stop-shift equations agree.
        let (slope, s) = (0.06, 20.0);
        for d in [f64::INFINITY, 546.1] {
            let lens = paper_lens(s);
            let a = lens.stop_diameter_mm / 2.0;
            let u = if d.is_finite() { a / (d - s) } else { 0.0 };
            let y = a + s * u;
            let at_lens = ThinLens {
                stop_diameter_mm: 2.0 * y,
                ..paper_lens(0.0)
            };
            let e = s * slope / (y - s * u);
            let predicted = at_lens.seidel(d, slope).stop_shifted(e);
            let traced = lens.seidel(d, slope + e * u);
            for (got, want) in [
                (traced.s1, predicted.s1),
                (traced.s2, predicted.s2),
                (traced.s3, predicted.s3),
                (traced.s4, predicted.s4),
                (traced.s5, predicted.s5),
            ] {
                assert!(
                    (got - want).abs() < 1e-12 + 1e-9 * want.abs(),
                    "{d}: {got} vs {want}"
                );
            }
            assert!(traced.s5.abs() > 1e-9, "a shifted stop brings distortion");
        }
        // The stop that removes coma (E = −S_II/S_I) leaves S_III = S_III − S_II²/S_I.
        let at = paper_lens(0.0).seidel(f64::INFINITY, slope);
        let e = -at.s2 / at.s1;
        let free = at.stop_shifted(e);
        assert!(free.s2.abs() < 1e-15);
        assert!((free.s3 - (at.s3 - at.s2 * at.s2 / at.s1)).abs() < 1e-15);
    }

    #[test]
    fn two_equal_disks_a_radius_apart_share_the_textbook_lens() {
        // Two unit disks with centres 1 apart overlap in 2π/3 − √3/2 = 1.2284; nested disks in the smaller's area.
        assert!(
            (disk_overlap(1.0, 1.0, 1.0) - (2.0 * std::f64::consts::PI / 3.0 - 3f64.sqrt() / 2.0))
                .abs()
                < 1e-12
        );
        assert!((disk_overlap(1.0, 3.0, 0.5) - std::f64::consts::PI).abs() < 1e-12);
        assert_eq!(disk_overlap(1.0, 1.0, 2.5), 0.0);
        // A lens larger than the beam by the chief ray's walk passes it all; a stop at the lens never vignettes.
        let lens = paper_lens(20.0);
        let walk = 20.0 * 0.06;
        assert_eq!(
            lens.unvignetted_fraction(f64::INFINITY, 0.06, lens.stop_diameter_mm + 2.0 * walk),
            1.0
        );
        assert!(lens.unvignetted_fraction(f64::INFINITY, 0.06, lens.stop_diameter_mm) < 0.95);
        assert_eq!(paper_lens(0.0).unvignetted_fraction(546.1, 0.06, 14.3), 1.0);
    }

    #[test]
    fn distortion_is_finite_and_continuous_where_a_surface_faces_the_object_flat() {
        // B = −1: the first surface is plane, so for an object at infinity its A = 0 and (Ā/A)(S_III + S_IV) is 0/0.
        let s5 = |shape: f64| {
            ThinLens {
                shape,
                ..paper_lens(20.0)
            }
            .seidel(f64::INFINITY, 0.06)
            .s5
        };
        let (at, near) = (s5(-1.0), s5(-1.0 + 1e-6));
        assert!(
            at.is_finite() && (at - near).abs() < 1e-6 * near.abs().max(1e-9),
            "{at} vs {near}"
        );
    }
}
