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
}
