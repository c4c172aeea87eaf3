//! Through-focus stacks: PSFs (and optionally 2-D OTFs) over a list of object distances, in parallel.

use rayon::prelude::*;

use crate::camera::Camera;
use crate::error::{OpticsError, Result};
use crate::otf::Otf2d;
use crate::psf::{Psf, PsfEngine};

/// One object distance of a stack.
#[derive(Debug, Clone)]
pub struct FocusPlane {
    pub distance_mm: f64,
    pub w020_waves: f64,
    pub psf: Psf,
    /// The 2-D OTF, when asked for.
    pub otf: Option<Otf2d>,
}

/// PSFs at every distance of `distances_mm`, and their 2-D OTFs if `with_otf`, computed on all cores with the
/// camera's engines (planned once, buffers pooled).
pub fn through_focus(
    camera: &Camera,
    distances_mm: &[f64],
    with_otf: bool,
) -> Result<Vec<FocusPlane>> {
    check_planes(distances_mm)?;
    let m = camera.psf_engine().fft_size() as f64;
    let per_plane = 4.0 * m * m * if with_otf { 2.0 } else { 1.0 };
    wfiris_config::check_memory(
        &format!("{} planes of {m}² samples", distances_mm.len()),
        per_plane * distances_mm.len() as f64
            + PsfEngine::bytes_in_flight(m as usize, rayon::current_num_threads()),
    )?;
    let phases = distances_mm
        .iter()
        .map(|&d| Ok((d, camera.w020_waves(d)?, camera.pupil_phase(d)?)))
        .collect::<Result<Vec<_>>>()?;
    Ok(phases
        .par_iter()
        .map(|(d, w020, phase)| {
            let psf = camera.psf_engine().psf(phase);
            let otf = with_otf.then(|| camera.otf_engine().otf(&psf));
            FocusPlane {
                distance_mm: *d,
                w020_waves: *w020,
                psf,
                otf,
            }
        })
        .collect())
}

/// Most object distances one request images (each a PSF of the camera's sampling: ≈ 10 ms at the defaults).
pub const MAX_PLANES: usize = 10_000;

fn check_planes(distances_mm: &[f64]) -> Result<()> {
    if distances_mm.len() > MAX_PLANES {
        return Err(OpticsError::field(
            "distances",
            format!(
                "{} distances, more than {MAX_PLANES} at a time",
                distances_mm.len()
            ),
        ));
    }
    Ok(())
}

/// Most values an MTF table ([`mtf_table`]) holds: distances × frequencies.
pub const MAX_TABLE_CELLS: usize = 1_000_000;

/// The MTF along fx at one object distance, for a table.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct MtfRow {
    pub distance_mm: f64,
    pub w020_waves: f64,
    pub w040_waves: f64,
    /// At each of the table's frequencies.
    pub mtf: Vec<f64>,
}

/// The MTF along fx (fy = 0) at `freqs_lpmm` through focus, optics alone or × the pixel aperture's MTF.
pub fn mtf_table(
    camera: &Camera,
    distances_mm: &[f64],
    freqs_lpmm: &[f64],
    pixel: bool,
) -> Result<Vec<MtfRow>> {
    check_planes(distances_mm)?;
    let cells = distances_mm.len() as f64 * freqs_lpmm.len() as f64;
    if cells > MAX_TABLE_CELLS as f64 {
        return Err(OpticsError::field(
            "distances × frequencies",
            format!("{cells} values, more than a table holds ({MAX_TABLE_CELLS})"),
        ));
    }
    for &d in distances_mm {
        camera.check_distance(d)?;
    }
    // One PSF at a time per thread, its row kept and the PSF dropped: memory does not grow with the distances.
    distances_mm
        .par_iter()
        .map(|&d| {
            let mut mtf = camera.psf(d)?.mtf_x(freqs_lpmm);
            if pixel {
                for (m, &f) in mtf.iter_mut().zip(freqs_lpmm) {
                    *m *= camera.pixel_mtf(f);
                }
            }
            Ok(MtfRow {
                distance_mm: d,
                w020_waves: camera.w020_waves(d)?,
                w040_waves: camera.w040_waves(d)?,
                mtf,
            })
        })
        .collect()
}

/// The field of view at one object distance ([`field_table`]).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct FieldRow {
    pub distance_mm: f64,
    pub distance_in: f64,
    pub magnification: f64,
    /// The sensor's width and height at the object, mm and inches, and its diagonal, inches.
    pub width_mm: f64,
    pub height_mm: f64,
    pub width_in: f64,
    pub height_in: f64,
    pub diagonal_in: f64,
    /// An iris of the given diameter across the sensor, pixels.
    pub iris_px: f64,
}

impl FieldRow {
    /// The row's columns in [`FieldRow::COLUMNS`]' order.
    pub fn values(&self) -> [f64; 8] {
        [
            self.distance_in,
            self.magnification,
            self.width_mm,
            self.height_mm,
            self.width_in,
            self.height_in,
            self.diagonal_in,
            self.iris_px,
        ]
    }

    /// The names of [`FieldRow::values`].
    pub const COLUMNS: [&'static str; 8] = [
        "distance_in",
        "magnification",
        "width_mm",
        "height_mm",
        "width_in",
        "height_in",
        "diagonal_in",
        "iris_px",
    ];
}

