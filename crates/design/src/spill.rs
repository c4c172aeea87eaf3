//! The corneal reflection's spill into the iris: the part of the eye, outside the pupil, where the reflection of the
//! illuminator, blurred by the camera's PSF, clips the sensor. The paper bounds the PSF's size "to restrict the size
//! of the specular reflection" (Sec. 5.B): what the sensor clips, no linear decoding filter can restore, and the
//! decoder's fit ([`wfiris_decode::ReflectionModel`]) takes the light out but not the texture under it.
//!
//! The reflection is a point of flux F (the mirror's [`wfiris_optics::Photometry::glint_white_mm2`], 3.62 mm² of
//! white) at the pupil's centre, offset towards the source by [`wfiris_optics::Photometry::glint_offset_mm`]; on the
//! sensor it is F/(pixel at the eye)² × the pixel-level PSF (the capture's own sub-pixel integration,
//! [`wfiris_decode::reflection::pixel_kernel`]), and a pixel clips where that reaches the ADC's full scale. It is
//! counted against a black pupil (no background), so it is the least the sensor clips.

use wfiris_capture::{capture_engine_over, Detector, Exposure};
use wfiris_decode::reflection::pixel_kernel;
use wfiris_optics::{Camera, PsfEngine};

/// Width of the soft edges (ln of the reflection's level over the clip level, and px of radius) that keep the
/// clipped area continuous in the mask's coefficients, so that the optimiser sees it change.
const SOFT_LN: f64 = 0.1;
const SOFT_PX: f64 = 1.0;

/// What the reflection clips at one distance.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Spill {
    /// Clipped area, mm² at the eye.
    pub clipped_mm2: f64,
    /// The part of it outside the pupil (farther from the reflection's chief ray than the pupil radius less
    /// the reflection's offset from the pupil's centre), mm² at the eye: iris texture the decoder cannot restore.
    pub outside_mm2: f64,
}

/// The clipped reflection of `camera` (with its mask) at `distance_mm`, for a pupil of `pupil_radius_mm`; soft
/// counts (each pixel's share ramps over [`SOFT_LN`] of level and [`SOFT_PX`] of radius). The PSF comes from
/// `engine` where it samples the detector's sub-pixel grid and the phase without aliasing (as
/// [`wfiris_capture::capture_engine_over`] plans it), else from an engine planned for it. An error where the camera's PSF
/// cannot be sampled at the detector's sub-pixels.
pub fn spill(
    camera: &Camera,
    engine: Option<&PsfEngine>,
    detector: &Detector,
    distance_mm: f64,
    pupil_radius_mm: f64,
) -> Result<Spill, wfiris_capture::CaptureError> {
    let phase = camera.pupil_phase(distance_mm)?;
    let k = detector.subpixels.max(1);
    let on_grid = |e: &&PsfEngine| {
        (e.dx_um() * k as f64 / camera.sensor().pitch_um - 1.0).abs() < 5e-3
            && e.check_sampling(&phase).is_ok()
    };
    let psf = match engine.filter(on_grid) {
        Some(e) => e.psf(&phase),
        None => capture_engine_over(camera, detector, &[distance_mm])?.psf(&phase),
    };
    let active = wfiris_capture::edge::active_subpixels(camera, k);
    let side = (psf.size() / k + 3) | 1;
    let kernel = pixel_kernel(&psf, k, active, (k / 2, k / 2), side);
    let light = camera.photometry();
    let pixel_mm = camera.sensor().pitch_um * 1e-3 / camera.magnification(distance_mm)?;
    let flux_px = light.glint_white_mm2() / (pixel_mm * pixel_mm);
    let exposure = Exposure::of(camera, distance_mm);
    // The ADC's top code in scene units (white = 1): 1 under the automatic gain, less where the full well caps it.
    let clip = exposure.full_scale_electrons / exposure.white_electrons.max(f64::MIN_POSITIVE);
    let radius_px = ((pupil_radius_mm - light.glint_offset_mm(distance_mm)) / pixel_mm).max(0.0);
    // The chief ray, where the decoded frame puts the reflection (the filters undo the PSF's shift).
    let (cx, cy) = ((side / 2) as f64, (side / 2) as f64);
    let (mut clipped, mut outside) = (0.0, 0.0);
    for (i, &v) in kernel.iter().enumerate() {
        let level = flux_px * v as f64;
        if level <= 0.0 {
            continue;
        }
        let share = ((level / clip).ln() / SOFT_LN + 0.5).clamp(0.0, 1.0);
        if share == 0.0 {
            continue;
        }
        let r = ((i % side) as f64 - cx).hypot((i / side) as f64 - cy);
        clipped += share;
        outside += share * ((r - radius_px) / SOFT_PX + 0.5).clamp(0.0, 1.0);
    }
    let px_mm2 = pixel_mm * pixel_mm;
    Ok(Spill {
        clipped_mm2: clipped * px_mm2,
        outside_mm2: outside * px_mm2,
    })
}
