//! A slanted-edge target for measuring a camera's MTF from its frames (ISO 12233), and the MTF the camera's model
//! predicts for it.
//!
//! [`EdgeTarget::capture`] images the target as a capture images an eye ([`crate::blur`], [`Detector::expose`]);
//! [`edge_model_mtf`] is what a slanted-edge measurement of such a frame should find: the optics' MTF along the
//! edge's normal times the MTF of the pixel aperture the capture integrates over.
//!
//! The target is rendered on the capture's own sub-pixel grid (pitch / `subpixels` at the sensor, each value the
//! exact area mean of the half-plane), so that the resampling of the scene onto that grid is the identity and the
//! frame is exactly optics × pixel (up to the kernel's [`crate::KERNEL_ENERGY_KEPT`] crop). A scene at another scale
//! would be resampled bilinearly, a further blur (docs/optics.md, Measuring a prototype's MTF).

use wfiris_image::edge::ideal_edge;
use wfiris_image::GreyImage;
use wfiris_optics::{Camera, PsfEngine};

use crate::{blur, capture_engine, CaptureError, Detector, Result, Scene};

/// A straight edge between a dark and a bright half-plane, filling a frame.
#[derive(Debug, Clone, PartialEq)]
pub struct EdgeTarget {
    /// Angle from vertical, degrees (x grows with y): ISO 12233 asks for a slight slant, ≈ 5°.
    pub angle_deg: f64,
    /// Reflectance of the dark half (white = 1).
    pub dark: f32,
    /// Reflectance of the bright half. 0.2 and 0.8: ISO 12233's reduced-contrast edge, which keeps the sensor off
    /// its clipping and its noise floor.
    pub bright: f32,
    /// Frame recorded, sensor pixels (the target extends beyond it, so that no part of the frame sees the target's
    /// border through the PSF).
    pub width_px: usize,
    pub height_px: usize,
}

impl Default for EdgeTarget {
    fn default() -> Self {
        Self {
            angle_deg: 5.0,
            dark: 0.2,
            bright: 0.8,
            // Wide enough for a cubic mask's PSF (140–190 pixels across): the ESF must hold its whole tail.
            width_px: 512,
            height_px: 256,
        }
    }
}

impl EdgeTarget {
    pub fn validate(&self) -> Result<()> {
        let bad = |field, reason: String| Err(CaptureError::Invalid { field, reason });
        if !(self.angle_deg.is_finite() && self.angle_deg.abs() < 45.0) {
            return bad(
                "edge.angle_deg",
                format!("must be within ±45°, got {}", self.angle_deg),
            );
        }
        for (field, v) in [("edge.dark", self.dark), ("edge.bright", self.bright)] {
            if !(0.0..=1.0).contains(&v) {
                return bad(field, format!("must be in [0, 1], got {v}"));
            }
        }
        for (field, v) in [
            ("edge.width_px", self.width_px),
            ("edge.height_px", self.height_px),
        ] {
            if !(16..=4096).contains(&v) {
                return bad(field, format!("must be in 16..=4096, got {v}"));
            }
        }
        Ok(())
    }

    /// The target as a [`Scene`] at `distance_mm` covering the frame plus `margin_px` sensor pixels on every side,
    /// one scene pixel per sub-pixel of `detector` at the sensor (a hair finer, so that the grid's floor keeps
    /// every sample inside the scene); the edge runs through the frame's centre.
    pub fn scene(
        &self,
        camera: &Camera,
        detector: &Detector,
        distance_mm: f64,
        margin_px: usize,
    ) -> Result<Scene> {
        self.validate()?;
        detector.validate()?;
        let m = camera.magnification(distance_mm)?;
        let k = detector.subpixels;
        let (w, h) = (
            self.width_px + 2 * margin_px,
            self.height_px + 2 * margin_px,
        );
        let sensor = camera.sensor();
        if w > sensor.width_px as usize || h > sensor.height_px as usize {
            return Err(CaptureError::Invalid {
                field: "edge",
                reason: format!(
                    "a {}×{} frame with the PSF's {margin_px}-pixel margins does not fit on the {}×{} sensor",
                    self.width_px, self.height_px, sensor.width_px, sensor.height_px
                ),
            });
        }
        // One more pixel of sub-pixels each way: the capture covers floor(scene · (1 − 1e-9)) = w × h pixels.
        let (sw, sh) = ((w + 1) * k, (h + 1) * k);
        let q_mm = sensor.pitch_um * 1e-3 / k as f64;
        // Off the sub-pixel lattice by 0.3 of a sub-pixel, so that no row's edge falls exactly on a sample.
        let centre = ((w * k) as f64 / 2.0 + 0.3, (h * k) as f64 / 2.0 - 0.5);
        let image = ideal_edge(sw, sh, self.angle_deg, centre, (self.dark, self.bright));
        Ok(Scene {
            image,
            mm_per_px: q_mm / m * (1.0 - 1e-9),
            corneal_apex_px: None,
        })
    }