/// The field of view through focus: at each distance the sensor's extent at the object (its size / m) and the
/// pixels an iris of `iris_mm` spans (`iris_mm`·m/pitch).
pub fn field_table(camera: &Camera, distances_mm: &[f64], iris_mm: f64) -> Result<Vec<FieldRow>> {
    let in_mm = crate::units::MM_PER_IN;
    distances_mm
        .iter()
        .map(|&d| {
            let m = camera.magnification(d)?;
            let (w, h) = camera.field_of_view_mm(d)?;
            Ok(FieldRow {
                distance_mm: d,
                distance_in: d / in_mm,
                magnification: m,
                width_mm: w,
                height_mm: h,
                width_in: w / in_mm,
                height_in: h / in_mm,
                diagonal_in: w.hypot(h) / in_mm,
                iris_px: iris_mm * m / (camera.sensor().pitch_um * 1e-3),
            })
        })
        .collect()
}

/// The optics at one field point ([`off_axis_table`]).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct OffAxisRow {
    /// Where on the sensor: "centre", "edge-x", "edge-y" or "corner".
    pub point: &'static str,
    /// The image point on the sensor, mm from its centre, and the object point it sees, mm off the axis.
    pub image_mm: (f64, f64),
    pub object_mm: (f64, f64),
    pub w131_waves: f64,
    pub w222_waves: f64,
    pub w220_waves: f64,
    pub w311_waves: f64,
    /// RMS over the pupil of what the field adds to the axis' wavefront (piston and tilt removed: what blurs, not
    /// what moves the image), waves: the thin lens's terms or a Zernike table's.
    pub field_rms_waves: f64,
    /// Image irradiance relative to the centre's ([`Camera::relative_illumination`]).
    pub relative_illumination: f64,
    /// The optics' MTF (mask included, not decoded) at the asked frequency, along the field's direction
    /// (tangential) and across it (sagittal).
    pub mtf_tangential: f64,
    pub mtf_sagittal: f64,
}

/// The RMS of `w` over the unit disk with piston and tilt taken out (least squares on a 64 × 64 grid): what blurs,
/// not what moves the image.
fn rms_without_tilt(w: impl Fn(f64, f64) -> f64) -> f64 {
    let pts: Vec<(f64, f64, f64)> = (0..64 * 64)
        .map(|p| ((p % 64) as f64 / 31.5 - 1.0, (p / 64) as f64 / 31.5 - 1.0))
        .filter(|(x, y)| x * x + y * y <= 1.0)
        .map(|(x, y)| (x, y, w(x, y)))
        .collect();
    let n = pts.len() as f64;
    // The grid is symmetric, so 1, x and y are orthogonal over it: each coefficient is its own projection.
    let (sxx, syy) = pts
        .iter()
        .fold((0.0, 0.0), |(a, b), p| (a + p.0 * p.0, b + p.1 * p.1));
    let mean = pts.iter().map(|p| p.2).sum::<f64>() / n;
    let bx = pts.iter().map(|p| p.0 * p.2).sum::<f64>() / sxx;
    let by = pts.iter().map(|p| p.1 * p.2).sum::<f64>() / syy;
    (pts.iter()
        .map(|p| (p.2 - mean - bx * p.0 - by * p.1).powi(2))
        .sum::<f64>()
        / n)
        .sqrt()
}

/// The field aberrations, relative illumination and MTF at the sensor's centre, the middles of its edges and its
/// corner, for an object plane at `distance_mm`, the MTF at `freq_lpmm` on the sensor.
pub fn off_axis_table(
    camera: &Camera,
    distance_mm: f64,
    freq_lpmm: f64,
) -> Result<Vec<OffAxisRow>> {
    let m = camera.magnification(distance_mm)?;
    let s = camera.sensor();
    let (hw, hh) = (
        s.width_px as f64 * s.pitch_um * 5e-4,
        s.height_px as f64 * s.pitch_um * 5e-4,
    );
    [
        ("centre", (0.0, 0.0)),
        ("edge-x", (hw, 0.0)),
        ("edge-y", (0.0, hh)),
        ("corner", (hw, hh)),
    ]
    .into_iter()
    .map(|(point, image_mm)| {
        let object_mm = (image_mm.0 / m, image_mm.1 / m);
        let (a, (c, sn)) = camera.field_aberrations(distance_mm, object_mm)?;
        let psf = camera.psf_at(distance_mm, object_mm)?;
        let (on, off) = (
            camera.pupil_phase(distance_mm)?,
            camera.pupil_phase_at(distance_mm, object_mm)?,
        );
        let field_rms_waves = rms_without_tilt(|x, y| off.waves(x, y) - on.waves(x, y));
        Ok(OffAxisRow {
            point,
            image_mm,
            object_mm,
            // + 0.0: the axis' −0 printed as 0.
            w131_waves: a.w131_waves + 0.0,
            w222_waves: a.w222_waves + 0.0,
            w220_waves: a.w220_waves + 0.0,
            w311_waves: a.w311_waves + 0.0,
            field_rms_waves,
            relative_illumination: camera.relative_illumination(distance_mm, object_mm)?,
            mtf_tangential: psf.mtf_along([c, sn], &[freq_lpmm])[0],
            mtf_sagittal: psf.mtf_along([-sn, c], &[freq_lpmm])[0],
        })
    })
    .collect()
}

#[cfg(test)]
mod rms_tests {
    use super::rms_without_tilt;

    #[test]
    fn tilt_does_not_count_and_astigmatism_has_its_textbook_rms() {
        assert!(rms_without_tilt(|x, y| 3.0 + 2.0 * x - 0.5 * y) < 1e-12);
        // a·x² over the unit disk: ⟨x⁴⟩ − ⟨x²⟩² = 1/8 − 1/16, RMS a/4 (to the 64 × 64 grid's sampling).
        let rms = rms_without_tilt(|x, _| 2.0 * x * x + 0.7 * x);
        assert!((rms - 0.5).abs() < 0.01, "{rms}");
    }
}
