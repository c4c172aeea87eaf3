//! Through-focus stacks: PSFs (and optionally 2-D OTFs) over a list of object distances, in parallel.

use rayon::prelude::*;

use crate::camera::Camera;
use crate::error::Result;
use crate::otf::Otf2d;
use crate::psf::Psf;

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
    through_focus(camera, distances_mm, false)?
        .iter()
        .map(|p| {
            let mut mtf = p.psf.mtf_x(freqs_lpmm);
            if pixel {
                for (m, &f) in mtf.iter_mut().zip(freqs_lpmm) {
                    *m *= camera.pixel_mtf(f);
                }
            }
            Ok(MtfRow {
                distance_mm: p.distance_mm,
                w020_waves: p.w020_waves,
                w040_waves: camera.w040_waves(p.distance_mm)?,
                mtf,
            })
        })
        .collect()
}