    /// One frame of the target at `distance_mm` through `camera` (its PSF from `engine`, a [`capture_engine`]), with
    /// the detector's noise of `seed`: the noise-free image of [`Self::clean`], exposed.
    pub fn capture(
        &self,
        camera: &Camera,
        detector: &Detector,
        engine: &PsfEngine,
        distance_mm: f64,
        seed: u64,
    ) -> Result<GreyImage> {
        let clean = self.clean(camera, detector, engine, distance_mm)?;
        Ok(detector.expose(&clean, &crate::Exposure::of(camera, distance_mm), seed))
    }

    /// The noise-free frame (white = 1): the scene with margins as wide as the capture's PSF kernel, blurred and
    /// integrated over the pixels by [`blur`], cropped to the frame.
    pub fn clean(
        &self,
        camera: &Camera,
        detector: &Detector,
        engine: &PsfEngine,
        distance_mm: f64,
    ) -> Result<GreyImage> {
        let psf = engine.psf_checked(&camera.pupil_phase(distance_mm)?)?;
        let kernel = psf.energy_window(crate::KERNEL_ENERGY_KEPT) as f64 * psf.dx_um();
        let margin = (kernel / 2.0 / camera.sensor().pitch_um).ceil() as usize + 2;
        let scene = self.scene(camera, detector, distance_mm, margin)?;
        let full = blur(camera, &psf, &scene, distance_mm, detector)?;
        let (w, h) = (self.width_px, self.height_px);
        let data = (margin..margin + h)
            .flat_map(|y| {
                let row = &full.data()[y * full.width() + margin..][..w];
                row.iter().copied()
            })
            .collect();
        Ok(GreyImage::new(w, h, data).expect("frame inside the capture"))
    }
}

/// One frame of the default [`EdgeTarget`] at `distance_mm`, planning the camera's [`capture_engine`].
pub fn capture_edge(
    camera: &Camera,
    detector: &Detector,
    target: &EdgeTarget,
    distance_mm: f64,
    seed: u64,
) -> Result<GreyImage> {
    let engine = capture_engine(camera, detector)?;
    target.capture(camera, detector, &engine, distance_mm, seed)
}

/// Side of the square over which the capture integrates a pixel, µm: the central round(k·√fill factor) of its k×k
/// sub-pixels, i.e. [`wfiris_optics::Sensor::aperture_um`] (pitch·√fill) rounded to whole sub-pixels.
pub fn integrated_aperture_um(camera: &Camera, detector: &Detector) -> f64 {
    let k = detector.subpixels.max(1);
    active_subpixels(camera, k) as f64 * camera.sensor().pitch_um / k as f64
}

/// Sub-pixels per side that a pixel integrates ([`crate::blur`]'s pixel integration).
pub fn active_subpixels(camera: &Camera, k: usize) -> usize {
    ((k as f64 * camera.sensor().fill_factor.sqrt()).round() as usize).clamp(1, k)
}

