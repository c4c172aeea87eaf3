//! Through-focus stacks: PSFs (and optionally 2-D OTFs) over a list of object distances, in parallel.

use rayon::prelude::*;

use crate::camera::Camera;
use crate::error::Result;
use crate::otf::{Otf2d, OtfEngine, OtfWorkspace};
use crate::psf::{Psf, PsfWorkspace};

/// One object distance of a stack.
#[derive(Debug, Clone)]
pub struct FocusPlane {
    pub distance_mm: f64,
    pub w020_waves: f64,
    pub psf: Psf,
    /// The 2-D OTF, when asked for.
    pub otf: Option<Otf2d>,
}

/// PSFs at every distance of `distances_mm`, and their 2-D OTFs if `with_otf`, computed on all cores with one PSF
/// engine and one set of buffers per thread.
pub fn through_focus(
    camera: &Camera,
    distances_mm: &[f64],
    with_otf: bool,
) -> Result<Vec<FocusPlane>> {
    let phases = distances_mm
        .iter()
        .map(|&d| Ok((d, camera.w020_waves(d)?, camera.pupil_phase(d)?)))
        .collect::<Result<Vec<_>>>()?;
    let engine = camera.psf_engine()?;
    let otf_engine = with_otf.then(|| OtfEngine::new(engine.fft_size()));
    // One chunk of planes per thread, so that each thread allocates its buffers once (map_init would make new ones
    // for every split rayon happens to make, and fresh pages cost as much as an FFT).
    let chunk = phases.len().div_ceil(rayon::current_num_threads()).max(1);
    Ok(phases
        .par_chunks(chunk)
        .flat_map_iter(|chunk| {
            let (mut psf_ws, mut otf_ws) = (PsfWorkspace::default(), OtfWorkspace::default());
            chunk
                .iter()
                .map(|(d, w020, phase)| {
                    let psf = engine.psf_with(phase, &mut psf_ws);
                    let otf = otf_engine.as_ref().map(|e| e.otf_with(&psf, &mut otf_ws));
                    FocusPlane {
                        distance_mm: *d,
                        w020_waves: *w020,
                        psf,
                        otf,
                    }
                })
                .collect::<Vec<_>>()
        })
        .collect())
}
