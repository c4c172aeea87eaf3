//! The iris texture's power spectrum, as the decoding filters' signal model sees it: measured on best-focus
//! `traditional` captures (noise-free) of a set of eyes, divided by the system's |H|² to refer it to the object,
//! and fitted with S(u) = σ²/(1 + (u/u_c)²)^p (docs/simulation.md). The same measurement calibrates the synthetic
//! eyes against CASIA-IrisV1.
//!
//! ```no_run
//! use wfiris_experiment::texture::measure_texture_spectrum;
//! let scenes = wfiris_experiment::texture::synthetic_scenes(2005, 1..=20);
//! let s = measure_texture_spectrum(scenes).unwrap();
//! println!("p = {:.2} over {} eyes", s.fit.exponent, s.eyes);
//! ```

use num_complex::Complex64;
use wfiris_capture::{blur, capture_engine, Detector, Scene};
use wfiris_iris::{segment, GreyImage, SegmentConfig};
use wfiris_optics::Camera;

use crate::error::ExperimentError;

/// Side of the square patches, px.
pub const PATCH_PX: usize = 48;

/// The fitted model S(u) = σ²/(1 + (u/u_c)²)^p, u in cycles per sensor pixel of `traditional` at focus.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpectrumFit {
    /// u_c, cycles/px.
    pub corner_cycles_per_px: f64,
    /// p.
    pub exponent: f64,
    /// σ, full scale.
    pub sigma: f64,
    /// The fit's RMS error in ln S.
    pub rms_log_error: f64,
}

/// A measured texture spectrum.
#[derive(Debug, Clone, PartialEq)]
pub struct TextureSpectrum {
    /// Eyes whose patches entered it (an eye that does not segment is left out).
    pub eyes: usize,
    /// (u cycles/px, S) referred to the object, at the bins fitted.
    pub object_psd: Vec<(f64, f64)>,
    pub fit: SpectrumFit,
}

/// The 2-D DFT of the `n` × `n` patch `px(x, y)`, its mean removed and, with `hann`, under a Hann window along both
/// axes; returned transposed (index kx·n + ky, bin k at k/n cycles per pixel). By its DFT matrix: the patches are
/// small, and rustfft's planner instantiated for f64 here would cost CI's build more than the transforms cost.
pub fn patch_dft(n: usize, px: &dyn Fn(usize, usize) -> f64, hann: bool) -> Vec<Complex64> {
    let window = |i: usize| {
        if hann {
            0.5 - 0.5 * (std::f64::consts::TAU * (i as f64 + 0.5) / n as f64).cos()
        } else {
            1.0
        }
    };
    let twiddle: Vec<Complex64> = (0..n * n)
        .map(|jk| {
            Complex64::cis(-std::f64::consts::TAU * ((jk / n) * (jk % n) % n) as f64 / n as f64)
        })
        .collect();
    let dft = |row: &mut [Complex64]| {
        let out: Vec<Complex64> = (0..n)
            .map(|k| (0..n).map(|j| row[j] * twiddle[k * n + j]).sum())
            .collect();
        row.copy_from_slice(&out);
    };
    let mean = (0..n * n).map(|i| px(i % n, i / n)).sum::<f64>() / (n * n) as f64;
    let mut a: Vec<Complex64> = (0..n * n)
        .map(|i| {
            Complex64::new(
                (px(i % n, i / n) - mean) * window(i % n) * window(i / n),
                0.0,
            )
        })
        .collect();
    for row in a.chunks_exact_mut(n) {
        dft(row);
    }
    let mut t: Vec<Complex64> = (0..n * n).map(|i| a[(i % n) * n + i / n]).collect();
    for row in t.chunks_exact_mut(n) {
        dft(row);
    }
    t
}

/// Radially averaged PSD of two `PATCH_PX` patches either side of the pupil, halfway to the limbus, Hann-windowed,
/// in bins of 1/PATCH_PX cycles per pixel; normalised so that its mean over all bins is the patch variance. `None`
/// if the capture does not segment.
fn patch_psd(img: &GreyImage) -> Option<Vec<f64>> {
    let seg = segment(img, &SegmentConfig::default()).ok()?;
    let n = PATCH_PX;
    let hann = |i: usize| 0.5 - 0.5 * (std::f64::consts::TAU * (i as f64 + 0.5) / n as f64).cos();
    let norm: f64 = (0..n).map(|i| hann(i).powi(2)).sum::<f64>().powi(2);
    let (mut acc, mut cnt) = (vec![0.0f64; n / 2 + 1], vec![0usize; n / 2 + 1]);
    let rmid = 0.5 * (seg.pupil.r + seg.limbus.r) as f64;
    for side in [-1.0, 1.0] {
        let x0 = (seg.pupil.x as f64 + side * rmid - n as f64 / 2.0).max(0.0) as usize;
        let y0 = (seg.pupil.y as f64 - n as f64 / 2.0).max(0.0) as usize;
        let px = |x: usize, y: usize| {
            img.at(
                (x0 + x).min(img.width() - 1),
                (y0 + y).min(img.height() - 1),
            ) as f64
        };
        let t = patch_dft(n, &px, true);
        for (i, v) in t.iter().enumerate() {
            let fold = |k: usize| k.min(n - k) as f64;
            let r = (fold(i % n).hypot(fold(i / n)).round() as usize).min(n / 2);
            acc[r] += v.norm_sqr() / norm;
            cnt[r] += 1;
        }
    }
    Some(
        acc.iter()
            .zip(&cnt)
            .map(|(a, &c)| a / c.max(1) as f64)
            .collect(),
    )
}

