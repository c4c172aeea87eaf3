//! The system's transfer function after decoding (paper Figs. 18 and 20).

use num_complex::Complex64;
use wfiris_optics::{Camera, Psf};

use crate::filter::DecodingFilter;

/// The system's OTF along x up to the pixel Nyquist: the optics' OTF (`psf`, phase referred to the chief ray) × the
/// pixel aperture × the decoding filter when there is one (paper Figs. 18 and 20; aliasing left out).
pub fn decoded_otf_x(
    camera: &Camera,
    psf: &Psf,
    filter: Option<&DecodingFilter>,
    freqs_lpmm: &[f64],
) -> Vec<Complex64> {
    let pitch_mm = camera.sensor().pitch_um * 1e-3;
    let optics = psf.otf_x(freqs_lpmm);
    let decoding = filter.map(|f| {
        let cpp: Vec<f64> = freqs_lpmm.iter().map(|f| f * pitch_mm).collect();
        f.response_x(&cpp)
    });
    optics
        .iter()
        .zip(freqs_lpmm)
        .enumerate()
        .map(|(i, (o, &f))| {
            let g = decoding.as_ref().map_or(Complex64::new(1.0, 0.0), |d| d[i]);
            o * camera.pixel_mtf(f) * g
        })
        .collect()
}
