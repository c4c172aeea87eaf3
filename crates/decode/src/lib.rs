//! Decoding: the filters between a Wavefront Coded camera's sensor and its recogniser (paper Sec. 5.C).
//!
//! A [`DecodingFilter`] is a spatial kernel [`design`]ed as the minimum-mean-square-error ([`Wiener`]) filter of
//! a camera's pixel-level PSFs over a set of object distances, for an iris texture spectrum and the detector's
//! noise ([`FilterDesign`]). A [`Decoder`], built once per camera and [`DecodeMode`], owns the filters — one
//! (`single`), the paper's bank of three by distance range (`bank3`, [`FilterBank`]), or one per distance
//! (`oracle`) — the scout filter that gives a first look, a [`DistanceEstimator`] ([`IrisDiameter`], the paper's
//! Fig. 17, [`LocatedIris`] for whole frames, or a [`KnownDistance`]) and the FFT plans of each filter for each image size it has met. The same
//! decoder decodes simulated and real frames — a [`FrameDecoder`] reads a camera's frame files (bit depth, black
//! level, size) into it; a plain lens is never decoded ([`DecodeMode::for_camera`]).
//! [`decoded_otf_x`] gives the decoded system's transfer function (Figs. 18 and 20).
//!
//! ```
//! use std::sync::Arc;
//! use wfiris_capture::{capture_engine, Detector};
//! use wfiris_decode::{DecodeMode, Decoder, FilterChoice, FilterDesign, KnownDistance};
//! use wfiris_image::GreyImage;
//! use wfiris_optics::{units::MM_PER_IN, Camera};
//!
//! let camera = Camera::preset("wfc-cubic").unwrap();
//! let detector = Detector::default();
//! let engine = capture_engine(&camera, &detector).unwrap();
//! let distances = [20.0 * MM_PER_IN, 24.0 * MM_PER_IN];
//! let decoder = Decoder::new(&camera, &engine, DecodeMode::Oracle, &distances, &detector, &FilterDesign::default())
//!     .unwrap()
//!     .with_estimator(Arc::new(KnownDistance::oracle(24.0 * MM_PER_IN)));
//! // A flat field stays flat (unit DC gain), through the filter designed for 24 in.
//! let out = decoder.decode(GreyImage::filled(64, 48, 0.5)).unwrap();
//! assert_eq!(out.filter, FilterChoice::Filter(1));
//! assert!(out.image.data().iter().all(|v| (v - 0.5).abs() < 1e-3));
//! // A plain lens is not decoded, whatever is asked.
//! let plain = Camera::preset("traditional").unwrap();
//! let none = Decoder::new(&plain, &engine, DecodeMode::Bank3, &distances, &detector, &FilterDesign::default());
//! assert_eq!(none.unwrap().mode(), DecodeMode::None);
//! ```

pub mod bank;
pub mod decoder;
pub mod distance;
pub mod error;
pub mod filter;
pub mod frames;
pub mod mode;
pub mod otf;
pub mod reflection;
pub mod wiener;

pub use bank::{gap_mm, FilterBank, BANK3_RANGES_IN};
pub use decoder::{Decoded, Decoder, FilterChoice};
pub use distance::{
    distance_from_iris_mm, DistanceEstimator, IrisDiameter, KnownDistance, LocatedIris,
};
pub use error::DecodeError;
pub use filter::{
    design, design_at, pixel_psf, pixel_psf_at, DecodingFilter, FilterDesign, PlannedFilter,
};
pub use frames::{FrameDecoder, FrameReader, FrameSettings};
pub use mode::DecodeMode;
pub use otf::decoded_otf_x;
pub use reflection::{FittedReflection, ReflectionModel};
pub use wiener::Wiener;
