//! Fourier-optics model of a Wavefront Coded iris camera.
//!
//! A [`CameraSpec`] (a TOML camera file, or a built-in preset) is validated into a [`Camera`]: a thin lens with a
//! circular pupil, defocus W020 and spherical aberration W040 that follow the object distance, an optional
//! separable phase mask, and a sensor. [`Camera::pupil_phase`] gives the pupil phase at a distance as a sum of
//! [`PhaseTerm`]s; a [`PsfEngine`], planned once per camera, turns it into a [`Psf`]; a PSF gives the OTF along x
//! ([`Psf::otf_x`]) or, through an [`OtfEngine`], in 2-D. [`through_focus`] does this over a list of distances on
//! all cores.
//!
//! ```
//! use wfiris_optics::{Camera, units::MM_PER_IN};
//! let camera = Camera::preset("traditional").unwrap();
//! let psf = camera.psf(21.5 * MM_PER_IN).unwrap();
//! let mtf = psf.mtf_x(&[0.0, 20.0, 100.0]);
//! assert!((mtf[0] - 1.0).abs() < 1e-6);
//! // In focus, the MTF is below the diffraction-limited one: the lens, corrected at infinity, has −0.25 wave of
//! // spherical aberration at 21.5 in. Little at the iris code's low frequencies, more at 100 lp/mm (0.27 cutoff).
//! let limit = |f: f64| wfiris_optics::otf::diffraction_limited_mtf(f / camera.cutoff_lpmm());
//! assert!(mtf[1] < limit(20.0) && mtf[1] > limit(20.0) - 0.04, "{} vs {}", mtf[1], limit(20.0));
//! assert!(mtf[2] < limit(100.0) - 0.05 && mtf[2] > limit(100.0) - 0.15);
//! ```

pub mod camera;
pub mod error;
pub mod focus;
pub mod mask;
pub mod material;
pub mod otf;
pub mod photometry;
pub mod psf;
pub mod pupil;
pub mod range;
pub mod seidel;
pub mod spec;
pub mod units;
pub mod zernike;

pub use camera::{Camera, Mask, Sensor};
pub use error::{OpticsError, Result};
pub use focus::{
    field_table, mtf_table, off_axis_table, through_focus, FieldRow, FocusPlane, MtfRow, OffAxisRow,
};
pub use mask::{MaskPhase, MaskStats, SeparablePolynomial};
pub use material::Material;
pub use otf::{Otf2d, OtfEngine};
pub use photometry::Photometry;
pub use psf::{Psf, PsfEngine, PsfWorkspace};
pub use pupil::{PhaseTerm, PupilPhase};
pub use spec::{CameraSpec, FieldModel, FieldSpec, MaskKind, MaskSpec, MaskUnit, ZernikeOrdering};
pub use zernike::ZernikeSeries;