/// The MTF a slanted-edge measurement of a capture at `distance_mm` should give at `freqs_cycles_per_px` along the
/// edge's unit `normal` (image x right, y down): |OTF(f·n̂)| of the camera's PSF (its own sampling, as `wfiris optics
/// mtf` computes it; [`wfiris_optics::Psf::mtf_along`]) × the square aperture's |sinc(f·nₓ·a)·sinc(f·n_y·a)|, a the
/// [`integrated_aperture_um`] (Boreman, *Modulation Transfer Function in Optical and Electro-Optical Systems*, §2.2).
pub fn edge_model_mtf(
    camera: &Camera,
    detector: &Detector,
    distance_mm: f64,
    normal: [f64; 2],
    freqs_cycles_per_px: &[f64],
) -> Result<Vec<f64>> {
    detector.validate()?;
    let norm = normal[0].hypot(normal[1]);
    if !(norm > 0.0 && norm.is_finite()) || freqs_cycles_per_px.iter().any(|f| !f.is_finite()) {
        return Err(CaptureError::Invalid {
            field: "edge model",
            reason: "the normal and the frequencies must be finite, the normal non-zero".into(),
        });
    }
    let (nx, ny) = (normal[0] / norm, normal[1] / norm);
    let pitch_mm = camera.sensor().pitch_um * 1e-3;
    let lpmm: Vec<f64> = freqs_cycles_per_px.iter().map(|f| f / pitch_mm).collect();
    let optics = camera.psf(distance_mm)?.mtf_along([nx, ny], &lpmm);
    let a_px = integrated_aperture_um(camera, detector) / camera.sensor().pitch_um;
    let sinc = |x: f64| {
        if x.abs() < 1e-12 {
            1.0
        } else {
            (std::f64::consts::PI * x).sin() / (std::f64::consts::PI * x)
        }
    };
    Ok(freqs_cycles_per_px
        .iter()
        .zip(optics)
        .map(|(&f, o)| o * (sinc(f * nx * a_px) * sinc(f * ny * a_px)).abs())
        .collect())
}

/// The pixel grid's Nyquist frequency, cycles/pixel.
pub const NYQUIST_CYCLES_PER_PX: f64 = 0.5;

/// A slanted-edge measurement set against the camera's model at its distance ([`compare_with_model`]).
#[derive(Debug, Clone, PartialEq)]
pub struct EdgeComparison {
    /// The largest |measured − model| over every frequency the measurement resolves up to Nyquist.
    pub max_abs_difference_to_nyquist: f64,
    /// Where it is, cycles/pixel.
    pub max_at_cycles_per_px: f64,
    /// (frequency in cycles/pixel, measured, model) at each frequency asked for that the measurement resolves.
    pub rows: Vec<(f64, f64, f64)>,
}

/// The slanted-edge MTF `sfr` of a frame of `camera` at `distance_mm` against [`edge_model_mtf`] along the measured
/// edge's normal: the largest difference up to Nyquist over the measurement's own frequencies, and both curves at
/// `freqs_cycles_per_px`.
pub fn compare_with_model(
    camera: &Camera,
    detector: &Detector,
    distance_mm: f64,
    sfr: &wfiris_image::edge::EdgeSfr,
    freqs_cycles_per_px: &[f64],
) -> Result<EdgeComparison> {
    let native: Vec<f64> = sfr
        .freqs_cycles_per_px
        .iter()
        .copied()
        .filter(|f| *f <= NYQUIST_CYCLES_PER_PX)
        .collect();
    let native_model = edge_model_mtf(camera, detector, distance_mm, sfr.normal, &native)?;
    let (max_abs_difference_to_nyquist, max_at_cycles_per_px) = native
        .iter()
        .zip(sfr.sfr.iter().zip(&native_model))
        .map(|(&f, (m, o))| ((m - o).abs(), f))
        .fold((0.0, 0.0), |a, b| if b.0 > a.0 { b } else { a });
    let shown: Vec<f64> = freqs_cycles_per_px
        .iter()
        .copied()
        .filter(|f| sfr.at(*f).is_some())
        .collect();
    let model = edge_model_mtf(camera, detector, distance_mm, sfr.normal, &shown)?;
    let rows = shown
        .iter()
        .zip(model)
        .filter_map(|(&f, o)| sfr.at(f).map(|m| (f, m, o)))
        .collect();
    Ok(EdgeComparison {
        max_abs_difference_to_nyquist,
        max_at_cycles_per_px,
        rows,
    })
}