/// Least squares in ln S over a grid of (u_c, p) — u_c 0.002…0.120 cycles/px by 0.002, p 0.5…4 by 0.25 — with σ²
/// in closed form.
pub fn fit_spectrum(object_psd: &[(f64, f64)]) -> SpectrumFit {
    let mut best = (f64::MAX, 0.0, 0.0, 0.0);
    for iu in 1..=60 {
        for ip in 2..=16 {
            let (uc, p) = (iu as f64 * 0.002, ip as f64 * 0.25);
            let shape: Vec<f64> = object_psd
                .iter()
                .map(|(u, _)| -p * (1.0 + (u / uc).powi(2)).ln())
                .collect();
            let log_s2 = object_psd
                .iter()
                .zip(&shape)
                .map(|((_, s), sh)| s.ln() - sh)
                .sum::<f64>()
                / object_psd.len() as f64;
            let err: f64 = object_psd
                .iter()
                .zip(&shape)
                .map(|((_, s), sh)| (s.ln() - log_s2 - sh).powi(2))
                .sum();
            if err < best.0 {
                best = (err, uc, p, log_s2.exp().sqrt());
            }
        }
    }
    SpectrumFit {
        corner_cycles_per_px: best.1,
        exponent: best.2,
        sigma: best.3,
        rms_log_error: (best.0 / object_psd.len().max(1) as f64).sqrt(),
    }
}

/// The texture spectrum of `scenes` captured through `traditional` at its focus distance without noise: the two
/// patches' PSD pooled over the eyes that segment, divided by the lens and pixel |H|², bins 2–14 (0.04–0.29
/// cycles/px), fitted by [`fit_spectrum`]. Fails if no eye segments.
pub fn measure_texture_spectrum(
    scenes: impl IntoIterator<Item = Scene>,
) -> Result<TextureSpectrum, ExperimentError> {
    let camera = Camera::preset("traditional")?;
    let det = Detector::default();
    let engine = capture_engine(&camera, &det)?;
    let d = camera.focus_distance_mm();
    let psf = engine.psf(&camera.pupil_phase(d)?);
    let mut pooled = [0.0f64; PATCH_PX / 2 + 1];
    let mut eyes = 0;
    for scene in scenes {
        let capture = blur(&camera, &psf, &scene, d, &det)?;
        if let Some(p) = patch_psd(&capture) {
            pooled.iter_mut().zip(&p).for_each(|(a, b)| *a += b);
            eyes += 1;
        }
    }
    if eyes == 0 {
        return Err(ExperimentError::Invalid {
            field: "scenes",
            reason: "no eye segmented, so there is no texture to measure".into(),
        });
    }
    let pitch_mm = camera.sensor().pitch_um * 1e-3;
    let object_psd: Vec<(f64, f64)> = (2..=14)
        .map(|i| {
            let u = i as f64 / PATCH_PX as f64;
            let h = psf.mtf_x(&[u / pitch_mm])[0] * camera.pixel_mtf(u / pitch_mm);
            (u, pooled[i] / eyes as f64 / (h * h))
        })
        .collect();
    let fit = fit_spectrum(&object_psd);
    Ok(TextureSpectrum {
        eyes,
        object_psd,
        fit,
    })
}

/// The synthetic scenes the spectrum is measured on: image 0 of the left eye of each person, rendered at 40 px/mm
/// (finer than the sensor samples it at focus).
pub fn synthetic_scenes(seed: u64, persons: std::ops::RangeInclusive<u32>) -> Vec<Scene> {
    let cfg = wfiris_synth::SceneConfig {
        width: 700,
        height: 620,
        px_per_mm: 40.0,
        seed,
        ..Default::default()
    };
    persons
        .map(|k| {
            let eye = wfiris_synth::EyeIdentity::new(seed, k, wfiris_synth::Side::Left);
            Scene {
                image: wfiris_synth::render(&eye, 0, &cfg).0,
                mm_per_px: 1.0 / cfg.px_per_mm,
                corneal_apex_px: None,
            }
        })
        .collect()
}

/// Real eye images as scenes: each opened, segmented, and scaled so that its limbus is `iris_diameter_mm` across
/// (the scale the images do not carry). An image that does not open or segment is an error naming it.
pub fn image_scenes(
    paths: &[std::path::PathBuf],
    iris_diameter_mm: f64,
) -> Result<Vec<Scene>, ExperimentError> {
    paths
        .iter()
        .map(|path| {
            let named = |e: wfiris_iris::IrisError| {
                ExperimentError::EyeImage(e.with_origin(&path.display().to_string()))
            };
            let img = GreyImage::open(path).map_err(|e| named(e.into()))?;
            let seg = segment(&img, &SegmentConfig::default()).map_err(named)?;
            Ok(Scene::from_iris(
                img,
                2.0 * seg.limbus.r as f64,
                iris_diameter_mm,
            )?)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fit_recovers_a_spectrum_of_its_own_form() {
        let psd: Vec<(f64, f64)> = (2..=14)
            .map(|i| {
                let u = i as f64 / 48.0;
                (u, 0.04 / (1.0 + (u / 0.05f64).powi(2)).powf(1.5))
            })
            .collect();
        let f = fit_spectrum(&psd);
        assert!((f.exponent - 1.5).abs() < 1e-9, "{f:?}");
        assert!((f.corner_cycles_per_px - 0.05).abs() < 1e-9);
        assert!((f.sigma - 0.2).abs() < 1e-6 && f.rms_log_error < 1e-6);
    }
}
