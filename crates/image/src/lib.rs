//! Grey images and eye geometry, shared by capture, synthesis and recognition.
//!
//! A [`GreyImage`] holds samples in [0, 1], row-major; it is read from and written to files ([`GreyImage::open`],
//! [`GreyImage::decode`], [`GreyImage::save_png`], within the limits [`io::MAX_SIDE_PX`] and
//! [`io::MAX_DECODED_BYTES`]), sampled bilinearly ([`GreyImage::sample`]), blurred and downscaled. The geometry of
//! an eye lives beside it: the pupil and limbus [`Circle`]s, the eyelid margins ([`Eyelid`]) and Daugman's
//! rubber-sheet mapping between the circles ([`rubber_sheet_point`]). [`shape_spectrum`] filters a field in the
//! frequency domain (the synthetic iris textures). Camera frames — DNs of a B-bit ADC with
//! the camera, distance and seed that made them — are written and read by [`frame`]. Failures are [`ImageError`]s.
//!
//! ```
//! use wfiris_image::{rubber_sheet_point, Circle, GreyImage};
//! // A 64×64 image, bright to the right.
//! let data = (0..64 * 64).map(|i| (i % 64) as f32 / 63.0).collect();
//! let img = GreyImage::new(64, 64, data).unwrap();
//! let pupil = Circle { x: 32.0, y: 32.0, r: 6.0 };
//! let limbus = Circle { x: 32.0, y: 32.0, r: 20.0 };
//! // Halfway out along +x (θ = 0): x = 32 + 13 = 45, where the ramp is 45/63.
//! let (x, y) = rubber_sheet_point(pupil, limbus, 1.0, 0.0, 0.5);
//! assert!((img.sample(x, y).unwrap() - 45.0 / 63.0).abs() < 1e-6);
//! // Outside the image there is no sample.
//! assert_eq!(img.sample(-1.0, 3.0), None);
//! ```

pub mod edge;
pub mod error;
pub mod frame;
pub mod geometry;
pub mod grey;
pub mod io;
pub mod spectral;

pub use edge::{slanted_edge_mtf, EdgeError, EdgeSfr, Roi};
pub use error::{ImageError, Result};
pub use frame::{Frame, FrameMeta};
pub use geometry::{rubber_sheet_between, rubber_sheet_ends, rubber_sheet_point, Circle, Eyelid};
pub use grey::GreyImage;
pub use io::write_atomic;
pub use spectral::shape_spectrum;
